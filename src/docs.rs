//! The crate's guides, the pages under `docs/` in the repository, readable here.

#[doc = include_str!("../docs/architecture.md")]
pub mod architecture {}

#[doc = include_str!("../docs/scene-format.md")]
pub mod scene_format {}

#[doc = include_str!("../docs/performance.md")]
pub mod performance {}

#[doc = include_str!("../docs/quality.md")]
pub mod quality {}

#[doc = include_str!("../docs/stability.md")]
pub mod stability {}

#[doc = include_str!("../docs/reliability.md")]
pub mod reliability {}

#[doc = include_str!("../docs/benchmarks.md")]
pub mod benchmarks {}
