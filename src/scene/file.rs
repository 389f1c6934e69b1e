//! The JSON scene-file format (see `docs/scene-format.md`).
//!
//! A file lists materials, then nodes, each of which may only refer to nodes listed
//! before it, then the roots. Loading validates everything and names the JSON path of
//! the first offending value; saving and loading round-trip exactly.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{
    Blend, Camera, Lighting, Material, Modifier, Node, NodeId, NodeKind, Primitive, RenderSettings, Scene, Transform,
};
use crate::{Error, FileError, Result, SceneError};

/// A scene with everything needed to render it, as a JSON file holds it
/// ([`docs::scene_format`](crate::docs::scene_format)).
///
/// ```
/// use sdfmarch::scene::SceneFile;
///
/// # fn main() -> sdfmarch::Result<()> {
/// let text = r#"{
///   "camera": {"eye": [0, 1, 4], "target": [0, 0, 0], "projection": {"type": "perspective", "fov_y_degrees": 45}},
///   "materials": [{"albedo": [0.8, 0.2, 0.2]}],
///   "nodes": [{"primitive": {"type": "sphere", "radius": 1}, "material": 0}],
///   "roots": [0]
/// }"#;
/// let file = SceneFile::from_json(text)?;
/// assert_eq!(SceneFile::from_json(&file.to_json())?, file);
/// // A bad value is reported at its JSON path.
/// let err = SceneFile::from_json(&text.replace("\"radius\": 1", "\"radius\": -1")).unwrap_err();
/// assert_eq!(err.to_string(), "nodes[0].primitive.radius: must not be negative, not -1");
/// # Ok(())
/// # }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFile {
    /// The geometry and materials.
    pub scene: Scene,
    /// The view.
    pub camera: Camera,
    /// The lights.
    pub lighting: Lighting,
    /// Image size and quality.
    pub settings: RenderSettings,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a scene: an object with `camera`, `materials`, `nodes` and `roots`")]
struct RawFile {
    camera: Camera,
    #[serde(default)]
    lighting: Lighting,
    #[serde(default)]
    settings: RenderSettings,
    materials: Vec<Material>,
    nodes: Vec<RawNode>,
    roots: Vec<u32>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    primitive: Option<Primitive>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    material: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    blend: Option<Blend>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    a: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    b: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    modifier: Option<Modifier>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    child: Option<u32>,
    #[serde(default, skip_serializing_if = "Transform::is_identity")]
    transform: Transform,
}

fn at(path: String, reason: impl Into<String>) -> Error {
    FileError::Invalid { json_path: path, reason: reason.into() }.into()
}

impl SceneFile {
    /// The largest scene file [`SceneFile::load`] reads: 512 bytes a node for a scene of
    /// [`Tape::MAX_INSTRUCTIONS`](crate::compile::Tape::MAX_INSTRUCTIONS) nodes, the
    /// most the compiler takes, which is twice what [`SceneFile::to_json`] writes a node
    /// (a sphere with its transform under a blend).
    pub const MAX_BYTES: u64 = 1 << 31;

    /// Reads and validates a scene file: a regular file (not a device, a pipe or a
    /// directory) of at most [`SceneFile::MAX_BYTES`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        use std::io::Read;
        let path = path.as_ref();
        let io = |source| FileError::Io { path: path.display().to_string(), source };
        let refuse = |what: String| io(std::io::Error::new(std::io::ErrorKind::InvalidInput, what));
        let file = std::fs::File::open(path).map_err(io)?;
        let meta = file.metadata().map_err(io)?;
        if !meta.is_file() {
            return Err(refuse(
                "is not a regular file (a device, a pipe or a directory), which a scene file is".into(),
            )
            .into());
        }
        if meta.len() > Self::MAX_BYTES {
            let reason = format!("is {} bytes, over the {} bytes a scene file may have", meta.len(), Self::MAX_BYTES);
            return Err(refuse(reason).into());
        }
        let mut text = String::new();
        // A file that grows while it is read stops at the limit, and is refused.
        file.take(Self::MAX_BYTES + 1).read_to_string(&mut text).map_err(io)?;
        if text.len() as u64 > Self::MAX_BYTES {
            return Err(refuse(format!("grew past the {} bytes a scene file may have", Self::MAX_BYTES)).into());
        }
        Self::from_json(&text)
    }

    /// Parses and validates a scene file's text.
    pub fn from_json(text: &str) -> Result<Self> {
        // Editors on some systems start UTF-8 files with a byte-order mark, which is not JSON.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let syntax = |json_path: String, source: serde_json::Error| {
            // serde_json's text ends with its own " at line L column C"; the error carries those.
            let full = source.to_string();
            let suffix = format!(" at line {} column {}", source.line(), source.column());
            let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
            FileError::Syntax { json_path, line: source.line(), column: source.column(), message, source }
        };
        let mut de = serde_json::Deserializer::from_str(text);
        let raw: RawFile =
            serde_path_to_error::deserialize(&mut de).map_err(|e| syntax(json_path(e.path()), e.into_inner()))?;
        // One scene and nothing after it but white space.
        de.end().map_err(|source| syntax(String::new(), source))?;
        raw.camera.validate().map_err(rephrase)?;
        raw.lighting.validate().map_err(rephrase)?;
        raw.settings.validate().map_err(rephrase)?;
        let mut scene = Scene::new();
        for (i, m) in raw.materials.iter().enumerate() {
            scene.add_material(*m).map_err(|e| match e {
                Error::Scene(SceneError::InvalidMaterial { field, reason, .. }) => {
                    at(format!("materials[{i}].{field}"), reason)
                }
                other => other,
            })?;
        }
        for (i, n) in raw.nodes.iter().enumerate() {
            // Each key belongs to one kind of node; one of another kind's is an error.
            let fields = [
                ("material", n.material.is_some(), "primitives"),
                ("a", n.a.is_some(), "blends"),
                ("b", n.b.is_some(), "blends"),
                ("child", n.child.is_some(), "modifiers"),
            ];
            let only = |kind: &str, this: &str| -> Result<()> {
                match fields.iter().find(|(_, given, of)| *given && *of != kind) {
                    Some((field, _, of)) => {
                        Err(at(format!("nodes[{i}].{field}"), format!("is only for {of}, but this node is {this}")))
                    }
                    None => Ok(()),
                }
            };
            // A child listed before this node, which a blend's `a` and `b` and a
            // modifier's `child` must be.
            let child = |field: &str, what: &str, v: Option<u32>| -> Result<NodeId> {
                let c = v.ok_or_else(|| at(format!("nodes[{i}]"), format!("{what} needs `{field}`")))?;
                if c as usize >= i {
                    return Err(at(
                        format!("nodes[{i}].{field}"),
                        format!("refers to node {c}, which is not listed before node {i}"),
                    ));
                }
                Ok(scene.node_id(c))
            };
            let kind = match (n.primitive, n.blend, n.modifier) {
                (Some(shape), None, None) => {
                    only("primitives", "a primitive")?;
                    let m = n.material.ok_or_else(|| at(format!("nodes[{i}]"), "a primitive needs a `material`"))?;
                    if m as usize >= raw.materials.len() {
                        return Err(at(
                            format!("nodes[{i}].material"),
                            format!("refers to material {m}, but there are {}", raw.materials.len()),
                        ));
                    }
                    NodeKind::Primitive { shape, material: scene.material_id(m) }
                }
                (None, Some(blend), None) => {
                    only("blends", "a blend")?;
                    NodeKind::Blend { blend, a: child("a", "a blend", n.a)?, b: child("b", "a blend", n.b)? }
                }
                (None, None, Some(modifier)) => {
                    only("modifiers", "a modifier")?;
                    NodeKind::Modifier { modifier, child: child("child", "a modifier", n.child)? }
                }
                _ => {
                    return Err(at(format!("nodes[{i}]"), "needs exactly one of `primitive`, `blend` and `modifier`"));
                }
            };
            scene.push(Node { kind, transform: n.transform }).map_err(|e| match e {
                Error::Scene(SceneError::InvalidNode { field, reason, .. }) => {
                    let prefix = match kind {
                        _ if field.starts_with("transform.") => "",
                        NodeKind::Primitive { .. } => "primitive.",
                        NodeKind::Blend { .. } => "blend.",
                        NodeKind::Modifier { .. } => "modifier.",
                    };
                    at(format!("nodes[{i}].{prefix}{field}"), reason)
                }
                other => other,
            })?;
        }
        if raw.roots.is_empty() {
            return Err(at("roots".into(), "must name at least one node"));
        }
        for (j, &r) in raw.roots.iter().enumerate() {
            if r as usize >= raw.nodes.len() {
                return Err(at(
                    format!("roots[{j}]"),
                    format!("refers to node {r}, but there are {}", raw.nodes.len()),
                ));
            }
            scene.add_root(scene.node_id(r))?;
        }
        Ok(SceneFile { scene, camera: raw.camera, lighting: raw.lighting, settings: raw.settings })
    }

    /// The file's text, pretty-printed.
    pub fn to_json(&self) -> String {
        let nodes = self
            .scene
            .nodes()
            .iter()
            .map(|n| {
                let none = RawNode {
                    primitive: None,
                    material: None,
                    blend: None,
                    a: None,
                    b: None,
                    modifier: None,
                    child: None,
                    transform: n.transform,
                };
                let index = |id: NodeId| Some(id.index() as u32);
                match n.kind {
                    NodeKind::Primitive { shape, material } => {
                        RawNode { primitive: Some(shape), material: Some(material.index() as u32), ..none }
                    }
                    NodeKind::Blend { blend, a, b } => RawNode { blend: Some(blend), a: index(a), b: index(b), ..none },
                    NodeKind::Modifier { modifier, child } => {
                        RawNode { modifier: Some(modifier), child: index(child), ..none }
                    }
                }
            })
            .collect();
        let raw = RawFile {
            camera: self.camera,
            lighting: self.lighting.clone(),
            settings: self.settings,
            materials: self.scene.materials().to_vec(),
            nodes,
            roots: self.scene.roots().iter().map(|r| r.index() as u32).collect(),
        };
        #[expect(clippy::expect_used, reason = "plain data with string keys always serialises")]
        let text = serde_json::to_string_pretty(&raw).expect("a scene always serialises");
        text + "\n"
    }

    /// Writes the file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json())
            .map_err(|source| FileError::Io { path: path.display().to_string(), source }.into())
    }
}

/// Settings errors already carry their path (`camera.fov_y_degrees`); report them as file errors.
fn rephrase(e: Error) -> Error {
    match e {
        Error::Scene(SceneError::InvalidSetting { field, reason }) => at(field, reason),
        other => other,
    }
}

/// A parser's path in the form the value errors use (`nodes[3].primitive`), without the
/// segments it could not name (a key it had not read yet).
fn json_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path {
        match segment {
            Segment::Seq { index } => out += &format!("[{index}]"),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out += key;
            }
            Segment::Unknown => {}
        }
    }
    out
}
