// Blend kernels: a translation of `smooth_min` and `blend` in `src/cpu/sdf.rs`.
// Each returns vec2f(distance, weight of a's material).

fn smooth_min(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    let x = abs(a - b);
    var wa = 0.0;
    if (a <= b) {
        wa = 1.0;
    }
    let hard = vec2f(min(a, b), wa);
    if (kernel == KERNEL_EXPONENTIAL) {
        if (k <= 0.0) {
            return hard;
        }
        let d = min(a, b) - k * log2(1.0 + exp2(-x / k));
        return vec2f(d, 1.0 / (1.0 + exp2((a - b) / k)));
    }
    var scale = 4.0;
    var inv = 0.25;
    if (kernel == KERNEL_CUBIC) {
        scale = 6.0;
        inv = 1.0 / 6.0;
    }
    let s = k * scale;
    if (x >= s) {
        return hard;
    }
    let h = (s - x) / s;
    var hp = h * h;
    if (kernel == KERNEL_CUBIC) {
        hp = hp * h;
    }
    let far = hp * 0.5;
    var w = far;
    if (a < b) {
        w = 1.0 - far;
    }
    return vec2f(min(a, b) - hp * s * inv, w);
}

fn pick(c: bool) -> f32 {
    return select(0.0, 1.0, c);
}

fn blend(op: u32, kernel: u32, k: f32, a: f32, b: f32) -> vec2f {
    switch op {
        case OP_UNION: { return vec2f(min(a, b), pick(a <= b)); }
        case OP_INTERSECTION: { return vec2f(max(a, b), pick(a >= b)); }
        case OP_SUBTRACTION: { return vec2f(max(a, -b), pick(a >= -b)); }
        case OP_XOR: { return vec2f(max(min(a, b), -max(a, b)), pick(abs(a) <= abs(b))); }
        case OP_SMOOTH_UNION: { return smooth_min(a, b, k, kernel); }
        case OP_SMOOTH_INTERSECTION: {
            let r = smooth_min(-a, -b, k, kernel);
            return vec2f(-r.x, r.y);
        }
        case OP_SMOOTH_SUBTRACTION: {
            let r = smooth_min(-a, b, k, kernel);
            return vec2f(-r.x, r.y);
        }
        default: { return vec2f(min(a, b), 1.0); }
    }
}
