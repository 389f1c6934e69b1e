//! The GPU path: WGSL assembly, pipelines and the renderer.
//!
//! [`Renderer::new`] takes the caller's `wgpu::Device` and `wgpu::Queue`;
//! [`Renderer::headless`] makes its own.

mod bindings;
mod config;
mod device;
mod dispatch;
mod formats;
mod frames;
mod generate;
mod kernel;
mod llvmpipe;
mod pipelines;
mod renderer;
mod shader;
mod targets;
mod timer;
mod upload;

#[cfg(test)]
mod backend_tests;
#[cfg(test)]
mod layout_tests;

pub use formats::{COLOR_FORMAT, COUNTS_FORMAT, DEPTH_FORMAT, SURFACE_FORMAT};
pub use generate::GENERATED_MAX_INSTRUCTIONS;
internal_use!(kernel::KernelKey);
pub use kernel::{KernelKind, Pass};
pub use pipelines::{BuiltPipeline, PipelineBuild};
pub use renderer::Renderer;
internal_use!(shader::Kernel);
pub use targets::{Readback, RenderTargets};
