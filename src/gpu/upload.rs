//! A scene on the device: the uploaded tape, the copy in the storage buffer rebased to an
//! origin near the eye, and what its pipeline is keyed on.

use glam::DVec3;

use super::device::block_on_scope;
use super::kernel::{KernelKey, KernelKind};
use crate::compile::{CELL_DEPTH, PackedTape, Tape};
use crate::{GpuError, Result};

/// An uploaded scene.
pub(super) struct Uploaded {
    /// The tape as uploaded, in world coordinates.
    pub tape: Tape,
    /// The tape rebased to `origin` ([`Tape::rebased`]): what the buffer holds.
    pub rebased: Tape,
    /// The origin of the buffer's copy.
    pub origin: DVec3,
    pub buffer: wgpu::Buffer,
    /// The kernel kind chosen when the tape was uploaded.
    pub kind: KernelKind,
    /// The kernel key, before the per-render choice of unrolling and shading.
    pub key: KernelKey,
    /// Loop iterations of one evaluation over every object at most, culled or not.
    pub loop_iterations: u64,
    /// Per object, the loop iterations of its evaluation at most.
    pub object_iterations: Vec<u64>,
}

impl Uploaded {
    /// Uploads `tape` rebased to `origin`, for kernels of `kind`, into `reuse` where that
    /// buffer is large enough, else into a new one.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        tape: Tape,
        origin: DVec3,
        kind: KernelKind,
        reuse: Option<wgpu::Buffer>,
    ) -> Result<Uploaded> {
        let rebased = tape.rebased(origin);
        let key = KernelKey::for_tape(&rebased, kind, 1)?;
        let buffer = write(device, queue, &rebased, reuse)?;
        // An object's evaluation: its turn of the object loop, its instructions (no cell's
        // are more) and the descent to its cell.
        let object_iterations: Vec<u64> = tape
            .objects
            .iter()
            .map(|o| 1 + (o.end - o.start) as u64 + if o.cells.is_some() { CELL_DEPTH as u64 + 1 } else { 0 })
            .collect();
        // A walk of the objects' hierarchy adds a turn of its loop per node and object.
        let walk = match tape.bvh.used(tape.objects.len()) {
            true => (tape.bvh.nodes.len() + tape.objects.len() + 1) as u64,
            false => 0,
        };
        let loop_iterations = (tape.len() as u64 + 1).max(object_iterations.iter().sum::<u64>() + walk);
        Ok(Uploaded { tape, rebased, origin, buffer, kind, key, loop_iterations, object_iterations })
    }

    /// Makes the buffer hold the tape rebased to `origin`; on an error it is unchanged.
    pub fn rebase(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, origin: DVec3) -> Result<()> {
        if self.origin == origin {
            return Ok(());
        }
        let rebased = self.tape.rebased(origin);
        let key = KernelKey::for_tape(&rebased, self.kind, 1)?;
        let buffer = write(device, queue, &rebased, Some(self.buffer.clone()))?;
        (self.rebased, self.origin, self.key, self.buffer) = (rebased, origin, key, buffer);
        Ok(())
    }
}

/// Packs `tape` into `reuse` where it fits, else into a new buffer, after checking its
/// size against the device's limits. Every check comes before the write, so a failure
/// leaves `reuse` as it was.
fn write(device: &wgpu::Device, queue: &wgpu::Queue, tape: &Tape, reuse: Option<wgpu::Buffer>) -> Result<wgpu::Buffer> {
    let packed = PackedTape::pack(tape)?;
    let size = packed.bytes.len() as u64;
    let limits = device.limits();
    for (what, limit) in [
        ("the tape's size in bytes", limits.max_storage_buffer_binding_size),
        ("the tape's buffer size in bytes", limits.max_buffer_size),
    ] {
        if size > limit {
            return Err(GpuError::DeviceLimit { what, value: size, limit }.into());
        }
    }
    let buffer = match reuse {
        Some(b) if b.size() >= size => b,
        _ => {
            let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sdfmarch tape"),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            block_on_scope(scope)?;
            buffer
        }
    };
    queue.write_buffer(&buffer, 0, &packed.bytes);
    Ok(buffer)
}
