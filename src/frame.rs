//! A rendered frame, from either path, and its statistics.

use std::path::Path;

use serde::Serialize;

use crate::compile::TileLists;
use crate::{Error, Result};

/// Counters and timings of one render.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RenderStats {
    /// Which path rendered: `cpu-f32`, `cpu-f64` or `gpu`.
    pub device: String,
    /// The GPU adapter's name, for GPU renders.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adapter: Option<String>,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Pixels whose primary ray hit a surface.
    pub hits: u64,
    /// Primary-ray sphere-tracing steps per pixel.
    pub steps_per_pixel: f64,
    /// Tape instructions evaluated by primary rays, per pixel (both paths count them).
    pub node_evals_per_pixel: Option<f64>,
    /// For GPU renders, the kernel that ran: `specialised`, `generic` or `generated`
    /// (a generated kernel past its size limit runs as `specialised`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
    /// With culling, the screen tiles of the per-tile object lists.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tiles: Option<u64>,
    /// With culling, the mean length of a tile's object list.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objects_per_tile: Option<f64>,
    /// With culling, the objects in at least one tile's list: those not frustum-culled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub visible_objects: Option<u64>,
    /// Wall-clock time of the render, in milliseconds.
    pub wall_ms: f64,
    /// GPU time from timestamp queries, where the adapter supports them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_ms: Option<f64>,
}

/// A rendered image with its depth and, where the path produces them, normals and
/// material ids. Pixels are row-major from the top left.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// sRGB colour.
    pub color: image::RgbaImage,
    /// Distance along the unit ray to the first surface; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// Unit normals (zero on a miss).
    pub normals: Option<Vec<[f32; 3]>>,
    /// Dominant material per pixel (`u32::MAX` on a miss).
    pub material_ids: Option<Vec<u32>>,
    /// Per pixel, the primary ray's sphere-tracing steps and tape instructions (each at
    /// most `u32::MAX`).
    pub counts: Vec<[u32; 2]>,
    /// Counters and timings.
    pub stats: RenderStats,
}

/// The per-pixel planes a render produces, row-major from the top left.
pub(crate) struct Planes {
    /// sRGB colour.
    pub color: image::RgbaImage,
    /// Depth; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// Steps and tape instructions of each primary ray.
    pub counts: Vec<[u32; 2]>,
    /// Unit normals, where the path produces them.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Dominant materials, where the path produces them.
    pub material_ids: Option<Vec<u32>>,
}

/// Which path rendered a frame, and how long it took.
pub(crate) struct Provenance {
    /// See [`RenderStats::device`].
    pub device: String,
    /// See [`RenderStats::adapter`].
    pub adapter: Option<String>,
    /// See [`RenderStats::kernel`].
    pub kernel: Option<String>,
    /// See [`RenderStats::wall_ms`].
    pub wall_ms: f64,
    /// See [`RenderStats::gpu_ms`].
    pub gpu_ms: Option<f64>,
}

impl Frame {
    /// A frame of `width` x `height` pixels from its planes, with its statistics counted
    /// from them and from the tile lists the render used.
    pub(crate) fn assemble(
        width: u32,
        height: u32,
        planes: Planes,
        tiles: Option<&TileLists>,
        source: Provenance,
    ) -> Frame {
        let pixels = planes.depth.len() as f64;
        let total = |i: usize| planes.counts.iter().map(|c| c[i] as u64).sum::<u64>() as f64;
        let stats = RenderStats {
            device: source.device,
            adapter: source.adapter,
            width,
            height,
            hits: planes.depth.iter().filter(|d| d.is_finite()).count() as u64,
            steps_per_pixel: total(0) / pixels,
            node_evals_per_pixel: Some(total(1) / pixels),
            kernel: source.kernel,
            tiles: tiles.map(|t| t.tiles() as u64),
            objects_per_tile: tiles.map(TileLists::objects_per_tile),
            visible_objects: tiles.map(|t| t.visible_objects() as u64),
            wall_ms: source.wall_ms,
            gpu_ms: source.gpu_ms,
        };
        let Planes { color, depth, counts, normals, material_ids } = planes;
        Frame { width, height, color, depth, normals, material_ids, counts, stats }
    }

    /// Writes the colour as PNG.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        self.color.save(path).map_err(|e| Error::Image { path: path.display().to_string(), message: e.to_string() })
    }

    /// Writes one of [`Frame::counts`] (0: steps, 1: tape instructions) as a false-colour
    /// PNG, from dark blue (none) through green to yellow (the frame's maximum).
    pub fn save_heatmap(&self, counter: usize, path: impl AsRef<Path>) -> Result<()> {
        if counter > 1 {
            return Err(Error::InvalidSetting {
                field: "counter".into(),
                reason: format!("must be 0 (steps) or 1 (tape instructions), not {counter}"),
            });
        }
        let path = path.as_ref();
        let max = self.counts.iter().map(|c| c[counter]).max().unwrap_or(0).max(1) as f32;
        let ramp = |x: f32| {
            // A three-stop ramp: (0.1, 0.1, 0.4) -> (0.1, 0.7, 0.4) -> (1.0, 0.9, 0.1).
            let (a, b, t) = if x < 0.5 {
                ([0.1, 0.1, 0.4], [0.1, 0.7, 0.4], x * 2.0)
            } else {
                ([0.1, 0.7, 0.4], [1.0, 0.9, 0.1], x * 2.0 - 1.0)
            };
            let c = |i: usize| ((a[i] + (b[i] - a[i]) * t) * 255.0 + 0.5) as u8;
            image::Rgba([c(0), c(1), c(2), 255])
        };
        let img = image::RgbaImage::from_fn(self.width, self.height, |i, j| {
            ramp(self.counts[(j * self.width + i) as usize][counter] as f32 / max)
        });
        img.save(path).map_err(|e| Error::Image { path: path.display().to_string(), message: e.to_string() })
    }

    /// Writes the depth as a single-channel 32-bit float OpenEXR, channel `Z`, with
    /// `+inf` for misses.
    pub fn save_depth_exr(&self, path: impl AsRef<Path>) -> Result<()> {
        use exr::prelude::{
            AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, WritableImage,
        };
        let path = path.as_ref();
        let channel = AnyChannel::new("Z", FlatSamples::F32(self.depth.clone()));
        let layer = Layer::new(
            (self.width as usize, self.height as usize),
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(std::iter::once(channel).collect()),
        );
        Image::from_layer(layer)
            .write()
            .to_file(path)
            .map_err(|e| Error::Image { path: path.display().to_string(), message: e.to_string() })
    }
}
