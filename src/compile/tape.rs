//! The postorder tape: one linear instruction stream that every evaluator runs, with its
//! parameter, transform and material tables.

use std::collections::BTreeSet;

use glam::{DMat3, DVec3};

use super::Opcode;
use crate::scene::{BlendOp, Bounds, Material, NodeId, PrimitiveKind, SmoothKernel};

/// One tape instruction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Instr {
    /// Push the distance of a primitive.
    Primitive {
        /// The shape.
        kind: PrimitiveKind,
        /// Offset into [`Tape::params`] (a multiple of 4) of its packed parameters
        /// ([`primitive_params`](super::primitive_params)).
        param: u32,
        /// Its world-to-local transform, an index into [`Tape::transforms`]; `None` where
        /// its world transform is the identity.
        transform: Option<u32>,
        /// Its material, an index into [`Tape::materials`].
        material: u32,
        /// The scene node it came from.
        node: NodeId,
    },
    /// Pop two distances and push their blend.
    Blend {
        /// The operation.
        op: BlendOp,
        /// For a smooth operation, its kernel.
        kernel: SmoothKernel,
        /// Offset into [`Tape::params`] of the blend's world-space `k`.
        param: u32,
        /// Whether operand `b` was evaluated first, so that `a` is on top of the stack.
        /// Keeps non-commutative operations correct under reordering.
        swapped: bool,
        /// The scene node it came from; `None` for the implicit union of the roots.
        node: Option<NodeId>,
    },
    /// A bounding proxy in front of a blend's second operand ([`Prune`](super::Prune)).
    Prune {
        /// Offset into [`Tape::params`] of its [`Prune::params`](super::Prune::params).
        param: u32,
        /// How many instructions it jumps over when it fires: the operand and the blend.
        skip: u32,
    },
}

impl Instr {
    /// What the instruction does.
    pub fn opcode(&self) -> Opcode {
        match *self {
            Instr::Primitive { kind, .. } => Opcode::Primitive(kind),
            Instr::Blend { op, .. } => Opcode::Blend(op),
            Instr::Prune { .. } => Opcode::Prune,
        }
    }

    /// Offset into [`Tape::params`] of the instruction's parameters.
    pub fn param(&self) -> u32 {
        match *self {
            Instr::Primitive { param, .. } | Instr::Blend { param, .. } | Instr::Prune { param, .. } => param,
        }
    }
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
    /// Whether the tape holds [`Instr::Prune`] instructions.
    pub prunes: bool,
}

/// A compiled scene: the postorder instruction stream with its parameter, transform and
/// material tables. Every evaluator (CPU f32, CPU f64, WGSL) runs exactly this.
/// [`Tape::compile`] makes one.
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    /// Instructions in evaluation order.
    pub instrs: Vec<Instr>,
    /// Packed parameters; each entry's block starts at a multiple of 4.
    pub params: Vec<f64>,
    /// World-to-local transforms of the primitives, deduplicated.
    pub transforms: Vec<InverseTransform>,
    /// Materials, indexed by a primitive's `material`.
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

impl Tape {
    /// The most instructions a tape may hold (a scene that shares nodes can expand).
    pub const MAX_INSTRUCTIONS: usize = 1 << 22;

    /// The size of what a render sees, for tolerances that must scale with it: the radius
    /// of the scene's bounding sphere, at most `max_distance` (the distance limit of the
    /// rays, which bounds what an unbounded scene shows).
    pub fn length_scale(&self, max_distance: f32) -> f64 {
        let r = self.bounds.radius;
        let limit = max_distance as f64;
        if r > 0.0 { r.min(limit) } else { limit }
    }

    /// The number of instructions.
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    /// The number of primitive and blend instructions: what an evaluation without
    /// pruning runs.
    pub fn node_len(&self) -> usize {
        self.instrs.iter().filter(|i| !matches!(i, Instr::Prune { .. })).count()
    }

    /// Whether the tape is empty (never, for a compiled scene).
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }
}
