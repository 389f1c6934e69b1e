//! The GPU path: WGSL assembly, pipelines and the renderer.
//!
//! [`Renderer::new`] takes the caller's `wgpu::Device` and `wgpu::Queue`;
//! [`Renderer::headless`] makes its own.

pub mod generate;
mod renderer;
pub mod shader;
mod uniforms;

pub use renderer::{COLOR_FORMAT, COUNTS_FORMAT, DEPTH_FORMAT, Readback, RenderTargets, Renderer};
pub use shader::{Kernel, KernelKey, KernelKind};
pub use uniforms::{GpuFrame, GpuLight};
