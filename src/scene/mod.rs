//! The scene: a typed arena of primitives and blends, with transforms, materials, bounds,
//! and the camera, lighting and settings that a scene file carries.
//!
//! Nodes are appended; a blend can only name nodes that already exist, so the hierarchy
//! is acyclic by construction and every node's children have smaller indices.

mod blend;
mod bounds;
mod file;
mod primitive;
mod view;

pub use blend::{Blend, BlendOp, SmoothKernel};
pub use bounds::Bounds;
pub use file::SceneFile;
pub use primitive::{Primitive, PrimitiveKind};
pub use view::{Camera, DirectionalLight, Lighting, Projection, RenderSettings};

use std::collections::HashMap;

use glam::{DAffine3, DQuat, DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// A handle to a node of a [`Scene`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(u32);

impl NodeId {
    /// The node's position in the arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for NodeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A handle to a material of a [`Scene`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(u32);

impl MaterialId {
    /// The material's position in the scene's table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for MaterialId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A surface material, carried through blends: hard blends keep the nearer operand's,
/// smooth blends mix both by the blend weight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Base colour, linear RGB in `[0, 1]`.
    pub albedo: Vec3,
    /// Perceptual roughness in `[0, 1]`.
    #[serde(default = "default_roughness")]
    pub roughness: f32,
    /// Metalness in `[0, 1]`.
    #[serde(default)]
    pub metalness: f32,
}

fn default_roughness() -> f32 {
    0.5
}

impl Material {
    /// A dielectric material of the given albedo and roughness 0.5.
    pub fn new(albedo: Vec3) -> Self {
        Material { albedo, roughness: default_roughness(), metalness: 0.0 }
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (field, v) in [("albedo.r", self.albedo.x), ("albedo.g", self.albedo.y), ("albedo.b", self.albedo.z)] {
            check_unit(field, v)?;
        }
        check_unit("roughness", self.roughness)?;
        check_unit("metalness", self.metalness)
    }
}

/// Places a node in its parent's frame: `p_parent = translation + scale * rotation * p_local`.
///
/// Distances are rescaled by `scale`, which is uniform so that exact distances stay exact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    /// Translation.
    #[serde(default, skip_serializing_if = "is_zero_vec")]
    pub translation: Vec3,
    /// Rotation as a quaternion `[x, y, z, w]`; any non-zero length, normalised on compile.
    #[serde(default, skip_serializing_if = "is_identity_quat")]
    pub rotation: Quat,
    /// Uniform scale; positive.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub scale: f32,
}

fn one() -> f32 {
    1.0
}
fn is_one(v: &f32) -> bool {
    *v == 1.0
}
fn is_zero_vec(v: &Vec3) -> bool {
    *v == Vec3::ZERO
}
fn is_identity_quat(q: &Quat) -> bool {
    *q == Quat::IDENTITY
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// No movement.
    pub const IDENTITY: Transform = Transform { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: 1.0 };

    /// A pure translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Transform { translation, ..Self::IDENTITY }
    }

    /// A pure rotation.
    pub fn from_rotation(rotation: Quat) -> Self {
        Transform { rotation, ..Self::IDENTITY }
    }

    /// A pure uniform scale.
    pub fn from_scale(scale: f32) -> Self {
        Transform { scale, ..Self::IDENTITY }
    }

    /// Whether this is exactly the identity.
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// Checks every field, naming the first bad one (prefixed `transform.`).
    pub fn validate(&self) -> Result<(), FieldError> {
        if !self.translation.is_finite() {
            return Err(FieldError::new("transform.translation", "must be finite"));
        }
        if !self.rotation.is_finite() {
            return Err(FieldError::new("transform.rotation", "must be finite"));
        }
        if self.rotation.length_squared() == 0.0 {
            return Err(FieldError::new("transform.rotation", "has zero length"));
        }
        check_positive("transform.scale", self.scale)
    }

    /// This transform in f64, with its rotation normalised.
    pub fn to_daffine(&self) -> DAffine3 {
        let q = self.rotation.as_dquat().normalize();
        DAffine3::from_scale_rotation_translation(DVec3::splat(self.scale as f64), q, self.translation.as_dvec3())
    }

    /// The rotation, normalised, in f64.
    pub fn drotation(&self) -> DQuat {
        self.rotation.as_dquat().normalize()
    }
}

/// What a node is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeKind {
    /// A leaf shape with its material.
    Primitive {
        /// The shape.
        shape: Primitive,
        /// Its material.
        material: MaterialId,
    },
    /// A binary blend of two earlier nodes.
    Blend {
        /// The operation.
        blend: Blend,
        /// First operand (the minuend of a subtraction).
        a: NodeId,
        /// Second operand (the subtrahend of a subtraction).
        b: NodeId,
    },
}

/// One node of the arena.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Primitive or blend.
    pub kind: NodeKind,
    /// Where the node sits in its parent's frame (the world frame for a root).
    pub transform: Transform,
}

/// A field that failed validation, before it is attached to a node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldError {
    /// The field, such as `radius`.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl FieldError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        FieldError { field: field.into(), reason: reason.into() }
    }
}

pub(crate) fn check_finite(field: &'static str, v: f32) -> Result<(), FieldError> {
    if v.is_finite() { Ok(()) } else { Err(FieldError::new(field, format!("must be finite, not {v}"))) }
}

pub(crate) fn check_non_negative(field: &'static str, v: f32) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if v >= 0.0 { Ok(()) } else { Err(FieldError::new(field, format!("must not be negative, not {v}"))) }
}

pub(crate) fn check_positive(field: &'static str, v: f32) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if v > 0.0 { Ok(()) } else { Err(FieldError::new(field, format!("must be positive, not {v}"))) }
}

fn check_unit(field: &'static str, v: f32) -> Result<(), FieldError> {
    check_finite(field, v)?;
    if (0.0..=1.0).contains(&v) { Ok(()) } else { Err(FieldError::new(field, format!("must be in [0, 1], not {v}"))) }
}

/// The node arena. Its roots are drawn as their implicit union.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    nodes: Vec<Node>,
    materials: Vec<Material>,
    roots: Vec<NodeId>,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a material.
    pub fn add_material(&mut self, material: Material) -> Result<MaterialId> {
        let id = MaterialId(self.materials.len() as u32);
        material.validate().map_err(|e| Error::InvalidMaterial { material: id, field: e.field, reason: e.reason })?;
        self.materials.push(material);
        Ok(id)
    }

    /// Adds a primitive with the identity transform.
    pub fn add_primitive(&mut self, shape: Primitive, material: MaterialId) -> Result<NodeId> {
        self.push(Node { kind: NodeKind::Primitive { shape, material }, transform: Transform::IDENTITY })
    }

    /// Adds a blend of two existing nodes, with the identity transform.
    pub fn add_blend(&mut self, blend: Blend, a: NodeId, b: NodeId) -> Result<NodeId> {
        self.push(Node { kind: NodeKind::Blend { blend, a, b }, transform: Transform::IDENTITY })
    }

    /// Adds a node of any kind.
    pub fn push(&mut self, node: Node) -> Result<NodeId> {
        let id = NodeId(self.nodes.len() as u32);
        self.check_node(id, &node)?;
        self.nodes.push(node);
        Ok(id)
    }

    /// Marks a node as a root to draw.
    pub fn add_root(&mut self, node: NodeId) -> Result<()> {
        self.node(node)?;
        self.roots.push(node);
        Ok(())
    }

    /// Sets a node's transform.
    pub fn set_transform(&mut self, node: NodeId, transform: Transform) -> Result<()> {
        self.replace(node, |n| n.transform = transform)
    }

    /// Replaces a primitive's shape (a parameter edit), keeping its material.
    pub fn set_shape(&mut self, node: NodeId, shape: Primitive) -> Result<()> {
        match self.node(node)?.kind {
            NodeKind::Primitive { .. } => self.replace(node, |n| {
                if let NodeKind::Primitive { shape: s, .. } = &mut n.kind {
                    *s = shape;
                }
            }),
            NodeKind::Blend { .. } => Err(Error::InvalidNode {
                node,
                field: "primitive".into(),
                reason: "is a blend, not a primitive".into(),
            }),
        }
    }

    /// Replaces a blend's operation and parameters, keeping its operands.
    pub fn set_blend(&mut self, node: NodeId, blend: Blend) -> Result<()> {
        match self.node(node)?.kind {
            NodeKind::Blend { .. } => self.replace(node, |n| {
                if let NodeKind::Blend { blend: b, .. } = &mut n.kind {
                    *b = blend;
                }
            }),
            NodeKind::Primitive { .. } => {
                Err(Error::InvalidNode { node, field: "blend".into(), reason: "is a primitive, not a blend".into() })
            }
        }
    }

    fn replace(&mut self, id: NodeId, edit: impl FnOnce(&mut Node)) -> Result<()> {
        let mut node = *self.node(id)?;
        edit(&mut node);
        self.check_node(id, &node)?;
        self.nodes[id.index()] = node;
        Ok(())
    }

    /// The node behind a handle.
    pub fn node(&self, id: NodeId) -> Result<&Node> {
        self.nodes
            .get(id.index())
            .ok_or_else(|| Error::UnknownHandle { what: "a lookup".into(), target: format!("node {id}") })
    }

    /// Every node, in insertion order (children before parents).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The handles of every node, in insertion order.
    pub fn node_ids(&self) -> impl Iterator<Item = NodeId> + '_ {
        (0..self.nodes.len() as u32).map(NodeId)
    }

    /// Every material.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The roots, drawn as their union.
    pub fn roots(&self) -> &[NodeId] {
        &self.roots
    }

    fn check_node(&self, id: NodeId, node: &Node) -> Result<()> {
        let field_err = |e: FieldError| Error::InvalidNode { node: id, field: e.field, reason: e.reason };
        node.transform.validate().map_err(field_err)?;
        match node.kind {
            NodeKind::Primitive { shape, material } => {
                shape.validate().map_err(field_err)?;
                if material.index() >= self.materials.len() {
                    return Err(Error::UnknownHandle {
                        what: format!("node {id} `material`"),
                        target: format!("material {material}"),
                    });
                }
            }
            NodeKind::Blend { blend, a, b } => {
                blend.validate().map_err(field_err)?;
                for (field, child) in [("a", a), ("b", b)] {
                    if child.index() >= id.index() {
                        return Err(Error::UnknownHandle {
                            what: format!("node {id} `{field}`"),
                            target: format!("node {child}"),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The bounding sphere of every node in its parent's frame (after its own transform),
    /// indexed like [`Scene::nodes`]. Conservative: the node's surface lies inside, and its
    /// field is at least the distance to the sphere over [`Bounds::stretch`].
    ///
    /// A subtraction or xor of two operands of the same geometry (`A - A`, hard or smooth)
    /// is empty, [`Bounds::EMPTY`]: its field, `max(a, -a) = |a|` or a smooth maximum above
    /// it, is never negative. The compiler leaves empty nodes out.
    pub fn node_bounds(&self) -> Vec<Bounds> {
        let geometry = self.geometry_ids();
        let mut out: Vec<Bounds> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let local = match node.kind {
                NodeKind::Primitive { shape, .. } => {
                    let (center, radius) = shape.local_bounds();
                    Bounds { center, radius, stretch: shape.bound_stretch() }
                }
                NodeKind::Blend { blend, a, b } => {
                    let (ba, bb) = (out[a.index()], out[b.index()]);
                    match blend.op {
                        BlendOp::Subtraction | BlendOp::SmoothSubtraction | BlendOp::Xor
                            if geometry[a.index()] == geometry[b.index()] =>
                        {
                            Bounds::EMPTY
                        }
                        BlendOp::Union | BlendOp::Xor => ba.union(&bb),
                        // A smooth union lowers the distance by up to `k`; where the field
                        // underestimates by `stretch`, the surface moves out by `stretch * k`.
                        BlendOp::SmoothUnion => {
                            let u = ba.union(&bb);
                            u.grown(u.stretch * blend.k as f64)
                        }
                        BlendOp::Intersection | BlendOp::SmoothIntersection => ba.intersection(&bb),
                        BlendOp::Subtraction | BlendOp::SmoothSubtraction => {
                            Bounds { stretch: ba.stretch.max(bb.stretch), ..ba }
                        }
                    }
                }
            };
            out.push(local.transformed(&node.transform));
        }
        out
    }

    /// An id per node, indexed like [`Scene::nodes`], equal for two nodes exactly when
    /// they have the same geometry: the same primitives with the same parameters, blends
    /// and transforms, whatever their materials.
    fn geometry_ids(&self) -> Vec<u32> {
        /// A node's geometry: its transform's bits, then the shape, or the blend and the
        /// geometry ids of its operands. `Debug` prints every `f32` exactly (the shortest
        /// string that reads back as the same value), so equal strings are equal shapes.
        #[derive(PartialEq, Eq, Hash)]
        enum Key {
            Primitive([u32; 8], String),
            Blend([u32; 8], BlendOp, u32, SmoothKernel, [u32; 2]),
        }
        let mut ids: HashMap<Key, u32> = HashMap::new();
        let mut out = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let t = &node.transform;
            let mut bits = [0u32; 8];
            for (b, v) in
                bits.iter_mut().zip(t.translation.to_array().into_iter().chain([t.scale]).chain(t.rotation.to_array()))
            {
                *b = v.to_bits();
            }
            let key = match node.kind {
                NodeKind::Primitive { shape, .. } => Key::Primitive(bits, format!("{shape:?}")),
                NodeKind::Blend { blend, a, b } => {
                    Key::Blend(bits, blend.op, blend.k.to_bits(), blend.kernel, [out[a.index()], out[b.index()]])
                }
            };
            let next = ids.len() as u32;
            out.push(*ids.entry(key).or_insert(next));
        }
        out
    }

    /// The bounding sphere of everything drawn, in world space.
    pub fn bounds(&self) -> Bounds {
        let all = self.node_bounds();
        self.roots.iter().map(|r| all[r.index()]).reduce(|a, b| a.union(&b)).unwrap_or(Bounds::EMPTY)
    }
}
