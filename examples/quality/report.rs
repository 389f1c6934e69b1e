//! The sweep's results: one row per setting, the Pareto front, and the CSV and Markdown
//! reports.

use std::fmt::Write as _;

use sdfmarch::RenderStats;
use sdfmarch::gpu::KernelKind;
use sdfmarch::scene::RenderSettings;

use crate::errors::Errors;
use crate::sweep::{Setting, Sweep};

/// One measured setting.
pub struct Row {
    pub sweep: usize,
    pub setting: Setting,
    pub gpu_ms: Option<f64>,
    /// The fastest and slowest sample of the run time (GPU where reported, else wall).
    pub time_range_ms: (f64, f64),
    pub wall_ms: f64,
    pub steps_per_pixel: f64,
    pub node_evals_per_pixel: f64,
    pub errors: Errors,
}

impl Row {
    /// Medians of the timings; the counters are the same in every sample.
    pub fn new(sweep: usize, setting: Setting, errors: Errors, samples: &[RenderStats]) -> Row {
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
    pub fn time_ms(&self) -> f64 {
        self.gpu_ms.unwrap_or(self.wall_ms)
    }

    pub fn is_default(&self, first_kernel: Option<KernelKind>) -> bool {
        let d = RenderSettings::default();
        self.setting == Setting { kernel: first_kernel, max_steps: d.max_steps, epsilon_scale: 1.0, omega: d.omega }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// Whether `a` is at least as fast and as accurate (colour RMSE) as `b`, and better in one.
pub fn dominates(a: &Row, b: &Row) -> bool {
    let (ta, tb, ea, eb) = (a.time_ms(), b.time_ms(), a.errors.color_rmse, b.errors.color_rmse);
    ta <= tb && ea <= eb && (ta < tb || ea < eb)
}

/// Indices of the rows that no other row dominates, fastest first.
pub fn pareto(rows: &[Row]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..rows.len()).filter(|&i| !rows.iter().any(|r| dominates(r, &rows[i]))).collect();
    front.sort_by(|&a, &b| rows[a].time_ms().total_cmp(&rows[b].time_ms()));
    front
}

pub fn csv(rows: &[Row], sweeps: &[Sweep], front: &[usize], first_kernel: Option<KernelKind>) -> String {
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

pub fn markdown(rows: &[Row], front: &[usize], first_kernel: Option<KernelKind>, context: &str) -> String {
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
