//! The kernel configurations that `cargo bench --bench occupancy` compares, the scenes it
//! compares them on, and how each configuration is set up on a renderer.
//! `tests/suite/occupancy.rs` includes this file, to check that every configuration draws the
//! baseline's picture.

use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::gpu::{KernelKind, Pass, Renderer};
use sdfmarch::scene::{
    Blend, Camera, Lighting, Material, NodeKind, Primitive, RenderSettings, Scene, SceneFile, Stage, Stages, Transform,
};

/// One configuration, compared against [`Variant::Baseline`]: the default compute pass,
/// 8x8 workgroups, the specialised kernel, the depth-minimal tape, culling on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variant {
    Baseline,
    /// Another workgroup shape.
    Workgroup([u32; 2]),
    /// Another kernel kind.
    Kernel(KernelKind),
    /// The fragment pass instead of the compute dispatch.
    Fragment,
    /// The tape in the order written ([`Tape::compile_as_written`]), its stack sized to fit.
    AsWritten,
    /// The same picture with the material evaluation compiled in: every other primitive
    /// gets a second material equal to the first.
    Materials,
    /// Depth only: no normals, materials, shadows or shading.
    DepthOnly,
    /// One culling stage off.
    Without(Stage),
    /// Every culling and pruning stage off.
    NoCulling,
}

/// The workgroup shapes compared; 8x8 is the baseline's.
pub const WORKGROUPS: [[u32; 2]; 8] = [[4, 4], [8, 4], [8, 8], [16, 8], [16, 16], [32, 8], [64, 1], [256, 1]];

impl Variant {
    /// Every variant, the baseline first.
    pub fn all() -> Vec<Variant> {
        let mut all = vec![Variant::Baseline];
        all.extend(WORKGROUPS.iter().filter(|&&w| w != Renderer::DEFAULT_WORKGROUP).map(|&w| Variant::Workgroup(w)));
        all.extend([
            Variant::Kernel(KernelKind::Generic),
            Variant::Kernel(KernelKind::Generated),
            Variant::Fragment,
            Variant::AsWritten,
            Variant::Materials,
            Variant::DepthOnly,
        ]);
        all.extend(Stage::ALL.into_iter().map(Variant::Without));
        all.push(Variant::NoCulling);
        all
    }

    /// What the variant compares: the table's first column.
    pub fn comparison(self) -> &'static str {
        match self {
            Variant::Baseline => "baseline",
            Variant::Workgroup(_) => "workgroup",
            Variant::Kernel(_) => "kernel",
            Variant::Fragment => "pass",
            Variant::AsWritten | Variant::Materials | Variant::DepthOnly => "stack and registers",
            Variant::Without(_) | Variant::NoCulling => "culling",
        }
    }

    /// The variant's name.
    pub fn name(self) -> String {
        match self {
            Variant::Baseline => "compute 8x8 specialised".into(),
            Variant::Workgroup([x, y]) => format!("{x}x{y}"),
            Variant::Kernel(kind) => kind.name().into(),
            Variant::Fragment => "fragment".into(),
            Variant::AsWritten => "tape as written".into(),
            Variant::Materials => "materials compiled in".into(),
            Variant::DepthOnly => "depth only".into(),
            Variant::Without(stage) => format!("without {}", stage.name()),
            Variant::NoCulling => "culling off".into(),
        }
    }
}

/// A scene, its view, and the same geometry with a second material.
pub struct Case {
    pub name: &'static str,
    pub scene: Scene,
    /// The scene with every other primitive on a second material equal to the first, so
    /// that the kernel carries materials for the same picture; `None` where the scene
    /// already has several materials, or one primitive.
    pub twin: Option<Scene>,
    pub camera: Camera,
    pub lighting: Lighting,
    pub settings: RenderSettings,
}

impl Case {
    /// A case of a scene file's scene, view, lighting and settings.
    pub fn new(name: &'static str, file: SceneFile) -> Case {
        let SceneFile { scene, camera, lighting, settings } = file;
        Case { name, twin: twin(&scene), scene, camera, lighting, settings }
    }

    /// A shipped scene of `examples/scenes/` (benchmarks and tests run in the package's
    /// root).
    pub fn shipped(name: &'static str) -> Case {
        Case::new(name, SceneFile::load(format!("examples/scenes/{name}.json")).expect("a shipped scene loads"))
    }

    /// One sphere of radius 1, seen from above the front.
    pub fn one_sphere() -> Case {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::new(0.8, 0.3, 0.2))).expect("a valid material");
        let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).expect("a valid sphere");
        scene.add_root(s).expect("a known node");
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO, 45.0);
        Case::new(
            "one sphere",
            SceneFile { scene, camera, lighting: Lighting::default(), settings: RenderSettings::default() },
        )
    }

    /// `n` spheres of radius 0.3 on a circle in one right-leaning quadratic smooth-union
    /// chain, `s0 ∪ (s1 ∪ (... ∪ s(n-1)))`: a stack of 2 values compiled shallow, `n`
    /// as written. Shaded, seen at an angle.
    pub fn right_chain(n: usize) -> Case {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::new(0.3, 0.6, 0.9))).expect("a valid material");
        let spheres: Vec<_> = (0..n)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / n as f32;
                let id = scene.add_primitive(Primitive::Sphere { radius: 0.3 }, m).expect("a valid sphere");
                let at = Vec3::new(a.cos(), a.sin(), 0.0) * 0.8;
                scene.set_transform(id, Transform::from_translation(at)).expect("a valid transform");
                id
            })
            .collect();
        let mut chain = spheres[n - 1];
        for &s in spheres[..n - 1].iter().rev() {
            chain = scene.add_blend(Blend::smooth_union(0.2), s, chain).expect("known nodes");
        }
        scene.add_root(chain).expect("a known node");
        let camera = Camera::perspective_degrees(Vec3::new(0.0, -2.4, 2.4), Vec3::ZERO, 45.0);
        Case::new(
            "right chain",
            SceneFile { scene, camera, lighting: Lighting::default(), settings: RenderSettings::default() },
        )
    }
}

/// `scene` with every other primitive on a second material equal to the first; `None`
/// where it has more than one material, or one primitive.
fn twin(scene: &Scene) -> Option<Scene> {
    let [material] = scene.materials() else { return None };
    let primitives: Vec<_> = scene
        .node_ids()
        .filter(|&id| matches!(scene.node(id).map(|n| n.kind), Ok(NodeKind::Primitive { .. })))
        .collect();
    if primitives.len() < 2 {
        return None;
    }
    let mut twin = scene.clone();
    let second = twin.add_material(*material).expect("a material the scene has");
    for &id in primitives.iter().skip(1).step_by(2) {
        twin.set_material(id, second).expect("a primitive of the scene");
    }
    Some(twin)
}

/// What [`apply`] set up: the settings to render with, and the stack the tape needs.
pub struct Prepared {
    pub settings: RenderSettings,
    pub stack: u32,
}

/// Sets `renderer` up for `variant` on `case` at `width` x `height`, uploading the tape;
/// `None` where the variant would repeat the baseline's work (materials on a scene that
/// has several, depth only on a depth-only view, the tape as written where it needs no
/// deeper stack).
pub fn apply(
    renderer: &mut Renderer,
    case: &Case,
    variant: Variant,
    [width, height]: [u32; 2],
) -> sdfmarch::Result<Option<Prepared>> {
    let [x, y] = match variant {
        Variant::Workgroup(w) => w,
        _ => Renderer::DEFAULT_WORKGROUP,
    };
    renderer.set_workgroup_size(x, y)?;
    renderer.set_kernel(match variant {
        Variant::Kernel(kind) => kind,
        _ => KernelKind::Specialised,
    });
    renderer.set_pass(if variant == Variant::Fragment { Pass::Fragment } else { Pass::Compute });
    let mut settings = RenderSettings { width, height, ..case.settings };
    let tape = match variant {
        Variant::AsWritten => {
            let written = Tape::compile_as_written(&case.scene)?;
            if written.max_depth() == Tape::compile(&case.scene)?.max_depth() {
                return Ok(None);
            }
            written
        }
        Variant::Materials => match &case.twin {
            Some(twin) if settings.shading => Tape::compile(twin)?,
            _ => return Ok(None),
        },
        _ => Tape::compile(&case.scene)?,
    };
    match variant {
        Variant::DepthOnly if !settings.shading => return Ok(None),
        Variant::DepthOnly => settings.shading = false,
        Variant::Without(stage) => settings.stages = Stages::ALL.without(stage),
        Variant::NoCulling => settings.cull = false,
        _ => {}
    }
    renderer.upload(&tape)?;
    Ok(Some(Prepared { settings, stack: tape.max_depth() }))
}
