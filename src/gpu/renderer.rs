//! The renderer: uploads a tape and records one compute pass for the whole scene into
//! the caller's encoder (`frames.rs` renders into targets and reads them back).

use glam::DVec3;

use super::bindings::bind_group;
use super::config::GpuConfig;
use super::device::{self, block_on_scope};
use super::dispatch::DispatchBuffers;
use super::formats;
use super::kernel::{KernelKey, KernelKind, Pass};
use super::llvmpipe;
use super::pipelines::{BuiltPipeline, PipelineBuild, Pipelines};
use super::targets::{RenderTargets, check_size};
use super::timer::Timer;
use super::upload::Uploaded;
use crate::compile::{Tape, TileLists};
use crate::march::FrameSetup;
use crate::scene::{Camera, Lighting, RenderSettings, Stage};
use crate::{GpuError, Result, TargetError};

/// Renders compiled scenes on a wgpu device: the caller's, or its own.
///
/// A renderer holds the scene uploaded last, the pipelines built so far (one per kernel,
/// cached), and the buffers one dispatch reads. [`Renderer::render`] renders into new
/// targets and reads them back; [`Renderer::encode`] records the dispatch into the
/// caller's encoder, for a frame of the caller's own.
///
/// `encode` takes `&mut self`: it writes the per-frame buffers and builds pipelines on
/// demand. So an application owns the renderer in its own state and encodes into an
/// encoder of its own before its UI draws (as `examples/egui.rs` does), or keeps it in
/// egui-wgpu's `CallbackResources` to encode inside a paint callback's `prepare`.
///
/// ```no_run
/// use sdfmarch::compile::Tape;
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::gpu::Renderer;
/// use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let red = scene.add_material(Material::new(Vec3::new(0.8, 0.1, 0.1)))?;
/// let mut ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, red)?;
/// scene.add_root(ball)?;
///
/// let mut renderer = Renderer::headless()?;
/// renderer.upload(&Tape::compile(&scene)?)?;
/// let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 4.0), Vec3::ZERO, 45.0);
/// let settings = RenderSettings { width: 320, height: 240, ..RenderSettings::default() };
/// // Build the pipeline now, rather than inside the first frame.
/// renderer.prepare(&Lighting::default(), &settings)?;
/// let frame = renderer.render(&camera, &Lighting::default(), &settings)?;
/// println!("{} hits on {}", frame.stats.hits, renderer.adapter_name());
///
/// // A parameter edit: compile and upload again; the pipeline is reused.
/// scene.set_shape(ball, Primitive::Sphere { radius: 1.2 })?;
/// renderer.upload(&Tape::compile(&scene)?)?;
/// # Ok(())
/// # }
/// ```
pub struct Renderer {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) adapter: String,
    cpu_adapter: bool,
    /// Whether the device runs on OpenGL, whose kernels never walk the objects'
    /// hierarchy ([`kernel_key`]).
    opengl: bool,
    pub(super) pipelines: Pipelines,
    kernel: KernelKind,
    pub(super) pass: Pass,
    buffers: DispatchBuffers,
    scene: Option<Uploaded>,
    pub(super) timer: Option<Timer>,
    /// The tile lists of the last dispatch, for its statistics.
    pub(super) last_tiles: Option<TileLists>,
    /// The kernel the last dispatch ran, and whether OpenGL kept it from walking the
    /// objects' hierarchy.
    pub(super) last_kernel: KernelKind,
    pub(super) last_unwalked: bool,
}

impl Renderer {
    /// The default workgroup size, 8x8.
    pub const DEFAULT_WORKGROUP: [u32; 2] = [8, 8];

    /// A renderer on the caller's device and queue, so that it drops into an existing
    /// wgpu application. GPU timings are reported where the device has
    /// `Features::TIMESTAMP_QUERY`. A device that lacks what the kernel needs is refused
    /// first, with [`GpuError::Unsupported`] naming it.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Renderer> {
        let formats = formats::check_support(device)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipelines = Pipelines::new(device, formats);
        let buffers = DispatchBuffers::new();
        let timer = Timer::new(device, queue);
        block_on_scope(scope)?;
        let info = device.adapter_info();
        Ok(Renderer {
            device: device.clone(),
            queue: queue.clone(),
            adapter: format!("{} ({:?})", info.name, info.backend),
            cpu_adapter: info.device_type == wgpu::DeviceType::Cpu,
            opengl: info.backend == wgpu::Backend::Gl,
            pipelines,
            kernel: KernelKind::default(),
            pass: Pass::default(),
            buffers,
            scene: None,
            timer,
            last_tiles: None,
            last_kernel: KernelKind::default(),
            last_unwalked: false,
        })
    }

    /// A renderer on a device of its own: the first adapter wgpu finds on Vulkan, Metal
    /// or DirectX 12, else on OpenGL (or on the backends `WGPU_BACKEND` names), with
    /// timestamp queries where the adapter has them.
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

    /// Whether the adapter is a CPU implementation of the API (`wgpu::DeviceType::Cpu`,
    /// such as lavapipe): slower than [`cpu::render`](crate::cpu::render), the crate's
    /// own CPU path, on the same cores.
    pub fn is_software(&self) -> bool {
        self.cpu_adapter
    }

    /// What the kernel key depends on of this renderer's device.
    fn device_kind(&self) -> DeviceKind {
        DeviceKind { cpu_adapter: self.cpu_adapter, opengl: self.opengl }
    }

    /// How many compute pipelines have been built so far (each is cached by kernel key).
    pub fn pipeline_builds(&self) -> usize {
        self.pipelines.builds
    }

    /// Sets the workgroup size (pipeline-overridable constants `WG_X`, `WG_Y`).
    pub fn set_workgroup_size(&mut self, x: u32, y: u32) -> Result<()> {
        self.pipelines.set_workgroup(&self.device, x, y)
    }

    /// Chooses the entry point that runs the tracer from the next frame on: the compute
    /// dispatch (the default) or a fragment pass, for comparison ([`Pass`]).
    pub fn set_pass(&mut self, pass: Pass) {
        self.pass = pass;
    }

    /// Chooses the kernel built for scenes uploaded from now on.
    pub fn set_kernel(&mut self, kind: KernelKind) {
        self.kernel = kind;
    }

    /// Uploads a compiled scene. A tape with the same structure as the last one (a
    /// parameter edit) reuses the pipeline, and a tape that fits the last one's buffer
    /// rewrites in place only the words that changed ([`Renderer::last_upload_bytes`]).
    ///
    /// The renderer keeps a copy of the tape: the buffer holds it rebased to an origin
    /// near the eye last rendered ([`docs::stability`](crate::docs::stability)), so that
    /// coordinates near the camera keep their f32 precision far from the world origin. A
    /// render that needs another origin rewrites the buffer, or writes a new one where
    /// encoded work still reads it ([`Renderer::encode`]). An upload writes into the
    /// buffer as it is: a view encoded before an edit and submitted after it draws the
    /// edit.
    ///
    /// A tape that fails to upload (too large for the device, say) leaves the last one
    /// uploaded in place.
    pub fn upload(&mut self, tape: &Tape) -> Result<()> {
        // Rebased to the last origin, as the buffer holds it, so that an edit writes only
        // the words it changes.
        let last = self.scene.as_ref();
        let origin = last.map_or(DVec3::ZERO, |s| s.origin);
        // Mesa's OpenGL shades some pixels of the generic kernel wrong (`tests/suite/gpu/devices.rs`):
        // there it is the specialised one, which the frames' kernel names.
        let kind = match self.kernel {
            KernelKind::Generic if self.opengl => KernelKind::Specialised,
            kind => kind,
        };
        let scene = Uploaded::new(&self.device, &self.queue, tape.clone(), origin, kind, last)?;
        self.scene = Some(scene);
        Ok(())
    }

    /// Bytes the last [`Renderer::upload`], or the rebase of a render to a new origin,
    /// wrote into the tape's buffer: where the buffer was reused, only the 4-byte words
    /// that changed (runs of them, with short gaps between them merged in), so that a
    /// parameter edit writes a few hundred bytes; else the whole packed tape. 0 before the
    /// first upload.
    pub fn last_upload_bytes(&self) -> u64 {
        self.scene.as_ref().map_or(0, |s| s.written)
    }

    /// Builds the pipeline that rendering the uploaded scene with `lighting` and
    /// `settings` needs, if it is not built yet, so that the first [`Renderer::encode`]
    /// does not compile it inside the caller's frame (on a software adapter that takes
    /// seconds). The kernel depends on the shading and step counts of `settings` and on
    /// which lights of `lighting` cast shadows, not on the size. Pipelines stay cached by
    /// kernel; a parameter edit needs none.
    ///
    /// On a software adapter the kernel also depends on the view, through llvmpipe's loop
    /// limit (`docs::architecture`): without a camera this builds the kernel for the
    /// longest evaluation any view can have, and a view whose tiles list fewer objects
    /// may still build a lighter one. Where even that longest evaluation passes what the
    /// unrolled kernel covers, it builds nothing, and each frame's view decides
    /// ([`GpuError::LoopLimit`]).
    pub fn prepare(&mut self, lighting: &Lighting, settings: &RenderSettings) -> Result<()> {
        if let Some(build) = self.prepare_off_thread(lighting, settings, false)? {
            self.add_prepared(build.run()?);
        }
        Ok(())
    }

    /// The build [`Renderer::prepare`] would run, for targets with the surface plane
    /// ([`RenderTargets::with_surface`]) or without, taken out of the renderer so that it
    /// runs on a thread of the caller's while frames go on: `PipelineBuild::run` there,
    /// then [`Renderer::add_prepared`] here. `None` where that pipeline is built already
    /// (or where, as for `prepare`, the frame's own view decides). The shader is
    /// assembled here, which takes milliseconds; the device's build is what takes long.
    ///
    /// ```no_run
    /// # fn main() -> sdfmarch::Result<()> {
    /// # let mut renderer = sdfmarch::gpu::Renderer::headless()?;
    /// # let (lighting, settings) = (sdfmarch::scene::Lighting::default(), sdfmarch::scene::RenderSettings::default());
    /// if let Some(build) = renderer.prepare_off_thread(&lighting, &settings, true)? {
    ///     let built = std::thread::spawn(move || build.run()).join().expect("the build's thread")?;
    ///     renderer.add_prepared(built);
    /// }
    /// # Ok(())
    /// # }
    /// ```
    pub fn prepare_off_thread(
        &self,
        lighting: &Lighting,
        settings: &RenderSettings,
        surface: bool,
    ) -> Result<Option<PipelineBuild>> {
        lighting.validate()?;
        settings.validate()?;
        if surface && !settings.shading {
            return Err(GpuError::Target(TargetError::SurfaceWithoutShading).into());
        }
        let scene = self.scene.as_ref().ok_or(GpuError::NothingUploaded)?;
        let key = match kernel_key(self.device_kind(), scene, lighting, settings, None, self.pass) {
            // The worst view passes llvmpipe's loop limit: the frame's own view decides.
            Err(crate::Error::Gpu(GpuError::LoopLimit { .. })) => return Ok(None),
            key => key?,
        };
        self.pipelines.build_for(&self.device, KernelKey { surface, ..key }, &scene.rebased)
    }

    /// Caches a pipeline built off the renderer's thread ([`Renderer::prepare_off_thread`]).
    /// One built for a workgroup size set since is dropped, as the cache drops its own.
    pub fn add_prepared(&mut self, built: BuiltPipeline) {
        self.pipelines.insert(built);
    }

    /// Records the dispatch (or, for [`Pass::Fragment`], the render pass) that renders the
    /// uploaded scene into `targets`, into the caller's encoder. The render's size is the targets': `settings.width` and `height`
    /// are not read.
    ///
    /// Each dispatch gets buffers of its own for the camera, settings and tile lists, so
    /// several views can be encoded before one submission. They share the tape's buffer,
    /// which holds the tape rebased near the eye ([`Renderer::upload`]), where they can:
    /// a view whose eye needs another origin while encoded work still reads the buffer
    /// gets a new one, so each view reads the tape it was encoded with. The first
    /// `encode` of a kernel builds its pipeline;
    /// [`Renderer::prepare`] builds it beforehand. Once the submission has completed,
    /// [`Renderer::last_gpu_ms`] has its GPU time.
    ///
    /// ```no_run
    /// use sdfmarch::gpu::{RenderTargets, Renderer};
    /// use sdfmarch::scene::{Camera, Lighting, RenderSettings};
    /// use sdfmarch::wgpu;
    ///
    /// // In an application's frame, with its device, queue and colour texture.
    /// fn draw(
    ///     renderer: &mut Renderer,
    ///     device: &wgpu::Device,
    ///     queue: &wgpu::Queue,
    ///     targets: &RenderTargets,
    ///     camera: &Camera,
    /// ) -> sdfmarch::Result<()> {
    ///     let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    ///     renderer.encode(&mut encoder, targets, camera, &Lighting::default(), &RenderSettings::default())?;
    ///     // ... the application's own passes, which may sample `targets.color()` ...
    ///     queue.submit([encoder.finish()]);
    ///     if let Some(ms) = renderer.last_gpu_ms() {
    ///         println!("the scene took {ms:.2} ms on the GPU");
    ///     }
    ///     Ok(())
    /// }
    /// ```
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &RenderTargets,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<()> {
        let settings = &RenderSettings { width: targets.width(), height: targets.height(), ..*settings };
        self.encode_region(encoder, targets, [0, 0], camera, lighting, settings)
    }

    /// Records the dispatch that renders a region of a `settings.width` x
    /// `settings.height` image into `targets`: the region of the targets' size whose
    /// top-left pixel is `origin`. Its pixels are those of the whole image's render (the
    /// same rays, the same tile lists), so regions side by side assemble the image bit for
    /// bit: the way to draw an image past the device's texture size, as
    /// [`Renderer::render`] does, or a frame in parts over several submissions. Otherwise
    /// as [`Renderer::encode`]; a region that passes the image's edge is an error.
    pub fn encode_region(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &RenderTargets,
        origin: [u32; 2],
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
    ) -> Result<()> {
        let bound = targets.bound(&self.device)?;
        let device = self.device_kind();
        let size = [targets.width(), targets.height()];
        check_size(&self.device, size[0], size[1])?;
        let scene = self.scene.as_mut().ok_or(GpuError::NothingUploaded)?;
        let setup = FrameSetup::new(&scene.tape, camera, lighting, settings)?;
        let image = [settings.width, settings.height];
        if (0..2).any(|k| origin[k] as u64 + size[k] as u64 > image[k] as u64) {
            return Err(GpuError::Target(TargetError::RegionOutside { origin, size, image }).into());
        }
        scene.rebase(&self.device, &self.queue, setup.origin)?;
        // Per-tile object lists, binned on the CPU (the kernel reads a header of zeros
        // without the tile lists, and never looks further).
        let lists = setup.tiles(&scene.rebased)?;
        let key = kernel_key(device, scene, lighting, settings, lists.as_ref(), self.pass)?;
        self.last_kernel = match scene.kind {
            KernelKind::Generated if !key.is_generated() => KernelKind::Specialised,
            kind => kind,
        };
        self.last_unwalked = self.opengl && scene.key.hierarchy && evaluates_every_object(settings);
        let [wx, wy] = self.pipelines.workgroup;
        let groups = [size[0].div_ceil(wx), size[1].div_ceil(wy)];
        let max_groups = self.device.limits().max_compute_workgroups_per_dimension;
        if self.pass == Pass::Compute && groups[0].max(groups[1]) > max_groups {
            return Err(GpuError::DeviceLimit {
                what: "workgroups per dimension",
                value: groups[0].max(groups[1]) as u64,
                limit: max_groups as u64,
            }
            .into());
        }
        if self.pass == Pass::Fragment {
            targets.check_attachments()?;
        }
        if targets.surface().is_some() && !settings.shading {
            return Err(GpuError::Target(TargetError::SurfaceWithoutShading).into());
        }
        let key = KernelKey { surface: targets.surface().is_some(), ..key };
        let bind_group_layout = &self.pipelines.layouts(self.pass).bind_group.clone();
        let pipeline = self.pipelines.get(&self.device, key, &scene.rebased)?;
        let words = lists.as_ref().map_or_else(TileLists::empty_words, TileLists::to_words);
        let config = GpuConfig::new(&setup, lighting, &scene.rebased, origin, size);
        let set = self.buffers.write(&self.device, &self.queue, encoder, &config, &words)?;
        self.last_tiles = lists;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let views = bound.map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
        let buffers = [&scene.buffer, &set.config, &set.tiles];
        let bind_group = bind_group(&self.device, bind_group_layout, self.pass, buffers, &views);
        let slot = self.timer.as_mut().and_then(|t| t.acquire(&self.device).map(|slot| (t, slot)));
        let timestamps = slot.as_ref().map(|(t, _)| t.queries());
        pipeline.record(encoder, &bind_group, &views, groups, timestamps);
        if let Some((t, slot)) = slot {
            t.resolve(encoder, slot);
        }
        block_on_scope(scope)?;
        scene.read_by(encoder);
        Ok(())
    }

    /// The GPU time, in milliseconds, of the newest dispatch whose timestamps have come
    /// back: usually the frame before last on the [`Renderer::encode`] path, as wgpu maps
    /// them once a submission completes (this call polls the device without waiting).
    /// `None` until one has, or where the device lacks `Features::TIMESTAMP_QUERY`; a
    /// device of the caller's must have been created with that feature for timings.
    pub fn last_gpu_ms(&mut self) -> Option<f64> {
        let timer = self.timer.as_mut()?;
        let _ = self.device.poll(wgpu::PollType::Poll);
        timer.collect().map(|(_, ms)| ms)
    }
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("adapter", &self.adapter)
            .field("kernel", &self.kernel)
            .field("pass", &self.pass)
            .field("workgroup", &self.pipelines.workgroup)
            .field("uploaded", &self.scene.as_ref().map(|s| s.kind))
            .field("pipeline_builds", &self.pipelines.builds)
            .field("timestamps", &self.timer.is_some())
            .finish_non_exhaustive()
    }
}

/// Whether a frame of `settings` evaluates over every object, where a kernel walks the
/// objects' hierarchy: shading does, and so do primary rays without the tile lists.
fn evaluates_every_object(settings: &RenderSettings) -> bool {
    settings.shading || !settings.culling().has(Stage::Tiles)
}

/// What the kernel key depends on of the device: whether it is a CPU adapter
/// (llvmpipe's unrolling) and whether it runs on OpenGL.
#[derive(Clone, Copy)]
struct DeviceKind {
    cpu_adapter: bool,
    opengl: bool,
}

/// The kernel that renders `scene` with `lighting` and `settings`: the uploaded key, with
/// llvmpipe's unrolling and the shading the settings ask for. On OpenGL no kernel walks
/// the objects' hierarchy: its evaluations over every object visit them in order, each
/// skipped by its own bound. Mesa's OpenGL (llvmpipe, through naga's GLSL) draws wrong
/// normals and materials, and counts every object, where the kernel walks it
/// (`tests/suite/gpu/devices.rs`); the walk only saves time, and never changes a value.
fn kernel_key(
    device: DeviceKind,
    scene: &Uploaded,
    lighting: &Lighting,
    settings: &RenderSettings,
    lists: Option<&TileLists>,
    pass: Pass,
) -> Result<KernelKey> {
    let full = scene.loop_iterations;
    let primary = lists.map_or(full, |lists| {
        let list = |t: &[u32; 2]| &lists.objects[t[0] as usize..(t[0] + t[1]) as usize];
        let cost = |t: &[u32; 2]| list(t).iter().map(|&o| scene.object_iterations[o as usize]).sum::<u64>();
        lists.ranges.iter().map(cost).max().unwrap_or(0)
    });
    let iterations = llvmpipe::LoopIterations { primary, full };
    let unroll = llvmpipe::unroll(device.cpu_adapter, settings, lighting, iterations)?;
    Ok(KernelKey {
        unroll,
        shading: settings.shading,
        hierarchy: scene.key.hierarchy && evaluates_every_object(settings) && !device.opengl,
        pass,
        ..scene.key
    })
}
