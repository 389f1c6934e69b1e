//! Bad scene files: syntax and shape errors at their line and column, and invalid values
//! at their JSON path.

use sdfmarch::scene::SceneFile;
use sdfmarch::{Error, FileError};
use serde_json::{Value, json};

use super::{base, expect_path, expect_syntax, load_value, position_of, repo_path, with};

// ---------------------------------------------------------------------------------------
// Syntax and shape errors.

/// Malformed JSON gives `FileError::Syntax` at the line and column of the offending character.
#[test]
fn syntax_error_has_line_and_column() {
    // A comma is missing between "target" and "projection" on line 3.
    let text = "{\n  \"camera\": {\"eye\": [0, 0, 5],\n    \"target\": [0, 0, 0] \"projection\": {\"type\": \"perspective\", \"fov_y_degrees\": 45}},\n  \"materials\": [], \"nodes\": [], \"roots\": []\n}\n";
    let (line, column, message) = expect_syntax(text);
    assert_eq!((line, column), position_of(text, "\"projection\""));
    assert_eq!((line, column), (3, 25));
    assert!(message.contains("expected `,` or `}`"), "{message}");
    // The message does not repeat the position that the error already carries.
    assert!(!message.contains("at line"), "{message}");
    // The parser was inside the camera, before the key it could not read.
    let shown = SceneFile::from_json(text).unwrap_err().to_string();
    assert_eq!(shown, format!("line 3, column 25, at `camera`: {message}"));
}

/// A truncated file is a syntax error on its last line.
#[test]
fn truncated_file_is_a_syntax_error() {
    let text = serde_json::to_string_pretty(&base()).unwrap();
    let cut = &text[..text.len() / 2];
    let (line, _, message) = expect_syntax(cut);
    assert_eq!(line, cut.lines().count());
    assert!(message.contains("EOF"), "{message}");
}

/// A file that ends right after a line break reports column 0 of the next line (documented quirk).
#[test]
fn eof_after_newline_reports_column_zero() {
    let text = "{\n  \"camera\": {\"eye\": [0, 0, 5],\n";
    let (line, column, message) = expect_syntax(text);
    assert_eq!((line, column), (3, 0));
    assert_eq!(message, "EOF while parsing a value");
}

/// A trailing comma is reported at the character after it.
#[test]
fn trailing_comma_is_a_syntax_error() {
    let text = "{\"camera\": {\"eye\": [0, 0, 5], \"target\": [0, 0, 0], \"projection\": {\"type\": \"perspective\", \"fov_y_degrees\": 45}},\n\"materials\": [], \"nodes\": [], \"roots\": [],}";
    let (line, column, message) = expect_syntax(text);
    assert_eq!(message, "trailing comma");
    let (comma_line, comma_column) = position_of(text, ",}");
    assert_eq!((line, column), (comma_line, comma_column + 1));
    assert_eq!((line, column), (2, 43));
}

/// An unknown top-level key is rejected, naming the key and the allowed ones.
#[test]
fn unknown_top_level_field() {
    let mut v = base();
    v.as_object_mut().unwrap().insert("extra".into(), json!(1));
    let (_, _, message) = expect_syntax(&serde_json::to_string(&v).unwrap());
    assert_eq!(
        message,
        "unknown field `extra`, expected one of `camera`, `lighting`, `settings`, `materials`, `nodes`, `roots`"
    );
}

/// An unknown key inside a primitive (a typo of a parameter) is rejected.
#[test]
fn unknown_primitive_field() {
    let v = with("/nodes/0/primitive", json!({"type": "sphere", "radus": 1}));
    let (_, _, message) = expect_syntax(&serde_json::to_string(&v).unwrap());
    assert_eq!(message, "unknown field `radus`, expected `radius`");
}

/// Unknown keys on nodes, blends, transforms, materials, the camera and settings are all rejected.
#[test]
fn unknown_fields_everywhere() {
    for (pointer, key) in [
        ("/nodes/0", "colour"),
        ("/nodes/2/blend", "radius"),
        ("/nodes/1/transform", "scaling"),
        ("/materials/0", "emission"),
        ("/camera", "fov"),
        ("/camera/projection", "near"),
        ("/settings", "samples"),
    ] {
        let mut v = base();
        v.pointer_mut(pointer).unwrap().as_object_mut().unwrap().insert(key.into(), json!(1));
        let (_, _, message) = expect_syntax(&serde_json::to_string(&v).unwrap());
        assert!(message.starts_with(&format!("unknown field `{key}`")), "{pointer}: {message}");
    }
}

/// An unknown primitive type, blend op or kernel is rejected by name.
#[test]
fn unknown_type_names() {
    for (pointer, value, name) in [
        ("/nodes/0/primitive/type", json!("spheroid"), "spheroid"),
        ("/nodes/2/blend/op", json!("smooth_xor"), "smooth_xor"),
        ("/camera/projection/type", json!("fisheye"), "fisheye"),
    ] {
        let (_, _, message) = expect_syntax(&serde_json::to_string(&with(pointer, value)).unwrap());
        assert!(message.starts_with(&format!("unknown variant `{name}`")), "{message}");
    }
    let mut v = base();
    v["nodes"][2]["blend"]["kernel"] = json!("quartic");
    let (_, _, message) = expect_syntax(&serde_json::to_string(&v).unwrap());
    assert!(message.starts_with("unknown variant `quartic`"), "{message}");
}

/// A missing required key, a vector of the wrong length and a negative index are syntax errors.
#[test]
fn missing_keys_and_wrong_shapes() {
    let mut v = base();
    v.as_object_mut().unwrap().remove("camera");
    assert!(expect_syntax(&serde_json::to_string(&v).unwrap()).2.contains("missing field `camera`"));
    let v = with("/nodes/0/primitive", json!({"type": "sphere"}));
    assert!(expect_syntax(&serde_json::to_string(&v).unwrap()).2.contains("missing field `radius`"));
    let v = with("/nodes/1/transform", json!({"rotation": [0, 0, 0]}));
    assert!(expect_syntax(&serde_json::to_string(&v).unwrap()).2.contains("invalid length 3"));
    let v = with("/nodes/0/material", json!(-1));
    assert!(expect_syntax(&serde_json::to_string(&v).unwrap()).2.contains("expected u32"));
}

// ---------------------------------------------------------------------------------------
// Value errors, each with its JSON path.

/// A negative sphere radius is reported at `nodes[0].primitive.radius`.
#[test]
fn negative_radius() {
    let reason = expect_path(&with("/nodes/0/primitive/radius", json!(-1)), "nodes[0].primitive.radius");
    assert_eq!(reason, "must not be negative, not -1");
}

/// A number beyond the f32 range becomes infinite and is reported as not finite.
#[test]
fn out_of_range_number_is_not_finite() {
    let reason = expect_path(&with("/nodes/0/primitive/radius", json!(1e39)), "nodes[0].primitive.radius");
    assert!(reason.starts_with("must be finite"), "{reason}");
}

/// Other primitive parameters name their own field, down to a vector component.
#[test]
fn primitive_parameter_paths() {
    for (prim, path) in [
        (json!({"type": "box", "half_extents": [1, -1, 1]}), "nodes[0].primitive.half_extents"),
        (json!({"type": "round_box", "half_extents": [1, 0.5, 1], "radius": 0.6}), "nodes[0].primitive.radius"),
        (json!({"type": "ellipsoid", "radii": [1, 0, 1]}), "nodes[0].primitive.radii.y"),
        (json!({"type": "cone", "radius": 1, "height": 0}), "nodes[0].primitive.height"),
        (
            json!({"type": "capped_torus", "major_radius": 1, "minor_radius": 0.1, "half_angle": 4}),
            "nodes[0].primitive.half_angle",
        ),
        (json!({"type": "plane", "normal": [0, 0, 0], "offset": 0}), "nodes[0].primitive.normal"),
    ] {
        expect_path(&with("/nodes/0/primitive", prim), path);
    }
}

/// A negative blend radius is reported at `nodes[2].blend.k`.
#[test]
fn negative_k() {
    let reason = expect_path(&with("/nodes/2/blend/k", json!(-0.1)), "nodes[2].blend.k");
    assert!(reason.starts_with("must not be negative"), "{reason}");
}

/// A hard operation has no thickness and no kernel: either is reported at its path, not
/// ignored.
#[test]
fn hard_blend_with_k_or_kernel() {
    let hard = |blend: Value| with("/nodes/2/blend", blend);
    let reason = expect_path(&hard(json!({"op": "union", "k": 0.2})), "nodes[2].blend.k");
    assert_eq!(reason, "is only for smooth operations, not `union`");
    let reason = expect_path(&hard(json!({"op": "xor", "kernel": "cubic"})), "nodes[2].blend.kernel");
    assert_eq!(reason, "is only for smooth operations, not `xor`");
    load_value(&hard(json!({"op": "union", "k": 0, "kernel": "quadratic"}))).unwrap();
}

/// A zero-length quaternion is reported at `nodes[1].transform.rotation`.
#[test]
fn zero_quaternion() {
    let reason = expect_path(&with("/nodes/1/transform/rotation", json!([0, 0, 0, 0])), "nodes[1].transform.rotation");
    assert_eq!(reason, "has zero length");
}

/// A non-positive scale is reported at `nodes[i].transform.scale`, on a blend too.
#[test]
fn bad_scale() {
    expect_path(&with("/nodes/1/transform/scale", json!(0)), "nodes[1].transform.scale");
    let mut v = base();
    v["nodes"][2]["transform"] = json!({"scale": -2});
    expect_path(&v, "nodes[2].transform.scale");
}

/// A blend that names a later node is a forward reference at `nodes[i].a` (or `.b`).
#[test]
fn forward_reference() {
    let reason = expect_path(&with("/nodes/2/a", json!(3)), "nodes[2].a");
    assert_eq!(reason, "refers to node 3, which is not listed before node 2");
    expect_path(&with("/nodes/2/b", json!(2)), "nodes[2].b");
}

/// A primitive naming a material that does not exist is reported at `nodes[i].material`.
#[test]
fn bad_material_index() {
    let reason = expect_path(&with("/nodes/3/material", json!(2)), "nodes[3].material");
    assert_eq!(reason, "refers to material 2, but there are 2");
}

/// A material value out of `[0, 1]` is reported at its component.
#[test]
fn bad_material_value() {
    expect_path(&with("/materials/1/albedo", json!([0.5, 1.5, 0.5])), "materials[1].albedo.g");
    expect_path(&with("/materials/0/roughness", json!(-0.1)), "materials[0].roughness");
}

/// A node needs exactly one of `primitive` and `blend`, and what each kind requires.
#[test]
fn node_kind_errors() {
    let r = expect_path(&with("/nodes/0", json!({"material": 0})), "nodes[0]");
    assert!(r.contains("exactly one of `primitive` and `blend`"), "{r}");
    let r = expect_path(&with("/nodes/0", json!({"primitive": {"type": "sphere", "radius": 1}})), "nodes[0]");
    assert!(r.contains("needs a `material`"), "{r}");
    let r = expect_path(&with("/nodes/2", json!({"blend": {"op": "union"}, "a": 0})), "nodes[2]");
    assert!(r.contains("needs `b`"), "{r}");
}

/// Keys of the other node kind are rejected rather than silently dropped.
#[test]
fn stray_node_keys() {
    let mut v = base();
    v["nodes"][0]["b"] = json!(0);
    expect_path(&v, "nodes[0].b");
    let mut v = base();
    v["nodes"][2]["material"] = json!(0);
    expect_path(&v, "nodes[2].material");
}

/// A root that names no node is reported at `roots[j]`.
#[test]
fn bad_root() {
    let reason = expect_path(&with("/roots/1", json!(4)), "roots[1]");
    assert_eq!(reason, "refers to node 4, but there are 4");
}

/// An empty root list is reported at `roots`.
#[test]
fn empty_roots() {
    expect_path(&with("/roots", json!([])), "roots");
}

/// A zero width is reported at `settings.width`, as is an absurd one.
#[test]
fn zero_and_absurd_width() {
    let reason = expect_path(&with("/settings/width", json!(0)), "settings.width");
    assert_eq!(reason, "must be in 1..=65536, not 0");
    expect_path(&with("/settings/width", json!(100000)), "settings.width");
    expect_path(&with("/settings", json!({"width": 16384, "height": 16384})), "settings.width");
    expect_path(&with("/settings/height", json!(0)), "settings.height");
    expect_path(&with("/settings", json!({"width": 8, "height": 8, "max_steps": 0})), "settings.max_steps");
}

/// Bad cameras: eye on the target, up along the view, and out-of-range projections.
#[test]
fn bad_camera() {
    let reason = expect_path(&with("/camera/target", json!([3, 2.5, 4])), "camera.target");
    assert_eq!(reason, "must differ from eye");
    expect_path(&with("/camera/up", json!([3, 2.5, 4])), "camera.up");
    expect_path(&with("/camera/projection/fov_y_degrees", json!(180)), "camera.projection.fov_y_degrees");
    expect_path(&with("/camera/projection/fov_y_degrees", json!(0)), "camera.projection.fov_y_degrees");
    expect_path(&with("/camera/projection", json!({"type": "orthographic", "height": 0})), "camera.projection.height");
}

/// Bad lighting: too many lights, a zero direction, a negative colour, a bad hardness.
#[test]
fn bad_lighting() {
    let light = json!({"direction": [0, 1, 0], "color": [1, 1, 1]});
    let lighting = |lights: Value, hardness: f64| {
        let mut v = base();
        v["lighting"] =
            json!({"lights": lights, "ambient": [0.3, 0.3, 0.3], "background": [0, 0, 0], "shadow_hardness": hardness});
        v
    };
    assert!(load_value(&lighting(Value::Array(vec![light.clone(); 4]), 16.0)).is_ok());
    expect_path(&lighting(Value::Array(vec![light.clone(); 5]), 16.0), "lighting.lights");
    expect_path(&lighting(json!([{"direction": [0, 0, 0], "color": [1, 1, 1]}]), 16.0), "lighting.lights[0].direction");
    expect_path(
        &lighting(json!([light, {"direction": [0, 1, 0], "color": [1, -1, 1]}]), 16.0),
        "lighting.lights[1].color",
    );
    expect_path(&lighting(json!([]), 0.0), "lighting.shadow_hardness");
}

/// A file that does not exist gives `FileError::Io` naming the path.
#[test]
fn missing_file_is_an_io_error() {
    let path = repo_path("examples/scenes/no-such-scene.json");
    match SceneFile::load(&path) {
        Err(e @ Error::File(FileError::Io { .. })) => assert!(e.to_string().contains("no-such-scene.json"), "{e}"),
        other => panic!("expected an Io error, got {other:?}"),
    }
}

/// A value of the wrong type is a syntax error that names its JSON path, keeps the
/// parser's error as its source, and shows both.
#[test]
fn wrong_type_names_its_path_and_keeps_its_source() {
    let text = serde_json::to_string_pretty(&with("/materials/1/roughness", json!("rough"))).unwrap();
    let err = SceneFile::from_json(&text).unwrap_err();
    let Error::File(FileError::Syntax { json_path, line, column, message, .. }) = &err else {
        panic!("expected a syntax error, got {err:?}")
    };
    assert_eq!(json_path, "materials[1].roughness");
    // At the offending value: its line, and a column within it.
    let (value_line, value_column) = position_of(&text, "\"rough\"");
    assert_eq!(*line, value_line);
    assert!((value_column..value_column + "\"rough\"".len()).contains(column), "column {column}");
    let source = std::error::Error::source(&err).expect("the parser's error");
    assert!(source.to_string().starts_with(message.as_str()), "{source} vs {message}");
    assert_eq!(err.to_string(), format!("line {line}, column {column}, at `materials[1].roughness`: {message}"));
}

/// An image that cannot be written is a file error naming the path, with the encoder's
/// error as its source.
#[test]
fn unwritable_image_keeps_its_source() {
    let f = load_value(&base()).unwrap();
    let tape = sdfmarch::compile::Tape::compile(&f.scene).unwrap();
    let s = sdfmarch::scene::RenderSettings { width: 4, height: 4, ..f.settings };
    let frame = sdfmarch::cpu::render::<f32>(&tape, &f.camera, &f.lighting, &s).unwrap();
    let path = std::env::temp_dir().join("sdfmarch-no-such-dir").join("frame.png");
    let err = frame.save_png(&path).unwrap_err();
    assert!(matches!(&err, Error::File(FileError::Image { path: p, .. }) if p.ends_with("frame.png")), "{err:?}");
    assert!(std::error::Error::source(&err).is_some(), "{err:?}");
}
