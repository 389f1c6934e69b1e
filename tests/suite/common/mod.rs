//! Helpers shared by the integration tests. Each test binary uses some of them.

#![allow(dead_code)]

pub mod agree;
pub mod gpu;
pub mod models;
pub mod naive;
pub mod peers;
pub mod rays;
pub mod reference;
pub mod scenes;
pub mod shapes;

use sdfmarch::scene::{Blend, BlendOp, RenderSettings, SmoothKernel};

/// The default settings at `size` x `size` pixels.
pub fn settings(size: u32) -> RenderSettings {
    RenderSettings { width: size, height: size, ..RenderSettings::default() }
}

/// `op` with thickness `k` and `kernel` where it is smooth; a hard `op` has neither.
pub fn blend(op: BlendOp, k: f32, kernel: SmoothKernel) -> Blend {
    if op.is_smooth() { Blend::new(op, k).with_kernel(kernel) } else { Blend::new(op, 0.0) }
}

/// xorshift64*: a deterministic, dependency-free source of test inputs.
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Uniform in `[lo, hi)`, as `f32`.
    pub fn f32(&mut self, lo: f64, hi: f64) -> f32 {
        self.range(lo, hi) as f32
    }
    /// Uniform in the cube of half-size `half` around the origin.
    pub fn dvec(&mut self, half: f64) -> glam::DVec3 {
        glam::DVec3::new(self.range(-half, half), self.range(-half, half), self.range(-half, half))
    }
    /// Uniform in the cube of half-size `half` around `c`.
    pub fn point(&mut self, c: [f64; 3], half: f64) -> [f64; 3] {
        [c[0] + self.range(-half, half), c[1] + self.range(-half, half), c[2] + self.range(-half, half)]
    }
}

/// Quilez's normalised smooth minimum, written fresh: `k` is the thickness whatever the kernel.
pub fn quilez_smin(a: f64, b: f64, k: f64, kernel: SmoothKernel) -> f64 {
    match kernel {
        SmoothKernel::Quadratic => {
            let h = (4.0 * k - (a - b).abs()).max(0.0) / (4.0 * k);
            a.min(b) - h * h * k
        }
        SmoothKernel::Cubic => {
            let h = (6.0 * k - (a - b).abs()).max(0.0) / (6.0 * k);
            a.min(b) - h * h * h * k
        }
        SmoothKernel::Exponential => -k * ((-a / k).exp2() + (-b / k).exp2()).log2(),
        other => unimplemented!("no reference kernel for {other:?}"),
    }
}
