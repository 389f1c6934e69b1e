//! The compiler: a scene's blend hierarchy, flattened into a postorder tape with the
//! shallowest stack, its transforms composed in f64 and its empty nodes left out.

use std::collections::BTreeSet;
use std::hash::BuildHasher;

use glam::DVec3;
use rustc_hash::FxHashMap;

use super::domain::Frame;
use super::{Bvh, FeatureSet, Instr, InverseTransform, MIN_PRUNED_LEN, Object, Prune, Tape, primitive_params};
use crate::scene::{Blend, BlendOp, Bounds, NodeId, NodeKind, Primitive, Scene};
use crate::{Result, SceneError};

/// A node of the tree being emitted: a scene node, or the j-th link of the implicit
/// union chain over the roots.
#[derive(Clone, Copy)]
enum Item {
    Node(NodeId),
    Roots(usize),
}

impl Tape {
    /// Compiles a scene. Children are ordered by Sethi-Ullman number so that the stack
    /// is as shallow as possible.
    ///
    /// Empty nodes ([`Scene::node_bounds`]) are left out: a root that is empty draws
    /// nothing, and a blend with an empty operand is its other operand (`a ∪ ∅ = a`,
    /// `a - ∅ = a`, also for the smooth kinds, whose blend with `+inf` is the plain
    /// value). A scene whose roots are all empty compiles to a tape with no objects,
    /// which every ray misses.
    pub fn compile(scene: &Scene) -> Result<Tape> {
        Tape::compile_ordered(scene, true, Tape::MAX_INSTRUCTIONS)
    }

    /// Compiles a scene with every blend's operands in the order written (`a`, then
    /// `b`), not reordered to keep the stack shallow: a right-leaning chain of `n` blends
    /// then needs a stack of `n + 1` values where [`Tape::compile`] needs 2. The values
    /// are the same; this is for measuring what the order saves in stack and registers
    /// (`cargo bench --bench occupancy`).
    pub fn compile_as_written(scene: &Scene) -> Result<Tape> {
        Tape::compile_ordered(scene, false, Tape::MAX_INSTRUCTIONS)
    }

    /// Compiles a scene, with each blend's deeper operand first where `shallow` is set,
    /// into a tape of at most `max_instructions`.
    fn compile_ordered(scene: &Scene, shallow: bool, max_instructions: usize) -> Result<Tape> {
        if scene.roots().is_empty() {
            return Err(SceneError::NoRoots.into());
        }
        let node_bounds = scene.node_bounds();
        let flat = flatten_unions(scene, &node_bounds, max_instructions)?;
        let mut e = Emitter::new(scene, node_bounds, flat, shallow);
        if e.flat.is_empty() {
            return Ok(e.tape);
        }
        let mut work = vec![Work::Visit(Item::Roots(e.flat.len() - 1), Frame::WORLD, None)];
        while let Some(w) = work.pop() {
            let (item, parent, root) = match w {
                Work::Emit(instr, bounds, closes) => {
                    e.emit_blend(instr, bounds, closes);
                    continue;
                }
                Work::Modify(instr, bounds) => {
                    e.emit_modifier(instr, bounds);
                    continue;
                }
                Work::Prune(prune) => {
                    e.open_prune(prune);
                    continue;
                }
                Work::EndObject(j) => {
                    e.tape.objects[j].end = e.tape.instrs.len() as u32;
                    continue;
                }
                Work::Visit(item, parent, root) => {
                    if let Some(j) = root {
                        e.tape.objects[j].start = e.tape.instrs.len() as u32;
                        work.push(Work::EndObject(j));
                    }
                    (item, parent, root)
                }
            };
            // A node visited adds an instruction at least, to those made and to come.
            check_instructions(e.tape.instrs.len() + e.pending + 1, max_instructions)?;
            e.top = root;
            e.visit(item, parent, &mut work)?;
        }
        Ok(e.finish())
    }
}

/// What is left to do, on the compile's work stack.
enum Work {
    /// Visit a node; the index is set for a root's top node.
    Visit(Item, Frame, Option<usize>),
    /// Emit a blend, whose node has these world bounds; with `true`, it closes the last
    /// prune still open.
    Emit(Instr, Bounds, bool),
    /// Emit a modifier, whose node has these world bounds.
    Modify(Instr, Bounds),
    /// Open a prune in front of the next operand.
    Prune(Prune),
    /// Root `j`'s instructions end here.
    EndObject(usize),
}

/// One compile's state: the scene's tables, and the tape as far as it is emitted.
struct Emitter<'a> {
    nodes: &'a [crate::scene::Node],
    node_bounds: Vec<Bounds>,
    /// The objects, each with the frame its unions place it in ([`flatten_unions`]).
    flat: Vec<(NodeId, Frame)>,
    /// Each node's Sethi-Ullman label and subtree size, and the labels of the chain over
    /// the roots, link by link.
    label: Vec<u32>,
    size: Vec<usize>,
    root_label: Vec<u32>,
    shallow: bool,
    tape: Tape,
    /// Equal transforms are stored once: by the hash of their bits, checked against the
    /// transform stored (a rare collision stores the second one as well), which keeps
    /// the table at 12 bytes a transform rather than the 108 of its bits.
    transform_ids: FxHashMap<u64, u32>,
    /// Each primitive node's parameters, once stored.
    param_ids: Vec<Option<u32>>,
    materials: BTreeSet<usize>,
    /// The stack's depth after the instructions emitted.
    depth: u32,
    /// The blends and prunes on the work stack, each an instruction to come.
    pending: usize,
    open_prunes: Vec<usize>,
    /// The object whose top node is being visited, for a repeat there to fold it.
    top: Option<usize>,
}

impl<'a> Emitter<'a> {
    fn new(scene: &'a Scene, node_bounds: Vec<Bounds>, flat: Vec<(NodeId, Frame)>, shallow: bool) -> Self {
        let nodes = scene.nodes();
        // Sethi-Ullman labels and subtree sizes; children always precede parents in the arena.
        let mut label = vec![1u32; nodes.len()];
        let mut size = vec![1usize; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            match n.kind {
                NodeKind::Blend { a, b, .. } => {
                    label[i] = join_labels(label[a.index()], label[b.index()]);
                    size[i] = size[a.index()].saturating_add(size[b.index()]).saturating_add(1);
                }
                // A modifier that moves points unions its candidate copies.
                NodeKind::Modifier { modifier, child } => {
                    let copies = usize::from(modifier.kind().moves_points());
                    label[i] = label[child.index()] + copies as u32;
                    size[i] = size[child.index()].saturating_add(1);
                }
                NodeKind::Primitive { .. } => {}
            }
        }
        let mut root_label: Vec<u32> = flat.first().map(|r| label[r.0.index()]).into_iter().collect();
        for r in flat.iter().skip(1) {
            let prev = *root_label.last().unwrap_or(&1);
            root_label.push(join_labels(prev, label[r.0.index()]));
        }
        // About an instruction a node, a capacity rather than a bound: prunes and shared
        // nodes add more.
        let mut tape = Tape {
            instrs: Vec::with_capacity(nodes.len() + flat.len()),
            params: Vec::with_capacity(4 * (nodes.len() + flat.len())),
            transforms: Vec::new(),
            domains: Vec::new(),
            materials: scene.materials().to_vec(),
            max_depth: 0,
            bounds: scene.roots_bounds(&node_bounds),
            objects: Vec::with_capacity(flat.len()),
            features: FeatureSet::default(),
            cells: Vec::new(),
            folds: Vec::new(),
            cell_code: Vec::new(),
            instr_bounds: Vec::with_capacity(nodes.len() + flat.len()),
            capped_cells: 0,
            bvh: Bvh::default(),
        };
        for &(r, parent) in &flat {
            tape.objects.push(Object {
                start: 0,
                end: 0,
                bounds: parent.place(&node_bounds[r.index()]),
                cells: None,
                fold: None,
            });
        }
        Emitter {
            nodes,
            node_bounds,
            flat,
            label,
            size,
            root_label,
            shallow,
            tape,
            transform_ids: FxHashMap::default(),
            param_ids: vec![None; nodes.len()],
            materials: BTreeSet::new(),
            depth: 0,
            pending: 0,
            open_prunes: Vec::new(),
            top: None,
        }
    }

    fn label_of(&self, item: Item) -> u32 {
        match item {
            Item::Node(id) => self.label[id.index()],
            Item::Roots(j) => self.root_label[j],
        }
    }

    fn empty(&self, id: NodeId) -> bool {
        self.node_bounds[id.index()].is_empty()
    }

    /// Emits a blend: it pops two operands and pushes one. With `closes`, it ends the
    /// last prune still open, whose skip count is now known.
    fn emit_blend(&mut self, instr: Instr, bounds: Bounds, closes: bool) {
        self.pending -= 1;
        self.depth -= 1;
        self.tape.instrs.push(instr);
        self.tape.instr_bounds.push(bounds);
        if closes {
            #[expect(clippy::expect_used, reason = "`closes` is set only for a blend whose prune was pushed")]
            let at: usize = self.open_prunes.pop().expect("a prune was opened for this blend");
            let len = self.tape.instrs.len();
            if let Instr::Prune { skip, .. } = &mut self.tape.instrs[at] {
                *skip = (len - at - 1) as u32;
            }
        }
    }

    /// Emits a modifier: it pops one value and pushes one.
    fn emit_modifier(&mut self, instr: Instr, bounds: Bounds) {
        self.pending -= 1;
        self.tape.instrs.push(instr);
        self.tape.instr_bounds.push(bounds);
    }

    /// Emits a prune in front of the next operand, its skip count to come.
    fn open_prune(&mut self, prune: Prune) {
        self.pending -= 1;
        self.open_prunes.push(self.tape.instrs.len());
        self.tape.features.prunes = true;
        let param = self.tape.params.len() as u32;
        self.tape.params.extend(prune.params());
        self.tape.instrs.push(Instr::Prune { param, skip: 0 });
        self.tape.instr_bounds.push(Bounds::UNBOUNDED);
    }

    /// Visits `item` in the frame `parent`: emits a primitive, or pushes a blend's work.
    fn visit(&mut self, item: Item, parent: Frame, work: &mut Vec<Work>) -> Result<()> {
        let (blend, a, b, world, node) = match item {
            Item::Roots(0) => {
                work.push(Work::Visit(Item::Node(self.flat[0].0), self.flat[0].1, Some(0)));
                return Ok(());
            }
            Item::Roots(j) => (Blend::union(), Item::Roots(j - 1), Item::Node(self.flat[j].0), parent, None),
            Item::Node(id) => {
                let n = &self.nodes[id.index()];
                let world = parent.then_node(id, &n.transform)?;
                match n.kind {
                    NodeKind::Primitive { shape, material } => {
                        let bounds = parent.place(&self.node_bounds[id.index()]);
                        self.emit_primitive(id, shape, material.index(), world, bounds);
                        return Ok(());
                    }
                    NodeKind::Blend { a, b, .. } if self.empty(a) || self.empty(b) => {
                        work.push(Work::Visit(Item::Node(if self.empty(a) { b } else { a }), world, None));
                        return Ok(());
                    }
                    NodeKind::Blend { blend, a, b } => (blend, Item::Node(a), Item::Node(b), world, Some(id)),
                    NodeKind::Modifier { modifier, child } => {
                        let bounds = parent.place(&self.node_bounds[id.index()]);
                        return self.visit_modifier(id, modifier, child, world, bounds, work);
                    }
                }
            }
        };
        self.tape.features.blends.insert(blend.op);
        if blend.op.is_smooth() {
            self.tape.features.kernels.insert(blend.kernel);
        }
        let param = self.tape.params.len() as u32;
        let k_world = blend.k as f64 * world.scale();
        if let (Some(id), true) = (node, k_world > crate::scene::MAX_K as f64) {
            let reason = format!(
                "is {k_world:e} in world units under its ancestors' scales, above the {:e} that the f32 kernels allow",
                crate::scene::MAX_K
            );
            return Err(SceneError::InvalidNode { node: id, field: "k".into(), reason }.into());
        }
        self.tape.params.extend([k_world, 0.0, 0.0, 0.0]);
        let swapped = self.shallow && self.label_of(b) > self.label_of(a);
        // In the chain over the roots, `b` of link `j` is root `j` itself.
        let b_root = match item {
            Item::Roots(j) => Some(j),
            Item::Node(_) => None,
        };
        let (first, second) = if swapped { ((b, b_root), (a, None)) } else { ((a, None), (b, b_root)) };
        // Inside a root, a large second operand gets a bounding proxy; the chain over the
        // roots has object culling instead.
        // Under a modifier that moves points, every node's bounds are the modifier's.
        let prune = match second {
            (Item::Node(id), None) if self.size[id.index()] >= MIN_PRUNED_LEN && world.chain.is_none() => {
                Prune::for_blend(&blend, k_world, !swapped, world.place(&self.node_bounds[id.index()]))
            }
            _ => None,
        };
        self.pending += 1 + usize::from(prune.is_some());
        let bounds = node.map_or(Bounds::UNBOUNDED, |id| parent.place(&self.node_bounds[id.index()]));
        work.push(Work::Emit(
            Instr::Blend { op: blend.op, kernel: blend.kernel, param, swapped, closes_copies: false, node },
            bounds,
            prune.is_some(),
        ));
        // An object of the chain over the roots sits in the frame its unions gave it.
        let frame = |root: Option<usize>| root.map_or(world, |j| self.flat[j].1);
        work.push(Work::Visit(second.0, frame(second.1), second.1));
        if let Some(prune) = prune {
            work.push(Work::Prune(prune));
        }
        work.push(Work::Visit(first.0, frame(first.1), first.1));
        Ok(())
    }

    /// Emits primitive node `id` in the frame `world`, within world `bounds`.
    fn emit_primitive(&mut self, id: NodeId, shape: Primitive, material: usize, world: Frame, bounds: Bounds) {
        // A plane is unbounded, so it can pass near the camera while its frame's origin
        // is far away: its frame is folded into a world plane here, in f64, where no
        // modifier moves its points.
        let plane = matches!(shape, Primitive::Plane { .. }) && world.chain.is_none() && !world.sim.is_identity();
        let tape = &mut self.tape;
        let param = if plane {
            let q = primitive_params(&shape);
            let (n, c) = world.sim.inverse().world_plane(DVec3::new(q[0], q[1], q[2]), q[3]);
            tape.params.extend([n.x, n.y, n.z, c]);
            tape.params.len() as u32 - 4
        } else {
            *self.param_ids[id.index()].get_or_insert_with(|| {
                let at = tape.params.len() as u32;
                tape.params.extend(primitive_params(&shape));
                at
            })
        };
        let transform = if plane { None } else { self.frame_transform(&world) };
        let tape = &mut self.tape;
        tape.features.primitives.insert(shape.kind());
        self.materials.insert(material);
        self.depth += 1;
        tape.max_depth = tape.max_depth.max(self.depth);
        tape.instrs.push(Instr::Primitive {
            kind: shape.kind(),
            param,
            transform,
            material: material as u32,
            node: id,
        });
        self.tape.instr_bounds.push(bounds);
    }

    /// The transform from the world to the frame `world`, after its chain of steps where it
    /// has one; `None` for the world's own frame.
    pub(super) fn frame_transform(&mut self, world: &Frame) -> Option<u32> {
        match world.chain {
            Some(c) => {
                let relative = world.sim.inverse();
                let mut inv = InverseTransform::new(relative.matrix, relative.offset, world.scale());
                inv.domain = Some(c.first);
                Some(self.transform_index(inv))
            }
            None => (!world.sim.is_identity()).then(|| self.transform_index(world.sim.inverse())),
        }
    }

    /// The index of `inv` among the tape's transforms, stored if it is new.
    fn transform_index(&mut self, inv: InverseTransform) -> u32 {
        self.tape.features.transforms = true;
        let key = transform_key(&inv);
        let hash = rustc_hash::FxBuildHasher.hash_one(key);
        match self.transform_ids.get(&hash) {
            Some(&at) if transform_key(&self.tape.transforms[at as usize]) == key => at,
            _ => {
                self.tape.transforms.push(inv);
                let at = self.tape.transforms.len() as u32 - 1;
                self.transform_ids.insert(hash, at);
                at
            }
        }
    }

    /// The tape, with its cells and objects' hierarchy built.
    fn finish(self) -> Tape {
        let mut tape = self.tape;
        tape.features.materials_differ = self.materials.len() > 1;
        tape.capped_cells = tape.build_cells(super::cell_tree::Budgets::DEFAULT);
        tape.bvh = Bvh::build(&tape);
        tape.features.hierarchy = tape.bvh.used(tape.objects.len());
        tape
    }
}

/// The scene's objects: its roots, with every nest of hard unions under them opened into
/// its operands, in order (`a` before `b`), each with the frame its unions place it in.
/// Hard union is associative and commutative, and ties go to `a` as they go to the
/// earlier object, so the minimum over these objects is the scene's distance, with its
/// materials. Empty nodes are left out. `n` objects take `2n - 1` instructions at least
/// (one each, and the unions that join them), so more than a tape holds are refused as
/// they come: unions of shared nodes would otherwise open into exponentially many.
fn flatten_unions(scene: &Scene, node_bounds: &[Bounds], max_instructions: usize) -> Result<Vec<(NodeId, Frame)>> {
    let mut out = Vec::with_capacity(scene.roots().len());
    let mut work: Vec<(NodeId, Frame)> = Vec::new();
    for &root in scene.roots() {
        work.push((root, Frame::WORLD));
        while let Some((id, parent)) = work.pop() {
            if node_bounds[id.index()].is_empty() {
                continue;
            }
            let n = &scene.nodes()[id.index()];
            match n.kind {
                NodeKind::Blend { blend, a, b } if blend.op == BlendOp::Union => {
                    let world = parent.then_node(id, &n.transform)?;
                    work.push((b, world));
                    work.push((a, world));
                }
                _ => {
                    check_instructions(2 * out.len() + 1, max_instructions)?;
                    out.push((id, parent));
                }
            }
        }
    }
    Ok(out)
}

/// `TapeTooLarge` where a tape needs more than `max` instructions.
fn check_instructions(needed: usize, max: usize) -> Result<()> {
    if needed <= max {
        return Ok(());
    }
    Err(SceneError::TapeTooLarge { what: "instructions", needed: needed as u64, limit: max as u64 }.into())
}

fn join_labels(a: u32, b: u32) -> u32 {
    if a == b { a + 1 } else { a.max(b) }
}

fn transform_key(t: &InverseTransform) -> [u64; 14] {
    let m = t.matrix.to_cols_array();
    let mut k = [0u64; 14];
    for (slot, v) in k.iter_mut().zip(m.iter().chain(t.offset.to_array().iter()).chain([t.scale].iter())) {
        *slot = v.to_bits();
    }
    k[13] = t.domain.map_or(u64::MAX, u64::from);
    k
}

#[path = "emit_modifiers.rs"]
mod modifiers;

#[cfg(test)]
#[path = "emit_tests.rs"]
mod tests;
