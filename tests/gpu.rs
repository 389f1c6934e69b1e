//! The GPU kernel against the CPU reference, on whatever adapter wgpu finds (lavapipe in
//! CI, where `SDFMARCH_REQUIRE_GPU=1` turns a missing adapter into a failure).
//!
//! Thresholds. The CPU reference here runs in f32, the kernel's precision, with the
//! same algorithm step for step, so the two differ only by rounding: GPU `sqrt`, `pow`,
//! `exp2` and fused multiply-adds round differently from Rust's by a few ulp. Continuous
//! quantities (depth, normals, shading) then move by about 1e-6 relative, far under the
//! 1e-3 depth bound and under one 8-bit colour step, except where a value sits on a
//! rounding boundary (hence 2/255, not 0). Discrete decisions (does this step fall under
//! the hit tolerance? does this shadow ray stop?) can flip only where a value lies within
//! rounding of its threshold, a vanishing set of pixels: hence at least 99.9% agreement
//! on hit/miss masks and on colour.

mod common;

use std::sync::{Mutex, OnceLock};

use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{COLOR_FORMAT, Kernel, KernelKey, RenderTargets, Renderer};
use sdfmarch::scene::{
    Blend, BlendOp, Camera, Lighting, Material, Primitive, PrimitiveKind, RenderSettings, Scene, SceneFile,
    SmoothKernel, Transform,
};
use sdfmarch::{Error, Frame};

/// One renderer for the whole binary, so that each pipeline compiles once.
fn shared() -> Option<&'static Mutex<Renderer>> {
    static R: OnceLock<Option<Mutex<Renderer>>> = OnceLock::new();
    R.get_or_init(|| common::renderer().map(Mutex::new)).as_ref()
}

fn settings(size: u32) -> RenderSettings {
    RenderSettings { width: size, height: size, ..RenderSettings::default() }
}

fn gpu_frame(r: &mut Renderer, tape: &Tape, camera: &Camera, lighting: &Lighting, s: &RenderSettings) -> Frame {
    r.upload(tape).expect("upload");
    r.render(camera, lighting, s).expect("GPU render")
}

/// Asserts the thresholds of the module documentation.
fn assert_agrees(name: &str, gpu: &Frame, cpu: &Frame) {
    let a = common::agreement(gpu, cpu, 2);
    assert!(a.mask >= 0.999, "{name}: hit/miss agree on only {:.4}%", a.mask * 100.0);
    assert!(a.depth_rel <= 1e-3, "{name}: depth differs by {:e} relative", a.depth_rel);
    assert!(a.color_over <= 0.001, "{name}: {:.3}% of pixels differ by more than 2/255", a.color_over * 100.0);
    assert!(gpu.depth.iter().all(|d| !d.is_nan()), "{name}: NaN depth");
}

fn compare(name: &str, r: &mut Renderer, tape: &Tape, camera: &Camera, lighting: &Lighting, s: &RenderSettings) {
    let gpu = gpu_frame(r, tape, camera, lighting, s);
    let cpu = sdfmarch::cpu::render::<f32>(tape, camera, lighting, s).expect("CPU render");
    assert_agrees(name, &gpu, &cpu);
}

/// Every shipped scene, GPU against the f32 CPU reference at 128x128.
#[test]
fn shipped_scenes_match_cpu() {
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
    for name in ["showcase", "primitives", "spheres-1024"] {
        let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
        let s = RenderSettings { width: 128, height: 128, ..f.settings };
        let tape = Tape::compile(&f.scene).unwrap();
        compare(name, &mut r, &tape, &f.camera, &f.lighting, &s);
    }
}

fn micro_scene(build: impl FnOnce(&mut Scene) -> sdfmarch::scene::NodeId) -> (Tape, Camera) {
    let mut scene = Scene::new();
    let root = build(&mut scene);
    scene.add_root(root).unwrap();
    let camera = Camera::perspective(Vec3::new(2.2, 1.8, 3.0), Vec3::ZERO, 40.0);
    (Tape::compile(&scene).unwrap(), camera)
}

fn sample_primitive(kind: PrimitiveKind) -> Primitive {
    match kind {
        PrimitiveKind::Sphere => Primitive::Sphere { radius: 0.8 },
        PrimitiveKind::Box => Primitive::Box { half_extents: Vec3::new(0.7, 0.5, 0.6) },
        PrimitiveKind::RoundBox => Primitive::RoundBox { half_extents: Vec3::new(0.7, 0.5, 0.6), radius: 0.15 },
        PrimitiveKind::BoxFrame => Primitive::BoxFrame { half_extents: Vec3::splat(0.7), thickness: 0.08 },
        PrimitiveKind::Torus => Primitive::Torus { major_radius: 0.7, minor_radius: 0.2 },
        PrimitiveKind::CappedTorus => Primitive::CappedTorus { major_radius: 0.7, minor_radius: 0.15, half_angle: 2.0 },
        PrimitiveKind::Capsule => {
            Primitive::Capsule { a: Vec3::new(-0.6, -0.3, 0.0), b: Vec3::new(0.5, 0.4, 0.1), radius: 0.25 }
        }
        PrimitiveKind::VerticalCapsule => Primitive::VerticalCapsule { half_height: 0.5, radius: 0.3 },
        PrimitiveKind::Cylinder => Primitive::Cylinder { half_height: 0.6, radius: 0.5 },
        PrimitiveKind::RoundedCylinder => Primitive::RoundedCylinder { half_height: 0.6, radius: 0.5, rounding: 0.1 },
        PrimitiveKind::Ellipsoid => Primitive::Ellipsoid { radii: Vec3::new(0.9, 0.5, 0.6) },
        PrimitiveKind::HexPrism => Primitive::HexPrism { apothem: 0.6, half_length: 0.4 },
        PrimitiveKind::TriPrism => Primitive::TriPrism { radius: 0.8, half_length: 0.4 },
        PrimitiveKind::Cone => Primitive::Cone { radius: 0.5, height: 1.0 },
        PrimitiveKind::CappedCone => Primitive::CappedCone { half_height: 0.5, bottom_radius: 0.6, top_radius: 0.25 },
        PrimitiveKind::Plane => Primitive::Plane { normal: Vec3::new(0.1, 1.0, 0.2), offset: 0.3 },
    }
}

/// Each primitive alone, rotated so that no face is axis-aligned with the view.
#[test]
fn every_primitive_matches_cpu() {
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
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
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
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
                s.add_blend(Blend::smooth(op, 0.15).with_kernel(kernel), a, b).unwrap()
            });
            let name = format!("{} {}", op.name(), kernel.name());
            compare(&name, &mut r, &tape, &camera, &Lighting::default(), &settings(128));
        }
    }
}

/// A chain of `leaves` spheres; `balanced` gives a stack depth of log2(leaves) + 1.
fn tree(leaves: usize, balanced: bool) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::splat(0.6))).unwrap();
    let mut level: Vec<_> = (0..leaves)
        .map(|i| {
            let id = s.add_primitive(Primitive::Sphere { radius: 0.12 }, m).unwrap();
            let a = i as f32 * 2.399;
            let p = Vec3::new(a.cos(), (i as f32 / leaves as f32) - 0.5, a.sin()) * 0.8;
            s.set_transform(id, Transform::from_translation(p)).unwrap();
            id
        })
        .collect();
    while level.len() > 1 {
        level = if balanced {
            level
                .chunks(2)
                .map(|c| s.add_blend(Blend::smooth(BlendOp::SmoothUnion, 0.05), c[0], c[1]).unwrap())
                .collect()
        } else {
            let (a, b) = (level[0], level[1]);
            let mut rest = vec![s.add_blend(Blend::hard(BlendOp::Union), a, b).unwrap()];
            rest.extend_from_slice(&level[2..]);
            rest
        };
    }
    s.add_root(level[0]).unwrap();
    s
}

fn stack_array_size(module: &naga::Module, function: &str) -> Option<u32> {
    let (_, f) = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(function))?;
    f.local_variables.iter().find_map(|(_, v)| match module.types[v.ty].inner {
        naga::TypeInner::Array { size: naga::ArraySize::Constant(n), .. } if v.name.as_deref() == Some("stack") => {
            Some(n.get())
        }
        _ => None,
    })
}

/// A scene needing depth N runs with stacks of exactly N (N = 1, 2, 7), and agrees with
/// the CPU; the kernel for N = 64 assembles and validates too (no tree of fewer than
/// 2^63 leaves needs it).
#[test]
fn stack_is_sized_to_the_scene() {
    for (leaves, depth) in [(1usize, 1u32), (2, 2), (64, 7)] {
        let scene = tree(leaves, true);
        let tape = Tape::compile(&scene).unwrap();
        assert_eq!(tape.max_depth, depth);
        let module = Kernel::assemble(KernelKey::generic(depth, 1)).validate().unwrap();
        assert_eq!(stack_array_size(&module, "eval_distance_range"), Some(depth));
        if let Some(r) = shared() {
            let camera = Camera::perspective(Vec3::new(0.0, 1.5, 3.0), Vec3::ZERO, 45.0);
            compare(
                &format!("depth {depth}"),
                &mut r.lock().unwrap(),
                &tape,
                &camera,
                &Lighting::default(),
                &settings(128),
            );
        }
    }
    let module = Kernel::assemble(KernelKey::generic(64, 1)).validate().unwrap();
    assert_eq!(stack_array_size(&module, "eval_distance_range"), Some(64));
}

/// The assembled WGSL validates with naga for every shipped scene's stack size and for
/// random ones.
#[test]
fn assembled_wgsl_validates() {
    let mut sizes = vec![];
    for name in ["showcase", "primitives", "spheres-1024"] {
        let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
        sizes.push(Tape::compile(&f.scene).unwrap().max_depth);
    }
    let mut x = 0x9e37_79b9u32;
    for _ in 0..8 {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        sizes.push(1 + x % 200);
    }
    for size in sizes {
        for unroll in [1, 4, 16] {
            Kernel::assemble(KernelKey::generic(size, unroll)).validate().unwrap();
        }
    }
}

/// Every pixel is written: targets poisoned beforehand hold no poison afterwards.
#[test]
fn every_pixel_is_written() {
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let (w, h) = (67, 45); // not multiples of the 8x8 workgroup
    let s = RenderSettings { width: w, height: h, ..f.settings };
    let targets = RenderTargets::new(r.device(), w, h).unwrap();
    let poison_color = [1u8, 2, 3, 4];
    let texels = |texture: &wgpu::Texture, texel: &[u8]| {
        let data: Vec<u8> = (0..w * h).flat_map(|_| texel.iter().copied()).collect();
        r.queue().write_texture(
            texture.as_image_copy(),
            &data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel.len() as u32 * w),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    };
    texels(&targets.color, &poison_color);
    texels(&targets.depth, &f32::NAN.to_le_bytes());
    texels(&targets.counts, bytemuck::bytes_of(&[0xdead_beefu32; 2]));
    r.upload(&Tape::compile(&f.scene).unwrap()).unwrap();
    r.render_to(&targets, &f.camera, &f.lighting, &s).unwrap();
    let sdfmarch::gpu::Readback { color, depth, counts } = r.read_targets(&targets).unwrap();
    assert!(color.chunks(4).all(|c| c != poison_color), "a colour texel kept its poison");
    assert!(color.chunks(4).all(|c| c[3] == 255), "alpha not written");
    assert!(depth.iter().all(|d| !d.is_nan()), "a depth texel kept its poison");
    assert!(counts.iter().flatten().all(|&c| c != 0xdead_beef), "a counter texel kept its poison");
}

/// A parameter edit rewrites the buffer and reuses the pipeline, interpreted or
/// generated, and the picture follows the edit (checked against the CPU).
#[test]
fn parameter_edit_reuses_the_pipeline() {
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.3, 0.7, 0.3))).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    let b = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.4) }, m).unwrap();
    let u = scene.add_blend(Blend::smooth(BlendOp::SmoothUnion, 0.1), a, b).unwrap();
    scene.add_root(u).unwrap();
    let camera = Camera::perspective(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO, 45.0);
    let s = settings(96);
    // The generated kernel reads parameters from the buffer too.
    for kind in [sdfmarch::gpu::KernelKind::Specialised, sdfmarch::gpu::KernelKind::Generated] {
        r.set_kernel(kind);
        let mut scene = scene.clone();
        gpu_frame(&mut r, &Tape::compile(&scene).unwrap(), &camera, &Lighting::default(), &s);
        let builds = r.pipeline_builds();
        scene.set_shape(a, Primitive::Sphere { radius: 0.8 }).unwrap();
        scene.set_blend(u, Blend::smooth(BlendOp::SmoothUnion, 0.3)).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        compare("edited", &mut r, &tape, &camera, &Lighting::default(), &s);
        r.set_kernel(sdfmarch::gpu::KernelKind::Specialised);
        assert_eq!(r.pipeline_builds(), builds, "a parameter edit rebuilt the {kind:?} pipeline");
    }
}

/// Bring your own device: a renderer on a device made here renders through the public
/// API into a texture made here, and reads it back; the result matches the CPU.
#[test]
fn renders_on_the_callers_device() {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = match pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())) {
        Ok(a) => a,
        Err(e) => {
            assert!(std::env::var("SDFMARCH_REQUIRE_GPU").as_deref() != Ok("1"), "no adapter: {e}");
            eprintln!("skipping GPU test: {e}");
            return;
        }
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    let s = RenderSettings { width: 96, height: 80, ..f.settings };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("mine"),
        size: wgpu::Extent3d { width: s.width, height: s.height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: COLOR_FORMAT,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let mut r = Renderer::new(&device, &queue).unwrap();
    let targets = RenderTargets::with_color(&device, texture).unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    r.upload(&tape).unwrap();
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &s).unwrap();
    queue.submit([encoder.finish()]);
    let sdfmarch::gpu::Readback { color, depth, .. } = r.read_targets(&targets).unwrap();
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &s).unwrap();
    let mut gpu = cpu.clone();
    gpu.color = image::RgbaImage::from_raw(s.width, s.height, color).unwrap();
    gpu.depth = depth;
    assert_agrees("own device", &gpu, &cpu);
}

/// A target larger than the device allows is refused with a device-limit error.
#[test]
fn oversized_target_is_refused() {
    let Some(r) = shared() else { return };
    let r = r.lock().unwrap();
    let max = r.device().limits().max_texture_dimension_2d;
    match RenderTargets::new(r.device(), max + 1, 16) {
        Err(Error::DeviceLimit { limit, value, .. }) => assert_eq!((limit, value), (max as u64, max as u64 + 1)),
        other => panic!("expected a device-limit error, got {other:?}"),
    }
}

/// A tape larger than the device's storage-buffer binding limit is refused on upload.
#[test]
fn oversized_tape_is_refused() {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let Ok(adapter) = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())) else {
        assert!(std::env::var("SDFMARCH_REQUIRE_GPU").as_deref() != Ok("1"), "no adapter");
        return;
    };
    let limits = wgpu::Limits { max_storage_buffer_binding_size: 1 << 16, ..wgpu::Limits::default() };
    let desc = wgpu::DeviceDescriptor { required_limits: limits, ..Default::default() };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc)).unwrap();
    let mut r = Renderer::new(&device, &queue).unwrap();
    let tape = Tape::compile(&tree(4096, true)).unwrap();
    match r.upload(&tape) {
        Err(Error::DeviceLimit { limit, .. }) => assert_eq!(limit, 1 << 16),
        other => panic!("expected a device-limit error, got {other:?}"),
    }
}

fn function_names(module: &naga::Module) -> Vec<String> {
    module.functions.iter().filter_map(|(_, f)| f.name.clone()).collect()
}

fn expression_count(module: &naga::Module) -> usize {
    module.functions.iter().map(|(_, f)| f.expressions.len()).sum::<usize>()
        + module.entry_points.iter().map(|e| e.function.expressions.len()).sum::<usize>()
}

/// The specialised kernel of a sphere-only scene holds no function of another primitive
/// or of an unused blend, and fewer expressions than the generic kernel.
#[test]
fn specialised_kernel_drops_unused_code() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let b = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::X)).unwrap();
    let u = scene.add_blend(Blend::hard(BlendOp::Union), a, b).unwrap();
    scene.add_root(u).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let kind = sdfmarch::gpu::KernelKind::Specialised;
    let special = Kernel::assemble(KernelKey::for_tape(&tape, kind, 1).unwrap()).specialised_module().unwrap();
    let generic = Kernel::assemble(KernelKey::generic(tape.max_depth, 1)).specialised_module().unwrap();
    let names = function_names(&special);
    let sd: Vec<_> = names.iter().filter(|n| n.starts_with("sd_")).collect();
    assert_eq!(sd, ["sd_sphere"], "primitive functions in a sphere-only kernel");
    let blends: Vec<_> = names.iter().filter(|n| n.starts_with("blend_")).collect();
    assert_eq!(blends, ["blend_union"], "blend functions in a union-only kernel");
    let generic_sd = function_names(&generic).iter().filter(|n| n.starts_with("sd_")).count();
    assert_eq!(generic_sd, PrimitiveKind::ALL.len());
    // Everything the generic kernel holds beyond the specialised one is at least the
    // bodies of the dropped primitive and blend functions.
    let dropped: usize = generic
        .functions
        .iter()
        .filter(|(_, f)| f.name.as_deref().is_some_and(|n| !names.iter().any(|m| m == n)))
        .map(|(_, f)| f.expressions.len())
        .sum();
    let (s, g) = (expression_count(&special), expression_count(&generic));
    assert!(dropped > 0 && s + dropped <= g, "specialised {s} + dropped {dropped} expressions > generic {g}");
}

/// The generated kernel of a two-sphere scene holds a function per object and no
/// distance interpreter; the material interpreter stays for a scene of two materials.
/// The specialised kernel of the same scene holds the distance interpreter.
#[test]
fn generated_kernel_has_no_distance_interpreter() {
    use sdfmarch::gpu::KernelKind;
    let mut scene = Scene::new();
    for (i, x) in [-0.6f32, 0.6].into_iter().enumerate() {
        let m = scene.add_material(Material::new(Vec3::new(0.8, 0.3 * i as f32, 0.2))).unwrap();
        let s = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
        scene.set_transform(s, Transform::from_translation(Vec3::new(x, 0.0, 0.0))).unwrap();
        scene.add_root(s).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    assert_eq!(tape.objects.len(), 2);
    let names = |kind| {
        let key = KernelKey::for_tape(&tape, kind, 1).unwrap();
        function_names(&Kernel::assemble_for(key, &tape).unwrap().specialised_module().unwrap())
    };
    let (generated, special) = (names(KernelKind::Generated), names(KernelKind::Specialised));
    let has = |names: &[String], f: &str| names.iter().any(|n| n == f);
    for f in ["object_0", "object_1", "generated_all", "eval_sample_range"] {
        assert!(has(&generated, f), "the generated kernel lacks {f}");
    }
    for f in ["eval_distance_range", "exec_distance", "exec_distance4"] {
        assert!(!has(&generated, f), "the generated kernel holds {f}");
        assert!(has(&special, f), "the specialised kernel lacks {f}");
    }
    assert!(!has(&special, "object_0"));
}

/// A depth-only kernel holds no normal, material, shadow or shading code; its depths
/// equal the shaded render's bit for bit, on the GPU and the CPU, and its colour is the
/// background.
#[test]
fn depth_only_kernel_drops_shading() {
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let key = KernelKey::for_tape(&tape, sdfmarch::gpu::KernelKind::Specialised, 1).unwrap();
    let names = function_names(&Kernel::assemble(KernelKey { shading: false, ..key }).specialised_module().unwrap());
    for gone in ["shade_surface", "surface_normal", "soft_shadow", "shade", "eval_sample_objects"] {
        assert!(!names.iter().any(|n| n == gone), "a depth-only kernel holds {gone}");
    }
    let shaded = RenderSettings { width: 48, height: 48, ..f.settings };
    let depth_only = RenderSettings { shading: false, ..shaded };
    let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let background = f.lighting.background.to_array().map(|c| sdfmarch::cpu::encode_srgb(c as f64));
    let mut frames = vec![(
        sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &shaded).unwrap(),
        sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &depth_only).unwrap(),
    )];
    if let Some(r) = shared() {
        let mut r = r.lock().unwrap();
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

/// A scene of one material gets a kernel without the material stack; a scene of two
/// keeps it. Both render like the CPU, which blends materials in either case.
#[test]
fn one_material_kernel_has_no_material_stack() {
    let kind = sdfmarch::gpu::KernelKind::Specialised;
    let mut functions = Vec::new();
    for materials in [1, 2] {
        let mut scene = Scene::new();
        let ms: Vec<_> = (0..materials)
            .map(|i| scene.add_material(Material::new(Vec3::new(0.8, 0.3 + 0.4 * i as f32, 0.2))).unwrap())
            .collect();
        let a = scene.add_primitive(Primitive::Sphere { radius: 0.6 }, ms[0]).unwrap();
        let b = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.4) }, ms[materials - 1]).unwrap();
        scene.set_transform(b, Transform::from_translation(Vec3::new(0.5, 0.2, 0.0))).unwrap();
        let u = scene.add_blend(Blend::smooth(BlendOp::SmoothUnion, 0.2), a, b).unwrap();
        scene.add_root(u).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        let key = KernelKey::for_tape(&tape, kind, 1).unwrap();
        functions.push(function_names(&Kernel::assemble(key).specialised_module().unwrap()));
        if let Some(r) = shared() {
            let camera = Camera::perspective(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO, 45.0);
            compare(
                &format!("{materials} materials"),
                &mut r.lock().unwrap(),
                &tape,
                &camera,
                &Lighting::default(),
                &settings(64),
            );
        }
    }
    let has = |names: &[String], f: &str| names.iter().any(|n| n == f);
    assert!(!has(&functions[0], "eval_sample_range") && !has(&functions[0], "eval_sample_objects"));
    assert!(has(&functions[1], "eval_sample_range") && has(&functions[1], "eval_sample_objects"));
}

/// Specialised, generic and generated kernels give the same pictures on the shipped
/// scenes and on random trees (every blend and kernel, prunes, transforms), with the
/// same counters.
#[test]
fn kernels_agree() {
    use sdfmarch::gpu::KernelKind;
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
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
                assert_eq!(f.stats.kernel.as_deref(), Some(kind.name()), "{name}");
                f
            })
            .collect();
        r.set_kernel(KernelKind::Specialised);
        for (other, label) in [(&frames[1], "generic"), (&frames[2], "generated")] {
            assert_agrees(&format!("{name}: specialised vs {label}"), &frames[0], other);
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
        let id = s.add_blend(Blend::smooth(op, rng.f32(0.0, 0.1)).with_kernel(kernel), a, b).unwrap();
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
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.9, 0.5, 0.2))).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    let b = scene.add_primitive(Primitive::Sphere { radius: 0.4 }, m).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::new(0.7, 0.0, 0.0))).unwrap();
    let u = scene.add_blend(Blend::hard(BlendOp::Union), a, b).unwrap();
    let camera = Camera::perspective(Vec3::new(0.0, 1.0, 3.5), Vec3::ZERO, 45.0);
    let mut grown = scene.clone();
    scene.add_root(u).unwrap();
    gpu_frame(&mut r, &Tape::compile(&scene).unwrap(), &camera, &Lighting::default(), &settings(64));
    let builds = r.pipeline_builds();
    let c = grown.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
    grown.set_transform(c, Transform::from_translation(Vec3::new(-0.7, 0.2, 0.0))).unwrap();
    let u2 = grown.add_blend(Blend::hard(BlendOp::Union), u, c).unwrap();
    grown.add_root(u2).unwrap();
    let tape = Tape::compile(&grown).unwrap();
    assert_eq!(tape.max_depth, 2);
    compare("grown", &mut r, &tape, &camera, &Lighting::default(), &settings(64));
    assert_eq!(r.pipeline_builds(), builds, "adding a sphere rebuilt the pipeline");
}

/// With culling, the GPU draws the same picture as without (to the tolerances of
/// `common::assert_cull_agrees`), and runs fewer instructions; its counts equal the CPU
/// reference's.
#[test]
fn culling_keeps_the_picture() {
    let Some(r) = shared() else { return };
    let mut r = r.lock().unwrap();
    let f = SceneFile::load("examples/scenes/spheres-1024.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let culled = RenderSettings { width: 64, height: 64, ..f.settings };
    let unculled = RenderSettings { cull: false, ..culled };
    let a = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &culled);
    let b = gpu_frame(&mut r, &tape, &f.camera, &f.lighting, &unculled);
    common::assert_cull_agrees("spheres-1024 on the GPU", &a, &b);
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
