//! The compiled tape against the naive recursive f64 evaluation of the scene hierarchy
//! (`common::naive`), its stack depth against Sethi-Ullman numbers worked out by hand,
//! and its reported features.

use crate::common;
use common::Rng;
use common::naive::scene_ref;
use common::reference::{box_ref, reference_at};
use common::scenes::{material, random_modified_scene, random_scene, random_shape, random_transform};

use glam::{DQuat, DVec3, Quat, Vec3};
use sdfmarch::compile::{Instr, Tape};
use sdfmarch::cpu::{distance, sample};
use sdfmarch::scene::{
    Blend, BlendOp, Material, MaterialId, Modifier, NodeId, NodeKind, Primitive, PrimitiveKind, Scene, SmoothKernel,
    Transform,
};
use sdfmarch::{Error, SceneError};

// ---------------------------------------------------------------------------------------
// Scene builders.

fn leaf(scene: &mut Scene, m: MaterialId, at: Vec3) -> NodeId {
    let id = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    scene.set_transform(id, Transform::from_translation(at)).unwrap();
    id
}

// ---------------------------------------------------------------------------------------
// Stack depth.

/// A right-deep chain of 1000 unions needs a stack of 2 (Sethi-Ullman: evaluate the chain first).
#[test]
fn right_deep_chain_has_depth_two() {
    let mut scene = Scene::new();
    let m = material(&mut scene);
    let mut chain = leaf(&mut scene, m, Vec3::ZERO);
    for i in 1..1000 {
        let l = leaf(&mut scene, m, Vec3::new(i as f32 * 0.01, 0.0, 0.0));
        chain = scene.add_blend(Blend::union(), l, chain).unwrap();
    }
    scene.add_root(chain).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    assert_eq!((tape.len(), tape.max_depth()), (1999, 2));
    // Union of spheres of radius 0.5 at x = 0, 0.01, ..., 9.99 (as f32).
    for p in [DVec3::new(-1.0, 0.2, 0.0), DVec3::new(4.005, 0.0, 0.3), DVec3::new(11.0, 1.0, 1.0)] {
        let expected = (0..1000)
            .map(|i| (p - DVec3::new((i as f32 * 0.01) as f64, 0.0, 0.0)).length() - 0.5)
            .fold(f64::INFINITY, f64::min);
        assert!((distance(&tape, p) - expected).abs() <= 1e-12, "{p}");
    }
}

/// Left- and right-deep chains of 1000 unions, subtractions and smooth unions need a stack of 2 and match the naive recursion.
#[test]
fn left_deep_chains_have_depth_two() {
    for op in [BlendOp::Union, BlendOp::Subtraction, BlendOp::SmoothUnion] {
        for right_deep in [false, true] {
            let mut scene = Scene::new();
            let m = material(&mut scene);
            let mut chain = leaf(&mut scene, m, Vec3::ZERO);
            for i in 1..1000 {
                let l = leaf(&mut scene, m, Vec3::new(0.0, i as f32 * 0.002, 0.0));
                let (a, b) = if right_deep { (l, chain) } else { (chain, l) };
                chain = scene.add_blend(common::blend(op, 0.01, SmoothKernel::Cubic), a, b).unwrap();
            }
            scene.add_root(chain).unwrap();
            let tape = Tape::compile(&scene).unwrap();
            assert_eq!((tape.len(), tape.max_depth()), (1999, 2), "{op:?} right_deep={right_deep}");
            let mut rng = Rng::new(1);
            for _ in 0..20 {
                let p = rng.dvec(2.0);
                let (d, e) = (distance(&tape, p), scene_ref(&scene, p));
                assert!((d - e).abs() <= 1e-9, "{op:?} right_deep={right_deep} at {p}: {d} vs {e}");
            }
        }
    }
}

/// Compiled in the order written, a right-deep smooth chain of n blends needs a stack of
/// n + 1 values, and computes the same distances as the naive recursion.
#[test]
fn as_written_keeps_the_written_order() {
    let mut scene = Scene::new();
    let m = material(&mut scene);
    let mut chain = leaf(&mut scene, m, Vec3::ZERO);
    for i in 1..40 {
        let l = leaf(&mut scene, m, Vec3::new(0.0, i as f32 * 0.05, 0.0));
        chain = scene.add_blend(common::blend(BlendOp::SmoothUnion, 0.1, SmoothKernel::Quadratic), l, chain).unwrap();
    }
    scene.add_root(chain).unwrap();
    let (shallow, written) = (Tape::compile(&scene).unwrap(), Tape::compile_as_written(&scene).unwrap());
    assert_eq!((shallow.max_depth(), written.max_depth()), (2, 40));
    let mut rng = Rng::new(3);
    for _ in 0..50 {
        let p = rng.dvec(2.5);
        let e = scene_ref(&scene, p);
        for (what, tape) in [("shallow", &shallow), ("as written", &written)] {
            let d = distance(tape, p);
            assert!((d - e).abs() <= 1e-9, "{what} at {p}: {d} vs {e}");
        }
    }
}

/// A balanced tree of 2^n leaves needs a stack of n + 1, and has 2^(n+1) - 1 nodes, with a
/// prune in front of each second operand that is not a leaf: 2^(n-1) - 1 of them. (The
/// blends are smooth unions: hard unions compile to separate objects, `tests/suite/regions.rs`.)
/// Up to 2^17 leaves, a tree that used not to finish compiling in 600 s.
#[test]
fn balanced_tree_depth_is_n_plus_one() {
    for n in (0..=10u32).chain([17]) {
        let mut scene = Scene::new();
        let m = material(&mut scene);
        let mut level: Vec<NodeId> =
            (0..1u32 << n).map(|i| leaf(&mut scene, m, Vec3::new(i as f32, 0.0, 0.0))).collect();
        while level.len() > 1 {
            level = level.chunks(2).map(|c| scene.add_blend(Blend::smooth_union(0.1), c[0], c[1]).unwrap()).collect();
        }
        scene.add_root(level[0]).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        assert_eq!((tape.node_len(), tape.max_depth()), ((1usize << (n + 1)) - 1, n + 1), "n = {n}");
        let prunes = if n == 0 { 0 } else { (1usize << (n - 1)) - 1 };
        assert_eq!(tape.len() - tape.node_len(), prunes, "n = {n}");
    }
}

/// Order follows Sethi-Ullman numbers, not height: a 4-leaf balanced tree (label 3) beside a 10-long chain (label 2) needs 3, not 4.
#[test]
fn order_follows_sethi_ullman_not_height() {
    for tree_first in [true, false] {
        let mut scene = Scene::new();
        let m = material(&mut scene);
        let leaves: Vec<NodeId> = (0..4).map(|i| leaf(&mut scene, m, Vec3::new(i as f32, 0.0, 0.0))).collect();
        let u1 = scene.add_blend(Blend::union(), leaves[0], leaves[1]).unwrap();
        let u2 = scene.add_blend(Blend::union(), leaves[2], leaves[3]).unwrap();
        let tree = scene.add_blend(Blend::union(), u1, u2).unwrap();
        let mut chain = leaf(&mut scene, m, Vec3::Y);
        for i in 1..10 {
            let l = leaf(&mut scene, m, Vec3::new(i as f32, 1.0, 0.0));
            chain = scene.add_blend(Blend::union(), chain, l).unwrap();
        }
        let (a, b) = if tree_first { (tree, chain) } else { (chain, tree) };
        let root = scene.add_blend(Blend::subtraction(), a, b).unwrap();
        scene.add_root(root).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        // Tree first needs 3 and then holds 1 while the chain needs 2: 3. Chain first would
        // hold 1 while the tree needs 3: 4.
        assert_eq!((tape.node_len(), tape.max_depth()), (27, 3), "tree_first={tree_first}");
        // One prune in the tree; one for the chain when it is subtracted second.
        assert_eq!(tape.len() - tape.node_len(), if tree_first { 2 } else { 1 }, "tree_first={tree_first}");
        assert!(matches!(tape.instrs().last(), Some(&Instr::Blend { swapped, .. }) if swapped != tree_first));
        let mut rng = Rng::new(11);
        for _ in 0..200 {
            let p = rng.dvec(3.0) + DVec3::new(2.0, 0.5, 0.0);
            assert!((distance(&tape, p) - scene_ref(&scene, p)).abs() <= 1e-12, "at {p}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Evaluation against the naive recursion.

/// Random DAG scenes (all ops, kernels, nested transforms, several roots): tape equals the naive recursion.
#[test]
fn random_scenes_match_naive_recursion() {
    let (instrs, _) = matches_naive(2024, random_scene);
    let swapped = instrs.iter().filter(|i| matches!(i, Instr::Blend { swapped: true, .. })).count();
    assert!(swapped > 50, "the scenes must exercise reordered operands ({swapped})");
}

/// Random DAG scenes with modifiers (rounding, onions, mirrors, repeats and polar
/// repeats whose child often reaches past its cell, elongations, twists, bends and
/// displacements, nested and under transforms, inside every blend): the tape, which
/// evaluates a repeat's candidate copies only, equals the naive recursion, which
/// evaluates every copy.
#[test]
fn random_modified_scenes_match_naive_recursion() {
    let (instrs, moving) = matches_naive(2027, random_modified_scene);
    let modifiers = instrs.iter().filter(|i| matches!(i, Instr::Modifier { .. })).count();
    assert!(modifiers > 300, "the scenes must exercise modifiers ({modifiers})");
    assert!(
        moving.iter().all(|&n| n > 15),
        "the scenes must exercise every modifier that moves points or warps ({moving:?})"
    );
}

/// Repeats without end: a sphere of radius 0.3 on an endless square grid 1 apart in x and
/// z (a floor of spheres), under a turned and moved frame, is at every point the distance
/// to its nearest copy in closed form, out to a hundred copies away; a box that reaches
/// past its cell (half extents 0.7 along x, copies 1 apart), endless along x alone and
/// three copies along z, equals the naive recursion, which evaluates every copy within
/// its reach; its scene has no bounds, as a plane has none. An endless repeat of a child
/// without bounds is refused, naming `counts`.
#[test]
fn an_endless_repeat_is_its_nearest_copy() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
    let floor = scene.add_modifier(Modifier::Repeat { spacing: Vec3::ONE, counts: [0, 1, 0] }, ball).unwrap();
    let place =
        Transform { translation: Vec3::new(0.25, -0.5, 0.125), rotation: Quat::from_rotation_y(0.5), scale: 1.0 };
    scene.set_transform(floor, place).unwrap();
    scene.add_root(floor).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    assert!(tape.bounds().is_infinite(), "{:?}", tape.bounds());
    let to_local = place.to_daffine().inverse();
    let mut rng = Rng::new(2031);
    for _ in 0..2000 {
        let p = rng.dvec(100.0) * DVec3::new(1.0, 0.02, 1.0);
        let local = to_local.transform_point3(p);
        let nearest = DVec3::new(local.x - local.x.round(), local.y, local.z - local.z.round());
        // The radius as the scene holds it, in f32.
        let exact = nearest.length() - 0.3f32 as f64;
        let d = distance(&tape, p);
        assert!((d - exact).abs() <= 1e-12 * (1.0 + p.length()), "at {p}: {d} against {exact}");
    }
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let bar = scene.add_primitive(Primitive::Box { half_extents: Vec3::new(0.7, 0.2, 0.2) }, m).unwrap();
    scene.set_transform(bar, Transform::from_translation(Vec3::new(0.2, 0.0, 0.1))).unwrap();
    let row =
        scene.add_modifier(Modifier::Repeat { spacing: Vec3::new(1.0, 1.0, 0.6), counts: [0, 1, 3] }, bar).unwrap();
    scene.add_root(row).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    for _ in 0..2000 {
        let p = rng.dvec(20.0) * DVec3::new(1.0, 0.1, 0.1);
        let (d, e) = (distance(&tape, p), scene_ref(&scene, p));
        assert!((d - e).abs() <= 1e-12 * (1.0 + p.length()), "at {p}: tape {d}, naive {e}");
    }
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let ground = scene.add_primitive(Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, m).unwrap();
    let endless = scene.add_modifier(Modifier::Repeat { spacing: Vec3::ONE, counts: [0, 1, 1] }, ground).unwrap();
    scene.add_root(endless).unwrap();
    let err = Tape::compile(&scene).unwrap_err().to_string();
    assert!(err.contains("counts") && err.contains("without end"), "{err}");
}

/// 300 scenes of `make` (a third of them with a plane), from the seed: each tape's
/// distance against the naive recursion at 100 points; returns every tape's
/// instructions, and how many mirrors, repeats, polar repeats, elongations, twists, bends
/// and displacements the scenes hold.
fn matches_naive(seed: u64, make: fn(&mut Rng, usize, usize, bool) -> Scene) -> (Vec<Instr>, [usize; 7]) {
    let mut rng = Rng::new(seed);
    let mut instrs = Vec::new();
    let mut moving = [0; 7];
    for s in 0..300 {
        let (leaves, inner) = (2 + rng.below(6), 1 + rng.below(10));
        let scene = make(&mut rng, leaves, inner, s % 3 == 0);
        for n in scene.nodes() {
            match n.kind {
                NodeKind::Modifier { modifier: Modifier::Mirror { .. }, .. } => moving[0] += 1,
                NodeKind::Modifier { modifier: Modifier::Repeat { .. }, .. } => moving[1] += 1,
                NodeKind::Modifier { modifier: Modifier::Polar { .. }, .. } => moving[2] += 1,
                NodeKind::Modifier { modifier: Modifier::Elongate { .. }, .. } => moving[3] += 1,
                NodeKind::Modifier { modifier: Modifier::Twist { .. }, .. } => moving[4] += 1,
                NodeKind::Modifier { modifier: Modifier::Bend { .. }, .. } => moving[5] += 1,
                NodeKind::Modifier { modifier: Modifier::Displace { .. }, .. } => moving[6] += 1,
                _ => {}
            }
        }
        let tape = Tape::compile(&scene).unwrap();
        instrs.extend_from_slice(tape.instrs());
        for _ in 0..100 {
            let p = rng.dvec(3.0);
            let (d, e) = (distance(&tape, p), scene_ref(&scene, p));
            assert!(
                d == e || (d - e).abs() <= 1e-9 * (1.0 + e.abs()),
                "scene {s} at {p}: tape {d}, naive {e}\n{scene:#?}"
            );
        }
    }
    (instrs, moving)
}

/// Subtraction whose deeper subtrahend is evaluated first (swapped) is still `a` minus `b` (closed-form sphere and boxes).
#[test]
fn swapped_subtraction_is_still_a_minus_b() {
    for subtrahend_deep in [true, false] {
        let mut scene = Scene::new();
        let m = material(&mut scene);
        let sphere = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
        // Four small boxes at the corners of a square, as a balanced union (label 3).
        let boxes: Vec<NodeId> = [(0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)]
            .iter()
            .map(|&(x, y)| {
                let id = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.3) }, m).unwrap();
                scene.set_transform(id, Transform::from_translation(Vec3::new(x, y, 0.0))).unwrap();
                id
            })
            .collect();
        let u1 = scene.add_blend(Blend::union(), boxes[0], boxes[1]).unwrap();
        let u2 = scene.add_blend(Blend::union(), boxes[2], boxes[3]).unwrap();
        let four = scene.add_blend(Blend::union(), u1, u2).unwrap();
        let (a, b) = if subtrahend_deep { (sphere, four) } else { (four, sphere) };
        let sub = scene.add_blend(Blend::subtraction(), a, b).unwrap();
        scene.add_root(sub).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        let last = tape.instrs().last().unwrap();
        assert!(
            matches!(*last, Instr::Blend { op: BlendOp::Subtraction, swapped, .. } if swapped == subtrahend_deep),
            "{last:?}"
        );
        assert_eq!(tape.max_depth(), 3);
        let mut rng = Rng::new(3);
        for _ in 0..3000 {
            let p = rng.dvec(1.5);
            let ds = p.length() - 1.0;
            let db = [(0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)]
                .iter()
                .map(|&(x, y)| box_ref([p.x, p.y, p.z], [x, y, 0.0], [0.3f32 as f64; 3]))
                .fold(f64::INFINITY, f64::min);
            let expected = if subtrahend_deep { ds.max(-db) } else { db.max(-ds) };
            assert!(
                (distance(&tape, p) - expected).abs() <= 1e-12,
                "deep={subtrahend_deep} at {p}: {} vs {expected} (sphere {ds}, boxes {db})",
                distance(&tape, p)
            );
        }
    }
}

/// Undoes `t` by hand with the conjugate quaternion: `(R^-1 (p - translation)) / scale`.
fn undo(t: &Transform, p: DVec3) -> DVec3 {
    let q = DQuat::from_xyzw(t.rotation.x as f64, t.rotation.y as f64, t.rotation.z as f64, t.rotation.w as f64)
        .normalize();
    q.conjugate() * (p - t.translation.as_dvec3()) / t.scale as f64
}

/// A transformed primitive's distance is the primitive's at the inverse-transformed point, times the scale.
#[test]
fn transformed_primitive_is_rescaled_local_distance() {
    let mut rng = Rng::new(4);
    for _ in 0..50 {
        let mut scene = Scene::new();
        let m = material(&mut scene);
        let shape = random_shape(&mut rng, false);
        let t = Transform {
            translation: Vec3::new(rng.f32(-2.0, 2.0), rng.f32(-2.0, 2.0), rng.f32(-2.0, 2.0)),
            rotation: Quat::from_xyzw(rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0)),
            scale: rng.f32(0.25, 4.0),
        };
        let id = scene.add_primitive(shape, m).unwrap();
        scene.set_transform(id, t).unwrap();
        scene.add_root(id).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        assert!(tape.features().transforms);
        for _ in 0..200 {
            let p = rng.dvec(4.0);
            let expected = reference_at(&shape, undo(&t, p)) * t.scale as f64;
            assert!((distance(&tape, p) - expected).abs() <= 1e-9, "{shape:?} {t:?} at {p}");
        }
    }
}

/// Transforms on a blend and on its children compose (parent outermost), and the blend's `k` scales with its node.
#[test]
fn nested_transforms_compose() {
    let mut rng = Rng::new(5);
    for _ in 0..50 {
        let mut scene = Scene::new();
        let m = material(&mut scene);
        let (sa, sb) = (random_shape(&mut rng, false), random_shape(&mut rng, false));
        let (ta, tb, tp, tq) = (
            random_transform(&mut rng),
            random_transform(&mut rng),
            random_transform(&mut rng),
            random_transform(&mut rng),
        );
        let a = scene.add_primitive(sa, m).unwrap();
        scene.set_transform(a, ta).unwrap();
        let b = scene.add_primitive(sb, m).unwrap();
        scene.set_transform(b, tb).unwrap();
        let blend = Blend::smooth_union(0.3);
        let inner = scene.add_blend(blend, a, b).unwrap();
        scene.set_transform(inner, tp).unwrap();
        // One more transformed level: the blend intersected with itself (the same node twice).
        let outer = scene.add_blend(Blend::intersection(), inner, inner).unwrap();
        scene.set_transform(outer, tq).unwrap();
        scene.add_root(outer).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        for _ in 0..200 {
            let p = rng.dvec(3.0);
            let pp = undo(&tp, undo(&tq, p));
            let da = reference_at(&sa, undo(&ta, pp)) * ta.scale as f64;
            let db = reference_at(&sb, undo(&tb, pp)) * tb.scale as f64;
            let k = 0.3f32 as f64;
            let h = (4.0 * k - (da - db).abs()).max(0.0) / (4.0 * k);
            let expected = (da.min(db) - h * h * k) * tp.scale as f64 * tq.scale as f64;
            assert!((distance(&tape, p) - expected).abs() <= 1e-9 * (1.0 + expected.abs()), "at {p}");
        }
    }
}

/// Several roots are drawn as their union: the nearest root's distance and material (closed-form spheres).
#[test]
fn multiple_roots_are_their_union() {
    let mut scene = Scene::new();
    let ms: Vec<MaterialId> =
        (0..3).map(|i| scene.add_material(Material::new(Vec3::splat(i as f32 * 0.25))).unwrap()).collect();
    let centres = [Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.0), Vec3::new(0.0, -1.0, 1.0)];
    for (c, m) in centres.iter().zip(&ms) {
        let id = leaf(&mut scene, *m, *c);
        scene.add_root(id).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    assert_eq!(tape.len(), 5);
    assert_eq!(tape.features().blends.iter().copied().collect::<Vec<_>>(), [BlendOp::Union]);
    let mut rng = Rng::new(6);
    for _ in 0..2000 {
        let p = rng.dvec(2.5);
        let ds: Vec<f64> = centres.iter().map(|c| (p - c.as_dvec3()).length() - 0.5).collect();
        let (nearest, d) =
            ds.iter().enumerate().fold((0, f64::INFINITY), |b, (i, &d)| if d < b.1 { (i, d) } else { b });
        assert_eq!(distance(&tape, p), d);
        assert_eq!(sample(&tape, p).material, ms[nearest].index() as u32);
    }
    // No roots is an error, not an empty tape.
    assert!(matches!(Tape::compile(&Scene::new()), Err(Error::Scene(SceneError::NoRoots))));
}

/// A shape minus itself (hard or smooth) or xor itself is empty, whatever the materials:
/// the tape leaves it out, so a union with it is the other operand, value for value, and a
/// scene of it alone compiles to no objects and empty bounds. A shape minus a copy a hair
/// larger is a thin shell, which stays.
#[test]
fn shape_minus_itself_is_left_out() {
    let at = Vec3::new(0.2, -0.1, 0.3);
    let blends = [Blend::subtraction(), Blend::smooth_subtraction(0.1), Blend::xor()];
    for blend in blends {
        for radii in [(0.8, 0.8), (0.8, 0.8001)] {
            let build = |with_other: bool| {
                let mut scene = Scene::new();
                let (m0, m1) = (material(&mut scene), material(&mut scene));
                let a = scene.add_primitive(Primitive::Sphere { radius: radii.0 }, m0).unwrap();
                let b = scene.add_primitive(Primitive::Sphere { radius: radii.1 }, m1).unwrap();
                for id in [a, b] {
                    scene.set_transform(id, Transform::from_translation(at)).unwrap();
                }
                let mut root = scene.add_blend(blend, a, b).unwrap();
                if with_other {
                    let x = leaf(&mut scene, m0, Vec3::new(1.5, 0.0, 0.0));
                    root = scene.add_blend(Blend::union(), x, root).unwrap();
                }
                scene.add_root(root).unwrap();
                scene
            };
            let (alone, beside) = (build(false), build(true));
            let (ta, tb) = (Tape::compile(&alone).unwrap(), Tape::compile(&beside).unwrap());
            let what = format!("{} of radii {radii:?}", blend.op.name());
            let mut rng = Rng::new(8);
            if radii.0 == radii.1 {
                assert!(ta.objects().is_empty() && ta.bounds().is_empty() && ta.is_empty(), "{what}: not left out");
                assert_eq!(tb.len(), 1, "{what}");
                for _ in 0..500 {
                    let p = rng.dvec(2.5);
                    assert_eq!(distance(&tb, p), (p - DVec3::new(1.5, 0.0, 0.0)).length() - 0.5, "{what} at {p}");
                }
            } else {
                assert_eq!((ta.len(), tb.len()), (3, 5), "{what}");
                for _ in 0..500 {
                    let p = rng.dvec(2.5);
                    assert!((distance(&tb, p) - scene_ref(&beside, p)).abs() <= 1e-6, "{what} at {p}");
                }
            }
        }
    }
}

/// The tape reports its instruction count, stack depth and features (counted by hand).
#[test]
fn tape_reports_len_depth_and_features() {
    let mut scene = Scene::new();
    let m0 = material(&mut scene);
    let m1 = material(&mut scene);
    let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m0).unwrap();
    let single = {
        let mut one = scene.clone();
        one.add_root(s).unwrap();
        Tape::compile(&one).unwrap()
    };
    assert_eq!((single.len(), single.max_depth()), (1, 1));
    assert_eq!(single.features().primitives.iter().copied().collect::<Vec<_>>(), [PrimitiveKind::Sphere]);
    assert!(single.features().blends.is_empty() && single.features().kernels.is_empty());
    assert!(!single.features().transforms && !single.features().materials_differ);

    let b = scene.add_primitive(Primitive::Box { half_extents: Vec3::ONE }, m0).unwrap();
    let su = scene.add_blend(Blend::smooth_union(0.2).with_kernel(SmoothKernel::Cubic), s, b).unwrap();
    // A hard op has no kernel of its own to add.
    assert!(scene.add_blend(Blend::xor().with_kernel(SmoothKernel::Exponential), su, s).is_err());
    let hx = scene.add_blend(Blend::xor(), su, s).unwrap();
    // An identity rotation written unnormalised is still no transform.
    scene.set_transform(hx, Transform::from_rotation(Quat::from_xyzw(0.0, 0.0, 0.0, 2.0))).unwrap();
    scene.add_root(hx).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    // s, b, su, s, xor.
    assert_eq!((tape.len(), tape.max_depth()), (5, 2));
    assert_eq!(tape.features().blends.iter().copied().collect::<Vec<_>>(), [BlendOp::Xor, BlendOp::SmoothUnion]);
    assert_eq!(tape.features().kernels.iter().copied().collect::<Vec<_>>(), [SmoothKernel::Cubic]);
    assert!(!tape.features().transforms && !tape.features().materials_differ);

    let t = scene.add_primitive(Primitive::Torus { major_radius: 1.0, minor_radius: 0.25 }, m1).unwrap();
    scene.set_transform(t, Transform::from_translation(Vec3::X * 3.0)).unwrap();
    scene.add_root(t).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    assert_eq!((tape.len(), tape.max_depth()), (7, 2));
    assert_eq!(
        tape.features().primitives.iter().copied().collect::<Vec<_>>(),
        [PrimitiveKind::Sphere, PrimitiveKind::Box, PrimitiveKind::Torus]
    );
    assert_eq!(
        tape.features().blends.iter().copied().collect::<Vec<_>>(),
        [BlendOp::Union, BlendOp::Xor, BlendOp::SmoothUnion]
    );
    assert!(tape.features().transforms && tape.features().materials_differ);
    let primitives = tape.instrs().iter().filter(|i| matches!(i, Instr::Primitive { .. })).count();
    assert_eq!(primitives, 4);
}
