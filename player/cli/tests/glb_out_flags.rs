//! `facekit play … --out x.glb` and `facekit say … --out x.glb` take the
//! compaction flags of `convert` (`--quantize`, `--meshopt`, `--compact`):
//! the animated GLB comes out smaller, passes the Khronos glTF-Validator and
//! loads in three.js with every morph target named and its animation;
//! asked of an output that is not a GLB, the flags are a usage error and
//! nothing is written.
//!
//! The validator and three.js are installed by `scripts/install-test-deps`
//! into `player/gltf/tests/js` (missing: the tests fail under `CI`); `say`
//! runs the real espeak-ng plugin, built next to the facekit binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use facekit_test_support::node::GltfChecks;

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "facekit-glb-out-flags-{}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn facekit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("run facekit")
}

fn ok(args: &[&str]) -> String {
    let run = facekit(args);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(run.status.success(), "facekit {args:?}: {text}");
    text
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

fn size(p: &Path) -> u64 {
    std::fs::metadata(p).expect("written").len()
}

/// `plain` and each compacted GLB are valid, load with the same morph
/// targets and animation, and the compacted ones are smaller: `--compact`
/// at most a third of `plain`.
fn check(checks: &GltfChecks, plain: &Path, quantized: &Path, compact: &Path) {
    let (_, three) = checks.assert_valid_glb(plain);
    assert!(three["morphTargets"].as_u64().unwrap_or(0) > 0, "{three}");
    assert_eq!(
        three["animations"].as_array().map(Vec::len),
        Some(1),
        "{three}"
    );
    for file in [quantized, compact] {
        let (_, small) = checks.assert_valid_glb(file);
        assert_eq!(
            small["morphTargets"],
            three["morphTargets"],
            "{}",
            file.display()
        );
        assert_eq!(small["namedMorphTargets"], three["namedMorphTargets"]);
        assert_eq!(small["vertices"], three["vertices"]);
        assert_eq!(
            small["animations"],
            three["animations"],
            "{}",
            file.display()
        );
    }
    let sizes = [size(plain), size(quantized), size(compact)];
    eprintln!(
        "{}: plain {} bytes, --quantize {}, --compact {}",
        plain.display(),
        sizes[0],
        sizes[1],
        sizes[2]
    );
    assert!(sizes[1] < sizes[0], "{sizes:?}");
    assert!(sizes[2] * 3 < sizes[0], "{sizes:?}");
}

#[test]
fn play_out_glb_takes_the_compaction_flags() {
    let test = "play_out_glb_takes_the_compaction_flags";
    let Some(checks) = GltfChecks::find(test) else {
        return;
    };
    let dir = scratch(test);
    let out = |name: &str| dir.join(name);
    let play = |file: &Path, flags: &[&str]| {
        let mut args = vec!["play", "demo", "--source", "demo", "--duration", "1"];
        args.extend_from_slice(flags);
        args.extend_from_slice(&["--out", s(file)]);
        ok(&args)
    };
    play(&out("plain.glb"), &[]);
    play(&out("quantized.glb"), &["--quantize"]);
    let said = play(&out("compact.glb"), &["--compact"]);
    assert!(said.contains("compacted"), "{said}");
    check(
        &checks,
        &out("plain.glb"),
        &out("quantized.glb"),
        &out("compact.glb"),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn say_out_glb_takes_the_compaction_flags() {
    let test = "say_out_glb_takes_the_compaction_flags";
    let Some(checks) = GltfChecks::find(test) else {
        return;
    };
    facekit_test_support::build::plugin("fap-espeak-plugin", "fap-espeak");
    let dir = scratch(test);
    let out = |name: &str| dir.join(name);
    let say = |file: &Path, flags: &[&str]| {
        let mut args = vec!["say", "Hello there.", "--model", "demo", "--still"];
        args.extend_from_slice(flags);
        args.extend_from_slice(&["--out", s(file)]);
        ok(&args)
    };
    say(&out("plain.glb"), &[]);
    say(&out("quantized.glb"), &["--quantize"]);
    say(&out("compact.glb"), &["--meshopt", "--quantize"]);
    check(
        &checks,
        &out("plain.glb"),
        &out("quantized.glb"),
        &out("compact.glb"),
    );
    // The sound beside each, as without the flags.
    for wav in ["plain.wav", "quantized.wav", "compact.wav"] {
        assert!(size(&out(wav)) > 44, "{wav}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compaction_flags_refuse_an_output_that_is_not_a_glb() {
    let dir = scratch("compaction_flags_refuse_an_output_that_is_not_a_glb");
    let sheet = dir.join("sheet.png");
    let video = dir.join("talk.mp4");
    let frames = format!("{}/", s(&dir.join("frames")));
    for args in [
        vec![
            "play",
            "demo",
            "--source",
            "demo",
            "--compact",
            "--out",
            s(&sheet),
        ],
        vec![
            "play",
            "demo",
            "--source",
            "demo",
            "--quantize",
            "--out",
            &frames,
        ],
        vec![
            "say",
            "Hello.",
            "--model",
            "demo",
            "--meshopt",
            "--out",
            s(&video),
        ],
    ] {
        let run = facekit(&args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: a usage error");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains("write a .glb"), "{args:?}: {err}");
    }
    assert!(!sheet.exists() && !video.exists() && !dir.join("frames").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
