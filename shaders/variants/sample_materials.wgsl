// `eval_sample` for scenes of several materials: the material stack over the objects.

fn eval_sample(p: vec3f) -> Sample {
    return eval_sample_objects(p);
}
