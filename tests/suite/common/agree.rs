//! How closely two frames agree, and the bounds the tests hold them to.

use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::Sample;

/// How closely a frame must agree with another.
#[derive(Clone, Copy, Debug)]
pub struct Bound {
    /// Least fraction of pixels whose hit/miss agree.
    pub mask: f64,
    /// Largest relative depth difference where both hit (see [`Agreement::depth_rel`]).
    pub depth_rel: f64,
    /// Per-channel colour tolerance (0-255)...
    pub color_tol: u8,
    /// ...and the largest fraction of pixels allowed over it.
    pub color_frac: f64,
    /// Largest fraction of the pixels where both frames hit one point whose normals are
    /// more than [`NORMAL_TOL`] apart or whose materials differ, where both frames carry
    /// them.
    pub surface_frac: f64,
}

/// The angle, in radians, past which two normals of one pixel count as different: ten
/// times the f32 rounding of a four-tap gradient at the taps the tracer takes.
pub const NORMAL_TOL: f64 = 1e-2;

/// The relative depth difference under which two hits are one point, for comparing their
/// normals: ten times the f32 rounding of a march's few hundred steps.
pub const SAME_POINT: f32 = 1e-5;

/// Differences of rounding alone, between two paths that run the same algorithm step for
/// step: the GPU kernel and the f32 CPU reference, or either and the f64 one where the
/// field is well conditioned.
///
/// Depth: a hit settles where the field crosses zero. In f32 the field at a point is off
/// by a few units of `2^-24 |p|` per operation, from the point's coordinates and from each
/// operation after them: under `32 * 2^-24 * max(|p|, t)` for the deepest tapes here. The
/// crossing moves by that over the incidence cosine `c`, so for `c >= 0.1` and the test
/// views' `|p| / t <= 4` a depth moves by under `320 * 2^-24 * 4 = 7.6e-5` relative: hence
/// `1e-4`. Where a ray grazes (`c < 0.1`) the paths may decide differently whether it
/// crosses the surface or stops at its cone's contact, a discrete decision like hit/miss;
/// those pixels, at most `1 - mask` of them, are not held to the bound
/// ([`Agreement::depth_rel`]).
///
/// GPU `sqrt`, `pow`, `exp2` and fused multiply-adds round differently from Rust's by a
/// few ulp. Shading then moves by under one 8-bit colour step, except where a value sits
/// on a rounding boundary (hence 2/255, not 0). Discrete decisions (does this step fall
/// under the hit tolerance? does this shadow ray stop?) flip only where a value lies
/// within rounding of its threshold, a vanishing set of pixels: hence 99.9% agreement on
/// hit/miss masks, on colour and on normals and materials.
pub const ROUNDING: Bound =
    Bound { mask: 0.999, depth_rel: 1e-4, color_tol: 2, color_frac: 0.001, surface_frac: 0.001 };

/// How closely two frames agree.
#[derive(Debug)]
pub struct Agreement {
    /// Fraction of pixels on which hit/miss agree.
    pub mask: f64,
    /// Largest relative depth difference where both hit, over all but the worst `0.1%` of
    /// the pixels (the `1 - mask` of [`ROUNDING`]) and as many more as either frame has
    /// rays that ran out of steps: whether a ray crosses a surface it grazes or passes it
    /// within the pixel cone is a discrete decision like hit/miss, and as for hit/miss,
    /// rounding may flip it on pixels that lie within rounding of the boundary, moving the
    /// depth from the crossing to the cone's contact; and a ray out of steps extrapolates
    /// its depth from its last two steps (`RenderStats::out_of_steps`), dividing their
    /// values' rounding by their small difference.
    pub depth_rel: f64,
    /// Largest per-channel colour difference (0-255) over all pixels.
    pub color_max: u8,
    /// Fraction of pixels whose largest channel difference exceeds `color_tol`.
    pub color_over: f64,
    /// Fraction of pixels, both hitting one point, whose normals are more than
    /// [`NORMAL_TOL`] apart or whose materials differ, each where both frames carry them.
    pub surface_over: f64,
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
    let spared = n / 1000 + a.stats.out_of_steps.max(b.stats.out_of_steps) as usize;
    let depth_rel = rel.iter().rev().nth(spared).copied().unwrap_or(0.0);
    let mut color_max = 0u8;
    let mut over = 0usize;
    for (pa, pb) in a.color.pixels().zip(b.color.pixels()) {
        let m = (0..3).map(|c| pa.0[c].abs_diff(pb.0[c])).max().unwrap_or(0);
        color_max = color_max.max(m);
        if m > color_tol {
            over += 1;
        }
    }
    let surface_over = surface_disagreement(a, b) as f64 / n as f64;
    Agreement { mask: mask as f64 / n as f64, depth_rel, color_max, color_over: over as f64 / n as f64, surface_over }
}

/// The pixels whose normals are more than [`NORMAL_TOL`] apart or whose materials
/// differ, among those where both frames hit the same point: depths within
/// [`SAME_POINT`] relative, and not at the eye (a ray that starts inside a solid has no
/// surface there, and its gradient, of a distance far from zero, is rounding). Pixels
/// whose depths differ more are the depth comparison's. Normals count where both frames
/// carry them, and materials likewise.
fn surface_disagreement(a: &Frame, b: &Frame) -> usize {
    let (no_normals, no_materials) = (Vec::new(), Vec::new());
    let normals = a.normals.is_some() && b.normals.is_some();
    let materials = a.material_ids.is_some() && b.material_ids.is_some();
    let (na, nb) = (a.normals.as_ref().unwrap_or(&no_normals), b.normals.as_ref().unwrap_or(&no_normals));
    let (ma, mb) = (a.material_ids.as_ref().unwrap_or(&no_materials), b.material_ids.as_ref().unwrap_or(&no_materials));
    let cos = NORMAL_TOL.cos();
    let same_point = |x: f32, y: f32| x.is_finite() && x > 0.0 && (x - y).abs() <= SAME_POINT * y;
    (0..a.depth.len())
        .filter(|&i| same_point(a.depth[i], b.depth[i]))
        .filter(|&i| {
            let dot = || (0..3).map(|c| na[i][c] as f64 * nb[i][c] as f64).sum::<f64>();
            (normals && dot() < cos) || (materials && ma[i] != mb[i])
        })
        .count()
}

/// Asserts that `a` agrees with `b` within `bound`, and returns how closely.
pub fn assert_agree(what: &str, a: &Frame, b: &Frame, bound: Bound) -> Agreement {
    let g = agreement(a, b, bound.color_tol);
    assert!(g.mask >= bound.mask, "{what}: hit/miss agree on only {:.3}% of pixels ({g:?})", g.mask * 100.0);
    assert!(g.depth_rel <= bound.depth_rel, "{what}: depth differs by {:e} relative ({g:?})", g.depth_rel);
    assert!(
        g.color_over <= bound.color_frac,
        "{what}: {:.3}% of pixels differ by more than {}/255 in colour ({g:?})",
        g.color_over * 100.0,
        bound.color_tol
    );
    assert!(
        g.surface_over <= bound.surface_frac,
        "{what}: {:.3}% of pixels differ in normal or material ({g:?})",
        g.surface_over * 100.0
    );
    assert!(a.depth.iter().all(|d| !d.is_nan()), "{what}: NaN depth");
    g
}

/// Asserts that a culled frame agrees with the unculled one: hit/miss on 99.99% of
/// pixels, and depth within 1e-4 relative on every pixel that both hit. Prunes and object
/// culling are exact and cells within their tolerance ([`tolerance`]), but tile lists and ray clipping change the step sequence (a ray
/// marches on the minimum over the objects it can reach); the march's lattice makes both
/// find the same contact anyway.
pub fn assert_cull_agrees(name: &str, culled: &Frame, unculled: &Frame) {
    let n = culled.depth.len();
    let pairs = || culled.depth.iter().zip(&unculled.depth);
    let mismatched = pairs().filter(|(x, y)| x.is_finite() != y.is_finite()).count();
    assert!(mismatched as f64 <= 1e-4 * n as f64, "{name}: {mismatched} of {n} pixels differ in hit/miss");
    let apart = pairs().filter(|(x, y)| x.is_finite() && y.is_finite() && ((*x - *y) / *y).abs() > 1e-4).count();
    assert_eq!(apart, 0, "{name}: {apart} of {n} pixels differ in depth by more than 1e-4");
}

/// How far a culled value may lie from the unculled one (`docs/architecture.md`,
/// Regions, Tolerance): each object's cells keep its value within its margin, `1e-5`
/// of `|centre| + radius` of its bounding sphere, so the minimum over the objects within
/// the largest; in `f32`, the rounding of a few operations more or less besides.
pub fn tolerance(tape: &Tape) -> f64 {
    tape.objects()
        .iter()
        .filter(|o| !o.bounds.is_infinite())
        .map(|o| 1e-5 * (o.bounds.center.length() + o.bounds.radius))
        .fold(0.0, f64::max)
}

/// Whether `culled` is within `tol` of `full`, and in `f32` within four of its units in
/// the last place more.
pub fn near<T: Into<f64> + Copy>(culled: T, full: T, tol: f64, f32_rounding: bool) -> bool {
    let (a, b) = (culled.into(), full.into());
    let ulps = if f32_rounding { 4.0 * f32::EPSILON as f64 * a.abs().max(b.abs()) } else { 0.0 };
    (a - b).abs() <= tol + ulps
}

/// How far a culled sample's materials' mix (albedo, roughness, metalness) may lie from
/// the unculled one's: the tolerant pruning's share of the mix, `2^-10` (to first order,
/// `docs/architecture.md`, Regions, Tolerance), with room for the second order.
pub const MIX_TOLERANCE: f64 = 1.5 / 1024.0;

/// `culled`'s distance is within `tol` of `full`'s, its mix within [`MIX_TOLERANCE`], and
/// its dominant material the same.
pub fn assert_mix_near<T: Copy + Into<f64> + std::fmt::Debug>(
    culled: &Sample<T>,
    full: &Sample<T>,
    tol: f64,
    f32_rounding: bool,
    what: &str,
) {
    assert!(near(culled.dist, full.dist, tol, f32_rounding), "{what}: {culled:?} against {full:?}");
    let (a, b) = (culled, full);
    let channels = [
        (a.albedo.x, b.albedo.x),
        (a.albedo.y, b.albedo.y),
        (a.albedo.z, b.albedo.z),
        (a.roughness, b.roughness),
        (a.metalness, b.metalness),
    ];
    for (x, y) in channels {
        assert!(near(x, y, MIX_TOLERANCE, f32_rounding), "{what}: {culled:?} against {full:?}");
    }
    assert_eq!(a.material, b.material, "{what}: {culled:?} against {full:?}");
}
