// The interpreters' object distance (in place of a generated kernel's code): the tape's
// instructions for object `o`, and the generated kernel's hooks, doing nothing.

// Object `o`'s value at `p`, or its cell's bound where that is above the floor, and the
// reach of a step from `p` (`eval_distance`).
fn object_distance(o: u32, p: vec3f) -> vec2f {
    let code = object_code(o, p);
    if (code.bound > bound_floor) {
        node_evals += 1u;
        return vec2f(code.bound, ball_reach(code.centre_bound, code.bound, code.offset));
    }
    let d = eval_distance_range(code.range.x, code.range.y, p);
    return vec2f(d, d);
}

fn generated_list() {}

fn generated_all(p: vec3f) {}
