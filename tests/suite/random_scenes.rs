//! Random scene trees (proptest): every primitive, blend and smooth kernel, with
//! translations, rotations and scales, as trees up to 8 levels deep and chains up to 64.
//! Each compiles, and every kernel kind built for it validates in naga; the tape's
//! ordering and union flattening leave the field as the tape as written has it (f64, at
//! points around the scene); a saved scene loads back equal; and the GPU draws the f32
//! CPU's picture within `common::agree::ROUNDING`, but for the rare pixels where rounding
//! flips how a contact settles, each path's depth there a contact of the pixel's cone.

use crate::common;

use common::agree::{Bound, ROUNDING, assert_agree};
use common::rays::Rays;
use common::scenes::sample_primitive;
use common::settings;
use glam::{DVec3, Quat, Vec3};
use proptest::prelude::*;
use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::distance;
use sdfmarch::gpu::{Kernel, KernelKey, KernelKind};
use sdfmarch::scene::{
    BlendOp, Camera, Lighting, Material, NodeId, PrimitiveKind, RenderSettings, Scene, SceneFile, SmoothKernel,
    Transform,
};

/// A node's place in its parent: translation, a rotation about an axis, uniform scale.
#[derive(Clone, Debug)]
struct Place {
    translation: [f32; 3],
    axis: [f32; 3],
    angle: f32,
    scale: f32,
}

/// A scene tree as proptest draws it.
#[derive(Clone, Debug)]
enum Tree {
    Leaf { kind: usize, material: usize, place: Place },
    Blend { op: usize, kernel: usize, k: f32, a: Box<Tree>, b: Box<Tree>, place: Place },
}

fn place() -> impl Strategy<Value = Place> {
    (prop::array::uniform3(-1.0f32..1.0), prop::array::uniform3(-1.0f32..1.0), -3.2f32..3.2, 0.5f32..1.5)
        .prop_map(|(translation, axis, angle, scale)| Place { translation, axis, angle, scale })
}

fn leaf() -> impl Strategy<Value = Tree> {
    (0..PrimitiveKind::ALL.len(), 0..2usize, place()).prop_map(|(kind, material, place)| Tree::Leaf {
        kind,
        material,
        place,
    })
}

/// A blend of `a` and `b`, of any operation and kernel.
fn blend_of(a: impl Strategy<Value = Tree>, b: impl Strategy<Value = Tree>) -> impl Strategy<Value = Tree> {
    (0..BlendOp::ALL.len(), 0..SmoothKernel::ALL.len(), 0.01f32..0.3, a, b, place())
        .prop_map(|(op, kernel, k, a, b, place)| Tree::Blend { op, kernel, k, a: Box::new(a), b: Box::new(b), place })
}

/// Trees up to 8 levels deep.
fn tree() -> impl Strategy<Value = Tree> {
    leaf().prop_recursive(8, 48, 2, |inner| blend_of(inner.clone(), inner))
}

/// Chains of 1 to 64 blends, each of the chain so far and a leaf, on either side: a chain
/// that keeps to `b` needs a stack as deep as itself.
fn chain() -> impl Strategy<Value = Tree> {
    let link = (0..BlendOp::ALL.len(), 0..SmoothKernel::ALL.len(), 0.01f32..0.3, leaf(), place(), any::<bool>());
    (leaf(), prop::collection::vec(link, 1..64)).prop_map(|(first, links)| {
        links.into_iter().fold(first, |chain, (op, kernel, k, leaf, place, chain_as_b)| {
            let (a, b) = if chain_as_b { (leaf, chain) } else { (chain, leaf) };
            Tree::Blend { op, kernel, k, a: Box::new(a), b: Box::new(b), place }
        })
    })
}

impl Tree {
    fn add(&self, scene: &mut Scene, materials: &[sdfmarch::scene::MaterialId]) -> NodeId {
        let (id, place) = match self {
            Tree::Leaf { kind, material, place } => {
                (scene.add_primitive(sample_primitive(PrimitiveKind::ALL[*kind]), materials[*material]).unwrap(), place)
            }
            Tree::Blend { op, kernel, k, a, b, place } => {
                let (a, b) = (a.add(scene, materials), b.add(scene, materials));
                let blend = common::blend(BlendOp::ALL[*op], *k, SmoothKernel::ALL[*kernel]);
                (scene.add_blend(blend, a, b).unwrap(), place)
            }
        };
        let axis = Vec3::from_array(place.axis).try_normalize().unwrap_or(Vec3::Y);
        let transform = Transform {
            translation: Vec3::from_array(place.translation),
            rotation: Quat::from_axis_angle(axis, place.angle),
            scale: place.scale,
        };
        scene.set_transform(id, transform).unwrap();
        id
    }

    /// The scene of this tree, as its one root, with two materials.
    fn scene(&self) -> Scene {
        let mut scene = Scene::new();
        let materials = [Vec3::new(0.8, 0.3, 0.2), Vec3::new(0.2, 0.5, 0.8)]
            .map(|albedo| scene.add_material(Material::new(albedo)).unwrap());
        let root = self.add(&mut scene, &materials);
        scene.add_root(root).unwrap();
        scene
    }
}

/// Where every case's eye looks from: the scene's bounds are within a few units of the
/// origin.
const EYE: Vec3 = Vec3::new(2.0, 1.5, 4.0);

/// The view of every case: from `EYE` at the origin.
fn camera() -> Camera {
    Camera::perspective_degrees(EYE, Vec3::ZERO, 55.0)
}

/// The view from `EYE`'s direction, drawn back until the f64 field at the eye is at
/// least a third of the eye's distance from the origin. Every hit is then at least that
/// far along its ray (the field is a lower bound of the distance to its surface), so its
/// point lies within `|eye| + t <= 4 t` of the origin: the views for which `ROUNDING`'s
/// depth bound is derived. A surface 0.08 from an eye 4.7 from the origin puts `|p| / t`
/// at 55, where f32 rounding moves a contact 3.3e-3 relative (a tree drawn once).
/// `None` where twelve pulls, to 15 times `EYE`'s distance, leave the eye unclear: a
/// plane or a half-space's complement that holds or nears the eye from every distance.
fn clear_camera(tape: &Tape) -> Option<Camera> {
    let mut eye = EYE;
    for _ in 0..=12 {
        if distance(tape, eye.as_dvec3()) >= eye.length() as f64 / 3.0 {
            return Some(Camera::perspective_degrees(eye, Vec3::ZERO, 55.0));
        }
        eye *= 1.25;
    }
    None
}

/// Compiles, validates each kernel kind, compares the field with the tape as written and
/// round-trips the file.
fn check_cpu(tree: &Tree) -> Tape {
    let scene = tree.scene();
    let tape = Tape::compile(&scene).expect("a random tree compiles");
    for kind in [KernelKind::Specialised, KernelKind::Generic, KernelKind::Generated] {
        let key = KernelKey::for_tape(&tape, kind, 1).unwrap();
        Kernel::assemble_for(key, &tape).unwrap().validate().unwrap_or_else(|e| panic!("{kind:?}: {e}"));
    }
    let written = Tape::compile_as_written(&scene).unwrap();
    let mut rng = common::Rng::new(tape.len() as u64);
    for _ in 0..64 {
        let p = DVec3::new(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), rng.range(-4.0, 4.0));
        let (d, w) = (distance(&tape, p), distance(&written, p));
        assert!((d - w).abs() <= 1e-9 * (1.0 + w.abs()), "at {p}: {d} against {w} as written");
    }
    let file =
        SceneFile { scene, camera: camera(), lighting: Lighting::default(), settings: RenderSettings::default() };
    assert_eq!(SceneFile::from_json(&file.to_json()).unwrap(), file, "a saved scene loads back equal");
    tape
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_trees_compile_validate_and_keep_their_field(tree in tree()) {
        check_cpu(&tree);
    }

    #[test]
    fn random_chains_compile_validate_and_keep_their_field(chain in chain()) {
        check_cpu(&chain);
    }
}

proptest! {
    // A pipeline per kernel key: the generic kernel keeps them to one per stack depth.
    #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_trees_render_on_the_gpu_as_on_the_cpu(tree in tree()) {
        let tape = check_cpu(&tree);
        let Some(mut r) = common::gpu::shared() else { return Ok(()) };
        r.set_kernel(KernelKind::Generic);
        let Some(camera) = clear_camera(&tape) else {
            return Err(TestCaseError::reject("no view keeps every hit as far from the eye as ROUNDING assumes"));
        };
        let (lighting, s) = (Lighting::default(), settings(32));
        let gpu = common::gpu::gpu_frame(&mut r, &tape, &camera, &lighting, &s);
        let cpu = sdfmarch::cpu::render::<f32>(&tape, &camera, &lighting, &s).unwrap();
        // Hit and miss, colours and surfaces to rounding; depths below.
        assert_agree("a random tree", &gpu, &cpu, Bound { depth_rel: f64::INFINITY, ..ROUNDING });
        assert_flips_are_contacts(&tape, &camera, &s, &gpu, &cpu);
    }
}

/// The GPU's depths are the f32 CPU's within `ROUNDING`'s bound but where a discrete
/// decision flipped: whether a ray crosses a surface it grazes or settles on its cone's
/// contact, which rounding decides where a value lies within it of the threshold
/// (`common::agree::ROUNDING`), and which moves the depth along a grazing ray by up to the
/// tolerance over the sine of its angle to the surface, past any fixed band. Both depths
/// must then be contacts of the pixel's cone: the
/// f64 field at each within the hit tolerance there (`common::rays`, independent of the
/// renderer's), with the `1e-6 t` to which a refinement settles and the `f32` depth is
/// stored. And the flips stay rare: at most 1% of the pixels. Rounding alone flips a few
/// in a thousand of a view whose rays graze many thin shells (two of 1024 on a drawn tree
/// of a torus slice xor a sphere), where a path that settled contacts otherwise by design
/// would move most of them.
fn assert_flips_are_contacts(tape: &Tape, camera: &Camera, s: &RenderSettings, gpu: &Frame, cpu: &Frame) {
    let rays = Rays::new(camera, s.width, s.height);
    let mut flips = 0;
    for (k, (&g, &c)) in gpu.depth.iter().zip(&cpu.depth).enumerate() {
        if !(g.is_finite() && c.is_finite()) || ((g - c).abs() / c.max(1e-6)) as f64 <= ROUNDING.depth_rel {
            continue;
        }
        flips += 1;
        let (i, j) = (k as u32 % s.width, k as u32 / s.width);
        let (o, d) = rays.ray(i, j);
        for (path, t) in [("gpu", g as f64), ("cpu-f32", c as f64)] {
            let field = distance(tape, o + d * t);
            let allowed = rays.tol(s.epsilon as f64, t, d) + 1e-6 * t;
            assert!(
                field.abs() <= allowed,
                "{path}: pixel ({i}, {j}) at {t}: the field is {field:e}, over {allowed:e}"
            );
        }
    }
    assert!(flips * 100 <= gpu.depth.len(), "{flips} pixels' depths differ past ROUNDING");
}
