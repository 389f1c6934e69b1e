//! Rendering anywhere with one call: a hardware GPU adapter where there is one, else the
//! CPU path, saying which and why.

use crate::compile::Tape;
use crate::gpu::Renderer;
use crate::scene::{Camera, Lighting, Region, RenderSettings};
use crate::{Error, Frame, GpuError, Result};

/// Where an [`AutoRenderer`] renders, and why. Its `Display` is one sentence, for a log.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Choice {
    /// A GPU adapter, by name: a hardware one where [`AutoRenderer::new`] chose it, any
    /// where the caller gave it (`AutoRenderer::from(renderer)`).
    Gpu {
        /// The adapter's name and backend.
        adapter: String,
    },
    /// The CPU path in `f32` ([`cpu::render`](crate::cpu::render)): on the same cores it
    /// is faster than a software adapter such as llvmpipe.
    Cpu {
        /// Why no adapter serves: none found, a software one only, or one that lacks what
        /// the kernel needs.
        reason: String,
    },
}

impl std::fmt::Display for Choice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Choice::Gpu { adapter } => write!(f, "the adapter {adapter}"),
            Choice::Cpu { reason } => write!(f, "the CPU path, since {reason}"),
        }
    }
}

/// A renderer that runs wherever the program does: on a hardware GPU adapter where wgpu
/// finds one ([`Renderer::headless`]), and else on the CPU path, whose frames the GPU's
/// match within the rounding bounds the GPU tests hold them to (`docs/reliability.md`),
/// with the same [`RenderStats`](crate::RenderStats).
/// A software adapter is passed over, since the CPU path is faster on the same cores;
/// [`Renderer::headless`] takes it where a GPU is wanted whatever it is.
///
/// ```
/// use sdfmarch::AutoRenderer;
/// use sdfmarch::compile::Tape;
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::scene::{Camera, Lighting, Material, Primitive, RenderSettings, Scene};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let m = scene.add_material(Material::new(Vec3::new(0.8, 0.3, 0.1)))?;
/// let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m)?;
/// scene.add_root(ball)?;
///
/// let mut renderer = AutoRenderer::new()?;
/// println!("rendering on {}", renderer.choice());
/// renderer.upload(&Tape::compile(&scene)?)?;
/// let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0);
/// let settings = RenderSettings { width: 32, height: 32, ..RenderSettings::default() };
/// let frame = renderer.render(&camera, &Lighting::default(), &settings)?;
/// // The sphere's front: 4 from the eye on the axis, 4.0034 on this pixel's ray.
/// assert!((frame.depth[16 * 32 + 16] - 4.0034).abs() < 1e-4);
/// # Ok(())
/// # }
/// ```
pub struct AutoRenderer {
    choice: Choice,
    path: Path,
}

/// The path an [`AutoRenderer`] chose, with what it renders.
enum Path {
    Gpu(Box<Renderer>),
    /// The CPU path renders the last uploaded tape.
    Cpu(Option<Box<Tape>>),
}

impl AutoRenderer {
    /// Chooses: a hardware adapter where wgpu finds one and it can run the kernel, else
    /// the CPU path. Fails only where a found adapter fails otherwise (a shader or
    /// driver error), since that is a bug to report, not a machine without a GPU.
    pub fn new() -> Result<AutoRenderer> {
        AutoRenderer::choose(Renderer::headless())
    }

    /// The CPU path, whatever adapters there are.
    pub fn cpu() -> AutoRenderer {
        AutoRenderer { choice: Choice::Cpu { reason: "the caller chose it".into() }, path: Path::Cpu(None) }
    }

    /// What [`AutoRenderer::new`] makes of what [`Renderer::headless`] returned.
    fn choose(found: Result<Renderer>) -> Result<AutoRenderer> {
        let cpu = |reason: String| Ok(AutoRenderer { choice: Choice::Cpu { reason }, path: Path::Cpu(None) });
        match found {
            Ok(r) if r.is_software() => cpu(format!("the only adapter, {}, is a software one", r.adapter_name())),
            Ok(r) => Ok(AutoRenderer::from(r)),
            Err(e @ Error::Gpu(GpuError::NoAdapter(_) | GpuError::RequestDevice(_) | GpuError::Unsupported { .. })) => {
                cpu(format!("no adapter serves: {e}"))
            }
            Err(e) => Err(e),
        }
    }

    /// Where it renders, and why.
    pub fn choice(&self) -> &Choice {
        &self.choice
    }

    /// The GPU renderer, where it chose one: for its settings (the kernel, the
    /// workgroup) and its device.
    pub fn gpu(&mut self) -> Option<&mut Renderer> {
        match &mut self.path {
            Path::Gpu(r) => Some(r),
            Path::Cpu(_) => None,
        }
    }

    /// Makes `tape` the scene that [`AutoRenderer::render`] draws: uploaded to the GPU, or
    /// kept for the CPU path.
    pub fn upload(&mut self, tape: &Tape) -> Result<()> {
        match &mut self.path {
            Path::Gpu(r) => r.upload(tape),
            Path::Cpu(kept) => {
                *kept = Some(Box::new(tape.clone()));
                Ok(())
            }
        }
    }

    /// Renders the uploaded scene; [`GpuError::NothingUploaded`] before any upload, on
    /// either path.
    pub fn render(&mut self, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<Frame> {
        self.render_region(camera, lighting, settings, Region::whole(settings))
    }

    /// Renders `region` of the image, whose pixels are the whole image's there
    /// ([`Region`]), as [`AutoRenderer::render`] renders the whole.
    pub fn render_region(
        &mut self,
        camera: &Camera,
        lighting: &Lighting,
        settings: &RenderSettings,
        region: Region,
    ) -> Result<Frame> {
        match &mut self.path {
            Path::Gpu(r) => r.render_region(camera, lighting, settings, region),
            Path::Cpu(Some(tape)) => crate::cpu::render_region::<f32>(tape, camera, lighting, settings, region),
            Path::Cpu(None) => Err(GpuError::NothingUploaded.into()),
        }
    }
}

impl From<Renderer> for AutoRenderer {
    /// The caller's GPU renderer (on their device, or a software adapter they chose).
    fn from(renderer: Renderer) -> Self {
        let choice = Choice::Gpu { adapter: renderer.adapter_name().into() };
        AutoRenderer { choice, path: Path::Gpu(Box::new(renderer)) }
    }
}

#[cfg(test)]
mod tests {
    use super::{AutoRenderer, Choice};
    use crate::{Error, GpuError, SceneError};

    /// A machine without an adapter gets the CPU path, saying why; an error that is no
    /// lack of an adapter is returned, not hidden behind the CPU path.
    #[test]
    fn no_adapter_chooses_the_cpu_path_and_other_errors_are_returned() {
        let none = Error::Gpu(GpuError::DeviceLimit { what: "x", value: 2, limit: 1 });
        assert!(matches!(AutoRenderer::choose(Err(none)), Err(Error::Gpu(GpuError::DeviceLimit { .. }))));
        let scene = Error::Scene(SceneError::TapeTooLarge { what: "instructions", needed: 2, limit: 1 });
        assert!(AutoRenderer::choose(Err(scene)).is_err());
        let unsupported = GpuError::Unsupported { format: wgpu::TextureFormat::Rgba8Unorm, target: "colour target" };
        let auto = AutoRenderer::choose(Err(unsupported.into())).unwrap();
        let Choice::Cpu { reason } = auto.choice() else { panic!("{:?}", auto.choice()) };
        assert!(reason.contains("colour target"), "{reason}");
        assert!(auto.choice().to_string().starts_with("the CPU path, since no adapter serves: "), "{}", auto.choice());
    }
}
