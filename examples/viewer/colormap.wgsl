// The viewer's false-colour views: depth, steps or node evaluations per pixel, looked up
// in a colour ramp that the Rust side writes (`colormap.rs`), drawn as a full-screen
// triangle into the texture egui shows.

struct Params {
    // 0: depth, 1: steps, 2: node evaluations.
    mode: u32,
    // The values at the ends of the ramp.
    low: f32,
    high: f32,
    _pad: u32,
}

@group(0) @binding(0) var depth: texture_2d<f32>;
@group(0) @binding(1) var counts: texture_2d<u32>;
@group(0) @binding(2) var ramp: texture_2d<f32>;
@group(0) @binding(3) var<uniform> params: Params;

@vertex
fn vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    let uv = vec2f(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4f(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fragment(@builtin(position) at: vec4f) -> @location(0) vec4f {
    let px = vec2<i32>(at.xy);
    var value: f32;
    switch params.mode {
        case 0u: {
            value = textureLoad(depth, px, 0).x;
            // A miss: the background, dark.
            if value > 3.0e38 {
                return vec4f(0.05, 0.05, 0.06, 1.0);
            }
        }
        case 1u: { value = f32(textureLoad(counts, px, 0).x); }
        default: { value = f32(textureLoad(counts, px, 0).y); }
    }
    let x = clamp((value - params.low) / max(params.high - params.low, 1e-20), 0.0, 1.0);
    let last = i32(textureDimensions(ramp).x) - 1;
    return textureLoad(ramp, vec2<i32>(i32(round(x * f32(last))), 0), 0);
}
