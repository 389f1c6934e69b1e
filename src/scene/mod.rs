//! The scene: a typed arena of primitives and blends, with transforms, materials, bounds,
//! and the camera, lighting and settings that a scene file carries.
//!
//! Nodes are appended; a blend can only name nodes that already exist, so the hierarchy
//! is acyclic by construction and every node's children have smaller indices.

mod blend;
mod bounds;
mod check;
#[cfg(feature = "json")]
mod file;
mod material;
mod node;
mod primitive;
mod settings;
mod transform;
mod view;

pub(crate) use blend::MAX_K;
pub use blend::{Blend, BlendOp, SmoothKernel};
pub use bounds::Bounds;
pub use check::FieldError;
pub(crate) use check::{check_finite, check_non_negative, check_positive};
#[cfg(feature = "json")]
pub use file::SceneFile;
pub use material::Material;
pub use node::{MaterialId, Node, NodeId, NodeKind};
pub use primitive::{Primitive, PrimitiveKind};
pub use settings::{RenderSettings, Stages};
pub use transform::Transform;
pub use view::{Camera, CameraBasis, DirectionalLight, Lighting, PixelRays, Projection};

use crate::{Result, SceneError};

/// The node arena. Its roots are drawn as their implicit union.
///
/// Nodes are only appended, and a blend names nodes already in the arena, so the
/// hierarchy has no cycles. A node can be used by several blends or roots: each use is
/// evaluated in its own parent's frame.
///
/// ```
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::scene::{Blend, Material, Primitive, Scene, Transform};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let steel = scene.add_material(Material { albedo: Vec3::splat(0.7), roughness: 0.3, metalness: 1.0 })?;
/// let block = scene.add_primitive(Primitive::Box { half_extents: Vec3::new(1.0, 0.5, 1.0) }, steel)?;
/// let hole = scene.add_primitive(Primitive::Cylinder { half_height: 1.0, radius: 0.3 }, steel)?;
/// let drilled = scene.add_blend(Blend::smooth_subtraction(0.05), block, hole)?;
/// scene.set_transform(drilled, Transform::from_translation(Vec3::Y))?;
/// scene.add_root(drilled)?;
/// // Edits are checked like additions, naming the node and the field.
/// assert!(scene.set_shape(hole, Primitive::Cylinder { half_height: 1.0, radius: -0.3 }).is_err());
/// assert_eq!(scene.nodes().len(), 3);
/// # Ok(())
/// # }
/// ```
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
        material.validate().map_err(|e| SceneError::InvalidMaterial {
            material: id,
            field: e.field,
            reason: e.reason,
        })?;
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
    pub(crate) fn push(&mut self, node: Node) -> Result<NodeId> {
        let id = NodeId(self.nodes.len() as u32);
        self.check_node(id, &node)?;
        self.nodes.push(node);
        Ok(id)
    }

    /// Marks a node as a root to draw.
    pub fn add_root(&mut self, node: NodeId) -> Result<()> {
        self.lookup(node, "`Scene::add_root`")?;
        self.roots.push(node);
        Ok(())
    }

    /// Sets a node's transform.
    pub fn set_transform(&mut self, node: NodeId, transform: Transform) -> Result<()> {
        self.replace(node, "`Scene::set_transform`", |n| n.transform = transform)
    }

    /// Replaces a primitive's shape (a parameter edit), keeping its material.
    pub fn set_shape(&mut self, node: NodeId, shape: Primitive) -> Result<()> {
        self.replace_primitive(node, "`Scene::set_shape`", "primitive", "is a blend, not a primitive", |s, _| {
            *s = shape
        })
    }

    /// Sets a primitive's material, keeping its shape.
    pub fn set_material(&mut self, node: NodeId, material: MaterialId) -> Result<()> {
        let reason = "is a blend, which has no material of its own";
        self.replace_primitive(node, "`Scene::set_material`", "material", reason, |_, m| *m = material)
    }

    /// Edits a primitive's shape and material with `edit`; a blend is refused, the error
    /// naming `field` with `reason`.
    fn replace_primitive(
        &mut self,
        node: NodeId,
        what: &str,
        field: &str,
        reason: &str,
        edit: impl FnOnce(&mut Primitive, &mut MaterialId),
    ) -> Result<()> {
        match self.lookup(node, what)?.kind {
            NodeKind::Primitive { .. } => self.replace(node, what, |n| {
                if let NodeKind::Primitive { shape, material } = &mut n.kind {
                    edit(shape, material);
                }
            }),
            NodeKind::Blend { .. } => {
                Err(SceneError::InvalidNode { node, field: field.into(), reason: reason.into() }.into())
            }
        }
    }

    /// Replaces a blend's operation and parameters, keeping its operands.
    pub fn set_blend(&mut self, node: NodeId, blend: Blend) -> Result<()> {
        match self.lookup(node, "`Scene::set_blend`")?.kind {
            NodeKind::Blend { .. } => self.replace(node, "`Scene::set_blend`", |n| {
                if let NodeKind::Blend { blend: b, .. } = &mut n.kind {
                    *b = blend;
                }
            }),
            NodeKind::Primitive { .. } => Err(SceneError::InvalidNode {
                node,
                field: "blend".into(),
                reason: "is a primitive, not a blend".into(),
            }
            .into()),
        }
    }

    fn replace(&mut self, id: NodeId, what: &str, edit: impl FnOnce(&mut Node)) -> Result<()> {
        let mut node = *self.lookup(id, what)?;
        edit(&mut node);
        self.check_node(id, &node)?;
        self.nodes[id.index()] = node;
        Ok(())
    }

    /// The node behind a handle.
    pub fn node(&self, id: NodeId) -> Result<&Node> {
        self.lookup(id, "`Scene::node`")
    }

    /// The node behind a handle, or an error that names the call (`what`) it was passed to.
    fn lookup(&self, id: NodeId, what: &str) -> Result<&Node> {
        self.nodes
            .get(id.index())
            .ok_or_else(|| SceneError::UnknownHandle { what: what.into(), target: format!("node {id}") }.into())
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
        let field_err = |e: FieldError| SceneError::InvalidNode { node: id, field: e.field, reason: e.reason };
        node.transform.validate().map_err(field_err)?;
        match node.kind {
            NodeKind::Primitive { shape, material } => {
                shape.validate().map_err(field_err)?;
                if material.index() >= self.materials.len() {
                    return Err(SceneError::UnknownHandle {
                        what: format!("node {id} `material`"),
                        target: format!("material {material}"),
                    }
                    .into());
                }
            }
            NodeKind::Blend { blend, a, b } => {
                blend.validate().map_err(field_err)?;
                for (field, child) in [("a", a), ("b", b)] {
                    if child.index() >= id.index() {
                        return Err(SceneError::UnknownHandle {
                            what: format!("node {id} `{field}`"),
                            target: format!("node {child}"),
                        }
                        .into());
                    }
                }
            }
        }
        Ok(())
    }
}
