//! The viewer's editable scene: the hierarchy of blends and modifiers as a tree of named
//! items, with the structural edits the arena does not have (delete, reparent, wrap), and
//! the undo history.

use std::sync::Arc;

use sdfmarch::compile::Tape;
use sdfmarch::glam::{Quat, Vec3};
use sdfmarch::scene::{
    Blend, Camera, Lighting, Material, MaterialId, Modifier, ModifierKind, NodeId, NodeKind, Primitive, RenderSettings,
    Scene, SceneFile, Transform,
};

/// Where an item sits: its root's index, then 0 (operand `a`, or a modifier's child) or 1
/// (`b`) per blend or modifier below.
pub type Path = Vec<usize>;

/// One node of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub name: String,
    /// Where the item sits in its parent's frame.
    pub transform: Transform,
    pub kind: ItemKind,
    /// Whether the item, its subtree with it, is left out of the picture (and of
    /// picking). The file format has no visibility: Save writes every item.
    pub hidden: bool,
}

/// A primitive with its material, a blend of two items, or a modifier of one.
#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    Primitive { shape: Primitive, material: usize },
    Blend { blend: Blend, a: Box<Item>, b: Box<Item> },
    Modifier { modifier: Modifier, child: Box<Item> },
}

/// A whole scene file, as the viewer edits it.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    pub roots: Vec<Item>,
    pub materials: Vec<Material>,
    pub camera: Camera,
    pub lighting: Lighting,
    pub settings: RenderSettings,
}

/// The most items the outline holds, copies of shared nodes included.
pub const MAX_ITEMS: u64 = 200_000;
/// The deepest blend tree the outline holds: its items are drawn, copied and dropped
/// recursively.
pub const MAX_DEPTH: usize = 512;

/// The compiled document: its tape, and the path of the item each arena node came from.
pub struct Compiled {
    /// Shared with the CPU path's thread.
    pub tape: Arc<Tape>,
    pub paths: Vec<Path>,
}

impl Document {
    /// The document of a loaded file. Nodes shared by several parents become copies; a
    /// file whose copies would pass [`MAX_ITEMS`] items, or whose tree is deeper than
    /// [`MAX_DEPTH`], is refused with the figure, before any is made.
    pub fn from_file(file: &SceneFile) -> Result<Document, String> {
        let scene = &file.scene;
        // Per arena node, the items and levels its copy has: operands come before the
        // blends that use them, so one pass in arena order counts them all.
        let mut counts: Vec<(u64, usize)> = Vec::with_capacity(scene.nodes().len());
        for node in scene.nodes() {
            counts.push(match node.kind {
                NodeKind::Blend { a, b, .. } => {
                    let (a, b) = (counts[a.index()], counts[b.index()]);
                    (a.0.saturating_add(b.0).saturating_add(1), a.1.max(b.1) + 1)
                }
                NodeKind::Modifier { child, .. } => {
                    let c = counts[child.index()];
                    (c.0.saturating_add(1), c.1 + 1)
                }
                _ => (1, 1),
            });
        }
        let items = scene.roots().iter().fold(0u64, |n, r| n.saturating_add(counts[r.index()].0));
        let depth = scene.roots().iter().map(|r| counts[r.index()].1).max().unwrap_or(0);
        if items > MAX_ITEMS {
            return Err(format!(
                "the outline would hold {items} items (nodes shared by several parents are copied), over the viewer's {MAX_ITEMS}"
            ));
        }
        if depth > MAX_DEPTH {
            return Err(format!("the blend tree is {depth} levels deep, over the viewer's {MAX_DEPTH}"));
        }
        let roots = scene.roots().iter().map(|&r| item(scene, r)).collect();
        Ok(Document {
            roots,
            materials: scene.materials().to_vec(),
            camera: file.camera,
            lighting: file.lighting.clone(),
            settings: file.settings,
        })
    }

    /// The document as a scene file, every item in it, hidden or not, with the arena node
    /// of every item's path.
    pub fn to_file(&self) -> sdfmarch::Result<(SceneFile, Vec<Path>)> {
        self.build(false)
    }

    /// Compiles what is shown: the document less its hidden items.
    pub fn compile(&self) -> sdfmarch::Result<Compiled> {
        let (file, paths) = self.build(true)?;
        Ok(Compiled { tape: Arc::new(Tape::compile(&file.scene)?), paths })
    }

    /// The scene file of every item, or (`shown_only`) of those not hidden: a blend with
    /// one operand hidden is its other operand, in the blend's frame.
    fn build(&self, shown_only: bool) -> sdfmarch::Result<(SceneFile, Vec<Path>)> {
        let mut scene = Scene::new();
        let materials = self.materials.iter().map(|m| scene.add_material(*m)).collect::<sdfmarch::Result<Vec<_>>>()?;
        let mut paths = Vec::new();
        let mut builder = Builder { scene: &mut scene, materials: &materials, paths: &mut paths, shown_only };
        for (i, root) in self.roots.iter().enumerate() {
            if let Some(id) = builder.push(root, &mut vec![i])? {
                builder.scene.add_root(id)?;
            }
        }
        let file = SceneFile { scene, camera: self.camera, lighting: self.lighting.clone(), settings: self.settings };
        Ok((file, paths))
    }

    /// Whether the document and `other` write the same file: equal but for what is hidden.
    pub fn same_file(&self, other: &Document) -> bool {
        (&self.materials, &self.camera, &self.lighting, &self.settings)
            == (&other.materials, &other.camera, &other.lighting, &other.settings)
            && self.roots.len() == other.roots.len()
            && self.roots.iter().zip(&other.roots).all(|(a, b)| a.same_file(b))
    }

    /// Whether the item at `path` is drawn: it and every item above it are not hidden.
    pub fn is_shown(&self, path: &[usize]) -> bool {
        (1..=path.len()).all(|n| self.get(&path[..n]).is_some_and(|item| !item.hidden))
    }

    /// Hides every item but the one at `path` (solo): its siblings at every level above
    /// it, and the other roots; shows it and the items above it.
    pub fn hide_others(&mut self, path: &[usize]) {
        if self.get(path).is_none() {
            return;
        }
        for (i, root) in self.roots.iter_mut().enumerate() {
            root.hidden = i != path[0];
        }
        for n in 1..=path.len() {
            if let Some(item) = self.get_mut(&path[..n]) {
                item.hidden = false;
            }
            if n < path.len()
                && let Some(sibling) = self.get_mut(&[&path[..n], &[1 - path[n]]].concat())
            {
                sibling.hidden = true;
            }
        }
    }

    /// Whether any primitive is shown.
    pub fn draws_anything(&self) -> bool {
        self.roots.iter().any(Item::draws_anything)
    }

    /// Shows every item.
    pub fn show_all(&mut self) {
        for root in &mut self.roots {
            root.visit_mut(&mut |item| item.hidden = false);
        }
    }

    /// The item at `path`, if there is one.
    pub fn get(&self, path: &[usize]) -> Option<&Item> {
        let (first, rest) = path.split_first()?;
        rest.iter().try_fold(self.roots.get(*first)?, |item, &side| item.child(side))
    }

    /// The item at `path`, to edit.
    pub fn get_mut(&mut self, path: &[usize]) -> Option<&mut Item> {
        let (first, rest) = path.split_first()?;
        rest.iter().try_fold(self.roots.get_mut(*first)?, |item, &side| item.child_mut(side))
    }

    /// The path of the outermost of the modifiers right above `path`'s item (each the
    /// child of the next), or `path` itself under none: the shape a click there sees.
    pub fn modified(&self, path: &[usize]) -> Path {
        let mut at = path.to_vec();
        while at.len() > 1 && matches!(self.get(&at[..at.len() - 1]).map(|i| &i.kind), Some(ItemKind::Modifier { .. }))
        {
            at.pop();
        }
        at
    }

    /// The frame `path`'s item sits in: the product of its ancestors' transforms.
    pub fn parent_frame(&self, path: &[usize]) -> Transform {
        (1..path.len())
            .fold(Transform::IDENTITY, |frame, n| self.get(&path[..n]).map_or(frame, |item| frame * item.transform))
    }

    /// Removes the item at `path` and returns it with its world transform. A blend that
    /// loses an operand is replaced by the other, which keeps its place in the world; a
    /// modifier that loses its child goes with it.
    pub fn take(&mut self, path: &[usize]) -> Option<Item> {
        let (&side, parent) = path.split_last()?;
        if let Some(ItemKind::Modifier { .. }) = self.get(parent).filter(|_| !parent.is_empty()).map(|i| &i.kind) {
            if side != 0 {
                return None;
            }
            let modifier = self.take(parent)?;
            let ItemKind::Modifier { child, .. } = modifier.kind else { unreachable!("checked above") };
            return Some(Item { transform: modifier.transform * child.transform, ..*child });
        }
        let frame = self.parent_frame(path);
        let mut taken = if parent.is_empty() {
            (side < self.roots.len()).then(|| self.roots.remove(side))?
        } else {
            let slot = self.get_mut(parent)?;
            if side > 1 || !matches!(slot.kind, ItemKind::Blend { .. }) {
                return None;
            }
            let blend = std::mem::replace(slot, Item::primitive(String::new(), Primitive::Sphere { radius: 0.0 }, 0));
            let ItemKind::Blend { a, b, .. } = blend.kind else { unreachable!("checked above") };
            let (gone, mut kept) = if side == 0 { (*a, *b) } else { (*b, *a) };
            kept.transform = blend.transform * kept.transform;
            *slot = kept;
            gone
        };
        taken.transform = frame * taken.transform;
        Some(taken)
    }

    /// Moves the item at `path` to a root of its own, where it stays in the world; returns
    /// its new path.
    pub fn make_root(&mut self, path: &[usize]) -> Option<Path> {
        if path.len() < 2 {
            return Some(path.to_vec());
        }
        let item = self.take(path)?;
        self.roots.push(item);
        Some(vec![self.roots.len() - 1])
    }

    /// Replaces the item at `path` by a blend of it and `other`. The blend takes the
    /// item's place and transform, so `other` sits in the item's own frame; returns the
    /// path of the blend.
    pub fn wrap(&mut self, path: &[usize], blend: Blend, other: Item) -> Option<Path> {
        self.enclose(path, blend.op.name(), |inner| ItemKind::Blend { blend, a: inner, b: Box::new(other) })
    }

    /// Replaces the item at `path` by `modifier` of it. The modifier takes the item's
    /// place and transform; returns its path.
    pub fn modify(&mut self, path: &[usize], modifier: Modifier) -> Option<Path> {
        self.enclose(path, modifier.kind().name(), |child| ItemKind::Modifier { modifier, child })
    }

    /// [`Document::modify`] with a modifier of `kind` sized to the item: a repeat's copies
    /// 2.5 times the item's reach from its origin apart, so that each fits its cell, a
    /// polar repeat's item moved out along x by twice its reach, clear of the axis that
    /// its copies turn about, an elongation's extent along x its reach (the item about
    /// twice as long), a twist's and a bend's rate the example's over the reach (the same
    /// turn across the item whatever its size), a displacement's amplitude and waves the
    /// example's in units of the reach; the other kinds' examples as they are.
    pub fn modify_sized(&mut self, path: &[usize], kind: ModifierKind) -> Option<Path> {
        let reach = self.reach(path).unwrap_or(1.0);
        let modifier = match kind {
            ModifierKind::Repeat => {
                let Modifier::Repeat { counts, .. } = kind.example() else { return None };
                Modifier::Repeat { spacing: Vec3::splat(2.5 * reach), counts }
            }
            ModifierKind::Elongate => Modifier::Elongate { extent: Vec3::new(reach, 0.0, 0.0) },
            ModifierKind::Twist => Modifier::Twist { rate: 1.5 / reach },
            ModifierKind::Bend => Modifier::Bend { rate: 0.5 / reach },
            ModifierKind::Displace => Modifier::Displace { amplitude: 0.03 * reach, frequency: 12.0 / reach },
            _ => kind.example(),
        };
        let at = self.modify(path, modifier)?;
        if kind == ModifierKind::Polar {
            let child = self.get_mut(&[at.as_slice(), &[0]].concat())?;
            child.transform.translation = Vec3::new(2.0 * reach, 0.0, 0.0);
        }
        Some(at)
    }

    /// How far the item at `path` reaches from its own origin, in its own frame: its
    /// bounding sphere's centre's distance and radius.
    fn reach(&self, path: &[usize]) -> Option<f32> {
        let (file, paths) = self.to_file().ok()?;
        let node = paths.iter().position(|p| p.as_slice() == path)?;
        let bounds = file.scene.node_bounds()[node];
        let item = self.get(path)?;
        let centre = item.transform.inverse().to_daffine().transform_point3(bounds.center);
        let reach = centre.length() + bounds.radius / item.transform.scale as f64;
        (reach.is_finite() && reach > 0.0).then_some(reach as f32)
    }

    /// Replaces the item at `path` by a new one of the kind `around` makes of it, named
    /// `what` and the item's name: the new item takes the item's place and transform,
    /// and the item, in its frame, an identity of its own. Returns the path.
    fn enclose(&mut self, path: &[usize], what: &str, around: impl FnOnce(Box<Item>) -> ItemKind) -> Option<Path> {
        let target = self.get_mut(path)?;
        let placeholder = Item::primitive(String::new(), Primitive::Sphere { radius: 0.0 }, 0);
        let mut inner = std::mem::replace(target, placeholder);
        let transform = std::mem::replace(&mut inner.transform, Transform::IDENTITY);
        let name = format!("{what} {}", inner.name);
        *target = Item { name, transform, kind: around(Box::new(inner)), hidden: false };
        Some(path.to_vec())
    }

    /// Moves the root at `from` into a blend with the root at `onto`; returns the blend's path.
    pub fn combine_roots(&mut self, from: usize, onto: usize, blend: Blend) -> Option<Path> {
        if from == onto || from >= self.roots.len() || onto >= self.roots.len() {
            return None;
        }
        let mut moved = self.roots.remove(from);
        let onto = if from < onto { onto - 1 } else { onto };
        // The blend takes the root's transform: the moved root goes into its frame.
        moved.transform = self.roots[onto].transform.inverse() * moved.transform;
        self.wrap(&[onto], blend, moved)
    }

    /// Moves the item at `from` into a blend with the item at `onto`, where it stays in
    /// the world (the outline's drag and drop); returns the blend's path. Refused (`None`)
    /// onto the item itself or onto one inside it.
    pub fn move_onto(&mut self, from: &[usize], onto: &[usize], blend: Blend) -> Option<Path> {
        if onto.starts_with(from) || self.get(onto).is_none() {
            return None;
        }
        let moved = self.take(from)?;
        // Where `onto` is once `from` is gone: a root after it moves up one; under the
        // blend that lost `from`, the other operand takes the blend's place.
        let (&side, parent) = from.split_last()?;
        let mut onto = onto.to_vec();
        if parent.is_empty() {
            if onto[0] > side {
                onto[0] -= 1;
            }
        } else if onto.len() > parent.len() && onto.starts_with(parent) {
            onto.remove(parent.len());
        }
        // The blend takes the item's place and transform, so `moved` goes into its frame.
        let frame = self.parent_frame(&onto) * self.get(&onto)?.transform;
        let moved = Item { transform: frame.inverse() * moved.transform, ..moved };
        self.wrap(&onto, blend, moved)
    }

    /// A name for a new item that says what it is: `what` and a number.
    pub fn new_name(&self, what: &str) -> String {
        let mut largest = 0;
        for root in &self.roots {
            root.visit(&mut |item| {
                let number = item.name.strip_prefix(what).and_then(|rest| rest.trim().parse::<usize>().ok());
                largest = largest.max(number.unwrap_or(0));
            });
        }
        format!("{what} {}", largest + 1)
    }
}

impl Item {
    /// A primitive item.
    pub fn primitive(name: String, shape: Primitive, material: usize) -> Item {
        Item { name, transform: Transform::IDENTITY, kind: ItemKind::Primitive { shape, material }, hidden: false }
    }

    /// Operand `side` (0 for `a`, 1 for `b`) of a blend, or a modifier's child (0).
    pub fn child(&self, side: usize) -> Option<&Item> {
        match &self.kind {
            ItemKind::Blend { a, b, .. } => [a, b].get(side).map(|c| &***c),
            ItemKind::Modifier { child, .. } => (side == 0).then_some(&**child),
            ItemKind::Primitive { .. } => None,
        }
    }

    /// How many children it has: two operands, one child, or none.
    pub fn children(&self) -> usize {
        match self.kind {
            ItemKind::Blend { .. } => 2,
            ItemKind::Modifier { .. } => 1,
            ItemKind::Primitive { .. } => 0,
        }
    }

    fn child_mut(&mut self, side: usize) -> Option<&mut Item> {
        match &mut self.kind {
            ItemKind::Blend { a, .. } if side == 0 => Some(a),
            ItemKind::Blend { b, .. } if side == 1 => Some(b),
            ItemKind::Modifier { child, .. } if side == 0 => Some(child),
            _ => None,
        }
    }

    fn visit(&self, f: &mut impl FnMut(&Item)) {
        f(self);
        for side in 0..self.children() {
            if let Some(c) = self.child(side) {
                c.visit(f);
            }
        }
    }

    fn draws_anything(&self) -> bool {
        !self.hidden
            && match &self.kind {
                ItemKind::Primitive { .. } => true,
                _ => (0..self.children()).filter_map(|side| self.child(side)).any(Item::draws_anything),
            }
    }

    fn visit_mut(&mut self, f: &mut impl FnMut(&mut Item)) {
        f(self);
        for side in 0..self.children() {
            if let Some(c) = self.child_mut(side) {
                c.visit_mut(f);
            }
        }
    }

    /// Whether the item and `other` write the same nodes: equal but for what is hidden.
    fn same_file(&self, other: &Item) -> bool {
        (&self.name, &self.transform) == (&other.name, &other.transform)
            && match (&self.kind, &other.kind) {
                (ItemKind::Blend { blend, a, b }, ItemKind::Blend { blend: blend2, a: a2, b: b2 }) => {
                    blend == blend2 && a.same_file(a2) && b.same_file(b2)
                }
                (ItemKind::Modifier { modifier, child }, ItemKind::Modifier { modifier: m2, child: c2 }) => {
                    modifier == m2 && child.same_file(c2)
                }
                (kind, kind2) => kind == kind2,
            }
    }
}

fn item(scene: &Scene, id: NodeId) -> Item {
    let node = scene.nodes()[id.index()];
    let kind = match node.kind {
        NodeKind::Primitive { shape, material } => ItemKind::Primitive { shape, material: material.index() },
        NodeKind::Blend { blend, a, b } => {
            ItemKind::Blend { blend, a: Box::new(item(scene, a)), b: Box::new(item(scene, b)) }
        }
        NodeKind::Modifier { modifier, child } => ItemKind::Modifier { modifier, child: Box::new(item(scene, child)) },
        _ => unreachable!("the file format has primitives, blends and modifiers alone"),
    };
    let what = match &kind {
        ItemKind::Primitive { shape, .. } => shape.kind().name(),
        ItemKind::Blend { blend, .. } => blend.op.name(),
        ItemKind::Modifier { modifier, .. } => modifier.kind().name(),
    };
    // Files may hold quaternions of any length (normalised on compile); the editor's
    // compositions and angles need unit ones.
    let transform = Transform { rotation: node.transform.rotation.normalize(), ..node.transform };
    Item { name: format!("{what} #{id}"), transform, kind, hidden: false }
}

/// Adds items to an arena, children first, recording each node's path.
struct Builder<'a> {
    scene: &'a mut Scene,
    materials: &'a [MaterialId],
    paths: &'a mut Vec<Path>,
    /// Whether hidden items are left out.
    shown_only: bool,
}

impl Builder<'_> {
    /// Adds `item`, at `path`; `None` where it is left out, hidden with all it holds.
    fn push(&mut self, item: &Item, path: &mut Path) -> sdfmarch::Result<Option<NodeId>> {
        if self.shown_only && item.hidden {
            return Ok(None);
        }
        let id = match &item.kind {
            ItemKind::Primitive { shape, material } => {
                let Some(&m) = self.materials.get(*material) else {
                    return Err(sdfmarch::SceneError::UnknownHandle {
                        what: format!("`{}`'s material", item.name),
                        target: format!("material {material}"),
                    }
                    .into());
                };
                self.scene.add_primitive(*shape, m)?
            }
            ItemKind::Blend { blend, a, b } => {
                let mut ids = [None, None];
                for (side, c) in [a, b].into_iter().enumerate() {
                    path.push(side);
                    ids[side] = self.push(c, path)?;
                    path.pop();
                }
                match ids {
                    [Some(a), Some(b)] => self.scene.add_blend(*blend, a, b)?,
                    [None, None] => return Ok(None),
                    // The shown operand takes the blend's place, in its frame.
                    [Some(only), None] | [None, Some(only)] => {
                        let own = self.scene.nodes()[only.index()].transform;
                        self.scene.set_transform(only, item.transform * own)?;
                        return Ok(Some(only));
                    }
                }
            }
            ItemKind::Modifier { modifier, child } => {
                path.push(0);
                let child = self.push(child, path)?;
                path.pop();
                // A modifier of nothing shown shows nothing.
                let Some(child) = child else { return Ok(None) };
                self.scene.add_modifier(*modifier, child)?
            }
        };
        self.scene.set_transform(id, item.transform)?;
        debug_assert_eq!(self.paths.len(), id.index());
        self.paths.push(path.clone());
        Ok(Some(id))
    }
}

/// A document with the selection it had, as undo and redo restore it.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub doc: Document,
    pub selected: Option<Path>,
}

/// Undo and redo, as whole documents: small next to a frame, and never out of step.
#[derive(Default)]
pub struct History {
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
}

impl History {
    /// Records `before`, the state before an edit.
    pub fn record(&mut self, before: Snapshot) {
        self.undo.push(before);
        self.redo.clear();
    }

    /// The state an undo returns to.
    pub fn peek_undo(&self) -> Option<&Snapshot> {
        self.undo.last()
    }

    /// The state a redo returns to.
    pub fn peek_redo(&self) -> Option<&Snapshot> {
        self.redo.last()
    }

    /// Steps back: drops the state [`Self::peek_undo`] gave, and keeps `now` for redo.
    pub fn undo(&mut self, now: Snapshot) {
        if self.undo.pop().is_some() {
            self.redo.push(now);
        }
    }

    /// Steps forward: drops the state [`Self::peek_redo`] gave, and keeps `now` for undo.
    pub fn redo(&mut self, now: Snapshot) {
        if self.redo.pop().is_some() {
            self.undo.push(now);
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

/// Rotation as Euler angles in degrees, `[pitch about x, yaw about y, roll about z]`
/// (applied yaw, then pitch, then roll; pitch within ±90°), as the inspector shows it.
pub fn euler_degrees(q: Quat) -> [f32; 3] {
    let (y, x, z) = q.to_euler(sdfmarch::glam::EulerRot::YXZ);
    // Adding 0 turns -0 into 0, which the inspector would show as "-0.0".
    [x, y, z].map(|a| a.to_degrees() + 0.0)
}

/// The rotation of Euler angles in degrees, [`euler_degrees`]'s inverse.
pub fn from_euler_degrees([x, y, z]: [f32; 3]) -> Quat {
    Quat::from_euler(sdfmarch::glam::EulerRot::YXZ, y.to_radians(), x.to_radians(), z.to_radians())
}
