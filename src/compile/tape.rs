//! The postorder tape: one linear instruction stream that every evaluator runs.

use std::collections::{BTreeSet, HashMap};

use glam::{DMat3, DQuat, DVec3};

use crate::scene::{Blend, BlendOp, Bounds, Material, NodeId, NodeKind, PrimitiveKind, Scene, SmoothKernel};
use crate::{Error, Result};

/// `Instr::transform` of a leaf whose world transform is the identity.
pub const NO_TRANSFORM: u32 = u32::MAX;

/// What an instruction does. The numeric code is shared with `shaders/opcodes.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Opcode {
    /// Push the distance of a primitive.
    Primitive(PrimitiveKind),
    /// Pop two distances and push their blend.
    Blend(BlendOp),
    /// A bounding proxy before the second operand of a blend: if the operand's bounding
    /// sphere proves that it cannot change the blend of the value on top of the stack,
    /// jump over the operand and the blend (see [`Prune`]).
    Prune,
}

/// The code of [`Opcode::Prune`].
pub const PRUNE_CODE: u32 = 40;

/// A subtree needs at least this many instructions to get a [`Opcode::Prune`] in front of
/// it: below that, the proxy costs about as much as the subtree.
pub const MIN_PRUNED_LEN: usize = 3;

/// The parameters of an [`Opcode::Prune`], eight values at [`Instr::param`]:
/// `center.xyz, radius, 1 / stretch, margin, sign, 0`. With `top` the value on the stack
/// and `lb` the sphere's lower bound of the operand at `p`, the prune fires when
/// `lb > sign * top + margin`: then the blend returns `top` exactly, with its material.
///
/// - Union (`sign = 1`): the operand is at least `lb`, above `top`.
/// - Subtraction of the operand (`sign = -1`): its negation is at most `-lb`, below `top`.
/// - Their smooth forms with a polynomial kernel: the same, `margin` beyond the kernel's
///   support, where the smooth blend is exactly the hard one (Lipschitz pruning's
///   compact-support argument).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prune {
    /// The operand's world bounding sphere.
    pub bounds: Bounds,
    /// How far beyond `top` the operand must be.
    pub margin: f64,
    /// 1 for a union, -1 for a subtraction of the operand.
    pub sign: f64,
}

impl Prune {
    /// The prune for blending `blend` with an operand bounded by `bounds` evaluated second,
    /// or `None` where no bound can prove the blend equal to the first operand: an
    /// intersection, xor, an exponential kernel, the first operand of a subtraction, or an
    /// unbounded operand.
    pub fn for_blend(blend: &Blend, k_world: f64, second_is_b: bool, bounds: Bounds) -> Option<Prune> {
        if bounds.is_infinite() || bounds.is_empty() {
            return None;
        }
        let support = match (blend.op.is_smooth(), blend.kernel) {
            (false, _) => 0.0,
            (true, SmoothKernel::Quadratic) => 4.0 * k_world,
            (true, SmoothKernel::Cubic) => 6.0 * k_world,
            (true, SmoothKernel::Exponential) => return None,
        };
        let sign = match blend.op {
            BlendOp::Union | BlendOp::SmoothUnion => 1.0,
            BlendOp::Subtraction | BlendOp::SmoothSubtraction if second_is_b => -1.0,
            _ => return None,
        };
        Some(Prune { bounds, margin: support, sign })
    }

    /// The packed parameters.
    pub fn params(&self) -> [f64; 8] {
        let c = self.bounds.center;
        [c.x, c.y, c.z, self.bounds.radius, 1.0 / self.bounds.stretch, self.margin, self.sign, 0.0]
    }
}

impl Opcode {
    /// The numeric code.
    pub fn code(self) -> u32 {
        match self {
            Opcode::Primitive(k) => k as u32,
            Opcode::Blend(op) => op as u32,
            Opcode::Prune => PRUNE_CODE,
        }
    }

    /// Every opcode, in code order.
    pub fn all() -> impl Iterator<Item = Opcode> {
        let prims = PrimitiveKind::ALL.iter().map(|&k| Opcode::Primitive(k));
        prims.chain(BlendOp::ALL.iter().map(|&b| Opcode::Blend(b))).chain([Opcode::Prune])
    }

    /// The name of the WGSL constant that holds this code, such as `OP_ROUND_BOX`.
    pub fn wgsl_name(self) -> String {
        let name = match self {
            Opcode::Primitive(k) => k.name(),
            Opcode::Blend(b) => b.name(),
            Opcode::Prune => "prune",
        };
        format!("OP_{}", name.to_uppercase())
    }
}

/// One tape instruction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instr {
    /// The operation.
    pub op: Opcode,
    /// Offset into [`Tape::params`] (a multiple of 4): a primitive's packed parameters, a
    /// blend's world-space `k`, or a prune's [`Prune::params`].
    pub param: u32,
    /// For a primitive, its index into [`Tape::transforms`], or [`NO_TRANSFORM`].
    pub transform: u32,
    /// For a primitive, its index into [`Tape::materials`].
    pub material: u32,
    /// For a smooth blend, its kernel.
    pub kernel: SmoothKernel,
    /// For a blend, whether operand `b` was evaluated first, so that `a` is on top of the
    /// stack. Keeps non-commutative operations correct under reordering.
    pub swapped: bool,
    /// For a prune, how many instructions it jumps over when it fires: the operand and
    /// the blend.
    pub skip: u32,
    /// The scene node this came from; `None` for the implicit union of the roots.
    pub node: Option<NodeId>,
}

/// A world-to-local similarity: `p_local = matrix * p + offset`, and a local distance
/// becomes a world distance when multiplied by `scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseTransform {
    /// Rotation over scale, world to local.
    pub matrix: DMat3,
    /// Translation, world to local.
    pub offset: DVec3,
    /// Uniform world scale of the local frame.
    pub scale: f64,
}

/// One root of the scene: the instructions `start..end` of the tape compute its distance
/// on their own, and `bounds` encloses it. The scene's distance is the minimum over the
/// objects, which lets an evaluator skip an object whose bounds are farther than the
/// distance it already has, with an identical result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    /// First instruction.
    pub start: u32,
    /// One past the last instruction.
    pub end: u32,
    /// World-space bounds.
    pub bounds: Bounds,
}

/// Which primitives, blends and kernels a tape uses, and what else it needs.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct FeatureSet {
    /// Primitive kinds present.
    pub primitives: BTreeSet<PrimitiveKind>,
    /// Blend operations present, including the implicit union of several roots.
    pub blends: BTreeSet<BlendOp>,
    /// Smooth kernels used by smooth blends.
    pub kernels: BTreeSet<SmoothKernel>,
    /// Whether any primitive has a non-identity world transform.
    pub transforms: bool,
    /// Whether more than one material is referenced.
    pub materials_differ: bool,
    /// Whether the tape holds [`Opcode::Prune`] instructions.
    pub prunes: bool,
}

/// A compiled scene: the postorder instruction stream with its parameter, transform and
/// material tables. Every evaluator (CPU f32, CPU f64, WGSL) runs exactly this.
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    /// Instructions in evaluation order.
    pub instrs: Vec<Instr>,
    /// Packed parameters; each entry's block starts at a multiple of 4.
    pub params: Vec<f64>,
    /// World-to-local transforms of the primitives, deduplicated.
    pub transforms: Vec<InverseTransform>,
    /// Materials, indexed by [`Instr::material`].
    pub materials: Vec<Material>,
    /// The deepest the evaluation stack gets.
    pub max_depth: u32,
    /// World-space bounding sphere of everything drawn.
    pub bounds: Bounds,
    /// The roots, in order, as ranges of `instrs`.
    pub objects: Vec<Object>,
    /// What the tape uses.
    pub features: FeatureSet,
}

/// A similarity transform (rotation, uniform scale, translation) in f64.
#[derive(Clone, Copy, Debug)]
struct Similarity {
    rotation: DQuat,
    translation: DVec3,
    scale: f64,
}

impl Similarity {
    const IDENTITY: Similarity = Similarity { rotation: DQuat::IDENTITY, translation: DVec3::ZERO, scale: 1.0 };

    fn then_local(&self, t: &crate::scene::Transform) -> Similarity {
        Similarity {
            rotation: (self.rotation * t.drotation()).normalize(),
            translation: self.translation + self.rotation * (t.translation.as_dvec3() * self.scale),
            scale: self.scale * t.scale as f64,
        }
    }

    fn is_identity(&self) -> bool {
        self.rotation == DQuat::IDENTITY && self.translation == DVec3::ZERO && self.scale == 1.0
    }

    /// Bounds in this frame's parent: placed by the similarity.
    fn place(&self, b: &Bounds) -> Bounds {
        if b.is_empty() || b.is_infinite() {
            return *b;
        }
        let center = self.translation + self.rotation * (b.center * self.scale);
        Bounds { center, radius: b.radius * self.scale, stretch: b.stretch }
    }

    fn inverse(&self) -> InverseTransform {
        let matrix = DMat3::from_quat(self.rotation).transpose() * (1.0 / self.scale);
        InverseTransform { matrix, offset: -(matrix * self.translation), scale: self.scale }
    }
}

/// A node of the tree being emitted: a scene node, or the j-th link of the implicit
/// union chain over the roots.
#[derive(Clone, Copy)]
enum Item {
    Node(NodeId),
    Roots(usize),
}

impl Tape {
    /// The most instructions a tape may hold (a scene that shares nodes can expand).
    pub const MAX_INSTRUCTIONS: usize = 1 << 22;

    /// Compiles a scene. Children are ordered by Sethi-Ullman number so that the stack
    /// is as shallow as possible.
    ///
    /// Empty nodes ([`Scene::node_bounds`]) are left out: a root that is empty draws
    /// nothing, and a blend with an empty operand is its other operand (`a ∪ ∅ = a`,
    /// `a - ∅ = a`, also for the smooth kinds, whose blend with `+inf` is the plain
    /// value). A scene whose roots are all empty compiles to a tape with no objects,
    /// which every ray misses.
    pub fn compile(scene: &Scene) -> Result<Tape> {
        if scene.roots().is_empty() {
            return Err(Error::EmptyScene);
        }
        let node_bounds = scene.node_bounds();
        let empty = |id: NodeId| node_bounds[id.index()].is_empty();
        let roots: Vec<NodeId> = scene.roots().iter().copied().filter(|&r| !empty(r)).collect();
        let nodes = scene.nodes();
        // Sethi-Ullman labels and subtree sizes; children always precede parents in the arena.
        let mut label = vec![1u32; nodes.len()];
        let mut size = vec![1usize; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            if let NodeKind::Blend { a, b, .. } = n.kind {
                label[i] = join_labels(label[a.index()], label[b.index()]);
                size[i] = size[a.index()].saturating_add(size[b.index()]).saturating_add(1);
            }
        }
        let mut root_label: Vec<u32> = roots.first().map(|r| label[r.index()]).into_iter().collect();
        for r in roots.iter().skip(1) {
            let prev = *root_label.last().unwrap_or(&1);
            root_label.push(join_labels(prev, label[r.index()]));
        }
        let label_of = |item: Item| match item {
            Item::Node(id) => label[id.index()],
            Item::Roots(j) => root_label[j],
        };

        let mut tape = Tape {
            instrs: Vec::new(),
            params: Vec::new(),
            transforms: Vec::new(),
            materials: scene.materials().to_vec(),
            max_depth: 0,
            bounds: scene.bounds(),
            objects: Vec::with_capacity(roots.len()),
            features: FeatureSet::default(),
        };
        for r in &roots {
            tape.objects.push(Object { start: 0, end: 0, bounds: node_bounds[r.index()] });
        }
        if roots.is_empty() {
            return Ok(tape);
        }
        let mut transform_ids: HashMap<[u64; 13], u32> = HashMap::new();
        let mut param_ids: HashMap<NodeId, u32> = HashMap::new();
        let mut materials = BTreeSet::new();

        enum Work {
            /// Visit a node; the index is set for a root's top node.
            Visit(Item, Similarity, Option<usize>),
            /// Emit a blend; with `true`, it closes the last prune still open.
            Emit(Instr, bool),
            /// Open a prune in front of the next operand.
            Prune(Prune),
            /// Root `j`'s instructions end here.
            EndObject(usize),
        }
        let mut work = vec![Work::Visit(Item::Roots(roots.len() - 1), Similarity::IDENTITY, None)];
        let mut depth = 0u32;
        let mut open_prunes = Vec::new();
        while let Some(w) = work.pop() {
            let (item, parent) = match w {
                Work::Emit(instr, closes) => {
                    // A blend pops two operands and pushes one.
                    depth -= 1;
                    tape.instrs.push(instr);
                    if closes {
                        let at: usize = open_prunes.pop().expect("a prune was opened for this blend");
                        tape.instrs[at].skip = (tape.instrs.len() - at - 1) as u32;
                    }
                    continue;
                }
                Work::Prune(prune) => {
                    open_prunes.push(tape.instrs.len());
                    tape.features.prunes = true;
                    let param = tape.params.len() as u32;
                    tape.params.extend(prune.params());
                    tape.instrs.push(Instr {
                        op: Opcode::Prune,
                        param,
                        transform: NO_TRANSFORM,
                        material: 0,
                        kernel: SmoothKernel::default(),
                        swapped: false,
                        skip: 0,
                        node: None,
                    });
                    continue;
                }
                Work::EndObject(j) => {
                    tape.objects[j].end = tape.instrs.len() as u32;
                    continue;
                }
                Work::Visit(item, parent, root) => {
                    if let Some(j) = root {
                        tape.objects[j].start = tape.instrs.len() as u32;
                        work.push(Work::EndObject(j));
                    }
                    (item, parent)
                }
            };
            if tape.instrs.len() + work.len() >= Self::MAX_INSTRUCTIONS {
                return Err(Error::TapeTooLarge {
                    what: "instructions",
                    needed: (tape.instrs.len() + work.len()) as u64,
                    limit: Self::MAX_INSTRUCTIONS as u64,
                });
            }
            let (blend, a, b, world, node) = match item {
                Item::Roots(0) => {
                    work.push(Work::Visit(Item::Node(roots[0]), parent, Some(0)));
                    continue;
                }
                Item::Roots(j) => (Blend::hard(BlendOp::Union), Item::Roots(j - 1), Item::Node(roots[j]), parent, None),
                Item::Node(id) => {
                    let n = &nodes[id.index()];
                    let world = parent.then_local(&n.transform);
                    match n.kind {
                        NodeKind::Primitive { shape, material } => {
                            let param = *param_ids.entry(id).or_insert_with(|| {
                                let at = tape.params.len() as u32;
                                tape.params.extend(shape.params());
                                at
                            });
                            let transform = if world.is_identity() {
                                NO_TRANSFORM
                            } else {
                                tape.features.transforms = true;
                                let inv = world.inverse();
                                let key = transform_key(&inv);
                                *transform_ids.entry(key).or_insert_with(|| {
                                    tape.transforms.push(inv);
                                    tape.transforms.len() as u32 - 1
                                })
                            };
                            tape.features.primitives.insert(shape.kind());
                            materials.insert(material.index());
                            depth += 1;
                            tape.max_depth = tape.max_depth.max(depth);
                            tape.instrs.push(Instr {
                                op: Opcode::Primitive(shape.kind()),
                                param,
                                transform,
                                material: material.index() as u32,
                                kernel: SmoothKernel::default(),
                                swapped: false,
                                skip: 0,
                                node: Some(id),
                            });
                            continue;
                        }
                        NodeKind::Blend { a, b, .. } if empty(a) || empty(b) => {
                            work.push(Work::Visit(Item::Node(if empty(a) { b } else { a }), world, None));
                            continue;
                        }
                        NodeKind::Blend { blend, a, b } => (blend, Item::Node(a), Item::Node(b), world, Some(id)),
                    }
                }
            };
            tape.features.blends.insert(blend.op);
            if blend.op.is_smooth() {
                tape.features.kernels.insert(blend.kernel);
            }
            let param = tape.params.len() as u32;
            let k_world = blend.k as f64 * world.scale;
            tape.params.extend([k_world, 0.0, 0.0, 0.0]);
            let swapped = label_of(b) > label_of(a);
            // In the chain over the roots, `b` of link `j` is root `j` itself.
            let b_root = match item {
                Item::Roots(j) => Some(j),
                Item::Node(_) => None,
            };
            let (first, second) = if swapped { ((b, b_root), (a, None)) } else { ((a, None), (b, b_root)) };
            // Inside a root, a large second operand gets a bounding proxy; the chain over the
            // roots has object culling instead.
            let prune = match second.0 {
                Item::Node(id) if size[id.index()] >= MIN_PRUNED_LEN => {
                    Prune::for_blend(&blend, k_world, !swapped, world.place(&node_bounds[id.index()]))
                }
                _ => None,
            };
            work.push(Work::Emit(
                Instr {
                    op: Opcode::Blend(blend.op),
                    param,
                    transform: NO_TRANSFORM,
                    material: 0,
                    kernel: blend.kernel,
                    swapped,
                    skip: 0,
                    node,
                },
                prune.is_some(),
            ));
            work.push(Work::Visit(second.0, world, second.1));
            if let Some(prune) = prune {
                work.push(Work::Prune(prune));
            }
            work.push(Work::Visit(first.0, world, first.1));
        }
        tape.features.materials_differ = materials.len() > 1;
        Ok(tape)
    }

    /// Past this distance of the eye from the world origin, renderers draw the tape
    /// rebased to the eye ([`Tape::origin_for`]).
    pub const REBASE_DISTANCE: f64 = 1024.0;

    /// The origin a renderer rebases the tape to for an eye at `eye`: the eye itself once
    /// it is farther than [`Tape::REBASE_DISTANCE`] from the world origin (f32 spacing
    /// there is over 6e-5), else the world origin, so that scenes near it draw exactly
    /// as compiled.
    pub fn origin_for(eye: DVec3) -> DVec3 {
        if eye.length() > Self::REBASE_DISTANCE { eye } else { DVec3::ZERO }
    }

    /// The size of what a render sees, for tolerances that must scale with it: the radius
    /// of the scene's bounding sphere, at most `max_distance` (the distance limit of the
    /// rays, which bounds what an unbounded scene shows).
    pub fn length_scale(&self, max_distance: f32) -> f64 {
        let r = self.bounds.radius;
        let limit = max_distance as f64;
        if r > 0.0 { r.min(limit) } else { limit }
    }

    /// This tape in coordinates relative to `origin`: the result evaluated at `p` is this
    /// tape evaluated at `origin + p`. Renderers draw a tape rebased to the camera's eye
    /// far from the world origin ([`Tape::origin_for`], with
    /// [`Camera::relative_to`](crate::scene::Camera::relative_to)), so that the
    /// f32 points near the camera are small numbers and keep their precision however far
    /// the scene is from the world origin.
    ///
    /// The offsets are folded in f64 here: each transform's offset gains `matrix * origin`,
    /// untransformed primitives get a shared translation, prune spheres move, and every plane becomes a world
    /// plane with its offset folded (a plane is unbounded, so it can pass near the camera
    /// while its own frame's origin is far away). Bounds move by `-origin`. The
    /// instruction stream, its opcodes and the stack depth are unchanged.
    pub fn rebased(&self, origin: DVec3) -> Tape {
        let mut tape = self.clone();
        if origin == DVec3::ZERO {
            return tape;
        }
        for t in &mut tape.transforms {
            t.offset += t.matrix * origin;
        }
        let mut shift = None;
        for ins in &mut tape.instrs {
            match ins.op {
                Opcode::Primitive(PrimitiveKind::Plane) => {
                    let q = &self.params[ins.param as usize..];
                    let (n, c) = (DVec3::new(q[0], q[1], q[2]), q[3]);
                    // In world space the plane is `dot(s M^T n, p) + s (dot(n, offset) + c)`.
                    let (n, c) = match self.transforms.get(ins.transform as usize) {
                        Some(t) => ((t.matrix.transpose() * n) * t.scale, t.scale * (n.dot(t.offset) + c)),
                        None => (n, c),
                    };
                    ins.param = tape.params.len() as u32;
                    ins.transform = NO_TRANSFORM;
                    tape.params.extend([n.x, n.y, n.z, c + n.dot(origin)]);
                }
                Opcode::Prune => {
                    // The proxy's sphere is in world space: move its centre.
                    let at = ins.param as usize;
                    for (c, o) in tape.params[at..at + 3].iter_mut().zip(origin.to_array()) {
                        *c -= o;
                    }
                }
                Opcode::Primitive(_) if ins.transform == NO_TRANSFORM => {
                    ins.transform = *shift.get_or_insert_with(|| {
                        let matrix = DMat3::IDENTITY;
                        tape.transforms.push(InverseTransform { matrix, offset: origin, scale: 1.0 });
                        tape.transforms.len() as u32 - 1
                    });
                }
                _ => {}
            }
        }
        tape.features.transforms = tape.instrs.iter().any(|i| i.transform != NO_TRANSFORM);
        tape.bounds.center -= origin;
        for o in &mut tape.objects {
            o.bounds.center -= origin;
        }
        tape
    }

    /// The number of instructions.
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    /// The number of primitive and blend instructions: what an evaluation without
    /// pruning runs.
    pub fn node_len(&self) -> usize {
        self.instrs.iter().filter(|i| i.op != Opcode::Prune).count()
    }

    /// Whether the tape is empty (never, for a compiled scene).
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }
}

fn join_labels(a: u32, b: u32) -> u32 {
    if a == b { a + 1 } else { a.max(b) }
}

fn transform_key(t: &InverseTransform) -> [u64; 13] {
    let m = t.matrix.to_cols_array();
    let mut k = [0u64; 13];
    for (slot, v) in k.iter_mut().zip(m.iter().chain(t.offset.to_array().iter()).chain([t.scale].iter())) {
        *slot = v.to_bits();
    }
    k
}
