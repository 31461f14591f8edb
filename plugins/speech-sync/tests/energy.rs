//! The energy mode: silence closes the mouth, vowels open it, and PCM
//! pushed in pieces gives the frames of the whole.

use fap_plugin::{FapSource, Pull};
use fap_speech_sync::{EnergyOptions, EnergySource};

use crate::support::{frames_of, openness, silence, vowel};

fn signal() -> Vec<f32> {
    let mut x = silence(0.6);
    x.extend(vowel(750.0, 1200.0, 0.5));
    x.extend(silence(0.5));
    x.extend(vowel(300.0, 2300.0, 0.5));
    x.extend(silence(0.6));
    x
}

fn whole(x: &[f32]) -> Vec<fap_plugin::FapFrame> {
    let mut s = EnergySource::new(EnergyOptions::default()).unwrap();
    s.push_pcm(x);
    s.finish();
    frames_of(&mut s)
}

#[test]
fn silence_closes_and_vowels_open() {
    let x = signal();
    let frames = whole(&x);
    // 2.7 s at 25 fps: frames 0..=67 cover the audio.
    assert!((67..=69).contains(&frames.len()), "{} frames", frames.len());
    let at = |t: f64| &frames[(t * 25.0) as usize];
    for t in [0.2, 0.4, 1.4, 2.5] {
        assert!(
            openness(at(t)) < 0.1,
            "open in silence at {t} s: {:?}",
            at(t).viseme
        );
    }
    for t in [0.85, 1.95] {
        assert!(
            openness(at(t)) > 0.5,
            "closed in a vowel at {t} s: {:?}",
            at(t).viseme
        );
    }
    // The open vowel and the close front vowel are told apart by formants.
    assert_eq!(
        at(0.85).viseme.select1,
        fap_lipsync::VisemeClass::Aa.number()
    );
    assert_eq!(
        at(1.95).viseme.select1,
        fap_lipsync::VisemeClass::I.number()
    );
}

#[test]
fn pushed_in_pieces_it_gives_the_frames_of_the_whole() {
    let x = signal();
    let expected = whole(&x);
    let mut s = EnergySource::new(EnergyOptions::default()).unwrap();
    let mut frames = Vec::new();
    let sizes = [1usize, 37, 160, 999, 4000, 13];
    let (mut pos, mut k) = (0, 0);
    let mut pendings = 0;
    while pos < x.len() {
        let n = sizes[k % sizes.len()].min(x.len() - pos);
        s.push_pcm(&x[pos..pos + n]);
        pos += n;
        k += 1;
        loop {
            match s.pull().unwrap() {
                Pull::Frame(f) => {
                    // Never later than the audio allows: a frame at t is
                    // sent once t + lookahead has been heard, not before.
                    let heard_us = pos as i64 * 1_000_000 / 16_000;
                    assert!(f.time_us + s.lookahead_us() <= heard_us);
                    frames.push(f)
                }
                Pull::Pending => {
                    pendings += 1;
                    break;
                }
                Pull::End => panic!("ended before finish"),
            }
        }
        // Latency: everything up to one frame plus the lookahead is out.
        let heard_us = pos as i64 * 1_000_000 / 16_000;
        let next_us = frames.len() as i64 * 40_000;
        assert!(
            next_us + s.lookahead_us() > heard_us - 40_000,
            "a frame was held back"
        );
    }
    assert!(pendings > 10, "the source waited for blocks");
    s.finish();
    frames.extend(frames_of(&mut s));
    assert_eq!(frames, expected);
}

#[test]
fn bad_options_are_typed_errors() {
    let e = EnergySource::new(EnergyOptions {
        fps: -1.0,
        ..EnergyOptions::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("fps"), "{e}");
    let e = EnergySource::new(EnergyOptions {
        lookahead_ms: 10_000,
        ..EnergyOptions::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("at most 500"), "{e}");
}
