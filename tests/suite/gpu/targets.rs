//! Targets and regions: every pixel written, the surface plane, regions that assemble the
//! image, the caller's textures and the ones refused.

use super::{color_texture, compare};
use crate::common;
use crate::common::agree::{ROUNDING, assert_agree};
use crate::common::gpu::{POISON_COLOR, POISON_COUNT, adapter, gpu_frame, poison, shared};
use crate::common::settings;
use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{RenderTargets, Renderer};
use sdfmarch::scene::{
    Blend, Camera, Lighting, Material, Primitive, Region, RenderSettings, Scene, SceneFile, Transform,
};
use sdfmarch::{Error, Frame, GpuError};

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
/// CPU's normals and material ids (`tests/suite/conformance.rs` holds them to the closed-form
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
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.to_string().contains(needle), "{reason}"),
        other => panic!("expected a target error naming {needle:?}, got {other:?}"),
    };
    let depth_only = RenderSettings { shading: false, ..s };
    refused(r.render_to(&targets, &camera, &Lighting::default(), &depth_only), "depth-only");
    let own = RenderTargets::new(r.device(), 96, 96).unwrap().with_surface();
    r.set_pass(sdfmarch::gpu::Pass::Fragment);
    refused(r.render_to(&own, &camera, &Lighting::default(), &s), "surface plane");
    r.set_pass(sdfmarch::gpu::Pass::Compute);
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
    let mut counts = vec![[0u32; 4]; 90 * 61];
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
    // `render_region` draws the second as a frame of its own size, whose statistics
    // count its own pixels, without the whole image's beams.
    let region = Region { x: 37, y: 0, width: 53, height: 29 };
    let window = r.render_region(&f.camera, &f.lighting, &s, region).unwrap();
    assert_eq!((window.width, window.height), (53, 29));
    let crop = |j: usize, i: usize| (j * 90 + 37 + i, j * 53 + i);
    let pixels = (0..29).flat_map(|j| (0..53).map(move |i| crop(j, i)));
    assert!(pixels.clone().all(|(to, from)| whole.depth[to].to_bits() == window.depth[from].to_bits()), "its depth");
    assert!(pixels.clone().all(|(to, from)| whole.counts[to] == window.counts[from]), "its counters");
    let raw = |f: &sdfmarch::Frame, k: usize| f.color.as_raw()[4 * k..4 * k + 4].to_vec();
    assert!(pixels.clone().all(|(to, from)| raw(&whole, to) == raw(&window, from)), "its colour");
    let hits = pixels.clone().filter(|&(to, _)| whole.depth[to].is_finite()).count() as u64;
    assert_eq!((window.stats.hits, window.stats.beam_steps_per_pixel, window.stats.tiles), (hits, None, None));
    let steps: u64 = pixels.map(|(to, _)| whole.counts[to][0] as u64).sum();
    assert_eq!(window.stats.steps_per_pixel, steps as f64 / (53.0 * 29.0));
    let targets = RenderTargets::new(r.device(), 40, 40).unwrap();
    let mut encoder = r.device().create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    match r.encode_region(&mut encoder, &targets, [60, 30], &f.camera, &f.lighting, &s) {
        Err(Error::Gpu(GpuError::Target(reason))) => {
            assert!(reason.to_string().contains("passes the 90 x 61 image"), "{reason}")
        }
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
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.to_string().contains("colour-only"), "{reason}"),
        other => panic!("expected a target error, got {other:?}"),
    }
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
        Err(Error::Gpu(GpuError::Target(reason))) => assert!(reason.to_string().contains(needle), "{reason}"),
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

/// A CPU frame written into larger targets at an offset reads back as itself there, bit
/// for bit, in every plane (colour, depth, counters, normals, materials); a frame that
/// passes the targets' edge is refused.
#[test]
fn a_cpu_frame_written_into_targets_reads_back_as_itself() {
    let Some(r) = shared() else { return };
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let s = RenderSettings { width: 40, height: 30, ..f.settings };
    let frame = sdfmarch::cpu::render::<f32>(&Tape::compile(&f.scene).unwrap(), &f.camera, &f.lighting, &s).unwrap();
    assert!(frame.stats.hits > 100, "{}", frame.stats);
    let targets = RenderTargets::new(r.device(), 50, 40).unwrap().with_surface();
    targets.write(r.queue(), &frame, [5, 7]).unwrap();
    let back = r.read_targets(&targets).unwrap();
    let at = |j: usize, i: usize| (j + 7) * 50 + i + 5;
    for j in 0..30 {
        for i in 0..40 {
            let (to, from) = (at(j, i), j * 40 + i);
            assert_eq!(
                back.color[4 * to..4 * to + 4],
                frame.color.as_raw()[4 * from..4 * from + 4],
                "colour at {i}, {j}"
            );
            assert_eq!(back.depth[to].to_bits(), frame.depth[from].to_bits(), "depth at {i}, {j}");
            assert_eq!(back.counts[to], frame.counts[from], "counters at {i}, {j}");
            assert_eq!(back.normals.as_ref().unwrap()[to], frame.normals.as_ref().unwrap()[from], "normal at {i}, {j}");
            assert_eq!(back.material_ids.as_ref().unwrap()[to], frame.material_ids.as_ref().unwrap()[from]);
        }
    }
    match targets.write(r.queue(), &frame, [11, 0]) {
        Err(Error::Gpu(GpuError::Target(reason))) => {
            assert!(reason.to_string().contains("passes the 50 x 40"), "{reason}")
        }
        other => panic!("expected a target error, got {other:?}"),
    }
}
