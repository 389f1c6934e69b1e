//! The canonical distance functions of the primitives and the blend kernels, generic over
//! precision: what the CPU interpreter runs and what the compiler evaluates to prune each
//! object's tape per region of space. `shaders/primitives.wgsl` and `shaders/blends.wgsl`
//! are their WGSL twins.

mod blends;
mod primitives;

pub use blends::blend;
// For the tests, through `cpu`.
#[cfg(feature = "cpu")]
pub use blends::smooth_min;
pub use primitives::primitive;
