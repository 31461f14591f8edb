//! Corpus location and building the plugin library.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The shared corpus folder from `FACEKIT_CORPUS`; `None` (with a note) when
/// missing outside CI, a panic when missing in CI.
pub fn corpus(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("FACEKIT_CORPUS")
        .map(PathBuf::from)
        .map(|p| {
            if p.is_relative() {
                PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                    .join("../..")
                    .join(p)
            } else {
                p
            }
        });
    match dir {
        Some(d) if d.is_dir() => Some(d),
        other => {
            let msg = format!("{test}: the corpus is missing (FACEKIT_CORPUS={other:?})");
            if std::env::var_os("CI").is_some() {
                panic!("{msg}");
            }
            eprintln!("SKIPPED {msg}");
            None
        }
    }
}

/// A scratch directory for this test process.
pub fn scratch() -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fap-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Builds the `fap-file` cdylib with the cargo running these tests, into the
/// same target directory, once; returns the library's path.
pub fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let exe = std::env::current_exe().unwrap().canonicalize().unwrap();
        let deps = exe.parent().unwrap();
        assert_eq!(
            deps.file_name().unwrap(),
            "deps",
            "test binary not in target/<profile>/deps"
        );
        let profile_dir = deps.parent().unwrap();
        let mut cargo = Command::new(env!("CARGO"));
        cargo
            .args(["build", "--quiet", "-p", "fap-file", "--lib"])
            .env("CARGO_TARGET_DIR", profile_dir.parent().unwrap())
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        let profile = profile_dir.file_name().unwrap().to_str().unwrap();
        if profile != "debug" {
            cargo.args(["--profile", profile]);
        }
        let status = cargo.status().expect("cannot run cargo");
        assert!(status.success(), "cargo build -p fap-file failed: {status}");
        let lib = profile_dir.join(fap_plugin_host::library_file_name("fap-file"));
        assert!(lib.is_file(), "{} was not built", lib.display());
        lib
    })
}
