//! The JSON scene-file format: the shipped scenes and the documented example round-trip,
//! and each kind of bad input is rejected with its own error and JSON path.

use std::path::PathBuf;

use sdfmarch::Error;
use sdfmarch::scene::{BlendOp, PrimitiveKind, SceneFile, SmoothKernel};
use serde_json::{Value, json};

// ---------------------------------------------------------------------------------------
// Helpers.

fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The scenes shipped in `examples/scenes/`, by file name.
const SHIPPED: &[&str] = &["showcase.json", "primitives.json", "spheres-1024.json"];

fn load_shipped(name: &str) -> SceneFile {
    let path = repo_path(&format!("examples/scenes/{name}"));
    SceneFile::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Asserts `to_json` then `from_json` gives an equal file, and that saving again gives
/// the same text.
fn assert_round_trips(file: &SceneFile, what: &str) {
    let text = file.to_json();
    let again = SceneFile::from_json(&text).unwrap_or_else(|e| panic!("{what}: reloading its own output: {e}"));
    assert_eq!(&again, file, "{what}: the reloaded SceneFile differs");
    assert_eq!(again.to_json(), text, "{what}: the text differs after a second round trip");
}

/// A small valid scene: a sphere (node 0) and a box (node 1) blended (node 2) over a
/// plane (node 3), with two materials. Tests break one value of it.
fn base() -> Value {
    json!({
        "camera": {"eye": [3, 2.5, 4], "target": [0, 0, 0], "projection": {"type": "perspective", "fov_y": 45}},
        "settings": {"width": 64, "height": 48},
        "materials": [{"albedo": [0.8, 0.2, 0.2]}, {"albedo": [0.6, 0.6, 0.6], "roughness": 0.9}],
        "nodes": [
            {"primitive": {"type": "sphere", "radius": 1}, "material": 0},
            {"primitive": {"type": "box", "half_extents": [0.7, 0.7, 0.7]}, "material": 1,
             "transform": {"translation": [0.8, 0.3, 0]}},
            {"blend": {"op": "smooth_union", "k": 0.2}, "a": 0, "b": 1},
            {"primitive": {"type": "plane", "normal": [0, 1, 0], "offset": 1}, "material": 1}
        ],
        "roots": [2, 3]
    })
}

/// `base()` with the value at JSON pointer `pointer` set to `value`; the pointer's
/// parent must exist, and an object key is added if it is missing.
fn with(pointer: &str, value: Value) -> Value {
    let mut v = base();
    let (parent, key) = pointer.rsplit_once('/').expect("a JSON pointer");
    match v.pointer_mut(parent).unwrap_or_else(|| panic!("no {parent} in the base scene")) {
        Value::Object(map) => {
            map.insert(key.to_string(), value);
        }
        Value::Array(items) => items[key.parse::<usize>().expect("an array index")] = value,
        other => panic!("{parent} is {other}, not a container"),
    }
    v
}

fn load_value(v: &Value) -> Result<SceneFile, Error> {
    SceneFile::from_json(&serde_json::to_string_pretty(v).unwrap())
}

/// Loads `v`, expecting `Error::SceneFile` at exactly `path`; returns the reason.
fn expect_path(v: &Value, path: &str) -> String {
    match load_value(v) {
        Err(Error::SceneFile { path: p, reason }) => {
            assert_eq!(p, path, "wrong path (reason: {reason})");
            let shown = Error::SceneFile { path: p, reason: reason.clone() }.to_string();
            assert!(!shown.contains('\n'), "the message is not one line: {shown:?}");
            reason
        }
        Err(e) => panic!("expected a SceneFile error at {path}, got {e:?}"),
        Ok(_) => panic!("expected a SceneFile error at {path}, but the file loaded"),
    }
}

/// Parses `text`, expecting `Error::Syntax`; returns line, column and message.
fn expect_syntax(text: &str) -> (usize, usize, String) {
    match SceneFile::from_json(text) {
        Err(Error::Syntax { line, column, message }) => (line, column, message),
        Err(e) => panic!("expected a syntax error, got {e:?}"),
        Ok(_) => panic!("expected a syntax error, but the file loaded"),
    }
}

/// The 1-based (line, column) of the first occurrence of `needle` in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).unwrap_or_else(|| panic!("{needle:?} is not in the text"));
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = at - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

// ---------------------------------------------------------------------------------------
// Round trips and the shipped scenes.

/// The base scene used by the other tests is itself valid.
#[test]
fn base_scene_loads() {
    let file = load_value(&base()).expect("the base scene loads");
    assert_eq!(file.scene.nodes().len(), 4);
    assert_eq!(file.scene.roots().len(), 2);
    assert_eq!((file.settings.width, file.settings.height), (64, 48));
}

/// Every shipped scene loads, and survives `to_json` / `from_json` exactly.
#[test]
fn shipped_scenes_round_trip() {
    for name in SHIPPED {
        assert_round_trips(&load_shipped(name), name);
    }
}

/// Every `*.json` under `examples/scenes/` is covered by the round-trip test.
#[test]
fn every_shipped_scene_is_listed() {
    let mut found: Vec<String> = std::fs::read_dir(repo_path("examples/scenes"))
        .expect("examples/scenes exists")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    found.sort();
    let mut listed: Vec<String> = SHIPPED.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(found, listed);
}

/// The showcase uses every blend op and kernel, nested rotated and scaled transforms, and several materials.
#[test]
fn showcase_covers_every_blend_and_kernel() {
    use sdfmarch::scene::NodeKind;
    let file = load_shipped("showcase.json");
    let nodes = file.scene.nodes();
    let mut ops = std::collections::BTreeSet::new();
    let mut kernels = std::collections::BTreeSet::new();
    let mut nested = false;
    for n in nodes {
        if let NodeKind::Blend { blend, a, b } = n.kind {
            ops.insert(blend.op);
            if blend.op.is_smooth() {
                kernels.insert(blend.kernel);
            }
            let child_moved = |c: sdfmarch::scene::NodeId| !nodes[c.index()].transform.is_identity();
            nested |= !n.transform.is_identity() && (child_moved(a) || child_moved(b));
        }
    }
    assert_eq!(ops.into_iter().collect::<Vec<_>>(), BlendOp::ALL.to_vec());
    assert_eq!(kernels.into_iter().collect::<Vec<_>>(), SmoothKernel::ALL.to_vec());
    assert!(nested, "no transformed blend has a transformed child");
    assert!(nodes.iter().any(|n| n.transform.rotation != glam::Quat::IDENTITY));
    assert!(nodes.iter().any(|n| n.transform.scale != 1.0));
    assert!(file.scene.materials().len() >= 4);
    assert_eq!((file.settings.width, file.settings.height), (512, 512));
}

/// `primitives.json` holds every primitive kind exactly once.
#[test]
fn primitives_scene_has_every_kind_once() {
    use sdfmarch::scene::NodeKind;
    let file = load_shipped("primitives.json");
    let mut kinds: Vec<PrimitiveKind> = file
        .scene
        .nodes()
        .iter()
        .filter_map(|n| match n.kind {
            NodeKind::Primitive { shape, .. } => Some(shape.kind()),
            NodeKind::Blend { .. } => None,
        })
        .collect();
    kinds.sort();
    assert_eq!(kinds, PrimitiveKind::ALL.to_vec());
}

/// `spheres-1024.json` has 1024 spheres and a plane, in many top-level roots.
#[test]
fn spheres_scene_has_1024_spheres_in_many_roots() {
    use sdfmarch::scene::{NodeKind, Primitive};
    let file = load_shipped("spheres-1024.json");
    let count = |want: fn(&Primitive) -> bool| {
        file.scene
            .nodes()
            .iter()
            .filter(|n| matches!(n.kind, NodeKind::Primitive { shape, .. } if want(&shape)))
            .count()
    };
    assert_eq!(count(|p| matches!(p, Primitive::Sphere { .. })), 1024);
    assert_eq!(count(|p| matches!(p, Primitive::Plane { .. })), 1);
    assert_eq!(file.scene.roots().len(), 33);
}

/// The complete example in `docs/scene-format.md` loads and round-trips.
#[test]
fn documented_example_loads() {
    let doc = std::fs::read_to_string(repo_path("docs/scene-format.md")).expect("docs/scene-format.md exists");
    let section = doc.split("## A complete example").nth(1).expect("the doc has a complete example");
    let block = section.split("```json\n").nth(1).and_then(|s| s.split("```").next()).expect("a json block");
    let file = SceneFile::from_json(block).unwrap_or_else(|e| panic!("the documented example: {e}"));
    assert_round_trips(&file, "the documented example");
}

/// Left-out `lighting`, `settings` and optional keys take their documented defaults and round-trip.
#[test]
fn defaults_fill_in_and_round_trip() {
    let mut v = base();
    v.as_object_mut().unwrap().remove("settings");
    let file = load_value(&v).unwrap();
    let s = file.settings;
    assert_eq!((s.width, s.height, s.max_steps, s.shadow_steps), (512, 512, 256, 48));
    assert_eq!((s.epsilon, s.max_distance), (0.125, 100.0));
    assert_eq!(file.lighting.lights.len(), 1);
    assert_eq!(file.lighting.shadow_hardness, 16.0);
    assert!(file.lighting.lights[0].shadows);
    assert_eq!(file.camera.up, glam::Vec3::Y);
    let m = file.scene.materials()[0];
    assert_eq!((m.roughness, m.metalness), (0.5, 0.0));
    let n = file.scene.nodes()[0];
    assert!(n.transform.is_identity());
    assert_round_trips(&file, "the base scene without settings");
}

// ---------------------------------------------------------------------------------------
// Syntax and shape errors.

/// Malformed JSON gives `Error::Syntax` at the line and column of the offending character.
#[test]
fn syntax_error_has_line_and_column() {
    // A comma is missing between "target" and "projection" on line 3.
    let text = "{\n  \"camera\": {\"eye\": [0, 0, 5],\n    \"target\": [0, 0, 0] \"projection\": {\"type\": \"perspective\", \"fov_y\": 45}},\n  \"materials\": [], \"nodes\": [], \"roots\": []\n}\n";
    let (line, column, message) = expect_syntax(text);
    assert_eq!((line, column), position_of(text, "\"projection\""));
    assert_eq!((line, column), (3, 25));
    assert!(message.contains("expected `,` or `}`"), "{message}");
    // The message does not repeat the position that the error already carries.
    assert!(!message.contains("at line"), "{message}");
    let shown = SceneFile::from_json(text).unwrap_err().to_string();
    assert_eq!(shown, format!("line 3, column 25: {message}"));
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
    let text = "{\"camera\": {\"eye\": [0, 0, 5], \"target\": [0, 0, 0], \"projection\": {\"type\": \"perspective\", \"fov_y\": 45}},\n\"materials\": [], \"nodes\": [], \"roots\": [],}";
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
    assert_eq!(reason, "must be in 1..=16384, not 0");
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
    expect_path(&with("/camera/projection/fov_y", json!(180)), "camera.projection.fov_y");
    expect_path(&with("/camera/projection/fov_y", json!(0)), "camera.projection.fov_y");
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

/// A file that does not exist gives `Error::Io` naming the path.
#[test]
fn missing_file_is_an_io_error() {
    let path = repo_path("examples/scenes/no-such-scene.json");
    match SceneFile::load(&path) {
        Err(e @ Error::Io { .. }) => assert!(e.to_string().contains("no-such-scene.json"), "{e}"),
        other => panic!("expected an Io error, got {other:?}"),
    }
}
