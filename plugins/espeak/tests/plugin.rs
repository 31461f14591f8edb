//! The plugin through `fap-plugin-host`: what the `facekit` command loads.
//!
//! A test binary of its own: the plugin library has its own copy of this
//! crate, so its own lock over espeak-ng's global state; a process must
//! speak through one copy only (the in-process tests are in `tests.rs`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fap_plugin::{Audio, FapFrame, FapSource, Pull};

const CORPUS_SENTENCE: &str = "He was not an ill disposed young man.";

/// Builds the `fap-espeak` cdylib with the cargo running these tests, into
/// the same target directory, once; returns the library's path.
fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let lib = facekit_test_support::build::plugin("fap-espeak-plugin", "fap-espeak");
        assert_eq!(
            lib.file_name().unwrap().to_string_lossy(),
            fap_plugin_host::library_file_name("fap-espeak"),
            "the host looks for another file name"
        );
        lib
    })
}

fn frames_of(source: &mut dyn FapSource) -> Vec<FapFrame> {
    let mut frames = Vec::new();
    let started = std::time::Instant::now();
    loop {
        match source.pull().expect("the source plays") {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => {
                assert!(started.elapsed().as_secs() < 60, "the source hangs");
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            Pull::End => return frames,
        }
    }
}

#[test]
fn through_the_host_the_plugin_speaks_with_audio() {
    let lib = plugin_library();
    let config = serde_json::json!({"text": CORPUS_SENTENCE, "seed": 3}).to_string();
    let mut source = fap_plugin_host::load(lib.to_str().unwrap(), &config).unwrap();
    assert_eq!(source.plugin_info().id, "org.facekit.espeak");
    let frames = frames_of(&mut source);
    assert!(frames.len() > 50, "{} frames", frames.len());
    assert!(frames.iter().any(|f| f.viseme.select1 != 0));
    match source.audio().unwrap() {
        Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        }) => {
            assert_eq!((sample_rate, channels), (22_050, 1));
            assert!(
                (samples.len() as i64 - 44_498).abs() < 220,
                "{}",
                samples.len()
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn through_the_host_a_bad_configuration_names_the_key() {
    let lib = plugin_library().to_str().unwrap();
    for (config, needle) in [
        (r#"{"text": "hi", "volume": 3}"#, "volume"),
        (r#"{"voice": "en"}"#, "text"),
        (r#"{"text": "hi", "voice": "xx-nowhere"}"#, "xx-nowhere"),
        (r#"{"text": "hi", "ssml": "<speak/>"}"#, "not both"),
    ] {
        let Err(e) = fap_plugin_host::load(lib, config) else {
            panic!("{config} was accepted");
        };
        assert!(
            matches!(e, fap_plugin_host::HostError::InvalidConfig { .. }),
            "{config}: {e:?}"
        );
        assert!(e.to_string().contains(needle), "{config}: {e}");
    }
}
