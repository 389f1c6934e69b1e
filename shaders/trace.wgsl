// The sphere tracer and shader: a translation of `src/cpu/trace.rs`. Like the
// evaluator, it depends on no entry point.

struct Light {
    // xyz: unit direction towards the light; w: 1 if it casts shadows.
    direction: vec4f,
    // rgb: radiance.
    color: vec4f,
}

// Per-frame constants (layout in `src/gpu/frame.rs`).
struct Frame {
    // xyz: eye; w: 0 for perspective, 1 for orthographic.
    eye: vec4f,
    // xyz: unit forward; w: tan(fov_y / 2), or half the orthographic height.
    forward: vec4f,
    // xyz: unit right; w: aspect ratio.
    right: vec4f,
    // xyz: unit up; w: maximum ray distance.
    up: vec4f,
    // x: hit tolerance per unit distance (pixel cone); y: constant tolerance;
    // z: shadow hardness; w: the depth written for a miss (+inf).
    tolerance: vec4f,
    ambient: vec4f,
    background: vec4f,
    // width, height, max_steps, shadow_steps.
    size: vec4<u32>,
    // x: number of lights; y: 1 if evaluation culls objects by their bounds.
    counts: vec4<u32>,
    // x: over-relaxation factor omega; y: the smallest normal tap (`TAP_FLOOR` in
    // trace.rs, times the scene's length scale); z: the step of the march's lattice.
    march: vec4f,
    lights: array<Light, 4>,
}

@group(0) @binding(1) var<uniform> frame: Frame;

struct Ray {
    origin: vec3f,
    dir: vec3f,
}

// The ray through the centre of pixel `px` (from the top left).
fn camera_ray(px: vec2<u32>) -> Ray {
    let size = vec2f(frame.size.xy);
    let sx = 2.0 * (f32(px.x) + 0.5) / size.x - 1.0;
    let sy = 1.0 - 2.0 * (f32(px.y) + 0.5) / size.y;
    let s = frame.forward.w;
    let aspect = frame.right.w;
    if (frame.eye.w == 0.0) {
        let d = normalize(frame.forward.xyz + frame.right.xyz * (sx * s * aspect) + frame.up.xyz * (sy * s));
        return Ray(frame.eye.xyz, d);
    }
    let o = frame.eye.xyz + frame.right.xyz * (sx * s * aspect) + frame.up.xyz * (sy * s);
    return Ray(o, frame.forward.xyz);
}

// The radius r of a bounding sphere at offset oc from the ray's origin, grown by the
// hit tolerance at its far side (`reach` in trace.rs).
fn reach(oc: vec3f, r: f32) -> f32 {
    return r + frame.tolerance.x * (length(oc) + r) + frame.tolerance.y;
}

// The interval of `clip_ray`, narrowed to where the ray is inside the bounds of some
// object of the current list (`clip_listed` in trace.rs); empty when t0 > t1.
fn clip_listed(o: vec3f, d: vec3f) -> vec2f {
    let t = clip_ray(o, d);
    var lo = 3.0e38;
    var hi = -3.0e38;
    for (var k = 0u; k < list_count; k++) {
        let sphere = bitcast<vec4f>(tape[tape[2].x + 2u * listed_object(k) + 1u]);
        if (sphere.w < 0.0) {
            return t;
        }
        let oc = o - sphere.xyz;
        let b = dot(oc, d);
        let r = reach(oc, sphere.w);
        let disc = b * b - (dot(oc, oc) - r * r);
        if (disc >= 0.0) {
            let s = sqrt(disc);
            lo = min(lo, -b - s);
            hi = max(hi, -b + s);
        }
    }
    if (lo > hi) {
        return vec2f(1.0, 0.0);
    }
    // A little before the first sphere, as in trace.rs.
    return vec2f(max(t.x, lo - 1e-4 * abs(lo)), min(t.y, hi));
}

// The interval [t0, t1] of the ray inside the scene bounds and the distance limit;
// empty when t0 > t1. The bounds' radius is -1 when unbounded, -2 when the scene draws
// nothing.
fn clip_ray(o: vec3f, d: vec3f) -> vec2f {
    let bounds = bitcast<vec4f>(tape[1]);
    var t = vec2f(0.0, frame.up.w);
    if (bounds.w < -1.5) {
        return vec2f(1.0, 0.0);
    }
    if (bounds.w >= 0.0) {
        let oc = o - bounds.xyz;
        let b = dot(oc, d);
        let r = reach(oc, bounds.w);
        let disc = b * b - (dot(oc, oc) - r * r);
        if (disc < 0.0) {
            return vec2f(1.0, 0.0);
        }
        let s = sqrt(disc);
        t = vec2f(-b - s, -b + s);
    }
    return vec2f(max(t.x, 0.0), min(t.y, frame.up.w));
}

struct March {
    t: f32,
    hit: bool,
    steps: u32,
}


// The refinement of a contact (`Refine` in trace.rs): points a before b and the point
// of smallest |d| so far, as vec2f(t, d); the evaluations left; which end of the
// bracket the last step replaced (1: a, 2: b, 0: none); and the contact's depth.
struct Refine {
    a: vec2f,
    b: vec2f,
    best: vec2f,
    left: u32,
    kept: u32,
    contact: f32,
}

// From the contact b and the march's point a before it.
fn refine_start(a: vec2f, b: vec2f) -> Refine {
    return Refine(select(b, a, b.y < 0.0), b, b, REFINE_STEPS, 0u, b.x);
}

fn bracketed(r: Refine) -> bool {
    return r.a.y > 0.0 && r.b.y < 0.0;
}

// Regula falsi inside a bracket, else the forward secant through a and b, at most to t1
// (a sphere step where they give no slope).
fn refine_next(r: Refine, t1: f32) -> f32 {
    if (bracketed(r)) {
        return r.a.x + r.a.y * (r.b.x - r.a.x) / (r.a.y - r.b.y);
    }
    if (r.a.y > r.b.y && r.b.x > r.a.x) {
        return r.b.x + min(r.b.y * (r.b.x - r.a.x) / (r.a.y - r.b.y), t1 - r.b.x);
    }
    return r.b.x + r.b.y;
}

// The depth of the hit so far: the bracket's estimate where one is open and the point
// of smallest |d| is inside, else that point.
fn refine_depth(r: Refine) -> f32 {
    if (r.best.y < 0.0 && bracketed(r)) {
        return refine_next(r, 3.0e38);
    }
    return r.best.x;
}

// The hit tolerance at distance t (`Lattice::tolerance` in trace.rs).
fn hit_tolerance(t: f32) -> f32 {
    return frame.tolerance.x * t + frame.tolerance.y;
}

// Lattice point i (`Lattice` in trace.rs); frame.march.z is its step.
fn lattice_at(i: i32) -> f32 {
    let cone = frame.tolerance.x;
    if (cone > 0.0) {
        return exp2(f32(i) * frame.march.z) - frame.tolerance.y / cone;
    }
    return f32(i) * frame.march.z;
}

// The plain step from t, where d less the tolerance is g (`Lattice::plain_step` in
// trace.rs): to the end of the point's cone, and at least to the next lattice point.
fn lattice_plain_step(t: f32, g: f32) -> f32 {
    let clear = t + g / (1.0 + frame.tolerance.x);
    if (clear - t > 2.0 * LATTICE * hit_tolerance(t)) {
        return clear;
    }
    return max(clear, lattice_next(t));
}

// The first lattice point after t (`Lattice::next` in trace.rs).
fn lattice_next(t: f32) -> f32 {
    let cone = frame.tolerance.x;
    var x = t / frame.march.z;
    if (cone > 0.0) {
        x = log2(max(t + frame.tolerance.y / cone, 1e-30)) / frame.march.z;
    }
    let i = i32(floor(x));
    let before = lattice_at(i);
    let after = lattice_at(i + 1);
    if (after <= t) {
        return lattice_at(i + 2);
    }
    return select(after, before, before > t);
}

// The over-relaxation factor of the next step from the slope of d along the ray, at
// most omega: `relaxation` in trace.rs.
fn relaxation(omega: f32, slope: f32) -> f32 {
    let planar = (1.0 - slope) / (1.0 + max(slope, -0.5));
    return clamp(1.0 + RELAX_SAFETY * planar, 1.0, omega);
}

// Sphere-traces from t0 until a hit, the ray leaves [t0, t1], or the step budget runs
// out; see `Context::march` in trace.rs, which this follows step for step: plain steps
// to the end of the point's cone and at least to the next lattice point, over-relaxed
// steps with their fallback, and a contact settled by `Refine`. All in one loop, so
// that the evaluator has one call site here.
fn march(o: vec3f, d: vec3f, t0: f32, t1: f32) -> March {
    var omega = frame.march.x;
    let lip = 1.0 + frame.tolerance.x;
    var t = t0;
    var t_prev = t0;
    var d_prev = 0.0;
    var steps = 0u;
    var refining = false;
    var relaxed = false;
    var plain = false;
    var r = Refine(vec2f(0.0), vec2f(0.0), vec2f(0.0), 0u, 0u, 0.0);
    loop {
        if (steps >= frame.size.z) {
            break;
        }
        let dist = eval_distance(o + d * t);
        steps++;
        let tiny = 1e-6 * t;
        let tol = hit_tolerance(t);
        if (refining) {
            if (abs(dist) < abs(r.best.y)) {
                r.best = vec2f(t, dist);
            }
            if (bracketed(r)) {
                // Illinois: an end kept twice in a row has its value halved.
                let side = select(2u, 1u, dist > 0.0);
                if (side == r.kept) {
                    if (side == 1u) {
                        r.b.y = r.b.y * 0.5;
                    } else {
                        r.a.y = r.a.y * 0.5;
                    }
                }
                r.kept = side;
                if (side == 1u) {
                    r.a = vec2f(t, dist);
                } else {
                    r.b = vec2f(t, dist);
                }
            } else {
                r.a = r.b;
                r.b = vec2f(t, dist);
            }
            r.left -= 1u;
            if (abs(dist) <= tiny || (r.left == 0u && bracketed(r))) {
                return March(refine_depth(r), true, steps);
            }
            if (r.left == 0u) {
                return March(r.contact, true, steps);
            }
            t = refine_next(r, t1);
            continue;
        }
        if (dist == 0.0 && steps == 1u) {
            // The ray starts on a surface: step off it without over-relaxation, as in
            // trace.rs.
            omega = 1.0;
            t = t + 1e-6 * (1.0 + t);
            continue;
        }
        let g = dist - tol;
        let g_prev = d_prev - hit_tolerance(t_prev);
        if (relaxed && (g < 0.0 || g + g_prev < lip * (t - t_prev))) {
            t = lattice_plain_step(t_prev, g_prev);
            relaxed = false;
            plain = true;
            continue;
        }
        if (g < 0.0) {
            // Starting inside a solid, or already on the surface: the hit is here.
            if ((dist <= 0.0 && (d_prev <= 0.0 || t <= t_prev)) || (dist >= 0.0 && dist <= tiny)) {
                return March(t, true, steps);
            }
            r = refine_start(vec2f(t_prev, d_prev), vec2f(t, dist));
            refining = true;
            t = refine_next(r, t1);
            continue;
        }
        let plain_step = lattice_plain_step(t, g);
        if (plain_step >= t1) {
            break;
        }
        // The first step, and the one after a fallback, are plain.
        var w = 1.0;
        if (!plain && t > t_prev) {
            w = relaxation(omega, (d_prev - dist) / (t - t_prev));
        }
        var to = plain_step;
        if (w > 1.0) {
            to = max(plain_step, min(t + w * g / lip, t1));
        }
        relaxed = to > plain_step;
        plain = false;
        t_prev = t;
        d_prev = dist;
        t = to;
    }
    // Out of steps while settling: still a hit.
    return March(refine_depth(r), refining, steps);
}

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

// Quilez's soft shadow towards unit direction `l`; see `soft_shadow` in trace.rs.
fn soft_shadow(o: vec3f, l: vec3f, tmin: f32) -> f32 {
    let span = clip_ray(o, l);
    if (span.x > span.y) {
        return 1.0;
    }
    let hardness = frame.tolerance.z;
    let floor = 0.01 / hardness;
    var res = 1.0;
    var t = tmin;
    for (var i = 0u; i < frame.size.w; i++) {
        let d = eval_distance(o + l * t);
        res = min(res, hardness * d / t);
        if (res < 0.0) {
            break;
        }
        t = t + max(d, t * floor);
        if (t > span.y) {
            break;
        }
    }
    let r = clamp(res, 0.0, 1.0);
    return r * r * (3.0 - 2.0 * r);
}

fn shade(p: vec3f, n: vec3f, dir: vec3f, s: Sample, h: f32) -> vec3f {
    let sky = 0.5 + 0.5 * n.y;
    var c = frame.ambient.xyz * s.albedo * sky;
    let v = -dir;
    let rough = max(s.roughness, 0.02);
    let shininess = 2.0 / (rough * rough * rough * rough) - 2.0;
    let f0 = vec3f(0.04) + (s.albedo - vec3f(0.04)) * s.metalness;
    let diffuse = s.albedo * (1.0 - s.metalness);
    let origin = p + n * (h * 2.0);
    for (var i = 0u; i < frame.counts.x; i++) {
        let light = frame.lights[i];
        let ld = light.direction.xyz;
        let ndl = dot(n, ld);
        if (ndl > 0.0) {
            var shadow = 1.0;
            if (light.direction.w > 0.0 && frame.size.w > 0u) {
                shadow = soft_shadow(origin, ld, h);
            }
            let hv = normalize(ld + v);
            let ndh = max(dot(n, hv), 0.0);
            let spec = f0 * ((shininess + 8.0) / 8.0 * pow(ndh, shininess));
            c = c + light.color.xyz * (diffuse + spec) * (ndl * shadow);
        }
    }
    return c;
}

struct Pixel {
    color: vec3f,
    depth: f32,
    normal: vec3f,
    material: u32,
    steps: u32,
    // Tape instructions run by the primary ray.
    evals: u32,
}

// Everything about one pixel: its colour (linear), depth, normal and material.
fn trace_pixel(px: vec2<u32>) -> Pixel {
    let ray = camera_ray(px);
    var out = Pixel(frame.background.xyz, frame.tolerance.w, vec3f(0.0), 0xffffffffu, 0u, 0u);
    var span = clip_ray(ray.origin, ray.dir);
    if (frame.counts.y == 0u) {
        set_list(0u, 0u);
    } else {
        // With culling, the primary ray sees only its tile's objects.
        let tile = tiles[2] + 2u * ((px.y / tiles[1]) * tiles[0] + px.x / tiles[1]);
        if (tiles[tile + 1u] == 0u) {
            return out;
        }
        set_list(tiles[3] + tiles[tile], tiles[tile + 1u]);
        span = clip_listed(ray.origin, ray.dir);
    }
    if (span.x > span.y) {
        return out;
    }
    node_evals = 0u;
    hint = 0u;
    let m = march(ray.origin, ray.dir, span.x, span.y);
    // From here on every object counts: normals, materials and shadows leave the tile.
    hint = listed_object(hint);
    set_list(0u, 0u);
    out.steps = m.steps;
    out.evals = node_evals;
    if (!m.hit) {
        return out;
    }
    out.depth = m.t;
    let s = surface(ray, m.t);
    out.normal = s.normal;
    out.material = s.material;
    out.color = s.color;
    return out;
}

// What a hit looks like.
struct Surface {
    color: vec3f,
    normal: vec3f,
    material: u32,
}

// The normal, material and shaded colour of the hit at depth `t`. The prelude's
// `surface` calls it, or for a depth-only kernel does not, and then none of this code
// (normals, materials, shadows, shading) is in the kernel.
fn shade_surface(ray: Ray, t: f32) -> Surface {
    let p = ray.origin + ray.dir * t;
    let tol = hit_tolerance(t);
    let h = max(max(tol, 1e-6 * length(p)), frame.march.y);
    // A tap's length back along the ray, as in trace.rs.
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
