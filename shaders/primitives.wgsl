// Primitive distance functions: a translation of `src/field/primitives.rs`, which is
// canonical. Each primitive is `fn sd_<name>(p: vec3f, w: u32) -> f32`, with `p` in its
// local frame and `w` the word index of its packed parameters (`param` in pack.wgsl). The
// assembler generates the dispatch over the kinds a scene uses (`primitive_distance`), so
// a kernel holds only those functions.

fn box_distance(p: vec3f, b: vec3f) -> f32 {
    let q = abs(p) - b;
    return length(max(q, vec3f(0.0))) + min(max(q.x, max(q.y, q.z)), 0.0);
}

fn rect_outside(d: vec2f) -> f32 {
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2f(0.0)));
}

fn sd_sphere(p: vec3f, w: u32) -> f32 {
    return length(p) - param(w).x;
}

fn sd_box(p: vec3f, w: u32) -> f32 {
    return box_distance(p, param(w).xyz);
}

fn sd_round_box(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    return box_distance(p, c.xyz - vec3f(c.w)) - c.w;
}

fn box_frame_arm(a: vec3f) -> f32 {
    return length(max(a, vec3f(0.0))) + min(max(a.x, max(a.y, a.z)), 0.0);
}

fn sd_box_frame(p0: vec3f, w: u32) -> f32 {
    let c = param(w);
    let p = abs(p0) - c.xyz;
    let q = abs(p + vec3f(c.w)) - vec3f(c.w);
    return min(min(box_frame_arm(vec3f(p.x, q.y, q.z)), box_frame_arm(vec3f(q.x, p.y, q.z))),
               box_frame_arm(vec3f(q.x, q.y, p.z)));
}

fn sd_torus(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    return length(vec2f(length(p.xz) - c.x, p.y)) - c.y;
}

fn sd_capped_torus(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    let ra = c.x;
    let rb = c.y;
    let sc = c.zw;
    let px = abs(p.x);
    var k: f32;
    if (sc.y * px > sc.x * p.y) {
        k = px * sc.x + p.y * sc.y;
    } else {
        k = length(vec2f(px, p.y));
    }
    return sqrt(max(dot(p, p) + ra * ra - 2.0 * ra * k, 0.0)) - rb;
}

fn sd_capsule(p: vec3f, w: u32) -> f32 {
    let c0 = param(w);
    let c1 = param(w + 1u);
    let pa = p - c0.xyz;
    return length(pa - c1.xyz * clamp(dot(pa, c1.xyz), 0.0, c1.w)) - c0.w;
}

fn sd_vertical_capsule(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    return length(vec3f(p.x, p.y - clamp(p.y, -c.x, c.x), p.z)) - c.y;
}

fn sd_cylinder(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    return rect_outside(abs(vec2f(length(p.xz), p.y)) - vec2f(c.y, c.x));
}

fn sd_rounded_cylinder(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    return rect_outside(vec2f(length(p.xz) - c.y + c.z, abs(p.y) - c.x + c.z)) - c.z;
}

fn sd_ellipsoid(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    let a = max(abs(p.x), max(abs(p.y), abs(p.z)));
    if (a == 0.0) {
        return -c.w;
    }
    let u = p / a * c.xyz;
    let su = max(abs(u.x), max(abs(u.y), abs(u.z)));
    let uh = u / su;
    let wv = uh * c.xyz;
    let sw = max(abs(wv.x), max(abs(wv.y), abs(wv.z)));
    let lu = length(uh);
    return lu * (a * su * lu - c.w) / (sw * length(wv / sw));
}

// (-cos 30°, sin 30°, tan 30°). A module-scope constant: a function-scope `let` of a
// constant vector trips naga 30's override processing (ExpressionAlreadyInScope).
const HEX_K: vec3f = vec3f(-0.8660254037844386, 0.5, 0.5773502691896258);

fn sd_hex_prism(p0: vec3f, w: u32) -> f32 {
    let c = param(w);
    let h = c.x;
    let k = HEX_K;
    let p = abs(p0);
    let m = 2.0 * min(dot(k.xy, p.xy), 0.0);
    let px = p.x - m * k.x;
    let py = p.y - m * k.y;
    let d = vec2f(length(vec2f(px - clamp(px, -k.z * h, k.z * h), py - h)) * sign(py - h), p.z - c.y);
    return rect_outside(d);
}

fn sd_tri_prism(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    let q = abs(p);
    return max(q.z - c.y, max(q.x * 0.8660254037844386 + p.y * 0.5, -p.y) - c.x * 0.5);
}

fn sd_cone(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    let qv = vec2f(c.x, -c.y);
    let v = vec2f(length(p.xz), p.y);
    let a = v - qv * clamp(dot(v, qv) / dot(qv, qv), 0.0, 1.0);
    let b = v - vec2f(qv.x * clamp(v.x / qv.x, 0.0, 1.0), qv.y);
    let k = sign(qv.y);
    let d = min(dot(a, a), dot(b, b));
    let s = max(k * (v.x * qv.y - v.y * qv.x), k * (v.y - qv.y));
    return sqrt(d) * sign(s);
}

fn sd_capped_cone(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    let h = c.x;
    let r1 = c.y;
    let r2 = c.z;
    let q = vec2f(length(p.xz), p.y);
    let k1 = vec2f(r2, h);
    let k2 = vec2f(r2 - r1, 2.0 * h);
    var rr = r2;
    if (q.y < 0.0) {
        rr = r1;
    }
    let ca = vec2f(q.x - min(q.x, rr), abs(q.y) - h);
    let cb = q - k1 + k2 * clamp(dot(k1 - q, k2) / dot(k2, k2), 0.0, 1.0);
    var s = 1.0;
    if (cb.x < 0.0 && ca.y < 0.0) {
        s = -1.0;
    }
    return s * sqrt(min(dot(ca, ca), dot(cb, cb)));
}

fn sd_plane(p: vec3f, w: u32) -> f32 {
    let c = param(w);
    return dot(p, c.xyz) + c.w;
}
