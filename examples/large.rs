//! Compile time and memory of one large scene: a chain, a balanced tree or a list of roots
//! of `--nodes` parts joined by smooth unions, built, compiled and (with `--gpu`)
//! uploaded, with the time of each and the bytes per node; with `--file`, through a scene
//! file saved and loaded back, which the render example then draws. The parts are spheres
//! on a grid, or a model (`--model molecule|forest`, `tests/suite/common/models.rs`, seeded by
//! `--seed`); `--fidget FILE` writes a molecule's spheres for Fidget's harness
//! (`../shared/peers/`, scene f).
//!
//! ```sh
//! for shape in chain tree roots; do
//!     cargo run --release --example large -- --shape $shape --nodes 1000000 --gpu
//! done
//! cargo run --release --example large -- --model molecule --nodes 1001 --file molecule.json
//! ```
//!
//! The CPU figure is the process's peak resident memory (Linux's `VmHWM`) above what it
//! held before the scene was built, over the scene's nodes; the GPU figure is the tape's
//! buffer, as `Renderer::last_upload_bytes` reports the first upload.

#[path = "../tests/suite/common/models.rs"]
#[allow(dead_code)]
mod models;

use std::time::Instant;

use clap::{Parser, ValueEnum};
use sdfmarch::compile::Tape;
use sdfmarch::glam::Vec3;
use sdfmarch::gpu::Renderer;
use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, RenderSettings, Scene, SceneFile, Transform};

/// How the spheres are joined.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Shape {
    /// Each sphere blended with the chain so far.
    Chain,
    /// Pairs of pairs, balanced.
    Tree,
    /// Every sphere a root of its own.
    Roots,
}

/// What the parts are.
#[derive(Clone, Copy, Debug, PartialEq, ValueEnum)]
enum Model {
    /// Spheres of radius 0.4 on a square grid of unit spacing, smooth unions of k = 0.1.
    Grid,
    /// Molecule-like random walks of blended spheres.
    Molecule,
    /// Forest-like trees of rounded boxes, cylinders and blobs.
    Forest,
}

#[derive(Parser)]
struct Args {
    #[arg(long, value_enum, default_value = "chain")]
    shape: Shape,
    /// Spheres, or a model's parts (the scene has about twice as many nodes for a chain or a
    /// tree); a forest's parts are trees, of about nine primitives each.
    #[arg(long, default_value_t = 100_000, value_parser = at_least_one)]
    nodes: usize,
    /// The parts: spheres on a grid, or a model.
    #[arg(long, value_enum, default_value = "grid")]
    model: Model,
    /// The model's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the molecule's spheres to this file, as Fidget's harness reads them (with
    /// `--model molecule`).
    #[arg(long)]
    fidget: Option<std::path::PathBuf>,
    /// Upload the tape to the GPU as well.
    #[arg(long)]
    gpu: bool,
    /// Save the scene to this scene file, load it back and compile what was loaded.
    #[arg(long)]
    file: Option<std::path::PathBuf>,
}

/// A line of `/proc/self/status`, in bytes; `None` off Linux.
fn status_bytes(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
}

/// The scene: `n` parts of `model`, joined as `shape` says (the grid's spheres of radius
/// 0.4 at unit spacing by smooth unions of k = 0.1).
fn scene(model: Model, shape: Shape, n: usize, seed: u64) -> sdfmarch::Result<Scene> {
    let how = match shape {
        Shape::Chain => models::Joined::Chain,
        Shape::Tree => models::Joined::Tree,
        Shape::Roots => models::Joined::Roots,
    };
    match model {
        Model::Molecule => return Ok(models::molecule(n, seed, how)),
        Model::Forest => return Ok(models::forest(n, seed, how)),
        Model::Grid => {}
    }
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::splat(0.7)))?;
    let side = (n as f64).sqrt().ceil() as usize;
    let mut spheres = Vec::with_capacity(n);
    for i in 0..n {
        let id = scene.add_primitive(Primitive::Sphere { radius: 0.4 }, m)?;
        let at = Vec3::new((i % side) as f32, 0.0, (i / side) as f32);
        scene.set_transform(id, Transform::from_translation(at))?;
        spheres.push(id);
    }
    models::join(&mut scene, spheres, |_| Blend::smooth_union(0.1), how);
    Ok(scene)
}

/// A count of parts: a scene needs one at least.
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("a scene needs at least one part".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

fn main() -> std::process::ExitCode {
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    if args.fidget.is_some() && args.model != Model::Molecule {
        return Err("--fidget writes a molecule's spheres: it needs --model molecule".into());
    }
    let before = status_bytes("VmRSS:");
    let start = Instant::now();
    let mut scene = scene(args.model, args.shape, args.nodes, args.seed)?;
    let built = start.elapsed();
    if let Some(path) = &args.fidget {
        std::fs::write(path, models::molecule_fidget_file(args.nodes, args.seed))?;
    }
    let mut through_file = String::new();
    if let Some(path) = &args.file {
        let (camera, settings) = match args.model {
            Model::Grid => {
                (Camera::perspective_degrees(Vec3::new(0.0, 50.0, -50.0), Vec3::ZERO, 45.0), RenderSettings::default())
            }
            Model::Molecule => models::molecule_view(512),
            Model::Forest => models::forest_view(512),
        };
        let file = SceneFile { scene, camera, lighting: Lighting::default(), settings };
        file.save(path)?;
        drop(file);
        let start = Instant::now();
        scene = SceneFile::load(path)?.scene;
        let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        through_file =
            format!(", saved ({:.1} MB) and loaded in {:.2} s", bytes as f64 * 1e-6, start.elapsed().as_secs_f64());
    }
    let start = Instant::now();
    let tape = Tape::compile(&scene)?;
    let compiled = start.elapsed();
    let nodes = scene.nodes().len() as f64;
    let cpu = before.zip(status_bytes("VmHWM:")).map(|(b, peak)| peak.saturating_sub(b) as f64 / nodes);
    print!(
        "{:?} {:?}: {} nodes, built in {:.2} s{through_file}, compiled in {:.2} s to {} instructions ({} cells, {} \
         capped); CPU peak {} bytes/node",
        args.model,
        args.shape,
        scene.nodes().len(),
        built.as_secs_f64(),
        compiled.as_secs_f64(),
        tape.len(),
        tape.cells().len(),
        tape.capped_cells(),
        cpu.map_or("n/a".into(), |b| format!("{b:.0}")),
    );
    if args.gpu {
        let mut renderer = Renderer::headless()?;
        let start = Instant::now();
        match renderer.upload(&tape) {
            Ok(()) => {
                let bytes = renderer.last_upload_bytes();
                print!(
                    "; GPU {:.0} bytes/node ({:.1} MB, uploaded in {:.2} s)",
                    bytes as f64 / nodes,
                    bytes as f64 * 1e-6,
                    start.elapsed().as_secs_f64()
                );
            }
            // Past the device's buffer limits: the library says which, before allocating.
            Err(e) => print!("; GPU refused: {e}"),
        }
    }
    println!();
    Ok(())
}
