//! The storage textures a dispatch writes, and reading them back.

use super::device::{block_on_scope, map_read};
use crate::{Error, Result};

/// The colour target's format.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The depth target's format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The per-pixel counters' format: steps and tape instructions of the primary ray.
pub const COUNTS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;

/// The storage textures one dispatch writes: colour (sRGB-encoded `rgba8unorm`), depth
/// (`r32float`, distance along the unit ray, `+inf` on a miss) and counters (`rg32uint`:
/// steps and tape instructions of the primary ray).
#[derive(Clone, Debug)]
pub struct RenderTargets {
    /// Colour.
    pub color: wgpu::Texture,
    /// Depth.
    pub depth: wgpu::Texture,
    /// Sphere-tracing steps and tape instructions per pixel.
    pub counts: wgpu::Texture,
}

impl RenderTargets {
    /// Creates all three targets, checking the size against the device's limits.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<RenderTargets> {
        check_size(device, width, height)?;
        let make = |label, format| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::COPY_DST
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
        };
        Ok(RenderTargets {
            color: make("sdfmarch color", COLOR_FORMAT),
            depth: make("sdfmarch depth", DEPTH_FORMAT),
            counts: make("sdfmarch counts", COUNTS_FORMAT),
        })
    }

    /// Uses a caller's colour texture (format [`COLOR_FORMAT`], usage `STORAGE_BINDING`)
    /// and creates matching depth and step targets.
    pub fn with_color(device: &wgpu::Device, color: wgpu::Texture) -> Result<RenderTargets> {
        if color.format() != COLOR_FORMAT {
            return Err(Error::Gpu(format!("the colour target must be {COLOR_FORMAT:?}, not {:?}", color.format())));
        }
        if !color.usage().contains(wgpu::TextureUsages::STORAGE_BINDING) {
            return Err(Error::Gpu("the colour target needs TextureUsages::STORAGE_BINDING".into()));
        }
        let own = RenderTargets::new(device, color.width(), color.height())?;
        Ok(RenderTargets { color, ..own })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.color.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.color.height()
    }
}

/// Checks a target size against the device's limits.
pub(super) fn check_size(device: &wgpu::Device, width: u32, height: u32) -> Result<()> {
    let max = device.limits().max_texture_dimension_2d;
    for (what, v) in [("the target width", width), ("the target height", height)] {
        if v == 0 {
            return Err(Error::InvalidSetting { field: what.into(), reason: "must be positive".into() });
        }
        if v > max {
            return Err(Error::DeviceLimit { what, value: v as u64, limit: max as u64 });
        }
    }
    Ok(())
}

/// The contents of [`RenderTargets`], row-major from the top left.
#[derive(Clone, Debug, PartialEq)]
pub struct Readback {
    /// RGBA8 bytes, sRGB-encoded.
    pub color: Vec<u8>,
    /// Distance along the unit ray; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// Sphere-tracing steps and tape instructions of each pixel's primary ray.
    pub counts: Vec<[u32; 2]>,
}

impl Readback {
    /// Copies the three targets back, and waits for them.
    pub(super) fn read(device: &wgpu::Device, queue: &wgpu::Queue, targets: &RenderTargets) -> Result<Readback> {
        let (w, h) = (targets.width(), targets.height());
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfmarch readback") });
        let readbacks: Vec<(wgpu::Buffer, u32, u32)> = [&targets.color, &targets.depth, &targets.counts]
            .iter()
            .map(|texture| {
                let texel = texture.format().block_copy_size(None).unwrap_or(4);
                let row = (w * texel).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sdfmarch readback"),
                    size: row as u64 * h as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                encoder.copy_texture_to_buffer(
                    texture.as_image_copy(),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &buffer,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(row),
                            rows_per_image: Some(h),
                        },
                    },
                    wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                );
                (buffer, row, texel)
            })
            .collect();
        queue.submit([encoder.finish()]);
        block_on_scope(scope)?;
        let mut planes = Vec::with_capacity(3);
        for (buffer, row, texel) in &readbacks {
            let bytes = map_read(device, buffer, buffer.size())?;
            let tight_row = (w * texel) as usize;
            let mut tight = Vec::with_capacity(tight_row * h as usize);
            for r in 0..h as usize {
                tight.extend_from_slice(&bytes[r * *row as usize..][..tight_row]);
            }
            planes.push(tight);
        }
        let counts = bytemuck::pod_collect_to_vec(&planes[2]);
        let depth = bytemuck::pod_collect_to_vec(&planes[1]);
        let color = std::mem::take(&mut planes[0]);
        Ok(Readback { color, depth, counts })
    }
}
