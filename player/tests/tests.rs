//! The player's integration tests: one binary, a module per area (the
//! modules live in `tests/tests/` so cargo does not build each as its own
//! test binary).

#[path = "tests/blending.rs"]
mod blending;
#[path = "tests/common.rs"]
mod common;
#[path = "tests/corpus.rs"]
mod corpus;
#[path = "tests/determinism.rs"]
mod determinism;
#[path = "tests/geometry.rs"]
mod geometry;
#[path = "tests/timeline.rs"]
mod timeline;
