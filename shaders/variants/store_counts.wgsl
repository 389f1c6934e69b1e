// `store_counts` into `Rg32Uint` counters (`COUNTS_FORMAT` in `src/gpu/targets.rs`): x the
// sphere-tracing steps, y the tape instructions run, both for the primary ray.

@group(0) @binding(BINDING_COUNTS) var out_counts: texture_storage_2d<rg32uint, write>;

fn store_counts(at: vec2<u32>, px: Pixel) {
    textureStore(out_counts, at, vec4<u32>(px.steps, px.evals, 0u, 0u));
}
