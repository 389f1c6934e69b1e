//! The CPU reference: the tape interpreter and sphere tracer in `f32` and `f64`.
//!
//! It is the oracle the GPU kernel is tested against, and the fallback where no GPU
//! adapter exists.

mod eval;
mod real;
pub mod sdf;
mod trace;

pub use eval::{Sample, StackValue, distance, eval, eval_culled, eval_listed, eval_range, sample};
pub use real::{Real, V2, V3, v2, v3};
pub(crate) use trace::lattice_step;
pub use trace::{LATTICE, PixelResult, REFINE_STEPS, RELAX_SAFETY, TAP_FLOOR, encode_srgb, ray_sphere, render};
