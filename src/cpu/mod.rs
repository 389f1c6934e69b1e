//! The CPU reference: the tape interpreter and sphere tracer in `f32` and `f64`.
//!
//! It is the oracle the GPU kernel is tested against, and the fallback where no GPU
//! adapter exists. Each stage has a WGSL twin of the same name in `shaders/`; the driver
//! over every pixel, `render.rs`, has the entry point `compute.wgsl` for its counterpart.

mod clip;
mod eval;
mod march;
mod objects;
mod pick;
mod pixel;
mod render;
mod shade;
mod value;

internal_use!(crate::field::primitive);
internal_use!(crate::field::{DomainOp, blend, modifier, smooth_min, unfold});
pub use crate::real::{Real, V3, v3};
internal_use!(crate::real::{V2, v2});
pub use eval::{distance, sample};
internal_use!(eval::{eval, eval_range});
#[cfg(feature = "internals")]
pub use objects::eval_culled;
pub use pick::{Pick, pick};
pub use pixel::active_primitives;
pub use render::{floor_per_step, floor_per_step_in, render, render_bands, render_region};
internal_use!(shade::encode_srgb);
pub use value::Sample;
internal_use!(value::StackValue);
