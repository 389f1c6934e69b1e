//! The ground grid and the world axes over the picture: lines a unit apart on the plane
//! y = 0, the x axis red and the z axis blue, a pixel and a half wide, hidden behind the
//! scene's surfaces by the picture's depth and faded with distance.

use eframe::egui;
use sdfmarch::scene::Camera;

/// The grid lines' colour, and the axes'.
const LINE: egui::Color32 = egui::Color32::from_rgba_premultiplied(60, 60, 60, 110);
const X_AXIS: egui::Color32 = egui::Color32::from_rgb(220, 60, 50);
const Z_AXIS: egui::Color32 = egui::Color32::from_rgb(60, 100, 230);

/// Beyond this many units from the eye the grid has faded out.
const FADE: f64 = 60.0;

/// How near a line a pixel's centre must lie to draw it, in pixel footprints at its
/// distance: lines a pixel and a half wide, so that no row or column of a slanted line
/// falls between pixel centres.
const HALF_WIDTH: f64 = 0.75;

/// The grid and axes of a `size` picture of `camera` with `depth` (`+inf` on a miss): per
/// pixel whose ray meets the plane y = 0 in front of the surface it shows (or past a
/// coplanar floor by at most two footprints), the colour of the line it lies on, if any.
pub fn image(camera: &Camera, size: [u32; 2], depth: &[f32]) -> egui::ColorImage {
    let rays = camera.rays(size[0], size[1]);
    let (cone, flat) = camera.pixel_footprint(size[1]);
    let w = size[0] as usize;
    let pixels = (0..w * size[1] as usize)
        .map(|k| {
            let (o, d) = rays.ray((k % w) as u32, (k / w) as u32);
            let t = -o.y / d.y;
            let footprint = cone * t + flat;
            if !(t > 0.0 && t < FADE && t <= depth[k] as f64 + 2.0 * footprint) {
                return egui::Color32::TRANSPARENT;
            }
            let p = o + d * t;
            let near = |x: f64| (x - x.round()).abs() <= HALF_WIDTH * footprint;
            let color = if p.z.abs() <= HALF_WIDTH * footprint {
                X_AXIS
            } else if p.x.abs() <= HALF_WIDTH * footprint {
                Z_AXIS
            } else if near(p.x) || near(p.z) {
                LINE
            } else {
                return egui::Color32::TRANSPARENT;
            };
            color.gamma_multiply((1.0 - t / FADE) as f32)
        })
        .collect();
    egui::ColorImage::new([w, size[1] as usize], pixels)
}
