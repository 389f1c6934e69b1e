//! GPU time of a dispatch, from timestamp queries where the device has them, read back
//! without stalling: each dispatch's two timestamps are copied into a readback buffer of
//! its own, which wgpu maps once the caller's submission completes.

use std::sync::{Arc, Mutex};

/// The most dispatches whose timestamps can be in flight at once; a dispatch beyond them
/// is not timed.
const MAX_IN_FLIGHT: usize = 4;

/// Two timestamps around the trace pass (compute or render), resolved into a small pool of readback buffers.
pub(super) struct Timer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    slots: Vec<Slot>,
    period_ns: f64,
    /// How many dispatches have been timed, to order the slots.
    issued: u64,
    /// The newest completed dispatch's time: its number and milliseconds.
    last: Option<(u64, f64)>,
}

/// One readback buffer and where its mapping stands.
struct Slot {
    buffer: wgpu::Buffer,
    state: Arc<Mutex<State>>,
    /// Which dispatch it holds.
    number: u64,
}

#[derive(Clone, Copy, PartialEq)]
enum State {
    Free,
    /// Recorded into an encoder, mapped when that encoder's submission completes.
    Pending,
    /// The mapping finished (`true`) or failed (`false`).
    Mapped(bool),
}

impl Timer {
    /// A timer, or `None` where the device lacks `Features::TIMESTAMP_QUERY`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Timer> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        Some(Timer {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("sdfmarch timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: buffer(
                device,
                "sdfmarch resolve",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            slots: Vec::new(),
            period_ns: queue.get_timestamp_period() as f64,
            issued: 0,
            last: None,
        })
    }

    /// A free readback slot for the next dispatch, reading any that have completed first;
    /// `None` if [`MAX_IN_FLIGHT`] are in flight.
    pub fn acquire(&mut self, device: &wgpu::Device) -> Option<usize> {
        self.collect();
        let free = self.slots.iter().position(|s| *lock(&s.state) == State::Free);
        free.or_else(|| {
            (self.slots.len() < MAX_IN_FLIGHT).then(|| {
                let usage = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
                let buffer = buffer(device, "sdfmarch timestamps", usage);
                self.slots.push(Slot { buffer, state: Arc::new(Mutex::new(State::Free)), number: 0 });
                self.slots.len() - 1
            })
        })
    }

    /// Where a pass writes its timestamps in [`Timer::queries`]: at its beginning and at
    /// its end.
    pub const WRITES: [Option<u32>; 2] = [Some(0), Some(1)];

    /// The query set a pass writes its timestamps into.
    pub fn queries(&self) -> &wgpu::QuerySet {
        &self.queries
    }

    /// Records the copy of the timestamps into `slot`, which wgpu maps once the encoder's
    /// submission completes.
    pub fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder, slot: usize) {
        self.issued += 1;
        let s = &mut self.slots[slot];
        s.number = self.issued;
        *lock(&s.state) = State::Pending;
        encoder.resolve_query_set(&self.queries, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &s.buffer, 0, 16);
        let state = Arc::clone(&s.state);
        encoder.map_buffer_on_submit(&s.buffer, wgpu::MapMode::Read, .., move |r| {
            *lock(&state) = State::Mapped(r.is_ok());
        });
    }

    /// How many dispatches have been timed so far; each is numbered by the count after it.
    pub fn issued(&self) -> u64 {
        self.issued
    }

    /// The newest dispatch whose timestamps have come back, its number and milliseconds,
    /// reading every slot whose mapping has finished.
    pub fn collect(&mut self) -> Option<(u64, f64)> {
        for s in &mut self.slots {
            let mut state = lock(&s.state);
            match *state {
                State::Mapped(ok) => {
                    let view = if ok { s.buffer.slice(..).get_mapped_range().ok() } else { None };
                    if let Some(view) = view {
                        let stamps: [u64; 2] = bytemuck::pod_read_unaligned(&view);
                        drop(view);
                        let ms = stamps[1].saturating_sub(stamps[0]) as f64 * self.period_ns / 1e6;
                        if self.last.is_none_or(|(n, _)| n < s.number) {
                            self.last = Some((s.number, ms));
                        }
                    }
                    s.buffer.unmap();
                    *state = State::Free;
                }
                // An encoder dropped unsubmitted drops its callback, the state's other owner.
                State::Pending if Arc::strong_count(&s.state) == 1 => *state = State::Free,
                _ => {}
            }
        }
        self.last
    }
}

fn buffer(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: 16, usage, mapped_at_creation: false })
}

/// A slot's state: plain data, so a lock a panicking thread left poisoned still holds a
/// state to read.
fn lock(state: &Mutex<State>) -> std::sync::MutexGuard<'_, State> {
    state.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
