// The modifiers: a translation of `src/field/modifiers.rs`, held to it by
// `tests/suite/functions.rs`. Each takes its child's value `d` and the word index `w` of its
// parameter, the world-space radius or thickness.

// `d - r`: the surface moved out by `r`, its edges rounded.
fn modify_round(d: f32, w: u32) -> f32 {
    return d - param(w).x;
}

// `|d| - t`: a shell `t` to either side of the surface.
fn modify_onion(d: f32, w: u32) -> f32 {
    return abs(d) - param(w).x;
}
