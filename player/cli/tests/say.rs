//! `facekit say` and MP4 output, with the real espeak-ng plugin (built next
//! to the facekit binary, where the plugin search path looks) and the real
//! ffmpeg/ffprobe.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SENTENCE: &str = "He was not an ill disposed young man.";

/// Builds the `fap-espeak` cdylib into this test's target folder, once.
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

/// A GLB's JSON chunk, parsed, and its binary chunk.
fn glb_chunks(glb: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&glb[0..4], b"glTF");
    let json_len = word(12);
    let json = serde_json::from_slice(&glb[20..20 + json_len]).expect("GLB JSON");
    let bin_at = 20 + json_len;
    let bin = glb[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec();
    (json, bin)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "facekit failed ({:?}):\n{}",
        o.status.code(),
        text(o)
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("facekit-say-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// (codec_type, codec_name, nb_frames, duration) of each stream.
fn probe(path: &Path) -> Vec<(String, String, u64, f64)> {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            "stream=codec_type,codec_name,nb_frames,duration",
            "-of",
            "csv=p=0:nk=0",
        ])
        .arg(path)
        .output()
        .expect("ffprobe runs (apt-get install ffmpeg)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|line| {
            let mut row = (String::new(), String::new(), 0, 0.0);
            for field in line.split(',') {
                match field.split_once('=') {
                    Some(("codec_type", v)) => row.0 = v.into(),
                    Some(("codec_name", v)) => row.1 = v.into(),
                    Some(("nb_frames", v)) => row.2 = v.parse().unwrap_or(0),
                    Some(("duration", v)) => row.3 = v.parse().unwrap_or(0.0),
                    _ => {}
                }
            }
            row
        })
        .collect()
}

/// The samples of a 16-bit mono WAV file written by facekit.
fn wav_samples(path: &Path) -> (u32, u16, usize) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..4], b"RIFF");
    assert_eq!(&b[8..16], b"WAVEfmt ");
    let rate = u32::from_le_bytes(b[24..28].try_into().unwrap());
    let channels = u16::from_le_bytes(b[22..24].try_into().unwrap());
    let data = u32::from_le_bytes(b[40..44].try_into().unwrap()) as usize;
    assert_eq!(data, b.len() - 44);
    (rate, channels, data / 2)
}

#[test]
fn say_writes_an_mp4_whose_picture_lasts_as_long_as_its_speech() {
    let dir = scratch("mp4");
    let out = dir.join("talk.mp4");
    let o = facekit(&[
        "say",
        SENTENCE,
        "--model",
        "demo",
        "--size",
        "96",
        "--out",
        s(&out),
    ]);
    ok(&o);
    assert_eq!(files(&dir), ["talk.mp4"], "no temporary file is left");
    let streams = probe(&out);
    let video = streams.iter().find(|s| s.0 == "video").expect("video");
    let sound = streams.iter().find(|s| s.0 == "audio").expect("audio");
    assert_eq!((video.1.as_str(), sound.1.as_str()), ("h264", "aac"));
    // About 2.02 s of speech (44,498 samples): 50 frames at 25 fps.
    assert!((49..=52).contains(&video.2), "{} frames", video.2);
    assert!(
        (video.3 - sound.3).abs() <= 0.04,
        "picture {} s, sound {} s",
        video.3,
        sound.3
    );
    assert!(text(&o).contains("H.264 + AAC"), "{}", text(&o));
}

#[test]
fn say_and_play_with_the_plugin_take_one_path_and_a_glb_gets_its_wav() {
    let dir = scratch("glb");
    let said = dir.join("said.glb");
    ok(&facekit(&[
        "say",
        "Hello there.",
        "--model",
        "demo",
        "--out",
        s(&said),
    ]));
    let played = dir.join("played.glb");
    ok(&facekit(&[
        "play",
        "demo",
        "--source",
        "fap-espeak",
        "--config",
        r#"{"text": "Hello there."}"#,
        "--out",
        s(&played),
    ]));
    // Each run is a fresh process, whose first synthesis is the same on
    // every run: the same animation to the byte; each GLB names its own WAV
    // in its animation's extras.
    let (mut said_json, said_bin) = glb_chunks(&std::fs::read(&said).unwrap());
    let (mut played_json, played_bin) = glb_chunks(&std::fs::read(&played).unwrap());
    assert_eq!(said_json["animations"][0]["extras"]["sound"], "said.wav");
    assert_eq!(
        played_json["animations"][0]["extras"]["sound"],
        "played.wav"
    );
    said_json["animations"][0]["extras"]["sound"] = serde_json::Value::Null;
    played_json["animations"][0]["extras"]["sound"] = serde_json::Value::Null;
    assert_eq!(said_json, played_json);
    assert_eq!(said_bin, played_bin);
    assert_eq!(
        std::fs::read(dir.join("said.wav")).unwrap(),
        std::fs::read(dir.join("played.wav")).unwrap()
    );
    let (rate, channels, samples) = wav_samples(&dir.join("said.wav"));
    assert_eq!((rate, channels), (22_050, 1));
    // "Hello there." is about a second of speech.
    assert!((11_025..44_100).contains(&samples), "{samples} samples");
}

#[test]
fn a_video_longer_than_max_frames_is_refused_and_nothing_is_written() {
    let dir = scratch("too-long");
    let out = dir.join("demo.mp4");
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        "demo",
        "--size",
        "64",
        "--max-frames",
        "100",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--max-frames 100"), "{}", text(&o));
    assert!(!out.exists());
}

#[test]
fn play_writes_an_mp4_of_a_silent_source() {
    let dir = scratch("silent");
    let out = dir.join("demo.mp4");
    ok(&facekit(&[
        "play",
        "demo",
        "--source",
        "demo",
        "--size",
        "64",
        "--out",
        s(&out),
    ]));
    let streams = probe(&out);
    assert_eq!(streams.len(), 1, "{streams:?}");
    assert_eq!(
        (streams[0].0.as_str(), streams[0].1.as_str()),
        ("video", "h264")
    );
    assert_eq!(streams[0].2, 150, "the 6 s demo sequence at 25 fps");
}

#[test]
fn frames_and_sheets_and_other_voices_through_say() {
    let dir = scratch("kinds");
    let sheet = dir.join("sheet.png");
    ok(&facekit(&[
        "say",
        "Ciao, come stai?",
        "--voice",
        "it",
        "--model",
        "demo",
        "--size",
        "64",
        "--out",
        s(&sheet),
    ]));
    assert!(std::fs::read(&sheet).unwrap().starts_with(b"\x89PNG"));
    let frames = dir.join("frames/");
    ok(&facekit(&[
        "say",
        "--ssml",
        r#"<speak>Hi <mark name="joy"/>you.</speak>"#,
        "--model",
        "demo",
        "--size",
        "32",
        "--out",
        s(&frames),
    ]));
    assert!(files(&dir.join("frames")).len() > 10);
}

#[test]
fn a_missing_ffmpeg_is_named_and_nothing_is_written() {
    let dir = scratch("no-ffmpeg");
    let out = dir.join("talk.mp4");
    plugin();
    let o = Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args([
            "play",
            "demo",
            "--source",
            "demo",
            "--size",
            "32",
            "--out",
            s(&out),
        ])
        .env("PATH", dir.join("no-programs-here"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(4), "{}", text(&o));
    assert!(text(&o).contains("`ffmpeg` was not found"), "{}", text(&o));
    assert!(files(&dir).is_empty(), "{:?}", files(&dir));
}

#[test]
fn bad_voices_and_rates_are_usage_errors_naming_what_is_wrong() {
    let dir = scratch("bad");
    let out = dir.join("x.mp4");
    let o = facekit(&[
        "say",
        "hi",
        "--voice",
        "xx-nowhere",
        "--model",
        "demo",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("xx-nowhere") && text(&o).contains("en-us"),
        "{}",
        text(&o)
    );
    let o = facekit(&[
        "say",
        "hi",
        "--rate",
        "1000",
        "--model",
        "demo",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("rate"), "{}", text(&o));
    assert!(files(&dir).is_empty());
}

#[test]
fn an_interrupted_video_leaves_no_temporary_file() {
    let dir = scratch("sigint");
    let out = dir.join("long.mp4");
    plugin();
    let mut child = Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args([
            "play",
            "demo",
            "--source",
            "demo",
            "--size",
            "384",
            "--supersampling",
            "3",
            "--out",
            s(&out),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until ffmpeg's temporary file is there, then interrupt.
    let started = std::time::Instant::now();
    while files(&dir).is_empty() {
        assert!(
            started.elapsed().as_secs() < 60,
            "no temporary file appeared"
        );
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let interrupted = child.try_wait().unwrap().is_none();
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    if interrupted {
        assert_eq!(status.code(), Some(130));
        // ffmpeg may still be closing; what it writes is unlinked.
        std::thread::sleep(std::time::Duration::from_millis(300));
        assert!(files(&dir).is_empty(), "{:?}", files(&dir));
    } else {
        // It finished before the signal: then it is whole.
        assert_eq!(files(&dir), ["long.mp4"]);
    }
}
