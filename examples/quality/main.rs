//! Sweeps sphere-tracing quality settings, measures each against an f64 reference, and
//! writes the error against the run time: `quality.csv` (every setting), `quality.md` (the
//! Pareto-optimal settings) and `quality.png` (a log-log plot with the front and the
//! crate's default marked).
//!
//! ```text
//! cargo run --release --example quality -- examples/scenes/showcase.json --out target/quality \
//!     [--device auto|gpu|cpu] [--width W --height H] [--repeats N]
//! ```
//!
//! The sweep is not a full product. Around the crate's default (`RenderSettings::default()`)
//! it runs a grid of maximum steps x epsilon scale at the default omega and the first
//! kernel, then the steps at each other omega, then the steps with each other kernel (on
//! the CPU there is one "kernel", `cpu`). Timings are medians over `--repeats` round-robin
//! rounds of the whole sweep, after a discarded render wherever a pipeline was built. The
//! reference is the f64 CPU tracer with a tight epsilon, a large step budget and omega 1,
//! cached under `--out`. `docs/quality.md` says what each column means.

mod errors;
mod plot;
mod reference;
mod report;
mod sweep;

use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, ValueEnum};
use errors::frame_errors;
use indicatif::{ProgressBar, ProgressStyle};
use plot::plot;
use reference::reference;
use report::{Row, csv, markdown, pareto};
use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{Camera, Lighting, RenderSettings, SceneFile};
use sweep::{Setting, design};

/// The GPU kernels compared; add a kind here to sweep it too.
const KERNELS: &[KernelKind] = &[KernelKind::Specialised, KernelKind::Generic, KernelKind::Generated];
/// Maximum steps swept (the default's is added if missing).
const STEPS: &[u32] = &[16, 32, 64, 128, 256, 512, 1024];
/// Epsilon as a multiple of the default's.
const EPSILON_SCALES: &[f32] = &[0.25, 0.5, 1.0, 2.0, 4.0];
/// Over-relaxation factors swept (the default's is part of the grid).
const OMEGAS: &[f32] = &[1.0, 1.4, 1.8];
/// The reference's epsilon as a fraction of the default's, and its step budget.
const REFERENCE_EPSILON_FRACTION: f32 = 1.0 / 64.0;
const REFERENCE_STEPS: u32 = 4096;
/// Leads every reference cache file; bump the digit when the layout changes.
const CACHE_MAGIC: &[u8; 8] = b"SDFQREF1";
/// Plot size in pixels.
const PLOT_SIZE: (u32, u32) = (1100, 760);

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Device {
    /// A GPU adapter if there is one, else the CPU.
    Auto,
    /// A GPU adapter, or fail.
    Gpu,
    /// The CPU reference (f32).
    Cpu,
}

#[derive(Parser)]
#[command(about = "Sweep sphere-tracing quality settings against an f64 reference")]
struct Args {
    /// Scene file (JSON).
    scene: PathBuf,
    /// Folder for quality.csv, quality.md, quality.png and the cached reference.
    #[arg(long)]
    out: PathBuf,
    /// Where to render the sweep (the reference is always the f64 CPU tracer).
    #[arg(long, value_enum, default_value_t = Device::Auto)]
    device: Device,
    /// Override the file's width.
    #[arg(long)]
    width: Option<u32>,
    /// Override the file's height.
    #[arg(long)]
    height: Option<u32>,
    /// Timed renders per setting, in round-robin rounds over the sweep; the medians are reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    repeats: u32,
}

/// What the sweep renders with.
enum Tracer {
    Gpu { renderer: Box<Renderer>, kernel: Option<KernelKind> },
    Cpu,
}

impl Tracer {
    fn render(
        &mut self,
        kernel: Option<KernelKind>,
        tape: &Tape,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> sdfmarch::Result<Frame> {
        match self {
            Tracer::Gpu { renderer, kernel: current } => {
                if *current != kernel {
                    renderer.set_kernel(kernel.unwrap_or_default());
                    renderer.upload(tape)?;
                    *current = kernel;
                }
                renderer.render(camera, lighting, settings)
            }
            Tracer::Cpu => sdfmarch::cpu::render::<f32>(tape, camera, lighting, settings),
        }
    }

    /// Pipelines built so far: a render that built one was cold.
    fn builds(&self) -> usize {
        match self {
            Tracer::Gpu { renderer, .. } => renderer.pipeline_builds(),
            Tracer::Cpu => 0,
        }
    }
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> sdfmarch::Error + '_ {
    move |source| sdfmarch::FileError::Io { path: path.display().to_string(), source }.into()
}

/// Renders one setting, again while a render built a pipeline: that render was cold
/// (drivers such as lavapipe compile a pipeline at its first dispatch).
fn warm_render(
    tracer: &mut Tracer,
    tape: &Tape,
    file: &SceneFile,
    settings: &RenderSettings,
    setting: Setting,
) -> sdfmarch::Result<Frame> {
    loop {
        let builds = tracer.builds();
        let frame = tracer.render(setting.kernel, tape, &file.camera, &file.lighting, settings)?;
        if tracer.builds() == builds {
            return Ok(frame);
        }
    }
}

fn run(args: Args) -> Result<(), Box<dyn Error>> {
    let started = Instant::now();
    let scene_text = std::fs::read_to_string(&args.scene).map_err(io_error(&args.scene))?;
    let file = SceneFile::from_json(&scene_text)?;
    let mut base = file.settings;
    if let Some(w) = args.width {
        base.width = w;
    }
    if let Some(h) = args.height {
        base.height = h;
    }
    base.validate()?;
    let tape = Tape::compile(&file.scene)?;
    std::fs::create_dir_all(&args.out).map_err(io_error(&args.out))?;
    let gpu = match args.device {
        Device::Cpu => None,
        Device::Gpu => Some(Renderer::headless()?),
        Device::Auto => match Renderer::headless() {
            Ok(r) => Some(r),
            Err(e @ sdfmarch::Error::Gpu(sdfmarch::GpuError::NoAdapter(_) | sdfmarch::GpuError::RequestDevice(_))) => {
                eprintln!("note: {e}; rendering on the CPU instead");
                None
            }
            Err(e) => return Err(e.into()),
        },
    };
    let (mut tracer, kernels, device) = match gpu {
        Some(mut renderer) => {
            let adapter = renderer.adapter_name().to_string();
            eprintln!("adapter: {adapter}");
            renderer.set_kernel(KERNELS[0]);
            renderer.upload(&tape)?;
            let tracer = Tracer::Gpu { renderer: Box::new(renderer), kernel: Some(KERNELS[0]) };
            (tracer, KERNELS.iter().copied().map(Some).collect::<Vec<_>>(), format!("GPU, {adapter}"))
        }
        None => (Tracer::Cpu, vec![None], "CPU, f32 tracer".to_string()),
    };
    let default = RenderSettings::default();
    let reference_settings = RenderSettings {
        max_steps: REFERENCE_STEPS,
        epsilon: default.epsilon * REFERENCE_EPSILON_FRACTION,
        omega: 1.0,
        ..base
    };
    let reference = reference(&args.out, &scene_text, &file, &tape, &reference_settings)?;
    let sweeps = design(&kernels);
    let plan: Vec<(usize, Setting)> =
        sweeps.iter().enumerate().flat_map(|(k, sweep)| sweep.settings.iter().map(move |&s| (k, s))).collect();
    let bar = ProgressBar::new((plan.len() * args.repeats as usize) as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} [{elapsed_precise} < {eta}] {msg}")?);
    // Round-robin: each round renders every setting once, so that a burst of load from
    // elsewhere on the machine lands on one sample of many settings, not on all of one.
    let mut measured = Vec::with_capacity(plan.len());
    let mut samples = vec![Vec::new(); plan.len()];
    for round in 0..args.repeats {
        for (i, &(_, setting)) in plan.iter().enumerate() {
            bar.set_message(format!(
                "round {}: {}, {} steps, epsilon x{}, omega {}",
                round + 1,
                setting.kernel_name(),
                setting.max_steps,
                setting.epsilon_scale,
                setting.omega
            ));
            let settings = setting.apply(&base);
            let frame = warm_render(&mut tracer, &tape, &file, &settings, setting)?;
            if round == 0 {
                measured.push(frame_errors(&reference, &frame));
            }
            samples[i].push(frame.stats);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let rows: Vec<Row> = plan
        .iter()
        .zip(measured)
        .zip(&samples)
        .map(|((&(sweep, setting), errors), stats)| Row::new(sweep, setting, errors, stats))
        .collect();
    let front = pareto(&rows);
    let first_kernel = kernels[0];
    let (w, h) = (base.width, base.height);
    let scene_name =
        args.scene.file_name().map_or_else(|| args.scene.display().to_string(), |n| n.to_string_lossy().into());
    let time_what = if rows.iter().all(|r| r.gpu_ms.is_some()) { "GPU time" } else { "wall time" };
    let context = format!(
        "Scene `{scene_name}` at {w}x{h} on the {device}; run time is the median of {} renders, taken in \
         round-robin rounds over the sweep. Reference: the f64 CPU tracer with {} steps, epsilon {} and omega 1 \
         (shadow steps as the file's, {}).",
        args.repeats, reference_settings.max_steps, reference_settings.epsilon, base.shadow_steps
    );
    let write = |name: &str, text: String| {
        let path = args.out.join(name);
        std::fs::write(&path, text).map_err(io_error(&path))
    };
    write("quality.csv", csv(&rows, &sweeps, &front, first_kernel))?;
    write("quality.md", markdown(&rows, &front, first_kernel, &context))?;
    plot(
        &args.out.join("quality.png"),
        &rows,
        &sweeps,
        &front,
        first_kernel,
        &format!("Error against run time: {scene_name}, {w}x{h}, {device}"),
        &format!("{time_what} per frame (ms, median of {})", args.repeats),
    )?;
    eprintln!(
        "{} settings, {} on the Pareto front; wrote quality.csv, quality.md and quality.png to {} in {:.0} s",
        rows.len(),
        front.len(),
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
