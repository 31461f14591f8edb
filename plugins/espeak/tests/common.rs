//! Helpers: running a source to its end, the corpus, the plugin library.

use fap_espeak::{EspeakSource, Utterance};
use fap_plugin::{FapFrame, FapSource, Pull};

/// The corpus root (skip or fail by `facekit-test-support`'s rule).
pub use facekit_test_support::corpus::root as corpus;

/// The sentence of `corpus/speech/espeak-ng` (SOURCES.md).
pub const CORPUS_SENTENCE: &str = "He was not an ill disposed young man.";

/// Every frame of `source`, waiting on `Pending`; and how many `Pending`s
/// came before the first frame.
pub fn frames_of(source: &mut dyn FapSource) -> (Vec<FapFrame>, usize) {
    let mut frames = Vec::new();
    let mut pending = 0;
    let started = std::time::Instant::now();
    loop {
        match source.pull().expect("the source plays") {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => {
                if frames.is_empty() {
                    pending += 1;
                }
                assert!(started.elapsed().as_secs() < 60, "the source hangs");
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            Pull::End => return (frames, pending),
        }
    }
}

/// `utterance` spoken to its end: the source (for its events and audio)
/// and its frames.
pub fn speak(utterance: &Utterance) -> (EspeakSource, Vec<FapFrame>) {
    let mut source = EspeakSource::new(utterance).expect("espeak-ng starts");
    let (frames, _) = frames_of(&mut source);
    (source, frames)
}
