//! The crate's integration tests, one module per concern, in one binary: each module
//! compiles the shared helpers (`common`) and the crate's generic code once for all, and
//! the tests of every module share the process's threads. `tests/memory.rs` has a process
//! of its own (it measures the resident set), and `tests/viewer/` is the viewer example's
//! crate (its modules name each other from the crate root).

mod blends;
mod bounds;
mod common;
mod conformance;
mod copies;
mod culling;
mod functions;
mod gpu;
mod occupancy;
mod pick;
mod primitives;
mod random_scenes;
mod regions;
mod relaxation;
mod render_cli;
mod scene_file;
mod shader;
mod shading;
mod stability;
mod tape;
mod validation;
mod warps;
