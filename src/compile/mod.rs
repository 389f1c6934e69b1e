//! Compiles a [`Scene`](crate::scene::Scene) into a postorder [`Tape`], and packs the tape
//! into the byte layout of the GPU storage buffer.

mod pack;
mod tape;
mod tiles;

pub use pack::{GpuHeader, GpuInstr, GpuMaterial, GpuObject, GpuTransform, HEADER_WORDS, PackedTape, SWAPPED_BIT};
pub use tape::{
    FeatureSet, Instr, InverseTransform, MIN_PRUNED_LEN, NO_TRANSFORM, Object, Opcode, PRUNE_CODE, Prune, Tape,
};
pub use tiles::{TILE_SIZE, TileLists};
