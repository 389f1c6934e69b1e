//! The naive oracle of a scene: its hierarchy evaluated recursively in f64, written here
//! (transforms through `Transform::to_daffine().inverse()`, blends as min/max and Quilez's
//! kernels, modifiers by their formulas, those that move points as the minimum over every
//! copy they make, warps by their bounds' definition, primitives by `reference`).

use glam::DVec3;
use sdfmarch::scene::{Blend, BlendOp, Bounds, Modifier, NodeId, NodeKind, Scene};

use super::quilez_smin;
use super::reference::reference_at;

/// Blends written out: min/max for the hard ones, Quilez's normalised kernels for the smooth.
pub fn blend_ref(blend: &Blend, a: f64, b: f64) -> f64 {
    let k = blend.k as f64;
    let smin = |a: f64, b: f64| if k == 0.0 { a.min(b) } else { quilez_smin(a, b, k, blend.kernel) };
    match blend.op {
        BlendOp::Union => a.min(b),
        BlendOp::Intersection => a.max(b),
        BlendOp::Subtraction => a.max(-b),
        BlendOp::Xor => a.min(b).max(-a.max(b)),
        BlendOp::SmoothUnion => smin(a, b),
        BlendOp::SmoothIntersection => -smin(-a, -b),
        BlendOp::SmoothSubtraction => -smin(-a, b),
        other => unimplemented!("no reference blend for {other:?}"),
    }
}

/// A node's distance at `p` in its parent's frame: undo the node's own transform, evaluate
/// (children in this node's frame), and rescale the local distance to the parent's units.
pub fn node_ref(scene: &Scene, id: NodeId, p: DVec3) -> f64 {
    let node = &scene.nodes()[id.index()];
    let local = node.transform.to_daffine().inverse().transform_point3(p);
    let d = match node.kind {
        NodeKind::Primitive { shape, .. } => reference_at(&shape, local),
        // A shape minus itself, or xor itself, is empty: `+inf`, whose blends with `x` are
        // `x` or `+inf`.
        NodeKind::Blend { blend, a, b }
            if matches!(blend.op, BlendOp::Subtraction | BlendOp::SmoothSubtraction | BlendOp::Xor)
                && same_geometry(scene, a, b) =>
        {
            f64::INFINITY
        }
        NodeKind::Blend { blend, a, b } => blend_ref(&blend, node_ref(scene, a, local), node_ref(scene, b, local)),
        NodeKind::Modifier { modifier, child } => {
            let child_at = |q: DVec3| node_ref(scene, child, q);
            match modifier {
                Modifier::Round { radius } => child_at(local) - radius as f64,
                Modifier::Onion { thickness } => child_at(local).abs() - thickness as f64,
                Modifier::Twist { .. } | Modifier::Bend { .. } | Modifier::Displace { .. } => {
                    warp_ref(&modifier, scene.node_bounds()[child.index()], local, child_at)
                }
                _ => copies(&modifier, local, scene.node_bounds()[child.index()])
                    .into_iter()
                    .map(child_at)
                    .fold(f64::INFINITY, f64::min),
            }
        }
        other => unimplemented!("no reference for {other:?}"),
    };
    d * node.transform.scale as f64
}

/// A warp's value at `p` in its frame, from its definition (`docs/architecture.md`,
/// Warps): the child at the turned point (a twist turns about y by `rate y`, a bend about
/// z by `rate x`, by the right hand), its value `v` bounded by `2 |v| / (a + sqrt(a^2 + 2 k |v|))` with
/// `a = 1 + k r` at the distance `r` from the turn's axis and `k` the rate's size, or the
/// child's value plus the displacement over `1 + amplitude frequency`; and at least the
/// distance to the sphere that holds the warped surface, from the child's bounds `b`
/// (`+inf` where the child is empty).
pub fn warp_ref(modifier: &Modifier, b: Bounds, p: DVec3, child_at: impl Fn(DVec3) -> f64) -> f64 {
    // A warp of nothing is nothing.
    if b.is_empty() {
        return f64::INFINITY;
    }
    let turned = |k: f64, axis_distance: f64, q: DVec3| {
        let v = child_at(q);
        let a = 1.0 + k.abs() * axis_distance;
        (2.0 * v.abs() / (a + (a * a + 2.0 * k.abs() * v.abs()).sqrt())).copysign(v)
    };
    let (bound, centre, radius) = match *modifier {
        Modifier::Twist { rate } => {
            let (s, c) = (rate as f64 * p.y).sin_cos();
            let q = DVec3::new(c * p.x + s * p.z, p.y, c * p.z - s * p.x);
            (turned(rate as f64, p.x.hypot(p.z), q), DVec3::new(0.0, b.center.y, 0.0), b.center.x.hypot(b.center.z))
        }
        Modifier::Bend { rate } => {
            let (s, c) = (rate as f64 * p.x).sin_cos();
            let q = DVec3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
            (turned(rate as f64, p.x.hypot(p.y), q), DVec3::new(0.0, 0.0, b.center.z), b.center.x.hypot(b.center.y))
        }
        Modifier::Displace { amplitude, frequency } => {
            let (a, f) = (amplitude as f64, frequency as f64);
            let wave = (f * p.x).sin() * (f * p.y).sin() * (f * p.z).sin();
            ((child_at(p) + a * wave) / (1.0 + a * f), b.center, a * b.stretch)
        }
        other => unimplemented!("{other:?} is no warp"),
    };
    bound.max((p - centre).length() - b.radius - radius)
}

/// Every copy's point for `p` of a modifier that moves points, brute force: for each copy,
/// where `p` lies in the child's frame placed as that copy. Along an axis repeated without
/// end, every copy whose cell lies within the child's reach (its bounds `child`, from its
/// frame's origin) of the point, and one more either way.
pub fn copies(modifier: &Modifier, p: DVec3, child: Bounds) -> Vec<DVec3> {
    match *modifier {
        Modifier::Mirror { axes } => (0..8u32)
            .filter(|m| (0..3).all(|a| axes[a] || m & (1 << a) == 0))
            .map(|m| DVec3::from_array(std::array::from_fn(|a| if m & (1 << a) != 0 { -p[a] } else { p[a] })))
            .collect(),
        Modifier::Repeat { spacing, counts } => {
            // The indices along each axis, from the grid's middle.
            let reach = child.center.length() + child.radius;
            let indices = |a: usize| -> Vec<f64> {
                let s = spacing[a] as f64;
                match counts[a] {
                    0 => {
                        let (own, cells) = ((p[a] / s).round(), (reach / s).ceil() + 1.0);
                        (-(cells as i64)..=cells as i64).map(|d| own + d as f64).collect()
                    }
                    n => (0..n).map(|i| i as f64 - (n as f64 - 1.0) / 2.0).collect(),
                }
            };
            let (xs, ys, zs) = (indices(0), indices(1), indices(2));
            let mut out = Vec::new();
            for &k in &zs {
                for &j in &ys {
                    for &i in &xs {
                        out.push(p - DVec3::new(i, j, k) * spacing.as_dvec3());
                    }
                }
            }
            out
        }
        Modifier::Polar { count } => (0..count)
            .map(|k| {
                // Copy k is the child turned by k / count of a turn about y, from x
                // towards z: the point turned back.
                let (s, c) = (std::f64::consts::TAU * k as f64 / count as f64).sin_cos();
                DVec3::new(c * p.x + s * p.z, p.y, c * p.z - s * p.x)
            })
            .collect(),
        Modifier::Elongate { extent } => vec![p - p.clamp(-extent.as_dvec3(), extent.as_dvec3())],
        other => unimplemented!("{other:?} moves no point"),
    }
}

/// Whether two nodes are the same shape in their parent's frame: the same transforms and,
/// recursively, the same primitives or blends.
pub fn same_geometry(scene: &Scene, a: NodeId, b: NodeId) -> bool {
    let (na, nb) = (&scene.nodes()[a.index()], &scene.nodes()[b.index()]);
    a == b
        || na.transform == nb.transform
            && match (na.kind, nb.kind) {
                (NodeKind::Primitive { shape: x, .. }, NodeKind::Primitive { shape: y, .. }) => x == y,
                (NodeKind::Blend { blend: x, a: xa, b: xb }, NodeKind::Blend { blend: y, a: ya, b: yb }) => {
                    x == y && same_geometry(scene, xa, ya) && same_geometry(scene, xb, yb)
                }
                (NodeKind::Modifier { modifier: x, child: xc }, NodeKind::Modifier { modifier: y, child: yc }) => {
                    x == y && same_geometry(scene, xc, yc)
                }
                _ => false,
            }
}

/// The scene's distance: the union of its roots.
pub fn scene_ref(scene: &Scene, p: DVec3) -> f64 {
    scene.roots().iter().map(|&r| node_ref(scene, r, p)).fold(f64::INFINITY, f64::min)
}
