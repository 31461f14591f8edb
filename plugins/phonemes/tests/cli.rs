//! Through the `facekit` command: `play demo --source fap-phonemes`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use crate::common::{corpus, plugin_library, scratch};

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
fn corpus_facekit_plays_the_demo_face_from_phoneme_files() {
    let Some(root) = corpus("corpus_facekit_plays_the_demo_face") else {
        return;
    };
    let dir = scratch("cli");
    let cases = [
        root.join("speech/espeak-ng/events_en-us_ipa.tsv"),
        root.join("speech/rhubarb/librivox_0880.xml"),
    ];
    for (i, input) in cases.iter().enumerate() {
        let sheet = dir.join(format!("sheet{i}.png"));
        let config = serde_json::json!({ "path": input }).to_string();
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            "fap-phonemes",
            "--config",
            &config,
            "--out",
            sheet.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{}\n{}",
            text(&o.stdout),
            text(&o.stderr)
        );
        let png = std::fs::read(&sheet).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(png.len() > 10_000, "{} bytes", png.len());
    }
    // A malformed file: exit code 3, naming the place, nothing written.
    let bad = dir.join("bad.tsv");
    std::fs::write(&bad, "0.00\tX\n0.10\tQ\n").unwrap();
    let sheet = dir.join("bad.png");
    let config = serde_json::json!({ "path": bad }).to_string();
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        "fap-phonemes",
        "--config",
        &config,
        "--out",
        sheet.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("bad.tsv:2:6"),
        "{}",
        text(&o.stderr)
    );
    assert!(!sheet.exists());
    // Kept for people to look at: the espeak-ng sentence on the demo face.
    let keep = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fap-phonemes-espeak-sheet.png");
    std::fs::copy(dir.join("sheet0.png"), keep).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
