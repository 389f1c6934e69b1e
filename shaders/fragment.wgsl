// The fragment entry point: one full-screen triangle, one fragment per pixel, the same
// `trace_pixel` as `compute.wgsl`, with colour, depth and counters as three colour
// attachments. For comparison with the compute dispatch (`Pass::Fragment`).

struct Targets {
    @location(0) color: vec4f,
    @location(1) depth: vec4f,
    @location(2) counts: vec4<u32>,
}

// The triangle (-1, -1), (3, -1), (-1, 3), which covers the viewport.
@vertex
fn vertex_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    let uv = vec2f(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4f(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fragment_main(@builtin(position) at: vec4f) -> Targets {
    // A fragment's position is its texel's centre, from the top left.
    let px = trace_pixel(vec2<u32>(at.xy) + config.origin);
    return Targets(
        vec4f(encode_srgb(px.color), 1.0),
        vec4f(px.depth, 0.0, 0.0, 0.0),
        pixel_counts(px),
    );
}
