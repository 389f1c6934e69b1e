// The compute entry point: one invocation per texel of the targets, which hold the image
// from pixel `config.origin` on; one dispatch for the whole scene. `src/cpu/render.rs` is
// its CPU counterpart, in parallel over rows.

override WG_X: u32 = 8u;
override WG_Y: u32 = 8u;

@group(0) @binding(BINDING_COLOR) var out_color: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(BINDING_DEPTH) var out_depth: texture_storage_2d<r32float, write>;
@group(0) @binding(BINDING_COUNTS) var out_counts: texture_storage_2d<rgba32uint, write>;

@compute @workgroup_size(WG_X, WG_Y)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= config.target_size)) {
        return;
    }
    let px = trace_pixel(id.xy + config.origin);
    textureStore(out_color, id.xy, vec4f(encode_srgb(px.color), 1.0));
    textureStore(out_depth, id.xy, vec4f(px.depth, 0.0, 0.0, 0.0));
    textureStore(out_counts, id.xy, pixel_counts(px));
    // Normals and materials where the targets have a surface plane
    // (`shaders/variants/store_*surface.wgsl`).
    store_surface(id.xy, px);
}
