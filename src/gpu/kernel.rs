//! Which kernel a scene gets: the kind the user chose, and the key that a pipeline is
//! specialised on.

use super::generate::{GENERATED_MAX_INSTRUCTIONS, structure_hash};
use crate::Result;
use crate::compile::{BLEND_BASE, DomainOp, FeatureSet, MODIFIER_BASE, Opcode, Tape, indexes_cell_code, op_of};
use crate::scene::{BlendOp, ModifierKind, PrimitiveKind};

/// Which kernel to build for a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum KernelKind {
    /// Only the primitives and blends the scene uses. The default.
    #[default]
    Specialised,
    /// Every primitive and blend, whatever the scene: for comparison. On OpenGL, where
    /// Mesa's driver shades some of its pixels wrong, the specialised kernel runs instead,
    /// and the frame's `RenderStats::kernel` names it.
    Generic,
    /// Straight-line code generated from the tape, one function per object, with no
    /// interpreter loop and no stack (`docs/architecture.md`); parameters are still read
    /// from the buffer. Tapes longer than [`GENERATED_MAX_INSTRUCTIONS`] fall back to
    /// [`KernelKind::Specialised`].
    Generated,
}

impl KernelKind {
    /// The name used on the command line and in statistics.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Specialised => "specialised",
            KernelKind::Generic => "generic",
            KernelKind::Generated => "generated",
        }
    }
}

/// Which entry point runs the tracer: the same pixel function either way
/// (`shaders/pixel.wgsl`), so the two differ only in how the GPU schedules it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Pass {
    /// One compute dispatch, one invocation per pixel, writing storage textures in any
    /// order (`shaders/compute.wgsl`). The default.
    #[default]
    Compute,
    /// One full-screen triangle in a render pass, one fragment per pixel, writing colour,
    /// depth and counters as three colour attachments (`shaders/fragment.wgsl`): for
    /// comparison (`cargo bench --bench occupancy`). The targets need
    /// `TextureUsages::RENDER_ATTACHMENT` and all three planes at full size, as those of
    /// [`RenderTargets::new`] have; [`RenderTargets::color_only`] is refused.
    ///
    /// [`RenderTargets::new`]: super::RenderTargets::new
    /// [`RenderTargets::color_only`]: super::RenderTargets::color_only
    Fragment,
}

impl Pass {
    /// The name used in statistics and benchmark tables.
    pub fn name(self) -> &'static str {
        match self {
            Pass::Compute => "compute",
            Pass::Fragment => "fragment",
        }
    }
}

/// What a pipeline is specialised on: a different key is a different pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelKey {
    /// Size of the private evaluation stacks: the tape's maximum depth.
    pub stack_size: u32,
    /// Instructions per interpreter iteration, 1, 4 or 16 (`shaders/variants/range_*.wgsl`):
    /// more than 1 only on llvmpipe, where a pixel's loops could pass its loop limit.
    pub unroll: u32,
    /// Bit `k` set: primitive opcode `k` is compiled in.
    pub primitives: u32,
    /// Bit `k` set: blend opcode [`BLEND_BASE`]` + k` is
    /// compiled in.
    pub blends: u32,
    /// Bit `k` set: modifier opcode [`MODIFIER_BASE`]` + k` is compiled in.
    pub modifiers: u32,
    /// Bit `k` set: the `k`-th point move of the modifiers that move points (mirror,
    /// repeat, polar repeat: `DOMAIN_REFLECT` and on in the kernel) is compiled in.
    pub domains: u32,
    /// Whether prune instructions are compiled in.
    pub prunes: bool,
    /// Whether the material evaluation is compiled in; without it, every hit has the
    /// material of the tape's first primitive (a scene of one material).
    pub materials: bool,
    /// Whether hits are shaded; without it, a depth-only kernel with no normals,
    /// materials, shadows or shading.
    pub shading: bool,
    /// Whether the compute kernel stores normals and material ids in the surface plane
    /// (`RenderTargets::with_surface`); only with shading.
    pub surface: bool,
    /// Whether the walk of the objects' hierarchy is compiled in
    /// ([`FeatureSet::hierarchy`]).
    pub hierarchy: bool,
    /// Whether the tape's leaf codes are instruction indices rather than copies (a store
    /// of more than 2^22 of them, `compile::pack`): each instruction of a leaf's code is
    /// then read through its index.
    pub indexed_code: bool,
    /// The entry point.
    pub pass: Pass,
    /// For a generated kernel, a hash of the tape's structure (its instruction words and
    /// object ranges, but no parameter value); 0 for the interpreters.
    pub structure: u64,
}

impl KernelKey {
    /// The key of `kind` for a tape. A generated kernel for a tape past
    /// [`GENERATED_MAX_INSTRUCTIONS`], or with cells (its code is per object, not per
    /// cell), is the specialised one.
    pub fn for_tape(tape: &Tape, kind: KernelKind, unroll: u32) -> Result<KernelKey> {
        let key = match kind {
            KernelKind::Specialised => KernelKey::specialised(&tape.features, tape.max_depth, unroll),
            KernelKind::Generic => KernelKey::generic(tape.max_depth, unroll),
            KernelKind::Generated if tape.len() > GENERATED_MAX_INSTRUCTIONS || !tape.cells.is_empty() => {
                KernelKey::specialised(&tape.features, tape.max_depth, unroll)
            }
            KernelKind::Generated => KernelKey {
                structure: structure_hash(tape)?,
                ..KernelKey::specialised(&tape.features, tape.max_depth, unroll)
            },
        };
        // How the leaves' codes are packed is the tape's, whatever the kind.
        Ok(KernelKey { indexed_code: indexes_cell_code(tape), ..key })
    }

    /// Whether this key builds a generated kernel.
    pub fn is_generated(&self) -> bool {
        self.structure != 0
    }

    /// Everything compiled in.
    pub fn generic(stack_size: u32, unroll: u32) -> KernelKey {
        let primitives = mask(PrimitiveKind::ALL.iter().map(|&k| Opcode::Primitive(k)));
        let blends = mask(BlendOp::ALL.iter().map(|&b| Opcode::Blend(b)));
        let modifiers = mask(ModifierKind::ALL.iter().filter(|m| m.is_instruction()).map(|&m| Opcode::Modifier(m)));
        KernelKey {
            stack_size,
            unroll,
            primitives,
            blends,
            modifiers,
            domains: domain_mask(ModifierKind::ALL),
            prunes: true,
            materials: true,
            shading: true,
            surface: false,
            hierarchy: true,
            indexed_code: false,
            pass: Pass::Compute,
            structure: 0,
        }
    }

    /// Only what `features` lists.
    pub fn specialised(features: &FeatureSet, stack_size: u32, unroll: u32) -> KernelKey {
        let primitives = mask(features.primitives.iter().map(|&k| Opcode::Primitive(k)));
        let blends = mask(features.blends.iter().map(|&b| Opcode::Blend(b)));
        let modifiers = mask(features.modifiers.iter().filter(|m| m.is_instruction()).map(|&m| Opcode::Modifier(m)));
        let kinds: Vec<ModifierKind> = features.modifiers.iter().copied().collect();
        KernelKey {
            stack_size,
            unroll,
            primitives,
            blends,
            modifiers,
            domains: domain_mask(&kinds),
            prunes: features.prunes,
            materials: features.materials_differ,
            shading: true,
            surface: false,
            hierarchy: features.hierarchy,
            indexed_code: false,
            pass: Pass::Compute,
            structure: 0,
        }
    }

    /// Whether a warp (a modifier that reads the point in its frame) is compiled in.
    pub(crate) fn has_warps(&self) -> bool {
        self.opcodes().any(|op| matches!(op, Opcode::Modifier(m) if m.is_warp()))
    }

    /// The point moves compiled in.
    pub(crate) fn domain_ops(&self) -> impl Iterator<Item = DomainOp> + '_ {
        DomainOp::ALL.iter().copied().filter(|&op| self.domains & 1 << op.code() != 0)
    }

    /// The primitive, blend and modifier opcodes compiled in.
    pub(crate) fn opcodes(&self) -> impl Iterator<Item = Opcode> + '_ {
        Opcode::all().filter(|&op| match op {
            Opcode::Primitive(_) => self.primitives & bit(op) != 0,
            Opcode::Blend(_) => self.blends & bit(op) != 0,
            Opcode::Modifier(_) => self.modifiers & bit(op) != 0,
            Opcode::Prune => false,
        })
    }
}

/// The bits of the point moves of `kinds` in [`KernelKey::domains`].
fn domain_mask(kinds: &[ModifierKind]) -> u32 {
    kinds.iter().filter_map(|&k| op_of(k)).fold(0, |m, op| m | 1 << op.code())
}

/// The bit of a primitive, blend or modifier opcode in [`KernelKey::primitives`],
/// [`KernelKey::blends`] or [`KernelKey::modifiers`].
fn bit(op: Opcode) -> u32 {
    match op {
        Opcode::Blend(_) => 1 << (op.code() - BLEND_BASE),
        Opcode::Modifier(_) => 1 << (op.code() - MODIFIER_BASE),
        _ => 1 << op.code(),
    }
}

fn mask(ops: impl Iterator<Item = Opcode>) -> u32 {
    ops.fold(0, |m, op| m | bit(op))
}
