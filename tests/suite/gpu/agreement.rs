//! The kernel's pictures and counters against the f32 CPU reference's: scenes, models,
//! stages, primitives, blends, stacks, materials, kernels and lights.

use super::{compare, micro_scene};
use crate::common;
use crate::common::agree::{ROUNDING, assert_agree, assert_cull_agrees};
use crate::common::gpu::{gpu_frame, shared};
use crate::common::scenes::{blob, many_roots, sample_primitive, tree};
use crate::common::settings;
use glam::Vec3;
use sdfmarch::Frame;
use sdfmarch::compile::{Instr, Tape};
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{
    BlendOp, Camera, Lighting, Material, Primitive, PrimitiveKind, RenderSettings, Scene, SceneFile, SmoothKernel,
    Stage, Stages, Transform,
};

/// Every shipped scene, GPU against the f32 CPU reference at 128x128.
#[test]
fn shipped_scenes_match_cpu() {
    let Some(mut r) = shared() else { return };
    for name in ["showcase", "primitives", "spheres-1024", "modifiers", "warps"] {
        let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
        let s = RenderSettings { width: 128, height: 128, ..f.settings };
        let tape = Tape::compile(&f.scene).unwrap();
        compare(name, &mut r, &tape, &f.camera, &f.lighting, &s);
    }
}

/// A floor of spheres without end (a repeat of counts 0 along x and z), seen in
/// perspective from above out to 25 away: the kernel takes the same candidate copies as the CPU, and
/// draws its picture with the same counters.
#[test]
fn an_endless_repeat_matches_cpu() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.8, 0.6, 0.3))).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
    let repeat = sdfmarch::scene::Modifier::Repeat { spacing: Vec3::new(1.0, 1.0, 0.8), counts: [0, 1, 0] };
    let floor = scene.add_modifier(repeat, ball).unwrap();
    scene.add_root(floor).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let camera = Camera {
        eye: Vec3::new(0.3, 3.0, 0.2),
        target: Vec3::new(2.0, -0.5, 4.0),
        up: Vec3::Y,
        projection: sdfmarch::scene::Projection::Perspective { fov_y_degrees: 50.0 },
    };
    let s = RenderSettings { max_distance: 25.0, ..settings(48) };
    let cpu = matches_cpu(&mut r, "an endless floor", &tape, &camera, &Lighting::default(), &s);
    assert!(cpu.stats.hits > 1000, "{}", cpu.stats);
}

/// The grids whose copies share their cells (`tests/suite/copies.rs`: a moved sphere on
/// a rotated, scaled frame, a box whose candidates' window is four an axis,
/// and two copies along x, a class each), seen from above and aside, shaded, at 96²: the
/// kernel folds each point into its own copy's class as the CPU does, draws its picture
/// and counts the same work. (One grazing pixel of the first settles on another copy's
/// sphere on one path, with or without shared cells: at this size it is within the
/// thousandth that the agreement spares.)
#[test]
fn shared_cells_match_cpu() {
    let Some(mut r) = shared() else { return };
    for (g, grid) in crate::copies::grids().iter().enumerate() {
        let tape = Tape::compile(&grid.scene()).unwrap();
        let half = grid.reach(0.0);
        let at = |x: f64, y: f64, z: f64| {
            grid.world(glam::DVec3::new(x * half.x, y * half.x.max(half.z), z * half.z)).as_vec3()
        };
        let camera = Camera::perspective_degrees(at(-0.7, 0.8, -1.0), at(0.2, 0.0, 0.2), 50.0);
        let s = RenderSettings { max_distance: 60.0, ..settings(96) };
        let what = format!("grid {g}");
        let cpu = matches_cpu(&mut r, &what, &tape, &camera, &Lighting::default(), &s);
        assert!(cpu.stats.hits > 300, "{what}: {}", cpu.stats);
        // The first grid's rays are clipped to its copies, with the stages that do it.
        let stages = if g == 0 { &[Stage::Clip, Stage::Regions][..] } else { &[] };
        for &stage in stages {
            let s = RenderSettings { stages: Stages::ALL.without(stage), ..s };
            let what = format!("grid {g} without {}", stage.name());
            matches_cpu(&mut r, &what, &tape, &camera, &Lighting::default(), &s);
        }
    }
}

/// Where the pixel cone is 1 or more (`copies::wide_cone`, from the eye, without the
/// beams), the kernel's rays clipped to the copies hit what the CPU's hit unclipped: no
/// box of the copies grown by such a tolerance bounds where a ray comes near.
#[test]
fn a_wide_pixel_cone_clips_as_the_cpu_steps_unclipped() {
    let Some(mut r) = shared() else { return };
    let (scene, camera, settings) = crate::copies::wide_cone();
    let tape = Tape::compile(&scene).unwrap();
    let stages = Stages::ALL.without(Stage::Beams);
    let clipped = RenderSettings { stages, ..settings };
    let unclipped = RenderSettings { stages: stages.without(Stage::Clip), ..settings };
    let gpu = gpu_frame(&mut r, &tape, &camera, &Lighting::default(), &clipped);
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &unclipped).unwrap();
    for (n, (g, c)) in gpu.depth.iter().zip(&cpu.depth).enumerate() {
        assert_eq!(g.is_finite(), c.is_finite(), "pixel {n}: {g} on the GPU, {c} unclipped on the CPU");
    }
    assert!(cpu.stats.hits > 500, "{}", cpu.stats);
}

/// Random trees with modifiers (mirrors and repeats among them) draw the f32 CPU's
/// picture, shaded (normals, materials and shadows through the modifiers), and count the
/// same steps and instructions per pixel, to the rounding that moves a step here and there
/// (a thousandth, as on the models).
#[test]
fn modified_trees_match_cpu_with_equal_counters() {
    let Some(mut r) = shared() else { return };
    let mut rng = common::Rng::new(41);
    let mut moved = 0;
    for n in 0..4 {
        let (tape, camera) = micro_scene(|s| random_tree(s, &mut rng, true));
        // A modifier of the value is an instruction; one that moves points closes its
        // candidate copies with a union of its own.
        let copies = |i: &Instr| matches!(i, Instr::Blend { closes_copies: true, .. });
        moved += tape.instrs().iter().filter(|i| copies(i)).count();
        assert!(tape.instrs().iter().any(|i| copies(i) || matches!(i, Instr::Modifier { .. })), "tree {n}");
        let what = format!("random modified tree {n}");
        matches_cpu(&mut r, &what, &tape, &camera, &Lighting::default(), &settings(48));
    }
    assert!(moved > 0, "the trees must hold a modifier that moves points");
}

/// `tape` rendered by the GPU and by the f32 CPU: the same picture (`assert_agree`, to
/// [`ROUNDING`]) and the same work (`assert_counters_close`); the CPU's frame.
fn matches_cpu(
    r: &mut Renderer,
    what: &str,
    tape: &Tape,
    camera: &Camera,
    lighting: &Lighting,
    s: &RenderSettings,
) -> Frame {
    let gpu = gpu_frame(r, tape, camera, lighting, s);
    let cpu = sdfmarch::cpu::render::<f32>(tape, camera, lighting, s).unwrap();
    assert_agree(what, &gpu, &cpu, ROUNDING);
    assert_counters_close(what, &gpu, &cpu);
    cpu
}

/// The GPU's steps and instructions per pixel within a thousandth of the CPU's, the
/// primary rays' and the shading's, or within four steps (or instructions) in the whole
/// frame where that is more: rounding moves a step here and there, a contact settled one
/// step sooner or later (a frame of under one step a pixel has a thousandth of a few
/// steps).
fn assert_counters_close(what: &str, gpu: &Frame, cpu: &Frame) {
    let (g, c) = (&gpu.stats, &cpu.stats);
    let pixels = (gpu.width * gpu.height) as f64;
    let close = |a: f64, b: f64| (a - b).abs() <= (1e-3 * b).max(4.0 / pixels);
    assert!(close(g.steps_per_pixel, c.steps_per_pixel), "{what}: steps {g} against {c}");
    let (ge, ce) = (g.node_evals_per_pixel.unwrap(), c.node_evals_per_pixel.unwrap());
    assert!(close(ge, ce), "{what}: {ge} instructions per pixel on the GPU, {ce} on the CPU");
    let (gs, cs) = (g.shadow_steps_per_pixel, c.shadow_steps_per_pixel);
    assert!(close(gs, cs), "{what}: {gs} shadow steps per pixel on the GPU, {cs} on the CPU");
    let (ge, ce) = (g.shading_evals_per_pixel, c.shading_evals_per_pixel);
    assert!(close(ge, ce), "{what}: {ge} shading instructions per pixel on the GPU, {ce} on the CPU");
}

/// Molecule-like and forest-like models, each way they are written, at the resolution
/// that their deep cells need: the kernel runs the same cells, draws the f32 CPU's picture
/// and counts the same steps and instructions per pixel, depth only and shaded.
#[test]
fn models_match_cpu_with_equal_counters() {
    use common::models::{Joined, forest, forest_view, molecule, molecule_view};
    let Some(mut r) = shared() else { return };
    for how in Joined::ALL {
        for (name, scene, (camera, settings)) in
            [("molecule", molecule(300, 2, how), molecule_view(64)), ("forest", forest(12, 2, how), forest_view(64))]
        {
            let tape = Tape::compile(&scene).unwrap();
            for shading in [false, true] {
                let s = RenderSettings { shading, ..settings };
                let what = format!("{name} as {how:?}, shading {shading}");
                matches_cpu(&mut r, &what, &tape, &camera, &Lighting::default(), &s);
            }
        }
    }
}

/// A molecule-like chain of 10 000 spheres, whose leaf cells keep more code than the
/// buffer holds as copies of the instructions (2^22): the buffer holds their indices,
/// which the kernel reads through, and it draws the f32 CPU's picture with the same
/// steps and instructions per pixel, depth only, at 32²: under 3 000 instructions a pixel
/// (2 069), where the same cells within a store of 2^22 run 8 304.
#[test]
fn leaf_codes_past_the_copies_are_read_through_their_indices() {
    use common::models::{Joined, molecule, molecule_view};
    let Some(mut r) = shared() else { return };
    let tape = Tape::compile(&molecule(10_000, 1, Joined::Chain)).unwrap();
    let stored = tape.cell_code().len();
    assert!(stored > 1 << 22, "{stored} instructions of leaf code: the copies would hold them");
    // llvmpipe's loop limit takes a leaf of no code of its own as the object's 20 000
    // instructions a step: 48 steps stay within sixteen times it.
    let (camera, settings) = molecule_view(32);
    let settings = RenderSettings { max_steps: 48, ..settings };
    let cpu = matches_cpu(&mut r, "10 000 spheres in a chain", &tape, &camera, &Lighting::default(), &settings);
    let evals = cpu.stats.node_evals_per_pixel.unwrap();
    assert!(evals < 3000.0, "{evals} instructions a pixel");
}

/// Each culling stage off alone, on the showcase (cells, beams, prunes, a plane) and the
/// peers' 1024 spheres as roots (clipping): the kernel draws the f32 CPU's picture, and
/// counts the same steps and instructions per pixel, the primary rays' and the shading's, so
/// the stages switch alike on both paths. The stages are bits of the configuration, not of the kernel key, so the showcase
/// takes one kernel, and the spheres two (without the tile lists, depth only, they walk
/// the objects' hierarchy).
#[test]
fn each_stage_switches_as_on_the_cpu() {
    let Some(mut r) = shared() else { return };
    let showcase = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let roots = common::peers::peers_file("d", common::peers::Written::Roots, 64);
    for (name, f) in [("showcase", showcase), ("d", roots)] {
        let tape = Tape::compile(&f.scene).unwrap();
        for stage in Stage::ALL {
            let s = RenderSettings { width: 64, height: 64, stages: Stages::ALL.without(stage), ..f.settings };
            let what = format!("{name} without {}", stage.name());
            matches_cpu(&mut r, &what, &tape, &f.camera, &f.lighting, &s);
        }
    }
}

/// 400 roots, spheres and boxes of two materials above a ground plane, seen at a slant
/// and lit with shadows (`common::scenes::many_roots`): normals, materials and shadows
/// walk the objects' hierarchy on the GPU as on the CPU, and both find the same minimum.
#[test]
fn many_roots_shade_as_on_the_cpu() {
    let Some(mut r) = shared() else { return };
    let (scene, camera) = many_roots();
    let tape = Tape::compile(&scene).unwrap();
    assert!(tape.features().hierarchy, "401 roots walk the hierarchy");
    let s = RenderSettings { width: 48, height: 48, ..RenderSettings::default() };
    compare("400 roots", &mut r, &tape, &camera, &Lighting::default(), &s);
}

/// Each primitive alone, rotated so that no face is axis-aligned with the view.
#[test]
fn every_primitive_matches_cpu() {
    let Some(mut r) = shared() else { return };
    for &kind in PrimitiveKind::ALL {
        let (tape, camera) = micro_scene(|s| {
            let m = s.add_material(Material::new(Vec3::new(0.7, 0.4, 0.3))).unwrap();
            let id = s.add_primitive(sample_primitive(kind), m).unwrap();
            let t = Transform { rotation: glam::Quat::from_rotation_y(0.4), ..Transform::IDENTITY };
            s.set_transform(id, t).unwrap();
            id
        });
        compare(kind.name(), &mut r, &tape, &camera, &Lighting::default(), &settings(128));
    }
}

/// Each blend, hard and smooth with every kernel, of a box and a sphere in two materials.
#[test]
fn every_blend_matches_cpu() {
    let Some(mut r) = shared() else { return };
    for &op in BlendOp::ALL {
        let kernels: &[SmoothKernel] = if op.is_smooth() { SmoothKernel::ALL } else { &[SmoothKernel::Quadratic] };
        for &kernel in kernels {
            let (tape, camera) = micro_scene(|s| {
                let m0 = s.add_material(Material::new(Vec3::new(0.8, 0.2, 0.2))).unwrap();
                let m1 = s
                    .add_material(Material { albedo: Vec3::new(0.2, 0.3, 0.9), roughness: 0.3, metalness: 0.5 })
                    .unwrap();
                let a = s.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.6) }, m0).unwrap();
                let b = s.add_primitive(Primitive::Sphere { radius: 0.75 }, m1).unwrap();
                s.set_transform(b, Transform::from_translation(Vec3::new(0.4, 0.35, 0.3))).unwrap();
                s.add_blend(common::blend(op, 0.15, kernel), a, b).unwrap()
            });
            let name = format!("{} {}", op.name(), kernel.name());
            compare(&name, &mut r, &tape, &camera, &Lighting::default(), &settings(128));
        }
    }
}

/// Scenes needing stacks of depth 1, 2 and 7 render like the CPU.
#[test]
fn stacks_of_every_depth_match_cpu() {
    let Some(mut r) = shared() else { return };
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.5, 3.0), Vec3::ZERO, 45.0);
    for leaves in [1, 2, 64] {
        let tape = Tape::compile(&tree(leaves, true)).unwrap();
        let name = format!("depth {}", tape.max_depth());
        compare(&name, &mut r, &tape, &camera, &Lighting::default(), &settings(128));
    }
}

/// A depth-only render's depths equal the shaded render's bit for bit, on the GPU and
/// the CPU, and its colour is the background.
#[test]
fn depth_only_depths_are_the_shaded_depths() {
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let shaded = RenderSettings { width: 48, height: 48, ..f.settings };
    let depth_only = RenderSettings { shading: false, ..shaded };
    let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let background = f.lighting.background.to_array().map(|c| sdfmarch::cpu::encode_srgb(c as f64));
    let mut frames = vec![(
        sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &shaded).unwrap(),
        sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &depth_only).unwrap(),
    )];
    if let Some(mut r) = shared() {
        let a = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &shaded);
        frames.push((a, gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &depth_only)));
    }
    for (full, depth) in &frames {
        assert_eq!(bits(&full.depth), bits(&depth.depth), "{}", depth.stats.device);
        assert!(depth.depth.iter().any(|d| d.is_finite()));
        for px in depth.color.pixels() {
            let diff = (0..3).map(|c| px.0[c].abs_diff(background[c])).max().unwrap();
            assert!(diff <= 1, "{}: a depth-only pixel is not the background", depth.stats.device);
        }
    }
}

/// A smooth union of one material and of two render like the CPU, which blends materials
/// in either case (the kernel of one material has no material stack).
#[test]
fn one_and_two_materials_match_cpu() {
    let Some(mut r) = shared() else { return };
    for materials in [1, 2] {
        let scene = blob(materials);
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO, 45.0);
        let tape = Tape::compile(&scene).unwrap();
        compare(&format!("{materials} materials"), &mut r, &tape, &camera, &Lighting::default(), &settings(64));
    }
}

/// Specialised, generic and generated kernels give the same pictures on the shipped
/// scenes and on random trees (every blend and kernel, prunes, transforms, and with
/// modifiers), with the same counters.
#[test]
fn kernels_agree() {
    let Some(mut r) = shared() else { return };
    let mut cases: Vec<(String, Tape, Camera, Lighting, RenderSettings)> = ["showcase", "primitives"]
        .iter()
        .map(|name| {
            let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
            let s = RenderSettings { width: 96, height: 96, ..f.settings };
            (name.to_string(), Tape::compile(&f.scene).unwrap(), f.camera, f.lighting, s)
        })
        .collect();
    let mut rng = common::Rng::new(19);
    for n in 0..3 {
        let (tape, camera) = micro_scene(|s| random_tree(s, &mut rng, false));
        cases.push((format!("random tree {n}"), tape, camera, Lighting::default(), settings(64)));
    }
    // One with modifiers: each tree is a kernel of its own to build, seconds on llvmpipe
    // (`modified_trees_match_cpu_with_equal_counters` has more).
    let (tape, camera) = micro_scene(|s| random_tree(s, &mut rng, true));
    cases.push(("random modified tree".into(), tape, camera, Lighting::default(), settings(64)));
    for (name, tape, camera, lighting, s) in &cases {
        let frames: Vec<Frame> = [KernelKind::Specialised, KernelKind::Generic, KernelKind::Generated]
            .iter()
            .map(|&kind| {
                r.set_kernel(kind);
                let f = gpu_frame(&mut r, tape, camera, lighting, s);
                // A tape with cells has no generated kernel: its code is per object.
                let ran = if kind == KernelKind::Generated && !tape.cells().is_empty() {
                    KernelKind::Specialised
                } else {
                    kind
                };
                assert_eq!(f.stats.kernel.as_deref(), Some(ran.name()), "{name}");
                f
            })
            .collect();
        r.set_kernel(KernelKind::Specialised);
        for (other, label) in [(&frames[1], "generic"), (&frames[2], "generated")] {
            assert_agree(&format!("{name}: specialised vs {label}"), &frames[0], other, ROUNDING);
            assert_eq!(frames[0].counts, other.counts, "{name}: {label} counts");
        }
    }
}

/// A random tree of 3 to 8 leaves under `micro_scene`, of every blend and kernel, with
/// transformed inner nodes; `modified`, about half of them under a random modifier (one
/// at least), over leaves of two materials.
fn random_tree(s: &mut Scene, rng: &mut common::Rng, modified: bool) -> sdfmarch::scene::NodeId {
    let m = s.add_material(Material::new(Vec3::new(0.7, 0.4, 0.3))).unwrap();
    // A modified tree mixes two materials, whose weights come from the modified values.
    let other = if modified { s.add_material(Material::new(Vec3::new(0.1, 0.5, 0.9))).unwrap() } else { m };
    let mut ids: Vec<_> = (0..3 + rng.below(6))
        .map(|k| {
            let m = if k % 2 == 0 { m } else { other };
            let shape = match rng.below(3) {
                0 => Primitive::Sphere { radius: rng.f32(0.15, 0.4) },
                1 => Primitive::Box { half_extents: Vec3::new(rng.f32(0.1, 0.35), 0.2, rng.f32(0.1, 0.35)) },
                _ => Primitive::Torus { major_radius: rng.f32(0.2, 0.4), minor_radius: 0.08 },
            };
            let id = s.add_primitive(shape, m).unwrap();
            s.set_transform(id, Transform::from_translation(rng.dvec(0.7).as_vec3())).unwrap();
            id
        })
        .collect();
    while ids.len() > 1 {
        let a = ids.remove(rng.below(ids.len()));
        let b = ids.remove(rng.below(ids.len()));
        let op = BlendOp::ALL[rng.below(BlendOp::ALL.len())];
        let kernel = SmoothKernel::ALL[rng.below(SmoothKernel::ALL.len())];
        let mut id = s.add_blend(common::blend(op, rng.f32(0.0, 0.1), kernel), a, b).unwrap();
        if rng.below(2) == 0 {
            s.set_transform(id, Transform::from_rotation(glam::Quat::from_rotation_y(rng.f32(0.0, 3.0)))).unwrap();
        }
        if modified && rng.below(2) == 0 {
            let modifier = common::scenes::random_modifier(rng, s, id);
            id = s.add_modifier(modifier, id).unwrap();
        }
        ids.push(id);
    }
    let modifiers = s.nodes().iter().filter(|n| matches!(n.kind, sdfmarch::scene::NodeKind::Modifier { .. })).count();
    match modified && modifiers == 0 {
        true => {
            let modifier = common::scenes::random_modifier(rng, s, ids[0]);
            s.add_modifier(modifier, ids[0]).unwrap()
        }
        false => ids[0],
    }
}

/// With culling, the GPU draws the same picture as without (to the tolerances of
/// `common::agree::assert_cull_agrees`), and runs fewer instructions; its counts equal the CPU
/// reference's. The picture without culling is the f32 CPU's, whose counters the GPU's
/// equal elsewhere (`each_stage_switches_as_on_the_cpu`): on llvmpipe the GPU's would
/// need the interpreter unrolled sixteen times, minutes of the driver's compile.
#[test]
fn culling_keeps_the_picture() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/spheres-1024.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let culled = RenderSettings { width: 64, height: 64, ..f.settings };
    let unculled = RenderSettings { cull: false, ..culled };
    let a = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &culled);
    let b = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &unculled).unwrap();
    assert_cull_agrees("spheres-1024 on the GPU", &a, &b);
    let (ea, eb) = (a.stats.node_evals_per_pixel.unwrap(), b.stats.node_evals_per_pixel.unwrap());
    assert!(ea * 10.0 < eb, "culled {ea} vs unculled {eb} node evaluations per pixel");
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &culled).unwrap();
    // Steps agree per pixel on all but 1% of pixels: the secant of a hit's refinement
    // divides by a difference of two distances, which near a silhouette (where the field
    // barely falls) turns the few-ulp differences of GPU arithmetic into another next
    // point. Evaluations agree in total to 1e-3: the f32 bound tests of object culling
    // round differently from the CPU's f64 ones, which changes the count, not the value.
    let same = a.counts.iter().zip(&cpu.counts).filter(|(x, y)| x[0] == y[0]).count();
    assert!(same * 100 >= a.counts.len() * 99, "GPU and CPU steps agree on only {same} pixels");
    let ec = cpu.stats.node_evals_per_pixel.unwrap();
    assert!((ea - ec).abs() <= 1e-3 * ec, "GPU {ea} vs CPU {ec} node evaluations per pixel");
}

/// A light's direction may have any non-zero length within f32's range (issue 31):
/// `(1, 2, 0.5)` times 1e19, whose squared length overflows f32, and times 1e-30, whose
/// squared length underflows it, light the scene as `(1, 2, 0.5)` does, byte for byte,
/// on the GPU and the f32 CPU.
#[test]
fn lights_of_any_length_light_alike() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    let s = RenderSettings { width: 48, height: 36, ..f.settings };
    let mut lit = |scale: f32| {
        let base = Vec3::new(1.0, 2.0, 0.5);
        let light = sdfmarch::scene::DirectionalLight { direction: base * scale, color: Vec3::ONE, shadows: true };
        let lighting = Lighting { lights: vec![light], ..f.lighting.clone() };
        lighting.validate().unwrap();
        let tape = Tape::compile(&f.scene).unwrap();
        let cpu = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &lighting, &s).unwrap();
        (r.render(&f.camera, &lighting, &s).unwrap().color, cpu.color)
    };
    let (gpu, cpu) = lit(1.0);
    for scale in [1e19, 1e-30] {
        let (g, c) = lit(scale);
        assert!(g == gpu, "GPU, direction times {scale}");
        assert!(c == cpu, "CPU, direction times {scale}");
    }
}
