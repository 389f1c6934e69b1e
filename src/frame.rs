//! A rendered frame, from either path, and its statistics.

#[cfg(any(feature = "png", feature = "exr"))]
use std::path::Path;

use serde::Serialize;

#[cfg(any(feature = "png", feature = "exr"))]
use crate::Result;
use crate::compile::TileLists;

/// One of the per-pixel counters in [`Frame::counts`], in the order they are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Counter {
    /// Sphere-tracing steps of the primary ray.
    Steps = 0,
    /// Tape instructions the primary ray evaluated.
    Evals = 1,
}

/// Counters and timings of one render.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[non_exhaustive]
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
    /// Pixels whose primary ray took all of `max_steps`. A ray that runs out of steps
    /// before a contact, as a ray grazing a large plane may, extrapolates its depth from
    /// its last two steps ([`march`](crate::docs::march), "The ends"): the surface over a plane,
    /// short of a convex surface. Where this is not 0, more steps give those pixels their
    /// marched depth.
    pub out_of_steps: u64,
    /// Primary-ray sphere-tracing steps per pixel, with the beams' share where they
    /// run (`beam_steps_per_pixel`).
    pub steps_per_pixel: f64,
    /// Tape instructions evaluated by primary rays, per pixel (both paths count them),
    /// with the beams' share where they run.
    pub node_evals_per_pixel: Option<f64>,
    /// With the tile lists, the share of `steps_per_pixel` taken by the beams that find where
    /// each block of pixels starts and ends its rays (`compile::Spans`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_steps_per_pixel: Option<f64>,
    /// With the tile lists, the beams' share of `node_evals_per_pixel`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_evals_per_pixel: Option<f64>,
    /// For GPU renders, the kernel that ran: `specialised`, `generic` or `generated`
    /// (a generated kernel past its size limit runs as `specialised`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
    /// With the tile lists, the screen tiles they cover.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tiles: Option<u64>,
    /// With the tile lists, the mean length of a tile's object list.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objects_per_tile: Option<f64>,
    /// With the tile lists, the objects in at least one tile's list: those not
    /// frustum-culled.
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
#[non_exhaustive]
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
    /// most `u32::MAX`), indexed by [`Counter`].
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
    /// from them, from the tile lists the render used and from its step budget.
    pub(crate) fn assemble(
        width: u32,
        height: u32,
        planes: Planes,
        tiles: Option<&TileLists>,
        max_steps: u32,
        source: Provenance,
    ) -> Frame {
        let pixels = planes.depth.len() as f64;
        let total = |i: usize| planes.counts.iter().map(|c| c[i] as u64).sum::<u64>() as f64;
        let beams = tiles.map_or((0.0, 0.0), |t| (t.spans.steps as f64, t.spans.evals as f64));
        let stats = RenderStats {
            device: source.device,
            adapter: source.adapter,
            width,
            height,
            hits: planes.depth.iter().filter(|d| d.is_finite()).count() as u64,
            out_of_steps: planes.counts.iter().filter(|c| c[0] >= max_steps).count() as u64,
            steps_per_pixel: (total(0) + beams.0) / pixels,
            node_evals_per_pixel: Some((total(1) + beams.1) / pixels),
            beam_steps_per_pixel: tiles.map(|_| beams.0 / pixels),
            beam_evals_per_pixel: tiles.map(|_| beams.1 / pixels),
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

    /// Writes the colour as PNG, whatever the path's extension.
    #[cfg(feature = "png")]
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        self.color.save_with_format(path, image::ImageFormat::Png).map_err(|source| image_error(path, source))
    }

    /// Writes one of the per-pixel [`Counter`]s as a false-colour PNG on the viridis ramp,
    /// from dark blue (none) through green to yellow (the frame's maximum).
    #[cfg(feature = "png")]
    pub fn save_heatmap(&self, counter: Counter, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let i = counter as usize;
        let max = self.counts.iter().map(|c| c[i]).max().unwrap_or(0).max(1) as f64;
        let img = image::RgbaImage::from_fn(self.width, self.height, |x, y| {
            let c = colorous::VIRIDIS.eval_continuous(self.counts[(y * self.width + x) as usize][i] as f64 / max);
            image::Rgba([c.r, c.g, c.b, 255])
        });
        img.save_with_format(path, image::ImageFormat::Png).map_err(|source| image_error(path, source))
    }

    /// Writes the depth as a single-channel 32-bit float OpenEXR, channel `Z`, with
    /// `+inf` for misses.
    #[cfg(feature = "exr")]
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
            .map_err(|source| crate::FileError::Exr { path: path.display().to_string(), source }.into())
    }
}

#[cfg(feature = "png")]
fn image_error(path: &Path, source: image::ImageError) -> crate::Error {
    crate::FileError::Image { path: path.display().to_string(), source }.into()
}
