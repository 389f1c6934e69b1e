//! Pruning per region, measured: the CPU path on the peers' scenes (Fidget's, written
//! every way: roots, one balanced tree, one chain) at 512², on molecule-like and
//! forest-like models (`tests/suite/common/models.rs`) written each way, compiled and rendered
//! depth only at 512², a scene of 100 000 primitives compiled, cells and all, and
//! rendered shaded at 512², and grids of copies of a sphere (a repeat, whose copies share
//! their cells, against the same spheres as roots) compiled and rendered depth only at
//! 512². `../shared/peers/side-by-side.sh` runs Fidget beside the
//! render example on the same scenes; this is the in-crate half.
//!
//! `cargo bench --bench regions`. Each render's deterministic counters (steps and node
//! evaluations per pixel, the floor of primitives that can change the field at a step,
//! and the cells the compile's budgets capped) are printed once before it is timed.

#[path = "../tests/suite/common/models.rs"]
#[allow(dead_code)]
mod models;
#[path = "../tests/suite/common/peers.rs"]
#[allow(dead_code)]
mod peers;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec3;
use models::{Joined, forest, forest_view, molecule, molecule_view};
use peers::{WRITTEN, peers, peers_view};
use sdfmarch::compile::Tape;
use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, Projection, RenderSettings, Scene, Transform};

/// 25 000 blobs of four spheres, each a balanced quadratic smooth union, on a 250 x 100
/// grid in the z = 0 plane: 100 000 primitives.
fn blobs() -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::splat(0.5))).expect("material");
    for i in 0..25_000u32 {
        let centre = Vec3::new((i % 250) as f32 * 0.1 - 12.45, (i / 250) as f32 * 0.1 - 4.95, 0.0);
        let spheres: Vec<_> = (0..4)
            .map(|k| {
                let id = s.add_primitive(Primitive::Sphere { radius: 0.02 }, m).expect("sphere");
                let offset = Vec3::new([-1.0, 1.0][k % 2], [-1.0, 1.0][k / 2], 0.0) * 0.02;
                s.set_transform(id, Transform::from_translation(centre + offset)).expect("transform");
                id
            })
            .collect();
        let a = s.add_blend(Blend::smooth_union(0.005), spheres[0], spheres[1]).expect("blend");
        let b = s.add_blend(Blend::smooth_union(0.005), spheres[2], spheres[3]).expect("blend");
        let blob = s.add_blend(Blend::smooth_union(0.005), a, b).expect("blend");
        s.add_root(blob).expect("root");
    }
    s
}

fn compile(c: &mut Criterion) {
    let scene = blobs();
    let mut group = c.benchmark_group("compile");
    group.sample_size(10);
    group.bench_function("100k primitives", |b| b.iter(|| Tape::compile(&scene).expect("compiles")));
    group.finish();
}

/// The blobs at 512², shaded with shadows, seen from above the grid's near edge.
fn render_blobs(c: &mut Criterion) {
    let tape = Tape::compile(&blobs()).expect("compiles");
    let camera = Camera {
        eye: Vec3::new(0.0, -14.0, 9.0),
        target: Vec3::ZERO,
        up: Vec3::Z,
        projection: Projection::Perspective { fov_y_degrees: 50.0 },
    };
    let settings = RenderSettings { width: 512, height: 512, ..RenderSettings::default() };
    let lighting = Lighting::default();
    let mut group = c.benchmark_group("cpu f32, 512², shaded");
    group.sample_size(10);
    group.bench_function("100k primitives", |b| {
        b.iter(|| sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &settings).expect("renders"))
    });
    group.finish();
}

fn cpu_peers(c: &mut Criterion) {
    let (camera, settings) = peers_view(512);
    let lighting = Lighting::default();
    let mut group = c.benchmark_group("cpu f32, 512², depth only");
    group.sample_size(10);
    for (name, how) in WRITTEN {
        let tape = Tape::compile(&peers(name, how)).expect("compiles");
        let frame = sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &settings).expect("renders");
        let s = &frame.stats;
        eprintln!(
            "{name} as {how:?}: {:.2} steps/px, {:.2} node evals/px",
            s.steps_per_pixel,
            s.node_evals_per_pixel.unwrap_or(0.0)
        );
        group.bench_function(BenchmarkId::new(name, format!("{how:?}")), |b| {
            b.iter(|| sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &settings).expect("renders"))
        });
    }
    group.finish();
}

/// The models, each way they are written: their compile, then their render at 512²,
/// depth only, with the counters printed first.
fn cpu_models(c: &mut Criterion) {
    let lighting = Lighting::default();
    let models: Vec<(String, Scene, (Camera, RenderSettings))> = Joined::ALL
        .into_iter()
        .flat_map(|how| {
            [
                (format!("molecule 1k {how:?}"), molecule(1001, 1, how), molecule_view(512)),
                (format!("forest 300 {how:?}"), forest(300, 1, how), forest_view(512)),
            ]
        })
        .collect();
    let mut group = c.benchmark_group("models, cpu f32, 512², depth only");
    group.sample_size(10);
    for (name, scene, (camera, settings)) in &models {
        let tape = Tape::compile(scene).expect("compiles");
        let frame = sdfmarch::cpu::render::<f32>(&tape, camera, &lighting, settings).expect("renders");
        let floor = sdfmarch::cpu::floor_per_step(&tape, camera, &lighting, settings).expect("renders");
        let s = &frame.stats;
        eprintln!(
            "{name}: {} instructions, {:.2} steps/px, {:.2} node evals/px ({:.2} a step), a floor of {floor:.2} \
             primitives a step, {} capped cells, {} pixels out of steps",
            tape.len(),
            s.steps_per_pixel,
            s.node_evals_per_pixel.unwrap_or(0.0),
            s.node_evals_per_pixel.unwrap_or(0.0) / s.steps_per_pixel,
            tape.capped_cells(),
            s.out_of_steps,
        );
        group.bench_function(BenchmarkId::new("compile", name), |b| b.iter(|| Tape::compile(scene).expect("compiles")));
        group.bench_function(BenchmarkId::new("render", name), |b| {
            b.iter(|| sdfmarch::cpu::render::<f32>(&tape, camera, &lighting, settings).expect("renders"))
        });
    }
    group.finish();
}

/// A sphere of radius 0.3 repeated 1 apart `n` x `n` times along x and z, or the same
/// spheres as `n * n` roots.
fn grid(n: u32, roots: bool) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::splat(0.5))).expect("material");
    if !roots {
        let ball = s.add_primitive(Primitive::Sphere { radius: 0.3 }, m).expect("sphere");
        let repeat = sdfmarch::scene::Modifier::Repeat { spacing: Vec3::ONE, counts: [n, 1, n] };
        let grid = s.add_modifier(repeat, ball).expect("repeat");
        s.add_root(grid).expect("root");
        return s;
    }
    let half = (n as f32 - 1.0) / 2.0;
    for i in 0..n * n {
        let ball = s.add_primitive(Primitive::Sphere { radius: 0.3 }, m).expect("sphere");
        let at = Vec3::new((i % n) as f32 - half, 0.0, (i / n) as f32 - half);
        s.set_transform(ball, Transform::from_translation(at)).expect("transform");
        s.add_root(ball).expect("root");
    }
    s
}

/// The grids, seen from above at 512² (`docs/performance.md`, Copies): the compile of a
/// repeat of 4 x 4, 100 x 100 and 1000 x 1000 copies (the same cells, built about one
/// copy of each class) and of 10 000 roots, and the renders of the 100 x 100 repeat and
/// roots.
fn copies(c: &mut Criterion) {
    let camera = Camera {
        eye: Vec3::new(0.3, 60.0, 40.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: 100.0 },
    };
    let settings = RenderSettings { width: 512, height: 512, shading: false, ..RenderSettings::default() };
    let lighting = Lighting::default();
    let mut group = c.benchmark_group("copies, cpu f32, 512², depth only");
    group.sample_size(10);
    for (name, scene) in [
        ("repeat 4x4", grid(4, false)),
        ("repeat 100x100", grid(100, false)),
        ("repeat 1000x1000", grid(1000, false)),
        ("roots 100x100", grid(100, true)),
    ] {
        group
            .bench_function(BenchmarkId::new("compile", name), |b| b.iter(|| Tape::compile(&scene).expect("compiles")));
        if name.ends_with("100x100") {
            let tape = Tape::compile(&scene).expect("compiles");
            let s = sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &settings).expect("renders").stats;
            let evals = s.node_evals_per_pixel.unwrap_or(0.0);
            eprintln!(
                "{name}: {} hits, {:.2} steps/px, {evals:.2} node evals/px ({:.2} a step)",
                s.hits,
                s.steps_per_pixel,
                evals / s.steps_per_pixel
            );
            group.bench_function(BenchmarkId::new("render", name), |b| {
                b.iter(|| sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &settings).expect("renders"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, compile, render_blobs, cpu_peers, cpu_models, copies);
criterion_main!(benches);
