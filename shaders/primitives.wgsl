// Primitive distance functions: a translation of `src/cpu/sdf.rs`, which is canonical.
// `w` is the word index of the primitive's packed parameters in `tape`.

fn param(w: u32) -> vec4f {
    return bitcast<vec4f>(tape[w]);
}

fn sd_box(p: vec3f, b: vec3f) -> f32 {
    let q = abs(p) - b;
    return length(max(q, vec3f(0.0))) + min(max(q.x, max(q.y, q.z)), 0.0);
}

fn rect_outside(d: vec2f) -> f32 {
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2f(0.0)));
}

fn box_frame_arm(a: vec3f) -> f32 {
    return length(max(a, vec3f(0.0))) + min(max(a.x, max(a.y, a.z)), 0.0);
}

fn sd_box_frame(p0: vec3f, b: vec3f, e: f32) -> f32 {
    let p = abs(p0) - b;
    let q = abs(p + vec3f(e)) - vec3f(e);
    return min(min(box_frame_arm(vec3f(p.x, q.y, q.z)), box_frame_arm(vec3f(q.x, p.y, q.z))),
               box_frame_arm(vec3f(q.x, q.y, p.z)));
}

fn sd_capped_torus(p: vec3f, c: vec4f) -> f32 {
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
    let ba = c1.xyz - c0.xyz;
    let bb = dot(ba, ba);
    var h = 0.0;
    if (bb > 0.0) {
        h = clamp(dot(pa, ba) / bb, 0.0, 1.0);
    }
    return length(pa - ba * h) - c0.w;
}

fn sd_ellipsoid(p: vec3f, r: vec3f) -> f32 {
    let k0 = length(p / r);
    let k1 = length(p / (r * r));
    if (k1 > 0.0) {
        return k0 * (k0 - 1.0) / k1;
    }
    return -min(r.x, min(r.y, r.z));
}

// (-cos 30°, sin 30°, tan 30°). A module-scope constant: a function-scope `let` of a
// constant vector trips naga 30's override processing (ExpressionAlreadyInScope).
const HEX_K: vec3f = vec3f(-0.8660254037844386, 0.5, 0.5773502691896258);

fn sd_hex_prism(p0: vec3f, h: f32, len: f32) -> f32 {
    let k = HEX_K;
    let p = abs(p0);
    let m = 2.0 * min(dot(k.xy, p.xy), 0.0);
    let px = p.x - m * k.x;
    let py = p.y - m * k.y;
    let d = vec2f(length(vec2f(px - clamp(px, -k.z * h, k.z * h), py - h)) * sign(py - h), p.z - len);
    return rect_outside(d);
}

fn sd_tri_prism(p: vec3f, r: f32, len: f32) -> f32 {
    let q = abs(p);
    return max(q.z - len, max(q.x * 0.8660254037844386 + p.y * 0.5, -p.y) - r * 0.5);
}

fn sd_cone(p: vec3f, r: f32, h: f32) -> f32 {
    let qv = vec2f(r, -h);
    let w = vec2f(length(p.xz), p.y);
    let a = w - qv * clamp(dot(w, qv) / dot(qv, qv), 0.0, 1.0);
    let b = w - vec2f(qv.x * clamp(w.x / qv.x, 0.0, 1.0), qv.y);
    let k = sign(qv.y);
    let d = min(dot(a, a), dot(b, b));
    let s = max(k * (w.x * qv.y - w.y * qv.x), k * (w.y - qv.y));
    return sqrt(d) * sign(s);
}

fn sd_capped_cone(p: vec3f, h: f32, r1: f32, r2: f32) -> f32 {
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

// The distance to primitive `op` with parameters at word `w`, in its local frame.
fn primitive_distance(op: u32, p: vec3f, w: u32) -> f32 {
    let c = param(w);
    switch op {
        case OP_SPHERE: { return length(p) - c.x; }
        case OP_BOX: { return sd_box(p, c.xyz); }
        case OP_ROUND_BOX: { return sd_box(p, c.xyz - vec3f(c.w)) - c.w; }
        case OP_BOX_FRAME: { return sd_box_frame(p, c.xyz, c.w); }
        case OP_TORUS: { return length(vec2f(length(p.xz) - c.x, p.y)) - c.y; }
        case OP_CAPPED_TORUS: { return sd_capped_torus(p, c); }
        case OP_CAPSULE: { return sd_capsule(p, w); }
        case OP_VERTICAL_CAPSULE: { return length(vec3f(p.x, p.y - clamp(p.y, -c.x, c.x), p.z)) - c.y; }
        case OP_CYLINDER: { return rect_outside(abs(vec2f(length(p.xz), p.y)) - vec2f(c.y, c.x)); }
        case OP_ROUNDED_CYLINDER: {
            return rect_outside(vec2f(length(p.xz) - c.y + c.z, abs(p.y) - c.x + c.z)) - c.z;
        }
        case OP_ELLIPSOID: { return sd_ellipsoid(p, c.xyz); }
        case OP_HEX_PRISM: { return sd_hex_prism(p, c.x, c.y); }
        case OP_TRI_PRISM: { return sd_tri_prism(p, c.x, c.y); }
        case OP_CONE: { return sd_cone(p, c.x, c.y); }
        case OP_CAPPED_CONE: { return sd_capped_cone(p, c.x, c.y, c.z); }
        case OP_PLANE: { return dot(p, c.xyz) + c.w; }
        default: { return 0.0; }
    }
}
