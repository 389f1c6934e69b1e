//! The pipelines, one per kernel key and built on first use (or beforehand, on any
//! thread): compute pipelines at the workgroup size the renderer was given, and render
//! pipelines for the fragment pass.

use std::collections::HashMap;

use super::bindings::bind_group_layout;
use super::device::block_on_scope;
use super::formats::{COLOR_FORMAT, COUNTS_FORMAT, DEPTH_FORMAT, TargetFormats};
use super::kernel::{KernelKey, Pass};
use super::shader::Kernel;
use super::timer::Timer;
use crate::compile::Tape;
use crate::{GpuError, Result, SceneError};

/// A built pipeline, of the pass its key names.
pub(super) enum Pipeline {
    Compute(wgpu::ComputePipeline),
    Render(wgpu::RenderPipeline),
}

impl Pipeline {
    /// Records its pass into `encoder`: a dispatch of `groups` workgroups, or a draw into
    /// the first three of `views` (colour, depth, counters) as attachments; timed into the
    /// first two queries of `timestamps` where given.
    pub(super) fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        views: &[wgpu::TextureView; 4],
        groups: [u32; 2],
        timestamps: Option<&wgpu::QuerySet>,
    ) {
        let [begin, end] = Timer::WRITES;
        match self {
            Pipeline::Compute(pipeline) => {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("sdfmarch trace"),
                    timestamp_writes: timestamps.map(|query_set| wgpu::ComputePassTimestampWrites {
                        query_set,
                        beginning_of_pass_write_index: begin,
                        end_of_pass_write_index: end,
                    }),
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, bind_group, &[]);
                pass.dispatch_workgroups(groups[0], groups[1], 1);
            }
            Pipeline::Render(pipeline) => {
                let attachment = |view| {
                    Some(wgpu::RenderPassColorAttachment {
                        view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                            store: wgpu::StoreOp::Store,
                        },
                    })
                };
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("sdfmarch trace"),
                    color_attachments: &views[..3].iter().map(attachment).collect::<Vec<_>>(),
                    depth_stencil_attachment: None,
                    timestamp_writes: timestamps.map(|query_set| wgpu::RenderPassTimestampWrites {
                        query_set,
                        beginning_of_pass_write_index: begin,
                        end_of_pass_write_index: end,
                    }),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, bind_group, &[]);
                pass.draw(0..3, 0..1);
            }
        }
    }
}

/// The bind group layout and pipeline layout of one pass.
pub(super) struct Layouts {
    pub bind_group: wgpu::BindGroupLayout,
    pipeline: wgpu::PipelineLayout,
}

impl Layouts {
    fn new(device: &wgpu::Device, pass: Pass) -> Layouts {
        let bind_group = bind_group_layout(device, pass);
        let pipeline = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sdfmarch"),
            bind_group_layouts: &[Some(&bind_group)],
            immediate_size: 0,
        });
        Layouts { bind_group, pipeline }
    }
}

/// The cache.
pub(super) struct Pipelines {
    compute: Layouts,
    fragment: Layouts,
    cache: HashMap<KernelKey, Pipeline>,
    /// What the device does with the targets' formats.
    pub formats: TargetFormats,
    /// Pipelines built so far.
    pub builds: usize,
    /// The workgroup size (the overridable constants `WG_X` and `WG_Y`).
    pub workgroup: [u32; 2],
}

impl Pipelines {
    /// The cache for `device`, whose targets take `formats`.
    pub fn new(device: &wgpu::Device, formats: TargetFormats) -> Pipelines {
        Pipelines {
            compute: Layouts::new(device, Pass::Compute),
            fragment: Layouts::new(device, Pass::Fragment),
            cache: HashMap::new(),
            formats,
            builds: 0,
            workgroup: super::Renderer::DEFAULT_WORKGROUP,
        }
    }

    /// The layouts of `pass`.
    pub fn layouts(&self, pass: Pass) -> &Layouts {
        match pass {
            Pass::Compute => &self.compute,
            Pass::Fragment => &self.fragment,
        }
    }

    /// Sets the workgroup size, checked against the device's limits; a new size drops
    /// the compute pipelines built for the old one.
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
            self.cache.retain(|key, _| key.pass != Pass::Compute);
        }
        Ok(())
    }

    /// The pipeline of `key` for `tape` (rebased as the buffer holds it), built if it is
    /// not cached.
    pub fn get(&mut self, device: &wgpu::Device, key: KernelKey, tape: &Tape) -> Result<&Pipeline> {
        if let Some(build) = self.build_for(device, key, tape)? {
            self.insert(build.run()?);
        }
        Ok(&self.cache[&key])
    }

    /// The build of `key`'s pipeline for `tape`, with its shader assembled; `None` where
    /// it is cached.
    pub fn build_for(&self, device: &wgpu::Device, key: KernelKey, tape: &Tape) -> Result<Option<PipelineBuild>> {
        if self.cache.contains_key(&key) {
            return Ok(None);
        }
        Ok(Some(PipelineBuild {
            device: device.clone(),
            module: Kernel::assemble_for(key, tape)?.specialised_module()?,
            layout: self.layouts(key.pass).pipeline.clone(),
            key,
            workgroup: self.workgroup,
        }))
    }

    /// Caches a built pipeline; one built for a workgroup size since changed is dropped.
    pub fn insert(&mut self, built: BuiltPipeline) {
        if built.key.pass == Pass::Fragment || built.workgroup == self.workgroup {
            self.builds += 1;
            self.cache.entry(built.key).or_insert(built.pipeline);
        }
    }
}

/// A pipeline to build, its shader assembled: all it needs, so that it builds on any
/// thread ([`Renderer::prepare_off_thread`](super::Renderer::prepare_off_thread)).
pub struct PipelineBuild {
    device: wgpu::Device,
    module: wgpu::naga::Module,
    layout: wgpu::PipelineLayout,
    key: KernelKey,
    workgroup: [u32; 2],
}

/// A pipeline built by [`PipelineBuild::run`], for
/// [`Renderer::add_prepared`](super::Renderer::add_prepared).
pub struct BuiltPipeline {
    key: KernelKey,
    workgroup: [u32; 2],
    pipeline: Pipeline,
}

impl PipelineBuild {
    /// Builds the pipeline, on the calling thread: on a software adapter that takes
    /// seconds. The device's validation errors come back as [`GpuError::Wgpu`].
    pub fn run(self) -> Result<BuiltPipeline> {
        let PipelineBuild { device, module, layout, key, workgroup } = self;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sdfmarch kernel"),
            source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
        });
        let pipeline = match key.pass {
            Pass::Compute => {
                let constants = [("WG_X", workgroup[0] as f64), ("WG_Y", workgroup[1] as f64)];
                Pipeline::Compute(device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("sdfmarch trace"),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    cache: None,
                }))
            }
            Pass::Fragment => Pipeline::Render(device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("sdfmarch trace"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vertex_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fragment_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(COLOR_FORMAT.into()), Some(DEPTH_FORMAT.into()), Some(COUNTS_FORMAT.into())],
                }),
                multiview_mask: None,
                cache: None,
            })),
        };
        block_on_scope(scope)?;
        Ok(BuiltPipeline { key, workgroup, pipeline })
    }
}
