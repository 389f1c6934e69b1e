//! The naive oracle of a scene: its hierarchy evaluated recursively in f64, written here
//! (transforms through `Transform::to_daffine().inverse()`, blends as min/max and Quilez's
//! kernels, modifiers by their formulas, those that move points as the minimum over every
//! copy they make, primitives by `reference`).

use glam::DVec3;
use sdfmarch::scene::{Blend, BlendOp, Modifier, NodeId, NodeKind, Scene};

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
                _ => copies(&modifier, local).into_iter().map(child_at).fold(f64::INFINITY, f64::min),
            }
        }
        other => unimplemented!("no reference for {other:?}"),
    };
    d * node.transform.scale as f64
}

/// Every copy's point for `p` of a modifier that moves points, brute force: for each copy,
/// where `p` lies in the child's frame placed as that copy.
pub fn copies(modifier: &Modifier, p: DVec3) -> Vec<DVec3> {
    match *modifier {
        Modifier::Mirror { axes } => (0..8u32)
            .filter(|m| (0..3).all(|a| axes[a] || m & (1 << a) == 0))
            .map(|m| DVec3::from_array(std::array::from_fn(|a| if m & (1 << a) != 0 { -p[a] } else { p[a] })))
            .collect(),
        Modifier::Repeat { spacing, counts } => {
            let mut out = Vec::new();
            for k in 0..counts[2] {
                for j in 0..counts[1] {
                    for i in 0..counts[0] {
                        let at = DVec3::new(i as f64, j as f64, k as f64)
                            - DVec3::from_array(counts.map(|n| (n as f64 - 1.0) / 2.0));
                        out.push(p - at * spacing.as_dvec3());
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
