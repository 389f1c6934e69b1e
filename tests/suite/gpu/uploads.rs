//! Uploads, edits and pipelines: what an edit writes and rebuilds, the kernel chosen, the
//! pipelines built ahead, GPU time, and views encoded before one submission.

use super::{color_texture, compare};
use crate::common::gpu::{adapter, gpu_frame, renderer, shared};
use crate::common::scenes::tree;
use crate::common::{Rng, settings};
use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{KernelKind, RenderTargets, Renderer};
use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, RenderSettings, Scene, SceneFile, Transform};
use sdfmarch::{Error, Frame, GpuError};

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

/// A pipeline built on another thread (`prepare_off_thread`, then `add_prepared`) is
/// the one the frame uses: the frame of targets with the surface plane builds none, and
/// reads back, every plane, what a renderer that built it on demand draws. A build made
/// before the workgroup size changed is dropped, and the surface plane without shading
/// is refused up front.
#[test]
fn a_pipeline_built_on_another_thread_serves_the_frame() {
    let Some(adapter) = adapter() else { return };
    let f = SceneFile::load("examples/scenes/primitives.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let (w, h) = (24, 16);
    let frame = |prepared: bool| {
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
        let mut r = Renderer::new(&device, &queue).unwrap();
        r.set_kernel(KernelKind::Specialised);
        r.upload(&tape).unwrap();
        if prepared {
            let unshaded = RenderSettings { shading: false, ..f.settings };
            let refused = r.prepare_off_thread(&f.lighting, &unshaded, true).map(|b| b.is_some());
            assert!(matches!(refused, Err(Error::Gpu(GpuError::Target(_)))), "{refused:?}");
            let stale = r.prepare_off_thread(&f.lighting, &f.settings, true).unwrap().expect("a build to run");
            r.set_workgroup_size(4, 4).unwrap();
            r.add_prepared(stale.run().unwrap());
            assert_eq!(r.pipeline_builds(), 0, "a build for another workgroup size is dropped");
            let build = r.prepare_off_thread(&f.lighting, &f.settings, true).unwrap().expect("a build to run");
            let built = std::thread::spawn(move || build.run()).join().expect("the build's thread").unwrap();
            r.add_prepared(built);
            assert_eq!(r.pipeline_builds(), 1);
            assert!(r.prepare_off_thread(&f.lighting, &f.settings, true).unwrap().is_none(), "built already");
        } else {
            r.set_workgroup_size(4, 4).unwrap();
        }
        let targets = RenderTargets::new(&device, w, h).unwrap().with_surface();
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        r.encode(&mut encoder, &targets, &f.camera, &f.lighting, &f.settings).unwrap();
        queue.submit([encoder.finish()]);
        assert_eq!(r.pipeline_builds(), 1, "prepared: {prepared}");
        r.read_targets(&targets).unwrap()
    };
    let (prepared, on_demand) = (frame(true), frame(false));
    assert!(prepared.normals.is_some() && prepared.material_ids.is_some());
    assert_eq!(
        (&prepared.color, &prepared.counts, &prepared.normals, &prepared.material_ids),
        (&on_demand.color, &on_demand.counts, &on_demand.normals, &on_demand.material_ids)
    );
    assert!(prepared.depth.iter().zip(&on_demand.depth).all(|(a, b)| a.to_bits() == b.to_bits()));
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
