//! The stability suite: degenerate and extreme scenes, each rendered on the CPU in f32 and
//! f64 and on the GPU (whatever adapter wgpu finds; lavapipe in CI), at small sizes.
//!
//! Every render is checked for:
//! - sanity: no NaN depth, depth finite and non-negative on a hit and `+inf` on a miss;
//!   unit normals on hits and zero normals on misses; the exact background colour on a
//!   miss (within one 8-bit step on the GPU, whose `pow` rounds differently);
//! - completeness, on the GPU: the targets, the surface plane included, are filled with
//!   poison (alpha 4, NaN depth and normals) before the dispatch, and no poison may
//!   survive it.
//!
//! Agreement. `ROUNDING` is the bound of `tests/suite/common/agree.rs`, justified there: the f32 and GPU
//! paths run the f64 reference's algorithm step for step, so where the f64 field is well
//! conditioned they differ from it only by rounding, and discrete decisions (hit or not,
//! shadowed or not) flip only on a vanishing set of pixels. A case that breaks that bound
//! has an f32 conditioning problem, which is what this suite is for.
//!
//! Independent oracles where the geometry allows: closed-form ray hits (`Shape`) along
//! rays built from the conventions (`common::rays`, not `Camera::ray`). A ray stops where
//! the distance first falls under `tol(t) = epsilon * (cone * t + flat)`, a perspective
//! ray's `cone` the centre pixel's times `cos^2` of its angle to the axis;
//! for an exact convex shape sphere tracing never passes the surface, and a point `delta`
//! before a hit of incidence cosine `c` is at least `delta * c` away, so
//! `0 <= t* - depth <= tol(t*) / c` (`harness::assert_closed_form`). Pixels whose ray passes
//! within twice the tolerance of a silhouette it misses, or of another surface before
//! its hit, are ambiguous and skipped; each check requires most pixels to be decided.

use crate::common;
mod geometry;
mod harness;
mod modifiers;
mod trees;

use common::agree::{ROUNDING, assert_agree};
use common::settings;
use glam::Vec3;
use harness::{assert_match_f64, box_and_sphere, case, hit_band, render_views};
use sdfmarch::scene::{Blend, BlendOp, Camera, RenderSettings, SmoothKernel};

/// k = 0, 1e-12 and 1e-6 give the hard blend's picture, per path, for every smooth
/// operation and kernel: the bound is ROUNDING, since the two fields differ by at most
/// `k` (under 1e-6, far below the hit tolerance of about 1e-2 here).
#[test]
fn tiny_blend_radius_is_the_hard_blend() {
    let camera = Camera::perspective_degrees(Vec3::new(2.2, 1.8, 3.0), Vec3::ZERO, 40.0);
    let hard_of = |op| match op {
        BlendOp::SmoothUnion => BlendOp::Union,
        BlendOp::SmoothIntersection => BlendOp::Intersection,
        _ => BlendOp::Subtraction,
    };
    for op in [BlendOp::SmoothUnion, BlendOp::SmoothIntersection, BlendOp::SmoothSubtraction] {
        let hard = render_views(&case(op.name(), &box_and_sphere(Blend::new(hard_of(op), 0.0)), camera, settings(48)));
        for &kernel in SmoothKernel::ALL {
            for k in [0.0, 1e-12, 1e-6] {
                let name = format!("{} {} k={k:e}", op.name(), kernel.name());
                let c = case(&name, &box_and_sphere(Blend::new(op, k).with_kernel(kernel)), camera, settings(48));
                let v = render_views(&c);
                assert_match_f64(&c, &v, ROUNDING);
                for ((path, a), (_, b)) in v.all().into_iter().zip(hard.all()) {
                    assert_agree(&format!("{name} [{path} vs hard]"), a, b, ROUNDING);
                }
            }
        }
    }
}

/// k = 1e3 around objects of size 1: the blob is a sphere-like shape of radius about
/// 1e3; every path stays finite and agrees with f64 to the hit band (`harness::hit_band`):
/// the blend's f32 terms are of size k, and on about 1% of the pixels, where the blob's
/// field falls slowly towards its silhouette, the f32 and f64 refinements settle their
/// contacts apart within it.
#[test]
fn huge_blend_radius_stays_finite() {
    for &kernel in SmoothKernel::ALL {
        for op in [BlendOp::SmoothUnion, BlendOp::SmoothIntersection, BlendOp::SmoothSubtraction] {
            let name = format!("{} {} k=1e3", op.name(), kernel.name());
            let camera = Camera::perspective_degrees(Vec3::new(2200.0, 1800.0, 3000.0), Vec3::ZERO, 40.0);
            let s = RenderSettings { max_distance: 1e4, ..settings(48) };
            let c = case(&name, &box_and_sphere(Blend::new(op, 1e3).with_kernel(kernel)), camera, s);
            let v = render_views(&c);
            assert_match_f64(&c, &v, hit_band(&c));
        }
    }
}
