//! The viewport's pictures: one size of render targets, with the textures egui draws
//! (the shading and the false colours) registered with it, made, reused and read back.

use eframe::egui;
use eframe::egui_wgpu;
use sdfmarch::gpu::{COLOR_FORMAT, RenderTargets};
use sdfmarch::image::RgbaImage;
use sdfmarch::wgpu;

use super::colormap::MAPPED_FORMAT;
use super::viewport::{ViewMode, wait};

/// One size of targets, with their textures registered with egui.
pub struct Planes {
    pub targets: RenderTargets,
    /// The same targets with a surface plane, made on the first view that reads it.
    pub surfaced: Option<RenderTargets>,
    pub mapped: wgpu::Texture,
    pub color_id: egui::TextureId,
    pub mapped_id: egui::TextureId,
    /// Whether the picture under way was drawn with the surface plane, so that the normal
    /// and material views can be shown from it.
    pub surface_drawn: bool,
}

impl Planes {
    /// The targets, with the surface plane where `mode` reads it.
    pub fn targets(&mut self, mode: ViewMode) -> &RenderTargets {
        if !mode.needs_surface() {
            return &self.targets;
        }
        self.surfaced()
    }

    /// The targets with the surface plane.
    pub fn surfaced(&mut self) -> &RenderTargets {
        let targets = &self.targets;
        self.surfaced.get_or_insert_with(|| targets.clone().with_surface())
    }

    pub fn size(&self) -> [u32; 2] {
        [self.targets.width(), self.targets.height()]
    }

    /// The texture egui draws for `mode`.
    pub fn texture(&self, mode: ViewMode) -> egui::TextureId {
        if mode == ViewMode::Shaded { self.color_id } else { self.mapped_id }
    }

    /// Planes of `size` pixels on `device`, registered with `egui`: `old` itself if it
    /// has that size, else new textures under `old`'s ids.
    pub fn new(
        device: &wgpu::Device,
        egui: &egui::mutex::RwLock<egui_wgpu::Renderer>,
        old: Option<Planes>,
        size: [u32; 2],
    ) -> sdfmarch::Result<Planes> {
        let ids = match old {
            Some(old) if old.size() == size => return Ok(old),
            old => old.map(|p| (p.color_id, p.mapped_id)),
        };
        let texture = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: usage | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        // The colour is written by the kernel, or copied in band by band.
        let color = texture(
            "viewer colour",
            COLOR_FORMAT,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        let mapped = texture("viewer false colour", MAPPED_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let (color_view, mapped_view) =
            (color.create_view(&Default::default()), mapped.create_view(&Default::default()));
        let targets = RenderTargets::with_color(device, color)?;
        let mut egui = egui.write();
        // A scaled-down frame is stretched smoothly; a full one maps texel to pixel.
        let filter = wgpu::FilterMode::Linear;
        let (color_id, mapped_id) = match ids {
            Some((color_id, mapped_id)) => {
                egui.update_egui_texture_from_wgpu_texture(device, &color_view, filter, color_id);
                egui.update_egui_texture_from_wgpu_texture(device, &mapped_view, filter, mapped_id);
                (color_id, mapped_id)
            }
            None => (
                egui.register_native_texture(device, &color_view, filter),
                egui.register_native_texture(device, &mapped_view, filter),
            ),
        };
        Ok(Planes { targets, surfaced: None, mapped, color_id, mapped_id, surface_drawn: false })
    }

    /// The picture in `mode`, read back: the shading or the false colours.
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue, mode: ViewMode) -> Result<RgbaImage, String> {
        let texture = if mode == ViewMode::Shaded { self.targets.color() } else { &self.mapped };
        let (w, h) = (texture.width(), texture.height());
        let row = wgpu::util::align_to(4 * w, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("viewer screenshot"),
            size: row as u64 * h as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
            },
            texture.size(),
        );
        queue.submit([encoder.finish()]);
        let failed = |e: String| format!("reading the picture back: {e}");
        // On a lost device the buffer is invalid: mapping it is an error, not a panic.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(failed(e.to_string()));
        }
        wait(device).map_err(|e| failed(e.to_string()))?;
        let mapped = buffer.slice(..).get_mapped_range().map_err(|e| failed(e.to_string()))?;
        let pixels = mapped.chunks(row as usize).flat_map(|r| &r[..4 * w as usize]).copied().collect();
        RgbaImage::from_raw(w, h, pixels).ok_or_else(|| failed("the wrong size".into()))
    }
}
