//! Helpers shared by the test modules.

use std::path::PathBuf;

/// The shared corpus folder, from `FACEKIT_CORPUS` (relative paths are taken
/// from the workspace root). `None` (and a note on stderr) when it is missing
/// outside CI; a panic when it is missing in CI (`CI` set).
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
            let msg = format!(
                "{test}: the corpus is missing (FACEKIT_CORPUS={:?}); set FACEKIT_CORPUS to the shared corpus folder",
                other
            );
            if std::env::var_os("CI").is_some() {
                panic!("{msg}");
            }
            eprintln!("SKIPPED {msg}");
            None
        }
    }
}

/// Every `.fap` file under `dir`, sorted.
pub fn fap_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "fap") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// proptest settings that keep failures in `proptest-regressions/<name>.txt`
/// beside the crate's Cargo.toml (integration tests have no lib.rs for the
/// default persistence to find).
pub fn proptest_config(name: &str, cases: u32) -> proptest::test_runner::Config {
    let path = format!(
        "{}/proptest-regressions/{name}.txt",
        env!("CARGO_MANIFEST_DIR")
    );
    proptest::test_runner::Config {
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(Box::leak(path.into_boxed_str())),
        )),
        cases,
        ..proptest::test_runner::Config::default()
    }
}
