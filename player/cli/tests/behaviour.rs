//! `--source idle`, `--source mix` and SMIL-Agent scripts through the
//! command, with the real fap-espeak plugin (built next to the facekit
//! binary, where the plugin search path looks).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn plugin() {
    facekit_test_support::build::plugin("fap-espeak-plugin", "fap-espeak");
}

fn facekit(args: &[&str]) -> Output {
    plugin();
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("facekit runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "facekit failed ({:?}):\n{}",
        o.status.code(),
        text(o)
    );
    text(o)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("facekit-behaviour-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const SENTENCE: &str = "He was not an ill disposed young man.";

#[test]
fn idle_life_is_the_same_for_the_same_seed() {
    let dir = scratch("idle");
    let sheet = |seed: u32, name: &str| {
        let out = dir.join(name);
        let config = format!(r#"{{"seed": {seed}, "duration": 4}}"#);
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            "idle",
            "--config",
            &config,
            "--size",
            "64",
            "--out",
            s(&out),
        ]);
        assert!(ok(&o).contains("of 100 frames"), "{}", text(&o));
        std::fs::read(out).unwrap()
    };
    let (a, b, c) = (sheet(4, "a.png"), sheet(4, "b.png"), sheet(5, "c.png"));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn a_mix_of_speech_and_idle_life_lasts_as_long_as_the_speech() {
    let dir = scratch("mix");
    let speech = format!(r#"{{"text": "{SENTENCE}", "blinks": false, "head_motion": false}}"#);
    let alone = facekit(&[
        "play",
        "demo",
        "--source",
        "fap-espeak",
        "--config",
        &speech,
        "--size",
        "64",
        "--out",
        s(&dir.join("alone/")),
    ]);
    let said = ok(&alone);
    let mix = format!(
        r#"{{"layers": [{{"source": "espeak", "config": {speech}, "groups": ["jaw", "lips"]}},
                        {{"source": "idle", "config": {{"seed": 3}}, "groups": ["eyes"]}}]}}"#
    );
    let mixed = facekit(&[
        "play",
        "demo",
        "--source",
        "mix",
        "--config",
        &mix,
        "--size",
        "64",
        "--out",
        s(&dir.join("mixed/")),
    ]);
    let mixed = ok(&mixed);
    let count = |t: &str| -> usize {
        let at = t.find("wrote ").unwrap() + 6;
        t[at..].split_whitespace().next().unwrap().parse().unwrap()
    };
    assert_eq!(count(&said), count(&mixed), "{said}\n{mixed}");
    assert!(count(&mixed) > 40);
    // The frames differ from speech alone: the eyes move.
    let differ = (0..count(&mixed)).any(|k| {
        let f = format!("frame-{k:05}.png");
        let read = |d: &str| std::fs::read(dir.join(d).join(&f)).unwrap();
        read("alone") != read("mixed")
    });
    assert!(differ, "idle life changed no frame");
}

#[test]
fn a_smil_script_plays_by_its_path_or_its_config() {
    let Some(root) = facekit_test_support::corpus::root("cli_smil") else {
        return;
    };
    let script = root.join("behaviour/withMarks.smil");
    let dir = scratch("smil");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let by_path = facekit(&[
        "play",
        "demo",
        "--source",
        s(&script),
        "--size",
        "64",
        "--out",
        s(&a),
    ]);
    ok(&by_path);
    let config = format!(r#"{{"path": "{}"}}"#, s(&script));
    let by_config = facekit(&[
        "play",
        "demo",
        "--source",
        "smil",
        "--config",
        &config,
        "--size",
        "64",
        "--out",
        s(&b),
    ]);
    ok(&by_config);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // externalWav.smil names a recorded file: a warning at its line and column.
    let wav = root.join("behaviour/externalWav.smil");
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        s(&wav),
        "--size",
        "64",
        "--out",
        s(&dir.join("c.png")),
    ]);
    let t = ok(&o);
    assert!(
        t.contains("externalWav.smil:3:") && t.contains("recorded file"),
        "{t}"
    );
}

#[test]
fn bad_scripts_and_mixes_exit_with_their_codes() {
    let dir = scratch("bad");
    let bad = dir.join("bad.smil");
    std::fs::write(&bad, "<par>\n <speech>Hi</speach></par>").unwrap();
    let out = dir.join("x.png");
    let code = |args: &[&str]| {
        let o = facekit(args);
        (o.status.code(), text(&o))
    };
    let (c, t) = code(&["play", "demo", "--source", s(&bad), "--out", s(&out)]);
    assert_eq!(c, Some(3), "{t}");
    assert!(t.contains("bad.smil:2:12: not well-formed XML"), "{t}");
    let (c, t) = code(&[
        "play",
        "demo",
        "--source",
        s(&dir.join("none.smil")),
        "--out",
        s(&out),
    ]);
    assert_eq!(c, Some(4), "{t}");
    let (c, t) = code(&["play", "demo", "--source", "smil", "--out", s(&out)]);
    assert_eq!(c, Some(2), "{t}");
    let (c, t) = code(&[
        "play",
        "demo",
        "--source",
        "mix",
        "--config",
        r#"{"layers": [{"source": "idle", "groups": ["lipz"]}]}"#,
        "--out",
        s(&out),
    ]);
    assert_eq!(c, Some(2), "{t}");
    assert!(t.contains("lipz"), "{t}");
    let (c, t) = code(&[
        "play",
        "demo",
        "--source",
        "mix",
        "--config",
        r#"{"layers": [{"source": "no-such-plugin"}]}"#,
        "--out",
        s(&out),
    ]);
    assert_eq!(c, Some(4), "{t}");
    assert!(t.contains("layers[0]"), "{t}");
    assert!(!out.exists(), "nothing written");
}
