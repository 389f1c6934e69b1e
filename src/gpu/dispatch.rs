//! The buffers a dispatch reads besides the tape: its configuration and its tile lists.
//! Each encoded dispatch gets a set of its own, free again once the submission that ran
//! it has completed, so several dispatches encoded before one submission (views of a
//! split screen, say) each read their own camera and lists.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::config::GpuConfig;
use super::device::block_on_scope;
use crate::{GpuError, Result};

/// The sets of buffers, each in flight or free.
pub(super) struct DispatchBuffers {
    sets: Vec<BufferSet>,
}

/// One dispatch's configuration and tile lists, each a storage buffer (the lists' kept
/// while it is large enough).
pub(super) struct BufferSet {
    pub config: wgpu::Buffer,
    pub tiles: wgpu::Buffer,
    /// Set while a dispatch that reads the set is encoded or running; cleared when its
    /// submission completes. The callback that clears it holds the other reference, so an
    /// encoder dropped unsubmitted frees the set too.
    busy: Arc<AtomicBool>,
}

impl BufferSet {
    fn is_free(&self) -> bool {
        !self.busy.load(Ordering::Acquire) || Arc::strong_count(&self.busy) == 1
    }
}

impl DispatchBuffers {
    pub fn new() -> DispatchBuffers {
        DispatchBuffers { sets: Vec::new() }
    }

    /// A free set, with the configuration and the tile lists' words written into it, for
    /// a dispatch recorded into `encoder`; the set is free again once the submission of
    /// `encoder` completes.
    pub fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &wgpu::CommandEncoder,
        config: &GpuConfig,
        tile_words: &[u32],
    ) -> Result<&BufferSet> {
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
        let mut free = self.sets.iter().position(BufferSet::is_free);
        if free.is_none() {
            // Let completed submissions run their callbacks, without waiting.
            let _ = device.poll(wgpu::PollType::Poll);
            free = self.sets.iter().position(BufferSet::is_free);
        }
        let i = free.unwrap_or_else(|| {
            self.sets.push(BufferSet {
                config: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sdfmarch config"),
                    size: size_of::<GpuConfig>() as u64,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                tiles: tile_buffer(device, 0),
                busy: Arc::new(AtomicBool::new(false)),
            });
            self.sets.len() - 1
        });
        let set = &mut self.sets[i];
        if set.tiles.size() < bytes.len() as u64 {
            set.tiles = tile_buffer(device, bytes.len() as u64);
        }
        // On a lost device the buffers are invalid, and writing them is an error, not a
        // panic in wgpu's handler.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        queue.write_buffer(&set.config, 0, bytemuck::bytes_of(config));
        queue.write_buffer(&set.tiles, 0, bytes);
        block_on_scope(scope)?;
        set.busy.store(true, Ordering::Release);
        let busy = Arc::clone(&set.busy);
        encoder.on_submitted_work_done(move || busy.store(false, Ordering::Release));
        Ok(set)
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
