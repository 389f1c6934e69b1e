//! Bad scene files beyond the corpus of `bad_scenes`: syntax errors at the line and
//! column of the offending character, each part of the file refusing unknown keys, every
//! primitive's fields named down to a vector's component, and the errors' sources.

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

// ---------------------------------------------------------------------------------------
// Value errors, each with its JSON path.

/// Every primitive's parameters name their own field, a vector's down to its component,
/// and a vector's components are sizes as a scalar is: a subnormal half extent is refused
/// as a subnormal radius is.
#[test]
fn primitive_parameter_paths() {
    for (prim, path) in [
        (json!({"type": "box", "half_extents": [1, -1, 1]}), "nodes[0].primitive.half_extents.y"),
        (json!({"type": "box", "half_extents": [1, 1, 1e-40]}), "nodes[0].primitive.half_extents.z"),
        (json!({"type": "box_frame", "half_extents": [1, 1, 1], "thickness": 2}), "nodes[0].primitive.thickness"),
        (json!({"type": "round_box", "half_extents": [1, 0.5, 1], "radius": 0.6}), "nodes[0].primitive.radius"),
        (json!({"type": "ellipsoid", "radii": [1, 0, 1]}), "nodes[0].primitive.radii.y"),
        (json!({"type": "capsule", "a": [0, 0, 1e39], "b": [0, 1, 0], "radius": 0.5}), "nodes[0].primitive.a.z"),
        (json!({"type": "cone", "radius": 1, "height": 0}), "nodes[0].primitive.height"),
        (
            json!({"type": "capped_torus", "major_radius": 1, "minor_radius": 0.1, "half_angle": 4}),
            "nodes[0].primitive.half_angle",
        ),
        (
            json!({"type": "rounded_cylinder", "half_height": 1, "radius": 0.5, "rounding": 0.6}),
            "nodes[0].primitive.rounding",
        ),
        (json!({"type": "plane", "normal": [0, 0, 0], "offset": 0}), "nodes[0].primitive.normal"),
    ] {
        expect_path(&with("/nodes/0/primitive", prim), path);
    }
}

/// A hard operation's thickness and kernel, written out at their defaults, are accepted
/// (any other value is refused: `bad_scenes`).
#[test]
fn hard_blend_with_default_k_and_kernel_loads() {
    load_value(&with("/nodes/2/blend", json!({"op": "union", "k": 0, "kernel": "quadratic"}))).unwrap();
}

/// As many lights as a scene may have load; a colour's channel is named.
#[test]
fn lighting_limits() {
    let light = json!({"direction": [0, 1, 0], "color": [1, 1, 1]});
    let lighting = |lights: Value| {
        let mut v = base();
        v["lighting"] =
            json!({"lights": lights, "ambient": [0.3, 0.3, 0.3], "background": [0, 0, 0], "shadow_hardness": 16});
        v
    };
    assert!(load_value(&lighting(Value::Array(vec![light.clone(); 4]))).is_ok());
    let reason =
        expect_path(&lighting(json!([{"direction": [0, 1, 0], "color": [1, 1, -2]}])), "lighting.lights[0].color.b");
    assert_eq!(reason, "must be finite and not negative, not -2");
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

/// What is not a regular file is refused before a byte of it is read: a device that
/// never ends (`/dev/urandom`, `/dev/zero`) and a directory; and so is a file past
/// `SceneFile::MAX_BYTES`, by its size (a sparse file, which takes no disk). Each is an
/// `Io` error that names the path and says why, in well under a second.
#[test]
fn what_is_not_a_scene_file_is_refused_unread() {
    let dir = std::env::temp_dir().join(format!("sdfmarch-not-a-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("big.json");
    std::fs::File::create(&big).unwrap().set_len(SceneFile::MAX_BYTES + 1).unwrap();
    let mut cases = vec![(dir.clone(), "not a regular file"), (big.clone(), "over the")];
    if cfg!(unix) {
        cases.extend([("/dev/urandom".into(), "not a regular file"), ("/dev/zero".into(), "not a regular file")]);
    }
    for (path, why) in cases {
        let started = std::time::Instant::now();
        match SceneFile::load(&path) {
            Err(e @ Error::File(FileError::Io { .. })) => {
                let text = e.to_string();
                assert!(text.contains(&*path.to_string_lossy()) && text.contains(why), "{}: {text}", path.display());
            }
            other => panic!("{}: expected an Io error, got {other:?}", path.display()),
        }
        assert!(started.elapsed().as_secs_f64() < 1.0, "{}: {:?}", path.display(), started.elapsed());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The largest scene file that loads holds the largest scene the compiler takes, at 512
/// bytes a node: twice what the writer makes of a sphere with its transform under a blend.
#[test]
fn the_size_limit_holds_the_largest_tape() {
    use sdfmarch::scene::{Blend, Material, Primitive, Scene, Transform};
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(glam::Vec3::ONE)).unwrap();
    let mut chain = None;
    for i in 0..1000 {
        let s = scene.add_primitive(Primitive::Sphere { radius: 0.123_456_79 }, m).unwrap();
        let t = Transform {
            translation: glam::Vec3::new(i as f32 * 0.123_456_79, -1.234_567_9, 2.345_678_9),
            ..Transform::IDENTITY
        };
        scene.set_transform(s, t).unwrap();
        chain = Some(chain.map_or(s, |c| scene.add_blend(Blend::smooth_union(0.012_345_679), c, s).unwrap()));
    }
    scene.add_root(chain.unwrap()).unwrap();
    let file = SceneFile { scene, ..SceneFile::load(repo_path("examples/scenes/showcase.json")).unwrap() };
    let per_node = file.to_json().len() as f64 / 1999.0;
    assert!(per_node * 2.0 <= 512.0, "{per_node} bytes a node");
    assert_eq!(SceneFile::MAX_BYTES, 512 * sdfmarch::compile::Tape::MAX_INSTRUCTIONS as u64);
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
