// `store_surface` for targets without a surface plane: nothing, and nothing bound.

fn store_surface(at: vec2<u32>, px: Pixel) {}
