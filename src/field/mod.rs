//! The canonical distance functions of the primitives, the blend kernels and the
//! modifiers, generic over precision: what the CPU interpreter runs and what the compiler
//! evaluates to prune each object's tape per region of space. `shaders/primitives.wgsl`,
//! `shaders/blends.wgsl` and `shaders/modifiers.wgsl` are their WGSL twins.

mod blends;
mod modifiers;
mod primitives;

pub use blends::blend;
pub use modifiers::modifier;
// For the tests, through `cpu`.
#[cfg(feature = "cpu")]
pub use blends::smooth_min;
pub use primitives::primitive;
