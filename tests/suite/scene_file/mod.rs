//! The JSON scene-file format: the shipped scenes and the documented example round-trip,
//! each kind of bad input is rejected with its own error and JSON path (`errors`, and the
//! corpus of bad files in `bad_scenes`), and arbitrary and mutated input never makes the
//! loader panic (`fuzz`).

mod bad_scenes;
mod errors;
mod fuzz;

use std::path::PathBuf;

use sdfmarch::scene::{BlendOp, PrimitiveKind, SceneFile, SmoothKernel};
use sdfmarch::{Error, FileError};
use serde_json::{Value, json};

// ---------------------------------------------------------------------------------------
// Helpers.

fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The scenes shipped in `examples/scenes/`, by file name.
const SHIPPED: &[&str] = &["showcase.json", "primitives.json", "spheres-1024.json", "modifiers.json", "warps.json"];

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
        "camera": {"eye": [3, 2.5, 4], "target": [0, 0, 0], "projection": {"type": "perspective", "fov_y_degrees": 45}},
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

/// Loads `v`, expecting `FileError::Invalid` at exactly `path`; returns the reason.
fn expect_path(v: &Value, path: &str) -> String {
    match load_value(v) {
        Err(Error::File(FileError::Invalid { json_path: p, reason })) => {
            assert_eq!(p, path, "wrong path (reason: {reason})");
            let shown = FileError::Invalid { json_path: p, reason: reason.clone() }.to_string();
            assert!(!shown.contains('\n'), "the message is not one line: {shown:?}");
            reason
        }
        Err(e) => panic!("expected a SceneFile error at {path}, got {e:?}"),
        Ok(_) => panic!("expected a SceneFile error at {path}, but the file loaded"),
    }
}

/// Parses `text`, expecting `FileError::Syntax`; returns line, column and message.
fn expect_syntax(text: &str) -> (usize, usize, String) {
    match SceneFile::from_json(text) {
        Err(Error::File(FileError::Syntax { line, column, message, .. })) => (line, column, message),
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
            _ => None,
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

/// `settings.stages` names the stages to turn off, the others staying on; it is written
/// only where one is off, round-trips, and refuses a stage it does not know, by name.
#[test]
fn stages_name_what_is_off() {
    let file = load_value(&with("/settings/stages", json!({"beams": false, "prunes": false}))).unwrap();
    let stages = file.settings.stages;
    use sdfmarch::scene::{Stage, Stages};
    assert_eq!(stages, Stages::ALL.without(Stage::Beams).without(Stage::Prunes));
    assert!(file.to_json().contains("\"stages\""));
    assert_round_trips(&file, "a scene without beams and prunes");
    assert!(!load_value(&base()).unwrap().to_json().contains("stages"));
    let v = with("/settings/stages", json!({"bvh": false}));
    assert!(expect_syntax(&serde_json::to_string(&v).unwrap()).2.contains("unknown field `bvh`"));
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
    assert!(s.cull && s.stages.is_all());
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
