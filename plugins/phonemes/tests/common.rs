//! Corpus location, scratch folders and building the plugin library.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fap_plugin::{FapFrame, FapSource, Pull, SourceError};

/// The corpus root (skip or fail by `facekit-test-support`'s rule).
pub use facekit_test_support::corpus::root as corpus;

/// A scratch directory for this test process.
pub fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fap-phonemes-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The plugin's configuration for `path` with more keys.
pub fn config(path: &Path, more: &str) -> String {
    let mut c = serde_json::json!({ "path": path });
    if !more.is_empty() {
        let extra: serde_json::Value = serde_json::from_str(more).unwrap();
        for (k, v) in extra.as_object().unwrap() {
            c[k] = v.clone();
        }
    }
    c.to_string()
}

/// Every frame until `End` (a file source is never pending).
pub fn drain(source: &mut dyn FapSource) -> Result<Vec<FapFrame>, SourceError> {
    let mut out = Vec::new();
    loop {
        match source.pull()? {
            Pull::Frame(f) => out.push(f),
            Pull::End => return Ok(out),
            Pull::Pending => panic!("a file source is never pending"),
        }
    }
}

/// Builds the plugin library (`libfap_phonemes.so`, package
/// `fap-phonemes-plugin`) with the cargo running these tests, into the same
/// target directory, once; returns the library's path.
pub fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let lib = facekit_test_support::build::plugin("fap-phonemes-plugin", "fap-phonemes");
        assert_eq!(
            lib.file_name().unwrap().to_string_lossy(),
            fap_plugin_host::library_file_name("fap-phonemes"),
            "the host looks for another file name"
        );
        lib
    })
}
