// The interpreters' object distance (in place of a generated kernel's code): the tape's
// instructions for object `o`, and the generated kernel's hooks, doing nothing.

fn object_distance(o: u32, p: vec3f) -> f32 {
    let range = object_range(o);
    return eval_distance_range(range.x, range.y, p);
}

fn generated_list() {}

fn generated_all(p: vec3f) {}
