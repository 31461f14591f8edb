//! The align mode on espeak-ng speech, whose phoneme times are known.

use fap_speech_sync::{AlignOptions, Config, Mode, Speech, SpeechSyncSource, align_transcript};

use crate::support::frames_of;

const SENTENCE: &str = "He was not an ill disposed young man.";

#[test]
fn align_recovers_known_timings() {
    // The "recording" is said slower (125 words a minute) than the align
    // mode's own reference (175), so the warping has work to do.
    let (recording, truth) = fap_speech_sync::synthesize_reference(
        SENTENCE,
        &AlignOptions {
            rate: 125,
            ..AlignOptions::default()
        },
    )
    .unwrap();
    let timing = align_transcript(&recording, SENTENCE, &AlignOptions::default()).unwrap();
    // The same voice says the same phonemes.
    let names =
        |p: &[fap_lipsync::TimedPhoneme]| p.iter().map(|p| p.phoneme.clone()).collect::<Vec<_>>();
    assert_eq!(names(&timing.phonemes), names(&truth));
    let mut errors: Vec<i64> = timing
        .phonemes
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a.start_us - b.start_us).abs())
        .collect();
    errors.sort();
    let median = errors[errors.len() / 2];
    // A generous bound (the measured median is in docs/speech-sync.md):
    // without the warping the onsets would be off by up to a second.
    assert!(
        median < 80_000,
        "median onset error {median} us; errors {errors:?}"
    );
    assert!(
        timing
            .phonemes
            .windows(2)
            .all(|w| w[0].end_us <= w[1].start_us)
    );
    assert!(timing.phonemes.last().unwrap().end_us <= recording.duration_us());
}

#[test]
fn align_and_energy_frames_cover_the_recording() {
    let (recording, _) =
        fap_speech_sync::synthesize_reference(SENTENCE, &AlignOptions::default()).unwrap();
    let seconds = recording.duration_us() as f64 / 1e6;
    for mode in [Mode::Align, Mode::Energy] {
        let mut config = Config::new("unused.wav");
        config.mode = Some(mode);
        config.transcript = Some(SENTENCE.into());
        let mut source = SpeechSyncSource::new(&config, &recording).unwrap();
        let frames = frames_of(&mut source);
        let last = frames.last().unwrap().time_us as f64 / 1e6;
        assert!(
            last + 0.04 >= seconds,
            "{mode}: frames end at {last} s of {seconds} s"
        );
        assert!(
            frames.iter().any(|f| f.viseme.select1 != 0),
            "{mode}: the mouth never moves"
        );
        assert!(frames.windows(2).all(|w| w[0].time_us < w[1].time_us));
        // The recording comes back as the sound.
        use fap_plugin::FapSource;
        assert_eq!(source.audio().unwrap(), Some(recording.audio()));
    }
}

#[test]
fn align_needs_a_transcript() {
    let recording = Speech::from_mono_16k(vec![0.0; 16_000]);
    let mut config = Config::new("unused.wav");
    config.mode = Some(Mode::Align);
    let e = SpeechSyncSource::new(&config, &recording).err().unwrap();
    assert!(e.to_string().contains("transcript"), "{e}");
}
