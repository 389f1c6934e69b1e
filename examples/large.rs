//! Compile time and memory of one large scene: a chain, a balanced tree or a list of roots
//! of `--nodes` spheres joined by smooth unions, built, compiled and (with `--gpu`)
//! uploaded, with the time of each and the bytes per node; with `--file`, through a scene
//! file saved and loaded back.
//!
//! ```sh
//! for shape in chain tree roots; do
//!     cargo run --release --example large -- --shape $shape --nodes 1000000 --gpu
//! done
//! ```
//!
//! The CPU figure is the process's peak resident memory (Linux's `VmHWM`) above what it
//! held before the scene was built, over the scene's nodes; the GPU figure is the tape's
//! buffer, as `Renderer::last_upload_bytes` reports the first upload.

use std::time::Instant;

use clap::{Parser, ValueEnum};
use sdfmarch::compile::Tape;
use sdfmarch::glam::Vec3;
use sdfmarch::gpu::Renderer;
use sdfmarch::scene::{
    Blend, Camera, Lighting, Material, NodeId, Primitive, RenderSettings, Scene, SceneFile, Transform,
};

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

#[derive(Parser)]
struct Args {
    #[arg(long, value_enum, default_value = "chain")]
    shape: Shape,
    /// Spheres (the scene has about twice as many nodes for a chain or a tree).
    #[arg(long, default_value_t = 100_000)]
    nodes: usize,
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

/// The scene: `n` spheres of radius 0.4 on a square grid of unit spacing, joined as
/// `shape` says with smooth unions of k = 0.1.
fn scene(shape: Shape, n: usize) -> sdfmarch::Result<Scene> {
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
    let blend = Blend::smooth_union(0.1);
    match shape {
        Shape::Roots => spheres.into_iter().try_for_each(|s| scene.add_root(s))?,
        Shape::Chain => {
            let mut chain = spheres[0];
            for &s in &spheres[1..] {
                chain = scene.add_blend(blend, chain, s)?;
            }
            scene.add_root(chain)?;
        }
        Shape::Tree => {
            let mut level: Vec<NodeId> = spheres;
            while level.len() > 1 {
                let mut next = Vec::with_capacity(level.len().div_ceil(2));
                for pair in level.chunks(2) {
                    next.push(if let [a, b] = pair { scene.add_blend(blend, *a, *b)? } else { pair[0] });
                }
                level = next;
            }
            scene.add_root(level[0])?;
        }
    }
    Ok(scene)
}

fn main() -> sdfmarch::Result<()> {
    let args = Args::parse();
    let before = status_bytes("VmRSS:");
    let start = Instant::now();
    let mut scene = scene(args.shape, args.nodes)?;
    let built = start.elapsed();
    let mut through_file = String::new();
    if let Some(path) = &args.file {
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 50.0, -50.0), Vec3::ZERO, 45.0);
        let file = SceneFile { scene, camera, lighting: Lighting::default(), settings: RenderSettings::default() };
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
        "{:?}: {} nodes, built in {:.2} s{through_file}, compiled in {:.2} s to {} instructions; CPU peak {} bytes/node",
        args.shape,
        scene.nodes().len(),
        built.as_secs_f64(),
        compiled.as_secs_f64(),
        tape.len(),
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
