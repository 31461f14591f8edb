//! `facekit sync`, with the real fap-speech-sync plugin (built next to the
//! facekit binary, where the plugin search path looks), espeak-ng and
//! ffmpeg: each output kind is written whole, and a failure writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Builds the plugin library (package `fap-speech-sync-plugin`, file
/// `libfap_speech_sync.so`) into this test's target folder, once.
fn plugin() {
    facekit_test_support::build::plugin("fap-speech-sync-plugin", "fap-speech-sync");
}

fn facekit(args: &[&str]) -> Output {
    plugin();
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("facekit runs")
}

fn ok(o: &Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        o.status.success(),
        "facekit failed ({:?}):\n{text}",
        o.status.code()
    );
    text
}

fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("facekit-sync-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// 1.5 s at 22,050 Hz stereo: silence, a buzzy vowel, silence.
fn write_wav(path: &Path) {
    let rate = 22_050usize;
    let mut bytes = Vec::new();
    let n = rate * 3 / 2;
    let data = (n * 4) as u32;
    bytes.extend_from_slice(b"RIFF");
    bytes.extend_from_slice(&(36 + data).to_le_bytes());
    bytes.extend_from_slice(b"WAVEfmt ");
    bytes.extend_from_slice(&16u32.to_le_bytes());
    bytes.extend_from_slice(&1u16.to_le_bytes());
    bytes.extend_from_slice(&2u16.to_le_bytes());
    bytes.extend_from_slice(&(rate as u32).to_le_bytes());
    bytes.extend_from_slice(&(rate as u32 * 4).to_le_bytes());
    bytes.extend_from_slice(&4u16.to_le_bytes());
    bytes.extend_from_slice(&16u16.to_le_bytes());
    bytes.extend_from_slice(b"data");
    bytes.extend_from_slice(&data.to_le_bytes());
    for i in 0..n {
        let t = i as f32 / rate as f32;
        let v = if (0.4..1.1).contains(&t) {
            (1..20)
                .map(|h| (2.0 * std::f32::consts::PI * 120.0 * h as f32 * t).sin() / h as f32)
                .sum::<f32>()
                * 0.2
        } else {
            0.0
        };
        let s = ((v * 32767.0) as i16).to_le_bytes();
        bytes.extend_from_slice(&s);
        bytes.extend_from_slice(&s);
    }
    std::fs::write(path, bytes).unwrap();
}

/// Nothing but `expected` in `dir` (no temporary file left behind).
fn only(dir: &Path, expected: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected: Vec<String> = expected.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(names, expected);
}

#[test]
fn sync_writes_cues_glb_frames_and_video() {
    let dir = temp_dir("outputs");
    let wav = dir.join("voice.wav");
    write_wav(&wav);
    let w = wav.to_str().unwrap();
    let out = |name: &str| dir.join(name).to_str().unwrap().to_owned();

    ok(&facekit(&[
        "sync",
        w,
        "--mode",
        "energy",
        "--out",
        &out("cues.tsv"),
    ]));
    let tsv = std::fs::read_to_string(dir.join("cues.tsv")).unwrap();
    let rows: Vec<Vec<&str>> = tsv.lines().map(|l| l.split('\t').collect()).collect();
    assert!(rows.len() >= 2, "{tsv}");
    assert!(
        rows.iter().all(|r| r.len() == 5),
        "start, end, phoneme, viseme, shape: {tsv}"
    );
    assert_eq!(rows[0][0], "0.000");
    let end: f64 = rows.last().unwrap()[1].parse().unwrap();
    assert!(
        (1.4..=1.6).contains(&end),
        "the cues cover the recording: {end}"
    );
    assert!(rows.iter().any(|r| r[4] != "X"), "the mouth opens: {tsv}");

    ok(&facekit(&[
        "sync",
        w,
        "--mode",
        "energy",
        "--model",
        "demo",
        "--out",
        &out("talk.glb"),
    ]));
    assert_eq!(&std::fs::read(dir.join("talk.glb")).unwrap()[..4], b"glTF");
    // The recording beside it, as it was (22,050 Hz stereo).
    let sound = std::fs::read(dir.join("talk.wav")).unwrap();
    assert_eq!(u16::from_le_bytes([sound[22], sound[23]]), 2);

    ok(&facekit(&[
        "sync",
        w,
        "--mode",
        "energy",
        "--model",
        "demo",
        "--out",
        &format!("{}/", out("frames")),
        "--size",
        "32",
    ]));
    let frames = std::fs::read_dir(dir.join("frames")).unwrap().count();
    assert!((37..=40).contains(&frames), "{frames} frames for 1.5 s");

    ok(&facekit(&[
        "sync",
        w,
        "--mode",
        "energy",
        "--model",
        "demo",
        "--out",
        &out("talk.mp4"),
        "--size",
        "64",
    ]));
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            "stream=codec_type",
            "-of",
            "csv=p=0",
        ])
        .arg(dir.join("talk.mp4"))
        .output()
        .expect("ffprobe runs (scripts/install-test-deps installs ffmpeg)");
    let streams = String::from_utf8_lossy(&probe.stdout);
    assert!(
        streams.contains("video") && streams.contains("audio"),
        "{streams}"
    );
    only(
        &dir,
        &[
            "voice.wav",
            "cues.tsv",
            "talk.glb",
            "talk.wav",
            "frames",
            "talk.mp4",
        ],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sync_failures_write_nothing() {
    let dir = temp_dir("failures");
    let wav = dir.join("voice.wav");
    write_wav(&wav);
    let w = wav.to_str().unwrap();
    let tsv = dir.join("cues.tsv");
    // align without the words said: a usage error naming what was expected.
    let o = facekit(&["sync", w, "--mode", "align", "--out", tsv.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("transcript"));
    // Not a WAV file.
    let notes = dir.join("notes.wav");
    std::fs::write(&notes, "not samples").unwrap();
    let o = facekit(&[
        "sync",
        notes.to_str().unwrap(),
        "--out",
        tsv.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("RIFF WAVE"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A video needs a face.
    let o = facekit(&["sync", w, "--out", dir.join("t.mp4").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    only(&dir, &["voice.wav", "notes.wav"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 15's output rules for the cue list: a link to a device is written
/// through (the device stays, the link stays), and the transcript named by
/// --text-file is an input, never overwritten by the cues.
#[test]
fn sync_cues_keep_the_output_rules() {
    let dir = temp_dir("cue-rules");
    let wav = dir.join("voice.wav");
    write_wav(&wav);
    let w = wav.to_str().unwrap();
    let link = dir.join("null.tsv");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    ok(&facekit(&[
        "sync",
        w,
        "--mode",
        "energy",
        "--out",
        link.to_str().unwrap(),
    ]));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link was replaced by a file"
    );
    let words = dir.join("words.tsv");
    std::fs::write(&words, "hello there").unwrap();
    let o = facekit(&[
        "sync",
        w,
        "--text-file",
        words.to_str().unwrap(),
        "--out",
        words.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(std::fs::read_to_string(&words).unwrap(), "hello there");
    only(&dir, &["voice.wav", "null.tsv", "words.tsv"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sync_aligns_the_librivox_clip() {
    let Some(root) = facekit_test_support::corpus::root("sync_aligns_the_librivox_clip") else {
        return;
    };
    let wav = facekit_test_support::corpus::path(&root, "speech/pocketsphinx/librivox_0880.wav");
    let dir = temp_dir("librivox");
    let tsv = dir.join("cues.tsv");
    ok(&facekit(&[
        "sync",
        wav.to_str().unwrap(),
        "--text",
        "He was not an ill disposed young man.",
        "--out",
        tsv.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&tsv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split('\t').collect()).collect();
    // espeak-ng's phonemes of the sentence, in order, within the clip.
    assert!(rows.len() >= 20, "{text}");
    let starts: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(starts.windows(2).all(|w| w[0] <= w[1]));
    // The speech starts after PocketSphinx's leading silence (0.22 s) and
    // "man" ends before 3 s: a generous bound, not the accuracy.
    assert!((0.05..0.5).contains(&starts[0]), "{text}");
    assert!(rows.last().unwrap()[1].parse::<f64>().unwrap() <= 3.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sync_plots_a_timeline_of_the_reference_and_every_mode() {
    let test = "sync_plots_a_timeline_of_the_reference_and_every_mode";
    let Some(root) = facekit_test_support::corpus::root(test) else {
        return;
    };
    let wav = facekit_test_support::corpus::path(&root, "speech/pocketsphinx/librivox_0880.wav");
    let reference = facekit_test_support::corpus::path(
        &root,
        "speech/pocketsphinx/librivox_0880.phones_forced.txt",
    );
    let dir = temp_dir("plot");
    let (tsv, png) = (dir.join("cues.tsv"), dir.join("timeline.png"));
    let text = ok(&facekit(&[
        "sync",
        wav.to_str().unwrap(),
        "--text",
        "he was not an ill disposed young man",
        "--out",
        tsv.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
        "--reference",
        reference.to_str().unwrap(),
    ]));
    assert!(
        text.contains("4 rows: reference, align, recognise, energy"),
        "{text}"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let be = |o: usize| u32::from_be_bytes(bytes[o..o + 4].try_into().unwrap());
    // IHDR: 1800 wide; the height grows with the rows (4 here).
    assert_eq!(be(16), 1800);
    assert_eq!(be(20), 60 + 120 + 30 + 46 * 4 + 30 + 56 + 20);
    only(&dir, &["cues.tsv", "timeline.png"]);

    // Without a text: recognise and energy only.
    let png2 = dir.join("no-text.png");
    let text = ok(&facekit(&[
        "sync",
        wav.to_str().unwrap(),
        "--out",
        tsv.to_str().unwrap(),
        "--plot",
        png2.to_str().unwrap(),
    ]));
    assert!(text.contains("2 rows: recognise, energy"), "{text}");

    // A plot that is not a PNG is refused before anything is written.
    let bad = dir.join("timeline.jpg");
    let o = facekit(&[
        "sync",
        wav.to_str().unwrap(),
        "--out",
        dir.join("x.tsv").to_str().unwrap(),
        "--plot",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(!bad.exists() && !dir.join("x.tsv").exists());
    std::fs::remove_dir_all(&dir).ok();
}
