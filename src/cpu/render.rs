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
use crate::scene::{Camera, Lighting, Region, RenderSettings};

/// Renders a frame on the CPU in precision `T`: colour, depth, normals and material ids,
/// with exact step and node-evaluation counts.
pub fn render<T: Real>(tape: &Tape, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<Frame> {
    render_region::<T>(tape, camera, lighting, settings, Region::whole(settings))
}

/// Renders `region` of the `settings.width` x `settings.height` image on the CPU in
/// precision `T`, as a frame of the region's size whose pixels are the whole image's
/// there, bit for bit ([`Region`]). Its statistics count the region's own pixels: the
/// beams and the tile lists serve the whole image, so they stay out of them
/// (`beam_steps_per_pixel` and the tile counts are `None`) unless the region is the whole
/// image.
pub fn render_region<T: Real>(
    tape: &Tape,
    camera: &Camera,
    lighting: &Lighting,
    settings: &RenderSettings,
    region: Region,
) -> Result<Frame> {
    let mut frame = None;
    render_windows::<T>(tape, camera, lighting, settings, &[region], |_, f| {
        frame = Some(f);
        true
    })?;
    #[expect(clippy::expect_used, reason = "render_windows renders each window it is given, or fails")]
    Ok(frame.expect("one window rendered"))
}

/// Renders the image on the CPU in precision `T` band by band, top to bottom, each band
/// `rows` rows high (the last one what is left), and hands each band's region and frame
/// ([`render_region`]'s) to `band` as it is done, until `band` returns `false`: a
/// picture that fills in while it renders, as an interactive viewer wants, at the cost of
/// one frame's set-up (its tile lists and beams), not one a band.
///
/// ```
/// # fn main() -> sdfmarch::Result<()> {
/// # use sdfmarch::compile::Tape;
/// # use sdfmarch::glam::Vec3;
/// # use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene};
/// # let mut scene = Scene::new();
/// # let m = scene.add_material(Material::new(Vec3::ONE))?;
/// # let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m)?;
/// # scene.add_root(ball)?;
/// # let tape = Tape::compile(&scene)?;
/// # let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0);
/// let settings = RenderSettings { width: 32, height: 20, ..RenderSettings::default() };
/// let mut heights = Vec::new();
/// sdfmarch::cpu::render_bands::<f32>(&tape, &camera, &Lighting::default(), &settings, 8, |region, _frame| {
///     heights.push(region.height);
///     true // false would stop here
/// })?;
/// assert_eq!(heights, [8, 8, 4]);
/// # Ok(())
/// # }
/// ```
pub fn render_bands<T: Real>(
    tape: &Tape,
    camera: &Camera,
    lighting: &Lighting,
    settings: &RenderSettings,
    rows: u32,
    band: impl FnMut(Region, Frame) -> bool,
) -> Result<()> {
    let rows = rows.max(1);
    let bands: Vec<Region> = (0..settings.height)
        .step_by(rows as usize)
        .map(|y| Region { x: 0, y, width: settings.width, height: rows.min(settings.height - y) })
        .collect();
    render_windows::<T>(tape, camera, lighting, settings, &bands, band)
}

/// Renders `windows` of the image in order, with one set-up, handing each to `done`
/// until it returns `false`.
fn render_windows<T: Real>(
    tape: &Tape,
    camera: &Camera,
    lighting: &Lighting,
    settings: &RenderSettings,
    windows: &[Region],
    mut done: impl FnMut(Region, Frame) -> bool,
) -> Result<()> {
    let setup = FrameSetup::new(tape, camera, lighting, settings)?;
    for region in windows {
        region.check(settings)?;
    }
    let start = Instant::now();
    let tape = tape.rebased(setup.origin);
    let tracer = Tracer::<T>::new(&tape, &setup, lighting)?;
    // The set-up's time goes to the first window.
    let mut since = start;
    for &region in windows {
        let pixels = trace(&tracer, region);
        let wall_ms = since.elapsed().as_secs_f64() * 1e3;
        since = Instant::now();
        if !done(region, window_frame(&tracer, region, pixels, wall_ms)) {
            break;
        }
    }
    Ok(())
}

/// The frame of `region`'s traced `pixels`, with its statistics.
fn window_frame<T: Real>(tracer: &Tracer<'_, T>, region: Region, pixels: Vec<Pixel<T>>, wall_ms: f64) -> Frame {
    let settings = &tracer.setup.settings;
    let (width, height) = (region.width, region.height);
    let mut color = image::RgbaImage::new(width, height);
    color.par_chunks_exact_mut(4).zip(&pixels).for_each(|(px, r)| {
        let c = r.color;
        px.copy_from_slice(&[encode_srgb(c.x.f64()), encode_srgb(c.y.f64()), encode_srgb(c.z.f64()), 255]);
    });
    let clamp = |n: u64| n.min(u32::MAX as u64) as u32;
    let normal = |p: &Pixel<T>| [p.normal.x.f64() as f32, p.normal.y.f64() as f32, p.normal.z.f64() as f32];
    let planes = Planes {
        color,
        depth: pixels.iter().map(|p| p.depth.f64() as f32).collect(),
        counts: pixels
            .iter()
            .map(|p| [p.steps, clamp(p.node_evals), p.shading.steps, clamp(p.shading.evals)])
            .collect(),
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
    let tiles = tracer.tiles.as_ref().filter(|_| region.is_whole(settings));
    Frame::assemble(width, height, planes, tiles, settings.max_steps, source)
}

/// The floor of the per-region pruning on a frame: over every primary ray's march steps
/// of an `f32` render, the mean number of primitives that can change the scene's field at
/// the step's point. Those are the primitives of the object nearest there that a pruning
/// of its code for that point alone keeps: within their blends' reach of the value, where
/// removing one would change it. It is what a perfect pruning would evaluate at each step,
/// to set beside [`RenderStats::node_evals_per_pixel`](crate::RenderStats) over
/// [`steps_per_pixel`](crate::RenderStats). Counting it costs an unculled evaluation a step
/// in `f64`, so [`render`] leaves it out; `0` where no step is taken.
///
/// ```
/// use sdfmarch::compile::Tape;
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, RenderSettings, Scene, Transform};
///
/// # fn main() -> sdfmarch::Result<()> {
/// // Two spheres far apart, smoothly blended, seen one alone: one primitive makes the field
/// // at every step.
/// let mut scene = Scene::new();
/// let m = scene.add_material(Material::new(Vec3::ONE))?;
/// let a = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m)?;
/// let b = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m)?;
/// scene.set_transform(b, Transform::from_translation(Vec3::X * 3.0))?;
/// let both = scene.add_blend(Blend::smooth_union(0.01), a, b)?;
/// scene.add_root(both)?;
/// let tape = Tape::compile(&scene)?;
/// let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 6.0), Vec3::ZERO, 20.0);
/// let settings = RenderSettings { width: 16, height: 16, ..RenderSettings::default() };
/// let floor = sdfmarch::cpu::floor_per_step(&tape, &camera, &Lighting::default(), &settings)?;
/// assert_eq!(floor, 1.0);
/// # Ok(())
/// # }
/// ```
pub fn floor_per_step(tape: &Tape, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<f64> {
    floor_per_step_in(tape, camera, lighting, settings, Region::whole(settings))
}

/// [`floor_per_step`] over the window `region` of the frame: its own pixels' steps, as
/// [`render_region`]'s statistics count them.
pub fn floor_per_step_in(
    tape: &Tape,
    camera: &Camera,
    lighting: &Lighting,
    settings: &RenderSettings,
    region: Region,
) -> Result<f64> {
    region.check(settings)?;
    let setup = FrameSetup::new(tape, camera, lighting, settings)?;
    let tape = tape.rebased(setup.origin);
    let mut tracer = Tracer::<f32>::new(&tape, &setup, lighting)?;
    tracer.count_floor = true;
    let pixels = trace(&tracer, region);
    let steps: u64 = pixels.iter().map(|p| p.steps as u64).sum();
    let floor: u64 = pixels.iter().map(|p| p.floor).sum();
    Ok(if steps == 0 { 0.0 } else { floor as f64 / steps as f64 })
}

/// Every pixel of `region` of `tracer`'s frame, in parallel: a thread takes a row's pixels or more at
/// a time, and writes each in place.
fn trace<T: Real>(tracer: &Tracer<'_, T>, region: Region) -> Vec<Pixel<T>> {
    let width = region.width as usize;
    let depth = tracer.tape.max_depth as usize;
    let at = |k: usize| (region.x + (k % width) as u32, region.y + (k / width) as u32);
    (0..region.pixels())
        .into_par_iter()
        .with_min_len(width)
        .map_init(
            || (Vec::with_capacity(depth), Vec::with_capacity(depth)),
            |(stack, samples), k| {
                let (x, y) = at(k);
                tracer.pixel(x, y, stack, samples)
            },
        )
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::{render, render_bands};
    use crate::compile::Tape;
    use crate::scene::{Blend, Camera, Lighting, Material, Primitive, RenderSettings, Scene, Transform};

    /// Bands of 7 rows of a 40 x 30 frame of a blended sphere and box paste into the
    /// whole frame's render bit for bit (colour, depth, counters, normals, materials),
    /// and a `false` from the callback stops the render after that band.
    #[test]
    fn bands_paste_into_the_whole_frame_and_stop_when_asked() {
        let mut scene = Scene::new();
        let red = scene.add_material(Material::new(Vec3::new(0.8, 0.1, 0.1))).unwrap();
        let blue = scene.add_material(Material::new(Vec3::new(0.1, 0.2, 0.9))).unwrap();
        let ball = scene.add_primitive(Primitive::Sphere { radius: 0.8 }, red).unwrap();
        let cube = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.5) }, blue).unwrap();
        scene.set_transform(cube, Transform::from_translation(Vec3::new(0.9, 0.2, 0.0))).unwrap();
        let root = scene.add_blend(Blend::smooth_union(0.05), ball, cube).unwrap();
        scene.add_root(root).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        let camera = Camera::perspective_degrees(Vec3::new(0.5, 1.0, 4.0), Vec3::ZERO, 45.0);
        let s = RenderSettings { width: 40, height: 30, ..RenderSettings::default() };
        let whole = render::<f32>(&tape, &camera, &Lighting::default(), &s).unwrap();
        let (mut rows, mut bands) = (0, 0);
        render_bands::<f32>(&tape, &camera, &Lighting::default(), &s, 7, |region, f| {
            assert_eq!((region.x, region.y, region.width, f.width, f.height), (0, rows, 40, 40, region.height));
            let at = (rows * 40) as usize..((rows + region.height) * 40) as usize;
            assert!(f.depth.iter().zip(&whole.depth[at.clone()]).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(f.color.as_raw()[..], whole.color.as_raw()[4 * at.start..4 * at.end], "band at row {rows}");
            assert_eq!(f.counts[..], whole.counts[at.clone()]);
            assert_eq!(f.normals.as_ref().unwrap()[..], whole.normals.as_ref().unwrap()[at.clone()]);
            assert_eq!(f.material_ids.as_ref().unwrap()[..], whole.material_ids.as_ref().unwrap()[at]);
            (rows, bands) = (rows + region.height, bands + 1);
            true
        })
        .unwrap();
        assert_eq!((rows, bands), (30, 5));
        let mut seen = 0;
        render_bands::<f32>(&tape, &camera, &Lighting::default(), &s, 7, |_, _| {
            seen += 1;
            seen < 2
        })
        .unwrap();
        assert_eq!(seen, 2);
    }
}
