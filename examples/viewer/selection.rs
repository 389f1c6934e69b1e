//! The selection's outline in the viewport: the pixels whose visible surface is the
//! selected node's own, found from the picture's depth and the node's field alone, and
//! the edge of that mask, drawn over the picture.

use eframe::egui;
use sdfmarch::compile::Tape;
use sdfmarch::scene::Camera;

/// How far from the selected node's own surface, in pixel footprints at the hit, a
/// visible point still counts as the node's: the hit lies within a hit tolerance of the
/// scene's surface, a fraction of a footprint.
const FOOTPRINTS: f64 = 2.0;

/// The outline's colour.
const COLOR: egui::Color32 = egui::Color32::from_rgb(255, 160, 0);

/// Per pixel of a `size` picture of `camera` with `depth`, whether its visible surface is
/// that of `node`, the selected node's own tape: within [`FOOTPRINTS`] of its surface.
pub fn mask(node: &Tape, camera: &Camera, size: [u32; 2], depth: &[f32]) -> Vec<bool> {
    let rays = camera.rays(size[0], size[1]);
    let (cone, flat) = camera.pixel_footprint(size[1]);
    (0..size[0] as usize * size[1] as usize)
        .map(|k| {
            let t = depth[k] as f64;
            if !t.is_finite() {
                return false;
            }
            let (o, d) = rays.ray((k % size[0] as usize) as u32, (k / size[0] as usize) as u32);
            sdfmarch::cpu::distance(node, o + d * t).abs() <= FOOTPRINTS * (cone * t + flat)
        })
        .collect()
}

/// The edge of `mask` (pixels in it with a 4-neighbour outside it, or on the picture's
/// border) in the outline's colour, the rest clear.
pub fn edge(mask: &[bool], size: [u32; 2]) -> egui::ColorImage {
    let (w, h) = (size[0] as usize, size[1] as usize);
    let inside = |x: isize, y: isize| {
        x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && mask[y as usize * w + x as usize]
    };
    let pixels = (0..w * h)
        .map(|k| {
            let (x, y) = ((k % w) as isize, (k / w) as isize);
            let on_edge = mask[k] && [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| !inside(x + dx, y + dy));
            if on_edge { COLOR } else { egui::Color32::TRANSPARENT }
        })
        .collect();
    egui::ColorImage::new([w, h], pixels)
}
