//! GPU access for the tests: the adapter or renderer wgpu finds, one shared renderer per
//! test binary, and poisoned render targets.

use std::io::Write;
use std::sync::{Mutex, MutexGuard, OnceLock};

use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{RenderTargets, Renderer};
use sdfmarch::scene::{Camera, Lighting, RenderSettings};

/// Says that a GPU test is skipped, on the test's output even when libtest captures it:
/// a write to the stderr handle bypasses the capture of `eprintln!`. With
/// `SDFMARCH_REQUIRE_GPU` set to anything but `0` (CI sets `1`) it fails the test instead.
pub fn skip(reason: impl std::fmt::Display) {
    if let Ok(v) = std::env::var("SDFMARCH_REQUIRE_GPU")
        && v != "0"
    {
        panic!("SDFMARCH_REQUIRE_GPU={v} but no GPU renderer: {reason}");
    }
    let test = std::thread::current().name().unwrap_or("a GPU test").to_string();
    let _ = writeln!(std::io::stderr(), "skipping {test}: no GPU renderer ({reason})");
}

/// The first adapter wgpu finds, or `None` after [`skip`].
pub fn adapter() -> Option<wgpu::Adapter> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).map_err(skip).ok()
}

/// The first OpenGL adapter (Mesa's llvmpipe through EGL, where `libegl-mesa0` is
/// installed), or `None` after [`skip`].
pub fn gl_adapter() -> Option<wgpu::Adapter> {
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    descriptor.backends = wgpu::Backends::GL;
    let instance = wgpu::Instance::new(descriptor);
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).map_err(skip).ok()
}

/// A headless renderer, or `None` after [`skip`].
pub fn renderer() -> Option<Renderer> {
    Renderer::headless().map_err(skip).ok()
}

/// One renderer for the whole test binary, so that each pipeline compiles once, locked
/// for the calling test; `None` (after [`skip`]) without an adapter. A test that panicked
/// while holding it leaves it usable: each test uploads its own scene.
pub fn shared() -> Option<MutexGuard<'static, Renderer>> {
    static R: OnceLock<Result<Mutex<Renderer>, String>> = OnceLock::new();
    let r = R.get_or_init(|| Renderer::headless().map(Mutex::new).map_err(|e| e.to_string()));
    Some(r.as_ref().map_err(skip).ok()?.lock().unwrap_or_else(|poisoned| poisoned.into_inner()))
}

/// Uploads `tape` and renders it.
pub fn gpu_frame(r: &mut Renderer, tape: &Tape, camera: &Camera, lighting: &Lighting, s: &RenderSettings) -> Frame {
    r.upload(tape).expect("upload");
    r.render(camera, lighting, s).expect("GPU render")
}

/// The texel each target holds before a dispatch that must overwrite it: colour alpha 4,
/// NaN depth, counters of 0xdeadbeef.
pub const POISON_COLOR: [u8; 4] = [1, 2, 3, 4];
pub const POISON_COUNT: u32 = 0xdead_beef;

/// Fills every texel of the targets, the surface plane too where they have one, with
/// poison.
pub fn poison(r: &Renderer, targets: &RenderTargets) {
    let (w, h) = (targets.width(), targets.height());
    let fill = |texture: &wgpu::Texture, texel: &[u8]| {
        let data: Vec<u8> = texel.iter().copied().cycle().take(texel.len() * (w * h) as usize).collect();
        r.queue().write_texture(
            texture.as_image_copy(),
            &data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel.len() as u32 * w),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    };
    fill(targets.color(), &POISON_COLOR);
    fill(targets.depth().expect("a depth target"), &f32::NAN.to_le_bytes());
    fill(targets.counts().expect("a counter target"), bytemuck::bytes_of(&[POISON_COUNT; 4]));
    if let Some(surface) = targets.surface() {
        fill(surface, bytemuck::bytes_of(&[POISON_COUNT; 4]));
    }
}
