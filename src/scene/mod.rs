//! The scene: a typed arena of primitives, blends and modifiers, with transforms, materials, bounds,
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
mod modifier;
mod node;
mod primitive;
mod region;
mod settings;
mod stages;
mod transform;
mod view;

pub(crate) use blend::MAX_K;
pub use blend::{Blend, BlendOp, SmoothKernel};
pub use bounds::Bounds;
pub(crate) use bounds::warp_bounds;
pub use check::FieldError;
pub(crate) use check::{AXES, check_each, check_finite, check_non_negative, check_positive};
#[cfg(feature = "json")]
pub use file::SceneFile;
pub use material::Material;
pub(crate) use modifier::ValueForm;
pub use modifier::{MAX_COPIES, MAX_RATE, MAX_SPACING, MAX_STRETCH, Modifier, ModifierKind};
pub use node::{MaterialId, Node, NodeId, NodeKind};
pub use primitive::{Primitive, PrimitiveKind};
pub use region::Region;
pub use settings::RenderSettings;
pub use stages::{Stage, Stages};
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
#[derive(Debug)]
pub struct Scene {
    /// Which scene this is, for its handles: another scene's are refused.
    identity: u64,
    /// The scenes this one was cloned from, each with the nodes and materials it had
    /// then: their handles to those name the same nodes here.
    ancestors: Vec<Ancestor>,
    nodes: Vec<Node>,
    materials: Vec<Material>,
    roots: Vec<NodeId>,
}

/// A scene a clone came from: its identity, and its nodes' and materials' counts when it
/// was cloned.
#[derive(Clone, Copy, Debug)]
struct Ancestor {
    identity: u64,
    nodes: usize,
    materials: usize,
}

/// A clone is a scene of its own: the handles it makes are refused by the scene it came
/// from, where they may name other nodes; it takes that scene's handles to the nodes and
/// materials it had when cloned, which it shares.
impl Clone for Scene {
    fn clone(&self) -> Self {
        let mut ancestors = self.ancestors.clone();
        ancestors.push(Ancestor { identity: self.identity, nodes: self.nodes.len(), materials: self.materials.len() });
        Scene {
            identity: next_identity(),
            ancestors,
            nodes: self.nodes.clone(),
            materials: self.materials.clone(),
            roots: self.roots.clone(),
        }
    }
}

/// A scene identity no scene has had: a 64-bit count, which does not wrap.
fn next_identity() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl Default for Scene {
    fn default() -> Self {
        Self::new()
    }
}

/// Scenes are equal when their nodes, materials and roots are, whichever scenes they are.
impl PartialEq for Scene {
    fn eq(&self, other: &Self) -> bool {
        self.nodes == other.nodes && self.materials == other.materials && self.roots == other.roots
    }
}

impl Scene {
    /// An empty scene, with an identity of its own that its handles carry.
    pub fn new() -> Self {
        Scene {
            identity: next_identity(),
            ancestors: Vec::new(),
            nodes: Vec::new(),
            materials: Vec::new(),
            roots: Vec::new(),
        }
    }

    /// Whether a handle to entry `index` that scene `scene` made is this scene's: its
    /// own, or an ancestor's to an entry it had when cloned (`nodes` or materials).
    fn takes(&self, scene: u64, index: usize, nodes: bool) -> bool {
        scene == self.identity
            || self.ancestors.iter().any(|a| a.identity == scene && index < if nodes { a.nodes } else { a.materials })
    }

    /// The handle of node `index` of this scene, in range or not.
    pub(crate) fn node_id(&self, index: u32) -> NodeId {
        NodeId::new(index, self.identity)
    }

    /// The handle of material `index` of this scene, in range or not.
    pub(crate) fn material_id(&self, index: u32) -> MaterialId {
        MaterialId::new(index, self.identity)
    }

    /// Adds a material.
    pub fn add_material(&mut self, material: Material) -> Result<MaterialId> {
        let id = self.material_id(self.materials.len() as u32);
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

    /// Adds a modifier of an existing node, with the identity transform: the node's field
    /// reshaped ([`Modifier`]), in the modifier's frame.
    ///
    /// ```
    /// use sdfmarch::compile::Tape;
    /// use sdfmarch::cpu::distance;
    /// use sdfmarch::glam::{DVec3, Vec3};
    /// use sdfmarch::scene::{Material, Modifier, Primitive, Scene};
    ///
    /// # fn main() -> sdfmarch::Result<()> {
    /// let mut scene = Scene::new();
    /// let m = scene.add_material(Material::new(Vec3::ONE))?;
    /// let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m)?;
    /// // A hollow ball: a shell 0.125 to either side of the sphere.
    /// let shell = scene.add_modifier(Modifier::Onion { thickness: 0.125 }, ball)?;
    /// scene.add_root(shell)?;
    /// let tape = Tape::compile(&scene)?;
    /// // At the centre, 1 inside the sphere: 0.875 from the shell.
    /// assert_eq!(distance::<f64>(&tape, DVec3::ZERO), 0.875);
    /// # Ok(())
    /// # }
    /// ```
    pub fn add_modifier(&mut self, modifier: Modifier, child: NodeId) -> Result<NodeId> {
        self.push(Node { kind: NodeKind::Modifier { modifier, child }, transform: Transform::IDENTITY })
    }

    /// Adds a node of any kind.
    pub(crate) fn push(&mut self, node: Node) -> Result<NodeId> {
        let id = self.node_id(self.nodes.len() as u32);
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
        self.replace_primitive(node, "`Scene::set_shape`", "primitive", "is a {kind}, not a primitive", |s, _| {
            *s = shape
        })
    }

    /// Sets a primitive's material, keeping its shape.
    pub fn set_material(&mut self, node: NodeId, material: MaterialId) -> Result<()> {
        let reason = "is a {kind}, which has no material of its own";
        self.replace_primitive(node, "`Scene::set_material`", "material", reason, |_, m| *m = material)
    }

    /// Edits a primitive's shape and material with `edit`; another kind of node is
    /// refused, the error naming `field` with `reason` (in which `{kind}` is the node's).
    fn replace_primitive(
        &mut self,
        node: NodeId,
        what: &str,
        field: &str,
        reason: &str,
        edit: impl FnOnce(&mut Primitive, &mut MaterialId),
    ) -> Result<()> {
        self.replace_kind(node, what, field, reason, |kind| match kind {
            NodeKind::Primitive { shape, material } => {
                edit(shape, material);
                true
            }
            _ => false,
        })
    }

    /// Replaces a blend's operation and parameters, keeping its operands.
    pub fn set_blend(&mut self, node: NodeId, blend: Blend) -> Result<()> {
        self.replace_kind(node, "`Scene::set_blend`", "blend", "is a {kind}, not a blend", |kind| match kind {
            NodeKind::Blend { blend: b, .. } => {
                *b = blend;
                true
            }
            _ => false,
        })
    }

    /// Replaces a modifier's modification and parameters, keeping its child.
    pub fn set_modifier(&mut self, node: NodeId, modifier: Modifier) -> Result<()> {
        let reason = "is a {kind}, not a modifier";
        self.replace_kind(node, "`Scene::set_modifier`", "modifier", reason, |kind| match kind {
            NodeKind::Modifier { modifier: m, .. } => {
                *m = modifier;
                true
            }
            _ => false,
        })
    }

    /// Edits a node's kind with `edit`, which returns whether the node is of the kind it
    /// edits; where not, the error names `field` with `reason`, in which `{kind}` is the
    /// node's kind.
    fn replace_kind(
        &mut self,
        node: NodeId,
        what: &str,
        field: &str,
        reason: &str,
        edit: impl FnOnce(&mut NodeKind) -> bool,
    ) -> Result<()> {
        let mut kind = self.lookup(node, what)?.kind;
        if !edit(&mut kind) {
            let named = match kind {
                NodeKind::Primitive { .. } => "primitive",
                NodeKind::Blend { .. } => "blend",
                NodeKind::Modifier { .. } => "modifier",
            };
            let reason = reason.replace("{kind}", named);
            return Err(SceneError::InvalidNode { node, field: field.into(), reason }.into());
        }
        self.replace(node, what, |n| n.kind = kind)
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
        let target = format!("node {id}");
        if !self.takes(id.scene(), id.index(), true) {
            return Err(self.unknown(id.scene(), what.into(), target));
        }
        self.nodes.get(id.index()).ok_or_else(|| SceneError::UnknownHandle { what: what.into(), target }.into())
    }

    /// Every node, in insertion order (children before parents).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The handles of every node, in insertion order.
    pub fn node_ids(&self) -> impl Iterator<Item = NodeId> + '_ {
        (0..self.nodes.len() as u32).map(|i| self.node_id(i))
    }

    /// Every material.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The roots, drawn as their union.
    pub fn roots(&self) -> &[NodeId] {
        &self.roots
    }

    /// The error for a handle `target` used at `what` that this scene does not have:
    /// another scene's where `scene` is not this one's identity.
    fn unknown(&self, scene: u64, what: String, target: String) -> crate::Error {
        match scene == self.identity {
            true => SceneError::UnknownHandle { what, target }.into(),
            false => SceneError::ForeignHandle { what, target }.into(),
        }
    }

    fn check_node(&self, id: NodeId, node: &Node) -> Result<()> {
        let field_err = |e: FieldError| SceneError::InvalidNode { node: id, field: e.field, reason: e.reason };
        node.transform.validate().map_err(field_err)?;
        match node.kind {
            NodeKind::Primitive { shape, material } => {
                shape.validate().map_err(field_err)?;
                if !self.takes(material.scene(), material.index(), false) || material.index() >= self.materials.len() {
                    let (what, target) = (format!("node {id} `material`"), format!("material {material}"));
                    return Err(self.unknown(material.scene(), what, target));
                }
            }
            NodeKind::Blend { blend, a, b } => {
                blend.validate().map_err(field_err)?;
                self.check_children(id, &[("a", a), ("b", b)])?;
            }
            NodeKind::Modifier { modifier, child } => {
                modifier.validate().map_err(field_err)?;
                self.check_children(id, &[("child", child)])?;
            }
        }
        Ok(())
    }

    /// That each of node `id`'s `children` (with its field's name) is a node of this
    /// scene listed before it.
    fn check_children(&self, id: NodeId, children: &[(&str, NodeId)]) -> Result<()> {
        for &(field, child) in children {
            if !self.takes(child.scene(), child.index(), true) || child.index() >= id.index() {
                return Err(self.unknown(child.scene(), format!("node {id} `{field}`"), format!("node {child}")));
            }
        }
        Ok(())
    }
}
