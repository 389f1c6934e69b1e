//! The reference renderer: every pixel of a frame, in parallel over rows with rayon.
//! `shaders/compute.wgsl`, one invocation per pixel, is its WGSL counterpart.

use std::time::Instant;

use rayon::prelude::*;

use super::pixel::{Pixel, Tracer};
use super::shade::encode_srgb;
use crate::Result;
use crate::compile::Tape;
use crate::frame::{Frame, Planes, Provenance};
use crate::march::FrameSetup;
use crate::real::Real;
use crate::scene::{Camera, Lighting, RenderSettings};

/// Renders a frame on the CPU in precision `T`: colour, depth, normals and material ids,
/// with exact step and node-evaluation counts.
pub fn render<T: Real>(tape: &Tape, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<Frame> {
    let setup = FrameSetup::new(camera, lighting, settings)?;
    let start = Instant::now();
    let tape = tape.rebased(setup.origin);
    let tracer = Tracer::<T>::new(&tape, &setup, lighting)?;
    let width = settings.width as usize;
    // A thread takes a row's pixels or more at a time, and writes each in place.
    let pixels: Vec<Pixel<T>> = (0..width * settings.height as usize)
        .into_par_iter()
        .with_min_len(width)
        .map_init(
            || (Vec::with_capacity(tape.max_depth as usize), Vec::with_capacity(tape.max_depth as usize)),
            |(stack, samples), k| tracer.pixel((k % width) as u32, (k / width) as u32, stack, samples),
        )
        .collect();
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    let (width, height) = (settings.width, settings.height);
    let mut color = image::RgbaImage::new(width, height);
    color.par_chunks_exact_mut(4).zip(&pixels).for_each(|(px, r)| {
        let c = r.color;
        px.copy_from_slice(&[encode_srgb(c.x.f64()), encode_srgb(c.y.f64()), encode_srgb(c.z.f64()), 255]);
    });
    let normal = |p: &Pixel<T>| [p.normal.x.f64() as f32, p.normal.y.f64() as f32, p.normal.z.f64() as f32];
    let planes = Planes {
        color,
        depth: pixels.iter().map(|p| p.depth.f64() as f32).collect(),
        counts: pixels.iter().map(|p| [p.steps, p.node_evals.min(u32::MAX as u64) as u32]).collect(),
        normals: Some(pixels.iter().map(normal).collect()),
        material_ids: Some(pixels.iter().map(|p| p.material).collect()),
    };
    let source = Provenance {
        device: format!("cpu-{}", std::any::type_name::<T>()),
        adapter: None,
        kernel: None,
        wall_ms,
        gpu_ms: None,
    };
    Ok(Frame::assemble(width, height, planes, tracer.tiles.as_ref(), settings.max_steps, source))
}
