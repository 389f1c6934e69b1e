// The point moves of the modifiers that move points: a translation of
// `src/field/domains.rs`, held to it by `tests/suite/functions.rs`, and the walk along a chain
// of steps of `Tape::unfold` (`src/compile/domain.rs`). Each move takes the point and the
// word index `w` of its parameters.

// One mirror image: each component along a mirrored axis (1 in `param(w + 1)`) taken to
// its size, then each times the sign in `param(w)`.
fn unfold_reflect(p: vec3f, w: u32) -> vec3f {
    return select(p, abs(p), param(w + 1u).xyz > vec3f(0.0)) * param(w).xyz;
}

// The index of a polar repeat's candidate copy, where the point lies at `u` in units of
// the copies' angle: its own copy, the nearest whole number, plus `delta` towards the
// side of it that `u` lies on.
fn candidate(u: f32, delta: f32) -> f32 {
    let own = floor(u + 0.5);
    let side = select(-1.0, 1.0, u >= own);
    return own + delta * side;
}

// A point into the frame of one candidate copy of a grid: spacing, half the count less
// one (-1 for copies without end), the candidate's offset, the reach of the
// candidates' window and the child's centre in its copy, in the words from `w`; the
// copies are told apart about that centre, and the window turns to the other side
// where it would pass the grid's end.
fn unfold_repeat(p: vec3f, w: u32) -> vec3f {
    let spacing = param(w).xyz;
    let given = param(w + 1u).xyz;
    let delta = param(w + 2u).xyz;
    let reach = param(w + 3u).xyz;
    let centre = param(w + 4u).xyz;
    let endless = given < vec3f(0.0);
    let half = max(given, vec3f(0.0));
    // Without end the own copy is the nearest whole number (the largest f32 either way).
    let big = vec3f(3.4028235e38);
    let first = select(vec3f(0.0), -big, endless);
    let last = select(half + half, big, endless);
    let u = (p - centre) / spacing + half;
    let own = clamp(floor(u + 0.5), first, last);
    let up = u >= own;
    let past = select(own - reach - 1.0 < first, own + reach + 1.0 > last, up);
    let side = select(vec3f(-1.0), vec3f(1.0), up != past);
    let j = clamp(own + delta * side, first, last);
    return p - spacing * (j - half);
}

// A point into the frame of one candidate copy about the y axis: the copies' angle in
// lane 1 and the candidate's offset in lane 2 of `param(w)`.
fn unfold_polar(p: vec3f, w: u32) -> vec3f {
    let q = param(w);
    // Copies are periodic: the own copy needs no clamp.
    let a = candidate(atan2(p.z, p.x) / q.y, q.z) * q.y;
    let s = sin(a);
    let c = cos(a);
    return vec3f(c * p.x + s * p.z, p.y, c * p.z - s * p.x);
}

// A point of an elongated child: each component less its clamp to the bounds in
// `param(w)` and `param(w + 1)`.
fn unfold_elongate(p: vec3f, w: u32) -> vec3f {
    return p - clamp(p, param(w).xyz, param(w + 1u).xyz);
}

// The sine and cosine of the angle `a`, taken to within half a turn of 0 first, where
// `sin` and `cos` keep their accuracy.
fn turn(a: f32) -> vec2f {
    let tau = 6.283185307179586;
    let b = a - tau * floor(a / tau + 0.5);
    return vec2f(sin(b), cos(b));
}

// A point of a twisted or bent child: turned about the unit axis in `param(w + 2)`, by
// the right hand, by `param(w).x` times its component along `param(w + 1)` radians.
fn unfold_turn(p: vec3f, w: u32) -> vec3f {
    let axis = param(w + 2u).xyz;
    let t = turn(param(w).x * dot(param(w + 1u).xyz, p));
    // Rodrigues: the part along the axis stays, the rest turns in its plane.
    return p * t.y + cross(axis, p) * t.x + axis * (dot(axis, p) * (1.0 - t.y));
}

// The point `p` moved along the chain of steps from word `first`: each step's map into its
// modifier's frame, then its move (`unfold_step`, generated over the ops compiled in).
// The generated `moved_point` calls it where a kernel has point moves.
fn unfold_chain(p: vec3f, first: u32) -> vec3f {
    var x = p;
    var w = first;
    loop {
        let hp = vec4f(x, 1.0);
        let moved = vec3f(dot(param(w), hp), dot(param(w + 1u), hp), dot(param(w + 2u), hp));
        let step = tape.words[w + TRANSFORM_SCALE_WORD];
        x = unfold_step(step.x, moved, step.y);
        if (step.z != 0u) {
            break;
        }
        w += TRANSFORM_WORDS;
    }
    return x;
}
