//! The instruction encoding: the opcode table, the bit fields of an instruction's code
//! word, and the constants the WGSL kernel reads. This table is the one source of every
//! number the tape and the kernel share; the kernel's prelude is generated from
//! [`wgsl_constants`].

use crate::scene::{BlendOp, ModifierKind, PrimitiveKind, SmoothKernel};

/// What an instruction does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Opcode {
    /// Push the distance of a primitive.
    Primitive(PrimitiveKind),
    /// Pop two distances and push their blend.
    Blend(BlendOp),
    /// Pop a distance and push it modified.
    Modifier(ModifierKind),
    /// A bounding proxy before the second operand of a blend: if the operand's bounding
    /// sphere proves that it cannot change the blend of the value on top of the stack,
    /// jump over the operand and the blend (see [`Prune`](super::Prune)).
    Prune,
}

/// The code of the first blend opcode; primitives count up from 0.
pub const BLEND_BASE: u32 = 32;

/// The code of [`Opcode::Prune`].
pub const PRUNE_CODE: u32 = 40;

/// The code of the first modifier opcode.
pub const MODIFIER_BASE: u32 = 48;

/// The opcode's bits in an instruction's code word.
pub const OP_MASK: u32 = 0xff;

/// The bit of an instruction's code word that says a blend's operand `b` was evaluated
/// first.
pub const SWAPPED_BIT: u32 = 1 << 8;

/// Where a smooth blend's kernel sits in an instruction's code word (8 bits).
pub const KERNEL_SHIFT: u32 = 16;

/// An instruction's transform word when its primitive has none.
pub const NO_TRANSFORM: u32 = u32::MAX;

/// An object's cell-tree word when it has no cells.
pub const NO_CELLS: u32 = u32::MAX;

/// The second lane of a cell's word when the cell is split (a leaf holds its end there).
pub const CELL_SPLIT: u32 = u32::MAX;

impl Opcode {
    /// The numeric code: a primitive's position in [`PrimitiveKind::ALL`], [`BLEND_BASE`]
    /// plus a blend's position in [`BlendOp::ALL`], [`PRUNE_CODE`], or [`MODIFIER_BASE`]
    /// plus a modifier's position in [`ModifierKind::ALL`] (those that move points alone
    /// come last, and are no instruction).
    pub fn code(self) -> u32 {
        match self {
            Opcode::Primitive(k) => position(PrimitiveKind::ALL, k),
            Opcode::Blend(b) => BLEND_BASE + position(BlendOp::ALL, b),
            Opcode::Modifier(m) => MODIFIER_BASE + position(ModifierKind::ALL, m),
            Opcode::Prune => PRUNE_CODE,
        }
    }

    /// Every opcode, in code order.
    pub fn all() -> impl Iterator<Item = Opcode> {
        let prims = PrimitiveKind::ALL.iter().map(|&k| Opcode::Primitive(k));
        let blends = BlendOp::ALL.iter().map(|&b| Opcode::Blend(b));
        let modifiers = ModifierKind::ALL.iter().filter(|m| m.is_instruction()).map(|&m| Opcode::Modifier(m));
        prims.chain(blends).chain([Opcode::Prune]).chain(modifiers)
    }

    /// The snake-case name: the scene file's name of a primitive, blend or modifier, or
    /// `prune`.
    pub fn name(self) -> &'static str {
        match self {
            Opcode::Primitive(k) => k.name(),
            Opcode::Blend(b) => b.name(),
            Opcode::Modifier(m) => m.name(),
            Opcode::Prune => "prune",
        }
    }

    /// The name of the WGSL constant that holds this code, such as `OP_ROUND_BOX`.
    pub fn wgsl_name(self) -> String {
        format!("OP_{}", self.name().to_uppercase())
    }
}

/// The code of a smooth kernel: its position in [`SmoothKernel::ALL`].
pub fn kernel_code(kernel: SmoothKernel) -> u32 {
    position(SmoothKernel::ALL, kernel)
}

/// The code word of an instruction: the opcode, the swapped flag and the kernel.
pub fn code_word(op: Opcode, swapped: bool, kernel: SmoothKernel) -> u32 {
    op.code() | if swapped { SWAPPED_BIT } else { 0 } | kernel_code(kernel) << KERNEL_SHIFT
}

#[expect(clippy::expect_used, reason = "each table lists every value of its enum (tests/suite/shader.rs checks them)")]
fn position<T: PartialEq>(all: &[T], x: T) -> u32 {
    all.iter().position(|y| *y == x).expect("every value is in its table") as u32
}

/// Every constant of the encoding, by its WGSL name: the opcodes (`OP_SPHERE`, ...) and
/// the first modifier's (`OP_MODIFIERS`), the smooth kernels (`KERNEL_QUADRATIC`, ...)
/// and the code word's fields (`OP_MASK`,
/// `SWAPPED_BIT`, `KERNEL_SHIFT`, `NO_TRANSFORM`), and the cell trees' (`NO_CELLS`,
/// `CELL_SPLIT`, `CELL_DEPTH`, `EXACT_LEAF_CODE`), and the objects' hierarchy's (`NO_BVH`,
/// `MAX_BVH_DEPTH`); the buffer's strides and fields ([`LAYOUT`](super::pack::LAYOUT)) and
/// the prune's lanes ([`PruneLane`](super::prune::PruneLane)).
pub fn wgsl_constants() -> Vec<(String, u32)> {
    let mut out: Vec<(String, u32)> = Opcode::all().map(|op| (op.wgsl_name(), op.code())).collect();
    for &op in crate::field::DomainOp::ALL {
        out.push((format!("DOMAIN_{}", op.name().to_uppercase()), op.code()));
    }
    for &k in SmoothKernel::ALL {
        out.push((format!("KERNEL_{}", k.name().to_uppercase()), kernel_code(k)));
    }
    for (name, v) in [
        ("OP_MASK", OP_MASK),
        ("OP_MODIFIERS", MODIFIER_BASE),
        ("SWAPPED_BIT", SWAPPED_BIT),
        ("KERNEL_SHIFT", KERNEL_SHIFT),
        ("NO_TRANSFORM", NO_TRANSFORM),
        ("NO_DOMAIN", super::pack::NO_DOMAIN),
        ("NO_CELLS", NO_CELLS),
        ("CELL_SPLIT", CELL_SPLIT),
        ("CELL_DEPTH", super::CELL_DEPTH),
        ("EXACT_LEAF_CODE", super::EXACT_LEAF_CODE),
        ("NO_BVH", super::NO_BVH),
        ("NO_FOLD", super::pack::NO_FOLD),
        ("MAX_BVH_DEPTH", super::MAX_BVH_DEPTH as u32),
    ] {
        out.push((name.to_string(), v));
    }
    for (name, words) in super::pack::LAYOUT {
        out.push((name.to_string(), words as u32));
    }
    for (lane, name) in super::prune::PruneLane::ALL {
        out.push((name.to_string(), lane.at() as u32));
    }
    out
}
