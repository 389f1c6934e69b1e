//! The canonical distance functions of the primitives, the blend kernels and the
//! modifiers, and the point moves of the modifiers that move points, generic over
//! precision: what the CPU interpreter runs and what the compiler evaluates to prune each
//! object's tape per region of space. `shaders/primitives.wgsl`, `shaders/blends.wgsl`,
//! `shaders/modifiers.wgsl` and `shaders/domains.wgsl` are their WGSL twins.

mod blends;
mod domains;
mod modifiers;
mod primitives;

pub use blends::blend;
pub(crate) use domains::repeat_axis;
pub use domains::{DomainOp, unfold};
pub use modifiers::modifier;
// For the tests, through `cpu`.
#[cfg(feature = "cpu")]
pub use blends::smooth_min;
pub use primitives::primitive;
