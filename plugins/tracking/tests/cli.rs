//! Through the `facekit` command: `play demo --source fap-tracking`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use crate::common::{fixture, plugin_library, scratch};

/// The facekit binary, built by the cargo running these tests into the same
/// target directory, once.
fn facekit_binary() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(facekit_test_support::build::facekit_binary)
}

fn facekit(args: &[&str]) -> std::process::Output {
    let plugin_dir = plugin_library().parent().unwrap();
    Command::new(facekit_binary())
        .args(args)
        .env("FACEKIT_PLUGIN_PATH", plugin_dir)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn facekit_plays_openface_frames_and_names_a_bad_line() {
    let dir = scratch("cli");
    let frames = dir.join("frames");
    let config = serde_json::json!({ "format": "openface", "path": fixture("openface2-714.csv") })
        .to_string();
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        "fap-tracking",
        "--config",
        &config,
        "--parents",
        "--out",
        &format!("{}/", frames.display()),
    ]);
    assert!(
        o.status.success(),
        "{}\n{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let pngs = std::fs::read_dir(&frames)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "png")
        })
        .count();
    assert_eq!(pngs, 6, "six frames at 25 fps");
    // The summary is logged: frames held and what the file never moves.
    let err = text(&o.stderr);
    assert!(
        err.contains("6 frames") && err.contains("2 not tracked"),
        "{err}"
    );
    // A malformed row: the place, exit code 3, nothing written.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "frame, timestamp, AU12_r\n1, 0.0, 1.0\n2, 0.04, -\n").unwrap();
    let sheet = dir.join("bad.png");
    let config = serde_json::json!({ "format": "openface", "path": bad }).to_string();
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        "fap-tracking",
        "--config",
        &config,
        "--out",
        sheet.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("bad.csv:3:10"),
        "{}",
        text(&o.stderr)
    );
    assert!(!sheet.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
