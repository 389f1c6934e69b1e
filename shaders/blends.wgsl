// Blend kernels: a translation of `smooth_min` and `blend` in `src/field/blends.rs`.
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

// Each operation is `fn blend_<name>(a, b, k, kernel) -> vec2f`; the assembler generates
// the dispatch over the operations a scene uses (`blend`).

fn blend_union(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    return vec2f(min(a, b), pick(a <= b));
}

fn blend_intersection(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    return vec2f(max(a, b), pick(a >= b));
}

fn blend_subtraction(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    return vec2f(max(a, -b), pick(a >= -b));
}

fn blend_xor(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    return vec2f(max(min(a, b), -max(a, b)), pick(abs(a) <= abs(b)));
}

fn blend_smooth_union(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    return smooth_min(a, b, k, kernel);
}

fn blend_smooth_intersection(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    let r = smooth_min(-a, -b, k, kernel);
    return vec2f(-r.x, r.y);
}

fn blend_smooth_subtraction(a: f32, b: f32, k: f32, kernel: u32) -> vec2f {
    let r = smooth_min(-a, b, k, kernel);
    return vec2f(-r.x, r.y);
}
