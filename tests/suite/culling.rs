//! Culling by object bounds against the unculled evaluation, which is the oracle: the
//! values must be identical, not merely close, because a skipped object is one that
//! provably cannot lower the minimum.

use crate::common;

use common::Rng;
use common::agree::{assert_mix_near, near, tolerance};
use glam::Vec3;
use sdfmarch::Counter;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{eval, eval_culled, v3};
use sdfmarch::scene::{
    BlendOp, Camera, Lighting, Material, Primitive, Projection, RenderSettings, Scene, SceneFile, SmoothKernel, Stage,
    Stages, Transform,
};

/// Every shipped scene renders the same with and without culling (f32 CPU), to the
/// tolerances of `common::agree::assert_cull_agrees`, with as many times fewer tape
/// instructions as `docs/performance.md` gives at 128², to the percent (deterministic
/// counters).
#[test]
fn shipped_scenes_render_the_same() {
    for (name, size, saving) in [("showcase", 128, 40.93), ("primitives", 128, 22.94), ("spheres-1024", 128, 360.60)] {
        let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
        let tape = Tape::compile(&f.scene).unwrap();
        let culled = RenderSettings { width: size, height: size, ..f.settings };
        let a = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &culled).unwrap();
        let b = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &RenderSettings { cull: false, ..culled })
            .unwrap();
        common::agree::assert_cull_agrees(name, &a, &b);
        let ratio = b.stats.node_evals_per_pixel.unwrap() / a.stats.node_evals_per_pixel.unwrap();
        assert!((ratio / saving - 1.0).abs() <= 0.01, "{name}: culling saves {ratio:.2}x, not {saving}x");
    }
}

/// An object whose bounding sphere holds the point, but whose leaf cell there bounds it
/// above the minimum of the objects before it, runs no instruction: a ring of three
/// spheres of radius 2 about a blob of three at the origin costs, at points near the blob,
/// what the blob alone costs, and the value is the unculled one.
#[test]
fn an_object_whose_cell_is_beyond_the_minimum_runs_nothing() {
    let scene = |ring: bool| {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let group = |s: &mut Scene, at: [Vec3; 3]| {
            let ids: Vec<_> = at
                .iter()
                .map(|&c| {
                    let id = s.add_primitive(Primitive::Sphere { radius: 0.1 }, m).unwrap();
                    s.set_transform(id, Transform::from_translation(c)).unwrap();
                    id
                })
                .collect();
            let ab = s.add_blend(sdfmarch::scene::Blend::smooth_union(0.02), ids[0], ids[1]).unwrap();
            let abc = s.add_blend(sdfmarch::scene::Blend::smooth_union(0.02), ab, ids[2]).unwrap();
            s.add_root(abc).unwrap();
        };
        group(&mut s, [Vec3::ZERO, Vec3::new(0.12, 0.0, 0.0), Vec3::new(0.0, 0.12, 0.0)]);
        if ring {
            let at = |a: f32| Vec3::new(2.0 * a.cos(), 0.0, 2.0 * a.sin());
            group(&mut s, [at(0.0), at(2.1), at(4.2)]);
        }
        Tape::compile(&s).unwrap()
    };
    let (alone, both) = (scene(false), scene(true));
    assert!(!both.cells().is_empty() && both.objects().len() == 2);
    let mut rng = Rng::new(5);
    let mut stack = Vec::new();
    for _ in 0..200 {
        let p = rng.dvec(0.25);
        let q = v3(p.x, p.y, p.z);
        let (v, ran, _) = eval_culled::<f64, f64>(&both, q, &mut stack, 0);
        let (_, ran_alone, _) = eval_culled::<f64, f64>(&alone, q, &mut stack, 0);
        assert_eq!(v, eval::<f64, f64>(&both, q, &mut stack), "at {p}");
        assert_eq!(ran, ran_alone, "at {p}: {ran} instructions, {ran_alone} for the blob alone");
    }
}

/// Each culling stage turned off alone draws the picture of all of them on (f32 CPU, to
/// the tolerances of `assert_cull_agrees`), and changes some scene's counters: the
/// switches change what each stage leaves out, not the picture. (Not every stage saves work on every
/// scene: `docs/performance.md` measures each. Off alone, the tile lists also take
/// clipping and the beams with them.)
#[test]
fn each_stage_alone_draws_the_same_picture() {
    let mut changed = [false; 6];
    let shipped = |name: &str| SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
    // The peers' 1024 spheres as roots: no plane and no cells, where clipping pays.
    let roots = common::peers::peers_file("d", common::peers::Written::Roots, 96);
    for (name, f) in [("showcase", shipped("showcase")), ("spheres-1024", shipped("spheres-1024")), ("d", roots)] {
        let tape = Tape::compile(&f.scene).unwrap();
        let all = RenderSettings { width: 96, height: 96, ..f.settings };
        let full = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &all).unwrap();
        for (k, stage) in Stage::ALL.into_iter().enumerate() {
            let settings = RenderSettings { stages: Stages::ALL.without(stage), ..all };
            let frame = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &settings).unwrap();
            let what = format!("{name} without {}", stage.name());
            common::agree::assert_cull_agrees(&what, &frame, &full);
            let cost = |f: &sdfmarch::Frame| (f.stats.node_evals_per_pixel.unwrap(), f.stats.steps_per_pixel);
            let ((evals, steps), (evals_all, steps_all)) = (cost(&frame), cost(&full));
            changed[k] |= (evals, steps) != (evals_all, steps_all);
        }
    }
    for (stage, changed) in Stage::ALL.into_iter().zip(changed) {
        assert!(changed, "turning {} off changed no scene's counters", stage.name());
    }
}

/// Random scenes of several roots (bound and exact primitives, smooth blends of every
/// kernel, transforms with scale): the culled value and material agree with the unculled
/// ones at random points, within the cells' tolerance (`common::agree::tolerance`),
/// whichever object goes first, in f32 and f64. Every other scene has
/// more roots than `eval_culled` scans in turn, so that it walks their hierarchy.
#[test]
fn random_scenes_evaluate_alike() {
    let mut rng = Rng::new(41);
    for n in 0..40 {
        let roots = if n % 2 == 0 { 1 + rng.below(6) } else { 65 + rng.below(100) };
        let mut scene = Scene::new();
        let mats: Vec<_> =
            (0..3).map(|i| scene.add_material(Material::new(Vec3::splat(0.2 + 0.3 * i as f32))).unwrap()).collect();
        for _ in 0..roots {
            let mut prim = || {
                let shape = match rng.below(4) {
                    0 => Primitive::Sphere { radius: rng.f32(0.1, 0.6) },
                    1 => Primitive::Ellipsoid { radii: Vec3::new(rng.f32(0.05, 0.6), rng.f32(0.05, 0.6), 0.3) },
                    2 => Primitive::TriPrism { radius: rng.f32(0.1, 0.6), half_length: rng.f32(0.05, 0.5) },
                    _ => Primitive::Box { half_extents: Vec3::new(rng.f32(0.1, 0.5), 0.2, rng.f32(0.1, 0.5)) },
                };
                let id = scene.add_primitive(shape, mats[rng.below(3)]).unwrap();
                let t = Transform {
                    translation: rng.dvec(2.0).as_vec3(),
                    rotation: glam::Quat::from_rotation_z(rng.f32(0.0, 3.0)),
                    scale: rng.f32(0.5, 2.0),
                };
                scene.set_transform(id, t).unwrap();
                id
            };
            let (a, b) = (prim(), prim());
            let op = [BlendOp::SmoothUnion, BlendOp::Union, BlendOp::SmoothSubtraction, BlendOp::Xor][rng.below(4)];
            let kernel = SmoothKernel::ALL[rng.below(3)];
            let root = scene.add_blend(common::blend(op, rng.f32(0.0, 0.3), kernel), a, b).unwrap();
            scene.add_root(root).unwrap();
        }
        let tape = Tape::compile(&scene).unwrap();
        let tol = tolerance(&tape);
        let (mut s64, mut s32) = (Vec::new(), Vec::new());
        let (mut m64, mut m32) = (Vec::new(), Vec::new());
        for _ in 0..300 {
            let p = rng.dvec(4.0);
            let q = v3(p.x, p.y, p.z);
            // Any object may go first; the value and the tie-breaking must not change.
            let first = rng.below(tape.objects().len());
            let (v, exact) =
                (eval_culled::<f64, f64>(&tape, q, &mut s64, first).0, eval::<f64, f64>(&tape, q, &mut s64));
            assert!(near(v, exact, tol, false), "at {p}: {v} against {exact}");
            let q32 = q.cast::<f32>();
            let (v, exact) =
                (eval_culled::<f32, f32>(&tape, q32, &mut s32, first).0, eval::<f32, f32>(&tape, q32, &mut s32));
            assert!(near(v, exact, tol, true), "at {p}: {v} against {exact} in f32");
            let culled = eval_culled::<f64, sdfmarch::cpu::Sample<f64>>(&tape, q, &mut m64, first).0;
            assert_mix_near(&culled, &eval(&tape, q, &mut m64), tol, false, &format!("at {p}"));
            let culled = eval_culled::<f32, sdfmarch::cpu::Sample<f32>>(&tape, q32, &mut m32, first).0;
            assert_mix_near(&culled, &eval(&tape, q32, &mut m32), tol, true, &format!("at {p} in f32"));
        }
    }
}

/// Random trees (every blend and kernel, transforms with scale on inner nodes, shared
/// subtrees): with the tape's prunes taken, the value and material agree with the
/// canonical unpruned evaluation at random points within the cells' tolerance, in f32 and
/// f64; and prunes do fire.
#[test]
fn random_trees_prune_alike() {
    let mut rng = Rng::new(77);
    let (mut ran, mut full) = (0u64, 0u64);
    for _ in 0..60 {
        let mut scene = Scene::new();
        let mats: Vec<_> =
            (0..3).map(|i| scene.add_material(Material::new(Vec3::splat(0.2 + 0.3 * i as f32))).unwrap()).collect();
        let mut ids = Vec::new();
        for _ in 0..2 + rng.below(10) {
            let shape = match rng.below(3) {
                0 => Primitive::Sphere { radius: rng.f32(0.05, 0.5) },
                1 => Primitive::Ellipsoid { radii: Vec3::new(rng.f32(0.05, 0.5), rng.f32(0.05, 0.5), 0.2) },
                _ => Primitive::Box { half_extents: Vec3::new(rng.f32(0.05, 0.4), 0.2, rng.f32(0.05, 0.4)) },
            };
            let id = scene.add_primitive(shape, mats[rng.below(3)]).unwrap();
            scene.set_transform(id, Transform::from_translation(rng.dvec(2.5).as_vec3())).unwrap();
            ids.push(id);
        }
        while ids.len() > 1 {
            let a = ids.remove(rng.below(ids.len()));
            // Now and then an operand is shared rather than consumed.
            let b = if rng.below(6) == 0 { ids[rng.below(ids.len())] } else { ids.remove(rng.below(ids.len())) };
            let op = BlendOp::ALL[rng.below(BlendOp::ALL.len())];
            let kernel = SmoothKernel::ALL[rng.below(3)];
            let id = scene.add_blend(common::blend(op, rng.f32(0.0, 0.2), kernel), a, b).unwrap();
            if rng.below(3) == 0 {
                let t = Transform {
                    translation: rng.dvec(0.5).as_vec3(),
                    rotation: glam::Quat::from_rotation_y(rng.f32(0.0, 3.0)),
                    scale: rng.f32(0.5, 2.0),
                };
                scene.set_transform(id, t).unwrap();
            }
            ids.push(id);
        }
        scene.add_root(ids[0]).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        let tol = tolerance(&tape);
        let (mut s64, mut s32, mut m64, mut m32) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..200 {
            let p = rng.dvec(4.0);
            let q = v3(p.x, p.y, p.z);
            let (v, evals, _) = eval_culled::<f64, f64>(&tape, q, &mut s64, 0);
            let exact = eval::<f64, f64>(&tape, q, &mut s64);
            assert!(near(v, exact, tol, false), "at {p}: {v} against {exact}");
            (ran, full) = (ran + evals, full + tape.node_len() as u64);
            let q32 = q.cast::<f32>();
            let (v, exact) =
                (eval_culled::<f32, f32>(&tape, q32, &mut s32, 0).0, eval::<f32, f32>(&tape, q32, &mut s32));
            assert!(near(v, exact, tol, true), "at {p}: {v} against {exact} in f32");
            let culled = eval_culled::<f64, sdfmarch::cpu::Sample<f64>>(&tape, q, &mut m64, 0).0;
            assert_mix_near(&culled, &eval(&tape, q, &mut m64), tol, false, &format!("at {p}"));
            let culled = eval_culled::<f32, sdfmarch::cpu::Sample<f32>>(&tape, q32, &mut m32, 0).0;
            assert_mix_near(&culled, &eval(&tape, q32, &mut m32), tol, true, &format!("at {p} in f32"));
        }
    }
    assert!(ran * 10 < full * 9, "prunes saved too little to be exercised: {ran} of {full} instructions");
}

/// The per-pixel counters add up to the frame's statistics, and the heatmap is written
/// at the frame's size.
#[test]
fn counters_add_up_and_heatmap_is_written() {
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let s = RenderSettings { width: 24, height: 20, ..f.settings };
    let frame = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &s).unwrap();
    let n = frame.counts.len() as f64;
    assert_eq!(frame.counts.len(), 24 * 20);
    let steps: f64 = frame.counts.iter().map(|c| c[0] as f64).sum();
    let evals: f64 = frame.counts.iter().map(|c| c[1] as f64).sum();
    // With the beams' shares, which culling (on in this file) adds.
    let (beam_steps, beam_evals) =
        (frame.stats.beam_steps_per_pixel.unwrap(), frame.stats.beam_evals_per_pixel.unwrap());
    assert!(beam_steps > 0.0 && beam_evals > 0.0);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
    assert!(close(steps / n + beam_steps, frame.stats.steps_per_pixel));
    assert!(close(evals / n + beam_evals, frame.stats.node_evals_per_pixel.unwrap()));
    let path = std::env::temp_dir().join(format!("sdfmarch-heatmap-{}.png", std::process::id()));
    frame.save_heatmap(Counter::Evals, &path).unwrap();
    let img = image::open(&path).unwrap().to_rgba8();
    std::fs::remove_file(&path).unwrap();
    assert_eq!((img.width(), img.height()), (24, 20));
    // The ramp's ends: the darkest pixel counted the fewest instructions, the brightest the most.
    let luma = |p: &image::Rgba<u8>| p[0] as u32 * 299 + p[1] as u32 * 587 + p[2] as u32 * 114;
    let (dark, bright) = (0..24 * 20).fold((0, 0), |(d, b), i| {
        let at = |i: usize| img.get_pixel(i as u32 % 24, i as u32 / 24);
        (if luma(at(i)) < luma(at(d)) { i } else { d }, if luma(at(i)) > luma(at(b)) { i } else { b })
    });
    let evals: Vec<u32> = frame.counts.iter().map(|c| c[1]).collect();
    assert_eq!(evals[dark], *evals.iter().min().unwrap());
    assert_eq!(evals[bright], *evals.iter().max().unwrap());
}

/// Two coincident roots of different materials: the earlier root's material wins, as in
/// the union chain, whichever object the culled evaluation tries first.
#[test]
fn coincident_roots_keep_the_first_material() {
    let mut scene = Scene::new();
    let m0 = scene.add_material(Material::new(Vec3::new(1.0, 0.0, 0.0))).unwrap();
    let m1 = scene.add_material(Material::new(Vec3::new(0.0, 0.0, 1.0))).unwrap();
    for m in [m0, m1] {
        let id = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
        scene.add_root(id).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    let mut stack = Vec::new();
    let mut rng = Rng::new(5);
    for _ in 0..200 {
        let p = rng.dvec(3.0);
        let q = v3(p.x, p.y, p.z);
        let reference: sdfmarch::cpu::Sample<f64> = eval(&tape, q, &mut stack);
        assert_eq!(reference.material, m0.index() as u32);
        for first in 0..2 {
            let (culled, _, winner) = eval_culled::<f64, sdfmarch::cpu::Sample<f64>>(&tape, q, &mut stack, first);
            assert_eq!((culled, winner), (reference, 0));
        }
    }
}

/// A ray hits where its pixel cone touches a surface, and that may lie outside the
/// surface's bounding sphere: a lone sphere seen orthographically (so that the tolerance
/// is the same on every ray) is hit by the rays that pass it within half the tolerance and
/// missed by those that pass it by more than twice, with and without culling (closed form:
/// a ray at distance `h` from the centre passes the surface by `h - r`).
#[test]
fn near_misses_within_the_cone_hit() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::splat(0.7))).unwrap();
    let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    scene.add_root(s).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let mut camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0);
    camera.projection = Projection::Orthographic { height: 2.5 };
    let size = 96;
    let settings = RenderSettings { width: size, height: size, epsilon: 0.5, ..RenderSettings::default() };
    let tol = camera.pixel_footprint(size).1 * settings.epsilon as f64;
    let (mut near, mut far) = (0, 0);
    for cull in [true, false] {
        let f =
            sdfmarch::cpu::render::<f64>(&tape, &camera, &Lighting::default(), &RenderSettings { cull, ..settings })
                .unwrap();
        for j in 0..size {
            for i in 0..size {
                let (o, d) = camera.ray(i, j, size, size);
                let gap = o.cross(d).length() - 1.0;
                let hit = f.depth[(j * size + i) as usize].is_finite();
                if gap > 0.0 && gap < 0.5 * tol {
                    near += 1;
                    assert!(
                        hit,
                        "cull {cull}: pixel ({i}, {j}) passes {gap:e} from the sphere, under tolerance {tol:e}"
                    );
                } else if gap > 2.0 * tol {
                    far += 1;
                    assert!(
                        !hit,
                        "cull {cull}: pixel ({i}, {j}) passes {gap:e} from the sphere, over tolerance {tol:e}"
                    );
                }
            }
        }
    }
    assert!(near >= 4, "only {near} rays pass within the tolerance");
    assert!(far > 0);
}

/// `TileLists::visible_objects` counts the distinct objects over every tile's list.
#[test]
fn visible_objects_are_the_distinct_listed_ones() {
    let f = SceneFile::load("examples/scenes/spheres-1024.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    for (camera, size) in
        [(f.camera, 128), (Camera::perspective_degrees(Vec3::new(0.3, 0.2, 1.5), Vec3::new(2.0, 0.0, -1.0), 30.0), 64)]
    {
        let lists = sdfmarch::compile::TileLists::build(&tape, &camera, size, size, (1e-3, 0.0), 1e3).unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for j in 0..size {
            for i in 0..size {
                seen.extend(lists.list(i, j).iter().copied());
            }
        }
        assert_eq!(lists.visible_objects(), seen.len());
        assert!(
            seen.len() < tape.objects().len() || size == 128,
            "the close-up sees {} of {}",
            seen.len(),
            tape.objects().len()
        );
    }
}

/// The first point of the ray `(o, d)` where the scene's exact f64 distance falls to the
/// hit tolerance `cone t + flat`, before `far`: the oracle's sphere trace, whose plain
/// steps cannot pass it since the distance is exact and changes by at most 1 per unit.
fn first_contact(tape: &Tape, o: glam::DVec3, d: glam::DVec3, (cone, flat): (f64, f64), far: f64) -> Option<f64> {
    let mut t = 0.0;
    while t < far {
        let g = sdfmarch::cpu::distance(tape, o + d * t) - (cone * t + flat);
        if g < 1e-9 {
            return Some(t);
        }
        t += g / (1.0 + cone);
    }
    None
}

/// Every block's span (`compile::Spans`) holds the first contact of each of its rays
/// with the tolerance, found by an exact f64 sphere trace; and it is of use: hit rays
/// start at least 90% of the way to their contact, and most blocks that no ray hits are
/// marked as missing altogether. Smooth chains (celled objects), roots
/// and an intersection, seen in perspective and orthographically.
#[test]
fn beam_spans_hold_every_contact() {
    let mut rng = Rng::new(7);
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let sphere = |scene: &mut Scene, rng: &mut Rng| {
        let s = scene.add_primitive(Primitive::Sphere { radius: rng.range(0.1, 0.3) as f32 }, m).unwrap();
        let at = Vec3::new(rng.range(-1.0, 1.0) as f32, rng.range(-1.0, 1.0) as f32, rng.range(-0.5, 0.5) as f32);
        scene.set_transform(s, Transform::from_translation(at)).unwrap();
        s
    };
    let mut chain = sphere(&mut scene, &mut rng);
    for _ in 0..7 {
        let next = sphere(&mut scene, &mut rng);
        chain =
            scene.add_blend(common::blend(BlendOp::SmoothUnion, 0.05, SmoothKernel::Quadratic), chain, next).unwrap();
    }
    scene.add_root(chain).unwrap();
    for _ in 0..3 {
        let s = sphere(&mut scene, &mut rng);
        scene.add_root(s).unwrap();
    }
    let cube = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.25) }, m).unwrap();
    scene.set_transform(cube, Transform::from_translation(Vec3::new(0.8, -0.8, 0.0))).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 0.32 }, m).unwrap();
    scene.set_transform(ball, Transform::from_translation(Vec3::new(0.8, -0.8, 0.0))).unwrap();
    let rounded =
        scene.add_blend(common::blend(BlendOp::Intersection, 0.0, SmoothKernel::Quadratic), cube, ball).unwrap();
    scene.add_root(rounded).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let ortho = Camera {
        projection: Projection::Orthographic { height: 3.0 },
        ..Camera::perspective_degrees(Vec3::new(0.2, 0.1, 3.0), Vec3::ZERO, 40.0)
    };
    let far = 10.0;
    for (camera, size) in [(Camera::perspective_degrees(Vec3::new(0.2, 0.1, 3.0), Vec3::ZERO, 60.0), 64), (ortho, 48)] {
        let (cone, flat) = camera.pixel_footprint(size);
        let eps = RenderSettings::default().epsilon as f64;
        let tolerance = (cone * eps, flat * eps);
        let lists = sdfmarch::compile::TileLists::build(&tape, &camera, size, size, tolerance, far).unwrap();
        let (mut hits, mut skipped, mut sky, mut sky_marked) = (0, 0.0, 0, 0);
        for j in 0..size {
            for i in 0..size {
                let (o, d) = camera.ray(i, j, size, size);
                let [start, end] = lists.spans.span(i, j);
                match first_contact(&tape, o, d, tolerance, far) {
                    Some(contact) => {
                        assert!(
                            start as f64 <= contact && contact <= end as f64,
                            "pixel ({i}, {j}) runs over {start}..{end}, which misses its contact at {contact}"
                        );
                        hits += 1;
                        skipped += start as f64 / contact;
                    }
                    None => {
                        let block = sdfmarch::compile::BLOCK_SIZE;
                        let (bi, bj) = (i - i % block, j - j % block);
                        let block_misses = (bj..(bj + block).min(size))
                            .flat_map(|y| (bi..(bi + block).min(size)).map(move |x| (x, y)))
                            .all(|(x, y)| {
                                let (o, d) = camera.ray(x, y, size, size);
                                first_contact(&tape, o, d, tolerance, far).is_none()
                            });
                        if block_misses {
                            sky += 1;
                            sky_marked += (start == f32::MAX) as u32;
                        }
                    }
                }
            }
        }
        assert!(hits > 200 && sky > 200, "{hits} hits and {sky} sky pixels");
        assert!(skipped / hits as f64 > 0.9, "hit rays start {:.3} of the way to their contact", skipped / hits as f64);
        assert!(sky_marked as f64 > 0.8 * sky as f64, "{sky_marked} of {sky} pixels of blocks that miss are marked");
    }
}
