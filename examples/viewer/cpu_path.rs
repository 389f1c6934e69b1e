//! The viewer's CPU path: a thread of its own renders each picture band by band
//! (`cpu::render_bands`), off the UI thread, and hands the bands back as they are done; a
//! newer picture stops an older one at its next band.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;

use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::scene::{Camera, Lighting, Region, RenderSettings};

/// The rows of a band of the full-resolution picture: on two cores the showcase's take
/// about 40 ms at 700 pixels wide, so the picture fills in a band a frame or two.
pub const BAND_ROWS: u32 = 16;

/// Which of the viewport's pictures a job draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Picture {
    /// The moving view's, at the budget's scale, in one band.
    Low,
    /// The full resolution, band by band.
    Full,
}

/// A picture to render: `settings` at its size.
pub struct Job {
    pub tape: Arc<Tape>,
    pub camera: Camera,
    pub lighting: Lighting,
    pub settings: RenderSettings,
    pub picture: Picture,
}

impl Job {
    /// The picture of `size` pixels of the view, in the quality of `settings`.
    pub fn new(
        tape: &Arc<Tape>,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
        size: [u32; 2],
        picture: Picture,
    ) -> Job {
        let settings = RenderSettings { width: size[0], height: size[1], ..*settings };
        Job { tape: Arc::clone(tape), camera: *camera, lighting: lighting.clone(), settings, picture }
    }
}

/// One band of a job's picture, or why the job failed.
pub struct Band {
    pub generation: u64,
    pub picture: Picture,
    pub result: sdfmarch::Result<(Region, Frame)>,
}

/// The thread, and the channels to and from it.
pub struct CpuPath {
    jobs: Option<mpsc::Sender<(u64, Job)>>,
    bands: mpsc::Receiver<Band>,
    /// The newest job's generation: the thread stops any older job at its next band.
    newest: Arc<AtomicU64>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl CpuPath {
    /// Starts the thread.
    pub fn new() -> CpuPath {
        let (jobs, inbox) = mpsc::channel::<(u64, Job)>();
        let (outbox, bands) = mpsc::channel();
        let newest = Arc::new(AtomicU64::new(0));
        let current = Arc::clone(&newest);
        let thread = std::thread::spawn(move || {
            while let Ok(mut next) = inbox.recv() {
                // Only the newest of the jobs waiting is worth drawing.
                while let Ok(newer) = inbox.try_recv() {
                    next = newer;
                }
                let (generation, job) = next;
                let rows = if job.picture == Picture::Low { job.settings.height } else { BAND_ROWS };
                let send = |result: sdfmarch::Result<(Region, Frame)>| {
                    outbox.send(Band { generation, picture: job.picture, result }).is_ok()
                };
                let drawn = sdfmarch::cpu::render_bands::<f32>(
                    &job.tape,
                    &job.camera,
                    &job.lighting,
                    &job.settings,
                    rows,
                    |region, frame| send(Ok((region, frame))) && current.load(Ordering::Relaxed) == generation,
                );
                if let Err(e) = drawn {
                    send(Err(e));
                }
            }
        });
        CpuPath { jobs: Some(jobs), bands, newest, thread: Some(thread) }
    }

    /// Queues `job`, which supersedes any job before it; its generation, which its bands
    /// carry.
    pub fn submit(&mut self, job: Job) -> u64 {
        let generation = self.newest.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(jobs) = &self.jobs {
            // The thread ends only when this end is dropped.
            let _ = jobs.send((generation, job));
        }
        generation
    }

    /// The bands done since the last call, in order.
    pub fn done(&self) -> Vec<Band> {
        self.bands.try_iter().collect()
    }
}

impl Drop for CpuPath {
    /// Stops the job under way at its next band, and waits for the thread.
    fn drop(&mut self) {
        self.newest.fetch_add(1, Ordering::Relaxed);
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
