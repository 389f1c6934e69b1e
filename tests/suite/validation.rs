//! Bad input to the scene builder is refused with an error that names the node or
//! material and the field: primitive parameters, transforms and materials, each against a
//! hand-written table. (`tests/suite/blends.rs` checks blend radii.)

use crate::common;

use glam::{Quat, Vec3};
use sdfmarch::compile::Tape;
use sdfmarch::scene::{Blend, Camera, Material, NodeKind, Primitive, Scene, SceneFile, Transform};
use sdfmarch::{Error, SceneError};

fn invalid_field(result: sdfmarch::Result<sdfmarch::scene::NodeId>) -> (usize, String) {
    match result {
        Err(Error::Scene(SceneError::InvalidNode { node, field, .. })) => (node.index(), field),
        other => panic!("expected an InvalidNode error, got {other:?}"),
    }
}

/// Bad primitive parameters are rejected with `InvalidNode` naming the field, a vector's
/// component (hand-written table).
#[test]
fn validation_names_the_primitive_field() {
    let v = Vec3::new;
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let bad: &[(Primitive, &str)] = &[
        (Primitive::Sphere { radius: -1.0 }, "radius"),
        (Primitive::Sphere { radius: nan }, "radius"),
        (Primitive::Sphere { radius: inf }, "radius"),
        (Primitive::Box { half_extents: v(1.0, -0.5, 1.0) }, "half_extents.y"),
        (Primitive::Box { half_extents: v(1.0, nan, 1.0) }, "half_extents.y"),
        (Primitive::RoundBox { half_extents: v(1.0, 1.0, 1.0), radius: -0.1 }, "radius"),
        (Primitive::RoundBox { half_extents: v(1.0, 0.5, 1.0), radius: 0.6 }, "radius"),
        (Primitive::BoxFrame { half_extents: v(1.0, 0.5, 1.0), thickness: 0.6 }, "thickness"),
        (Primitive::BoxFrame { half_extents: v(1.0, 0.5, 1.0), thickness: nan }, "thickness"),
        (Primitive::Torus { major_radius: -1.0, minor_radius: 0.2 }, "major_radius"),
        (Primitive::Torus { major_radius: 1.0, minor_radius: nan }, "minor_radius"),
        (Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.2, half_angle: 3.5 }, "half_angle"),
        (Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.2, half_angle: -0.1 }, "half_angle"),
        (Primitive::Capsule { a: v(nan, 0.0, 0.0), b: Vec3::ONE, radius: 0.1 }, "a.x"),
        (Primitive::Capsule { a: Vec3::ZERO, b: v(0.0, inf, 0.0), radius: 0.1 }, "b.y"),
        (Primitive::Capsule { a: Vec3::ZERO, b: Vec3::ONE, radius: -0.1 }, "radius"),
        (Primitive::VerticalCapsule { half_height: -1.0, radius: 0.1 }, "half_height"),
        (Primitive::Cylinder { half_height: 1.0, radius: -0.1 }, "radius"),
        (Primitive::RoundedCylinder { half_height: 1.0, radius: 0.5, rounding: 0.6 }, "rounding"),
        (Primitive::Ellipsoid { radii: v(1.0, 0.0, 1.0) }, "radii.y"),
        (Primitive::Ellipsoid { radii: v(1.0, 1.0, -2.0) }, "radii.z"),
        (Primitive::HexPrism { apothem: -0.5, half_length: 1.0 }, "apothem"),
        (Primitive::HexPrism { apothem: 0.5, half_length: nan }, "half_length"),
        (Primitive::TriPrism { radius: -0.5, half_length: 1.0 }, "radius"),
        (Primitive::Cone { radius: 0.0, height: 1.0 }, "radius"),
        (Primitive::Cone { radius: 1.0, height: 0.0 }, "height"),
        (Primitive::CappedCone { half_height: 0.0, bottom_radius: 1.0, top_radius: 0.5 }, "half_height"),
        (Primitive::CappedCone { half_height: 1.0, bottom_radius: -1.0, top_radius: 0.5 }, "bottom_radius"),
        (Primitive::CappedCone { half_height: 1.0, bottom_radius: 1.0, top_radius: nan }, "top_radius"),
        (Primitive::Plane { normal: Vec3::ZERO, offset: 0.0 }, "normal"),
        (Primitive::Plane { normal: v(0.0, nan, 0.0), offset: 0.0 }, "normal.y"),
        (Primitive::Plane { normal: Vec3::Y, offset: inf }, "offset"),
    ];
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let ok = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    for (shape, field) in bad {
        assert_eq!(invalid_field(scene.add_primitive(*shape, m)), (1, field.to_string()), "{shape:?}");
        // The same check guards parameter edits, and leaves the node as it was.
        assert_eq!(invalid_field(scene.set_shape(ok, *shape).map(|_| ok)), (0, field.to_string()), "{shape:?}");
    }
    assert_eq!(scene.nodes().len(), 1, "rejected nodes are not added");
    assert_eq!(scene.nodes()[0].kind, NodeKind::Primitive { shape: Primitive::Sphere { radius: 1.0 }, material: m });
}

/// Bad transforms are rejected naming `transform.*` (zero or NaN quaternion, non-positive scale).
#[test]
fn validation_names_the_transform_field() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let shape = Primitive::Sphere { radius: 1.0 };
    let bad = [
        (Transform { rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), ..Transform::IDENTITY }, "transform.rotation"),
        (
            Transform { rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), ..Transform::IDENTITY },
            "transform.rotation.x",
        ),
        (Transform::from_scale(0.0), "transform.scale"),
        (Transform::from_scale(-2.0), "transform.scale"),
        (Transform::from_scale(f32::NAN), "transform.scale"),
        (Transform::from_scale(f32::INFINITY), "transform.scale"),
        (Transform::from_translation(Vec3::new(0.0, f32::INFINITY, 0.0)), "transform.translation.y"),
    ];
    let ok = scene.add_primitive(shape, m).unwrap();
    for (t, field) in bad {
        assert_eq!(invalid_field(scene.set_transform(ok, t).map(|_| ok)), (0, field.to_string()), "{t:?}");
    }
    // Any non-zero quaternion length is accepted, one whose square underflows f32 too: a
    // quarter turn about y of length 1e-30 turns the sphere as the unit one does.
    let other = scene.add_primitive(shape, m).unwrap();
    scene.set_transform(other, Transform::from_rotation(Quat::from_xyzw(0.0, 0.0, 0.0, 3.0))).unwrap();
    assert_eq!(scene.nodes().len(), 2);
    assert!(scene.nodes()[0].transform.is_identity());
    let half = std::f32::consts::FRAC_1_SQRT_2 * 1e-30;
    let (tiny, unit) = (Quat::from_xyzw(0.0, half, 0.0, half), Quat::from_rotation_y(std::f32::consts::FRAC_PI_2));
    let boxes = [tiny, unit].map(|rotation| {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let b = s.add_primitive(Primitive::Box { half_extents: Vec3::new(1.0, 0.5, 0.25) }, m).unwrap();
        s.set_transform(b, Transform { rotation, ..Transform::IDENTITY }).expect("a tiny rotation is accepted");
        s.add_root(b).unwrap();
        Tape::compile(&s).unwrap()
    });
    // The box turned a quarter about y reaches 1 along z, and 0.25 along x.
    for (p, d) in [(glam::DVec3::new(0.0, 0.0, 2.0), 1.0), (glam::DVec3::new(2.0, 0.0, 0.0), 1.75)] {
        for tape in &boxes {
            assert!((sdfmarch::cpu::distance(tape, p) - d).abs() < 1e-6, "at {p}");
        }
    }
}

/// A plane's normal of any non-zero length is accepted, one whose square underflows f32
/// too, and is the unit normal's plane.
#[test]
fn a_tiny_plane_normal_is_a_normal() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let plane = scene.add_primitive(Primitive::Plane { normal: Vec3::new(1e-30, 1e-30, 0.0), offset: 0.5 }, m).unwrap();
    scene.add_root(plane).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let p = glam::DVec3::new(1.0, 1.0, 3.0);
    let d = sdfmarch::cpu::distance(&tape, p);
    assert!((d - (2f64.sqrt() + 0.5)).abs() < 1e-6, "{d}");
}

/// Bad material fields are rejected with `InvalidMaterial` naming the field.
#[test]
fn validation_names_the_material_field() {
    let mut scene = Scene::new();
    let cases = [
        (Material::new(Vec3::new(1.5, 0.0, 0.0)), "albedo.r"),
        (Material::new(Vec3::new(0.0, f32::NAN, 0.0)), "albedo.g"),
        (Material::new(Vec3::new(0.0, 0.0, -0.1)), "albedo.b"),
        (Material { roughness: 2.0, ..Material::new(Vec3::ONE) }, "roughness"),
        (Material { metalness: -1.0, ..Material::new(Vec3::ONE) }, "metalness"),
    ];
    for (mat, field) in cases {
        match scene.add_material(mat) {
            Err(Error::Scene(SceneError::InvalidMaterial { material, field: got, .. })) => {
                assert_eq!((material.index(), got.as_str()), (0, field));
            }
            other => panic!("{mat:?}: expected InvalidMaterial, got {other:?}"),
        }
    }
    assert!(scene.materials().is_empty());
}

/// `Scene::set_material` changes a primitive's material, refuses a blend naming the field,
/// and refuses a material the scene does not have (its clone's), keeping the node as it
/// was.
#[test]
fn set_material_checks_its_node_and_material() {
    let mut scene = Scene::new();
    let red = scene.add_material(Material::new(Vec3::new(1.0, 0.0, 0.0))).unwrap();
    let blue = scene.add_material(Material::new(Vec3::new(0.0, 0.0, 1.0))).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, red).unwrap();
    let b = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, red).unwrap();
    let both = scene.add_blend(Blend::union(), a, b).unwrap();
    scene.set_material(b, blue).unwrap();
    assert!(matches!(scene.node(b).unwrap().kind, NodeKind::Primitive { material, .. } if material == blue));
    assert_eq!(invalid_field(scene.set_material(both, blue).map(|_| both)), (both.index(), "material".into()));
    let mut other = scene.clone();
    let unknown = other.add_material(Material::new(Vec3::ONE)).unwrap();
    assert!(matches!(scene.set_material(a, unknown), Err(Error::Scene(SceneError::ForeignHandle { .. }))));
    assert!(matches!(scene.node(a).unwrap().kind, NodeKind::Primitive { material, .. } if material == red));
}

/// A field error on its own (from `validate`) says which field and why, and is an error
/// that `?` can box.
#[test]
fn field_errors_display_their_field() {
    let err = Primitive::Sphere { radius: -1.0 }.validate().unwrap_err();
    assert_eq!(err.to_string(), "`radius` must not be negative, not -1");
    let boxed: Box<dyn std::error::Error> = Box::new(err);
    assert!(boxed.source().is_none());
}

/// Messages that say what is wrong (issue 17, "Clear messages"): a zero workgroup side is
/// not "over the device limit", a tiny `up` is a direction like any other, and a file
/// that starts with a UTF-8 byte-order mark reads as the same file without it.
#[test]
fn messages_say_what_is_wrong() {
    let tiny =
        Camera::perspective_degrees(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, 40.0).with_up(Vec3::new(0.0, 1e-7, 0.0));
    assert!(tiny.validate().is_ok(), "a short up vector is a direction");
    let unit = tiny.with_up(Vec3::Y);
    let (a, b) = (tiny.ray(3, 5, 16, 16).1, unit.ray(3, 5, 16, 16).1);
    assert!((a - b).length() < 1e-12, "the same rays: {a} against {b}");
    let e = tiny.with_up(Vec3::ZERO).validate().unwrap_err().to_string();
    assert!(e.contains("camera.up") && e.contains("zero"), "{e}");

    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenes/primitives.json")).unwrap();
    let with_bom = format!("\u{feff}{text}");
    assert_eq!(SceneFile::from_json(&with_bom).unwrap(), SceneFile::from_json(&text).unwrap());

    // A handle the scene does not have names the call it was passed to: one of a clone
    // that grew past it (a scene of its own), and one of another scene.
    let mut small = Scene::new();
    let mut grown = small.clone();
    let m = grown.add_material(Material::new(Vec3::ONE)).unwrap();
    let ids: Vec<_> = (0..10).map(|_| grown.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap()).collect();
    let e = small.add_root(ids[9]).unwrap_err().to_string();
    assert_eq!(e, "`Scene::add_root` refers to node 9 of another scene: a scene takes only its own handles");
    let e = small.set_transform(ids[9], Transform::IDENTITY).unwrap_err().to_string();
    assert!(e.starts_with("`Scene::set_transform` refers to node 9"), "{e}");
    let e = Scene::new().add_root(ids[1]).unwrap_err().to_string();
    assert_eq!(e, "`Scene::add_root` refers to node 1 of another scene: a scene takes only its own handles");

    if let Some(mut r) = common::gpu::shared() {
        let e = r.set_workgroup_size(0, 8).unwrap_err().to_string();
        assert!(e.contains("at least 1") && !e.contains("device limit"), "{e}");
    }
}

/// A handle is its scene's (issue 17): another scene refuses it, even where its index is
/// in range there, naming it as another scene's; the scene's clones accept it.
#[test]
fn handles_of_another_scene_are_refused() {
    let build = || {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let ids: Vec<_> = (0..3).map(|_| s.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap()).collect();
        (s, m, ids)
    };
    let (mut a, ma, a_ids) = build();
    let (mut b, mb, b_ids) = build();
    assert_eq!(a, b, "built alike, the scenes are equal");
    let refused = |r: sdfmarch::Result<()>, what: &str| {
        let e = r.unwrap_err().to_string();
        assert!(e.contains("of another scene: a scene takes only its own handles"), "{what}: {e}");
    };
    refused(b.add_root(a_ids[1]), "add_root");
    refused(b.set_transform(a_ids[1], Transform::IDENTITY), "set_transform");
    refused(b.set_shape(a_ids[1], Primitive::Sphere { radius: 2.0 }), "set_shape");
    refused(b.set_material(b_ids[1], ma), "set_material with a material of another scene");
    refused(b.add_primitive(Primitive::Sphere { radius: 1.0 }, ma).map(drop), "add_primitive");
    refused(b.add_blend(Blend::union(), a_ids[0], b_ids[1]).map(drop), "add_blend");
    assert!(b.node(a_ids[2]).is_err());
    assert_eq!(b.nodes().len(), 3, "nothing refused was added");
    // The scene's own handles, and its clone, still work.
    b.add_root(b_ids[1]).unwrap();
    b.add_blend(Blend::union(), b_ids[0], b_ids[2]).unwrap();
    b.set_material(b_ids[0], mb).unwrap();
    let mut copy = a.clone();
    copy.add_root(a_ids[1]).unwrap();
    a.add_root(a_ids[1]).unwrap();
    assert_eq!(a, copy);
}

/// A clone shares its original's nodes and materials as they were when it was cloned,
/// and takes the original's handles to them, as its own clones do; what either adds
/// after is its own, since there the same index names different nodes: each refuses
/// the other's, as another scene's (issue 31).
#[test]
fn clones_take_only_the_handles_they_share() {
    let mut original = Scene::new();
    let m = original.add_material(Material::new(Vec3::ONE)).unwrap();
    let shared = original.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let mut clone = original.clone();
    let theirs = clone.add_primitive(Primitive::Sphere { radius: 2.0 }, m).unwrap();
    let mine = original.add_primitive(Primitive::Box { half_extents: Vec3::ONE }, m).unwrap();
    assert_eq!((theirs.index(), mine.index()), (1, 1), "one index, two nodes");
    let refused = |r: sdfmarch::Result<()>, what: &str| {
        let e = r.unwrap_err().to_string();
        assert!(e.contains("of another scene: a scene takes only its own handles"), "{what}: {e}");
    };
    refused(original.add_root(theirs), "the clone's new node in the original");
    refused(clone.add_root(mine), "the original's new node in the clone");
    refused(original.add_blend(Blend::union(), shared, theirs).map(drop), "a blend of the clone's node");
    let clone_material = clone.add_material(Material::new(Vec3::ZERO)).unwrap();
    refused(original.set_material(shared, clone_material), "the clone's new material");
    // What they share, by the original's handles, in the clone and the clone's clone.
    clone.set_transform(shared, Transform::from_translation(Vec3::X)).unwrap();
    clone.add_blend(Blend::union(), shared, theirs).unwrap();
    let mut grandchild = clone.clone();
    grandchild.add_root(shared).unwrap();
    grandchild.add_root(theirs).unwrap();
    refused(grandchild.add_root(mine), "the original's new node in the clone's clone");
    assert_eq!(grandchild.node(shared).unwrap().transform, Transform::from_translation(Vec3::X));
    original.add_root(shared).unwrap();
}

/// Values the `f32` path cannot represent are refused, naming the node and field, where
/// each used to pass and render a wrong picture: sizes below the smallest normal `f32`, a
/// blend thickness whose kernel overflows, transforms whose composed scale leaves `f32`'s
/// range though each scale alone is valid, and a `max_distance` whose squares overflow. Composed scales inside the range keep
/// the closed-form distance.
#[test]
fn values_beyond_f32_are_refused() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let one = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let tiny = Primitive::Ellipsoid { radii: Vec3::new(1e-40, 1.0, 1.0) };
    assert_eq!(invalid_field(scene.add_primitive(tiny, m)), (1, "radii.x".into()));
    // Radii 2^126 apart are the most the f32 path scales by: 1.2e-38 (just over f32's
    // smallest normal) beside 2 is over it, beside 1 within it.
    let flat = Primitive::Ellipsoid { radii: Vec3::new(1.2e-38, 2.0, 1.0) };
    assert_eq!(invalid_field(scene.add_primitive(flat, m)), (1, "radii".into()));
    let within = Primitive::Ellipsoid { radii: Vec3::new(1.2e-38, 1.0, 1.0) };
    assert!(scene.clone().add_primitive(within, m).is_ok());
    assert_eq!(invalid_field(scene.add_primitive(Primitive::Sphere { radius: 1e-40 }, m)), (1, "radius".into()));
    let e = scene.set_transform(one, Transform::from_scale(1e-40)).unwrap_err().to_string();
    assert!(e.contains("transform.scale") && e.contains("smallest normal"), "{e}");
    let other = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let thick = scene.add_blend(Blend::smooth_union(1e38), one, other).map(|_| one);
    assert_eq!(invalid_field(thick), (2, "k".into()));

    // Nested scales, each valid alone, their product not, as intersections and as unions
    // (which the compiler opens into objects); 22 levels, the outer 11 scaling down and
    // the inner 11 up, each with a sphere that is the unit sphere in world units.
    for blend in [Blend::intersection(), Blend::union()] {
        for (down, up, ok) in [(1e-10f32, 1e10f32, false), (0.1, 10.0, true)] {
            let scale = |level: usize| if level < 11 { up } else { down };
            let world = |level: usize| (level..22).map(|l| scale(l) as f64).product::<f64>();
            let mut s = Scene::new();
            let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
            let unit = |s: &mut Scene, world: f64| {
                let radius = if ok { (1.0 / world) as f32 } else { 1.0 };
                s.add_primitive(Primitive::Sphere { radius }, m).unwrap()
            };
            let mut node = unit(&mut s, world(0));
            let mut ids = Vec::new();
            for level in 0..22 {
                let other = unit(&mut s, world(level));
                node = s.add_blend(blend, node, other).unwrap();
                s.set_transform(node, Transform::from_scale(scale(level))).unwrap();
                ids.push(node);
            }
            s.add_root(node).unwrap();
            match Tape::compile(&s) {
                Ok(tape) if ok => {
                    let d = sdfmarch::cpu::distance::<f64>(&tape, sdfmarch::cpu::v3(0.0, 3.0, 0.0));
                    let d32 = sdfmarch::cpu::distance::<f32>(&tape, sdfmarch::cpu::v3(0.0, 3.0, 0.0));
                    assert!(
                        (d - 2.0).abs() < 1e-4 && (d32 - 2.0).abs() < 1e-4,
                        "{blend:?}: {d}, {d32} at 3 from a unit sphere"
                    );
                }
                Err(Error::Scene(SceneError::InvalidNode { node, field, reason })) if !ok => {
                    assert_eq!(field, "transform.scale");
                    assert!(ids[..21].contains(&node) && reason.contains("composes"), "{node:?}: {reason}");
                }
                other => panic!("{blend:?} with scales {down:e} and {up:e}: {:?}", other.map(|_| ())),
            }
        }
    }

    // A ray length whose squared coordinates overflow f32.
    let far = sdfmarch::scene::RenderSettings { max_distance: 1e30, ..Default::default() };
    let e = far.validate().unwrap_err().to_string();
    assert!(e.contains("max_distance") && e.contains("1e18"), "{e}");
    assert!(sdfmarch::scene::RenderSettings { max_distance: 1e18, ..far }.validate().is_ok());

    // A thickness valid in its node's frame, too thick in the world's.
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
    let (a, b) = (
        s.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap(),
        s.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap(),
    );
    let smooth = s.add_blend(Blend::smooth_union(1e37), a, b).unwrap();
    let c = s.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let outer = s.add_blend(Blend::intersection(), smooth, c).unwrap();
    s.set_transform(outer, Transform::from_scale(100.0)).unwrap();
    s.add_root(outer).unwrap();
    match Tape::compile(&s) {
        Err(Error::Scene(SceneError::InvalidNode { node, field, .. })) => {
            assert_eq!((node, field.as_str()), (smooth, "k"))
        }
        other => panic!("k of 1e39 in world units: {:?}", other.map(|_| ())),
    }
}

/// A scene whose shared nodes expand past what a tape holds is refused with
/// `TapeTooLarge`, before the expansion is made: 40 unions (or smooth unions) each of the
/// one before taken twice stand for 2^40 spheres, and compile to an error without
/// allocating for them (the unions' flattening used to run out of memory).
#[test]
fn shared_nodes_past_the_tape_are_refused_before_they_expand() {
    for blend in [Blend::union(), Blend::smooth_union(0.1)] {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
        let mut top = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
        for _ in 0..40 {
            top = scene.add_blend(blend, top, top).unwrap();
        }
        scene.add_root(top).unwrap();
        match Tape::compile(&scene) {
            Err(Error::Scene(SceneError::TapeTooLarge { what, needed, limit })) => {
                assert_eq!((what, limit), ("instructions", Tape::MAX_INSTRUCTIONS as u64));
                assert!(needed > limit, "{blend:?}: needs {needed}, within the limit of {limit}");
            }
            other => panic!("{blend:?}: expected TapeTooLarge, got {:?}", other.map(|t| t.len())),
        }
    }
}
