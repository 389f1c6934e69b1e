//! Sphere-traces signed-distance-field scenes on the GPU, in one wgpu compute dispatch.
//!
//! A scene is a typed node arena of primitives and binary blends ([`scene`]). It compiles
//! into a postorder tape with a minimal stack depth ([`compile`]), which packs into one
//! storage buffer. One WGSL compute kernel sphere-traces every pixel with a stack-based
//! evaluator over that tape ([`gpu`]). The same tape runs on the CPU reference in `f32`
//! and `f64` ([`cpu`]): the oracle for the GPU, and the fallback where no adapter exists.
//! Both run one sphere tracer ([`docs::march`]).
//!
//! ```
//! use sdfmarch::glam::Vec3;
//! use sdfmarch::compile::Tape;
//! use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, RenderSettings, Scene, Transform};
//!
//! # fn main() -> sdfmarch::Result<()> {
//! let mut scene = Scene::new();
//! let red = scene.add_material(Material::new(Vec3::new(0.8, 0.1, 0.1)))?;
//! let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, red)?;
//! let cube = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.7) }, red)?;
//! scene.set_transform(cube, Transform::from_translation(Vec3::new(0.9, 0.0, 0.0)))?;
//! let blob = scene.add_blend(Blend::smooth_union(0.2), ball, cube)?;
//! scene.add_root(blob)?;
//!
//! let tape = Tape::compile(&scene)?;
//! assert_eq!(tape.max_depth(), 2);
//!
//! let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, 45.0);
//! let settings = RenderSettings { width: 32, height: 32, ..RenderSettings::default() };
//! // Anywhere: `AutoRenderer::new()?` (a hardware adapter, else the CPU path); on a GPU:
//! // `gpu::Renderer::headless()?` or `Renderer::new(&device, &queue)`; each then
//! // `upload(&tape)` and `render(&camera, &lighting, &settings)`. Here, the CPU reference:
//! let frame = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &settings)?;
//! assert!(frame.depth[16 * 32 + 16].is_finite()); // the centre ray hits
//! assert!(frame.depth[0].is_infinite()); // the corner misses
//! # Ok(())
//! # }
//! ```
//!
//! The crates whose types appear in this API are re-exported, so a dependent crate needs
//! no second, possibly mismatched, copy: [`glam`], [`wgpu`] (and its [`naga`]),
//! [`image`], and with their features `serde_json` and `exr` (whose errors
//! [`FileError`] carries).
//!
//! # Features
//!
//! All on by default; a renderer-only build turns them off with
//! `default-features = false`:
//!
//! - `cpu`: the CPU reference renderer, [`cpu::render`] (pulls in rayon).
//! - `json`: JSON scene files, [`scene::SceneFile`] (serde_json, serde_path_to_error).
//! - `png`: [`Frame::save_png`] and [`Frame::save_heatmap`] (image's PNG codec, colorous).
//! - `exr`: [`Frame::save_depth_exr`] (exr).
//!
//! Off by default, `internals` makes public what the crate's own tests, examples and
//! benchmarks reach into: the tape's instructions, cells and objects, the interpreters,
//! the kernel's assembly and the march's constants. It is unstable: no release promises
//! anything of it.
//!
//! [`docs::architecture`] shows how a scene becomes pixels: read it first.

// No panics on any public input: an `expect` only where an invariant proves it, with
// its reason.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]
#![deny(missing_docs)]

/// Re-exports items for the `internals` feature: public with it, and within the crate
/// only without it.
macro_rules! internal_use {
    ($($tree:tt)*) => {
        #[cfg(feature = "internals")]
        pub use $($tree)*;
        #[cfg(not(feature = "internals"))]
        #[allow(unused_imports, reason = "re-exported for the internals feature; the crate may reach the items by another path")]
        pub(crate) use $($tree)*;
    };
}

/// A method for the `internals` feature: public with it, and within the crate only
/// without it.
macro_rules! internal_fn {
    ($(#[$meta:meta])* fn $($rest:tt)*) => {
        $(#[$meta])*
        #[cfg(feature = "internals")]
        pub fn $($rest)*
        $(#[$meta])*
        #[cfg(not(feature = "internals"))]
        #[allow(dead_code, reason = "used by the crate's tests, through the internals feature")]
        pub(crate) fn $($rest)*
    };
}

#[cfg(feature = "cpu")]
pub mod auto;
pub mod compile;
#[cfg(feature = "cpu")]
pub mod cpu;
pub mod docs;
mod error;
mod field;
mod frame;
pub mod gpu;
#[cfg(feature = "internals")]
pub mod march;
#[cfg(not(feature = "internals"))]
mod march;
mod real;
pub mod scene;

#[cfg(feature = "cpu")]
pub use auto::AutoRenderer;
pub use error::{Error, FileError, GpuError, Result, SceneError, TargetError};
#[cfg(feature = "exr")]
pub use exr;
pub use frame::{Counter, Frame, RenderStats};
#[cfg(feature = "json")]
pub use serde_json;
pub use {glam, image, wgpu, wgpu::naga};

/// The README's examples, compiled as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
