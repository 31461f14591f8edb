//! Finding the shared corpus (`$FACEKIT_CORPUS`).

use std::path::PathBuf;

/// The corpus folder, or `None` (after saying so) when it is missing outside
/// CI. In CI (env `CI` set) a missing corpus fails the test.
pub fn dir(test: &str) -> Option<PathBuf> {
    let found = std::env::var_os("FACEKIT_CORPUS")
        .map(PathBuf::from)
        .filter(|p| p.is_dir());
    match found {
        Some(p) => Some(p),
        None if std::env::var_os("CI").is_some() => {
            panic!("{test}: the corpus is missing: set FACEKIT_CORPUS to the shared corpus folder")
        }
        None => {
            eprintln!(
                "{test}: SKIPPED, FACEKIT_CORPUS is not set to a folder (use /work/shared/corpus)"
            );
            None
        }
    }
}

/// Reads `rel` under the corpus folder; a file missing there is a failure.
pub fn read(dir: &std::path::Path, rel: &str) -> Vec<u8> {
    let p = dir.join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read corpus file {}: {e}", p.display()))
}

/// The test fixture `tests/data/import/<name>`, written for these tests.
pub fn fixture(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/import")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read fixture {}: {e}", p.display()))
}
