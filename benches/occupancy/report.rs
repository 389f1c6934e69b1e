//! The occupancy run's table (Markdown and CSV) and its bar chart of the ratios, written
//! to `target/sdfmarch-bench/`.

use std::error::Error;
use std::fmt::Write as _;
use std::path::PathBuf;

use plotters::prelude::*;
use sdfmarch::Frame;

use crate::variants::{Case, Prepared, Variant};

/// One frame's times, in milliseconds.
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    /// From the adapter's timestamp queries, where it has them.
    pub gpu_ms: Option<f64>,
    /// Around encode, submit and wait.
    pub wall_ms: f64,
}

impl Timing {
    /// The time the comparison uses: the GPU's where there is one, else the wall's.
    pub fn ms(self) -> f64 {
        self.gpu_ms.unwrap_or(self.wall_ms)
    }
}

/// One variant on one case and size.
pub struct Row {
    scene: String,
    size: [u32; 2],
    comparison: &'static str,
    variant: String,
    /// The kernel that ran (a generated kernel past its size limit runs specialised).
    kernel: String,
    stack: u32,
    gpu_ms: Option<f64>,
    wall_ms: f64,
    /// The samples' range over their median, of the time the comparison uses.
    spread: f64,
    /// Against the baseline of the same case and size, filled in by [`write`].
    ratio: f64,
    steps: f64,
    evals: f64,
    /// The shadow rays' steps per pixel.
    shadow_steps: f64,
    /// Tape instructions per pixel after the hit: normal, material, occlusion and shadows.
    shading_evals: f64,
    /// Whether the picture agrees with the baseline's (hit mask and depth, within the
    /// GPU-against-CPU bounds).
    agrees: bool,
    baseline: bool,
}

impl Row {
    /// The row of `variant`, from its first frame and its timed samples.
    pub fn new(
        case: &Case,
        size: [u32; 2],
        variant: Variant,
        prepared: &Prepared,
        frame: &Frame,
        samples: &[Timing],
        agrees: bool,
    ) -> Row {
        let gpu: Option<Vec<f64>> = samples.iter().map(|t| t.gpu_ms).collect();
        let times: Vec<f64> = samples.iter().map(|t| t.ms()).collect();
        let range = times.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - times.iter().copied().fold(f64::INFINITY, f64::min);
        Row {
            scene: case.name.to_string(),
            size,
            comparison: variant.comparison(),
            variant: variant.name(),
            kernel: frame.stats.kernel.clone().unwrap_or_default(),
            stack: prepared.stack,
            gpu_ms: gpu.map(median),
            wall_ms: median(samples.iter().map(|t| t.wall_ms).collect()),
            spread: range / median(times),
            ratio: f64::NAN,
            steps: frame.stats.steps_per_pixel,
            evals: frame.stats.node_evals_per_pixel.unwrap_or(f64::NAN),
            shadow_steps: frame.stats.shadow_steps_per_pixel,
            shading_evals: frame.stats.shading_evals_per_pixel,
            agrees,
            baseline: variant == Variant::Baseline,
        }
    }

    fn ms(&self) -> f64 {
        self.gpu_ms.unwrap_or(self.wall_ms)
    }

    fn size(&self) -> String {
        format!("{}x{}", self.size[0], self.size[1])
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// Fills in each row's ratio to its baseline and writes `occupancy.md`, `occupancy.csv`
/// and `occupancy.png`; returns their folder.
pub fn write(adapter: &str, clock: &str, quick: bool, rows: &mut [Row]) -> Result<PathBuf, Box<dyn Error>> {
    let base: Vec<(String, [u32; 2], f64)> =
        rows.iter().filter(|r| r.baseline).map(|r| (r.scene.clone(), r.size, r.ms())).collect();
    for r in rows.iter_mut() {
        let b = base.iter().find(|(scene, size, _)| *scene == r.scene && *size == r.size);
        r.ratio = b.map_or(f64::NAN, |&(_, _, ms)| r.ms() / ms);
    }
    // Benchmarks run in the package's root, also where `scripts/gpu-bench.sh` runs a
    // prebuilt binary.
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| PathBuf::from("target"), PathBuf::from);
    let dir = target.join("sdfmarch-bench");
    std::fs::create_dir_all(&dir)?;
    let run = if quick { "quick run (`SDFMARCH_BENCH_QUICK=1`)" } else { "full run" };
    let ms = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    let mut md = format!(
        "# Occupancy: {adapter}\n\n`cargo bench --bench occupancy`, {run}. Times are medians, by {clock}; the ratio is \
         the variant's time over the baseline's (compute 8x8 specialised) on the same scene and size, in this run. \
         The spread is the samples' range over their median. Steps and node evaluations are per pixel: the primary \
         rays', then the shading's (shadow-ray steps, and the instructions of the normal, the material, the \
         ambient occlusion and the shadows).\n\n\
         | scene | size | comparison | variant | kernel ran | stack | GPU ms | wall ms | spread | ratio | steps/px | \
         evals/px | shadow steps/px | shading evals/px | same picture |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    let mut csv = String::from(
        "adapter,scene,width,height,comparison,variant,kernel,stack,gpu_ms,wall_ms,spread,ratio,steps_per_pixel,evals_per_pixel,shadow_steps_per_pixel,shading_evals_per_pixel,same_picture\n",
    );
    for r in rows.iter() {
        let ratio = if r.baseline { "1".to_string() } else { format!("**{:.2}**", r.ratio) };
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.0}% | {ratio} | {:.2} | {:.1} | {:.2} | {:.1} | {} |",
            r.scene,
            r.size(),
            r.comparison,
            r.variant,
            r.kernel,
            r.stack,
            ms(r.gpu_ms),
            r.wall_ms,
            r.spread * 100.0,
            r.steps,
            r.evals,
            r.shadow_steps,
            r.shading_evals,
            if r.agrees { "yes" } else { "**no**" },
        )?;
        writeln!(
            csv,
            "\"{adapter}\",\"{}\",{},{},{},\"{}\",{},{},{},{:.4},{:.4},{:.4},{:.3},{:.2},{:.3},{:.2},{}",
            r.scene,
            r.size[0],
            r.size[1],
            r.comparison,
            r.variant,
            r.kernel,
            r.stack,
            r.gpu_ms.map_or(String::new(), |v| format!("{v:.4}")),
            r.wall_ms,
            r.spread,
            r.ratio,
            r.steps,
            r.evals,
            r.shadow_steps,
            r.shading_evals,
            r.agrees,
        )?;
    }
    std::fs::write(dir.join("occupancy.md"), md)?;
    std::fs::write(dir.join("occupancy.csv"), csv)?;
    chart(&dir.join("occupancy.png"), adapter, rows)?;
    Ok(dir)
}

/// A horizontal bar per row: its ratio to the baseline, with a line at 1.
fn chart(path: &std::path::Path, adapter: &str, rows: &[Row]) -> Result<(), Box<dyn Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the embedded DejaVu Sans font did not load")?;
    let bar = 18u32;
    let (w, h) = (1100u32, 110 + bar * rows.len() as u32);
    let most = rows.iter().map(|r| r.ratio).filter(|r| r.is_finite()).fold(1.0, f64::max);
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let n = rows.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("time over the baseline's, {adapter}"), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .build_cartesian_2d(0.0..most * 1.6, n..0.0)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .disable_y_axis()
            .x_desc("ratio (lower is faster)")
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, r) in rows.iter().enumerate() {
            let y = i as f64;
            let color = if r.baseline { RGBColor(120, 120, 120) } else { RGBColor(31, 119, 180) };
            let value = if r.ratio.is_finite() { r.ratio } else { 0.0 };
            chart.draw_series(std::iter::once(Rectangle::new([(0.0, y + 0.1), (value, y + 0.9)], color.filled())))?;
            let text = format!("{} {}: {} ({value:.2})", r.scene, r.size(), r.variant);
            chart.draw_series(std::iter::once(Text::new(text, (value + most * 0.01, y + 0.1), ("sans-serif", 13))))?;
        }
        chart.draw_series(LineSeries::new([(1.0, 0.0), (1.0, n)], BLACK.stroke_width(1)))?;
        root.present()?;
    }
    let image = image::RgbImage::from_raw(w, h, buffer).ok_or("the chart buffer has the wrong size")?;
    image.save(path)?;
    Ok(())
}
