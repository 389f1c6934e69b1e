//! The GPU path: WGSL assembly, pipelines and the renderer.
//!
//! [`Renderer::new`] takes the caller's `wgpu::Device` and `wgpu::Queue`;
//! [`Renderer::headless`] makes its own.

mod renderer;
pub mod shader;
mod uniforms;

pub use renderer::{COLOR_FORMAT, DEPTH_FORMAT, RenderTargets, Renderer, STEPS_FORMAT};
pub use shader::{Kernel, KernelKey, KernelKind};
pub use uniforms::{GpuFrame, GpuLight};
