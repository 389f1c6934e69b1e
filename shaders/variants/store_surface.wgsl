// `store_surface` for targets with a surface plane: the normal's bits and the material id
// (`SURFACE_FORMAT` in `src/gpu/targets.rs`).

@group(0) @binding(BINDING_SURFACE) var out_surface: texture_storage_2d<rgba32uint, write>;

fn store_surface(at: vec2<u32>, px: Pixel) {
    textureStore(out_surface, at, vec4<u32>(bitcast<vec3<u32>>(px.normal), px.material));
}
