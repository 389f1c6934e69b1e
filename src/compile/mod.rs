//! Compiles a [`Scene`](crate::scene::Scene) into a postorder [`Tape`], and packs the tape
//! into the byte layout of the GPU storage buffer.

mod pack;
mod tape;

pub use pack::{GpuHeader, GpuInstr, GpuMaterial, GpuObject, GpuTransform, HEADER_WORDS, PackedTape, SWAPPED_BIT};
pub use tape::{FeatureSet, Instr, InverseTransform, NO_TRANSFORM, Object, Opcode, Tape};
