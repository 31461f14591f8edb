//! Phone forced alignment.

use crate::common::*;

/// The recogniser is the engine that made `phones_forced.txt`, fed the same
/// way (blocks of 2048 samples, `pocketsphinx_continuous -infile`): on this
/// clip it gave the same 25 phones at the same frames (0 ms on every
/// onset). The test allows one frame (10 ms) per onset and asserts that
/// at least 90% are exact.
#[test]
fn librivox_alignment_reproduces_the_reference() {
    let test = "librivox_alignment_reproduces_the_reference";
    let (Some(pcm), Some(reference)) = (
        librivox(test),
        reference(test, "librivox_0880.phones_forced.txt"),
    ) else {
        return;
    };
    let ours = recogniser().align(&pcm, LIBRIVOX_TEXT).expect("aligns");
    let errors = onset_errors(&ours, &reference);
    assert_eq!(errors.len(), 25, "25 phones: {ours:?}");
    assert!(
        errors.iter().all(|&e| e <= 10),
        "every onset within one frame: {errors:?}"
    );
    let exact = errors.iter().filter(|&&e| e == 0).count();
    assert!(
        exact * 10 >= errors.len() * 9,
        "at least 90% exact: {errors:?}"
    );
    // Silence before and after, where the speaker is silent.
    assert!(ours.first().unwrap().is_silence() && ours.last().unwrap().is_silence());
    assert!(
        ours.windows(2)
            .all(|w| w[0].end_ms <= w[1].start_ms || w[0].end_ms == w[1].start_ms)
    );
    assert!(
        ours.iter()
            .all(|p| p.start_ms < p.end_ms && p.end_ms <= 2990),
        "{ours:?}"
    );
}

/// "was" and "an" have two pronunciations in CMUdict; the grammar offers
/// both and the audio picks the reduced ones (W AH Z, AH N), as the
/// reference's word alignment (`was(2)`, `an(2)`) did.
#[test]
fn alternative_pronunciations_are_chosen_by_the_audio() {
    let test = "alternative_pronunciations_are_chosen_by_the_audio";
    let Some(pcm) = librivox(test) else { return };
    let ours = recogniser()
        .align(&pcm, "He was not an ill-disposed young man.")
        .expect("aligns");
    let names: Vec<&str> = speech(&ours).iter().map(|p| p.name.as_str()).collect();
    assert_eq!(&names[..8], ["HH", "IY", "W", "AH", "Z", "N", "AA", "T"]);
    assert_eq!(&names[8..10], ["AH", "N"]);
}

/// Each thread its own recogniser, both at once: the lock keeps SphinxBase's
/// global state consistent and both get the same alignment.
#[test]
fn two_threads_align_at_once() {
    let test = "two_threads_align_at_once";
    let Some(pcm) = librivox(test) else { return };
    let pcm = std::sync::Arc::new(pcm);
    let runs: Vec<_> = (0..2)
        .map(|_| {
            let pcm = pcm.clone();
            std::thread::spawn(move || recogniser().align(&pcm, LIBRIVOX_TEXT).expect("aligns"))
        })
        .collect();
    let results: Vec<_> = runs
        .into_iter()
        .map(|h| h.join().expect("no panic"))
        .collect();
    assert_eq!(results[0], results[1]);
    assert_eq!(speech(&results[0]).len(), 25);
}

/// One recogniser, many utterances: the decoder is reused and a later
/// alignment does not depend on an earlier one (another transcript, then
/// the first again).
#[test]
fn a_recogniser_is_reusable() {
    let test = "a_recogniser_is_reusable";
    let Some(pcm) = librivox(test) else { return };
    let mut r = recogniser();
    let first = r.align(&pcm, LIBRIVOX_TEXT).expect("aligns");
    let half = &pcm[..pcm.len() / 2];
    let other = r.align(half, "he was not").expect("aligns the first words");
    assert_eq!(speech(&other).len(), 8, "{other:?}");
    assert_eq!(r.align(&pcm, LIBRIVOX_TEXT).expect("aligns again"), first);
}
