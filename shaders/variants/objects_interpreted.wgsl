// The interpreters' object distance (in place of a generated kernel's code): the tape's
// instructions for object `o`, and the generated kernel's hooks, doing nothing.

fn object_distance(o: u32, p: vec3f) -> f32 {
    let code = object_code(o, p);
    if (code.bound > bound_floor) {
        node_evals += 1u;
        return code.bound;
    }
    return eval_distance_range(code.range.x, code.range.y, p);
}

fn generated_list() {}

fn generated_all(p: vec3f) {}
