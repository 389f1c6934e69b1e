//! The viewer's picture: the renderer's targets at a resolution that fits the frame
//! budget while the view moves and the panel's full resolution once it stops, registered
//! with egui as native textures, and the false-colour views drawn from them.

use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use eframe::egui_wgpu;
use sdfmarch::gpu::{COLOR_FORMAT, RenderTargets, Renderer};
use sdfmarch::scene::{Camera, Lighting, RenderSettings};
use sdfmarch::wgpu;

use super::colormap::{ColorMap, MAPPED_FORMAT, Quantity};

/// How long a frame may take while the view moves, in milliseconds.
pub const FRAME_BUDGET_MS: f64 = 50.0;
/// The smallest scale a moving view renders at.
const MIN_SCALE: f32 = 1.0 / 16.0;

/// `full` pixels at `scale`, at least one each way.
pub fn scaled(full: [u32; 2], scale: f32) -> [u32; 2] {
    full.map(|n| ((n as f32 * scale).round() as u32).max(1))
}

/// What the viewport shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ViewMode {
    Shaded,
    /// A false-colour view of a quantity, along the ramp between the ends `render` takes.
    Mapped(Quantity),
}

/// One size of targets, with their textures registered with egui.
struct Planes {
    targets: RenderTargets,
    /// The same targets with a surface plane, made on the first view that reads it.
    surfaced: Option<RenderTargets>,
    mapped: wgpu::Texture,
    color_id: egui::TextureId,
    mapped_id: egui::TextureId,
}

/// The per-pixel counters of the last full-resolution frame.
#[derive(Clone, Copy, Debug)]
pub struct Counters {
    pub hits: u64,
    pub steps_per_pixel: f64,
    pub evals_per_pixel: f64,
}

/// The picture and what it cost.
pub struct Viewport {
    device: wgpu::Device,
    queue: wgpu::Queue,
    egui: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    colormap: ColorMap,
    planes: Option<Planes>,
    /// The scale of the last render, and its size in pixels.
    pub scale: f32,
    pub size: [u32; 2],
    /// Milliseconds per million pixels, from the last frame.
    ms_per_megapixel: Option<f64>,
    /// The last frame's time in milliseconds, and whether it is GPU time (timestamps) or
    /// wall time around the submission.
    pub frame_ms: Option<(f64, bool)>,
    pub counters: Option<Counters>,
}

impl Viewport {
    pub fn new(state: &egui_wgpu::RenderState) -> Viewport {
        Viewport {
            device: state.device.clone(),
            queue: state.queue.clone(),
            egui: Arc::clone(&state.renderer),
            colormap: ColorMap::new(&state.device, &state.queue),
            planes: None,
            scale: 1.0,
            size: [0, 0],
            ms_per_megapixel: None,
            frame_ms: None,
            counters: None,
        }
    }

    /// The scale that fits a frame of `full` pixels into the budget, a power of `sqrt 2`.
    pub fn budget_scale(&self, full: [u32; 2]) -> f32 {
        let Some(rate) = self.ms_per_megapixel else { return 0.25 };
        let ms = rate * full[0] as f64 * full[1] as f64 * 1e-6;
        let fit = (FRAME_BUDGET_MS / ms).sqrt() as f32;
        let steps = (fit.max(MIN_SCALE).log2() * 2.0).floor();
        (steps * 0.5).exp2().clamp(MIN_SCALE, 1.0)
    }

    /// The texture to draw for `mode`, if anything has been rendered.
    pub fn texture(&self, mode: ViewMode) -> Option<egui::TextureId> {
        let p = self.planes.as_ref()?;
        Some(if mode == ViewMode::Shaded { p.color_id } else { p.mapped_id })
    }

    /// Renders at `scale` of `full` pixels, then the false colours of `mode`, and waits for
    /// the device: the time it took sets the next moving frame's scale. At full scale it
    /// reads the counters back.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        renderer: &mut Renderer,
        full: [u32; 2],
        scale: f32,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
        (mode, low, high): (ViewMode, f32, f32),
    ) -> sdfmarch::Result<()> {
        let size = scaled(full, scale);
        self.resize(size)?;
        let planes = self.planes.as_mut().expect("resize made the planes");
        let surface = matches!(mode, ViewMode::Mapped(q) if q.needs_surface());
        let targets = match &mut planes.surfaced {
            Some(surfaced) if surface => &*surfaced,
            slot @ None if surface => &*slot.insert(planes.targets.clone().with_surface()),
            _ => &planes.targets,
        };
        let start = Instant::now();
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer") });
        renderer.encode(&mut encoder, targets, camera, lighting, settings)?;
        if let ViewMode::Mapped(q) = mode {
            let (Some(depth), Some(counts)) = (targets.depth(), targets.counts()) else {
                unreachable!("the targets have planes")
            };
            self.colormap.encode(
                &self.device,
                &self.queue,
                &mut encoder,
                (depth, counts, targets.surface()),
                &planes.mapped,
                (q, low, high),
            );
        }
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| sdfmarch::GpuError::Target(format!("waiting for the frame: {e}")))?;
        let wall = start.elapsed().as_secs_f64() * 1e3;
        let (ms, gpu) = renderer.last_gpu_ms().map_or((wall, false), |ms| (ms, true));
        self.frame_ms = Some((ms, gpu));
        let megapixels = size[0] as f64 * size[1] as f64 * 1e-6;
        self.ms_per_megapixel = Some(wall / megapixels.max(1e-6));
        (self.scale, self.size) = (scale, size);
        self.counters = if scale == 1.0 { Some(self.count(renderer)?) } else { None };
        Ok(())
    }

    /// The counters of the targets, read back.
    fn count(&self, renderer: &Renderer) -> sdfmarch::Result<Counters> {
        let planes = self.planes.as_ref().expect("a frame was rendered");
        let back = renderer.read_targets(&planes.targets)?;
        let n = back.counts.len().max(1) as f64;
        let (steps, evals) = back.counts.iter().fold((0u64, 0u64), |(s, e), c| (s + c[0] as u64, e + c[1] as u64));
        Ok(Counters {
            hits: back.depth.iter().filter(|d| d.is_finite()).count() as u64,
            steps_per_pixel: steps as f64 / n,
            evals_per_pixel: evals as f64 / n,
        })
    }

    /// What the viewport shows in `mode`, as an image: the last frame's shaded picture or
    /// its false colours.
    pub fn screenshot(&self, mode: ViewMode) -> sdfmarch::Result<sdfmarch::image::RgbaImage> {
        let planes = self.planes.as_ref().ok_or(sdfmarch::GpuError::Target("nothing rendered yet".into()))?;
        let texture = if mode == ViewMode::Shaded { planes.targets.color() } else { &planes.mapped };
        let (w, h) = (texture.width(), texture.height());
        let row = wgpu::util::align_to(4 * w, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("viewer screenshot"),
            size: row as u64 * h as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
            },
            texture.size(),
        );
        self.queue.submit([encoder.finish()]);
        let failed = |e: String| sdfmarch::GpuError::Target(format!("reading the picture back: {e}"));
        buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| failed(e.to_string()))?;
        let mapped = buffer.slice(..).get_mapped_range().map_err(|e| failed(e.to_string()))?;
        let pixels = mapped.chunks(row as usize).flat_map(|r| &r[..4 * w as usize]).copied().collect();
        sdfmarch::image::RgbaImage::from_raw(w, h, pixels).ok_or(failed("the wrong size".into()).into())
    }

    /// Makes the planes `size` pixels, registering them with egui.
    fn resize(&mut self, size: [u32; 2]) -> sdfmarch::Result<()> {
        if self.planes.as_ref().is_some_and(|p| [p.targets.width(), p.targets.height()] == size) {
            return Ok(());
        }
        let texture = |label, format, usage| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: usage | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
        };
        let use_as = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC;
        let color = texture("viewer colour", COLOR_FORMAT, use_as);
        let mapped = texture(
            "viewer false colour",
            MAPPED_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let (color_view, mapped_view) =
            (color.create_view(&Default::default()), mapped.create_view(&Default::default()));
        let targets = RenderTargets::with_color(&self.device, color)?;
        let mut egui = self.egui.write();
        // A scaled-down frame is stretched smoothly; a full one maps texel to pixel.
        let filter = wgpu::FilterMode::Linear;
        let (color_id, mapped_id) = match &self.planes {
            Some(old) => {
                egui.update_egui_texture_from_wgpu_texture(&self.device, &color_view, filter, old.color_id);
                egui.update_egui_texture_from_wgpu_texture(&self.device, &mapped_view, filter, old.mapped_id);
                (old.color_id, old.mapped_id)
            }
            None => (
                egui.register_native_texture(&self.device, &color_view, filter),
                egui.register_native_texture(&self.device, &mapped_view, filter),
            ),
        };
        self.planes = Some(Planes { targets, surfaced: None, mapped, color_id, mapped_id });
        Ok(())
    }
}
