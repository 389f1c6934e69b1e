//! Pruning per region against its oracles: hard unions compile to the same objects however
//! they are written (closed-form distances), and each cell's shortened tape gives its
//! object's own value (the unpruned evaluation), so culled frames agree with unculled ones.

use crate::common;

use common::Rng;
use common::agree::{assert_mix_near, near, tolerance};
use common::models::{Joined, forest, molecule};
use common::naive::blend_ref;
use common::peers::{WRITTEN, Written, peers, peers_view};
use common::scenes::{random_modified_scene, random_scene};
use glam::{DVec3, Quat, Vec3};
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{Sample, eval, eval_culled, v3};
use sdfmarch::scene::{
    Blend, BlendOp, Camera, Lighting, Material, Modifier, NodeId, NodeKind, Primitive, Region, RenderSettings, Scene,
    SmoothKernel, Transform,
};

/// Scene d as 1024 roots, as one balanced tree of unions and as one chain compiles to
/// the same tape, whose distance is the closed-form minimum over the spheres.
#[test]
fn unions_compile_to_the_same_objects_however_written() {
    let tapes = [Written::Roots, Written::Tree, Written::Chain].map(|w| Tape::compile(&peers("d", w)).unwrap());
    assert_eq!(tapes[0].objects().len(), 1024);
    for (t, how) in tapes[1..].iter().zip(["tree", "chain"]) {
        assert!(t.objects() == tapes[0].objects(), "{how}: other objects");
        let ops = |t: &Tape| t.instrs().iter().map(|i| i.opcode()).collect::<Vec<_>>();
        assert!(ops(t) == ops(&tapes[0]), "{how}: other instructions");
        assert_eq!(t.max_depth(), tapes[0].max_depth(), "{how}");
    }
    let lin = |i: usize| -1.0 + 2.0 * i as f64 / 31.0;
    let mut rng = Rng::new(5);
    for _ in 0..200 {
        let p = rng.dvec(1.5);
        let exact =
            (0..1024).map(|i| (p - DVec3::new(lin(i % 32), lin(i / 32), 0.0)).length()).fold(f64::INFINITY, f64::min);
        let d = sdfmarch::cpu::distance(&tapes[0], p);
        assert!((d - (exact - 0.05)).abs() < 1e-6, "at {p}: {d} vs {}", exact - 0.05);
    }
}

/// Unions under transforms open into objects placed by them: a rotated, scaled and moved
/// union of two spheres inside another union has the closed-form distance, and where two
/// operands coincide the material is the first operand's, as the union's tie rule says.
#[test]
fn opened_unions_keep_their_frames_and_tie_rule() {
    let mut s = Scene::new();
    let red = s.add_material(Material::new(Vec3::X)).unwrap();
    let blue = s.add_material(Material::new(Vec3::Z)).unwrap();
    let a = s.add_primitive(Primitive::Sphere { radius: 0.5 }, red).unwrap();
    let b = s.add_primitive(Primitive::Sphere { radius: 0.5 }, blue).unwrap();
    s.set_transform(a, Transform::from_translation(Vec3::new(1.0, 0.0, 0.0))).unwrap();
    s.set_transform(b, Transform::from_translation(Vec3::new(1.0, 0.0, 0.0))).unwrap();
    let ab = s.add_blend(Blend::union(), a, b).unwrap();
    let ba = s.add_blend(Blend::union(), b, a).unwrap();
    let placed = Transform { translation: Vec3::new(0.0, 2.0, 0.0), rotation: Quat::from_rotation_z(1.0), scale: 2.0 };
    s.set_transform(ab, placed).unwrap();
    let moved = Transform { translation: Vec3::new(0.0, -3.0, 0.0), ..Transform::IDENTITY };
    s.set_transform(ba, moved).unwrap();
    let root = s.add_blend(Blend::union(), ab, ba).unwrap();
    s.add_root(root).unwrap();
    let tape = Tape::compile(&s).unwrap();
    assert_eq!(tape.objects().len(), 4);
    let center_ab = DVec3::new(0.0, 2.0, 0.0) + glam::DQuat::from_rotation_z(1.0) * DVec3::new(2.0, 0.0, 0.0);
    let center_ba = DVec3::new(1.0, -3.0, 0.0);
    let mut rng = Rng::new(9);
    for _ in 0..200 {
        let p = rng.dvec(4.0);
        let exact = ((p - center_ab).length() - 1.0).min((p - center_ba).length() - 0.5);
        let d = sdfmarch::cpu::distance(&tape, p);
        // The union's rotation is an f32 quaternion.
        assert!((d - exact).abs() < 1e-6, "at {p}: {d} vs {exact}");
    }
    let material = |p: DVec3| sdfmarch::cpu::sample(&tape, p).material;
    assert_eq!(material(center_ab), red.index() as u32, "the first operand of `ab` is red");
    assert_eq!(material(center_ba), blue.index() as u32, "the first operand of `ba` is blue");
}

/// Every cell's shortened tape gives its object's value within the tolerance, and its
/// materials' mix within [`common::agree::MIX_TOLERANCE`], in f64 and f32, at points all over the
/// object's cube: scene c as a chain and as a tree, random trees of every blend and
/// kernel, without modifiers and with them, a forest and a molecule as balanced trees, and
/// a molecule whose two halves are rounded and an onion's shell under one more rounding, deep enough that a union's
/// threshold from above leaves operands out. Near scene c's surface, the shortened tapes
/// run far fewer instructions.
#[test]
fn cells_keep_the_objects_values() {
    let mut rng = Rng::new(23);
    let mut scenes = vec![peers("c", Written::Chain), peers("c", Written::Tree)];
    scenes.extend((0..12).map(|_| random_scene(&mut rng, 12, 16, false)));
    scenes.extend((0..12).map(|_| random_modified_scene(&mut rng, 12, 20, false)));
    scenes.extend([forest(4, 9, Joined::Tree), molecule(120, 5, Joined::Tree), modified_molecule()]);
    for (k, scene) in scenes.iter().enumerate() {
        let tape = Tape::compile(scene).unwrap();
        if tape.objects().is_empty() {
            continue;
        }
        assert!(k >= 2 || !tape.cells().is_empty(), "scene c ({k}) has no cells");
        let tol = tolerance(&tape);
        let (mut s64, mut s32, mut m64, mut m32) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut pruned, mut full) = (0u64, 0u64);
        // 4000 points, fewer on the few scenes whose DAG opens into a long tape (one of the
        // random modified ones into 104 451 instructions): about the same work each.
        for _ in 0..(10_000_000 / tape.node_len().max(1)).clamp(250, 4000) {
            let o = &tape.objects()[rng.below(tape.objects().len())];
            if o.bounds.is_infinite() {
                continue;
            }
            let p = o.bounds.center + (DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - 1.0) * o.bounds.radius;
            let q = v3(p.x, p.y, p.z);
            let (v, ran, _) = eval_culled::<f64, f64>(&tape, q, &mut s64, 0);
            let exact = eval::<f64, f64>(&tape, q, &mut s64);
            assert!(near(v, exact, tol, false), "scene {k} at {p}: {v} against {exact}");
            if v.abs() < 0.05 * o.bounds.radius {
                // Near the surface, where the march needs the exact value.
                (pruned, full) = (pruned + ran, full + tape.node_len() as u64);
            }
            let q32 = q.cast::<f32>();
            let (v, exact) =
                (eval_culled::<f32, f32>(&tape, q32, &mut s32, 0).0, eval::<f32, f32>(&tape, q32, &mut s32));
            assert!(near(v, exact, tol, true), "scene {k} at {p}: {v} against {exact} in f32");
            let culled = eval_culled::<f64, Sample<f64>>(&tape, q, &mut m64, 0).0;
            assert_mix_near(&culled, &eval(&tape, q, &mut m64), tol, false, &format!("scene {k} at {p}"));
            let culled = eval_culled::<f32, Sample<f32>>(&tape, q32, &mut m32, 0).0;
            assert_mix_near(&culled, &eval(&tape, q32, &mut m32), tol, true, &format!("scene {k} at {p} in f32"));
        }
        if k < 2 {
            assert!(pruned * 3 < full, "scene c ({k}): {pruned} of {full} instructions run");
        }
    }
}

/// A molecule of 200 spheres (`common::models::molecule_spheres`) in two balanced smooth
/// trees of 100, each over 64 instructions so that the compile walks down them by their
/// bounds: one rounded by 0.01, the other an onion's shell 0.005 to either side, their
/// smooth union rounded by 0.004.
fn modified_molecule() -> Scene {
    let (centres, r, k) = common::models::molecule_spheres(200, 11);
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::new(0.8, 0.3, 0.2))).unwrap();
    let tree = |s: &mut Scene, centres: &[Vec3]| {
        let mut level: Vec<NodeId> = centres
            .iter()
            .map(|&c| {
                let id = s.add_primitive(Primitive::Sphere { radius: r }, m).unwrap();
                s.set_transform(id, Transform::from_translation(c)).unwrap();
                id
            })
            .collect();
        while level.len() > 1 {
            let pair =
                |p: &[NodeId]| if let [a, b] = p { s.add_blend(Blend::smooth_union(k), *a, *b).unwrap() } else { p[0] };
            level = level.chunks(2).map(pair).collect();
        }
        level[0]
    };
    let (a, b) = (tree(&mut s, &centres[..100]), tree(&mut s, &centres[100..]));
    let a = s.add_modifier(Modifier::Round { radius: 0.01 }, a).unwrap();
    let b = s.add_modifier(Modifier::Onion { thickness: 0.005 }, b).unwrap();
    let both = s.add_blend(Blend::smooth_union(k), a, b).unwrap();
    let root = s.add_modifier(Modifier::Round { radius: 0.004 }, both).unwrap();
    s.add_root(root).unwrap();
    s
}

/// The peers' scenes, each way they are written, render the same with and without
/// culling and pruning (`common::agree::assert_cull_agrees`); scene d costs the same
/// node evaluations per pixel whichever way it is written, and scene c's cells cut its
/// evaluations tenfold while its steps on their bounds, which cross a cell's ball at once,
/// stay within a quarter of the steps on exact values.
#[test]
fn peers_scenes_agree_and_cost_the_same_however_written() {
    let (camera, settings) = peers_view(64);
    let lighting = sdfmarch::scene::Lighting::default();
    let mut evals = Vec::new();
    for (name, how) in WRITTEN {
        let tape = Tape::compile(&peers(name, how)).unwrap();
        let render = |cull| {
            let s = sdfmarch::scene::RenderSettings { cull, ..settings };
            sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &s).unwrap()
        };
        let (a, b) = (render(true), render(false));
        let what = format!("{name} as {how:?}");
        common::agree::assert_cull_agrees(&what, &a, &b);
        let (ea, eb) = (a.stats.node_evals_per_pixel.unwrap(), b.stats.node_evals_per_pixel.unwrap());
        assert!(ea * 3.0 < eb, "{what}: {ea} node evaluations per pixel culled, {eb} unculled");
        if name == "c" {
            assert!(ea * 10.0 < eb, "{what}: {ea} node evaluations per pixel culled, {eb} unculled");
            let (sa, sb) = (a.stats.steps_per_pixel, b.stats.steps_per_pixel);
            assert!(sa <= 1.25 * sb, "{what}: {sa} steps per pixel culled, {sb} on exact values");
        }
        evals.push(ea);
    }
    // How a scene is written does not change what it costs: scene d's three writings run
    // the same instructions at every step.
    let d = &evals[2..];
    assert!(d.iter().all(|&e| e == d[0]), "scene d costs {d:?} node evaluations per pixel as roots, tree and chain");
}

/// The scene's field at `p` by the naive recursion, with primitive `removed` (if any) taken
/// out: its distance `+inf`, which a union or a smooth union passes over and an
/// intersection takes.
fn field_without(scene: &Scene, p: DVec3, removed: Option<NodeId>) -> f64 {
    fn node(scene: &Scene, id: NodeId, p: DVec3, removed: Option<NodeId>) -> f64 {
        let n = &scene.nodes()[id.index()];
        match n.kind {
            NodeKind::Primitive { .. } if Some(id) == removed => f64::INFINITY,
            NodeKind::Primitive { .. } => common::naive::node_ref(scene, id, p),
            NodeKind::Blend { blend, a, b } => {
                let local = n.transform.to_daffine().inverse().transform_point3(p);
                let d = blend_ref(&blend, node(scene, a, local, removed), node(scene, b, local, removed));
                d * n.transform.scale as f64
            }
            other => unimplemented!("{other:?}"),
        }
    }
    scene.roots().iter().map(|&r| node(scene, r, p, removed)).fold(f64::INFINITY, f64::min)
}

/// `cpu::active_primitives` names exactly the primitives whose removal from the scene
/// changes its field at the point (the naive recursion's, with that primitive's distance
/// made infinite), on molecule-like and forest-like scenes written each way, at points
/// near their surfaces, where several blend; and a frame's floor, the mean of their count
/// over its march steps, is one primitive a step exactly where hard unions join separate
/// spheres (the molecule's roots), and more where smooth blends join them.
#[test]
fn active_primitives_are_those_whose_removal_changes_the_field() {
    let scenes = Joined::ALL.into_iter().flat_map(|how| {
        [(format!("molecule {how:?}"), molecule(48, 3, how)), (format!("forest {how:?}"), forest(3, 5, how))]
    });
    let mut rng = Rng::new(41);
    for (what, scene) in scenes {
        let tape = Tape::compile(&scene).unwrap();
        let primitives: Vec<NodeId> = scene
            .node_ids()
            .filter(|&id| matches!(scene.nodes()[id.index()].kind, NodeKind::Primitive { .. }))
            .collect();
        let (mut points, mut blended) = (0, 0);
        while points < 150 {
            let b = tape.bounds();
            let p = b.center + rng.dvec(b.radius);
            let full = field_without(&scene, p, None);
            // Near the surface, where the blends are.
            if full.abs() > 0.05 * b.radius {
                continue;
            }
            points += 1;
            let expected: Vec<NodeId> =
                primitives.iter().copied().filter(|&id| field_without(&scene, p, Some(id)) != full).collect();
            let active = sdfmarch::cpu::active_primitives(&tape, p);
            assert_eq!(active, expected, "{what} at {p}: the field is {full}");
            blended += usize::from(active.len() > 1);
        }
        // Hard unions of separate parts (the molecule's roots) meet, but do not blend.
        assert!(blended > 10 || what == "molecule Roots", "{what}: {blended} of {points} points blend");
        if what.starts_with("molecule") {
            let (camera, settings) = common::models::molecule_view(24);
            let floor = sdfmarch::cpu::floor_per_step(&tape, &camera, &Default::default(), &settings).unwrap();
            let roots = what == "molecule Roots";
            assert!(if roots { floor == 1.0 } else { floor > 1.0 }, "{what}: a floor of {floor}");
        }
    }
}

/// A forest-like model costs near its floor however it is written: as a chain, a tree
/// and a list of roots, its primary rays' instructions per march step (the beams'
/// included) stay within twice the `2 floor - 1` that a perfect pruning would run
/// (`floor` primitives and the blends between them; `cpu::floor_per_step`), which is the
/// target of `docs/performance.md`, and the three writings within 1.75x of each other:
/// the chain and the tree run 5.2 and 5.3 instructions a step, the roots 8.5, which pay
/// for the ground plates, single primitives with no cells and no bound, visited wherever
/// their bounding spheres hold the point. Deterministic counters, CPU f32, 40 trees at
/// 128².
#[test]
fn forests_cost_near_their_floor_however_written() {
    let (camera, settings) = common::models::forest_view(128);
    let lighting = sdfmarch::scene::Lighting::default();
    let per_step: Vec<f64> = Joined::ALL
        .into_iter()
        .map(|how| {
            let tape = Tape::compile(&forest(40, 7, how)).unwrap();
            let f = sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &settings).unwrap();
            let floor = sdfmarch::cpu::floor_per_step(&tape, &camera, &lighting, &settings).unwrap();
            let per_step = f.stats.node_evals_per_pixel.unwrap() / f.stats.steps_per_pixel;
            let perfect = 2.0 * floor - 1.0;
            assert!(per_step <= 2.0 * perfect, "{how:?}: {per_step:.2} instructions a step, a floor of {perfect:.2}");
            per_step
        })
        .collect();
    let (lo, hi) = per_step.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    assert!(hi <= 1.75 * lo, "instructions a step as chain, tree and roots: {per_step:?}");
}

/// Tolerant pruning against the unpruned tape: the molecule's spheres in one chain,
/// blended by each kernel (the exponential one, whose support is infinite, is pruned only
/// so) and in two materials, give the object's value within the tolerance and its mix
/// within [`common::agree::MIX_TOLERANCE`] at points near the spheres' surfaces, where the leaves did
/// leave operands out (the values differ), and run under a fifth of the chain there.
#[test]
fn tolerant_cells_keep_smooth_chains_within_the_tolerance() {
    let (centres, r, k) = common::models::molecule_spheres(300, 4);
    for kernel in SmoothKernel::ALL.iter().copied() {
        let mut s = Scene::new();
        let mats =
            [Vec3::new(0.8, 0.3, 0.2), Vec3::new(0.2, 0.3, 0.8)].map(|c| s.add_material(Material::new(c)).unwrap());
        let spheres: Vec<NodeId> = centres
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let id = s.add_primitive(Primitive::Sphere { radius: r }, mats[i / 50 % 2]).unwrap();
                s.set_transform(id, Transform::from_translation(c)).unwrap();
                id
            })
            .collect();
        common::models::join(&mut s, spheres, |_| common::blend(BlendOp::SmoothUnion, k, kernel), Joined::Chain);
        let tape = Tape::compile(&s).unwrap();
        let tol = tolerance(&tape);
        let mut rng = Rng::new(11);
        let (mut s64, mut m64, mut s32) = (Vec::new(), Vec::new(), Vec::new());
        let (mut ran, mut differ) = (0u64, 0);
        let n = 3000;
        for i in 0..n {
            let dir = (DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - 1.0).normalize_or(DVec3::X);
            let p = centres[i % centres.len()].as_dvec3() + dir * (r as f64 + 0.02 * (rng.unit() - 0.5));
            let q = v3(p.x, p.y, p.z);
            let (v, evals, _) = eval_culled::<f64, f64>(&tape, q, &mut s64, 0);
            let exact = eval::<f64, f64>(&tape, q, &mut s64);
            assert!(near(v, exact, tol, false), "{kernel:?} at {p}: {v} against {exact}, tolerance {tol}");
            (ran, differ) = (ran + evals, differ + (v != exact) as usize);
            let q32 = q.cast::<f32>();
            let (v, exact) =
                (eval_culled::<f32, f32>(&tape, q32, &mut s32, 0).0, eval::<f32, f32>(&tape, q32, &mut s32));
            assert!(near(v, exact, tol, true), "{kernel:?} at {p}: {v} against {exact} in f32");
            let culled = eval_culled::<f64, Sample<f64>>(&tape, q, &mut m64, 0).0;
            assert_mix_near(&culled, &eval(&tape, q, &mut m64), tol, false, &format!("{kernel:?} at {p}"));
        }
        let (per_point, chain) = (ran as f64 / n as f64, tape.node_len() as f64);
        assert!(
            kernel != SmoothKernel::Exponential || differ > n / 20,
            "{kernel:?}: only {differ} of {n} values differ: the cells left little out"
        );
        assert!(per_point * 5.0 < chain, "{kernel:?}: {per_point} instructions a point, of {chain}");
    }
}

/// The floor of a window counts its own pixels' steps (`cpu::floor_per_step_in`): beside a
/// lone sphere, every one of whose steps one primitive makes, three overlapping spheres
/// in one smooth union take two or three at the steps near where they blend. So the
/// window over the lone sphere has a floor of 1, and the window over the blend one above
/// it.
#[test]
fn a_windows_floor_counts_its_own_pixels() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let sphere = |scene: &mut Scene, x: f32, y: f32| {
        let s = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
        scene.set_transform(s, Transform::from_translation(Vec3::new(x, y, 0.0))).unwrap();
        s
    };
    let lone = sphere(&mut scene, -2.0, 0.0);
    let (a, b, c) = (sphere(&mut scene, 1.6, -0.3), sphere(&mut scene, 2.2, 0.0), sphere(&mut scene, 1.8, 0.4));
    let ab = scene.add_blend(Blend::smooth_union(0.2), a, b).unwrap();
    let abc = scene.add_blend(Blend::smooth_union(0.2), ab, c).unwrap();
    scene.add_root(lone).unwrap();
    scene.add_root(abc).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let camera = Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 3.0);
    let settings = RenderSettings { width: 64, height: 32, shading: false, ..RenderSettings::default() };
    let floor = |x| {
        let window = Region { x, y: 0, width: 32, height: 32 };
        sdfmarch::cpu::floor_per_step_in(&tape, &camera, &Lighting::default(), &settings, window).unwrap()
    };
    let (left, right) = (floor(0), floor(32));
    assert_eq!(left, 1.0, "the lone sphere's window");
    assert!(right > 1.2, "the blend's window: a floor of {right}");
}
