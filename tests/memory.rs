//! A long run of GPU renders keeps the process's memory flat: 1000 dispatches, each with
//! a camera of its own, add less than a few megabytes. Its own test binary, so that no
//! other test's allocations share the process.

#[path = "suite/common/mod.rs"]
mod common;

use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene};

/// The process's resident set, in bytes, from `/proc/self/status`.
fn resident_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).expect("a VmRSS line");
    let kb: u64 = line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("VmRSS in kB");
    kb * 1024
}

/// 1000 renders after 100 of warm-up grow the resident set by under 16 MB. With its
/// configuration in a uniform buffer, the kernel grew it by about 640 kB a dispatch on
/// lavapipe (Mesa 22.3), which specialises a shader on the uniforms it reads and kept
/// every variant: 640 MB over this run.
#[test]
#[cfg(target_os = "linux")]
fn a_thousand_renders_keep_memory_flat() {
    let Some(mut r) = common::gpu::renderer() else { return };
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    scene.add_root(ball).unwrap();
    r.upload(&Tape::compile(&scene).unwrap()).unwrap();
    let s = RenderSettings { width: 8, height: 8, ..RenderSettings::default() };
    let mut render = |i: u32| {
        let eye = Vec3::new((i as f32 * 0.01).sin() * 3.0, 0.5, (i as f32 * 0.01).cos() * 3.0);
        let frame = r.render(&Camera::perspective_degrees(eye, Vec3::ZERO, 45.0), &Lighting::default(), &s).unwrap();
        assert!(frame.stats.hits > 0, "render {i} shows no sphere");
    };
    (0..100).for_each(&mut render);
    let before = resident_bytes();
    (100..1100).for_each(&mut render);
    let grown = resident_bytes().saturating_sub(before);
    assert!(grown < 16 << 20, "1000 renders grew the resident set by {} kB", grown >> 10);
}
