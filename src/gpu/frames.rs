//! Renders into targets and reads them back as a `Frame`: the image or a window of it
//! into new targets, in windows of the device's texture size where it is larger, or into
//! the caller's.

use std::time::Instant;

use super::Renderer;
use super::kernel::Pass;
use super::targets::{Readback, RenderTargets};
use super::timer::Timer;
use crate::frame::{Frame, Planes, Provenance};
use crate::scene::{Camera, Lighting, Region, RenderSettings};
use crate::{GpuError, Result, TargetError};

impl Renderer {
    /// Renders the uploaded scene into new targets of `settings.width` x `settings.height`
    /// and reads the result back: with shading, by the compute pass, normals and
    /// material ids as well, as the CPU path gives them. An image past the device's
    /// largest texture is rendered in windows of that size ([`Renderer::encode_region`]),
    /// one submission each, and assembled.
    pub fn render(&mut self, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<Frame> {
        self.render_region(camera, lighting, settings, Region::whole(settings))
    }

    /// Renders `region` of the `settings.width` x `settings.height` image as
    /// [`Renderer::render`] renders the whole: a frame of the region's size whose pixels
    /// are the whole image's there, bit for bit ([`Region`]). Its statistics count the
    /// region's own pixels: the beams and the tile lists serve the whole image, so they
    /// stay out of them (`beam_steps_per_pixel` and the tile counts are `None`) unless the
    /// region is the whole image.
    pub fn render_region(
        &mut self,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
        region: Region,
    ) -> Result<Frame> {
        settings.validate()?;
        region.check(settings)?;
        let start = Instant::now();
        let (w, h) = (region.width, region.height);
        let side = self.device.limits().max_texture_dimension_2d;
        let surface = settings.shading && self.pass == Pass::Compute;
        let n = region.pixels();
        let mut planes = Planes {
            color: image::RgbaImage::new(w, h),
            depth: vec![0.0; n],
            counts: vec![[0; 4]; n],
            normals: surface.then(|| vec![[0.0; 3]; n]),
            material_ids: surface.then(|| vec![0; n]),
        };
        let mut gpu_ms = Some(0.0);
        for y in (0..h).step_by(side as usize) {
            for x in (0..w).step_by(side as usize) {
                let targets =
                    RenderTargets::in_formats(&self.device, side.min(w - x), side.min(h - y), self.pipelines.formats)?;
                let targets = if surface { targets.with_surface() } else { targets };
                let origin = [region.x + x, region.y + y];
                let (back, ms) = self.dispatch(&targets, origin, camera, lighting, settings)?;
                gpu_ms = gpu_ms.zip(ms).map(|(a, b)| a + b);
                paste(&mut planes, back, [x, y], [targets.width(), targets.height()], w)?;
            }
        }
        Ok(self.assemble(w, h, planes, settings, start, gpu_ms, region.is_whole(settings)))
    }

    /// Renders the uploaded scene into `targets` (at their size), waits, and reads them
    /// back; the targets need their depth and counter planes ([`RenderTargets::new`] or
    /// [`RenderTargets::with_color`]). The frame has normals and material ids where the
    /// targets have a surface plane ([`RenderTargets::with_surface`]).
    pub fn render_to(
        &mut self,
        targets: &RenderTargets,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<Frame> {
        let start = Instant::now();
        let (width, height) = (targets.width(), targets.height());
        let settings = &RenderSettings { width, height, ..*settings };
        let (back, gpu_ms) = self.dispatch(targets, [0, 0], camera, lighting, settings)?;
        let Readback { color, depth, counts, normals, material_ids } = back;
        let (expected, found) = (4 * width as usize * height as usize, color.len());
        let color = image::RgbaImage::from_raw(width, height, color)
            .ok_or(GpuError::Target(TargetError::ReadbackSize { plane: "colour", expected, found }))?;
        let planes = Planes { color, depth, counts, normals, material_ids };
        Ok(self.assemble(width, height, planes, settings, start, gpu_ms, true))
    }

    /// Renders one region into `targets`, submits, waits, and reads them back, with the
    /// dispatch's GPU time where it was timed.
    fn dispatch(
        &mut self,
        targets: &RenderTargets,
        origin: [u32; 2],
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<(Readback, Option<f64>)> {
        let issued = self.timer.as_ref().map(Timer::issued);
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfmarch") });
        self.encode_region(&mut encoder, targets, origin, camera, lighting, settings)?;
        self.queue.submit([encoder.finish()]);
        let back = self.read_targets(targets)?;
        // The readback waited for the device, so this dispatch's timestamps, if it was
        // timed, are mapped by now.
        let gpu_ms = self
            .timer
            .as_mut()
            .zip(issued)
            .and_then(|(t, before)| t.collect().filter(|&(number, _)| number > before).map(|(_, ms)| ms));
        Ok((back, gpu_ms))
    }

    /// The frame of `planes`, with the statistics of the last dispatch's tile lists where
    /// it is the `whole` image.
    #[expect(clippy::too_many_arguments, reason = "a frame's planes and each part of its statistics")]
    fn assemble(
        &self,
        width: u32,
        height: u32,
        planes: Planes,
        settings: &RenderSettings,
        start: Instant,
        gpu_ms: Option<f64>,
        whole: bool,
    ) -> Frame {
        let source = Provenance {
            device: "gpu".into(),
            adapter: Some(self.adapter.clone()),
            kernel: Some(match self.last_unwalked {
                true => format!("{}, unwalked (OpenGL)", self.last_kernel.name()),
                false => self.last_kernel.name().into(),
            }),
            wall_ms: start.elapsed().as_secs_f64() * 1e3,
            gpu_ms,
        };
        let tiles = self.last_tiles.as_ref().filter(|_| whole);
        Frame::assemble(width, height, planes, tiles, settings.max_steps, source)
    }

    /// Copies the targets back (with the surface plane where they have one), waiting for
    /// the device.
    pub fn read_targets(&self, targets: &RenderTargets) -> Result<Readback> {
        Readback::read(&self.device, &self.queue, targets)
    }
}

/// Copies a region's readback, `size` pixels from pixel `origin`, into the planes of an
/// image `width` pixels wide.
fn paste(planes: &mut Planes, back: Readback, origin: [u32; 2], size: [u32; 2], width: u32) -> Result<()> {
    let [w, h] = size.map(|v| v as usize);
    let at = |row: usize| (origin[1] as usize + row) * width as usize + origin[0] as usize;
    for (plane, expected, found) in [("depth", w * h, back.depth.len()), ("colour", 4 * w * h, back.color.len())] {
        if found != expected {
            return Err(GpuError::Target(TargetError::ReadbackSize { plane, expected, found }).into());
        }
    }
    let color: &mut [u8] = &mut planes.color;
    for row in 0..h {
        let (dst, src) = (at(row)..at(row) + w, row * w..(row + 1) * w);
        color[4 * dst.start..4 * dst.end].copy_from_slice(&back.color[4 * src.start..4 * src.end]);
        planes.depth[dst.clone()].copy_from_slice(&back.depth[src.clone()]);
        planes.counts[dst.clone()].copy_from_slice(&back.counts[src.clone()]);
        if let (Some(to), Some(from)) = (&mut planes.normals, &back.normals) {
            to[dst.clone()].copy_from_slice(&from[src.clone()]);
        }
        if let (Some(to), Some(from)) = (&mut planes.material_ids, &back.material_ids) {
            to[dst].copy_from_slice(&from[src]);
        }
    }
    Ok(())
}
