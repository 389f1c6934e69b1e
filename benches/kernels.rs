//! Kernel configurations that change GPU occupancy, compared in one run on one adapter:
//! workgroup shapes, and specialised, generic and generated kernels on the shipped scenes
//! and a one-sphere scene, with the CPU reference as a baseline.
//!
//! `cargo bench --bench kernels`. The adapter is part of every benchmark's name, because
//! a software adapter (lavapipe) says little about a real GPU.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene, SceneFile};

const SIZE: u32 = 128;
const SCENES: &[&str] = &["showcase", "primitives"];
const WORKGROUPS: &[[u32; 2]] = &[[8, 8], [16, 16], [32, 8], [8, 32], [16, 4], [64, 1]];

fn load(name: &str) -> (SceneFile, Tape, RenderSettings) {
    let file = SceneFile::load(format!("examples/scenes/{name}.json")).expect("shipped scene");
    let tape = Tape::compile(&file.scene).expect("shipped scene compiles");
    let settings = RenderSettings { width: SIZE, height: SIZE, ..file.settings };
    (file, tape, settings)
}

fn workgroups(c: &mut Criterion) {
    let mut renderer = match Renderer::headless() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("no GPU benchmarks: {e}");
            return;
        }
    };
    let adapter = renderer.adapter_name().to_string();
    let mut group = c.benchmark_group(format!("workgroup/{adapter}"));
    group.sample_size(10);
    for name in SCENES {
        let (file, tape, settings) = load(name);
        renderer.upload(&tape).expect("upload");
        for &[x, y] in WORKGROUPS {
            renderer.set_workgroup_size(x, y).expect("workgroup size within limits");
            // Build the pipeline outside the measurement.
            renderer.render(&file.camera, &file.lighting, &settings).expect("render");
            group.bench_with_input(BenchmarkId::new(*name, format!("{x}x{y}")), &(), |b, _| {
                b.iter(|| renderer.render(&file.camera, &file.lighting, &settings).expect("render"))
            });
        }
    }
    group.finish();
}

fn one_sphere() -> (SceneFile, Tape, RenderSettings) {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(glam::Vec3::new(0.8, 0.3, 0.2))).expect("valid material");
    let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).expect("valid sphere");
    scene.add_root(s).expect("known node");
    let camera = Camera::perspective_degrees(glam::Vec3::new(0.0, 1.0, 3.0), glam::Vec3::ZERO, 45.0);
    let settings = RenderSettings { width: SIZE, height: SIZE, ..RenderSettings::default() };
    let tape = Tape::compile(&scene).expect("compiles");
    (SceneFile { scene, camera, lighting: Lighting::default(), settings }, tape, settings)
}

fn kernels(c: &mut Criterion) {
    let Ok(mut renderer) = Renderer::headless() else { return };
    let adapter = renderer.adapter_name().to_string();
    let mut group = c.benchmark_group(format!("kernel/{adapter}"));
    group.sample_size(10);
    let scenes = [("primitives", load("primitives")), ("one-sphere", one_sphere()), ("showcase", load("showcase"))];
    for (name, (file, tape, settings)) in &scenes {
        for kind in [KernelKind::Specialised, KernelKind::Generic, KernelKind::Generated] {
            renderer.set_kernel(kind);
            renderer.upload(tape).expect("upload");
            renderer.render(&file.camera, &file.lighting, settings).expect("render");
            group.bench_with_input(BenchmarkId::new(*name, kind.name()), &(), |b, _| {
                b.iter(|| renderer.render(&file.camera, &file.lighting, settings).expect("render"))
            });
        }
    }
    group.finish();
}

fn cpu_reference(c: &mut Criterion) {
    let mut group = c.benchmark_group("cpu");
    group.sample_size(10);
    for name in SCENES {
        let (file, tape, settings) = load(name);
        group.bench_function(BenchmarkId::new(*name, "f32"), |b| {
            b.iter(|| sdfmarch::cpu::render::<f32>(&tape, &file.camera, &file.lighting, &settings).expect("render"))
        });
    }
    group.finish();
}

// No HTML plots: criterion draws them with plotters, which the quality example builds
// with embedded-font text (`ab_glyph`), and criterion registers no font for it.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = kernels, workgroups, cpu_reference
}
criterion_main!(benches);
