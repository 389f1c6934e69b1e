//! The GPU kernel against the CPU reference, on whatever adapter wgpu finds (lavapipe in
//! CI, where `SDFMARCH_REQUIRE_GPU=1` turns a missing adapter into a failure). The CPU
//! reference here runs in f32, the kernel's precision, with the same algorithm step for
//! step, so the two differ only by rounding: `common::agree::ROUNDING` says how much.

mod common;

use common::agree::{ROUNDING, assert_agree, assert_cull_agrees};
use common::gpu::{POISON_COLOR, POISON_COUNT, adapter, gpu_frame, poison, renderer, shared};
use common::scenes::{blob, sample_primitive, tree};
use common::{Rng, settings};
use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{COLOR_FORMAT, KernelKind, Pass, RenderTargets, Renderer, WIDE_COUNTS_FORMAT};
use sdfmarch::scene::{
    Blend, BlendOp, Camera, Lighting, Material, Primitive, PrimitiveKind, RenderSettings, Scene, SceneFile,
    SmoothKernel, Stages, Transform,
};
use sdfmarch::{Error, Frame, GpuError};

/// Renders on the GPU and on the f32 CPU reference, and holds the two to [`ROUNDING`].
fn compare(name: &str, r: &mut Renderer, tape: &Tape, camera: &Camera, lighting: &Lighting, s: &RenderSettings) {
    let gpu = gpu_frame(r, tape, camera, lighting, s);
    let cpu = sdfmarch::cpu::render::<f32>(tape, camera, lighting, s).expect("CPU render");
    assert_agree(name, &gpu, &cpu, ROUNDING);
}

/// Every shipped scene, GPU against the f32 CPU reference at 128x128.
#[test]
fn shipped_scenes_match_cpu() {
    let Some(mut r) = shared() else { return };
    for name in ["showcase", "primitives", "spheres-1024"] {
        let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
        let s = RenderSettings { width: 128, height: 128, ..f.settings };
        let tape = Tape::compile(&f.scene).unwrap();
        compare(name, &mut r, &tape, &f.camera, &f.lighting, &s);
    }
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
                let gpu = gpu_frame(&mut r, &tape, &camera, &Lighting::default(), &s);
                let cpu = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &s).unwrap();
                assert_agree(&what, &gpu, &cpu, ROUNDING);
                let (g, c) = (&gpu.stats, &cpu.stats);
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * b;
                assert!(close(g.steps_per_pixel, c.steps_per_pixel), "{what}: steps {g:?} against {c:?}");
                let (ge, ce) = (g.node_evals_per_pixel.unwrap(), c.node_evals_per_pixel.unwrap());
                assert!(close(ge, ce), "{what}: {ge} instructions per pixel on the GPU, {ce} on the CPU");
            }
        }
    }
}

/// Each culling stage off alone, on the showcase (cells, beams, prunes, a plane) and the
/// peers' 1024 spheres as roots (clipping): the kernel draws the f32 CPU's picture, and
/// counts the same steps and instructions per pixel, so the stages switch alike on both
/// paths. The stages are bits of the configuration, not of the kernel key, so the showcase
/// takes one kernel, and the spheres two (without the tile lists, depth only, they walk
/// the objects' hierarchy).
#[test]
fn each_stage_switches_as_on_the_cpu() {
    let Some(mut r) = shared() else { return };
    let showcase = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let roots = common::peers::peers_file("d", common::peers::Written::Roots, 64);
    for (name, f) in [("showcase", showcase), ("d", roots)] {
        let tape = Tape::compile(&f.scene).unwrap();
        for (stage, _) in Stages::ALL.named() {
            let stages = Stages::ALL.with(stage, false).unwrap();
            let s = RenderSettings { width: 64, height: 64, stages, ..f.settings };
            let what = format!("{name} without {stage}");
            let gpu = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &s);
            let cpu = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &s).unwrap();
            assert_agree(&what, &gpu, &cpu, ROUNDING);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * b;
            let (g, c) = (&gpu.stats, &cpu.stats);
            assert!(close(g.steps_per_pixel, c.steps_per_pixel), "{what}: steps {g:?} against {c:?}");
            let (ge, ce) = (g.node_evals_per_pixel.unwrap(), c.node_evals_per_pixel.unwrap());
            assert!(close(ge, ce), "{what}: {ge} instructions per pixel on the GPU, {ce} on the CPU");
        }
    }
}

/// An OpenGL device (Mesa's, through EGL) has no write-only `rg32uint` storage textures
/// and renders to no `R32Float` attachment (issue 17: it used to fail inside wgpu on a bind
/// group layout, and then to be refused). The compute kernel stores its counters as
/// `WIDE_COUNTS_FORMAT` there and draws what the f32 CPU draws, shaded (with the normals
/// and materials of the surface plane) and depth only, with its kernel built ahead by
/// `prepare` or on first use; the fragment pass, which draws into attachments, is
/// refused by name.
#[test]
fn an_opengl_device_draws_what_the_cpu_draws() {
    let Some(adapter) = common::gpu::gl_adapter() else { return };
    let descriptor = wgpu::DeviceDescriptor { required_limits: adapter.limits(), ..Default::default() };
    let (device, queue) = pollster::block_on(adapter.request_device(&descriptor)).unwrap();
    let mut r = Renderer::new(&device, &queue).unwrap();
    let counts = RenderTargets::new(&device, 8, 8).unwrap().counts().map(|t| t.format());
    assert_eq!(counts, Some(WIDE_COUNTS_FORMAT), "{}", adapter.get_info().name);
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    r.upload(&tape).unwrap();
    for shading in [true, false] {
        let s = RenderSettings { width: 48, height: 48, shading, ..f.settings };
        if shading {
            r.prepare(&f.lighting, &s).unwrap();
        }
        compare(&format!("OpenGL, shading {shading}"), &mut r, &tape, &f.camera, &f.lighting, &s);
    }
    r.set_pass(Pass::Fragment);
    let s = RenderSettings { width: 48, height: 48, ..f.settings };
    match r.render(&f.camera, &f.lighting, &s) {
        Err(Error::Gpu(GpuError::Target(what))) => assert!(what.contains("R32Float"), "{what}"),
        other => panic!("the fragment pass on OpenGL: {:?}", other.map(|f| f.stats)),
    }
}

/// 102 400 roots, shaded (issue 17): on llvmpipe a pixel's worst case passes what even
/// the unrolled interpreter covers, so the frame is refused with `LoopLimit` (it used to
/// draw some pixels wrong, with `Ok`); depth only, over tile lists of a few hundred
/// objects, it renders, as on the CPU. Other adapters have no such limit and render both.
#[test]
fn past_llvmpipes_loop_limit_a_frame_is_refused() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::splat(0.6))).unwrap();
    for k in 0..320 * 320 {
        let s = scene.add_primitive(Primitive::Sphere { radius: 0.004 }, m).unwrap();
        let at = Vec3::new((k % 320) as f32 * 0.01 - 1.6, (k / 320) as f32 * 0.01 - 1.6, 0.0);
        scene.set_transform(s, Transform::from_translation(at)).unwrap();
        scene.add_root(s).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    // Looking straight down from close up, so that each tile lists about a hundred.
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 0.3), Vec3::ZERO, 40.0);
    let shaded = settings(32);
    r.upload(&tape).unwrap();
    let result = r.render(&camera, &Lighting::default(), &shaded);
    if r.is_software() {
        match result {
            Err(Error::Gpu(GpuError::LoopLimit { worst, limit })) => assert!(worst > limit, "{worst} against {limit}"),
            other => panic!("expected a loop-limit error on llvmpipe, got {:?}", other.map(|f| f.stats)),
        }
    } else {
        let cpu = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &shaded).unwrap();
        assert_agree("102 400 roots, shaded", &result.unwrap(), &cpu, ROUNDING);
    }
    let depth_only = RenderSettings { shading: false, ..shaded };
    compare("102 400 roots, depth only", &mut r, &tape, &camera, &Lighting::default(), &depth_only);
}

/// 400 roots, spheres and boxes of two materials above a ground plane, seen at a slant
/// and lit with shadows: normals, materials and shadows walk the objects' hierarchy on
/// the GPU as on the CPU, and both find the same minimum.
#[test]
fn many_roots_shade_as_on_the_cpu() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let mats =
        [Vec3::new(0.8, 0.3, 0.2), Vec3::new(0.2, 0.5, 0.9)].map(|c| scene.add_material(Material::new(c)).unwrap());
    let ground = scene.add_primitive(Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, mats[0]).unwrap();
    scene.add_root(ground).unwrap();
    for i in 0..400 {
        let (x, z) = ((i % 20) as f32 * 0.5 - 4.75, (i / 20) as f32 * 0.5 - 4.75);
        let shape = match i % 3 {
            0 => Primitive::Box { half_extents: Vec3::new(0.15, 0.1 + 0.05 * (i % 5) as f32, 0.15) },
            _ => Primitive::Sphere { radius: 0.12 + 0.02 * (i % 4) as f32 },
        };
        let id = scene.add_primitive(shape, mats[i % 2]).unwrap();
        scene.set_transform(id, Transform::from_translation(Vec3::new(x, 0.2, z))).unwrap();
        scene.add_root(id).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    assert!(tape.features().hierarchy, "401 roots walk the hierarchy");
    let camera = Camera::perspective_degrees(Vec3::new(3.0, 4.0, 7.0), Vec3::ZERO, 50.0);
    let s = RenderSettings { width: 48, height: 48, ..RenderSettings::default() };
    compare("400 roots", &mut r, &tape, &camera, &Lighting::default(), &s);
}

fn micro_scene(build: impl FnOnce(&mut Scene) -> sdfmarch::scene::NodeId) -> (Tape, Camera) {
    let mut scene = Scene::new();
    let root = build(&mut scene);
    scene.add_root(root).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(2.2, 1.8, 3.0), Vec3::ZERO, 40.0);
    (Tape::compile(&scene).unwrap(), camera)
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

/// Every pixel is written: targets poisoned beforehand hold no poison afterwards.
#[test]
fn every_pixel_is_written() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let (w, h) = (67, 45); // not multiples of the 8x8 workgroup
    let s = RenderSettings { width: w, height: h, ..f.settings };
    let targets = RenderTargets::new(r.device(), w, h).unwrap().with_surface();
    poison(&r, &targets);
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    r.render_to(&targets, &f.camera, &f.lighting, &s).unwrap();
    let sdfmarch::gpu::Readback { color, depth, counts, normals, material_ids, .. } = r.read_targets(&targets).unwrap();
    assert!(color.chunks(4).all(|c| c != POISON_COLOR), "a colour texel kept its poison");
    assert!(color.chunks(4).all(|c| c[3] == 255), "alpha not written");
    assert!(depth.iter().all(|d| !d.is_nan()), "a depth texel kept its poison");
    assert!(counts.iter().flatten().all(|&c| c != POISON_COUNT), "a counter texel kept its poison");
    let (normals, materials) = (normals.unwrap(), material_ids.unwrap());
    // The poison's bits are a NaN normal and a material past the scene's.
    let count = f.scene.materials().len() as u32;
    assert!(normals.iter().flatten().all(|n| !n.is_nan()), "a normal kept its poison");
    assert!(materials.iter().zip(&depth).all(|(&m, d)| if d.is_finite() { m < count } else { m == u32::MAX }));
}

/// Targets with a surface plane in a caller's colour texture (the viewer's) get the f32
/// CPU's normals and material ids (`tests/conformance.rs` holds them to the closed-form
/// normals), and zero and `u32::MAX` on a miss. With the plane, shading off and the
/// fragment pass are refused by name, rather than leaving it unwritten.
#[test]
fn the_surface_plane_holds_the_cpus_normals_and_materials() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let red = scene.add_material(Material::new(Vec3::new(0.8, 0.1, 0.1))).unwrap();
    let blue = scene.add_material(Material::new(Vec3::new(0.1, 0.1, 0.8))).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 0.6 }, red).unwrap();
    let cube = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.4) }, blue).unwrap();
    scene.set_transform(cube, Transform::from_translation(Vec3::new(1.5, 0.0, 0.0))).unwrap();
    let root = scene.add_blend(Blend::smooth_union(0.2), ball, cube).unwrap();
    scene.add_root(root).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.5, 0.4, 4.0), Vec3::new(0.5, 0.0, 0.0), 45.0);
    let tape = Tape::compile(&scene).unwrap();
    r.upload(&tape).unwrap();
    let s = settings(96);
    let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC;
    let color = color_texture(r.device(), 96, 96, usage);
    let targets = RenderTargets::with_color(r.device(), color).unwrap().with_surface();
    let gpu = r.render_to(&targets, &camera, &Lighting::default(), &s).unwrap();
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &s).unwrap();
    let g = assert_agree("the surface plane", &gpu, &cpu, ROUNDING);
    let (normals, materials) = (gpu.normals.as_ref().unwrap(), gpu.material_ids.as_ref().unwrap());
    for (px, d) in gpu.depth.iter().enumerate() {
        if !d.is_finite() {
            assert_eq!((normals[px], materials[px]), ([0.0; 3], u32::MAX), "pixel {px}: a miss");
        }
    }
    let on = |m: sdfmarch::scene::MaterialId| materials.iter().filter(|&&x| x == m.index() as u32).count();
    assert!(on(red) > 500 && on(blue) > 300, "{} and {} pixels of each material ({g:?})", on(red), on(blue));
    let refused = |result: sdfmarch::Result<Frame>, needle: &str| match result {
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.contains(needle), "{reason}"),
        other => panic!("expected a target error naming {needle:?}, got {other:?}"),
    };
    let depth_only = RenderSettings { shading: false, ..s };
    refused(r.render_to(&targets, &camera, &Lighting::default(), &depth_only), "depth-only");
    let own = RenderTargets::new(r.device(), 96, 96).unwrap().with_surface();
    r.set_pass(sdfmarch::gpu::Pass::Fragment);
    refused(r.render_to(&own, &camera, &Lighting::default(), &s), "surface plane");
    r.set_pass(sdfmarch::gpu::Pass::Compute);
}

/// A parameter edit rewrites the buffer and reuses the pipeline, interpreted or
/// generated, and the picture follows the edit (checked against the CPU).
#[test]
fn parameter_edit_reuses_the_pipeline() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.3, 0.7, 0.3))).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    let b = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.4) }, m).unwrap();
    let u = scene.add_blend(Blend::smooth_union(0.1), a, b).unwrap();
    scene.add_root(u).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO, 45.0);
    let s = settings(96);
    // The generated kernel reads parameters from the buffer too.
    for kind in [KernelKind::Specialised, KernelKind::Generated] {
        r.set_kernel(kind);
        let mut scene = scene.clone();
        gpu_frame(&mut r, &Tape::compile(&scene).unwrap(), &camera, &Lighting::default(), &s);
        let builds = r.pipeline_builds();
        scene.set_shape(a, Primitive::Sphere { radius: 0.8 }).unwrap();
        scene.set_blend(u, Blend::smooth_union(0.3)).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        compare("edited", &mut r, &tape, &camera, &Lighting::default(), &s);
        r.set_kernel(KernelKind::Specialised);
        assert_eq!(r.pipeline_builds(), builds, "a parameter edit rebuilt the {kind:?} pipeline");
    }
}

/// A scene of `n` spheres as roots on a grid in the plane `y = 0`, with a smooth union of
/// four more (an object with cells) in its middle; the roots' sphere nodes, then the
/// union's node.
fn spheres_and_a_blob(n: usize) -> (Scene, Vec<sdfmarch::scene::NodeId>, sdfmarch::scene::NodeId) {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.6, 0.5, 0.4))).unwrap();
    let side = (n as f32).sqrt().ceil() as usize;
    let at = |i: usize| Vec3::new(i as f32 - (side as f32 - 1.0) / 2.0, 0.0, 0.0) * 0.6;
    let mut spheres = Vec::new();
    for i in 0..n {
        let id = scene.add_primitive(Primitive::Sphere { radius: 0.2 }, m).unwrap();
        let translation = at(i % side) + Vec3::new(0.0, 0.0, 0.6 * (i / side) as f32 - 0.3 * side as f32);
        scene.set_transform(id, Transform { translation, ..Transform::default() }).unwrap();
        scene.add_root(id).unwrap();
        spheres.push(id);
    }
    let mut blob = None;
    for k in 0..4 {
        let id = scene.add_primitive(Primitive::Sphere { radius: 0.15 }, m).unwrap();
        let translation = Vec3::new(0.15 * k as f32, 0.5, 0.0);
        scene.set_transform(id, Transform { translation, ..Transform::default() }).unwrap();
        blob = Some(match blob {
            None => id,
            Some(b) => scene.add_blend(Blend::smooth_union(0.1), b, id).unwrap(),
        });
    }
    let blob = blob.unwrap();
    scene.add_root(blob).unwrap();
    (scene, spheres, blob)
}

/// Two frames of the same device are the same picture: colour and depth bit for bit.
fn assert_same_picture(what: &str, a: &Frame, b: &Frame) {
    assert!(a.color == b.color, "{what}: the colours differ");
    let bits = |f: &Frame| f.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
    assert!(bits(a) == bits(b), "{what}: the depths differ");
}

/// A parameter edit writes only the words it changes into the tape's buffer, a small part
/// of the tape that a first upload writes whole, and its picture is a fresh upload's.
#[test]
fn a_parameter_edit_writes_only_the_words_it_changes() {
    let Some(mut r) = renderer() else { return };
    let (mut scene, spheres, _) = spheres_and_a_blob(64);
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 50.0);
    let (lighting, s) = (Lighting::default(), settings(64));
    r.upload(&Tape::compile(&scene).unwrap()).unwrap();
    let whole = r.last_upload_bytes();
    r.render(&camera, &lighting, &s).unwrap();
    scene.set_shape(spheres[27], Primitive::Sphere { radius: 0.25 }).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    r.upload(&tape).unwrap();
    let edit = r.last_upload_bytes();
    // The numbers `docs/reliability.md` gives: what an edit writes changes both.
    assert_eq!((edit, whole), (108, 13232), "a radius edit wrote {edit} bytes of the tape's {whole}");
    let edited = r.render(&camera, &lighting, &s).unwrap();
    let fresh = gpu_frame(&mut renderer().unwrap(), &tape, &camera, &lighting, &s);
    assert_same_picture("after the edit", &edited, &fresh);
}

/// A thousand random edits in a row (radii, positions and a blend's `k`), each uploaded,
/// with a render from a new camera every hundred, leave the picture that a fresh upload
/// of the final scene gives.
#[test]
fn a_thousand_edits_leave_the_picture_of_a_fresh_upload() {
    let Some(mut r) = shared() else { return };
    let mut rng = Rng::new(1000);
    let (mut scene, spheres, blob) = spheres_and_a_blob(16);
    let (lighting, s) = (Lighting::default(), settings(48));
    let mut camera = Camera::perspective_degrees(Vec3::new(0.0, 3.0, 5.0), Vec3::ZERO, 50.0);
    let mut tape = Tape::compile(&scene).unwrap();
    for i in 0..1000 {
        let k = spheres[rng.below(spheres.len())];
        match rng.below(3) {
            0 => scene.set_shape(k, Primitive::Sphere { radius: rng.f32(0.05, 0.4) }).unwrap(),
            1 => {
                let translation = rng.dvec(1.5).as_vec3();
                scene.set_transform(k, Transform { translation, ..Transform::default() }).unwrap();
            }
            _ => scene.set_blend(blob, Blend::smooth_union(rng.f32(0.01, 0.3))).unwrap(),
        }
        tape = Tape::compile(&scene).unwrap();
        r.upload(&tape).unwrap();
        if i % 100 == 99 {
            let eye = rng.dvec(1.0).as_vec3() + Vec3::new(0.0, 3.0, 5.0);
            camera = Camera::perspective_degrees(eye, Vec3::ZERO, 50.0);
            r.render(&camera, &lighting, &s).unwrap();
        }
    }
    let edited = r.render(&camera, &lighting, &s).unwrap();
    let fresh = gpu_frame(&mut renderer().unwrap(), &tape, &camera, &lighting, &s);
    assert_same_picture("after a thousand edits", &edited, &fresh);
}

/// Bring your own device: a renderer on a device made here renders through the public
/// API into a texture made here, and reads it back; the result matches the CPU.
#[test]
fn renders_on_the_callers_device() {
    let Some(adapter) = adapter() else { return };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    let s = RenderSettings { width: 96, height: 80, ..f.settings };
    let texture = color_texture(&device, s.width, s.height, wgpu::TextureUsages::COPY_SRC);
    let mut r = Renderer::new(&device, &queue).unwrap();
    let targets = RenderTargets::with_color(&device, texture).unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    r.upload(&tape).unwrap();
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &s).unwrap();
    queue.submit([encoder.finish()]);
    let back = r.read_targets(&targets).unwrap();
    assert!(back.normals.is_none() && back.material_ids.is_none(), "targets without a surface plane read none back");
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &s).unwrap();
    // The GPU's planes in place of the CPU's, and no normals or materials: none of the
    // CPU's is compared with itself.
    let mut gpu = cpu.clone();
    gpu.color = image::RgbaImage::from_raw(s.width, s.height, back.color).unwrap();
    (gpu.depth, gpu.counts, gpu.normals, gpu.material_ids) = (back.depth, back.counts, None, None);
    assert_agree("own device", &gpu, &cpu, ROUNDING);
    // The counters: each pixel's steps and instructions, summed, within 1e-3 of the CPU's
    // (the paths run one march; rounding moves a step on a few pixels).
    for (k, what) in [(0, "steps"), (1, "instructions")] {
        let sum = |f: &Frame| f.counts.iter().map(|c| c[k] as f64).sum::<f64>();
        let (g, c) = (sum(&gpu), sum(&cpu));
        assert!(g > 0.0 && (g - c).abs() <= 1e-3 * c, "own device: {g} {what} on the GPU, {c} on the CPU");
    }
}

/// A target larger than the device allows is refused with a device-limit error.
#[test]
fn oversized_target_is_refused() {
    let Some(r) = shared() else { return };
    let max = r.device().limits().max_texture_dimension_2d;
    match RenderTargets::new(r.device(), max + 1, 16) {
        Err(Error::Gpu(GpuError::DeviceLimit { limit, value, .. })) => {
            assert_eq!((limit, value), (max as u64, max as u64 + 1))
        }
        other => panic!("expected a device-limit error, got {other:?}"),
    }
}

/// Regions of odd sizes side by side, each into targets of its own, assemble the whole
/// image's render bit for bit: colour, depth, counters, normals and materials. A region
/// that passes the image's edge is refused.
#[test]
fn regions_assemble_the_whole_image() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let s = RenderSettings { width: 90, height: 61, ..f.settings };
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    let whole = r.render(&f.camera, &f.lighting, &s).unwrap();
    let (mut color, mut depth, mut normals) = (vec![0u8; 4 * 90 * 61], vec![0f32; 90 * 61], vec![[0f32; 3]; 90 * 61]);
    let mut counts = vec![[0u32; 2]; 90 * 61];
    for (x, y, w, h) in [(0, 0, 37, 29), (37, 0, 53, 29), (0, 29, 90, 32)] {
        let targets = RenderTargets::new(r.device(), w, h).unwrap().with_surface();
        let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        r.encode_region(&mut encoder, &targets, [x, y], &f.camera, &f.lighting, &s).unwrap();
        r.queue().submit([encoder.finish()]);
        let back = r.read_targets(&targets).unwrap();
        for j in 0..h as usize {
            for i in 0..w as usize {
                let (to, from) = ((y as usize + j) * 90 + x as usize + i, j * w as usize + i);
                color[4 * to..4 * to + 4].copy_from_slice(&back.color[4 * from..4 * from + 4]);
                depth[to] = back.depth[from];
                counts[to] = back.counts[from];
                normals[to] = back.normals.as_ref().unwrap()[from];
            }
        }
    }
    assert!(color == whole.color.as_raw().as_slice(), "the regions' colours");
    assert!(depth.iter().zip(&whole.depth).all(|(a, b)| a.to_bits() == b.to_bits()), "the regions' depths");
    assert!(counts == whole.counts, "the regions' counters");
    assert!(Some(&normals) == whole.normals.as_ref(), "the regions' normals");
    let targets = RenderTargets::new(r.device(), 40, 40).unwrap();
    let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    match r.encode_region(&mut encoder, &targets, [60, 30], &f.camera, &f.lighting, &s) {
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.contains("passes the 90 x 61 image"), "{reason}"),
        other => panic!("expected a target error, got {other:?}"),
    }
}

/// On a device whose textures are at most 64 texels a side, `render` draws a 150 x 100
/// image in six regions, and gets the picture, counters, normals and statistics that a
/// device of the adapter's own limits draws at once.
#[test]
fn past_the_texture_limit_render_draws_regions() {
    let Some(adapter) = adapter() else { return };
    let limits = wgpu::Limits { max_texture_dimension_2d: 64, ..adapter.limits() };
    let descriptor = wgpu::DeviceDescriptor { required_limits: limits, ..Default::default() };
    let (device, queue) = pollster::block_on(adapter.request_device(&descriptor)).unwrap();
    let mut small = Renderer::new(&device, &queue).unwrap();
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let s = RenderSettings { width: 150, height: 100, ..f.settings };
    let tape = Tape::compile(&f.scene).unwrap();
    let parts = gpu_frame(&mut small, &tape, &f.camera, &f.lighting, &s);
    let whole = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &s);
    assert!(parts.color == whole.color, "colour");
    assert!(parts.depth.iter().zip(&whole.depth).all(|(a, b)| a.to_bits() == b.to_bits()), "depth");
    assert!(parts.counts == whole.counts && parts.normals == whole.normals && parts.material_ids == whole.material_ids);
    assert_eq!(parts.stats.steps_per_pixel, whole.stats.steps_per_pixel);
    assert_eq!(parts.stats.hits, whole.stats.hits);
}

/// A 20000 x 48 panorama, wider than lavapipe's (and most GPUs') largest texture, renders
/// in regions, as the f32 CPU does.
#[test]
fn a_render_wider_than_any_texture_matches_cpu() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::splat(0.7))).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    scene.add_root(ball).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 60.0);
    let s = RenderSettings { width: 20000, height: 48, ..RenderSettings::default() };
    assert!(s.width > r.device().limits().max_texture_dimension_2d, "past the device's textures");
    compare("20000 x 48", &mut r, &Tape::compile(&scene).unwrap(), &camera, &Lighting::default(), &s);
}

/// A lost device (`Device::destroy`, as a driver reset or a removed GPU leaves it) makes
/// the renderer's next calls return errors, never a panic or a stale picture; a renderer
/// rebuilt on a new device from the same scene draws the picture of before, bit for bit.
#[test]
fn a_lost_device_is_reported_and_a_new_renderer_draws_the_same_picture() {
    let Some(adapter) = adapter() else { return };
    let device = || pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    let s = RenderSettings { width: 64, height: 48, ..f.settings };
    let tape = Tape::compile(&f.scene).unwrap();
    let (lost, queue) = device();
    let mut r = Renderer::new(&lost, &queue).unwrap();
    let before = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &s);
    lost.destroy();
    for call in 0..2 {
        match r.render(&f.camera, &f.lighting, &s).map(|_| ()) {
            Err(Error::Gpu(e)) => eprintln!("render {call} on the lost device: {e}"),
            other => panic!("render {call} on the lost device: expected a GPU error, got {other:?}"),
        }
        // An upload may queue its writes into nothing or refuse; it does not panic.
        let _ = r.upload(&tape);
    }
    let (device, queue) = device();
    let mut fresh = Renderer::new(&device, &queue).unwrap();
    let after = gpu_frame(&mut fresh, &tape, &f.camera, &f.lighting, &s);
    assert!(after.color == before.color && after.counts == before.counts, "the picture of before");
    assert!(after.depth.iter().zip(&before.depth).all(|(a, b)| a.to_bits() == b.to_bits()));
}

/// A lost device is an error, not a panic, in each way a renderer writes its buffers
/// after the loss (issue 31): upload then render; a render that must rebase the tape for
/// a far eye; a larger render, which needs larger buffers; and an encode after an encode
/// was submitted.
#[test]
fn every_write_after_a_lost_device_is_an_error() {
    let Some(adapter) = adapter() else { return };
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    let s = RenderSettings { width: 32, height: 24, ..f.settings };
    let tape = Tape::compile(&f.scene).unwrap();
    let far =
        Camera { eye: f.camera.eye + Vec3::new(3000.0, 0.0, 0.0), target: Vec3::new(3000.0, 0.0, 0.0), ..f.camera };
    let larger = RenderSettings { width: 96, height: 72, ..s };
    for case in ["upload, render", "rebasing render", "larger render", "encode"] {
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
        let mut r = Renderer::new(&device, &queue).unwrap();
        r.upload(&tape).unwrap();
        let targets = RenderTargets::new(&device, 32, 24).unwrap();
        if case != "upload, render" {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
            r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &s).unwrap();
            queue.submit([encoder.finish()]);
        }
        device.destroy();
        let result = match case {
            "upload, render" => r.render(&f.camera, &f.lighting, &s).map(drop),
            "rebasing render" => r.render(&far, &f.lighting, &s).map(drop),
            "larger render" => r.render(&f.camera, &f.lighting, &larger).map(drop),
            _ => {
                let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
                r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &s)
            }
        };
        assert!(matches!(result, Err(Error::Gpu(_))), "{case}: expected a GPU error, got {result:?}");
    }
}

/// A tape larger than the device's storage-buffer binding limit is refused on upload,
/// and the scene uploaded before it stays.
#[test]
fn oversized_tape_is_refused() {
    let Some(adapter) = adapter() else { return };
    let limits = wgpu::Limits { max_storage_buffer_binding_size: 1 << 16, ..wgpu::Limits::default() };
    let desc = wgpu::DeviceDescriptor { required_limits: limits, ..Default::default() };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc)).unwrap();
    let mut r = Renderer::new(&device, &queue).unwrap();
    let small = Tape::compile(&tree(4, true)).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.5, 3.0), Vec3::ZERO, 45.0);
    let before = gpu_frame(&mut r, &small, &camera, &Lighting::default(), &settings(32));
    let tape = Tape::compile(&tree(4096, true)).unwrap();
    match r.upload(&tape) {
        Err(Error::Gpu(GpuError::DeviceLimit { limit, .. })) => assert_eq!(limit, 1 << 16),
        other => panic!("expected a device-limit error, got {other:?}"),
    }
    let after = r.render(&camera, &Lighting::default(), &settings(32)).expect("the last scene stays uploaded");
    assert_eq!(after.depth, before.depth);
}

/// `set_kernel` chooses the kernel of the scenes uploaded after it: the scene already
/// uploaded keeps its kernel, near the origin and far from it (where the renderer
/// rebases the tape), and the statistics name the kernel that ran.
#[test]
fn set_kernel_applies_to_the_next_upload() {
    let Some(mut r) = shared() else { return };
    let tape = Tape::compile(&tree(4, true)).unwrap();
    let near = Camera::perspective_degrees(Vec3::new(0.0, 1.5, 3.0), Vec3::ZERO, 45.0);
    let far = Camera::perspective_degrees(Vec3::new(0.0, 1.5, 3000.0), Vec3::ZERO, 0.05);
    let kernel = |r: &mut Renderer, camera: &Camera| {
        let frame = r.render(camera, &Lighting::default(), &settings(16)).unwrap();
        frame.stats.kernel.unwrap()
    };
    r.set_kernel(KernelKind::Specialised);
    r.upload(&tape).unwrap();
    r.set_kernel(KernelKind::Generic);
    assert_eq!(kernel(&mut r, &near), "specialised");
    assert_eq!(kernel(&mut r, &far), "specialised");
    r.upload(&tape).unwrap();
    assert_eq!(kernel(&mut r, &near), "generic");
    r.set_kernel(KernelKind::Specialised);
}

/// Specialised, generic and generated kernels give the same pictures on the shipped
/// scenes and on random trees (every blend and kernel, prunes, transforms), with the
/// same counters.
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
        let (tape, camera) = micro_scene(|s| random_tree(s, &mut rng));
        cases.push((format!("random tree {n}"), tape, camera, Lighting::default(), settings(64)));
    }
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
/// transformed inner nodes.
fn random_tree(s: &mut Scene, rng: &mut common::Rng) -> sdfmarch::scene::NodeId {
    let m = s.add_material(Material::new(Vec3::new(0.7, 0.4, 0.3))).unwrap();
    let mut ids: Vec<_> = (0..3 + rng.below(6))
        .map(|_| {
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
        let id = s.add_blend(common::blend(op, rng.f32(0.0, 0.1), kernel), a, b).unwrap();
        if rng.below(2) == 0 {
            s.set_transform(id, Transform::from_rotation(glam::Quat::from_rotation_y(rng.f32(0.0, 3.0)))).unwrap();
        }
        ids.push(id);
    }
    ids[0]
}

/// Adding a node of a kind already present, at the same stack depth, reuses the pipeline.
#[test]
fn adding_a_known_kind_reuses_the_pipeline() {
    let Some(mut r) = shared() else { return };
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.9, 0.5, 0.2))).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    let b = scene.add_primitive(Primitive::Sphere { radius: 0.4 }, m).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::new(0.7, 0.0, 0.0))).unwrap();
    let u = scene.add_blend(Blend::union(), a, b).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 3.5), Vec3::ZERO, 45.0);
    let mut grown = scene.clone();
    scene.add_root(u).unwrap();
    gpu_frame(&mut r, &Tape::compile(&scene).unwrap(), &camera, &Lighting::default(), &settings(64));
    let builds = r.pipeline_builds();
    let c = grown.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
    grown.set_transform(c, Transform::from_translation(Vec3::new(-0.7, 0.2, 0.0))).unwrap();
    let u2 = grown.add_blend(Blend::union(), u, c).unwrap();
    grown.add_root(u2).unwrap();
    let tape = Tape::compile(&grown).unwrap();
    assert_eq!(tape.max_depth(), 2);
    compare("grown", &mut r, &tape, &camera, &Lighting::default(), &settings(64));
    assert_eq!(r.pipeline_builds(), builds, "adding a sphere rebuilt the pipeline");
}

/// With culling, the GPU draws the same picture as without (to the tolerances of
/// `common::agree::assert_cull_agrees`), and runs fewer instructions; its counts equal the CPU
/// reference's.
#[test]
fn culling_keeps_the_picture() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/spheres-1024.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let culled = RenderSettings { width: 64, height: 64, ..f.settings };
    let unculled = RenderSettings { cull: false, ..culled };
    let a = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &culled);
    let b = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &unculled);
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

/// A colour texture of the caller's, with `STORAGE_BINDING` and `usage`.
fn color_texture(device: &wgpu::Device, w: u32, h: u32, usage: wgpu::TextureUsages) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("caller's colour"),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: COLOR_FORMAT,
        usage: wgpu::TextureUsages::STORAGE_BINDING | usage,
        view_formats: &[],
    })
}

/// Reads a colour texture back, row by row.
fn read_color(r: &Renderer, texture: &wgpu::Texture) -> Vec<u8> {
    let targets = RenderTargets::with_color(r.device(), texture.clone()).unwrap();
    r.read_targets(&targets).unwrap().color
}

/// `encode` renders at the targets' size whatever the settings say, into colour-only
/// targets as into full ones, and the picture is `render`'s at that size, byte for byte.
#[test]
fn encode_renders_at_the_targets_size() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    let (w, h) = (40, 28);
    let rendered = r.render(&f.camera, &f.lighting, &RenderSettings { width: w, height: h, ..f.settings }).unwrap();
    // Settings of another size: the targets decide.
    let other = RenderSettings { width: 640, height: 480, ..f.settings };
    let texture = color_texture(r.device(), w, h, wgpu::TextureUsages::COPY_SRC);
    let targets = RenderTargets::color_only(r.device(), texture.clone()).unwrap();
    assert!(targets.depth().is_none() && targets.counts().is_none());
    let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &other).unwrap();
    r.queue().submit([encoder.finish()]);
    assert_eq!(read_color(&r, &texture), rendered.color.as_raw().as_slice());
    // Colour-only targets have nothing else to read back: an error, not a wrong picture.
    match r.read_targets(&targets) {
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.contains("colour-only"), "{reason}"),
        other => panic!("expected a target error, got {other:?}"),
    }
}

/// `prepare` builds the pipeline the next `encode` needs, once: the frame then builds none.
#[test]
fn prepare_builds_the_pipeline_before_the_frame() {
    let Some(adapter) = adapter() else { return };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let mut r = Renderer::new(&device, &queue).unwrap();
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    match r.prepare(&f.lighting, &f.settings) {
        Err(Error::Gpu(GpuError::NothingUploaded)) => {}
        other => panic!("expected nothing uploaded, got {other:?}"),
    }
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    r.set_kernel(KernelKind::Specialised);
    assert_eq!(r.pipeline_builds(), 0);
    r.prepare(&f.lighting, &f.settings).unwrap();
    r.prepare(&f.lighting, &f.settings).unwrap();
    assert_eq!(r.pipeline_builds(), 1);
    let targets =
        RenderTargets::color_only(&device, color_texture(&device, 24, 16, wgpu::TextureUsages::empty())).unwrap();
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &f.settings).unwrap();
    queue.submit([encoder.finish()]);
    assert_eq!(r.pipeline_builds(), 1, "the frame built a pipeline that prepare should have");
}

/// The encode path reports GPU time once the caller's submission has completed, and
/// `render` reports it for its own dispatch, where the device has timestamp queries;
/// without them, neither reports any.
#[test]
fn gpu_time_is_reported_on_the_encode_path() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    let timed = r.device().features().contains(wgpu::Features::TIMESTAMP_QUERY);
    let frame = r.render(&f.camera, &f.lighting, &settings(32)).unwrap();
    assert_eq!(frame.stats.gpu_ms.is_some_and(|ms| ms > 0.0), timed, "{:?}", frame.stats.gpu_ms);
    let targets =
        RenderTargets::color_only(r.device(), color_texture(r.device(), 32, 32, wgpu::TextureUsages::empty())).unwrap();
    // An encoder dropped unsubmitted leaves no timing in flight for ever.
    for _ in 0..8 {
        let mut dropped = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        r.encode(&mut dropped, &targets, &f.camera, &f.lighting, &f.settings).unwrap();
    }
    let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &f.settings).unwrap();
    r.queue().submit([encoder.finish()]);
    r.device().poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let ms = r.last_gpu_ms();
    assert_eq!(ms.is_some_and(|ms| ms > 0.0 && ms.is_finite()), timed, "{ms:?}");
}

/// Targets made on another device of the same adapter, or on a device of another
/// instance that wgpu's comparison takes for the renderer's (issue 31), and a colour
/// texture that cannot be read back, are refused with target errors rather than a panic
/// inside wgpu; the renderer's own targets still draw.
#[test]
fn foreign_unreadable_or_layered_targets_are_refused() {
    let Some(adapter) = adapter() else { return };
    let device = || pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let ((mine, queue), (other, _)) = (device(), device());
    let mut r = Renderer::new(&mine, &queue).unwrap();
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    let foreign = RenderTargets::new(&other, 16, 16).unwrap();
    let expect = |result: sdfmarch::Result<()>, needle: &str| match result {
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.contains(needle), "{reason}"),
        other => panic!("expected a target error naming {needle:?}, got {other:?}"),
    };
    let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    expect(r.encode(&mut encoder, &foreign, &f.camera, &f.lighting, &f.settings), "another device");
    expect(r.read_targets(&foreign).map(|_| ()), "another device");
    expect(r.render_to(&foreign, &f.camera, &f.lighting, &f.settings).map(|_| ()), "another device");
    // A device of another instance, whose id can equal this one's: the first device of each.
    let Some(elsewhere) = common::gpu::adapter() else { return };
    let (theirs, _) = pollster::block_on(elsewhere.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let Some(first) = common::gpu::adapter() else { return };
    let (first, first_queue) = pollster::block_on(first.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    assert!(theirs == first, "the first devices of two instances compare equal in wgpu");
    let mut lone = Renderer::new(&first, &first_queue).unwrap();
    lone.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    let alien = RenderTargets::new(&theirs, 16, 16).unwrap();
    let mut encoder = first.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    expect(lone.encode(&mut encoder, &alien, &f.camera, &f.lighting, &f.settings), "another device");
    expect(lone.read_targets(&alien).map(|_| ()), "another device");
    lone.render_to(&RenderTargets::new(&first, 16, 16).unwrap(), &f.camera, &f.lighting, &f.settings).unwrap();
    let unreadable = color_texture(r.device(), 16, 16, wgpu::TextureUsages::empty());
    expect(RenderTargets::with_color(r.device(), unreadable.clone()).map(|_| ()), "COPY_SRC");
    RenderTargets::color_only(r.device(), unreadable).unwrap();
    // An array or a mipmapped texture is refused when the targets are made, not at encode
    // by wgpu's validation.
    for (layers, mips) in [(2, 1), (1, 2)] {
        let texture = r.device().create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: 16, height: 16, depth_or_array_layers: layers },
            mip_level_count: mips,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: sdfmarch::gpu::COLOR_FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        expect(RenderTargets::with_color(r.device(), texture.clone()).map(|_| ()), "one mip level and one layer");
        expect(RenderTargets::color_only(r.device(), texture).map(|_| ()), "one mip level and one layer");
    }
}

/// Two and eight views encoded into one encoder, each into targets of its own before a
/// single submission, each show their own camera: byte for byte what a separate `render`
/// of that view gives. Near the world origin the views share the tape's buffer; far from
/// it (a scene at x = 1100 seen by two eyes 6.4 cm apart, and one at x = 3000 seen by
/// eight eyes around it), where each eye rebases the tape, each view still reads its own
/// (issue 31).
#[test]
fn views_encoded_before_one_submission_keep_their_cameras() {
    let Some(mut r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    let s = RenderSettings { width: 40, height: 30, ..f.settings };
    let ring = |centre: Vec3, views: usize| -> Vec<Camera> {
        (0..views)
            .map(|i| {
                let a = i as f32 * std::f32::consts::TAU / views as f32;
                Camera { eye: centre + Vec3::new(6.0 * a.sin(), 3.0, 6.0 * a.cos()), target: centre, ..f.camera }
            })
            .collect()
    };
    let at = |x: f32| Vec3::new(x, 0.0, 0.0);
    let eyes = |x: f32| -> Vec<Camera> {
        [-0.032, 0.032].map(|dx| Camera { eye: at(x) + Vec3::new(dx, 1.0, 6.0), target: at(x), ..f.camera }).to_vec()
    };
    let cases =
        [(0.0, ring(Vec3::ZERO, 2)), (0.0, ring(Vec3::ZERO, 8)), (1100.0, eyes(1100.0)), (3000.0, ring(at(3000.0), 8))];
    for (x, cameras) in cases {
        r.upload(&Tape::compile(&far_shapes(x)).unwrap()).unwrap();
        let views = cameras.len();
        let targets: Vec<RenderTargets> = (0..views).map(|_| RenderTargets::new(r.device(), 40, 30).unwrap()).collect();
        let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        for (camera, t) in cameras.iter().zip(&targets) {
            r.encode(&mut encoder, t, camera, &f.lighting, &s).unwrap();
        }
        r.queue().submit([encoder.finish()]);
        let mut shown = 0;
        for (i, (camera, t)) in cameras.iter().zip(&targets).enumerate() {
            let encoded = r.read_targets(t).unwrap();
            let alone = r.render(camera, &f.lighting, &s).unwrap();
            assert_eq!(encoded.color, alone.color.as_raw().as_slice(), "x = {x}, view {i} of {views}: colour");
            assert_eq!(encoded.depth, alone.depth, "x = {x}, view {i} of {views}: depth");
            shown += usize::from(alone.depth.iter().any(|d| d.is_finite()));
        }
        assert_eq!(shown, views, "x = {x}: every view shows the shapes");
    }
}

/// A sphere, a box, a torus and a capsule around `(x, 0, 0)`.
fn far_shapes(x: f32) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::new(0.8, 0.4, 0.2))).unwrap();
    let shapes = [
        (Primitive::Sphere { radius: 0.6 }, Vec3::new(-1.2, 0.0, 0.0)),
        (Primitive::Box { half_extents: Vec3::splat(0.4) }, Vec3::new(1.2, 0.0, 0.0)),
        (Primitive::Torus { major_radius: 0.5, minor_radius: 0.15 }, Vec3::new(0.0, 0.0, -1.2)),
        (Primitive::VerticalCapsule { half_height: 0.4, radius: 0.2 }, Vec3::new(0.0, 0.0, 1.2)),
    ];
    for (shape, offset) in shapes {
        let id = s.add_primitive(shape, m).unwrap();
        s.set_transform(id, Transform::from_translation(Vec3::new(x, 0.0, 0.0) + offset)).unwrap();
        s.add_root(id).unwrap();
    }
    s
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
