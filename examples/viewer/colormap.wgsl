// The viewer's false-colour views: depth, steps or node evaluations per pixel, looked up
// in a colour ramp, and normals and material ids from the surface plane, the ids in a
// palette; the Rust side writes both (`colormap.rs`). Drawn as a full-screen triangle
// into the texture egui shows.

struct Params {
    // 0: depth, 1: steps, 2: node evaluations, 3: normals, 4: material ids.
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
@group(0) @binding(4) var surface: texture_2d<u32>;
@group(0) @binding(5) var palette: texture_2d<f32>;

// A miss: the background, dark.
const MISS: vec4f = vec4f(0.05, 0.05, 0.06, 1.0);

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
            if value > 3.0e38 {
                return MISS;
            }
        }
        case 1u: { value = f32(textureLoad(counts, px, 0).x); }
        case 3u: {
            let s = textureLoad(surface, px, 0);
            if s.w == 0xffffffffu {
                return MISS;
            }
            // The unit normal's components from [-1, 1] to [0, 1], as the rows' RGB.
            return vec4f(bitcast<vec3f>(s.xyz) * 0.5 + 0.5, 1.0);
        }
        case 4u: {
            let m = textureLoad(surface, px, 0).w;
            if m == 0xffffffffu {
                return MISS;
            }
            return textureLoad(palette, vec2<i32>(i32(m % textureDimensions(palette).x), 0), 0);
        }
        default: { value = f32(textureLoad(counts, px, 0).y); }
    }
    let x = clamp((value - params.low) / max(params.high - params.low, 1e-20), 0.0, 1.0);
    let last = i32(textureDimensions(ramp).x) - 1;
    return textureLoad(ramp, vec2<i32>(i32(round(x * f32(last))), 0), 0);
}
