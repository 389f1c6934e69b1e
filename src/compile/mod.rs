//! Compiles a [`Scene`](crate::scene::Scene) into a postorder [`Tape`], encodes its
//! instructions and parameters, and packs the tape into the byte layout of the GPU storage
//! buffer.

mod beams;
mod bvh;
mod cell_lookup;
mod cell_tree;
mod cells;
mod domain;
mod emit;
mod folds;
mod opcode;
mod pack;
mod params;
mod prune;
mod rebase;
mod similarity;
mod tape;
mod tiles;
mod tolerance;
mod values;
mod walk;

internal_use!(beams::{BLOCK_SIZE, Spans});
pub(crate) use bvh::{Bvh, MAX_BVH_DEPTH};
internal_use!(cells::{CELL_DEPTH, EXACT_LEAF_CODE});
pub(crate) use domain::{DomainOp, op_of};
pub(crate) use folds::Fold;
#[cfg(feature = "cpu")]
pub(crate) use folds::{FoldAt, FoldAxis};
internal_use!(opcode::{BLEND_BASE, MODIFIER_BASE, Opcode, PRUNE_CODE, kernel_code});
pub(crate) use opcode::{CELL_SPLIT, NO_CELLS, NO_TRANSFORM, code_word, wgsl_constants};
#[cfg(test)]
pub(crate) use pack::GpuHeader;
pub(crate) use pack::{GpuInstr, HEADER_WORDS, NO_BVH, PackedTape, indexes_cell_code};
internal_use!(params::primitive_params);
internal_use!(prune::{MIN_PRUNED_LEN, Prune});
#[cfg(feature = "cpu")]
pub(crate) use prune::PruneLane;
internal_use!(tape::{Cell, Instr, InverseTransform, Object});
pub use tape::{FeatureSet, Tape};
#[cfg(test)]
pub(crate) use tiles::GpuTileHeader;
internal_use!(tiles::{TILE_SIZE, TileLists});

/// A deterministic stream of numbers in `[-1, 1)` from `seed` (xorshift64), for the
/// compile's unit tests to spread points over a cell or a cube.
#[cfg(test)]
pub(crate) fn unit_stream(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
