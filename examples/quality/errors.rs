//! A frame's errors against the reference.

use sdfmarch::Frame;

use crate::reference::Reference;

/// Errors of one frame against the reference.
#[derive(Clone, Copy, Debug)]
pub struct Errors {
    pub depth_rel_median: f64,
    pub depth_rel_p99: f64,
    pub depth_rel_max: f64,
    pub hit_mismatch: f64,
    pub normal_mean_deg: f64,
    pub normal_p99_deg: f64,
    pub color_rmse: f64,
    pub psnr_db: f64,
}

/// The nearest-rank quantile `q` of sorted values; NaN when there are none.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1],
    }
}

pub fn measure(reference: &Reference, depth: &[f32], normals: &[[f32; 3]], rgba: &[u8]) -> Errors {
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

/// A frame's errors against the reference; a frame without normals (a depth-only one)
/// has no normal errors (NaN).
pub fn frame_errors(reference: &Reference, frame: &Frame) -> Errors {
    let normals = frame.normals.clone().unwrap_or_else(|| vec![[f32::NAN; 3]; frame.depth.len()]);
    measure(reference, &frame.depth, &normals, frame.color.as_raw())
}
