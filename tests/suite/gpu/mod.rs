//! The GPU kernel against the CPU reference, on whatever adapter wgpu finds (lavapipe in
//! CI, where `SDFMARCH_REQUIRE_GPU=1` turns a missing adapter into a failure). The CPU
//! reference here runs in f32, the kernel's precision, with the same algorithm step for
//! step, so the two differ only by rounding: `common::agree::ROUNDING` says how much.

mod agreement;
use crate::common;
mod devices;
mod targets;
mod uploads;

use common::agree::{ROUNDING, assert_agree};
use common::gpu::gpu_frame;
use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{COLOR_FORMAT, Renderer};
use sdfmarch::scene::{Camera, Lighting, RenderSettings, Scene};

/// The scene of the one root that `build` makes, compiled, and a camera that sees it.
fn micro_scene(build: impl FnOnce(&mut Scene) -> sdfmarch::scene::NodeId) -> (Tape, Camera) {
    let mut scene = Scene::new();
    let root = build(&mut scene);
    scene.add_root(root).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(2.2, 1.8, 3.0), Vec3::ZERO, 40.0);
    (Tape::compile(&scene).unwrap(), camera)
}

/// Renders on the GPU and on the f32 CPU reference, and holds the two to [`ROUNDING`].
fn compare(name: &str, r: &mut Renderer, tape: &Tape, camera: &Camera, lighting: &Lighting, s: &RenderSettings) {
    let gpu = gpu_frame(r, tape, camera, lighting, s);
    let cpu = sdfmarch::cpu::render::<f32>(tape, camera, lighting, s).expect("CPU render");
    assert_agree(name, &gpu, &cpu, ROUNDING);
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
