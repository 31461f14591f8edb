//! The plugin library (`libfap_speech_sync.so`, package
//! `fap-speech-sync-plugin`) through `fap-plugin-host`: what `facekit play
//! --source fap-speech-sync` loads.
//!
//! A test binary of its own: the plugin has its own copy of fap-espeak and
//! so its own lock over espeak-ng's global state; a process speaks through
//! one copy only.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fap_plugin::{Audio, FapSource, Pull};

/// Builds the plugin with the cargo running these tests, into the same
/// target directory, once.
fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        facekit_test_support::build::plugin("fap-speech-sync-plugin", "fap-speech-sync")
    })
}

fn write_tone_wav(path: &Path) {
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: 44_100,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for i in 0..44_100 {
        // Half a second of silence, then half a second of a buzzy vowel.
        let t = i as f32 / 44_100.0;
        let v = if i < 22_050 {
            0.0
        } else {
            (0..20)
                .map(|h| {
                    (2.0 * std::f32::consts::PI * 120.0 * (h + 1) as f32 * t).sin() / (h + 1) as f32
                })
                .sum::<f32>()
                * 0.2
        };
        let s = (v * 32767.0) as i16;
        w.write_sample(s).unwrap();
        w.write_sample(s).unwrap();
    }
    w.finalize().unwrap();
}

#[test]
fn plugin_is_speech_sync() {
    let lib = plugin_library();
    let dir = std::env::temp_dir().join(format!("fap-speech-sync-plugin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wav = dir.join("tone.wav");
    write_tone_wav(&wav);
    let config = serde_json::json!({"wav": wav, "mode": "energy"}).to_string();
    let mut source = fap_plugin_host::load(lib.to_str().unwrap(), &config).unwrap();
    // The entry point is this plugin's, not the espeak-ng plugin's it links.
    assert_eq!(source.plugin_info().id, "org.facekit.fap-speech-sync");
    let mut frames = Vec::new();
    loop {
        match source.pull().unwrap() {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => panic!("a whole recording is never pending"),
            Pull::End => break,
        }
    }
    assert!(
        (25..=27).contains(&frames.len()),
        "{} frames for 1 s",
        frames.len()
    );
    match source.audio().unwrap() {
        Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        }) => {
            assert_eq!((sample_rate, channels, samples.len()), (44_100, 2, 88_200));
        }
        other => panic!("the recording was expected as audio: {other:?}"),
    }
    let bad = serde_json::json!({"wav": wav, "mode": "recite"}).to_string();
    assert!(fap_plugin_host::load(lib.to_str().unwrap(), &bad).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
