//! Bad input to the scene builder is refused with an error that names the node or
//! material and the field: primitive parameters, transforms and materials, each against a
//! hand-written table. (`tests/blends.rs` checks blend radii.)

mod common;

use glam::{Quat, Vec3};
use sdfmarch::scene::{Camera, Material, NodeKind, Primitive, Scene, SceneFile, Transform};
use sdfmarch::{Error, SceneError};

fn invalid_field(result: sdfmarch::Result<sdfmarch::scene::NodeId>) -> (usize, String) {
    match result {
        Err(Error::Scene(SceneError::InvalidNode { node, field, .. })) => (node.index(), field),
        other => panic!("expected an InvalidNode error, got {other:?}"),
    }
}

/// Bad primitive parameters are rejected with `InvalidNode` naming the field (hand-written table).
#[test]
fn validation_names_the_primitive_field() {
    let v = Vec3::new;
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let bad: &[(Primitive, &str)] = &[
        (Primitive::Sphere { radius: -1.0 }, "radius"),
        (Primitive::Sphere { radius: nan }, "radius"),
        (Primitive::Sphere { radius: inf }, "radius"),
        (Primitive::Box { half_extents: v(1.0, -0.5, 1.0) }, "half_extents"),
        (Primitive::Box { half_extents: v(1.0, nan, 1.0) }, "half_extents"),
        (Primitive::RoundBox { half_extents: v(1.0, 1.0, 1.0), radius: -0.1 }, "radius"),
        (Primitive::RoundBox { half_extents: v(1.0, 0.5, 1.0), radius: 0.6 }, "radius"),
        (Primitive::BoxFrame { half_extents: v(1.0, 0.5, 1.0), thickness: 0.6 }, "thickness"),
        (Primitive::BoxFrame { half_extents: v(1.0, 0.5, 1.0), thickness: nan }, "thickness"),
        (Primitive::Torus { major_radius: -1.0, minor_radius: 0.2 }, "major_radius"),
        (Primitive::Torus { major_radius: 1.0, minor_radius: nan }, "minor_radius"),
        (Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.2, half_angle: 3.5 }, "half_angle"),
        (Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.2, half_angle: -0.1 }, "half_angle"),
        (Primitive::Capsule { a: v(nan, 0.0, 0.0), b: Vec3::ONE, radius: 0.1 }, "a"),
        (Primitive::Capsule { a: Vec3::ZERO, b: v(0.0, inf, 0.0), radius: 0.1 }, "b"),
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
        (Primitive::Plane { normal: v(0.0, nan, 0.0), offset: 0.0 }, "normal"),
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
        (Transform { rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), ..Transform::IDENTITY }, "transform.rotation"),
        (Transform::from_scale(0.0), "transform.scale"),
        (Transform::from_scale(-2.0), "transform.scale"),
        (Transform::from_scale(f32::NAN), "transform.scale"),
        (Transform::from_scale(f32::INFINITY), "transform.scale"),
        (Transform::from_translation(Vec3::new(0.0, f32::INFINITY, 0.0)), "transform.translation"),
    ];
    let ok = scene.add_primitive(shape, m).unwrap();
    for (t, field) in bad {
        assert_eq!(invalid_field(scene.set_transform(ok, t).map(|_| ok)), (0, field.to_string()), "{t:?}");
    }
    // Any non-zero quaternion length is accepted.
    let other = scene.add_primitive(shape, m).unwrap();
    scene.set_transform(other, Transform::from_rotation(Quat::from_xyzw(0.0, 0.0, 0.0, 3.0))).unwrap();
    assert_eq!(scene.nodes().len(), 2);
    assert!(scene.nodes()[0].transform.is_identity());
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

    if let Some(mut r) = common::gpu::shared() {
        let e = r.set_workgroup_size(0, 8).unwrap_err().to_string();
        assert!(e.contains("at least 1") && !e.contains("device limit"), "{e}");
    }
}
