// The interpreters' object distance (in place of a generated kernel's code): the tape's
// instructions for object `o`, and the generated kernel's hooks, doing nothing.

// Object `o`'s value at `p`, or its cell's bound where that is above the floor and its
// code longer than EXACT_LEAF_CODE, and the reach of a step from `p`, the cell's ball's
// where its bound is above the floor (`eval_distance`; `eval_objects` in objects.rs).
fn object_distance(o: u32, p: vec3f) -> vec2f {
    let code = object_code(o, p);
    let bounded = code.bound > bound_floor;
    if (bounded && code.range.y - code.range.x > EXACT_LEAF_CODE) {
        node_evals += 1u;
        return vec2f(code.bound, ball_reach(code.centre_bound, code.bound, code.offset));
    }
    let d = eval_distance_range(code.range.x, code.range.y, p);
    if (bounded) {
        return vec2f(d, max(ball_reach(code.centre_bound, code.bound, code.offset), d));
    }
    return vec2f(d, d);
}

fn generated_list() {}

fn generated_all(p: vec3f) {}
