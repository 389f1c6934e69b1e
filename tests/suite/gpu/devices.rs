//! Devices: OpenGL's formats, llvmpipe's loop limit, the device's limits, a lost device,
//! and the caller's own device.

use super::{color_texture, compare};
use crate::common;
use crate::common::agree::{ROUNDING, assert_agree};
use crate::common::gpu::{adapter, gpu_frame, shared};
use crate::common::scenes::{many_roots, tree};
use crate::common::settings;
use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{COUNTS_FORMAT, KernelKind, Pass, RenderTargets, Renderer};
use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene, SceneFile, Transform};
use sdfmarch::{Error, Frame, GpuError};

/// A renderer on a device of its own on the first OpenGL adapter, with that adapter's
/// limits, or `None` after `common::gpu::skip`.
fn gl_renderer() -> Option<(wgpu::Adapter, Renderer)> {
    let adapter = common::gpu::gl_adapter()?;
    let descriptor = wgpu::DeviceDescriptor { required_limits: adapter.limits(), ..Default::default() };
    let (device, queue) = pollster::block_on(adapter.request_device(&descriptor)).unwrap();
    let r = Renderer::new(&device, &queue).unwrap();
    Some((adapter, r))
}

/// An OpenGL device (Mesa's, through EGL) has no write-only `rg32uint` storage textures
/// and renders to no `R32Float` attachment (issue 17: it used to fail inside wgpu on a bind
/// group layout, and then to be refused). Its counters take `COUNTS_FORMAT`, as every
/// device's do, and it draws what the f32 CPU draws, shaded (with the normals
/// and materials of the surface plane) and depth only, with its kernel built ahead by
/// `prepare` or on first use; the fragment pass, which draws into attachments, is
/// refused by name.
#[test]
fn an_opengl_device_draws_what_the_cpu_draws() {
    let Some((adapter, mut r)) = gl_renderer() else { return };
    let counts = RenderTargets::new(r.device(), 8, 8).unwrap().counts().map(|t| t.format());
    assert_eq!(counts, Some(COUNTS_FORMAT), "{}", adapter.get_info().name);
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
        Err(Error::Gpu(GpuError::Target(what))) => assert!(what.to_string().contains("R32Float"), "{what}"),
        other => panic!("the fragment pass on OpenGL: {:?}", other.map(|f| f.stats)),
    }
}

/// 400 roots on an OpenGL device (`common::scenes::many_roots`), shaded: what the f32
/// CPU draws, normals and materials included. Kernels there visit every object in order
/// where they would walk the objects' hierarchy, since Mesa's OpenGL draws the walk's
/// normals and materials wrong (98% of these pixels), and the frame's kernel says so. The
/// generic kernel, asked for, is the specialised one there (it shaded 0.9% of these
/// pixels up to 51/255 off), and the frame names that.
#[test]
fn an_opengl_device_shades_many_roots_without_the_walk() {
    let Some((_, mut r)) = gl_renderer() else { return };
    let (scene, camera) = many_roots();
    let tape = Tape::compile(&scene).unwrap();
    assert!(tape.features().hierarchy, "401 roots walk the hierarchy elsewhere");
    let s = RenderSettings { width: 48, height: 48, ..RenderSettings::default() };
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &s).unwrap();
    for kind in [KernelKind::Specialised, KernelKind::Generic] {
        r.set_kernel(kind);
        let gpu = gpu_frame(&mut r, &tape, &camera, &Lighting::default(), &s);
        assert_agree(&format!("400 roots on OpenGL, {} asked for", kind.name()), &gpu, &cpu, ROUNDING);
        assert_eq!(gpu.stats.kernel.as_deref(), Some("specialised, unwalked (OpenGL)"), "{}", kind.name());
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
            Err(Error::Gpu(_)) => {}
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

/// `AutoRenderer` takes the adapter that `Renderer::headless` finds where it is a
/// hardware one, and the CPU path, naming the adapter, where it is a software one (as
/// lavapipe in CI); either way it draws a sphere's front where it lies: the centre
/// pixel's ray, 1 degree off the axis, meets it 4.003 359 from the eye, and a settled hit
/// lies within 1e-6 of its distance over the incidence cosine (`RenderSettings::refine`),
/// with the f32 rounding of the eye's distance (3e-7) besides.
#[test]
fn the_auto_renderer_passes_a_software_adapter_over_for_the_cpu_path() {
    let Some(found) = common::gpu::renderer() else { return };
    let mut auto = sdfmarch::AutoRenderer::new().unwrap();
    match auto.choice() {
        sdfmarch::auto::Choice::Cpu { reason } if found.is_software() => {
            assert!(reason.contains(found.adapter_name()) && reason.contains("software"), "{reason}");
            assert!(auto.gpu().is_none());
        }
        sdfmarch::auto::Choice::Gpu { adapter } if !found.is_software() => assert_eq!(adapter, found.adapter_name()),
        other => panic!("{other:?} where wgpu found {}", found.adapter_name()),
    }
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    scene.add_root(ball).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0);
    let s = settings(32);
    assert!(matches!(auto.render(&camera, &Lighting::default(), &s), Err(Error::Gpu(GpuError::NothingUploaded))));
    auto.upload(&Tape::compile(&scene).unwrap()).unwrap();
    let frame = auto.render(&camera, &Lighting::default(), &s).unwrap();
    let centre = frame.depth[16 * 32 + 16];
    assert!((centre as f64 - 4.003_358_644).abs() <= 1e-5, "{centre}");
}
