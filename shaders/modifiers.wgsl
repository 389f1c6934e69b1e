// The modifiers: a translation of `src/field/modifiers.rs`, held to it by
// `tests/suite/functions.rs`. Each takes its child's value `d` and the word index `w` of its
// parameters: the world-space radius or thickness, or a warp's (`src/field/modifiers.rs`,
// `warp`), which also reads the point in its frame.

// `d - r`: the surface moved out by `r`, its edges rounded.
fn modify_round(d: f32, w: u32) -> f32 {
    return d - param(w).x;
}

// `|d| - t`: a shell `t` to either side of the surface.
fn modify_onion(d: f32, w: u32) -> f32 {
    return abs(d) - param(w).x;
}

// A warp's bound over its child's world value `d` at `q` (`to_local`: the point in the
// warp's frame and that frame's world scale): the bound from the child's value in the
// frame's units, at least the distance to the warp's sphere in `param(w + 1)`, times the
// scale.
fn warp_bound(bound: f32, q: vec4f, w: u32) -> f32 {
    let sphere = param(w + 1u);
    return max(bound, length(q.xyz - sphere.xyz) - sphere.w) * q.w;
}

// A twist's or a bend's bound at the distance `r` from its axis, its rate's size in
// `param(w).x`: `2 |v| / (a + sqrt(a^2 + 2 k |v|))`, `a = 1 + k r`, signed as `v`.
fn turn_bound(v: f32, r: f32, w: u32) -> f32 {
    let k = param(w).x;
    let a = 1.0 + k * r;
    let m = min(abs(v), 1e30);
    let far = (m + m) / (a + sqrt(a * a + (k + k) * m));
    return select(far, -far, v < 0.0);
}

fn modify_twist(d: f32, w: u32, q: vec4f) -> f32 {
    return warp_bound(turn_bound(d / q.w, length(q.xz), w), q, w);
}

fn modify_bend(d: f32, w: u32, q: vec4f) -> f32 {
    return warp_bound(turn_bound(d / q.w, length(q.xy), w), q, w);
}

// `(v + a sin(f x) sin(f y) sin(f z)) / (1 + a f)`: amplitude, frequency and the
// division's inverse in `param(w)`.
fn modify_displace(d: f32, w: u32, q: vec4f) -> f32 {
    let c = param(w);
    let wave = turn(c.y * q.x).x * turn(c.y * q.y).x * turn(c.y * q.z).x;
    return warp_bound((d / q.w + c.x * wave) * c.z, q, w);
}
