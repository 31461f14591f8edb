//! What facekit's test suites share, so each helper exists once: finding the
//! shared corpus (and deciding whether its absence skips or fails a test),
//! walking it for files, running the Node glTF checks, building plugin
//! libraries with the cargo that runs the tests, the web player's package and
//! headless Chromium, a small deterministic generator, and mesh checks over
//! plain triangle lists.
//!
//! A dev-dependency only (`publish = false`); it depends on no facekit crate,
//! so any crate's tests can use it without a cycle.
//!
//! # The skip-or-fail rule
//! A test whose input lives outside the repository (the corpus, Node
//! packages) may skip only on a developer's machine that asked for nothing:
//! - the corpus: when `FACEKIT_CORPUS` or `CI` is set, a missing corpus
//!   folder or file fails the test with a message naming it; with neither
//!   set, the test prints a note (past the harness's capture) and returns;
//! - external tools (Node, npm packages): when `CI` is set, a missing tool
//!   fails the test; otherwise the test notes it skipped.
//!
//! ```
//! use facekit_test_support::corpus;
//! # fn demo() {
//! let Some(root) = corpus::root("my_corpus_test") else { return };
//! let bytes = corpus::read(&root, "faces/candide3/candide3-v3.1.6.wfm");
//! for fap in corpus::fap_files(&root) { /* ... */ }
//! # }
//! ```

pub mod build;
pub mod corpus;
pub mod mesh;
pub mod node;
mod rng;
pub mod web;

pub use rng::Lcg;

use std::path::{Path, PathBuf};

/// Writes `msg` to stderr past the test harness's output capture (which
/// takes only `print!`/`eprint!`), so a skip is seen even when it passes.
pub fn note(msg: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// Whether this run is CI (`CI` set to anything but an empty string).
pub fn in_ci() -> bool {
    std::env::var_os("CI").is_some_and(|v| !v.is_empty())
}

/// What a test does when something it needs is missing: with `required`
/// it panics with `why` (the test fails); otherwise it notes
/// `SKIPPED <test>: <why>` and the caller returns.
#[track_caller]
pub fn skip_or_fail(test: &str, why: &str, required: bool) {
    if required {
        panic!("{test}: {why}");
    }
    note(&format!("SKIPPED {test}: {why}"));
}

/// The workspace root (two folders above this crate).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
