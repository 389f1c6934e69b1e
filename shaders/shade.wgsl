// Shading a hit: the normal from four taps, soft shadows, the lighting model and the sRGB
// transfer. A translation of `src/cpu/shade.rs` (and of the shading part of
// `Tracer::pixel` in `src/cpu/pixel.rs`).

// The tetrahedral four-tap gradient, normalised (zero if degenerate). The taps are
// (1,-1,-1), (-1,-1,1), (-1,1,-1), (1,1,1), in that order, in a loop so that drivers
// inline one copy of the evaluator.
fn surface_normal(p: vec3f, h: f32) -> vec3f {
    var g = vec3f(0.0);
    for (var i = 0u; i < 4u; i++) {
        let k = 2.0 * vec3f(f32(((i + 3u) >> 1u) & 1u), f32((i >> 1u) & 1u), f32(i & 1u)) - 1.0;
        g = g + k * eval_distance(p + k * h);
    }
    let l = length(g);
    if (l > 0.0) {
        return g / l;
    }
    return vec3f(0.0);
}

// The share of the sky that reaches `p`, of normal `n`, by `ao_samples` samples along the
// normal to `ao_reach` (`Tracer::ambient_occlusion`); 1 without samples.
fn ambient_occlusion(p: vec3f, n: vec3f) -> f32 {
    let samples = config.ao_samples;
    if (samples == 0u) {
        return 1.0;
    }
    let step = config.ao_reach / f32(samples);
    var occluded = 0.0;
    for (var i = 1u; i <= samples; i++) {
        let h = step * f32(i);
        let d = eval_distance(p + n * h);
        occluded += clamp(1.0 - d / h, 0.0, 1.0);
    }
    return 1.0 - occluded / f32(samples);
}

// Quilez's soft shadow towards unit direction `l`, with his closest approach between
// steps: the smallest `hardness * e / (t - y)` along the ray, with steps of at least
// `t * 0.01 / hardness`, on objects' and cells' bounds where they are
// `SHADOW_CLEAR * t / hardness` clear (`Tracer::soft_shadow`).
fn soft_shadow(o: vec3f, l: vec3f, tmin: f32) -> f32 {
    let span = clip_ray(o, l);
    if (span.x > span.y) {
        return 1.0;
    }
    let hardness = config.shadow_hardness;
    let floor = 0.01 / hardness;
    let clear = SHADOW_CLEAR / hardness;
    var res = 1.0;
    var t = tmin;
    // The last step's value and length; none before the first step.
    var last = vec2f(0.0);
    var has_last = false;
    for (var i = 0u; i < config.shadow_steps; i++) {
        set_shadow_floor(clear * t);
        let d = eval_distance(o + l * t);
        shadow_steps++;
        let ey = closest_approach(has_last, last, d);
        res = min(res, hardness * ey.x / (t - ey.y));
        if (res < 0.0) {
            break;
        }
        let step = max(d, t * floor);
        last = vec2f(d, step);
        has_last = true;
        t = t + step;
        if (t > span.y) {
            break;
        }
    }
    set_shadow_floor(NO_FLOOR);
    let r = clamp(res, 0.0, 1.0);
    return r * r * (3.0 - 2.0 * r);
}

// The radius `e` and the place `y` back along the ray of the circle where the ball of this
// step's value `d` meets the last step's, of value and length `last`; `(d, 0)` where
// there was none or they do not meet (`closest_approach` in `src/cpu/shade.rs`).
fn closest_approach(has_last: bool, last: vec2f, d: f32) -> vec2f {
    let v = last.x;
    let a = last.y;
    if (!has_last || d <= 0.0 || a > v + d) {
        return vec2f(d, 0.0);
    }
    let y = (d * d - v * v + a * a) / (a + a);
    if (y < 0.0 || y > min(a, d)) {
        return vec2f(d, 0.0);
    }
    return vec2f(sqrt(max(d * d - y * y, 0.0)), y);
}

// `v` over its length, or zero (`V3::normalize_or_zero`).
fn normalize_or_zero(v: vec3f) -> vec3f {
    let l = length(v);
    return select(vec3f(0.0), v * (1.0 / l), l > 0.0);
}

// The shaded colour of the hit at `p` with normal `n` and sample `s`, seen along `dir`;
// `h` is the normal tap, and shadow rays start `2 h` off the surface.
fn shade(p: vec3f, n: vec3f, dir: vec3f, s: Sample, h: f32) -> vec3f {
    let v = -dir;
    let rough = max(s.roughness, 0.02);
    let shininess = 2.0 / (rough * rough * rough * rough) - 2.0;
    let f0 = vec3f(0.04) + (s.albedo - vec3f(0.04)) * s.metalness;
    let diffuse = s.albedo * (1.0 - s.metalness);
    // The sky's light: diffuse over the hemisphere about `n`, and specular from about the
    // reflection, blurred towards `n` with the roughness (Schlick's Fresnel).
    let r = dir - n * (2.0 * dot(dir, n));
    let blurred = normalize_or_zero(r + (n - r) * rough);
    let g = 1.0 - max(dot(n, v), 0.0);
    let grazing = g * g * g * g * g;
    let fresnel = f0 + (max(vec3f(1.0 - rough), f0) - f0) * grazing;
    let ao = ambient_occlusion(p, n);
    var c = config.ambient * (diffuse * (0.5 + 0.5 * n.y) + fresnel * (0.5 + 0.5 * blurred.y)) * ao;
    let origin = p + n * (h * 2.0);
    for (var i = 0u; i < config.light_count; i++) {
        let light = config.lights[i];
        let ld = light.direction;
        let ndl = dot(n, ld);
        if (ndl > 0.0) {
            var shadow = 1.0;
            if (light.shadows != 0u && config.shadow_steps > 0u) {
                shadow = soft_shadow(origin, ld, h);
            }
            let hv = normalize(ld + v);
            let ndh = max(dot(n, hv), 0.0);
            let spec = f0 * ((shininess + 8.0) / 8.0 * pow(ndh, shininess));
            c = c + light.color * (diffuse + spec) * (ndl * shadow);
        }
    }
    return c;
}

// What a hit looks like.
struct Surface {
    color: vec3f,
    normal: vec3f,
    material: u32,
}

// The normal, material and shaded colour of the hit at depth `t`. The `surface` that the
// assembler picks calls it, or for a depth-only kernel does not, and then none of this
// code (normals, materials, shadows, shading) is in the kernel.
fn shade_surface(ray: Ray, t: f32) -> Surface {
    let p = ray.origin + ray.dir * t;
    let tol = hit_tolerance(t);
    let h = max(max(tol, 1e-6 * length(p)), config.tap_floor);
    // The gradient is taken a tap's length back along the ray: a refined hit lies on the
    // surface, where the taps of a zero-thickness shape (a disc) would straddle it.
    var n = surface_normal(p - ray.dir * h, h);
    if (dot(n, n) == 0.0) {
        n = -ray.dir;
    }
    let s = eval_sample(p);
    return Surface(shade(p, n, ray.dir, s, h), n, s.material);
}

// The sRGB transfer function.
fn encode_srgb(c: vec3f) -> vec3f {
    let x = clamp(c, vec3f(0.0), vec3f(1.0));
    return select(1.055 * pow(x, vec3f(1.0 / 2.4)) - 0.055, 12.92 * x, x <= vec3f(0.0031308));
}
