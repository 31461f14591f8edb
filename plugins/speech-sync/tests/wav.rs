//! WAV input: any rate and channel count, bad files as typed errors.

use fap_speech_sync::{Speech, WavError};

use crate::support::{pcm16, temp_dir, vowel, write_wav};

#[test]
fn stereo_44k_becomes_16k_mono_of_the_same_length() {
    let dir = temp_dir("stereo");
    let path = dir.join("a.wav");
    let mono: Vec<i16> = (0..44_100)
        .map(|i| ((i as f32 * 0.05).sin() * 8000.0) as i16)
        .collect();
    let stereo: Vec<i16> = mono.iter().flat_map(|&s| [s, s]).collect();
    write_wav(&path, 44_100, 2, &stereo);
    let speech = Speech::read(&path).unwrap();
    assert_eq!(speech.samples.len(), 16_000);
    // A 351 Hz tone keeps its level through the resampler.
    let rms = (speech.samples[2000..14_000]
        .iter()
        .map(|s| s * s)
        .sum::<f32>()
        / 12_000.0)
        .sqrt();
    assert!(
        (rms - 8000.0 / 32768.0 / 2f32.sqrt()).abs() < 0.02,
        "rms {rms}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rates_low_and_high_resample() {
    let dir = temp_dir("rates");
    for rate in [8000u32, 22_050, 48_000] {
        let path = dir.join(format!("{rate}.wav"));
        let x = pcm16(&vowel(500.0, 1500.0, 0.5));
        // The vowel is at 16 kHz; written at another rate it is another
        // sound, but of a known length.
        write_wav(&path, rate, 1, &x);
        let speech = Speech::read(&path).unwrap();
        let expected = x.len() * 16_000 / rate as usize;
        assert_eq!(speech.samples.len(), expected, "{rate} Hz");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_wavs_are_typed_errors_saying_what_was_expected() {
    let dir = temp_dir("bad");
    let text = dir.join("notes.wav");
    std::fs::write(&text, "these are not samples").unwrap();
    match Speech::read(&text) {
        Err(e @ WavError::Format { .. }) => {
            let m = e.to_string();
            assert!(m.contains("notes.wav") && m.contains("RIFF WAVE"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    let truncated = dir.join("cut.wav");
    let good = dir.join("good.wav");
    write_wav(&good, 16_000, 1, &[100; 1000]);
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&truncated, &bytes[..30]).unwrap();
    assert!(matches!(
        Speech::read(&truncated),
        Err(WavError::Format { .. })
    ));
    match Speech::read(&dir) {
        Err(e @ WavError::File { .. }) => assert!(
            e.to_string()
                .contains("not a regular file: a WAV file was expected"),
            "{e}"
        ),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Speech::read(&dir.join("missing.wav")),
        Err(WavError::File { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}
