//! Sphere-traces signed-distance-field scenes on the GPU, in one wgpu compute dispatch.
pub mod compile;
pub mod cpu;
mod error;
pub mod frame;
pub mod gpu;
pub mod scene;

pub use error::{Error, Result};
pub use frame::{Frame, RenderStats};
