//! The postorder tape: one linear instruction stream that every evaluator runs, with its
//! parameter, transform and material tables.

use std::collections::BTreeSet;

use glam::{DMat3, DVec3};

use super::Opcode;
use super::bvh::Bvh;
use super::domain::DomainStage;
use crate::real::{Real, V3, v3};
use crate::scene::{BlendOp, Bounds, Material, ModifierKind, NodeId, PrimitiveKind, SmoothKernel};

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
        /// Whether it is the last union of the candidate copies of a modifier with no
        /// other modifier that moves points above it (`compile::domain`): its value, the
        /// minimum over every copy, is as exact as the child's, where each candidate's
        /// alone is not even continuous (the copy it stands for changes from cell to cell
        /// of the copies), nor is a nested modifier's minimum (it lies inside one
        /// candidate of the outer one).
        closes_copies: bool,
        /// The scene node it came from; `None` for the implicit union of the roots.
        node: Option<NodeId>,
    },
    /// Pop a distance and push it modified.
    Modifier {
        /// The modification.
        kind: ModifierKind,
        /// Offset into [`Tape::params`] of its parameters: a rounding's or an onion's
        /// world-space radius or thickness, a warp's in its frame
        /// (`field::modifiers::warp`).
        param: u32,
        /// A warp's world-to-frame transform, an index into [`Tape::transforms`] as a
        /// primitive's is; `None` where it is the identity, and for the others, which
        /// read no point.
        transform: Option<u32>,
        /// The scene node it came from.
        node: NodeId,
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
            Instr::Modifier { kind, .. } => Opcode::Modifier(kind),
            Instr::Prune { .. } => Opcode::Prune,
        }
    }

    /// Offset into [`Tape::params`] of the instruction's parameters.
    pub fn param(&self) -> u32 {
        match *self {
            Instr::Primitive { param, .. }
            | Instr::Blend { param, .. }
            | Instr::Modifier { param, .. }
            | Instr::Prune { param, .. } => param,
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
    /// Whether `matrix` is the identity and `scale` 1, so that `p + offset` is the local
    /// point and its distance the world one: the CPU path then skips the product. Derived
    /// from the other fields by [`InverseTransform::new`], the one way to make one.
    pub(crate) translation_only: bool,
    /// The first of the [`DomainStage`]s that move a world point before `matrix` and
    /// `offset` apply, where the primitive lies under modifiers that move points; `None`
    /// where the product applies to the world point itself.
    pub(crate) domain: Option<u32>,
}

impl InverseTransform {
    /// The transform `p_local = matrix * p + offset` of world scale `scale`.
    pub fn new(matrix: DMat3, offset: DVec3, scale: f64) -> Self {
        InverseTransform {
            matrix,
            offset,
            scale,
            translation_only: matrix == DMat3::IDENTITY && scale == 1.0,
            domain: None,
        }
    }

    /// The affine part alone, `matrix * p + offset`, in precision `T`.
    #[inline(always)]
    pub(crate) fn apply<T: Real>(&self, p: V3<T>) -> V3<T> {
        let o = v3(T::of(self.offset.x), T::of(self.offset.y), T::of(self.offset.z));
        if self.translation_only {
            return p + o;
        }
        let m = self.matrix;
        let row = |r: usize| v3(T::of(m.col(0)[r]), T::of(m.col(1)[r]), T::of(m.col(2)[r]));
        v3(row(0).dot(p), row(1).dot(p), row(2).dot(p)) + o
    }

    /// The world plane `dot(n', p) + c'` of the local plane `dot(n, q) + c` in this frame:
    /// `n' = scale M^T n` and `c' = scale (dot(n, offset) + c)`, in f64, so that a plane
    /// whose frame is far away keeps its place (`T - T` cancels here, not in `f32`).
    pub(crate) fn world_plane(&self, n: DVec3, c: f64) -> (DVec3, f64) {
        ((self.matrix.transpose() * n) * self.scale, self.scale * (n.dot(self.offset) + c))
    }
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
    /// The root of its cell tree in [`Tape::cells`], where it has one: the object's
    /// instructions pruned per region of its bounding cube (`compile::cells`).
    pub cells: Option<u32>,
    /// Its fold in [`Tape::folds`], where its root is a repeat or a mirror whose copies
    /// share their cells (`compile::folds`): it then has those cells instead.
    pub(crate) fold: Option<u32>,
}

impl Object {
    /// Whether it has cells: a cell tree of its own, or its copies' shared ones.
    pub(crate) fn has_cells(&self) -> bool {
        self.cells.is_some() || self.fold.is_some()
    }
}

/// A node of an object's cell tree, an octree over the cube around its bounding sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// A cell evaluated by the instructions at `cell_code[start..end]`, or by its
    /// object's own where `start == end`.
    Leaf {
        /// First entry of [`Tape::cell_code`].
        start: u32,
        /// One past the last.
        end: u32,
        /// The object's value at the cell's centre, less the pruning margin, where its
        /// field is 1-Lipschitz (every primitive exact); else `-inf`. The object's value
        /// at `p` is at least `bound - |p - centre|`, which a primary ray may step on
        /// where that is above its hit tolerance.
        bound: f64,
    },
    /// A cell split into eight, `first..first + 8` in [`Tape::cells`]; child `k` is the
    /// octant on the positive side of x where bit 0 of `k` is set, of y for bit 1, of z
    /// for bit 2.
    Split {
        /// The first child.
        first: u32,
    },
}

/// Which primitives, blends and kernels a tape uses, and what else it needs: what a
/// specialised kernel holds.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub struct FeatureSet {
    /// Primitive kinds present.
    pub primitives: BTreeSet<PrimitiveKind>,
    /// Blend operations present, including the implicit union of several roots.
    pub blends: BTreeSet<BlendOp>,
    /// Smooth kernels used by smooth blends.
    pub kernels: BTreeSet<SmoothKernel>,
    /// Modifiers present.
    pub modifiers: BTreeSet<ModifierKind>,
    /// Whether any primitive has a non-identity world transform.
    pub transforms: bool,
    /// Whether more than one material is referenced.
    pub materials_differ: bool,
    /// Whether the tape holds prune instructions (`docs::architecture`, culling).
    pub prunes: bool,
    /// Whether evaluations over every object walk the objects' hierarchy: more than 64
    /// objects, some of them bounded (`docs::architecture`, the objects' hierarchy).
    pub hierarchy: bool,
}

/// A compiled scene: the postorder instruction stream with its parameter, transform and
/// material tables. Every evaluator (CPU f32, CPU f64, WGSL) runs exactly this.
/// [`Tape::compile`] makes one; its contents are the crate's own, read through the
/// accessors.
///
/// ```
/// use sdfmarch::compile::Tape;
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::scene::{Blend, Material, Primitive, PrimitiveKind, Scene};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let grey = scene.add_material(Material::new(Vec3::splat(0.5)))?;
/// // A chain of unions, however deep, needs a stack of two.
/// let mut chain = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, grey)?;
/// for _ in 0..100 {
///     let cube = scene.add_primitive(Primitive::Box { half_extents: Vec3::ONE }, grey)?;
///     chain = scene.add_blend(Blend::union(), chain, cube)?;
/// }
/// scene.add_root(chain)?;
/// let tape = Tape::compile(&scene)?;
/// assert_eq!((tape.node_len(), tape.max_depth()), (201, 2));
/// assert!(tape.features().primitives.contains(&PrimitiveKind::Box));
/// # Ok(())
/// # }
/// ```
///
/// Nothing outside the crate can change a tape, so every tape the renderers take is one
/// that [`Tape::compile`] made of a validated scene:
///
/// ```compile_fail,E0616
/// # fn edit(tape: &mut sdfmarch::compile::Tape) {
/// tape.instrs.clear();
/// # }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    /// Instructions in evaluation order.
    pub(crate) instrs: Vec<Instr>,
    /// Packed parameters; each entry's block starts at a multiple of 4.
    pub(crate) params: Vec<f64>,
    /// World-to-local transforms of the primitives, deduplicated.
    pub(crate) transforms: Vec<InverseTransform>,
    /// The steps of the modifiers that move points, chains that transforms start
    /// ([`InverseTransform::domain`]).
    pub(crate) domains: Vec<DomainStage>,
    /// Materials, indexed by a primitive's `material`.
    pub(crate) materials: Vec<Material>,
    /// The deepest the evaluation stack gets.
    pub(crate) max_depth: u32,
    /// World-space bounding sphere of everything drawn.
    pub(crate) bounds: Bounds,
    /// The roots, in order, as ranges of `instrs`.
    pub(crate) objects: Vec<Object>,
    /// What the tape uses.
    pub(crate) features: FeatureSet,
    /// The objects' cell trees, each node's children after it.
    pub(crate) cells: Vec<Cell>,
    /// The folds of the objects whose copies share their cells.
    pub(crate) folds: Vec<super::folds::Fold>,
    /// The cells' pruned instructions, as indices into `instrs`: each leaf's a postorder
    /// subsequence of its object's, without prunes.
    pub(crate) cell_code: Vec<u32>,
    /// Each instruction's node's world bounding sphere, which the cells' pruning walks
    /// down with (`compile::cells`); a prune's is unbounded.
    pub(crate) instr_bounds: Vec<Bounds>,
    /// The cells that would have split but for the budgets.
    pub(crate) capped_cells: u64,
    /// The objects' bounding spheres in a hierarchy.
    pub(crate) bvh: Bvh,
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

    /// Whether the tape is empty: a scene whose every root is empty, which every ray misses.
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }

    /// The deepest the evaluation stack gets: the size of the kernel's stack.
    pub fn max_depth(&self) -> u32 {
        self.max_depth
    }

    /// The world-space bounding sphere of everything drawn.
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// What the tape uses: the primitives, blends and kernels a specialised kernel holds.
    pub fn features(&self) -> &FeatureSet {
        &self.features
    }

    /// The cells that would have split but for the compile's budgets on cells, stored
    /// code and pruning work (`docs/architecture.md`, Regions): 0 where every object's
    /// cells went as deep as they gain from. Where it is not, those cells' code is longer
    /// than it could be, and steps there cost more, though the picture is the same.
    pub fn capped_cells(&self) -> u64 {
        self.capped_cells
    }

    /// The materials, indexed by a primitive's material id.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    internal_fn! {
        /// The instructions, in evaluation order.
        fn instrs(&self) -> &[Instr] {
            &self.instrs
        }
    }

    internal_fn! {
        /// The packed parameters.
        fn params(&self) -> &[f64] {
            &self.params
        }
    }

    internal_fn! {
        /// The deduplicated world-to-local transforms.
        fn transforms(&self) -> &[InverseTransform] {
            &self.transforms
        }
    }

    internal_fn! {
        /// The roots, in order, as ranges of the instructions.
        fn objects(&self) -> &[Object] {
            &self.objects
        }
    }

    internal_fn! {
        /// The objects' cell trees.
        fn cells(&self) -> &[Cell] {
            &self.cells
        }
    }

    internal_fn! {
        /// The cells' pruned instructions, as indices into [`Tape::instrs`].
        fn cell_code(&self) -> &[u32] {
            &self.cell_code
        }
    }
}
