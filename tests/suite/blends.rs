//! Every blend operation with every smooth kernel, against min/max formulas and Quilez's
//! normalised smooth-minimum written fresh here, and material carrying through blends.

use crate::common;
use common::{Rng, quilez_smin};

use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::blend;
use sdfmarch::cpu::{distance, sample, v3};
use sdfmarch::scene::{Blend, BlendOp, Material, MaterialId, NodeId, Primitive, Scene, SmoothKernel, Transform};
use sdfmarch::{Error, SceneError};

/// Operand pairs: random ones, plus ties, signed zeros, opposites and large magnitudes.
fn operand_pairs(n: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = Rng::new(seed);
    let mut v = vec![
        (0.0, 0.0),
        (0.0, -0.0),
        (-0.0, 0.0),
        (1.0, 1.0),
        (-2.5, -2.5),
        (0.75, -0.75),
        (-1.0, 1.0),
        (1e-300, -1e-300),
        (1e6, 1e6 + 1.0),
        (-1e6, 3.0),
        (1e6, -1e6),
    ];
    for _ in 0..n {
        let a = rng.range(-3.0, 3.0);
        // Half the pairs close together, inside every kernel's support.
        let b = if rng.range(0.0, 1.0) < 0.5 { a + rng.range(-0.5, 0.5) } else { rng.range(-3.0, 3.0) };
        v.push((a, b));
    }
    v
}

fn hard_of(op: BlendOp) -> BlendOp {
    match op {
        BlendOp::SmoothUnion => BlendOp::Union,
        BlendOp::SmoothIntersection => BlendOp::Intersection,
        BlendOp::SmoothSubtraction => BlendOp::Subtraction,
        hard => hard,
    }
}

/// The hard formulas, written out: union `min`, intersection `max`, subtraction `max(a, -b)`,
/// xor `max(min(a, b), -max(a, b))`.
fn hard_formula(op: BlendOp, a: f64, b: f64) -> f64 {
    match hard_of(op) {
        BlendOp::Union => a.min(b),
        BlendOp::Intersection => a.max(b),
        BlendOp::Subtraction => a.max(-b),
        BlendOp::Xor => a.min(b).max(-a.max(b)),
        _ => unreachable!(),
    }
}

/// Hard operations equal their min/max formulas, whatever `k` and kernel they carry.
#[test]
fn hard_ops_match_min_max_formulas() {
    for &op in BlendOp::ALL.iter().filter(|op| !op.is_smooth()) {
        for &kernel in SmoothKernel::ALL {
            for k in [0.0, 0.5, 1e9] {
                for (a, b) in operand_pairs(2000, 1) {
                    let (d, w) = blend::<f64>(op, kernel, k, a, b);
                    assert_eq!(d, hard_formula(op, a, b), "{op:?} k={k} ({a}, {b})");
                    assert!(w == 0.0 || w == 1.0, "{op:?}: hard weight {w}");
                }
            }
        }
    }
}

/// Smooth operations with `k = 0` are bit-identical to the hard operation (distance and weight).
#[test]
fn smooth_with_zero_k_is_bit_identical_to_hard() {
    for &op in BlendOp::ALL.iter().filter(|op| op.is_smooth()) {
        for &kernel in SmoothKernel::ALL {
            for (a, b) in operand_pairs(3000, 2) {
                let (ds, ws) = blend::<f64>(op, kernel, 0.0, a, b);
                let (dh, wh) = blend::<f64>(hard_of(op), kernel, 0.0, a, b);
                assert_eq!((ds.to_bits(), ws.to_bits()), (dh.to_bits(), wh.to_bits()), "{op:?} {kernel:?} ({a}, {b})");
                let (ds, _) = blend::<f32>(op, kernel, 0.0, a as f32, b as f32);
                let (dh, _) = blend::<f32>(hard_of(op), kernel, 0.0, a as f32, b as f32);
                assert_eq!(ds.to_bits(), dh.to_bits(), "f32 {op:?} {kernel:?} ({a}, {b})");
            }
        }
    }
}

/// `k = 1e-9` never gives NaN and stays within `k` (plus one rounding) of the hard operation.
#[test]
fn tiny_k_is_finite_and_close_to_hard() {
    let k = 1e-9;
    for &op in BlendOp::ALL.iter().filter(|op| op.is_smooth()) {
        for &kernel in SmoothKernel::ALL {
            for (a, b) in operand_pairs(3000, 3) {
                let (d, w) = blend::<f64>(op, kernel, k, a, b);
                let hard = hard_formula(op, a, b);
                assert!(d.is_finite() && (0.0..=1.0).contains(&w), "{op:?} {kernel:?} ({a}, {b}): {d}, {w}");
                assert!(
                    (d - hard).abs() <= k + 2.0 * f64::EPSILON * hard.abs(),
                    "{op:?} {kernel:?} ({a}, {b}): {d} vs {hard}"
                );
                let (d32, w32) = blend::<f32>(op, kernel, 1e-9, a as f32, b as f32);
                assert!(
                    d32.is_finite() && (0.0..=1.0).contains(&w32),
                    "f32 {op:?} {kernel:?} ({a}, {b}): {d32}, {w32}"
                );
            }
        }
    }
}

/// Smooth union lies in `[min - k, min]`, intersection in `[max, max + k]`, subtraction in `[max(a, -b), max(a, -b) + k]`.
#[test]
fn smooth_ops_deviate_from_hard_by_at_most_k() {
    let mut rng = Rng::new(4);
    for &op in BlendOp::ALL.iter().filter(|op| op.is_smooth()) {
        for &kernel in SmoothKernel::ALL {
            for (a, b) in operand_pairs(3000, 5) {
                let k = rng.range(0.01, 2.0);
                let (d, _) = blend::<f64>(op, kernel, k, a, b);
                let hard = hard_formula(op, a, b);
                // Union rounds a smaller value; intersection and subtraction are its mirror.
                // The slack is a few roundings of the operands' magnitude.
                let dev = if op == BlendOp::SmoothUnion { hard - d } else { d - hard };
                let slack = 4.0 * f64::EPSILON * hard.abs().max(1.0);
                assert!(dev >= 0.0 && dev <= k + slack, "{op:?} {kernel:?} k={k} ({a}, {b}): {d} vs {hard}");
            }
        }
    }
}

/// The kernels equal Quilez's normalised formulas: deviation exactly `k` at `a = b`, zero outside the support.
#[test]
fn kernels_match_quilez_normalised_formulas() {
    let mut rng = Rng::new(6);
    for &kernel in SmoothKernel::ALL {
        for (a, b) in operand_pairs(3000, 7) {
            if a.abs() > 100.0 || b.abs() > 100.0 {
                continue; // keep 2^(-a/k) of the written-out exponential in range
            }
            let k = rng.range(0.05, 1.5);
            let expected = quilez_smin(a, b, k, kernel);
            let (d, _) = blend::<f64>(BlendOp::SmoothUnion, kernel, k, a, b);
            assert!((d - expected).abs() <= 1e-12, "{kernel:?} k={k} ({a}, {b}): {d} vs {expected}");
            // Intersection and subtraction are the mirrored minimum.
            let (d, _) = blend::<f64>(BlendOp::SmoothIntersection, kernel, k, a, b);
            assert!((d + quilez_smin(-a, -b, k, kernel)).abs() <= 1e-12, "{kernel:?} intersection");
            let (d, _) = blend::<f64>(BlendOp::SmoothSubtraction, kernel, k, a, b);
            assert!((d + quilez_smin(-a, b, k, kernel)).abs() <= 1e-12, "{kernel:?} subtraction");
        }
        // At a tie every normalised kernel deepens by exactly k.
        for a in [-1.0, 0.0, 0.3, 2.0] {
            let (d, w) = blend::<f64>(BlendOp::SmoothUnion, kernel, 0.25, a, a);
            assert!((d - (a - 0.25)).abs() <= 1e-15, "{kernel:?} tie at {a}: {d}");
            assert_eq!(w, 0.5, "{kernel:?} tie weight");
        }
    }
    // Compact support: 4k (quadratic), 6k (cubic); beyond it the result is exactly min.
    for (kernel, support) in [(SmoothKernel::Quadratic, 4.0), (SmoothKernel::Cubic, 6.0)] {
        let k = 0.25;
        for x in [support * k, support * k * 1.01, 10.0] {
            assert_eq!(blend::<f64>(BlendOp::SmoothUnion, kernel, k, 0.5, 0.5 + x), (0.5, 1.0));
            assert_eq!(blend::<f64>(BlendOp::SmoothUnion, kernel, k, 0.5 + x, 0.5), (0.5, 0.0));
        }
        let (d, _) = blend::<f64>(BlendOp::SmoothUnion, kernel, k, 0.5, 0.5 + support * k * 0.99);
        assert!(d < 0.5, "{kernel:?} must still blend just inside its support");
    }
}

// ---------------------------------------------------------------------------------------
// Through scenes and tapes.

struct Pair {
    scene: Scene,
    a: NodeId,
    b: NodeId,
    ma: MaterialId,
    mb: MaterialId,
}

const RED: Vec3 = Vec3::new(1.0, 0.0, 0.0);
const BLUE: Vec3 = Vec3::new(0.0, 0.0, 1.0);
const CA: [f64; 3] = [-0.75, 0.0, 0.0];
const CB: [f64; 3] = [0.5, 0.25, 0.0];
const RA: f64 = 1.0;
const RB: f64 = 0.75;

/// Sphere `a` (red, radius 1 at CA) and sphere `b` (blue, radius 0.75 at CB), overlapping. `b` is added to
/// the scene first, so operand order is not insertion order; a dummy material takes id 0.
fn pair() -> Pair {
    let mut scene = Scene::new();
    scene.add_material(Material::new(Vec3::splat(0.5))).unwrap();
    let ma = scene.add_material(Material::new(RED)).unwrap();
    let mb = scene.add_material(Material::new(BLUE)).unwrap();
    let b = scene.add_primitive(Primitive::Sphere { radius: RB as f32 }, mb).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::new(CB[0] as f32, CB[1] as f32, CB[2] as f32))).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: RA as f32 }, ma).unwrap();
    scene.set_transform(a, Transform::from_translation(Vec3::new(CA[0] as f32, CA[1] as f32, CA[2] as f32))).unwrap();
    Pair { scene, a, b, ma, mb }
}

fn tape_for(blend: Blend) -> (Tape, Pair) {
    let mut p = pair();
    let n = p.scene.add_blend(blend, p.a, p.b).unwrap();
    p.scene.add_root(n).unwrap();
    (Tape::compile(&p.scene).unwrap(), p)
}

fn sphere_d(p: [f64; 3], c: [f64; 3], r: f64) -> f64 {
    ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt() - r
}

fn points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| [rng.range(-2.5, 2.5), rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)]).collect()
}

/// Every op and kernel through a tape equals the formula applied to closed-form sphere distances.
#[test]
fn tape_blends_match_formulas_on_spheres() {
    for &op in BlendOp::ALL {
        for &kernel in SmoothKernel::ALL {
            let k = if op.is_smooth() { 0.3 } else { 0.0 };
            let (tape, _) = tape_for(common::blend(op, k, kernel));
            for p in points(1500, 8) {
                let (a, b) = (sphere_d(p, CA, RA), sphere_d(p, CB, RB));
                let expected = match op {
                    BlendOp::SmoothUnion => quilez_smin(a, b, 0.3f32 as f64, kernel),
                    BlendOp::SmoothIntersection => -quilez_smin(-a, -b, 0.3f32 as f64, kernel),
                    BlendOp::SmoothSubtraction => -quilez_smin(-a, b, 0.3f32 as f64, kernel),
                    _ => hard_formula(op, a, b),
                };
                let d = distance::<f64>(&tape, v3(p[0], p[1], p[2]));
                assert!((d - expected).abs() <= 1e-12, "{op:?} {kernel:?} at {p:?}: {d} vs {expected}");
            }
        }
    }
}

/// A smooth blend with `k = 0` compiles to a tape whose distances and samples are bit-identical to the hard blend's.
#[test]
fn zero_k_tapes_are_bit_identical_to_hard() {
    for &op in BlendOp::ALL.iter().filter(|op| op.is_smooth()) {
        for &kernel in SmoothKernel::ALL {
            let (smooth, _) = tape_for(Blend { op, k: 0.0, kernel });
            let (hard, _) = tape_for(Blend::new(hard_of(op), 0.0));
            for p in points(1000, 9) {
                let p = v3(p[0], p[1], p[2]);
                assert_eq!(distance::<f64>(&smooth, p).to_bits(), distance::<f64>(&hard, p).to_bits());
                let (s, h) = (sample::<f64>(&smooth, p), sample::<f64>(&hard, p));
                assert_eq!((s.material, s.albedo), (h.material, h.albedo), "{op:?} {kernel:?} at {p:?}");
            }
        }
    }
}

/// Subtraction is `a` minus `b`: inside `a` and outside `b` is inside; inside `b` is outside (closed-form spheres).
#[test]
fn subtraction_is_a_minus_b() {
    for blend in [Blend::subtraction(), Blend::smooth_subtraction(0.1)] {
        let kernels: &[SmoothKernel] =
            if blend.op.is_smooth() { SmoothKernel::ALL } else { &[SmoothKernel::Quadratic] };
        for &kernel in kernels {
            let (tape, _) = tape_for(blend.with_kernel(kernel));
            let (mut kept, mut cut, mut cut_from_a) = (0, 0, 0);
            let mut rng = Rng::new(10);
            for _ in 0..8000 {
                let p = [rng.range(-1.8, 1.3), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
                let (a, b) = (sphere_d(p, CA, RA), sphere_d(p, CB, RB));
                let d = distance::<f64>(&tape, v3(p[0], p[1], p[2]));
                // Away from the fillet (more than k = 0.1 from either surface) the sign is the
                // set difference's.
                if a < -0.1 && b > 0.1 {
                    kept += 1;
                    assert!(d < 0.0, "{blend:?} at {p:?}: inside a, outside b, but d = {d}");
                } else if b < -0.1 || a > 0.1 {
                    cut += (b < -0.1) as usize;
                    cut_from_a += (b < -0.1 && a < -0.1) as usize;
                    assert!(d > 0.0, "{blend:?} at {p:?}: a = {a}, b = {b}, but d = {d}");
                }
            }
            assert!(kept > 100 && cut > 100 && cut_from_a > 20, "{kept} kept, {cut} cut ({cut_from_a} from a)");
        }
    }
}

/// A hard union's sample carries the nearer operand's material id and albedo (closed-form spheres).
#[test]
fn hard_union_picks_the_nearer_material() {
    let (tape, pr) = tape_for(Blend::union());
    for p in points(3000, 11) {
        let (a, b) = (sphere_d(p, CA, RA), sphere_d(p, CB, RB));
        let s = sample::<f64>(&tape, v3(p[0], p[1], p[2]));
        let (id, albedo) = if a <= b { (pr.ma, RED) } else { (pr.mb, BLUE) };
        assert_eq!(s.material, id.index() as u32, "at {p:?}: a = {a}, b = {b}");
        assert_eq!(s.albedo, v3(albedo.x as f64, albedo.y as f64, albedo.z as f64));
        assert_eq!(s.dist, a.min(b));
    }
}

/// Hard intersection, subtraction and xor carry the material of the operand whose surface is active there.
#[test]
fn hard_ops_carry_the_active_operand_material() {
    for op in [BlendOp::Intersection, BlendOp::Subtraction, BlendOp::Xor] {
        let (tape, pr) = tape_for(Blend::new(op, 0.0));
        for p in points(2000, 12) {
            let (a, b) = (sphere_d(p, CA, RA), sphere_d(p, CB, RB));
            let a_active = match op {
                BlendOp::Intersection => a >= b,
                BlendOp::Subtraction => a >= -b,
                _ => a.abs() <= b.abs(),
            };
            let s = sample::<f64>(&tape, v3(p[0], p[1], p[2]));
            let id = if a_active { pr.ma } else { pr.mb };
            assert_eq!(s.material, id.index() as u32, "{op:?} at {p:?}: a = {a}, b = {b}");
        }
    }
}

/// A smooth union mixes albedo by the blend weight: halfway where equidistant, pure outside the support, monotone between.
#[test]
fn smooth_union_mixes_albedo_by_weight() {
    let k = 0.25f32;
    for &kernel in SmoothKernel::ALL {
        let (tape, pr) = tape_for(Blend::smooth_union(k).with_kernel(kernel));
        let k = k as f64;
        // Walk the segment between the centres; the red weight w is the albedo's red channel.
        let mut last_w = f64::INFINITY;
        for i in 0..=2000 {
            let t = i as f64 / 2000.0;
            let p = [CA[0] + (CB[0] - CA[0]) * t, CA[1] + (CB[1] - CA[1]) * t, 0.0];
            let (a, b) = (sphere_d(p, CA, RA), sphere_d(p, CB, RB));
            let s = sample::<f64>(&tape, v3(p[0], p[1], p[2]));
            let w = s.albedo.x;
            assert!(
                (s.albedo.x + s.albedo.z - 1.0).abs() <= 1e-15 && s.albedo.y == 0.0,
                "a convex mix: {:?}",
                s.albedo
            );
            assert!(w <= last_w + 1e-15, "{kernel:?}: red weight rises from {last_w} to {w} at t = {t}");
            last_w = w;
            // The nearer operand dominates, and names the material.
            if a < b {
                assert!(w >= 0.5 && s.material == pr.ma.index() as u32, "{kernel:?} t={t}: w={w}");
            } else if b < a {
                assert!(w <= 0.5 && s.material == pr.mb.index() as u32, "{kernel:?} t={t}: w={w}");
            }
            let support = match kernel {
                SmoothKernel::Quadratic => 4.0 * k,
                SmoothKernel::Cubic => 6.0 * k,
                SmoothKernel::Exponential => f64::INFINITY,
                other => unimplemented!("no support for {other:?}"),
            };
            if (a - b).abs() >= support {
                assert_eq!(w, if a < b { 1.0 } else { 0.0 }, "{kernel:?}: pure outside the support");
            }
        }
        // Exactly halfway at a point equidistant from both surfaces: on the segment between
        // the centres, |p - CA| - RA = |CB - CA| - |p - CA| - RB.
        let dist = ((CB[0] - CA[0]).powi(2) + (CB[1] - CA[1]).powi(2)).sqrt();
        let s_eq = (dist + RA - RB) / 2.0 / dist;
        let p = v3(CA[0] + (CB[0] - CA[0]) * s_eq, CA[1] + (CB[1] - CA[1]) * s_eq, 0.0);
        let s = sample::<f64>(&tape, p);
        assert!((s.albedo.x - 0.5).abs() <= 1e-9 && (s.albedo.z - 0.5).abs() <= 1e-9, "{kernel:?}: {:?}", s.albedo);
    }
}

/// A negative or NaN blend radius is rejected with `InvalidNode` naming `k`.
#[test]
fn validation_names_k() {
    let mut p = pair();
    for k in [-1.0, -1e-30, f32::NAN, f32::INFINITY] {
        match p.scene.add_blend(Blend::smooth_union(k), p.a, p.b) {
            Err(Error::Scene(SceneError::InvalidNode { node, field, .. })) => {
                assert_eq!((node.index(), field.as_str()), (2, "k"), "k = {k}")
            }
            other => panic!("k = {k}: expected InvalidNode, got {other:?}"),
        }
    }
    // Edits are checked the same way, and a blend can only name earlier nodes.
    let n = p.scene.add_blend(Blend::union(), p.a, p.b).unwrap();
    assert!(
        matches!(p.scene.set_blend(n, Blend::smooth_union(-2.0)), Err(Error::Scene(SceneError::InvalidNode { field, .. })) if field == "k")
    );
    assert_eq!(
        p.scene.nodes()[n.index()].kind,
        sdfmarch::scene::NodeKind::Blend { blend: Blend::union(), a: p.a, b: p.b }
    );
    // A hard operation has no thickness or kernel to ignore.
    for blend in [Blend::new(BlendOp::Union, 0.3), Blend::subtraction().with_kernel(SmoothKernel::Cubic)] {
        let field = if blend.k != 0.0 { "k" } else { "kernel" };
        match p.scene.add_blend(blend, p.a, p.b) {
            Err(Error::Scene(SceneError::InvalidNode { field: got, reason, .. })) => {
                assert_eq!(got, field, "{blend:?}");
                assert!(reason.starts_with("is only for smooth operations"), "{reason}");
            }
            other => panic!("{blend:?}: expected InvalidNode, got {other:?}"),
        }
    }
    // A clone accepts the scene's handles, and its later nodes' handles are its own: the
    // scene refuses them as another scene's.
    let mut bigger = p.scene.clone();
    let mut later = p.a;
    for _ in 0..3 {
        later = bigger.add_blend(Blend::union(), p.a, later).unwrap();
    }
    assert!(matches!(
        p.scene.add_blend(Blend::union(), p.a, later),
        Err(Error::Scene(SceneError::ForeignHandle { .. }))
    ));
}
