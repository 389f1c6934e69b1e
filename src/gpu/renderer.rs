//! The renderer: uploads a tape, dispatches one compute pass for the whole scene into the
//! caller's encoder or its own, and reads the result back.

use std::time::Instant;

use glam::DVec3;

use super::config::GpuConfig;
use super::device::{self, block_on_scope};
use super::dispatch::DispatchBuffers;
use super::kernel::{KernelKey, KernelKind};
use super::llvmpipe;
use super::pipelines::Pipelines;
use super::targets::{Readback, RenderTargets, check_size};
use super::timer::Timer;
use super::upload::Uploaded;
use crate::compile::{Tape, TileLists};
use crate::frame::{Frame, Planes, Provenance};
use crate::march::FrameSetup;
use crate::scene::{Camera, Lighting, RenderSettings};
use crate::{Error, Result};

/// Renders compiled scenes on a wgpu device: the caller's, or its own.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    cpu_adapter: bool,
    layout: wgpu::BindGroupLayout,
    pipelines: Pipelines,
    kernel: KernelKind,
    buffers: DispatchBuffers,
    scene: Option<Uploaded>,
    timer: Option<Timer>,
    /// The tile lists of the last dispatch, for its statistics.
    last_tiles: Option<TileLists>,
    /// The kernel the last dispatch ran.
    last_kernel: KernelKind,
}

impl Renderer {
    /// The default workgroup size, 8x8.
    pub const DEFAULT_WORKGROUP: [u32; 2] = Pipelines::DEFAULT_WORKGROUP;

    /// A renderer on the caller's device and queue, so that it drops into an existing
    /// wgpu application. GPU timings are reported where the device has
    /// `Features::TIMESTAMP_QUERY`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Renderer> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let layout = device::bind_group_layout(device);
        let pipelines = Pipelines::new(device, &layout);
        let buffers = DispatchBuffers::new(device);
        let timer = Timer::new(device, queue);
        block_on_scope(scope)?;
        let info = device.adapter_info();
        Ok(Renderer {
            device: device.clone(),
            queue: queue.clone(),
            adapter: format!("{} ({:?})", info.name, info.backend),
            cpu_adapter: info.device_type == wgpu::DeviceType::Cpu,
            layout,
            pipelines,
            kernel: KernelKind::default(),
            buffers,
            scene: None,
            timer,
            last_tiles: None,
            last_kernel: KernelKind::default(),
        })
    }

    /// A renderer on a device of its own: the first adapter wgpu finds, with timestamp
    /// queries where the adapter has them.
    pub fn headless() -> Result<Renderer> {
        let (device, queue) = device::headless()?;
        Renderer::new(&device, &queue)
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The adapter's name and backend.
    pub fn adapter_name(&self) -> &str {
        &self.adapter
    }

    /// How many compute pipelines have been built so far (each is cached by kernel key).
    pub fn pipeline_builds(&self) -> usize {
        self.pipelines.builds
    }

    /// Sets the workgroup size (pipeline-overridable constants `WG_X`, `WG_Y`).
    pub fn set_workgroup_size(&mut self, x: u32, y: u32) -> Result<()> {
        self.pipelines.set_workgroup(&self.device, x, y)
    }

    /// Chooses the kernel built for scenes uploaded from now on.
    pub fn set_kernel(&mut self, kind: KernelKind) {
        self.kernel = kind;
    }

    /// Uploads a compiled scene. A tape with the same structure as the last one (a
    /// parameter edit) rewrites the buffer in place and reuses the pipeline.
    ///
    /// The renderer keeps a copy of the tape: the buffer holds it rebased to the origin
    /// [`Tape::origin_for`] picks for the eye last rendered ([`Tape::rebased`]), so that
    /// coordinates near the camera keep their f32 precision far from the world origin. A
    /// render that needs another origin rewrites the buffer; so two dispatches encoded
    /// with different origins before one submission both see the last one's buffer.
    ///
    /// A tape that fails to upload (too large for the device, say) leaves the last one
    /// uploaded in place.
    pub fn upload(&mut self, tape: &Tape) -> Result<()> {
        let reuse = self.scene.as_ref().map(|s| s.buffer.clone());
        let scene = Uploaded::new(&self.device, &self.queue, tape.clone(), DVec3::ZERO, self.kernel, reuse)?;
        self.scene = Some(scene);
        Ok(())
    }

    /// Records the dispatch that renders the uploaded scene into `targets`, into the
    /// caller's encoder. `settings.width` and `height` must match the targets.
    ///
    /// The camera, settings and tile lists go to the device with `Queue::write_buffer`,
    /// so every dispatch encoded before one submission renders what the last `encode`
    /// wrote: submit between views.
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &RenderTargets,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<()> {
        let setup = FrameSetup::new(camera, lighting, settings)?;
        if (settings.width, settings.height) != (targets.width(), targets.height()) {
            return Err(Error::InvalidSetting {
                field: "settings.width".into(),
                reason: format!(
                    "and height ({}x{}) must match the targets ({}x{})",
                    settings.width,
                    settings.height,
                    targets.width(),
                    targets.height()
                ),
            });
        }
        check_size(&self.device, settings.width, settings.height)?;
        let scene = self.scene.as_mut().ok_or(Error::EmptyScene)?;
        scene.rebase(&self.device, &self.queue, setup.origin)?;
        let unroll = llvmpipe::unroll(self.cpu_adapter, settings, lighting, scene.loop_iterations);
        let key = KernelKey { unroll, shading: settings.shading, ..scene.key };
        self.last_kernel = match scene.kind {
            KernelKind::Generated if !key.is_generated() => KernelKind::Specialised,
            kind => kind,
        };
        let [wx, wy] = self.pipelines.workgroup;
        let groups = [settings.width.div_ceil(wx), settings.height.div_ceil(wy)];
        let max_groups = self.device.limits().max_compute_workgroups_per_dimension;
        if groups[0].max(groups[1]) > max_groups {
            return Err(Error::DeviceLimit {
                what: "workgroups per dimension",
                value: groups[0].max(groups[1]) as u64,
                limit: max_groups as u64,
            });
        }
        let pipeline = self.pipelines.get(&self.device, key, &scene.rebased)?;
        // Per-tile object lists, binned on the CPU (the kernel reads a header of zeros
        // when culling is off, and never looks further).
        let lists = setup.tiles(&scene.rebased);
        let words = lists.as_ref().map_or_else(TileLists::empty_words, TileLists::to_words);
        let config = GpuConfig::new(&setup, lighting, &scene.rebased);
        self.buffers.write(&self.device, &self.queue, &config, &words)?;
        self.last_tiles = lists;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let (color, depth, counts) = (view(&targets.color), view(&targets.depth), view(&targets.counts));
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sdfmarch"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: scene.buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: self.buffers.config.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&color) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&depth) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&counts) },
                wgpu::BindGroupEntry { binding: 5, resource: self.buffers.tiles.as_entire_binding() },
            ],
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sdfmarch trace"),
                timestamp_writes: self.timer.as_ref().map(Timer::pass_writes),
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        }
        if let Some(t) = &self.timer {
            t.resolve(encoder);
        }
        block_on_scope(scope)
    }

    /// Renders the uploaded scene into new targets and reads the result back.
    pub fn render(&mut self, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<Frame> {
        settings.validate()?;
        let targets = RenderTargets::new(&self.device, settings.width, settings.height)?;
        self.render_to(&targets, camera, lighting, settings)
    }

    /// Renders the uploaded scene into `targets`, waits, and reads them back.
    pub fn render_to(
        &mut self,
        targets: &RenderTargets,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<Frame> {
        let start = Instant::now();
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfmarch") });
        self.encode(&mut encoder, targets, camera, lighting, settings)?;
        self.queue.submit([encoder.finish()]);
        let gpu_ms = self.timer.as_ref().map(|t| t.read_ms(&self.device)).transpose()?;
        let Readback { color, depth, counts } = self.read_targets(targets)?;
        let (width, height) = (targets.width(), targets.height());
        let color = image::RgbaImage::from_raw(width, height, color)
            .ok_or_else(|| Error::Gpu("the colour readback has the wrong size".into()))?;
        let planes = Planes { color, depth, counts, normals: None, material_ids: None };
        let source = Provenance {
            device: "gpu".into(),
            adapter: Some(self.adapter.clone()),
            kernel: Some(self.last_kernel.name().into()),
            wall_ms: start.elapsed().as_secs_f64() * 1e3,
            gpu_ms,
        };
        Ok(Frame::assemble(width, height, planes, self.last_tiles.as_ref(), source))
    }

    /// Copies the three targets back.
    pub fn read_targets(&self, targets: &RenderTargets) -> Result<Readback> {
        Readback::read(&self.device, &self.queue, targets)
    }
}
