//! Helpers shared by the integration tests.

#![allow(dead_code)]

pub mod shapes;

use sdfmarch::Frame;
use sdfmarch::gpu::Renderer;
use sdfmarch::scene::SmoothKernel;

/// A headless renderer, or `None` (with the reason printed) when there is no adapter.
/// With `SDFMARCH_REQUIRE_GPU=1` (as in CI) a missing adapter fails the test instead.
pub fn renderer() -> Option<Renderer> {
    match Renderer::headless() {
        Ok(r) => Some(r),
        Err(e) => {
            if std::env::var("SDFMARCH_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("SDFMARCH_REQUIRE_GPU=1 but no GPU renderer: {e}");
            }
            eprintln!("skipping GPU test: {e}");
            None
        }
    }
}

/// How closely two frames agree.
#[derive(Debug)]
pub struct Agreement {
    /// Fraction of pixels on which hit/miss agree.
    pub mask: f64,
    /// Largest relative depth difference where both hit, over all but the worst 0.1% of
    /// the pixels: whether a ray crosses a surface it grazes or passes it within the pixel
    /// cone is a discrete decision like hit/miss, and as for hit/miss, rounding may flip
    /// it on pixels that lie within rounding of the boundary, moving the depth from the
    /// crossing to the cone's contact.
    pub depth_rel: f64,
    /// Largest per-channel colour difference (0-255) over all pixels.
    pub color_max: u8,
    /// Fraction of pixels whose largest channel difference exceeds `color_tol`.
    pub color_over: f64,
}

/// Compares `a` against `b`; `color_tol` is the per-channel tolerance counted in
/// [`Agreement::color_over`].
pub fn agreement(a: &Frame, b: &Frame, color_tol: u8) -> Agreement {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let n = a.depth.len();
    let mut mask = 0usize;
    let mut rel = Vec::new();
    for (&da, &db) in a.depth.iter().zip(&b.depth) {
        assert!(!da.is_nan() && !db.is_nan(), "NaN depth");
        if da.is_finite() == db.is_finite() {
            mask += 1;
        }
        if da.is_finite() && db.is_finite() {
            rel.push(((da - db).abs() / da.abs().max(1e-6)) as f64);
        }
    }
    rel.sort_by(f64::total_cmp);
    let depth_rel = rel.iter().rev().nth(n / 1000).copied().unwrap_or(0.0);
    let mut color_max = 0u8;
    let mut over = 0usize;
    for (pa, pb) in a.color.pixels().zip(b.color.pixels()) {
        let m = (0..3).map(|c| pa.0[c].abs_diff(pb.0[c])).max().unwrap_or(0);
        color_max = color_max.max(m);
        if m > color_tol {
            over += 1;
        }
    }
    Agreement { mask: mask as f64 / n as f64, depth_rel, color_max, color_over: over as f64 / n as f64 }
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
    }
}

/// Asserts that a culled frame agrees with the unculled one, as issue 4 asks: hit/miss
/// on 99.99% of pixels, and depth within 1e-4 relative on every pixel that both hit.
/// Prunes and object culling are exact, but tile lists and ray clipping change the step
/// sequence (a ray marches on the minimum over the objects it can reach); the march's
/// lattice makes both find the same contact anyway.
pub fn assert_cull_agrees(name: &str, culled: &Frame, unculled: &Frame) {
    let n = culled.depth.len();
    let pairs = || culled.depth.iter().zip(&unculled.depth);
    let mismatched = pairs().filter(|(x, y)| x.is_finite() != y.is_finite()).count();
    assert!(mismatched as f64 <= 1e-4 * n as f64, "{name}: {mismatched} of {n} pixels differ in hit/miss");
    let apart = pairs().filter(|(x, y)| x.is_finite() && y.is_finite() && ((*x - *y) / *y).abs() > 1e-4).count();
    assert_eq!(apart, 0, "{name}: {apart} of {n} pixels differ in depth by more than 1e-4");
}
