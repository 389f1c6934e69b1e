// `eval_sample` for a scene of one material: the distance, and that material, the first
// instruction's.

fn eval_sample(p: vec3f) -> Sample {
    let w = instr(0u).material;
    let m = material(w);
    return Sample(eval_distance(p), m.albedo, m.roughness, m.metalness, material_id(w));
}
