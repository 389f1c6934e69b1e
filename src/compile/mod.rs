//! Compiles a [`Scene`](crate::scene::Scene) into a postorder [`Tape`], encodes its
//! instructions and parameters, and packs the tape into the byte layout of the GPU storage
//! buffer.

mod beams;
mod bvh;
mod cell_tree;
mod cells;
mod emit;
mod opcode;
mod pack;
mod params;
mod prune;
mod rebase;
mod tape;
mod tiles;
mod tolerance;

#[doc(hidden)]
pub use beams::{BLOCK_SIZE, Spans};
pub(crate) use bvh::{Bvh, MAX_BVH_DEPTH};
#[doc(hidden)]
pub use cells::{CELL_DEPTH, EXACT_LEAF_CODE};
#[doc(hidden)]
pub use opcode::{BLEND_BASE, Opcode, PRUNE_CODE, kernel_code};
pub(crate) use opcode::{CELL_SPLIT, NO_CELLS, NO_TRANSFORM, code_word, wgsl_constants};
#[cfg(test)]
pub(crate) use pack::GpuHeader;
pub(crate) use pack::{GpuInstr, HEADER_WORDS, NO_BVH, PackedTape};
#[doc(hidden)]
pub use params::primitive_params;
#[doc(hidden)]
pub use prune::{MIN_PRUNED_LEN, Prune};
#[doc(hidden)]
pub use tape::{Cell, Instr, InverseTransform, Object};
pub use tape::{FeatureSet, Tape};
#[cfg(test)]
pub(crate) use tiles::GpuTileHeader;
#[doc(hidden)]
pub use tiles::{TILE_SIZE, TileLists};
