//! The wgpu renderer: uploads a tape, caches pipelines, dispatches one compute pass for the
//! whole scene, and reads the result back.

use std::collections::HashMap;
use std::time::Instant;

use glam::DVec3;

use super::shader::{Kernel, KernelKey, KernelKind};
use super::uniforms::GpuFrame;

use crate::compile::{PackedTape, Tape, TileLists};
use crate::frame::{Frame, RenderStats};
use crate::scene::{Camera, Lighting, RenderSettings};
use crate::{Error, Result};

/// The colour target's format.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The depth target's format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The per-pixel counters' format: steps and tape instructions of the primary ray.
pub const COUNTS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;

/// The storage textures one dispatch writes: colour (sRGB-encoded `rgba8unorm`), depth
/// (`r32float`, distance along the unit ray, `+inf` on a miss) and counters (`rg32uint`:
/// steps and tape instructions of the primary ray).
#[derive(Clone, Debug)]
pub struct RenderTargets {
    /// Colour.
    pub color: wgpu::Texture,
    /// Depth.
    pub depth: wgpu::Texture,
    /// Sphere-tracing steps and tape instructions per pixel.
    pub counts: wgpu::Texture,
}

impl RenderTargets {
    /// Creates all three targets, checking the size against the device's limits.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<RenderTargets> {
        check_size(device, width, height)?;
        let make = |label, format| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::COPY_DST
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
        };
        Ok(RenderTargets {
            color: make("sdfmarch color", COLOR_FORMAT),
            depth: make("sdfmarch depth", DEPTH_FORMAT),
            counts: make("sdfmarch counts", COUNTS_FORMAT),
        })
    }

    /// Uses a caller's colour texture (format [`COLOR_FORMAT`], usage `STORAGE_BINDING`)
    /// and creates matching depth and step targets.
    pub fn with_color(device: &wgpu::Device, color: wgpu::Texture) -> Result<RenderTargets> {
        if color.format() != COLOR_FORMAT {
            return Err(Error::Gpu(format!("the colour target must be {COLOR_FORMAT:?}, not {:?}", color.format())));
        }
        if !color.usage().contains(wgpu::TextureUsages::STORAGE_BINDING) {
            return Err(Error::Gpu("the colour target needs TextureUsages::STORAGE_BINDING".into()));
        }
        let own = RenderTargets::new(device, color.width(), color.height())?;
        Ok(RenderTargets { color, ..own })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.color.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.color.height()
    }
}

fn check_size(device: &wgpu::Device, width: u32, height: u32) -> Result<()> {
    let max = device.limits().max_texture_dimension_2d;
    for (what, v) in [("the target width", width), ("the target height", height)] {
        if v == 0 {
            return Err(Error::InvalidSetting { field: what.into(), reason: "must be positive".into() });
        }
        if v > max {
            return Err(Error::DeviceLimit { what, value: v as u64, limit: max as u64 });
        }
    }
    Ok(())
}

/// The contents of [`RenderTargets`], row-major from the top left.
#[derive(Clone, Debug, PartialEq)]
pub struct Readback {
    /// RGBA8 bytes, sRGB-encoded.
    pub color: Vec<u8>,
    /// Distance along the unit ray; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// Sphere-tracing steps and tape instructions of each pixel's primary ray.
    pub counts: Vec<[u32; 2]>,
}

struct Uploaded {
    /// The tape as uploaded, in world coordinates.
    tape: Tape,
    /// The origin the buffer's copy is rebased to (see [`Tape::rebased`]).
    origin: DVec3,
    buffer: wgpu::Buffer,
    /// The kernel key, before the per-render choice of unrolling.
    key: KernelKey,
    /// Loop iterations of one unculled evaluation: the instructions and the objects.
    loop_iterations: u64,
}

/// llvmpipe ends all loops of an invocation once their iterations add up to this.
const LLVMPIPE_LOOP_LIMIT: u64 = 65535;

struct Timer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
}

/// Renders compiled scenes on a wgpu device: the caller's, or its own.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<KernelKey, wgpu::ComputePipeline>,
    pipeline_builds: usize,
    workgroup: [u32; 2],
    kernel: KernelKind,
    cpu_adapter: bool,
    uniforms: wgpu::Buffer,
    scene: Option<Uploaded>,
    timer: Option<Timer>,
    /// The last dispatch's tiles, mean objects per tile and objects in view.
    tile_stats: Option<(u64, f64, u64)>,
    /// The tile lists' buffer, kept while it is large enough (written like `uniforms`).
    tiles: Option<wgpu::Buffer>,
    /// The kernel the last dispatch ran.
    last_kernel: KernelKind,
}

fn block_on_scope(scope: wgpu::ErrorScopeGuard) -> Result<()> {
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(Error::Gpu(e.to_string())),
        None => Ok(()),
    }
}

impl Renderer {
    /// The default workgroup size, 8x8.
    pub const DEFAULT_WORKGROUP: [u32; 2] = [8, 8];

    /// A renderer on the caller's device and queue, so that it drops into an existing
    /// wgpu application. GPU timings are reported where the device has
    /// `Features::TIMESTAMP_QUERY`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Renderer> {
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let storage_texture = |format| wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        };
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sdfmarch"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
                entry(
                    1,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(size_of::<GpuFrame>() as u64),
                    },
                ),
                entry(2, storage_texture(COLOR_FORMAT)),
                entry(3, storage_texture(DEPTH_FORMAT)),
                entry(4, storage_texture(COUNTS_FORMAT)),
                entry(
                    5,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sdfmarch"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfmarch frame"),
            size: size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let timer = device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| {
            let buffer = |label, usage| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: 16,
                    usage,
                    mapped_at_creation: false,
                })
            };
            Timer {
                queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("sdfmarch timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2,
                }),
                resolve: buffer("sdfmarch resolve", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
                readback: buffer("sdfmarch timestamps", wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST),
                period_ns: queue.get_timestamp_period() as f64,
            }
        });
        block_on_scope(scope)?;
        let info = device.adapter_info();
        Ok(Renderer {
            device: device.clone(),
            queue: queue.clone(),
            adapter: format!("{} ({:?})", info.name, info.backend),
            layout,
            pipeline_layout,
            pipelines: HashMap::new(),
            pipeline_builds: 0,
            workgroup: Self::DEFAULT_WORKGROUP,
            kernel: KernelKind::default(),
            cpu_adapter: info.device_type == wgpu::DeviceType::Cpu,
            uniforms,
            scene: None,
            timer,
            tile_stats: None,
            tiles: None,
            last_kernel: KernelKind::default(),
        })
    }

    /// A renderer on a device of its own: the first adapter wgpu finds, with timestamp
    /// queries where the adapter has them.
    pub fn headless() -> Result<Renderer> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| Error::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sdfmarch"),
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| Error::RequestDevice(e.to_string()))?;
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
        self.pipeline_builds
    }

    /// Sets the workgroup size (pipeline-overridable constants `WG_X`, `WG_Y`).
    pub fn set_workgroup_size(&mut self, x: u32, y: u32) -> Result<()> {
        let l = self.device.limits();
        if x == 0 || y == 0 || x > l.max_compute_workgroup_size_x || y > l.max_compute_workgroup_size_y {
            return Err(Error::DeviceLimit {
                what: "a workgroup side",
                value: x.max(y) as u64,
                limit: l.max_compute_workgroup_size_x.min(l.max_compute_workgroup_size_y) as u64,
            });
        }
        if x * y > l.max_compute_invocations_per_workgroup {
            return Err(Error::DeviceLimit {
                what: "invocations per workgroup",
                value: (x * y) as u64,
                limit: l.max_compute_invocations_per_workgroup as u64,
            });
        }
        if self.workgroup != [x, y] {
            self.workgroup = [x, y];
            self.pipelines.clear();
        }
        Ok(())
    }

    /// Chooses the kernel built for scenes uploaded from now on.
    pub fn set_kernel(&mut self, kind: KernelKind) {
        self.kernel = kind;
    }

    /// Uploads a compiled scene. A tape with the same structure as the last one (a
    /// parameter edit) rewrites the buffer in place and reuses the pipeline.
    ///
    /// The renderer keeps a copy of the tape: the buffer holds it rebased to the origin
    /// [`Tape::origin_for`] picks for the eye last rendered ([`Tape::rebased`]), so that coordinates near the camera
    /// keep their f32 precision far from the world origin. A render that needs another origin
    /// rewrites the buffer; so two dispatches encoded with different origins before one
    /// submission both see the last one's buffer.
    pub fn upload(&mut self, tape: &Tape) -> Result<()> {
        self.write_tape(tape.clone(), DVec3::ZERO)
    }

    /// Makes the buffer hold the uploaded tape rebased to `origin`.
    fn rebase(&mut self, origin: DVec3) -> Result<()> {
        let scene = self.scene.as_mut().ok_or(Error::EmptyScene)?;
        if scene.origin == origin {
            return Ok(());
        }
        let tape = scene.tape.clone();
        self.write_tape(tape, origin)
    }

    /// Packs `tape` rebased to `origin` into the buffer, growing it if needed.
    fn write_tape(&mut self, tape: Tape, origin: DVec3) -> Result<()> {
        let rebased = tape.rebased(origin);
        let packed = PackedTape::pack(&rebased)?;
        let size = packed.bytes.len() as u64;
        let limits = self.device.limits();
        for (what, limit) in [
            ("the tape's size in bytes", limits.max_storage_buffer_binding_size),
            ("the tape's buffer size in bytes", limits.max_buffer_size),
        ] {
            if size > limit {
                return Err(Error::DeviceLimit { what, value: size, limit });
            }
        }
        let key = KernelKey::for_tape(&rebased, self.kernel, 1)?;
        let loop_iterations = (tape.len() + tape.objects.len()) as u64;
        let reuse = self.scene.as_ref().is_some_and(|s| s.buffer.size() >= size);
        let buffer = match self.scene.take() {
            Some(s) if reuse => s.buffer,
            _ => {
                let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
                let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sdfmarch tape"),
                    size,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                block_on_scope(scope)?;
                buffer
            }
        };
        self.queue.write_buffer(&buffer, 0, &packed.bytes);
        self.scene = Some(Uploaded { tape, origin, buffer, key, loop_iterations });
        Ok(())
    }

    fn pipeline(&mut self, key: KernelKey) -> Result<&wgpu::ComputePipeline> {
        if !self.pipelines.contains_key(&key) {
            let scene = self.scene.as_ref().ok_or(Error::EmptyScene)?;
            let module = Kernel::assemble_for(key, &scene.tape.rebased(scene.origin))?.specialised_module()?;
            // A generated kernel of one material has no interpreter left, and no `UNROLL`.
            let [x, y] = self.workgroup;
            let constants: Vec<(&str, f64)> = [("WG_X", x as f64), ("WG_Y", y as f64), ("UNROLL", key.unroll as f64)]
                .into_iter()
                .filter(|(name, _)| module.overrides.iter().any(|(_, o)| o.name.as_deref() == Some(*name)))
                .collect();
            let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
            let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("sdfmarch kernel"),
                source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
            });
            let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("sdfmarch trace"),
                layout: Some(&self.pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                cache: None,
            });
            block_on_scope(scope)?;
            self.pipeline_builds += 1;
            self.pipelines.insert(key, pipeline);
        }
        Ok(&self.pipelines[&key])
    }

    /// Records the dispatch that renders the uploaded scene into `targets`, into the
    /// caller's encoder. `settings.width` and `height` must match the targets.
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &RenderTargets,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<()> {
        camera.validate()?;
        lighting.validate()?;
        settings.validate()?;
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
        let origin = Tape::origin_for(camera.eye.as_dvec3());
        self.rebase(origin)?;
        let world_camera = camera;
        let camera = &camera.relative_to(origin);
        let scene = self.scene.as_ref().ok_or(Error::EmptyScene)?;
        // On llvmpipe, unroll the interpreter where a pixel's worst case would pass the
        // loop limit: primary steps, four normal taps, the sample, and the shadow rays.
        let shadow_rays = lighting.lights.iter().filter(|l| l.shadows).count() as u64;
        let evals = settings.max_steps as u64 + 5 + settings.shadow_steps as u64 * shadow_rays;
        let worst = evals * scene.loop_iterations;
        let unroll = match worst {
            _ if !self.cpu_adapter || worst <= LLVMPIPE_LOOP_LIMIT => 1,
            _ if worst <= 4 * LLVMPIPE_LOOP_LIMIT => 4,
            _ => 16,
        };
        let key = KernelKey { unroll, shading: settings.shading, ..scene.key };
        self.last_kernel = match self.kernel {
            KernelKind::Generated if !key.is_generated() => KernelKind::Specialised,
            kind => kind,
        };
        self.pipeline(key)?;
        let [wx, wy] = self.workgroup;
        let groups = [settings.width.div_ceil(wx), settings.height.div_ceil(wy)];
        let max_groups = self.device.limits().max_compute_workgroups_per_dimension;
        if groups[0].max(groups[1]) > max_groups {
            return Err(Error::DeviceLimit {
                what: "workgroups per dimension",
                value: groups[0].max(groups[1]) as u64,
                limit: max_groups as u64,
            });
        }
        let scene = self.scene.as_ref().ok_or(Error::EmptyScene)?;
        let frame = GpuFrame::new(camera, lighting, settings, &scene.tape);
        self.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&frame));
        // Per-tile object lists, binned on the CPU (the kernel reads a header of zeros
        // when culling is off, and never looks further).
        let (cone, flat) = camera.pixel_footprint(settings.height);
        let eps = settings.epsilon as f64;
        let tolerance = (cone * eps, flat * eps);
        let lists = settings
            .cull
            .then(|| TileLists::build(&scene.tape, world_camera, settings.width, settings.height, tolerance));
        let words = lists.as_ref().map_or_else(|| vec![0u32; 4], TileLists::to_words);
        let limit = self.device.limits().max_storage_buffer_binding_size;
        if words.len() as u64 * 4 > limit {
            return Err(Error::DeviceLimit {
                what: "storage buffer binding size (tile lists)",
                value: words.len() as u64 * 4,
                limit,
            });
        }
        self.tile_stats = lists.as_ref().map(|l| (l.tiles() as u64, l.objects_per_tile(), l.visible_objects() as u64));
        let bytes: &[u8] = bytemuck::cast_slice(&words);
        if self.tiles.as_ref().is_none_or(|b| b.size() < bytes.len() as u64) {
            self.tiles = Some(self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sdfmarch tiles"),
                size: bytes.len() as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        let tiles = self.tiles.as_ref().expect("created above");
        self.queue.write_buffer(tiles, 0, bytes);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let (color, depth, counts) = (view(&targets.color), view(&targets.depth), view(&targets.counts));
        let scene = self.scene.as_ref().ok_or(Error::EmptyScene)?;
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sdfmarch"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: scene.buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: self.uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&color) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&depth) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&counts) },
                wgpu::BindGroupEntry { binding: 5, resource: tiles.as_entire_binding() },
            ],
        });
        let pipeline = &self.pipelines[&key];
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sdfmarch trace"),
                timestamp_writes: self.timer.as_ref().map(|t| wgpu::ComputePassTimestampWrites {
                    query_set: &t.queries,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        }
        if let Some(t) = &self.timer {
            encoder.resolve_query_set(&t.queries, 0..2, &t.resolve, 0);
            encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, 16);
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
        let gpu_ms = self.read_timer()?;
        let Readback { color, depth, counts } = self.read_targets(targets)?;
        let wall_ms = start.elapsed().as_secs_f64() * 1e3;
        let (width, height) = (targets.width(), targets.height());
        let pixels = (width as f64) * (height as f64);
        let total_steps: u64 = counts.iter().map(|c| c[0] as u64).sum();
        let total_evals: u64 = counts.iter().map(|c| c[1] as u64).sum();
        let color = image::RgbaImage::from_raw(width, height, color)
            .ok_or_else(|| Error::Gpu("the colour readback has the wrong size".into()))?;
        Ok(Frame {
            width,
            height,
            color,
            stats: RenderStats {
                device: "gpu".into(),
                adapter: Some(self.adapter.clone()),
                width,
                height,
                hits: depth.iter().filter(|d| d.is_finite()).count() as u64,
                steps_per_pixel: total_steps as f64 / pixels,
                node_evals_per_pixel: Some(total_evals as f64 / pixels),
                kernel: Some(self.last_kernel.name().into()),
                tiles: self.tile_stats.map(|t| t.0),
                objects_per_tile: self.tile_stats.map(|t| t.1),
                visible_objects: self.tile_stats.map(|t| t.2),
                wall_ms,
                gpu_ms,
            },
            depth,
            normals: None,
            material_ids: None,
            counts,
        })
    }

    fn read_timer(&self) -> Result<Option<f64>> {
        let Some(t) = &self.timer else { return Ok(None) };
        let bytes = self.map_read(&t.readback, 16)?;
        let stamps: [u64; 2] = bytemuck::pod_read_unaligned(&bytes);
        Ok(Some(stamps[1].saturating_sub(stamps[0]) as f64 * t.period_ns / 1e6))
    }

    fn map_read(&self, buffer: &wgpu::Buffer, len: u64) -> Result<Vec<u8>> {
        let (send, recv) = std::sync::mpsc::channel();
        buffer.slice(..len).map_async(wgpu::MapMode::Read, move |r| {
            let _ = send.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Gpu(e.to_string()))?;
        recv.recv().map_err(|e| Error::Gpu(e.to_string()))?.map_err(|e| Error::Gpu(e.to_string()))?;
        let bytes = buffer.slice(..len).get_mapped_range().map_err(|e| Error::Gpu(e.to_string()))?.to_vec();
        buffer.unmap();
        Ok(bytes)
    }

    /// Copies the three targets back.
    pub fn read_targets(&self, targets: &RenderTargets) -> Result<Readback> {
        let (w, h) = (targets.width(), targets.height());
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfmarch readback") });
        let readbacks: Vec<(wgpu::Buffer, u32, u32)> = [&targets.color, &targets.depth, &targets.counts]
            .iter()
            .map(|texture| {
                let texel = texture.format().block_copy_size(None).unwrap_or(4);
                let row = (w * texel).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
                let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sdfmarch readback"),
                    size: row as u64 * h as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                encoder.copy_texture_to_buffer(
                    texture.as_image_copy(),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &buffer,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(row),
                            rows_per_image: Some(h),
                        },
                    },
                    wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                );
                (buffer, row, texel)
            })
            .collect();
        self.queue.submit([encoder.finish()]);
        block_on_scope(scope)?;
        let mut planes = Vec::with_capacity(3);
        for (buffer, row, texel) in &readbacks {
            let bytes = self.map_read(buffer, buffer.size())?;
            let tight_row = (w * texel) as usize;
            let mut tight = Vec::with_capacity(tight_row * h as usize);
            for r in 0..h as usize {
                tight.extend_from_slice(&bytes[r * *row as usize..][..tight_row]);
            }
            planes.push(tight);
        }
        let counts = bytemuck::pod_collect_to_vec(&planes[2]);
        let depth = bytemuck::pod_collect_to_vec(&planes[1]);
        let color = std::mem::take(&mut planes[0]);
        Ok(Readback { color, depth, counts })
    }
}
