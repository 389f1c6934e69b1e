// One pixel: its ray, clipped, marched and shaded. A translation of `Tracer::pixel` in
// `src/cpu/pixel.rs`, with the camera conventions of `Camera::ray` in
// `src/scene/view.rs`. It depends on no entry point.

struct Ray {
    origin: vec3f,
    dir: vec3f,
}

// The ray through the centre of pixel `px` (from the top left).
fn camera_ray(px: vec2<u32>) -> Ray {
    let size = vec2f(f32(config.width), f32(config.height));
    let sx = 2.0 * (f32(px.x) + 0.5) / size.x - 1.0;
    let sy = 1.0 - 2.0 * (f32(px.y) + 0.5) / size.y;
    let s = config.view_scale;
    let aspect = config.aspect;
    if (config.orthographic == 0u) {
        let d = normalize(config.forward + config.right * (sx * s * aspect) + config.up * (sy * s));
        return Ray(config.eye, d);
    }
    let o = config.eye + config.right * (sx * s * aspect) + config.up * (sy * s);
    return Ray(o, config.forward);
}

struct Pixel {
    // Linear colour.
    color: vec3f,
    depth: f32,
    normal: vec3f,
    material: u32,
    steps: u32,
    // Tape instructions run by the primary ray.
    evals: u32,
    // Steps of the shadow rays.
    shadow_steps: u32,
    // Tape instructions run after the hit: the normal, the material, the ambient
    // occlusion and the shadows.
    shading_evals: u32,
}

// Shadow-ray steps taken by this invocation, for the statistics (`soft_shadow`).
var<private> shadow_steps: u32;

// The counters of `px` in the counters' target's order (`Counter` in `src/frame.rs`).
fn pixel_counts(px: Pixel) -> vec4<u32> {
    return vec4<u32>(px.steps, px.evals, px.shadow_steps, px.shading_evals);
}

// Everything about one pixel: its colour (linear), depth, normal and material, and its
// counters.
fn trace_pixel(px: vec2<u32>) -> Pixel {
    let ray = camera_ray(px);
    var out = Pixel(config.background, config.miss_depth, vec3f(0.0), 0xffffffffu, 0u, 0u, 0u, 0u);
    set_stages(config.stages);
    set_floor(NO_FLOOR);
    var span = clip_ray(ray.origin, ray.dir);
    if (!stage_on(STAGE_TILES)) {
        set_list(0u, 0u);
    } else {
        // With the tile lists, the primary ray sees only its tile's objects.
        let list = tile_list(px);
        if (list.y == 0u) {
            return out;
        }
        set_list(list.x, list.y);
        if (stage_on(STAGE_CLIP)) {
            span = clip_listed(ray.origin, ray.dir);
        }
        let block = block_span(px);
        span = vec2f(max(span.x, block.x), min(span.y, block.y));
    }
    if (span.x > span.y) {
        return out;
    }
    node_evals = 0u;
    hint = 0u;
    let m = march(ray.origin, ray.dir, span.x, span.y);
    set_floor(NO_FLOOR);
    // From here on every object counts: normals, materials and shadows leave the tile.
    hint = listed_object(hint);
    set_list(0u, 0u);
    out.steps = m.steps;
    out.evals = node_evals;
    if (!m.hit) {
        return out;
    }
    out.depth = m.t;
    node_evals = 0u;
    shadow_steps = 0u;
    let s = surface(ray, m.t);
    out.shadow_steps = shadow_steps;
    out.shading_evals = node_evals;
    out.normal = s.normal;
    out.material = s.material;
    out.color = s.color;
    return out;
}
