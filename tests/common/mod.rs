//! Helpers shared by the GPU tests.

#![allow(dead_code)]

use sdfmarch::Frame;
use sdfmarch::gpu::Renderer;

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
    /// Largest relative depth difference where both hit.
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
    let mut depth_rel = 0f64;
    for (&da, &db) in a.depth.iter().zip(&b.depth) {
        assert!(!da.is_nan() && !db.is_nan(), "NaN depth");
        if da.is_finite() == db.is_finite() {
            mask += 1;
        }
        if da.is_finite() && db.is_finite() {
            depth_rel = depth_rel.max(((da - db).abs() / da.abs().max(1e-6)) as f64);
        }
    }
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
