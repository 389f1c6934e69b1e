//! The compute pipelines, one per kernel key and built on first use, at the workgroup
//! size the renderer was given.

use std::collections::HashMap;

use super::device::block_on_scope;
use super::kernel::KernelKey;
use super::shader::Kernel;
use crate::compile::Tape;
use crate::{GpuError, Result, SceneError};

/// The cache.
pub(super) struct Pipelines {
    layout: wgpu::PipelineLayout,
    cache: HashMap<KernelKey, wgpu::ComputePipeline>,
    /// Pipelines built so far.
    pub builds: usize,
    /// The workgroup size (the overridable constants `WG_X` and `WG_Y`).
    pub workgroup: [u32; 2],
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, bind_group_layout: &wgpu::BindGroupLayout) -> Pipelines {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sdfmarch"),
            bind_group_layouts: &[Some(bind_group_layout)],
            immediate_size: 0,
        });
        Pipelines { layout, cache: HashMap::new(), builds: 0, workgroup: super::Renderer::DEFAULT_WORKGROUP }
    }

    /// Sets the workgroup size, checked against the device's limits; a new size drops
    /// the pipelines built for the old one.
    pub fn set_workgroup(&mut self, device: &wgpu::Device, x: u32, y: u32) -> Result<()> {
        let l = device.limits();
        if x == 0 || y == 0 {
            return Err(SceneError::InvalidSetting {
                field: "workgroup size".into(),
                reason: format!("each side must be at least 1, not {x} x {y}"),
            }
            .into());
        }
        if x > l.max_compute_workgroup_size_x || y > l.max_compute_workgroup_size_y {
            return Err(GpuError::DeviceLimit {
                what: "a workgroup side",
                value: x.max(y) as u64,
                limit: l.max_compute_workgroup_size_x.min(l.max_compute_workgroup_size_y) as u64,
            }
            .into());
        }
        if x * y > l.max_compute_invocations_per_workgroup {
            return Err(GpuError::DeviceLimit {
                what: "invocations per workgroup",
                value: (x * y) as u64,
                limit: l.max_compute_invocations_per_workgroup as u64,
            }
            .into());
        }
        if self.workgroup != [x, y] {
            self.workgroup = [x, y];
            self.cache.clear();
        }
        Ok(())
    }

    /// The pipeline of `key` for `tape` (rebased as the buffer holds it), built if it is
    /// not cached.
    pub fn get(&mut self, device: &wgpu::Device, key: KernelKey, tape: &Tape) -> Result<&wgpu::ComputePipeline> {
        if !self.cache.contains_key(&key) {
            let module = Kernel::assemble_for(key, tape)?.specialised_module()?;
            let [x, y] = self.workgroup;
            let constants = [("WG_X", x as f64), ("WG_Y", y as f64)];
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("sdfmarch kernel"),
                source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("sdfmarch trace"),
                layout: Some(&self.layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                cache: None,
            });
            block_on_scope(scope)?;
            self.builds += 1;
            self.cache.insert(key, pipeline);
        }
        Ok(&self.cache[&key])
    }
}
