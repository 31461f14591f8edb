//! X_ITE (through x_ite-node, under Node) parses facekit face model files.
//! Needs `scripts/install-test-deps`; without Node or the npm packages the
//! test fails when `CI` is set and otherwise says it skipped.

use std::path::{Path, PathBuf};
use std::process::Command;

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, TestRunner};

fn xite_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/xite")
}

#[test]
fn xite_parses_written_models() {
    let Some(()) = facekit_test_support::node::require(
        "xite_parses_written_models",
        &xite_dir(),
        &["x_ite-node"],
    ) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("fat-xite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    let mut models = vec![super::sample::sample_face()];
    let mut runner = TestRunner::new(Config {
        rng_seed: proptest::test_runner::RngSeed::Fixed(7),
        ..Config::default()
    });
    for _ in 0..6 {
        models.push(
            crate::strategies::model()
                .new_tree(&mut runner)
                .unwrap()
                .current(),
        );
    }
    for (i, m) in models.iter().enumerate() {
        let path = dir.join(format!("model{i}.wrl"));
        std::fs::write(&path, fat::format::write(m).unwrap()).unwrap();
        files.push(path);
    }
    let out = Command::new("node")
        .current_dir(xite_dir())
        .args(["-r", "./preload.js", "parse.js"])
        .args(&files)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with('{')).collect();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        out.status.success(),
        "X_ITE rejected a file:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(lines.len(), files.len(), "{stdout}");
    for l in &lines {
        assert!(
            l.contains("\"ok\":true") && l.contains("\"protos\":6"),
            "{l}"
        );
    }
}
