//! The shared corpus (`$FACEKIT_CORPUS`), through `facekit-test-support`
//! (which decides whether a missing corpus skips or fails), and this crate's
//! own fixtures.

use std::path::{Path, PathBuf};

pub use facekit_test_support::corpus::{named_files, read};

/// The corpus folder, or `None` (after a note) when neither
/// `FACEKIT_CORPUS` nor `CI` is set; with either set, a missing corpus fails
/// `test`.
pub fn dir(test: &str) -> Option<PathBuf> {
    facekit_test_support::corpus::root(test)
}

/// The test fixture `tests/data/import/<name>`, written for these tests.
pub fn fixture(name: &str) -> Vec<u8> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/import")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read fixture {}: {e}", p.display()))
}
