// `store_counts` into `Rgba32Uint` counters (`WIDE_COUNTS_FORMAT` in `src/gpu/targets.rs`),
// for devices without `rg32uint` storage textures (OpenGL): x the steps, y the tape
// instructions run, z and w zero.

@group(0) @binding(BINDING_COUNTS) var out_counts: texture_storage_2d<rgba32uint, write>;

fn store_counts(at: vec2<u32>, px: Pixel) {
    textureStore(out_counts, at, vec4<u32>(px.steps, px.evals, 0u, 0u));
}
