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
    /// Sphere-tracing steps of the shadow rays, over every light that casts shadows.
    ShadowSteps = 2,
    /// Tape instructions evaluated after the hit: the normal's taps, the material's
    /// sample, the ambient occlusion's samples and the shadow rays.
    ShadingEvals = 3,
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
    /// Shadow-ray sphere-tracing steps per pixel, over every light that casts shadows;
    /// `0` for depth-only renders.
    pub shadow_steps_per_pixel: f64,
    /// Tape instructions evaluated per pixel after the primary ray's hit: the normal's
    /// taps, the material's sample, the ambient occlusion's samples and the shadow rays;
    /// `0` for depth-only renders.
    pub shading_evals_per_pixel: f64,
    /// With the tile lists, the share of `steps_per_pixel` taken by the beams that find where
    /// each block of pixels starts and ends its rays (`compile::Spans`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_steps_per_pixel: Option<f64>,
    /// With the tile lists, the beams' share of `node_evals_per_pixel`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_evals_per_pixel: Option<f64>,
    /// For GPU renders, the kernel that ran: `specialised`, `generic` or `generated`
    /// (a generated kernel past its size limit runs as `specialised`, and so does a
    /// generic one on OpenGL), followed by `, unwalked (OpenGL)` where OpenGL kept it
    /// from walking the objects' hierarchy (`gpu::KernelKind`).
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

/// One line: the path (and adapter), the size, the hits, the counters per pixel and the
/// times, with the pixels out of steps where there are any.
///
/// ```
/// # fn main() -> sdfmarch::Result<()> {
/// # use sdfmarch::compile::Tape;
/// # use sdfmarch::glam::Vec3;
/// # use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene};
/// # let mut scene = Scene::new();
/// # let m = scene.add_material(Material::new(Vec3::ONE))?;
/// # let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m)?;
/// # scene.add_root(ball)?;
/// # let tape = Tape::compile(&scene)?;
/// # let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0);
/// # let settings = RenderSettings { width: 16, height: 16, ..RenderSettings::default() };
/// let frame = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &settings)?;
/// println!("{}", frame.stats); // cpu-f32: 16x16, ... hits, ... steps/pixel, ...
/// assert!(frame.stats.to_string().starts_with("cpu-f32: 16x16, "));
/// # Ok(())
/// # }
/// ```
impl std::fmt::Display for RenderStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.device)?;
        if let Some(adapter) = &self.adapter {
            write!(f, " ({adapter})")?;
        }
        write!(f, ": {}x{}, {} hits, {:.1} steps/pixel", self.width, self.height, self.hits, self.steps_per_pixel)?;
        if let Some(evals) = self.node_evals_per_pixel {
            write!(f, ", {evals:.1} node evals/pixel")?;
        }
        if self.shading_evals_per_pixel > 0.0 {
            write!(
                f,
                ", shading {:.1} shadow steps and {:.1} node evals/pixel",
                self.shadow_steps_per_pixel, self.shading_evals_per_pixel
            )?;
        }
        write!(f, ", {:.1} ms wall", self.wall_ms)?;
        if let Some(gpu) = self.gpu_ms {
            write!(f, ", {gpu:.2} ms GPU")?;
        }
        if self.out_of_steps > 0 {
            write!(f, ", {} pixels out of steps", self.out_of_steps)?;
        }
        Ok(())
    }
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
    /// Per pixel, the primary ray's sphere-tracing steps and tape instructions, then the
    /// shadow rays' steps and the shading's instructions (each at most `u32::MAX`),
    /// indexed by [`Counter`].
    pub counts: Vec<[u32; 4]>,
    /// Counters and timings.
    pub stats: RenderStats,
}

/// The per-pixel planes a render produces, row-major from the top left.
pub(crate) struct Planes {
    /// sRGB colour.
    pub color: image::RgbaImage,
    /// Depth; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// Each pixel's [`Counter`]s.
    pub counts: Vec<[u32; 4]>,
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
        let total = |k: Counter| planes.counts.iter().map(|c| c[k as usize] as u64).sum::<u64>() as f64;
        let beams = tiles.map_or((0.0, 0.0), |t| (t.spans.steps as f64, t.spans.evals as f64));
        let stats = RenderStats {
            device: source.device,
            adapter: source.adapter,
            width,
            height,
            hits: planes.depth.iter().filter(|d| d.is_finite()).count() as u64,
            out_of_steps: planes.counts.iter().filter(|c| c[Counter::Steps as usize] >= max_steps).count() as u64,
            steps_per_pixel: (total(Counter::Steps) + beams.0) / pixels,
            node_evals_per_pixel: Some((total(Counter::Evals) + beams.1) / pixels),
            shadow_steps_per_pixel: total(Counter::ShadowSteps) / pixels,
            shading_evals_per_pixel: total(Counter::ShadingEvals) / pixels,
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
        let top = self.counts.iter().map(|c| c[counter as usize]).max().unwrap_or(0);
        self.save_heatmap_up_to(counter, top, path)
    }

    /// [`Frame::save_heatmap`] on a ramp whose yellow end is `top`, counts above it drawn
    /// as it is: the windows of one image (`render_region`), each drawn to the same top,
    /// paste into the image's heatmap of that top.
    #[cfg(feature = "png")]
    pub fn save_heatmap_up_to(&self, counter: Counter, top: u32, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let i = counter as usize;
        let max = top.max(1) as f64;
        let img = image::RgbaImage::from_fn(self.width, self.height, |x, y| {
            let n = self.counts[(y * self.width + x) as usize][i] as f64;
            let c = colorous::VIRIDIS.eval_continuous(n.min(max) / max);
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

#[cfg(test)]
mod tests {
    use super::RenderStats;

    /// Stats of a GPU render with every optional count, written out by hand.
    fn gpu_stats() -> RenderStats {
        RenderStats {
            device: "gpu".into(),
            adapter: Some("llvmpipe (Vulkan)".into()),
            width: 640,
            height: 480,
            hits: 123_456,
            out_of_steps: 0,
            steps_per_pixel: 12.345,
            node_evals_per_pixel: Some(40.25),
            shadow_steps_per_pixel: 20.5,
            shading_evals_per_pixel: 150.25,
            beam_steps_per_pixel: Some(1.0),
            beam_evals_per_pixel: Some(2.0),
            kernel: Some("specialised".into()),
            tiles: Some(300),
            objects_per_tile: Some(1.5),
            visible_objects: Some(7),
            wall_ms: 81.26,
            gpu_ms: Some(9.875),
        }
    }

    /// The line names the path and adapter, the size, the hits, the primary counters,
    /// the shading's where there was shading, both times, and the pixels out of steps only
    /// where there are some.
    #[test]
    fn stats_read_as_one_line() {
        let mut s = gpu_stats();
        assert_eq!(
            s.to_string(),
            "gpu (llvmpipe (Vulkan)): 640x480, 123456 hits, 12.3 steps/pixel, 40.2 node evals/pixel, shading 20.5 \
             shadow steps and 150.2 node evals/pixel, 81.3 ms wall, 9.88 ms GPU"
        );
        (s.adapter, s.gpu_ms, s.node_evals_per_pixel, s.out_of_steps) = (None, None, None, 17);
        (s.shadow_steps_per_pixel, s.shading_evals_per_pixel) = (0.0, 0.0);
        s.device = "cpu-f32".into();
        assert_eq!(
            s.to_string(),
            "cpu-f32: 640x480, 123456 hits, 12.3 steps/pixel, 81.3 ms wall, 17 pixels out of steps"
        );
    }
}
