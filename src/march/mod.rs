//! The sphere tracer's definition, shared by both backends: where a march looks for hits,
//! how far each step goes, how a contact is settled, and what a frame sets up before its
//! first ray, explained in [`docs::march`](crate::docs::march). `cpu` runs it in `f32` and
//! `f64`; `gpu` packs its constants and tolerances into the kernel's configuration block,
//! and `shaders/step.wgsl` and `shaders/refine.wgsl` are its WGSL twins.

mod refine;
mod setup;
mod step;

pub(crate) use refine::Kept;
#[cfg(feature = "cpu")]
pub(crate) use refine::{Refine, Settled};
pub(crate) use setup::FrameSetup;
pub(crate) use step::Lattice;
#[cfg(feature = "cpu")]
pub(crate) use step::relaxation;

/// The smallest hit tolerance of a perspective view per unit distance: `16 * 2^-24`, 8 to
/// 16 units in the last place of an `f32` distance, so that a contact stays resolvable
/// in `f32`, and the march's lattice keeps distinct points, however narrow the pixel cone
/// or small `epsilon`.
pub(crate) const F32_RESOLUTION: f64 = 16.0 / (1u64 << 24) as f64;

/// The floor of an orthographic view's constant tolerance, relative to the farthest
/// distance a contact can lie along its ray or from the origin: 2 to 4 units in the last
/// place there, so that the evenly spaced lattice points (at most half a unit off in
/// `f32`) stay distinct and in order, however small the pixels.
pub(crate) const FLAT_RESOLUTION: f64 = 4.0 / (1u64 << 24) as f64;

/// Evaluations spent settling a contact (`Refine`), counted as steps. A ray that crosses
/// a surface at grazing incidence may need more, and then keeps its contact: 13 of 893
/// hits of two spheres at 64² (`tests/suite/conformance.rs`, `settled_at_the_defaults`). Eight
/// settle them all, but then the f32 CPU and the GPU settle different pixels of random
/// trees (2 of 1120 at 32² failed `ROUNDING`'s one dropped pixel, against none with four).
pub const REFINE_STEPS: u32 = 4;

/// The smallest normal tap, as a fraction of the scene's
/// [`Tape::length_scale`](crate::compile::Tape::length_scale): a floor for a hit at the
/// eye (inside a solid), where the pixel cone has no width, that scales with the scene.
pub const TAP_FLOOR: f64 = 1e-6;

/// The fraction of the planar-surface step that each over-relaxed step takes
/// (`relaxation`).
pub const RELAX_SAFETY: f32 = 0.9;

/// The lattice indices the march looks up, `2^30` (`Lattice`): the index of the point
/// after next then stays inside an `i32`, which the kernel computes it in. An orthographic
/// ray passes it a billion hit tolerances out, a perspective one never within `f64`'s
/// range; past it, a plain step goes to its cone's end.
pub const LATTICE_RANGE: f64 = (1u32 << 30) as f64;

/// How clear of every surface a soft shadow's ray must be, as a share of the penumbra's
/// width `t / hardness` at its distance `t`, for a cell bound to stand for the scene's
/// value at a step (one instruction an object; `docs/architecture.md`, Soft shadows).
///
/// A step whose value is that bound then still rates the light at least
/// `(sqrt(3) / 2) * 1.25 = 1.08`, past 1 by more than the ratios' `f32` rounding: it
/// cannot shadow a light the exact value leaves lit. Where the bound is nearer than
/// that, the step runs the cell's code, as the normal's taps do.
pub const SHADOW_CLEAR: f64 = 1.25;

/// The spacing of the march's lattice (`Lattice`), as a fraction of the hit tolerance.
///
/// 1 is the largest safe spacing: a step to the next lattice point is then at most the
/// tolerance, and is taken from a point at least that far from every surface, so it
/// never passes the surface itself. At 2 the stability tests see thin and grazing
/// surfaces tunnelled (`docs/performance.md`).
pub const LATTICE: f64 = 1.0;
