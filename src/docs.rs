//! The crate's guides, the pages under `docs/` in the repository, readable here. They
//! explain and link; the measured tables, each with its command and adapter, are in the
//! repository's `docs/performance.md`, `docs/quality.md` and `docs/benchmarks.md`.

#[doc = include_str!("../docs/architecture.md")]
pub mod architecture {}

#[doc = include_str!("../docs/march.md")]
pub mod march {}

#[doc = include_str!("../docs/scene-format.md")]
pub mod scene_format {}

#[doc = include_str!("../docs/stability.md")]
pub mod stability {}

#[doc = include_str!("../docs/reliability.md")]
pub mod reliability {}
