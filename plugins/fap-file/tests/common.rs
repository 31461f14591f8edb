//! Corpus location and building the plugin library.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The corpus root (skip or fail by `facekit-test-support`'s rule).
pub use facekit_test_support::corpus::root as corpus;

/// A scratch directory for this test process.
pub fn scratch() -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fap-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Builds the plugin library (`libfap_file.so`, package `fap-file-plugin`)
/// with the cargo running these tests, into the same target directory,
/// once; returns the library's path.
pub fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let lib = facekit_test_support::build::plugin("fap-file-plugin", "fap-file");
        assert_eq!(
            lib.file_name().unwrap().to_string_lossy(),
            fap_plugin_host::library_file_name("fap-file"),
            "the host looks for another file name"
        );
        lib
    })
}
