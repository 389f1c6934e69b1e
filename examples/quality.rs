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

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::v3;
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{Camera, Lighting, RenderSettings, SceneFile};
use sdfmarch::{Frame, RenderStats};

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

/// One point of the sweep. `kernel` is `None` on the CPU.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Setting {
    kernel: Option<KernelKind>,
    max_steps: u32,
    epsilon_scale: f32,
    omega: f32,
}

/// A kernel's name in the outputs: `cpu` for the CPU tracer.
fn kernel_name(kernel: Option<KernelKind>) -> String {
    kernel.map_or_else(|| "cpu".to_string(), |k| k.name().to_string())
}

impl Setting {
    fn kernel_name(&self) -> String {
        kernel_name(self.kernel)
    }

    fn apply(&self, base: &RenderSettings) -> RenderSettings {
        let default = RenderSettings::default();
        RenderSettings {
            max_steps: self.max_steps,
            epsilon: default.epsilon * self.epsilon_scale,
            omega: self.omega,
            ..*base
        }
    }
}

/// A group of settings drawn as one series.
struct Sweep {
    /// Short name, for the CSV.
    id: String,
    /// Legend text.
    label: String,
    settings: Vec<Setting>,
}

/// The sweep design: see the top of this file.
fn design(kernels: &[Option<KernelKind>]) -> Vec<Sweep> {
    let default = RenderSettings::default();
    let mut steps = STEPS.to_vec();
    if !steps.contains(&default.max_steps) {
        steps.push(default.max_steps);
        steps.sort_unstable();
    }
    let first = kernels[0];
    let at = |kernel, epsilon_scale, omega| {
        steps.iter().map(move |&max_steps| Setting { kernel, max_steps, epsilon_scale, omega })
    };
    let mut sweeps = vec![Sweep {
        id: "grid".into(),
        label: format!("steps x epsilon scale, omega {}, {}", default.omega, kernel_name(first)),
        settings: EPSILON_SCALES.iter().flat_map(|&e| at(first, e, default.omega)).collect(),
    }];
    for &omega in OMEGAS.iter().filter(|&&o| o != default.omega) {
        sweeps.push(Sweep {
            id: format!("omega-{omega}"),
            label: format!("steps, omega {omega}"),
            settings: at(first, 1.0, omega).collect(),
        });
    }
    for &kernel in &kernels[1..] {
        sweeps.push(Sweep {
            id: format!("kernel-{}", kernel_name(kernel)),
            label: format!("steps, {} kernel", kernel_name(kernel)),
            settings: at(kernel, 1.0, default.omega).collect(),
        });
    }
    sweeps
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

/// The reference's per-pixel results. A miss has `+inf` depth: that is the hit mask.
struct Reference {
    depth: Vec<f32>,
    normals: Vec<[f32; 3]>,
    rgba: Vec<u8>,
}

impl Reference {
    fn encode(&self, width: u32, height: u32) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(16 + self.depth.len() * 20);
        bytes.extend_from_slice(CACHE_MAGIC);
        bytes.extend_from_slice(&width.to_le_bytes());
        bytes.extend_from_slice(&height.to_le_bytes());
        for ((d, n), c) in self.depth.iter().zip(&self.normals).zip(self.rgba.chunks_exact(4)) {
            for v in [*d, n[0], n[1], n[2]] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
            bytes.extend_from_slice(c);
        }
        bytes
    }

    /// `None` when the bytes are not a cache of this size.
    fn decode(bytes: &[u8], width: u32, height: u32) -> Option<Reference> {
        let pixels = width as usize * height as usize;
        let body = bytes.strip_prefix(CACHE_MAGIC)?;
        let (size, body) = body.split_at_checked(8)?;
        if size != [width.to_le_bytes(), height.to_le_bytes()].concat() || body.len() != pixels * 20 {
            return None;
        }
        let f = |b: &[u8]| f32::from_le_bytes(b.try_into().expect("four bytes"));
        let records = body.chunks_exact(20);
        Some(Reference {
            depth: records.clone().map(|r| f(&r[0..4])).collect(),
            normals: records.clone().map(|r| [f(&r[4..8]), f(&r[8..12]), f(&r[12..16])]).collect(),
            rgba: records.flat_map(|r| r[16..20].iter().copied()).collect(),
        })
    }
}

/// 64-bit FNV-1a: a stable content hash for the cache's file name.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> sdfmarch::Error + '_ {
    move |source| sdfmarch::Error::Io { path: path.display().to_string(), source }
}

/// Loads the reference from the cache, or renders it with the f64 tracer and caches it.
fn reference(
    out: &Path,
    scene_text: &str,
    file: &SceneFile,
    tape: &Tape,
    settings: &RenderSettings,
) -> sdfmarch::Result<Reference> {
    let (w, h) = (settings.width, settings.height);
    let name = format!(
        "reference-{:016x}-{w}x{h}-steps{}-eps{}-omega{}.bin",
        fnv1a(scene_text.as_bytes()),
        settings.max_steps,
        settings.epsilon,
        settings.omega
    );
    let path = out.join(name);
    if let Ok(bytes) = std::fs::read(&path) {
        match Reference::decode(&bytes, w, h) {
            Some(r) => return Ok(r),
            None => eprintln!("note: {} is not a valid reference cache; rendering it again", path.display()),
        }
    }
    eprintln!("rendering the f64 reference ({w}x{h}, {} steps, epsilon {}) ...", settings.max_steps, settings.epsilon);
    let frame = sdfmarch::cpu::render::<f64>(tape, &file.camera, &file.lighting, settings)?;
    let reference = Reference {
        normals: frame.normals.expect("the CPU tracer returns normals"),
        depth: frame.depth,
        rgba: frame.color.into_raw(),
    };
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, reference.encode(w, h)).map_err(io_error(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io_error(&path))?;
    Ok(reference)
}

/// The normals at a frame's hit points, with the tracer's four-tap gradient and step, in
/// f64: for frames that do not carry normals (the GPU's).
fn hit_normals(tape: &Tape, camera: &Camera, settings: &RenderSettings, depth: &[f32]) -> Vec<[f32; 3]> {
    let (cone, flat) = camera.pixel_footprint(settings.height);
    let eps = settings.epsilon as f64;
    let taps = [[1.0, -1.0, -1.0], [-1.0, -1.0, 1.0], [-1.0, 1.0, -1.0], [1.0, 1.0, 1.0]];
    let mut stack = Vec::with_capacity(tape.max_depth as usize);
    let w = settings.width;
    depth
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            if !t.is_finite() {
                return [0.0; 3];
            }
            let (o, dir) = camera.ray(k as u32 % w, k as u32 / w, w, settings.height);
            let p = o + dir * t as f64;
            let h = (eps * (cone * t as f64 + flat))
                .max(1e-6 * p.length())
                .max(sdfmarch::march::TAP_FLOOR * tape.length_scale(settings.max_distance));
            let mut g = glam::DVec3::ZERO;
            for tap in taps {
                let tap = glam::DVec3::from_array(tap);
                let q = p + tap * h;
                g += tap * sdfmarch::cpu::eval::<f64, f64>(tape, v3(q.x, q.y, q.z), &mut stack);
            }
            let n = g.try_normalize().unwrap_or(-dir);
            [n.x as f32, n.y as f32, n.z as f32]
        })
        .collect()
}

/// Errors of one frame against the reference.
#[derive(Clone, Copy, Debug)]
struct Errors {
    depth_rel_median: f64,
    depth_rel_p99: f64,
    depth_rel_max: f64,
    hit_mismatch: f64,
    normal_mean_deg: f64,
    normal_p99_deg: f64,
    color_rmse: f64,
    psnr_db: f64,
}

/// The nearest-rank quantile `q` of sorted values; NaN when there are none.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1],
    }
}

fn measure(reference: &Reference, depth: &[f32], normals: &[[f32; 3]], rgba: &[u8]) -> Errors {
    let mut rel = Vec::new();
    let mut angles = Vec::new();
    let mut mismatches = 0usize;
    for (k, (&r, &d)) in reference.depth.iter().zip(depth).enumerate() {
        match (r.is_finite(), d.is_finite()) {
            (true, true) => {
                rel.push(((d as f64 - r as f64) / r as f64).abs());
                let (a, b) = (glam::Vec3::from_array(reference.normals[k]), glam::Vec3::from_array(normals[k]));
                let cos = (a.dot(b) as f64 / (a.length() as f64 * b.length() as f64)).clamp(-1.0, 1.0);
                angles.push(cos.acos().to_degrees());
            }
            (false, false) => {}
            _ => mismatches += 1,
        }
    }
    rel.sort_by(f64::total_cmp);
    angles.sort_by(f64::total_cmp);
    let squared: f64 = reference
        .rgba
        .chunks_exact(4)
        .zip(rgba.chunks_exact(4))
        .map(|(a, b)| (0..3).map(|c| (a[c] as f64 - b[c] as f64).powi(2)).sum::<f64>())
        .sum();
    let mse = squared / (3 * depth.len()) as f64;
    Errors {
        depth_rel_median: quantile(&rel, 0.5),
        depth_rel_p99: quantile(&rel, 0.99),
        depth_rel_max: rel.last().copied().unwrap_or(f64::NAN),
        hit_mismatch: mismatches as f64 / depth.len() as f64,
        normal_mean_deg: if angles.is_empty() { f64::NAN } else { angles.iter().sum::<f64>() / angles.len() as f64 },
        normal_p99_deg: quantile(&angles, 0.99),
        color_rmse: mse.sqrt(),
        psnr_db: 10.0 * (255.0 * 255.0 / mse).log10(),
    }
}

/// One measured setting.
struct Row {
    sweep: usize,
    setting: Setting,
    gpu_ms: Option<f64>,
    /// The fastest and slowest sample of the run time (GPU where reported, else wall).
    time_range_ms: (f64, f64),
    wall_ms: f64,
    steps_per_pixel: f64,
    node_evals_per_pixel: f64,
    errors: Errors,
}

impl Row {
    /// Medians of the timings; the counters are the same in every sample.
    fn new(sweep: usize, setting: Setting, errors: Errors, samples: &[RenderStats]) -> Row {
        let gpu: Vec<f64> = samples.iter().filter_map(|s| s.gpu_ms).collect();
        let times: Vec<f64> = samples.iter().map(|s| s.gpu_ms.unwrap_or(s.wall_ms)).collect();
        Row {
            sweep,
            setting,
            time_range_ms: (
                times.iter().copied().fold(f64::INFINITY, f64::min),
                times.iter().copied().fold(0.0, f64::max),
            ),
            gpu_ms: (gpu.len() == samples.len()).then(|| median(gpu)),
            wall_ms: median(samples.iter().map(|s| s.wall_ms).collect()),
            steps_per_pixel: samples[0].steps_per_pixel,
            node_evals_per_pixel: samples[0].node_evals_per_pixel.unwrap_or(f64::NAN),
            errors,
        }
    }

    /// The run time the front minimises: GPU time where the adapter reports it, else wall time.
    fn time_ms(&self) -> f64 {
        self.gpu_ms.unwrap_or(self.wall_ms)
    }

    fn is_default(&self, first_kernel: Option<KernelKind>) -> bool {
        let d = RenderSettings::default();
        self.setting == Setting { kernel: first_kernel, max_steps: d.max_steps, epsilon_scale: 1.0, omega: d.omega }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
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

/// A frame's errors against the reference; frames without normals (the GPU's) get them
/// from their hit points.
fn frame_errors(
    tape: &Tape,
    camera: &Camera,
    settings: &RenderSettings,
    reference: &Reference,
    frame: &Frame,
) -> Errors {
    let normals = match &frame.normals {
        Some(n) => n.clone(),
        None => hit_normals(tape, camera, settings, &frame.depth),
    };
    measure(reference, &frame.depth, &normals, frame.color.as_raw())
}

/// Whether `a` is at least as fast and as accurate (colour RMSE) as `b`, and better in one.
fn dominates(a: &Row, b: &Row) -> bool {
    let (ta, tb, ea, eb) = (a.time_ms(), b.time_ms(), a.errors.color_rmse, b.errors.color_rmse);
    ta <= tb && ea <= eb && (ta < tb || ea < eb)
}

/// Indices of the rows that no other row dominates, fastest first.
fn pareto(rows: &[Row]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..rows.len()).filter(|&i| !rows.iter().any(|r| dominates(r, &rows[i]))).collect();
    front.sort_by(|&a, &b| rows[a].time_ms().total_cmp(&rows[b].time_ms()));
    front
}

fn csv(rows: &[Row], sweeps: &[Sweep], front: &[usize], first_kernel: Option<KernelKind>) -> String {
    let mut s = String::from(
        "sweep,kernel,max_steps,epsilon_scale,epsilon,omega,gpu_ms,wall_ms,time_min_ms,time_max_ms,\
         depth_rel_median,depth_rel_p99,depth_rel_max,hit_mismatch,normal_mean_deg,normal_p99_deg,color_rmse,\
         psnr_db,steps_per_pixel,node_evals_per_pixel,is_default,pareto\n",
    );
    for (i, r) in rows.iter().enumerate() {
        let (st, e) = (&r.setting, &r.errors);
        let gpu = r.gpu_ms.map(|g| format!("{g:.3}")).unwrap_or_default();
        writeln!(
            s,
            "{},{},{},{},{},{},{gpu},{:.3},{:.3},{:.3},{:.6e},{:.6e},{:.6e},{:.6e},{:.4},{:.4},{:.4},{:.3},{:.3},\
             {:.2},{},{}",
            sweeps[r.sweep].id,
            st.kernel_name(),
            st.max_steps,
            st.epsilon_scale,
            RenderSettings::default().epsilon * st.epsilon_scale,
            st.omega,
            r.wall_ms,
            r.time_range_ms.0,
            r.time_range_ms.1,
            e.depth_rel_median,
            e.depth_rel_p99,
            e.depth_rel_max,
            e.hit_mismatch,
            e.normal_mean_deg,
            e.normal_p99_deg,
            e.color_rmse,
            e.psnr_db,
            r.steps_per_pixel,
            r.node_evals_per_pixel,
            r.is_default(first_kernel),
            front.contains(&i),
        )
        .expect("writing to a String");
    }
    s
}

fn table_row(r: &Row) -> String {
    let (st, e) = (&r.setting, &r.errors);
    format!(
        "| {} | {} | {} | {} | {} | {:.1} | {:.3} | {:.1} | {:.2e} | {:.3}% | {:.2} | {:.1} |",
        st.kernel_name(),
        st.max_steps,
        st.epsilon_scale,
        st.omega,
        r.gpu_ms.map(|g| format!("{g:.1}")).unwrap_or_else(|| "-".into()),
        r.wall_ms,
        e.color_rmse,
        e.psnr_db,
        e.depth_rel_p99,
        e.hit_mismatch * 100.0,
        e.normal_mean_deg,
        r.steps_per_pixel,
    )
}

fn markdown(rows: &[Row], front: &[usize], first_kernel: Option<KernelKind>, context: &str) -> String {
    let mut s = format!(
        "# Quality sweep: Pareto-optimal settings\n\n{context}\n\nA setting is on the front when no other \
         setting is at least as fast (GPU ms where reported, else wall ms) and as accurate (colour RMSE against \
         the reference, in 8-bit sRGB levels; PSNR is the same measure in dB), and better in one. Fastest first.\n\n\
         | kernel | max steps | epsilon scale | omega | GPU ms | wall ms | colour RMSE | PSNR (dB) | \
         depth rel. p99 | hit mismatch | normal mean (deg) | steps/pixel |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    for &i in front {
        s += &table_row(&rows[i]);
        s += "\n";
    }
    if let Some(d) = rows.iter().position(|r| r.is_default(first_kernel)) {
        s += "\nThe crate's default (`RenderSettings::default()`):\n\n";
        s += &table_row(&rows[d]);
        s += "\n\n";
        match rows.iter().filter(|r| dominates(r, &rows[d])).count() {
            0 => s += "It is on the front.\n",
            n => writeln!(
                s,
                "It is not on the front: {n} settings are at least as fast and as accurate, and better in one."
            )
            .expect("writing to a String"),
        }
    }
    s
}

/// Round log-axis ticks inside `range`: 1, 2, 5 times powers of ten, or every digit
/// where that gives fewer than four.
fn log_ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let decades = range.start.log10().floor() as i32..=range.end.log10().ceil() as i32;
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        decades
            .clone()
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| range.contains(v))
            .collect()
    };
    let coarse = ticks(&[1.0, 2.0, 5.0]);
    if coarse.len() >= 4 { coarse } else { ticks(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]) }
}

/// A tick value without trailing zeros (the ticks have at most six decimals).
fn tick_label(v: &f64) -> String {
    ((v * 1e6).round() / 1e6).to_string()
}

const PALETTE: &[RGBColor] = &[
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

fn plot(
    path: &Path,
    rows: &[Row],
    sweeps: &[Sweep],
    front: &[usize],
    first_kernel: Option<KernelKind>,
    title: &str,
    x_desc: &str,
) -> Result<(), Box<dyn Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the embedded DejaVu Sans font did not load")?;
    let (w, h) = PLOT_SIZE;
    let floor = 1e-3;
    let point = |r: &Row| (r.time_ms(), r.errors.color_rmse.max(floor));
    let span = |v: Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(0.0, f64::max);
        (lo / 1.3)..(hi * 1.3)
    };
    let xs = span(rows.iter().map(|r| point(r).0).collect());
    let ys = span(rows.iter().map(|r| point(r).1).collect());
    let mut buffer = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(80)
            .build_cartesian_2d(
                xs.clone().log_scale().with_key_points(log_ticks(&xs)),
                ys.clone().log_scale().with_key_points(log_ticks(&ys)),
            )?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("colour RMSE against the f64 reference (8-bit levels)")
            .label_style(("sans-serif", 15))
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (k, sweep) in sweeps.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let points: Vec<_> = rows.iter().filter(|r| r.sweep == k).map(point).collect();
            chart
                .draw_series(points.into_iter().map(|p| Circle::new(p, 5, color.mix(0.8).filled())))?
                .label(&sweep.label)
                .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
        }
        let line: Vec<_> = front.iter().map(|&i| point(&rows[i])).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), RED.stroke_width(2)))?
            .label("Pareto front (labels: steps, x epsilon, omega)")
            .legend(|(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], RED.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 7, RED.stroke_width(2))))?;
        // Label the front's points, leaving out any label that would overlap a marker, the
        // default's label or another label. Boxes are pixel rectangles (x0, y0, x1, y1);
        // a label's width is estimated from its length.
        let default = rows.iter().find(|r| r.is_default(first_kernel));
        let default_text = |d: &Row| {
            let s = &d.setting;
            format!("default: {} steps, epsilon {}, omega {}", s.max_steps, RenderSettings::default().epsilon, s.omega)
        };
        let around = |(x, y): (i32, i32), r: i32| (x - r, y - r, x + r, y + r);
        let mut taken: Vec<(i32, i32, i32, i32)> =
            front.iter().map(|&i| around(chart.backend_coord(&point(&rows[i])), 7)).collect();
        if let Some(d) = default {
            let (x, y) = chart.backend_coord(&point(d));
            taken.push(around((x, y), 10));
            taken.push((x + 14, y - 34, x + 14 + 9 * default_text(d).len() as i32, y - 16));
        }
        for &i in front {
            let s = &rows[i].setting;
            let text = format!("{}, x{}, {}", s.max_steps, s.epsilon_scale, s.omega);
            let (x, y) = chart.backend_coord(&point(&rows[i]));
            let bounds = (x + 9, y + 3, x + 9 + 7 * text.len() as i32, y + 17);
            let overlaps =
                |b: &(i32, i32, i32, i32)| b.0 < bounds.2 && bounds.0 < b.2 && b.1 < bounds.3 && bounds.1 < b.3;
            if taken.iter().any(overlaps) {
                continue;
            }
            taken.push(bounds);
            let label = EmptyElement::at(point(&rows[i])) + Text::new(text, (9, 3), ("sans-serif", 13));
            chart.draw_series(std::iter::once(label))?;
        }
        if let Some(d) = default {
            let text = default_text(d);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(point(d))
                        + Cross::new((0, 0), 9, BLACK.stroke_width(3))
                        + Text::new(text, (14, -34), ("sans-serif", 16).into_font()),
                ))?
                .label("crate default")
                .legend(|(x, y)| Cross::new((x, y), 6, BLACK.stroke_width(3)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    let image = image::RgbImage::from_raw(w, h, buffer).ok_or("the plot buffer has the wrong size")?;
    image
        .save(path)
        .map_err(|e| sdfmarch::Error::Image { path: path.display().to_string(), message: e.to_string() })?;
    Ok(())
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
            Err(e @ (sdfmarch::Error::NoAdapter(_) | sdfmarch::Error::RequestDevice(_))) => {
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
                measured.push(frame_errors(&tape, &file.camera, &settings, &reference, &frame));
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
