//! The GPU path: WGSL assembly, pipelines and the renderer.
