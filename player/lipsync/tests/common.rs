//! Helpers the test modules share.

use fap_lipsync::{Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme};
use fap_source::{FapFrame, FapSource, Pull};

/// The corpus root (skip or fail by `facekit-test-support`'s rule).
#[allow(unused_imports)]
pub use facekit_test_support::corpus::root as corpus;

/// Every frame of a finished track (a finished track is never pending).
pub fn drain(track: &mut PhonemeTrackSource) -> Vec<FapFrame> {
    let mut out = Vec::new();
    loop {
        match track.pull().unwrap() {
            Pull::Frame(f) => out.push(f),
            Pull::End => return out,
            Pull::Pending => panic!("a finished track is never pending"),
        }
    }
}

/// A finished track of `(start_ms, end_ms, name)`.
pub fn track(
    alphabet: Alphabet,
    options: LipSyncOptions,
    phonemes: &[(i64, i64, &str)],
) -> PhonemeTrackSource {
    PhonemeTrackSource::from_phonemes(
        alphabet,
        options,
        phonemes
            .iter()
            .map(|&(s, e, p)| TimedPhoneme::new(s * 1000, e * 1000, p)),
    )
    .unwrap()
}
