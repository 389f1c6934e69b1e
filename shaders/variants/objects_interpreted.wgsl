// The interpreters' object distance (in place of a generated kernel's code): the tape's
// instructions for object `o`, and the generated kernel's hooks, doing nothing.

// Object `o`'s value at `p`, or its cell's bound where that is above the floor and its
// code longer than EXACT_LEAF_CODE, or, with no instruction run, above `rival` (the
// minimum of the objects visited before, which it then cannot lower); and the reach of a
// step from `p`, the cell's ball's where its bound is above the floor, or past it through
// a fold's copies (`eval_distance`; `leaf_step` in objects.rs, `copies_reach` in clip.rs).
fn object_distance(o: u32, p: vec3f, rival: f32) -> vec2f {
    let code = object_code(o, p);
    let bounded = code.bound > bound_floor;
    let beaten = code.bound > rival;
    if (beaten || (bounded && code.range.y - code.range.x > EXACT_LEAF_CODE)) {
        node_evals += select(1u, 0u, beaten);
        let reach = select(code.bound, ball_reach(code.centre_bound, code.bound, code.offset), bounded);
        return vec2f(code.bound, max(reach, code.clear));
    }
    let d = eval_distance_range(code.range.x, code.range.y, p);
    if (bounded) {
        return vec2f(d, max(max(ball_reach(code.centre_bound, code.bound, code.offset), d), code.clear));
    }
    return vec2f(d, max(d, code.clear));
}

fn generated_list() {}

fn generated_all(p: vec3f) {}
