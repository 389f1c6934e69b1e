//! Over-relaxed sphere tracing against plain sphere tracing, with the f64 tracer at a
//! tight tolerance as the depth oracle.

use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::render;
use sdfmarch::scene::{RenderSettings, SceneFile};

/// Relative depth errors, sorted, over the pixels where `frame` hit the same material as
/// `reference`: elsewhere (silhouettes) the two stopped on different surfaces, which says
/// nothing about convergence.
fn depth_errors(frame: &Frame, reference: &Frame) -> Vec<f64> {
    let (ma, mb) = (frame.material_ids.as_ref().unwrap(), reference.material_ids.as_ref().unwrap());
    let mut e: Vec<f64> = (0..frame.depth.len())
        .filter(|&i| ma[i] == mb[i] && frame.depth[i].is_finite() && reference.depth[i].is_finite())
        .map(|i| ((frame.depth[i] - reference.depth[i]).abs() / reference.depth[i]) as f64)
        .collect();
    e.sort_by(f64::total_cmp);
    e
}

/// On the showcase at 96², the default omega takes 22.4% fewer steps than omega = 1, with the same
/// hit mask and depth errors (median and 99th percentile, on the same surface) no larger
/// against the tight f64 reference, above the floor of the hit refinement.
#[test]
fn default_omega_saves_steps_without_losing_accuracy() {
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let relaxed = RenderSettings { width: 96, height: 96, ..f.settings };
    assert!(relaxed.omega > 1.0);
    let plain = RenderSettings { omega: 1.0, ..relaxed };
    let oracle = RenderSettings { omega: 1.0, epsilon: 0.01, max_steps: 4000, ..relaxed };
    let reference = render::<f64>(&tape, &f.camera, &f.lighting, &oracle).unwrap();
    let a = render::<f32>(&tape, &f.camera, &f.lighting, &relaxed).unwrap();
    let b = render::<f32>(&tape, &f.camera, &f.lighting, &plain).unwrap();
    let mask = |d: &[f32]| d.iter().map(|x| x.is_finite()).collect::<Vec<_>>();
    let differ = mask(&a.depth).iter().zip(mask(&b.depth)).filter(|(x, y)| **x != *y).count();
    assert!(differ * 1000 <= a.depth.len(), "{differ} pixels change hit/miss");
    let (ea, eb) = (depth_errors(&a, &reference), depth_errors(&b, &reference));
    // The refinement after a hit settles both within `1e-6 t` of the surface, so both
    // errors may sit at that floor, 1e-6 over the incidence cosine: 1e-5 relative up to
    // incidences of 84 degrees. Above the floor, relaxing must not be worse. The 99th
    // percentile lies on silhouettes, where both renders return the same point: the
    // first lattice point where the pixel cone touches the surface.
    for q in [0.5, 0.99] {
        let (x, y) = (ea[(ea.len() as f64 * q) as usize], eb[(eb.len() as f64 * q) as usize]);
        assert!(x <= y.max(1e-5), "quantile {q}: relaxed {x:e} vs plain {y:e}");
    }
    // The saving `docs/performance.md` gives for this view: 22.4% (18.20 against 23.47
    // steps per pixel), deterministic counters, to the percent.
    let saving = 1.0 - a.stats.steps_per_pixel / b.stats.steps_per_pixel;
    assert!(
        (0.215..0.235).contains(&saving),
        "{} vs {} steps per pixel: {:.1}% fewer",
        a.stats.steps_per_pixel,
        b.stats.steps_per_pixel,
        100.0 * saving
    );
}
