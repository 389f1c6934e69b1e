//! The viewer's picture: while the view moves, the renderer's targets at a resolution that
//! fits the frame budget; once it stops, the panel's full resolution, drawn band by band
//! (`Renderer::encode_region`) over as many frames as that takes, so that the window
//! answers input throughout. The GPU path submits and goes on: one submission at a time
//! is in flight, and the frame after it completes takes its rows and times it. On the
//! CPU path (`cpu_path`) a thread of its own draws both, band by band, and each band is
//! written into the same targets as it comes. Both pictures are registered with egui as
//! native textures, with the false-colour views drawn from them; egui's own submission
//! follows the viewer's on the one queue, so it draws a picture once it is done.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use sdfmarch::compile::Tape;

use eframe::egui;
use eframe::egui_wgpu;
use sdfmarch::gpu::{RenderTargets, Renderer};
use sdfmarch::scene::{Camera, Lighting, RenderSettings};
use sdfmarch::wgpu;

use super::colormap::{ColorMap, Quantity};
use super::cpu_path::{CpuPath, Job, Picture};
use super::planes::Planes;
use super::prebuild::Prebuilds;

/// How long a frame may take while the view moves, or a frame of the refinement, in
/// milliseconds.
pub const FRAME_BUDGET_MS: f64 = 50.0;
/// The smallest scale a moving view renders at.
const MIN_SCALE: f32 = 1.0 / 16.0;
/// On the CPU path the moving view's picture is drawn off the UI thread, so it may take
/// this many frame budgets: the picture lags the view by that much at most, for twice the
/// resolution.
const CPU_BUDGETS: f64 = 4.0;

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

impl ViewMode {
    /// Whether the view reads the surface plane.
    pub fn needs_surface(self) -> bool {
        matches!(self, ViewMode::Mapped(q) if q.needs_surface())
    }
}

/// The per-pixel counters of the last full-resolution frame.
#[derive(Clone, Copy, Debug)]
pub struct Counters {
    pub hits: u64,
    pub steps_per_pixel: f64,
    pub evals_per_pixel: f64,
    /// The shadow rays' steps per pixel.
    pub shadow_steps_per_pixel: f64,
    /// Tape instructions per pixel after the hit: normal, material, occlusion and shadows.
    pub shading_evals_per_pixel: f64,
}

impl Counters {
    /// The counters of `n` pixels, `hits` of them hits, whose [`sdfmarch::Counter`]s sum
    /// to `sums`.
    fn of(hits: u64, sums: [u64; 4], n: f64) -> Counters {
        let [steps, evals, shadow_steps, shading_evals] = sums.map(|s| s as f64 / n.max(1.0));
        Counters {
            hits,
            steps_per_pixel: steps,
            evals_per_pixel: evals,
            shadow_steps_per_pixel: shadow_steps,
            shading_evals_per_pixel: shading_evals,
        }
    }
}

/// A picture the CPU path is drawing: its job's generation, and the view it is for.
#[derive(Clone, Copy)]
struct Pending {
    generation: u64,
    view: (ViewMode, f32, f32),
}

/// The GPU path's submission under way: what it draws, since when, and whether the
/// queue has finished it.
struct Flight {
    done: Arc<AtomicBool>,
    start: Instant,
    pixels: u64,
    /// The refinement's generation it was submitted in ([`Viewport::restart`]).
    generation: u64,
    /// The rows of the refinement's band it draws; none for the moving view's picture.
    band_rows: Option<u32>,
}

/// The picture and what it cost.
pub struct Viewport {
    device: wgpu::Device,
    queue: wgpu::Queue,
    egui: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    colormap: ColorMap,
    /// The moving view's picture, at the budget's scale.
    low: Option<Planes>,
    /// The full-resolution picture, of which the first `rows` rows show the current view.
    full: Option<Planes>,
    rows: u32,
    /// The GPU (or wall) milliseconds the refinement's bands have taken so far.
    refine_ms: f64,
    /// How long the refinement may take per frame, in milliseconds: the frame budget (the
    /// tests, which wait for the whole picture, give it more).
    pub refine_budget_ms: f64,
    /// The scale of what is shown, and its size in pixels.
    pub scale: f32,
    pub size: [u32; 2],
    /// Milliseconds per million pixels, from the last frame.
    ms_per_megapixel: Option<f64>,
    /// The last picture's time in milliseconds, and whether it is GPU time (timestamps)
    /// or wall time around the submissions.
    pub frame_ms: Option<(f64, bool)>,
    pub counters: Option<Counters>,
    /// The CPU path, where the viewport draws on it, and the pictures it is drawing.
    cpu: Option<CpuPath>,
    low_pending: Option<Pending>,
    full_pending: Option<Pending>,
    /// The hits and the summed counters of the full picture's bands so far.
    band_counts: (u64, [u64; 4]),
    /// The full picture's depth, once read back (GPU) or as its bands come (CPU).
    depth: Option<Vec<f32>>,
    /// How many full pictures have been finished: a new number, a new picture.
    pub pictures: u64,
    /// The GPU path's submission in flight, and the refinement's generation.
    flight: Option<Flight>,
    generation: u64,
    /// The targets of the last band, which the next band of its size draws into.
    band: Option<RenderTargets>,
    /// Whether the GPU path waits for each submission, and builds its pipelines on this
    /// thread (the tests, which look at whole pictures, do; the viewer never does).
    pub wait_for_device: bool,
    prebuilds: Prebuilds,
}

impl Viewport {
    pub fn new(state: &egui_wgpu::RenderState) -> Viewport {
        Viewport {
            device: state.device.clone(),
            queue: state.queue.clone(),
            egui: Arc::clone(&state.renderer),
            colormap: ColorMap::new(&state.device, &state.queue),
            low: None,
            full: None,
            rows: 0,
            refine_ms: 0.0,
            refine_budget_ms: FRAME_BUDGET_MS,
            scale: 1.0,
            size: [0, 0],
            ms_per_megapixel: None,
            frame_ms: None,
            counters: None,
            cpu: None,
            low_pending: None,
            full_pending: None,
            band_counts: (0, [0; 4]),
            depth: None,
            pictures: 0,
            flight: None,
            generation: 0,
            band: None,
            wait_for_device: false,
            prebuilds: Prebuilds::default(),
        }
    }

    /// Draws on the CPU path, or on the GPU's; either way the next picture starts anew.
    pub fn set_cpu_path(&mut self, on: bool) {
        if on != self.cpu.is_some() {
            self.cpu = on.then(CpuPath::new);
            (self.low_pending, self.ms_per_megapixel) = (None, None);
            self.restart();
        }
    }

    /// Whether it draws on the CPU path.
    pub fn on_cpu_path(&self) -> bool {
        self.cpu.is_some()
    }

    /// Whether a picture is under way, which [`Viewport::poll`] will show: on the CPU
    /// path's thread, or in flight on the GPU.
    pub fn busy(&self) -> bool {
        self.low_pending.is_some() || self.full_pending.is_some() || self.flight.is_some()
    }

    /// The scale that fits a frame of `full` pixels into the budget, a power of `sqrt 2`.
    pub fn budget_scale(&self, full: [u32; 2]) -> f32 {
        let Some(rate) = self.ms_per_megapixel else { return 0.25 };
        let ms = rate * full[0] as f64 * full[1] as f64 * 1e-6;
        let budget = if self.cpu.is_some() { CPU_BUDGETS * FRAME_BUDGET_MS } else { FRAME_BUDGET_MS };
        let fit = (budget / ms).sqrt() as f32;
        let steps = (fit.max(MIN_SCALE).log2() * 2.0).floor();
        (steps * 0.5).exp2().clamp(MIN_SCALE, 1.0)
    }

    /// Lands the pipelines built ahead, and on the GPU path starts those the views lack
    /// for `lighting` and `settings` ([`prebuild`](super::prebuild)); returns whether the
    /// one `mode`'s targets need is ready to draw with.
    pub fn prepare(
        &mut self,
        renderer: &mut Renderer,
        lighting: &Lighting,
        settings: &RenderSettings,
        mode: ViewMode,
    ) -> sdfmarch::Result<bool> {
        self.prebuilds.land(renderer)?;
        if self.cpu.is_some() {
            return Ok(true);
        }
        self.prebuilds.start(renderer, lighting, settings, self.wait_for_device)?;
        Ok(!self.prebuilds.building(mode.needs_surface()))
    }

    /// Whether the full-resolution picture is whole and shown.
    pub fn is_refined(&self) -> bool {
        self.full.as_ref().is_some_and(|p| self.rows == p.size()[1])
    }

    /// Starts the refinement over, for a view that changed without moving: a band in
    /// flight no longer counts.
    pub fn restart(&mut self) {
        (self.rows, self.refine_ms, self.full_pending) = (0, 0.0, None);
        self.generation += 1;
    }

    /// While the full-resolution picture is under way, the fraction of its rows drawn.
    pub fn progress(&self) -> Option<f32> {
        let full = self.full.as_ref().filter(|_| self.rows > 0 && !self.is_refined())?;
        Some(self.rows as f32 / full.size()[1] as f32)
    }

    /// The picture to draw for `mode`, if anything has been rendered: the full one once
    /// whole, else the moving view's.
    pub fn texture(&self, mode: ViewMode) -> Option<egui::TextureId> {
        let shown = if self.is_refined() { self.full.as_ref() } else { self.low.as_ref() };
        shown.map(|p| p.texture(mode))
    }

    /// While the refinement is under way, its picture and the fraction of it, from the
    /// top, that shows the current view.
    pub fn partial(&self, mode: ViewMode) -> Option<(egui::TextureId, f32)> {
        let full = self.full.as_ref().filter(|_| self.rows > 0 && !self.is_refined())?;
        Some((full.texture(mode), self.rows as f32 / full.size()[1] as f32))
    }

    /// Renders at `scale` of `full` pixels, then the false colours of `mode`, and returns
    /// whether it took the picture: on the GPU path not while a submission is in flight,
    /// so that submissions do not queue up behind a slow one (the caller asks again next
    /// frame). The time it takes sets the next moving frame's scale. The refinement
    /// starts over.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        renderer: &mut Renderer,
        tape: &Arc<Tape>,
        full: [u32; 2],
        scale: f32,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
        view: (ViewMode, f32, f32),
    ) -> sdfmarch::Result<bool> {
        self.restart();
        if self.cpu.is_none() && self.flight.is_some() {
            return Ok(false);
        }
        let size = scaled(full, scale);
        let old = self.low.take();
        let planes = self.planes(old, size)?;
        let planes = self.low.insert(planes);
        // The CPU path's frames always carry normals and materials.
        planes.surface_drawn = self.cpu.is_some() || view.0.needs_surface();
        let (targets, mapped) = (planes.targets(view.0).clone(), planes.mapped.clone());
        (self.scale, self.size, self.counters) = (scale, size, None);
        if let Some(cpu) = &mut self.cpu {
            let job = Job::new(tape, camera, lighting, settings, size, Picture::Low);
            self.low_pending = Some(Pending { generation: cpu.submit(job), view });
            return Ok(true);
        }
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer") });
        renderer.encode(&mut encoder, &targets, camera, lighting, settings)?;
        if let ViewMode::Mapped(q) = view.0 {
            self.colormap_pass(&mut encoder, &targets, &mapped, (q, view.1, view.2));
        }
        self.submit(renderer, encoder, size, None)?;
        Ok(true)
    }

    /// Submits `encoder`, which draws `size` pixels (the refinement's band of `band_rows`
    /// rows, or the moving view's picture), as the flight; waits for it only where
    /// [`Viewport::wait_for_device`] says so.
    fn submit(
        &mut self,
        renderer: &mut Renderer,
        encoder: wgpu::CommandEncoder,
        size: [u32; 2],
        band_rows: Option<u32>,
    ) -> sdfmarch::Result<()> {
        let done = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&done);
        self.queue.submit([encoder.finish()]);
        self.queue.on_submitted_work_done(move || flag.store(true, Ordering::Release));
        let pixels = size[0] as u64 * size[1] as u64;
        self.flight = Some(Flight { done, start: Instant::now(), pixels, generation: self.generation, band_rows });
        if self.wait_for_device {
            wait(&self.device)?;
            self.poll(renderer)?;
        }
        Ok(())
    }

    /// Takes the GPU path's flight once the queue has finished it: times it, and adds its
    /// band's rows to the refinement (unless it started over since), reading the whole
    /// picture's counters and depth back once the last is in (the GPU is idle then, so
    /// that waits for a copy alone).
    fn land(&mut self, renderer: &mut Renderer) -> sdfmarch::Result<()> {
        let Some(flight) = self.flight.take_if(|f| f.done.load(Ordering::Acquire)) else { return Ok(()) };
        let wall = flight.start.elapsed().as_secs_f64() * 1e3;
        let gpu = renderer.last_gpu_ms();
        let ms = gpu.unwrap_or(wall);
        self.ms_per_megapixel = Some(ms / (flight.pixels as f64 * 1e-6).max(1e-6));
        let Some(rows) = flight.band_rows else {
            self.frame_ms = Some((ms, gpu.is_some()));
            return Ok(());
        };
        if flight.generation != self.generation {
            return Ok(());
        }
        (self.rows, self.refine_ms) = (self.rows + rows, self.refine_ms + ms);
        if self.is_refined() {
            self.frame_ms = Some((self.refine_ms, gpu.is_some()));
            self.scale = 1.0;
            self.size = self.full.as_ref().map_or(self.size, Planes::size);
            let (counters, depth) = self.count(renderer)?;
            (self.counters, self.depth, self.pictures) = (Some(counters), Some(depth), self.pictures + 1);
        }
        Ok(())
    }

    /// Draws the next band of the full-resolution picture of `full` pixels, of as many
    /// rows as the refinement's budget allows (one at least), with its false colours;
    /// on the GPU path, once no submission is in flight. [`Viewport::poll`] takes the
    /// band once it is done, and the whole picture once the last is in.
    #[allow(clippy::too_many_arguments)]
    pub fn refine(
        &mut self,
        renderer: &mut Renderer,
        tape: &Arc<Tape>,
        full: [u32; 2],
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
        view: (ViewMode, f32, f32),
    ) -> sdfmarch::Result<()> {
        let planes = match self.full.take() {
            Some(planes) if planes.size() == full => planes,
            old => {
                self.restart();
                self.planes(old, full)?
            }
        };
        let planes = self.full.insert(planes);
        if self.rows == 0 {
            planes.surface_drawn = self.cpu.is_some() || view.0.needs_surface();
        }
        let (targets, mapped) = (planes.targets(view.0).clone(), planes.mapped.clone());
        let refined = self.is_refined();
        if let Some(cpu) = &mut self.cpu {
            if self.full_pending.is_none() && !refined {
                let job = Job::new(tape, camera, lighting, settings, full, Picture::Full);
                self.full_pending = Some(Pending { generation: cpu.submit(job), view });
            }
            return self.poll(renderer);
        }
        if self.flight.is_some() || refined {
            return Ok(());
        }
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer") });
        let rows = self.band(renderer, &mut encoder, &targets, camera, lighting, settings)?;
        if let ViewMode::Mapped(q) = view.0 {
            self.colormap_pass(&mut encoder, &targets, &mapped, (q, view.1, view.2));
        }
        self.submit(renderer, encoder, [full[0], rows], Some(rows))
    }

    /// Records the refinement's next band into `encoder`: as many rows as the budget
    /// allows, rounded down to a power of two so that the next band of that size reuses
    /// its targets (the last band takes what is left), drawn and copied into `full`, the
    /// full-resolution targets. Returns the band's rows.
    fn band(
        &mut self,
        renderer: &mut Renderer,
        encoder: &mut wgpu::CommandEncoder,
        full: &RenderTargets,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> sdfmarch::Result<u32> {
        let (w, h) = (full.width(), full.height());
        let image = RenderSettings { width: w, height: h, ..*settings };
        let ms_per_row = self.ms_per_megapixel.unwrap_or(1e3) * w as f64 * 1e-6;
        let fit = (self.refine_budget_ms / ms_per_row.max(1e-9)).clamp(1.0, h as f64) as u32;
        let rows = (1 << fit.ilog2()).min(h - self.rows);
        let surface = full.surface().is_some();
        let fits = |b: &RenderTargets| [b.width(), b.height()] == [w, rows] && b.surface().is_some() == surface;
        let band = match self.band.take().filter(fits) {
            Some(band) => band,
            None if surface => RenderTargets::new(&self.device, w, rows)?.with_surface(),
            None => RenderTargets::new(&self.device, w, rows)?,
        };
        renderer.encode_region(encoder, &band, [0, self.rows], camera, lighting, &image)?;
        let planes = [
            (Some(band.color()), Some(full.color())),
            (band.depth(), full.depth()),
            (band.counts(), full.counts()),
            (band.surface(), full.surface()),
        ];
        for (from, to) in planes {
            if let (Some(from), Some(to)) = (from, to) {
                let origin = wgpu::Origin3d { x: 0, y: self.rows, z: 0 };
                encoder.copy_texture_to_texture(
                    from.as_image_copy(),
                    wgpu::TexelCopyTextureInfo { origin, ..to.as_image_copy() },
                    from.size(),
                );
            }
        }
        self.band = Some(band);
        Ok(rows)
    }

    /// Shows `view` from the pictures drawn so far, where they hold what it reads (the
    /// surface plane, for the normal and material views): their false colours again, and
    /// no new render, so that a view switch keeps the refinement. Returns whether it
    /// could; where not, the caller starts the picture again.
    pub fn recolor(&mut self, view: (ViewMode, f32, f32)) -> bool {
        let readable = |p: &Option<Planes>| p.as_ref().is_none_or(|p| !view.0.needs_surface() || p.surface_drawn);
        if !readable(&self.low) || !readable(&self.full) {
            return false;
        }
        if let ViewMode::Mapped(q) = view.0 {
            let pictures: Vec<_> = [self.low.as_mut(), self.full.as_mut()]
                .into_iter()
                .flatten()
                .map(|planes| (planes.targets(view.0).clone(), planes.mapped.clone()))
                .collect();
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for (targets, mapped) in &pictures {
                self.colormap_pass(&mut encoder, targets, mapped, (q, view.1, view.2));
            }
            self.queue.submit([encoder.finish()]);
        }
        for pending in [&mut self.low_pending, &mut self.full_pending].into_iter().flatten() {
            pending.view = view;
        }
        true
    }

    /// Takes what has finished: on the GPU path the submission in flight, once done
    /// (polling the device without waiting); on the CPU path the bands its thread has
    /// drawn, written into their pictures' targets with their false colours, the moving
    /// view's picture at once, the full one band by band until it is whole, when its
    /// counters are read. Bands of pictures since superseded are dropped.
    pub fn poll(&mut self, renderer: &mut Renderer) -> sdfmarch::Result<()> {
        if self.flight.is_some() {
            self.device.poll(wgpu::PollType::Poll).map_err(sdfmarch::GpuError::Poll)?;
            self.land(renderer)?;
        }
        let Some(cpu) = &self.cpu else { return Ok(()) };
        for band in cpu.done() {
            let is = |p: Option<Pending>| p.filter(|p| p.generation == band.generation);
            let pending = match band.picture {
                Picture::Low => is(self.low_pending),
                Picture::Full => is(self.full_pending),
            };
            let Some(pending) = pending else { continue };
            let (region, frame) = match band.result {
                Ok(done) => done,
                Err(e) => {
                    (self.low_pending, self.full_pending) = (None, None);
                    return Err(e);
                }
            };
            let planes = match band.picture {
                Picture::Low => self.low.as_mut(),
                Picture::Full => self.full.as_mut(),
            };
            let Some(planes) = planes else { continue };
            // Every plane, so that any view shows from it (`Viewport::recolor`).
            let (targets, mapped) = (planes.surfaced().clone(), planes.mapped.clone());
            targets.write(&self.queue, &frame, [region.x, region.y])?;
            if let ViewMode::Mapped(q) = pending.view.0 {
                let mut encoder = self.device.create_command_encoder(&Default::default());
                self.colormap_pass(&mut encoder, &targets, &mapped, (q, pending.view.1, pending.view.2));
                self.queue.submit([encoder.finish()]);
            }
            let ms = frame.stats.wall_ms;
            self.ms_per_megapixel = Some(ms / (frame.width as f64 * frame.height as f64 * 1e-6).max(1e-6));
            match band.picture {
                Picture::Low => (self.frame_ms, self.low_pending) = (Some((ms, false)), None),
                Picture::Full => {
                    let width = frame.width as usize;
                    if region.y == 0 {
                        self.band_counts = (0, [0; 4]);
                        self.depth = Some(vec![f32::INFINITY; width * planes_height(&self.full)]);
                    }
                    if let Some(depth) = &mut self.depth {
                        let at = region.y as usize * width;
                        depth[at..at + frame.depth.len()].copy_from_slice(&frame.depth);
                    }
                    let hits = frame.depth.iter().filter(|d| d.is_finite()).count() as u64;
                    let sums = sums(&frame.counts);
                    let (h, c) = &mut self.band_counts;
                    *h += hits;
                    (0..4).for_each(|k| c[k] += sums[k]);
                    (self.rows, self.refine_ms) = (region.y + region.height, self.refine_ms + ms);
                    if self.is_refined() {
                        // A moving view's picture not yet in was passed over for this one.
                        (self.frame_ms, self.full_pending, self.low_pending) =
                            (Some((self.refine_ms, false)), None, None);
                        (self.scale, self.size) = (1.0, [targets.width(), targets.height()]);
                        let n = targets.width() as f64 * targets.height() as f64;
                        let (hits, sums) = self.band_counts;
                        self.counters = Some(Counters::of(hits, sums, n));
                        self.pictures += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// Records the false colours of `targets` for `view` into `out`.
    fn colormap_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &RenderTargets,
        out: &wgpu::Texture,
        view: (Quantity, f32, f32),
    ) {
        let (Some(depth), Some(counts)) = (targets.depth(), targets.counts()) else {
            unreachable!("the targets have planes")
        };
        self.colormap.encode(&self.device, &self.queue, encoder, (depth, counts, targets.surface()), out, view);
    }

    /// The counters and the depth of the full-resolution targets, read back.
    fn count(&self, renderer: &Renderer) -> sdfmarch::Result<(Counters, Vec<f32>)> {
        let planes = self.full.as_ref().expect("a frame was refined");
        let back = renderer.read_targets(&planes.targets)?;
        let hits = back.depth.iter().filter(|d| d.is_finite()).count() as u64;
        let counters = Counters::of(hits, sums(&back.counts), back.counts.len() as f64);
        Ok((counters, back.depth))
    }

    /// The depth of the full-resolution picture, row by row, once it is whole.
    pub fn depth(&self) -> Option<&[f32]> {
        self.depth.as_deref().filter(|_| self.is_refined())
    }

    /// What the viewport shows in `mode`, as an image: the last picture's shading or its
    /// false colours.
    pub fn screenshot(&self, mode: ViewMode) -> Result<sdfmarch::image::RgbaImage, String> {
        let shown = if self.is_refined() { self.full.as_ref() } else { self.low.as_ref() };
        shown.ok_or("nothing rendered yet")?.read(&self.device, &self.queue, mode)
    }

    /// Planes of `size` pixels, registered with egui: `old` itself if it has that size,
    /// else new textures under `old`'s ids.
    fn planes(&self, old: Option<Planes>, size: [u32; 2]) -> sdfmarch::Result<Planes> {
        Planes::new(&self.device, &self.egui, old, size)
    }
}

/// The height of `planes`, 0 where there are none.
fn planes_height(planes: &Option<Planes>) -> usize {
    planes.as_ref().map_or(0, |p| p.size()[1] as usize)
}

/// Each counter of `counts`, summed.
fn sums(counts: &[[u32; 4]]) -> [u64; 4] {
    counts.iter().fold([0; 4], |s, c| std::array::from_fn(|k| s[k] + c[k] as u64))
}

/// Waits for the device.
pub fn wait(device: &wgpu::Device) -> sdfmarch::Result<()> {
    device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| sdfmarch::GpuError::Poll(e).into())
}
