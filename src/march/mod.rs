//! The sphere tracer's definition, shared by both backends: where a march looks for hits,
//! how far each step goes, how a contact is settled, and what a frame sets up before its
//! first ray. `cpu` runs it in `f32` and `f64`; `gpu` packs its constants and tolerances
//! into the kernel's configuration block, and `shaders/step.wgsl` and
//! `shaders/refine.wgsl` are its WGSL twins.
//!
//! # The march
//!
//! The crate-internal items named here are in `src/march/step.rs` (`Lattice`,
//! `relaxation`) and `src/march/refine.rs` (`Refine`).
//!
//! A ray hits where its pixel cone touches a surface: where `g`, the distance `d` less the
//! hit tolerance `epsilon * pixel_size(t)` (`Lattice::tolerance`), is negative. A
//! perspective pixel's size at `t` is `t` times its angle along the radius from the
//! view's centre, `cos^2 theta` times the centre pixel's at `theta` off the axis
//! (`FrameSetup::ray_lattice`), so that a wide view's edge keeps a tolerance of its own
//! pixel's size. For a perspective view the tolerance is at least `16 * 2^-24 t` (8 to 16
//! `f32` units in the last place of `t`), so that a contact stays resolvable in `f32`.
//!
//! - **The lattice.** The march looks for the first point of a fixed lattice on the ray
//!   where `g < 0`. Its points are spaced `LATTICE` (1) tolerances apart, at
//!   `(1 + LATTICE * cone)^i - flat / cone` for a perspective camera and
//!   `i * LATTICE * flat` for an orthographic one, whatever the march did before.
//! - **The plain step.** `g` changes by at most `1 + cone` per unit along the ray, so a
//!   point clears the ray up to `t + g / (1 + cone)`, its cone's end. The plain step goes
//!   on to the first lattice point after that end, the first the cone leaves unseen
//!   (`Lattice::plain_step`).
//! - **Over-relaxation** (Keinert et al. 2014). A step is `w` times the plain one, with `w`
//!   at most `omega` and chosen per step from the slope of `d` along the ray
//!   (`relaxation`, after Bálint and Valasek 2018). The first step is plain. When the
//!   cones of two consecutive points stop overlapping, the long step may have passed a
//!   contact: the ray goes back and takes the plain step instead.
//! - **Lower bounds.** A step may be taken from a lower bound of `d` instead of `d`
//!   wherever that bound is above the tolerance: there it says `g > 0` as `d` does. The
//!   march passes its tolerance as the floor of the bounds it accepts (`compile::cells`,
//!   the cells' bounds); settling a contact takes exact values. A cell's bound holds
//!   over a ball about the cell's centre, within which the object stays above the
//!   tolerance, so the plain step from it goes to where the ray leaves that ball, its
//!   *reach*, as far as the evaluation's other objects allow: no lattice point it passes
//!   is unseen, since each lies inside the ball.
//! - **The contact.** So every march of a ray, culled or not, stops at the same lattice
//!   point with `g < 0`, however its steps went before. `Refine` settles it: the surface
//!   near it, within `1e-6 t`, or the contact itself where the ray passes the surface
//!   within the cone. With `RenderSettings::refine` off, the contact is the depth: its `d`
//!   is under the tolerance, so it lies within one tolerance of the surface in front of
//!   it, or within one lattice spacing behind it where the step to it crossed the surface.
//! - **The ends.** The march also ends when the plain step clears the clipped interval, or
//!   at `max_steps`. A ray that runs out of steps while settling a contact hits there. One
//!   that runs out before a contact, as a ray grazing a large plane does (its steps
//!   shrink with its height over the plane), hits if the line through its last two kept
//!   points' `g` crosses 0 within the interval, `g` falling, and else misses. Its depth is
//!   where the line through the same points' `d` crosses 0 (at most the interval's end):
//!   over a plane that is the surface, to rounding, and before a convex surface, along
//!   which `d` is convex, a point short of it. `RenderStats::out_of_steps` counts such
//!   rays. A ray that starts
//!   exactly on a surface (`d = 0` at `t = 0`, where the
//!   perspective tolerance is 0 too) first steps off it by `1e-6 (1 + t)`, without
//!   over-relaxation, and sees which side it is on.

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

/// Evaluations spent settling a contact (`Refine`), counted as steps. A ray that crosses
/// a surface at grazing incidence may need more, and then keeps its contact: 13 of 893
/// hits of two spheres at 64² (`tests/conformance.rs`, `settled_at_the_defaults`). Eight
/// settle them all, but then the f32 CPU and the GPU settle different pixels of random
/// trees (2 of 1120 at 32² failed `ROUNDING`'s one dropped pixel, against none with four).
#[doc(hidden)]
pub const REFINE_STEPS: u32 = 4;

/// The smallest normal tap, as a fraction of the scene's
/// [`Tape::length_scale`](crate::compile::Tape::length_scale): a floor for a hit at the
/// eye (inside a solid), where the pixel cone has no width, that scales with the scene.
#[doc(hidden)]
pub const TAP_FLOOR: f64 = 1e-6;

/// The fraction of the planar-surface step that each over-relaxed step takes
/// (`relaxation`).
#[doc(hidden)]
pub const RELAX_SAFETY: f32 = 0.9;

/// The lattice indices the march looks up, `2^30` (`Lattice`): the index of the point
/// after next then stays inside an `i32`, which the kernel computes it in. An orthographic
/// ray passes it a billion hit tolerances out, a perspective one never within `f64`'s
/// range; past it, a plain step goes to its cone's end.
#[doc(hidden)]
pub const LATTICE_RANGE: f64 = (1u32 << 30) as f64;

/// The spacing of the march's lattice (`Lattice`), as a fraction of the hit tolerance.
///
/// 1 is the largest safe spacing: a step to the next lattice point is then at most the
/// tolerance, and is taken from a point at least that far from every surface, so it
/// never passes the surface itself. At 2 the stability tests see thin and grazing
/// surfaces tunnelled (`docs/performance.md`).
#[doc(hidden)]
pub const LATTICE: f64 = 1.0;
