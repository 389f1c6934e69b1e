//! The buffers a dispatch reads besides the tape: its configuration and its tile lists.
//! They are written with `Queue::write_buffer`, so every dispatch encoded before a
//! submission reads what the last `encode` wrote.

use super::config::GpuConfig;
use crate::{GpuError, Result};

/// The configuration's uniform buffer, and the tile lists' storage buffer, kept while it
/// is large enough.
pub(super) struct DispatchBuffers {
    pub config: wgpu::Buffer,
    pub tiles: wgpu::Buffer,
}

impl DispatchBuffers {
    pub fn new(device: &wgpu::Device) -> DispatchBuffers {
        let config = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfmarch config"),
            size: size_of::<GpuConfig>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        DispatchBuffers { config, tiles: tile_buffer(device, 0) }
    }

    /// Writes the configuration and the tile lists' words, growing the tiles' buffer
    /// where they do not fit.
    pub fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        config: &GpuConfig,
        tile_words: &[u32],
    ) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(tile_words);
        let limit = device.limits().max_storage_buffer_binding_size;
        if bytes.len() as u64 > limit {
            return Err(GpuError::DeviceLimit {
                what: "storage buffer binding size (tile lists)",
                value: bytes.len() as u64,
                limit,
            }
            .into());
        }
        if self.tiles.size() < bytes.len() as u64 {
            self.tiles = tile_buffer(device, bytes.len() as u64);
        }
        queue.write_buffer(&self.config, 0, bytemuck::bytes_of(config));
        queue.write_buffer(&self.tiles, 0, bytes);
        Ok(())
    }
}

fn tile_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sdfmarch tiles"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
