//! Kernel configurations that change GPU occupancy, compared on one adapter in one run:
//! the compute dispatch against the fragment pass, workgroup shapes, kernel kinds, stack
//! and register pressure, and culling on and off, each on the same scene, view and size
//! as the baseline (`variants.rs`).
//!
//! `cargo bench --bench occupancy` runs the full suite: six scenes at 512² and
//! 1920x1080. `SDFMARCH_BENCH_QUICK=1` runs three small scenes at 128x64, in under
//! three minutes on lavapipe. Besides criterion's own output it writes
//! `target/sdfmarch-bench/occupancy.md`, `occupancy.csv` and `occupancy.png`
//! (`report.rs`). Each frame is timed by the adapter's timestamp queries where it has
//! them, else by the wall clock around submit and wait; the files say which.

#[path = "../../tests/suite/common/agree.rs"]
#[allow(dead_code)]
mod agree;
#[path = "../../tests/suite/common/peers.rs"]
#[allow(dead_code)]
mod peers;
mod report;
mod variants;

use std::time::{Duration, Instant};

use criterion::Criterion;
use report::{Row, Timing};
use sdfmarch::gpu::{RenderTargets, Renderer};
use sdfmarch::scene::RenderSettings;
use variants::{Case, Variant, apply};

/// The cases and sizes of the run.
fn cases(quick: bool) -> Vec<(Case, Vec<[u32; 2]>)> {
    if quick {
        // Two of llvmpipe's 64x64 raster tiles, so that its fragment pass fills two cores.
        let small = vec![[128, 64]];
        return vec![
            (Case::one_sphere(), small.clone()),
            (Case::right_chain(12), small.clone()),
            (Case::shipped("primitives"), small),
        ];
    }
    let sizes = vec![[512, 512], [1920, 1080]];
    let tree = Case::new("d as one tree", peers::peers_file("d", peers::Written::Tree, 512));
    [
        Case::one_sphere(),
        Case::right_chain(16),
        Case::shipped("primitives"),
        Case::shipped("showcase"),
        Case::shipped("spheres-1024"),
        tree,
    ]
    .into_iter()
    .map(|case| (case, sizes.clone()))
    .collect()
}

/// Encodes, submits and waits for one frame into `targets`: its GPU time, where the
/// adapter has timestamps (`timestamps`), and its wall time, the CPU's share (tile
/// binning, buffer writes) included. One clock serves the whole run.
fn time_frame(
    renderer: &mut Renderer,
    targets: &RenderTargets,
    case: &Case,
    settings: &RenderSettings,
    timestamps: bool,
) -> Timing {
    let start = Instant::now();
    let mut encoder = renderer.device().create_command_encoder(&Default::default());
    renderer.encode(&mut encoder, targets, &case.camera, &case.lighting, settings).expect("the frame encodes");
    renderer.queue().submit([encoder.finish()]);
    renderer.device().poll(wgpu::PollType::wait_indefinitely()).expect("the device finishes the frame");
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    // The wait has completed this frame's timestamp readback, the only one in flight, so
    // the newest GPU time is this frame's.
    let gpu_ms = timestamps.then(|| renderer.last_gpu_ms().expect("a timed frame's timestamps come back"));
    Timing { gpu_ms, wall_ms }
}

fn main() {
    let quick = std::env::var("SDFMARCH_BENCH_QUICK").is_ok_and(|v| v == "1");
    let mut criterion = Criterion::default().without_plots().sample_size(10);
    criterion = if quick {
        criterion.warm_up_time(Duration::from_millis(10)).measurement_time(Duration::from_millis(500))
    } else {
        criterion.warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5))
    }
    .configure_from_args();
    let mut renderer = match Renderer::headless() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("no GPU benchmarks: {e}");
            return;
        }
    };
    let timestamps = renderer.device().features().contains(wgpu::Features::TIMESTAMP_QUERY);
    let clock = if timestamps { "GPU timestamps" } else { "wall time around submit and wait (no timestamp queries)" };
    let adapter = renderer.adapter_name().to_string();
    eprintln!("occupancy on {adapter}, timed by {clock}{}", if quick { ", quick run" } else { "" });
    let mut rows = Vec::new();
    for (case, sizes) in cases(quick) {
        for size in sizes {
            let mut group = criterion.benchmark_group(format!("occupancy/{}/{}x{}", case.name, size[0], size[1]));
            let targets = RenderTargets::new(renderer.device(), size[0], size[1]).expect("targets within the limits");
            let mut baseline = None;
            for variant in Variant::all() {
                let Some(prepared) = apply(&mut renderer, &case, variant, size).expect("the variant sets up") else {
                    continue;
                };
                // The first frame builds the pipeline, and gives the counters and the picture.
                let frame = renderer
                    .render_to(&targets, &case.camera, &case.lighting, &prepared.settings)
                    .expect("the variant renders");
                let agrees = baseline.as_ref().is_none_or(|b| {
                    let g = agree::agreement(&frame, b, 255);
                    g.mask >= agree::ROUNDING.mask && g.depth_rel <= agree::ROUNDING.depth_rel
                });
                let mut samples = Vec::new();
                group.bench_function(variant.name(), |b| {
                    b.iter_custom(|iters| {
                        let mut total = Duration::ZERO;
                        for _ in 0..iters {
                            let t = time_frame(&mut renderer, &targets, &case, &prepared.settings, timestamps);
                            total += Duration::from_secs_f64(t.ms() / 1e3);
                            samples.push(t);
                        }
                        total
                    })
                });
                // A variant the command line's filter left out has no samples.
                if !samples.is_empty() {
                    rows.push(Row::new(&case, size, variant, &prepared, &frame, &samples, agrees));
                }
                if variant == Variant::Baseline {
                    baseline = Some(frame);
                }
            }
            group.finish();
        }
    }
    criterion.final_summary();
    match report::write(&adapter, clock, quick, &mut rows) {
        Ok(dir) => eprintln!("occupancy table, CSV and chart in {}", dir.display()),
        Err(e) => eprintln!("the occupancy report was not written: {e}"),
    }
}
