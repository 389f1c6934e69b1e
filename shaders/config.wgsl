// The dispatch's configuration: camera, tolerances, lights and settings (`GpuConfig` in
// `src/gpu/config.rs`, the Rust twin; a test holds the two layouts together).

struct Light {
    // Unit direction towards the light.
    direction: vec3f,
    // 1 if the light casts shadows, else 0.
    shadows: u32,
    // Radiance.
    color: vec3f,
}

struct Config {
    eye: vec3f,
    // 1 for an orthographic camera, 0 for a perspective one.
    orthographic: u32,
    // Unit forward.
    forward: vec3f,
    // tan(fov_y / 2), or half the orthographic height.
    view_scale: f32,
    // Unit right.
    right: vec3f,
    // Width over height.
    aspect: f32,
    // Unit up.
    up: vec3f,
    // The farthest a ray travels.
    max_distance: f32,
    // Ambient light.
    ambient: vec3f,
    // Penumbra sharpness of soft shadows.
    shadow_hardness: f32,
    // The colour of a miss.
    background: vec3f,
    // The depth written for a miss (+inf).
    miss_depth: f32,
    // The hit tolerance per unit distance (the pixel cone), and the constant one.
    cone: f32,
    flat: f32,
    // The step of the march's lattice (`Lattice` in `src/march/step.rs`).
    lattice_step: f32,
    // The largest over-relaxation factor.
    omega: f32,
    // The smallest normal tap (`TAP_FLOOR` times the scene's length scale).
    tap_floor: f32,
    // The culling stages that run, a bit each (`Stages::bits`, the STAGE_* constants);
    // 0 for none, the unculled evaluation.
    stages: u32,
    light_count: u32,
    width: u32,
    height: u32,
    max_steps: u32,
    shadow_steps: u32,
    // 1 if each hit is settled on its surface, 0 if its depth is its contact.
    refine: u32,
    // Samples of each hit's ambient occlusion (0: none), and how far along the normal
    // they reach.
    ao_samples: u32,
    ao_reach: f32,
    // The image pixel of the targets' top-left texel: a region's targets hold a window of
    // the `width` x `height` image (`Renderer::encode_region`).
    origin: vec2<u32>,
    // The targets' size: the window's.
    target_size: vec2<u32>,
    lights: array<Light, 4>,
}

// A storage buffer, not a uniform one: lavapipe (Mesa 22.3) specialises a shader on the
// uniforms it reads, at each dispatch, and keeps every variant, about 640 kB a dispatch
// for this kernel (`tests/memory.rs`).
@group(0) @binding(BINDING_CONFIG) var<storage, read> config: Config;
