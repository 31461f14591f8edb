//! Fixtures, the corpus, draining a source.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fap_plugin::{FapFrame, FapSource, Pull, SourceError};

/// The corpus root (skip or fail by `facekit-test-support`'s rule).
pub use facekit_test_support::corpus::root as corpus;

/// A fixture of this crate.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// The Live Link Face take of the corpus.
pub const TAKE: &str = "tracking/livelinkface/alex_rom_3_rows1631-1780.csv";

/// A scratch directory for this test process.
pub fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fap-tracking-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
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

/// The plugin's configuration JSON.
pub fn config(format: &str, path: &Path, more: serde_json::Value) -> String {
    let mut c = serde_json::json!({ "format": format, "path": path });
    for (k, v) in more.as_object().unwrap() {
        c[k] = v.clone();
    }
    c.to_string()
}

/// Builds the `fap-tracking` cdylib with the cargo running these tests,
/// into the same target directory, once; returns the library's path.
pub fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let lib = facekit_test_support::build::plugin("fap-tracking-plugin", "fap-tracking");
        assert_eq!(
            lib.file_name().unwrap().to_string_lossy(),
            fap_plugin_host::library_file_name("fap-tracking"),
            "the host looks for another file name"
        );
        lib
    })
}
