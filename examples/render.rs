//! Renders a scene file to PNG, optionally with depth (OpenEXR) and statistics (JSON).
//!
//! ```text
//! cargo run --release --example render -- examples/scenes/showcase.json -o showcase.png \
//!     [--depth depth.exr] [--width W --height H] [--device auto|gpu|cpu] [--stats-json stats.json]
//!     [--kernel specialised|generic|generated] [--no-cull] [--without STAGE,...] [--repeat N]
//!     [--heatmap steps|evals|shadow-steps|shading-evals FILE.png] [--region X,Y,W,H]
//! ```

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, ValueEnum};
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{Region, SceneFile, Stage};
use sdfmarch::{AutoRenderer, Counter, FileError, SceneError};

/// The culling stages by name, for `--without`.
fn stage_parser() -> impl clap::builder::TypedValueParser<Value = Stage> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Stage::ALL.map(Stage::name))
        .try_map(|name| Stage::from_name(&name).ok_or_else(|| format!("{name} is no stage")))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Device {
    /// A hardware GPU adapter if there is one, else the native CPU path (faster than a
    /// software adapter such as lavapipe on the same cores); says which and why.
    Auto,
    /// Any GPU adapter, software ones included, or fail.
    Gpu,
    /// The CPU reference (f32).
    Cpu,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Kernel {
    /// Only the primitives and blends the scene uses.
    Specialised,
    /// Every primitive and blend.
    Generic,
    /// Straight-line code generated from the tape (falls back to specialised past
    /// `gpu::GENERATED_MAX_INSTRUCTIONS`).
    Generated,
}

#[derive(Parser)]
#[command(about = "Render an sdfmarch scene file to PNG")]
pub struct Args {
    /// Scene file (JSON).
    scene: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
    /// Also write depth as single-channel float OpenEXR (channel Z, +inf for misses).
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Override the file's width.
    #[arg(long)]
    width: Option<u32>,
    /// Override the file's height.
    #[arg(long)]
    height: Option<u32>,
    /// Where to render.
    #[arg(long, value_enum, default_value_t = Device::Auto)]
    device: Device,
    /// Turn off culling and pruning (for comparison; the picture agrees to the hit
    /// tolerance).
    #[arg(long)]
    no_cull: bool,
    /// Turn off these culling stages alone (comma-separated), to measure what each buys.
    #[arg(long, value_parser = stage_parser(), value_delimiter = ',')]
    without: Vec<Stage>,
    /// Compute depth only: no normals, materials, shadows or shading (the PNG shows the
    /// background).
    #[arg(long)]
    depth_only: bool,
    /// Take each hit's contact, where the pixel cone first touches a surface, as its depth,
    /// without settling it on the surface: fewer steps, depth within about a hit tolerance.
    #[arg(long)]
    no_refine: bool,
    /// Which GPU kernel: only what the scene uses, everything, or code generated from the
    /// tape.
    #[arg(long, value_enum, default_value_t = Kernel::Specialised)]
    kernel: Kernel,
    /// Also write a per-pixel counter (steps or tape instructions of the primary ray, the
    /// shadow rays' steps, or the shading's instructions) as a false-colour PNG:
    /// `--heatmap steps FILE.png`.
    #[arg(long, num_args = 2, value_names = ["steps|evals|shadow-steps|shading-evals", "FILE"])]
    heatmap: Option<Vec<String>>,
    /// The count at the top of the heatmap's ramp (counts above it draw as it does);
    /// without it, the frame's largest count. A window's heatmap (`--region`) needs it,
    /// so that windows drawn apart paste into one image.
    #[arg(long, value_name = "COUNT", requires = "heatmap")]
    heatmap_max: Option<u32>,
    /// Render only the window of W x H pixels from column X and row Y of the image, into
    /// files of the window's size, whose pixels are the whole image's there, bit for bit:
    /// windows rendered by separate processes or machines paste into the whole image.
    #[arg(long, value_name = "X,Y,W,H")]
    region: Option<Region>,
    /// Render this many times and report the last: later renders are warm (drivers such
    /// as lavapipe compile the kernel at its first dispatch).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    repeat: u32,
    /// Also count, on the CPU path, the primitives that can change the field at each
    /// primary step, averaged (`floor_per_step`: what a perfect pruning would evaluate),
    /// in the printed line and the JSON statistics. It renders the image (or the window
    /// of `--region`) once more to count them.
    #[arg(long)]
    floor: bool,
    /// Write render statistics as JSON, with the scene's compile time beside them
    /// (`compile_ms`: the tape, its cells and all, which `wall_ms` does not include) and the
    /// cells that its budgets stopped splitting (`capped_cells`).
    #[arg(long)]
    stats_json: Option<PathBuf>,
}

/// An output file: checked before the render (its name's extension, not a directory, its
/// directory writable, by a temporary file made there), written to that temporary file
/// after it, and renamed onto its path once every output is written: a failure to render
/// or write leaves no output behind, new or half-written.
struct Output {
    path: PathBuf,
    temp: tempfile::NamedTempFile,
}

impl Output {
    /// The output `flag` names at `path`, in the format of file name `extension`; where
    /// `named` is set, the path must have that extension.
    fn new(flag: &str, path: &Path, extension: &str, named: bool) -> sdfmarch::Result<Output> {
        let has = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case(extension));
        if named && !has {
            return Err(SceneError::InvalidSetting {
                field: flag.into(),
                reason: format!("{} is not a .{extension} file: it is written as {extension}", path.display()),
            }
            .into());
        }
        if path.is_dir() {
            return Err(SceneError::InvalidSetting {
                field: flag.into(),
                reason: format!("{} is a directory", path.display()),
            }
            .into());
        }
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            return Err(SceneError::InvalidSetting {
                field: flag.into(),
                reason: format!("{} is in {}, which is not a directory", path.display(), dir.display()),
            }
            .into());
        }
        let suffix = format!(".{extension}");
        let mut builder = tempfile::Builder::new();
        builder.prefix(".sdfmarch-").suffix(&suffix);
        // As `fs::write` would make it: readable by all, less the umask.
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let temp =
            builder.tempfile_in(dir).map_err(|source| FileError::Io { path: path.display().to_string(), source })?;
        Ok(Output { path: path.to_path_buf(), temp })
    }

    /// Moves the written file onto its path.
    fn commit(self) -> sdfmarch::Result<()> {
        let path = self.path;
        self.temp.persist(&path).map_err(|e| FileError::Io { path: path.display().to_string(), source: e.error })?;
        Ok(())
    }
}

/// The file `path` names: its canonical path where it exists, else its directory's
/// canonical path and its name, else `path` itself.
fn identity(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (dir.canonicalize(), path.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => path.to_path_buf(),
    }
}

/// Checks every output, then renders and writes them.
pub fn run(args: Args) -> sdfmarch::Result<()> {
    let heatmap = match args.heatmap.as_deref() {
        Some([which, path]) => match which.as_str() {
            "steps" => Some((Counter::Steps, path.clone())),
            "evals" => Some((Counter::Evals, path.clone())),
            "shadow-steps" => Some((Counter::ShadowSteps, path.clone())),
            "shading-evals" => Some((Counter::ShadingEvals, path.clone())),
            other => {
                return Err(SceneError::InvalidSetting {
                    field: "--heatmap".into(),
                    reason: format!("takes steps, evals, shadow-steps or shading-evals, not {other}"),
                }
                .into());
            }
        },
        _ => None,
    };
    if heatmap.is_some() && args.region.is_some() && args.heatmap_max.is_none() {
        return Err(SceneError::InvalidSetting {
            field: "--heatmap".into(),
            reason: "of a window (--region) needs --heatmap-max: else each window draws to its own largest count, \
                     and windows do not paste into one image"
                .into(),
        }
        .into());
    }
    let png = Output::new("--output", &args.output, "png", true)?;
    let depth = args.depth.as_deref().map(|p| Output::new("--depth", p, "exr", true)).transpose()?;
    let heat = heatmap.as_ref().map(|(_, p)| Output::new("--heatmap", Path::new(p), "png", true)).transpose()?;
    let stats = args.stats_json.as_deref().map(|p| Output::new("--stats-json", p, "json", false)).transpose()?;
    // The files themselves, not their spellings: `./b.png` and `b.png` are one file, and
    // so are a link and its target.
    let mut paths: Vec<(PathBuf, &Path)> = [Some(&png), depth.as_ref(), heat.as_ref(), stats.as_ref()]
        .into_iter()
        .flatten()
        .map(|o| (identity(&o.path), o.path.as_path()))
        .collect();
    paths.sort();
    if let Some(twice) = paths.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, b) = (twice[0].1.display(), twice[1].1.display());
        let reason = if a.to_string() == b.to_string() {
            format!("{a} is named twice")
        } else {
            format!("{a} and {b} are one file")
        };
        return Err(SceneError::InvalidSetting { field: "outputs".into(), reason }.into());
    }
    let scene = identity(&args.scene);
    if let Some((_, out)) = paths.iter().find(|(id, _)| *id == scene) {
        return Err(SceneError::InvalidSetting {
            field: "outputs".into(),
            reason: format!(
                "{} is the scene file {}: writing it would overwrite the scene",
                out.display(),
                args.scene.display()
            ),
        }
        .into());
    }
    let mut file = SceneFile::load(&args.scene)?;
    if let Some(w) = args.width {
        file.settings.width = w;
    }
    if let Some(h) = args.height {
        file.settings.height = h;
    }
    file.settings.cull &= !args.no_cull;
    for &stage in &args.without {
        file.settings.stages = file.settings.stages.without(stage);
    }
    file.settings.shading &= !args.depth_only;
    file.settings.refine &= !args.no_refine;
    file.settings.validate()?;
    let region = args.region.unwrap_or(Region::whole(&file.settings));
    region.check(&file.settings)?;
    let start = Instant::now();
    let tape = Tape::compile(&file.scene)?;
    let compile_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut renderer = match args.device {
        Device::Cpu => AutoRenderer::cpu(),
        Device::Gpu => AutoRenderer::from(Renderer::headless()?),
        Device::Auto => {
            let auto = AutoRenderer::new()?;
            eprintln!("device: {}", auto.choice());
            auto
        }
    };
    if let Some(gpu) = renderer.gpu() {
        gpu.set_kernel(match args.kernel {
            Kernel::Specialised => KernelKind::Specialised,
            Kernel::Generic => KernelKind::Generic,
            Kernel::Generated => KernelKind::Generated,
        });
    }
    renderer.upload(&tape)?;
    let mut frame = renderer.render_region(&file.camera, &file.lighting, &file.settings, region)?;
    for _ in 1..args.repeat {
        frame = renderer.render_region(&file.camera, &file.lighting, &file.settings, region)?;
    }
    frame.save_png(png.temp.path())?;
    if let Some(out) = &depth {
        frame.save_depth_exr(out.temp.path())?;
    }
    if let (Some((counter, _)), Some(out)) = (&heatmap, &heat) {
        match args.heatmap_max {
            Some(top) => frame.save_heatmap_up_to(*counter, top, out.temp.path())?,
            None => frame.save_heatmap(*counter, out.temp.path())?,
        }
    }
    let s = &frame.stats;
    let floor = match args.floor {
        true => Some(sdfmarch::cpu::floor_per_step_in(&tape, &file.camera, &file.lighting, &file.settings, region)?),
        false => None,
    };
    eprintln!(
        "{s}; {compile_ms:.1} ms compile{}",
        floor.map(|f| format!("; a floor of {f:.2} primitives a step")).unwrap_or_default()
    );
    if tape.capped_cells() > 0 {
        eprintln!(
            "warning: {} cells of the scene's regions stopped splitting at the compile's budgets, so steps there \
             run longer code than the scene needs (the picture is the same)",
            tape.capped_cells()
        );
    }
    if s.out_of_steps > 0 {
        eprintln!(
            "warning: {} pixels ran out of steps, and their hits are extrapolated from their last steps: \
             raise settings.max_steps ({}) to march them",
            s.out_of_steps, file.settings.max_steps
        );
    }
    if let Some(out) = &stats {
        let mut json = serde_json::to_value(s).expect("stats always serialise");
        json["compile_ms"] = compile_ms.into();
        json["capped_cells"] = tape.capped_cells().into();
        if let Some(f) = floor {
            json["floor_per_step"] = f.into();
        }
        let text = serde_json::to_string_pretty(&json).expect("a JSON value always serialises");
        std::fs::write(out.temp.path(), text + "\n")
            .map_err(|source| FileError::Io { path: out.path.display().to_string(), source })?;
    }
    for out in [Some(png), depth, heat, stats].into_iter().flatten() {
        out.commit()?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    // SAFETY: no other thread has started yet.
    let runtime = unsafe { quiet_driver(&args) };
    let code = match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    };
    if let Some(dir) = runtime {
        let _ = std::fs::remove_dir_all(dir);
    }
    code
}

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" twice
/// where that variable is unset, as on a headless machine, which reads as this command's
/// own error. Where a GPU may be used and it is unset, it is set to a private directory
/// made for the run (returned, to be removed at the end), which the drivers accept.
///
/// # Safety
///
/// It changes the environment: no other thread may be running.
unsafe fn quiet_driver(args: &Args) -> Option<PathBuf> {
    if matches!(args.device, Device::Cpu) || std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return None;
    }
    let dir = std::env::temp_dir().join(format!("sdfmarch-runtime-{}", std::process::id()));
    let mut builder = std::fs::DirBuilder::new();
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
    builder.create(&dir).ok()?;
    // SAFETY: the caller has no other thread, so none reads the environment meanwhile.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    Some(dir)
}
