//! A scene on the device: the uploaded tape, the copy in the storage buffer rebased to an
//! origin near the eye, and what its pipeline is keyed on.

use std::sync::Arc;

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
    /// The bytes the buffer holds from its start.
    packed: Vec<u8>,
    /// Bytes the last write wrote into the buffer.
    pub written: u64,
    /// The kernel kind chosen when the tape was uploaded.
    pub kind: KernelKind,
    /// The kernel key, before the per-render choice of unrolling and shading.
    pub key: KernelKey,
    /// Loop iterations of one evaluation over every object at most, culled or not.
    pub loop_iterations: u64,
    /// Per object, the loop iterations of its evaluation at most.
    pub object_iterations: Vec<u64>,
    /// A token that each encode reading `buffer` holds until its work completes (or its
    /// encoder is dropped): a rebase while any holds it writes a new buffer, so that each
    /// reads the tape it was encoded with.
    pub readers: Arc<()>,
}

impl Uploaded {
    /// Uploads `tape` rebased to `origin`, for kernels of `kind`, into the buffer of
    /// `last` where that is large enough (writing only what changed), else into a new one.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        tape: Tape,
        origin: DVec3,
        kind: KernelKind,
        last: Option<&Uploaded>,
    ) -> Result<Uploaded> {
        let rebased = tape.rebased(origin);
        let key = KernelKey::for_tape(&rebased, kind, 1)?;
        let (buffer, packed, written) = write(device, queue, &rebased, last.map(|l| (&l.buffer, &l.packed[..])))?;
        // An object's evaluation: its turn of the object loop, its instructions and their
        // chains' steps (no cell's are more) and the descent to its cell.
        let object_iterations: Vec<u64> = tape
            .objects
            .iter()
            .map(|o| 1 + tape.loop_turns(o.start..o.end) + if o.has_cells() { CELL_DEPTH as u64 + 1 } else { 0 })
            .collect();
        // A walk of the objects' hierarchy adds a turn of its loop per node and object.
        let walk = match tape.bvh.used(tape.objects.len()) {
            true => (tape.bvh.nodes.len() + tape.objects.len() + 1) as u64,
            false => 0,
        };
        let loop_iterations =
            (tape.loop_turns(0..tape.len() as u32) + 1).max(object_iterations.iter().sum::<u64>() + walk);
        // A new buffer has no readers yet; the last one's keeps its own.
        let readers = match last {
            Some(l) if l.buffer == buffer => Arc::clone(&l.readers),
            _ => Arc::default(),
        };
        Ok(Uploaded {
            tape,
            rebased,
            origin,
            buffer,
            packed,
            written,
            kind,
            key,
            loop_iterations,
            object_iterations,
            readers,
        })
    }

    /// Records that the work of `encoder` reads the buffer, until it completes.
    pub fn read_by(&self, encoder: &mut wgpu::CommandEncoder) {
        let token = Arc::clone(&self.readers);
        encoder.on_submitted_work_done(move || drop(token));
    }

    /// Makes the buffer hold the tape rebased to `origin`, a new buffer where encoded work
    /// still reads this one; on an error it is unchanged.
    pub fn rebase(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, origin: DVec3) -> Result<()> {
        if self.origin == origin {
            return Ok(());
        }
        let rebased = self.tape.rebased(origin);
        let key = KernelKey::for_tape(&rebased, self.kind, 1)?;
        // Work encoded with the buffer as it is keeps it: the rebase goes to a new one.
        let free = Arc::strong_count(&self.readers) == 1;
        let (buffer, packed, written) =
            write(device, queue, &rebased, free.then_some((&self.buffer, &self.packed[..])))?;
        if buffer != self.buffer {
            self.readers = Arc::default();
        }
        (self.rebased, self.origin, self.key, self.buffer) = (rebased, origin, key, buffer);
        (self.packed, self.written) = (packed, written);
        Ok(())
    }
}

/// Packs `tape` into the buffer of `reuse`, which holds the bytes given beside it, where
/// it fits, writing only the words that differ ([`changed_runs`]); else into a new buffer.
/// Checks the size against the device's limits first, so a failure leaves `reuse` as it
/// was. Returns the buffer, the bytes it now holds and how many were written.
fn write(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    tape: &Tape,
    reuse: Option<(&wgpu::Buffer, &[u8])>,
) -> Result<(wgpu::Buffer, Vec<u8>, u64)> {
    let packed = PackedTape::pack(tape)?.bytes;
    let size = packed.len() as u64;
    let limits = device.limits();
    for (what, limit) in [
        ("the tape's size in bytes", limits.max_storage_buffer_binding_size),
        ("the tape's buffer size in bytes", limits.max_buffer_size),
    ] {
        if size > limit {
            return Err(GpuError::DeviceLimit { what, value: size, limit }.into());
        }
    }
    if let Some((buffer, old)) = reuse
        && buffer.size() >= size
    {
        let mut written = 0;
        // On a lost device the buffer is invalid, and writing it is an error, not a panic
        // in wgpu's handler.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        for run in changed_runs(old, &packed) {
            let bytes = &packed[run.start * 4..run.end * 4];
            queue.write_buffer(buffer, run.start as u64 * 4, bytes);
            written += bytes.len() as u64;
        }
        block_on_scope(scope)?;
        return Ok((buffer.clone(), packed, written));
    }
    let buffer = {
        let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfmarch tape"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        block_on_scope(scope)?;
        buffer
    };
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    queue.write_buffer(&buffer, 0, &packed);
    block_on_scope(scope)?;
    Ok((buffer, packed, size))
}

/// Unchanged words between two changed ones up to which one write covers both: a write
/// costs a call and a staging copy, so short gaps go with their neighbours.
const MERGE_GAP: usize = 16;

/// The runs of 4-byte words (as word ranges) where `new` differs from `old` or lies past
/// its end, gaps under [`MERGE_GAP`] words merged into their runs. `new` is a whole
/// number of words, as a packed tape is.
fn changed_runs(old: &[u8], new: &[u8]) -> Vec<std::ops::Range<usize>> {
    let differs = |w: usize| old.get(w * 4..w * 4 + 4) != Some(&new[w * 4..w * 4 + 4]);
    let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
    for w in (0..new.len() / 4).filter(|&w| differs(w)) {
        match runs.last_mut() {
            Some(run) if w - run.end < MERGE_GAP => run.end = w + 1,
            _ => runs.push(w..w + 1),
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::{MERGE_GAP, changed_runs};

    /// The runs cover every word that differs or is new, and leave out every stretch of
    /// `MERGE_GAP` unchanged words: checked word by word against random edits.
    #[test]
    fn changed_runs_cover_the_changes_and_skip_long_stretches() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..200 {
            let old: Vec<u8> = (0..4 * (next() % 300) as usize).map(|_| next() as u8).collect();
            let mut new = old.clone();
            new.resize(old.len() + 4 * (next() % 40) as usize, 7);
            new.truncate(4 * (next() as usize % (new.len() / 4 + 1)));
            for _ in 0..next() % 6 {
                if !new.is_empty() {
                    let at = next() as usize % new.len();
                    new[at] ^= 1 + (next() % 255) as u8;
                }
            }
            let runs = changed_runs(&old, &new);
            let covered = |w: usize| runs.iter().any(|r| r.contains(&w));
            for w in 0..new.len() / 4 {
                if old.get(w * 4..w * 4 + 4) != Some(&new[w * 4..w * 4 + 4]) {
                    assert!(covered(w), "word {w} changed but is not written");
                }
            }
            for pair in runs.windows(2) {
                assert!(pair[1].start - pair[0].end >= MERGE_GAP, "{pair:?}: a short gap is not merged");
            }
            let same_old = |w: usize| old.get(w * 4..w * 4 + 4) == Some(&new[w * 4..w * 4 + 4]);
            for r in &runs {
                assert!(!same_old(r.start) && !same_old(r.end - 1), "{r:?} starts or ends on an unchanged word");
                let mut stretch = 0;
                for w in r.clone() {
                    stretch = if same_old(w) { stretch + 1 } else { 0 };
                    assert!(stretch < MERGE_GAP, "{r:?} writes {stretch} unchanged words in a row");
                }
            }
        }
    }
}
