//! Helpers: the corpus clip, its reference outputs, onset errors.

use std::path::PathBuf;

use fap_pocketsphinx::{Models, Recogniser, TimedPhone};

/// The corpus root (skip or fail by `facekit-test-support`'s rule).
pub fn corpus(test: &str) -> Option<PathBuf> {
    facekit_test_support::corpus::root(test)
}

/// The transcript of `librivox_0880.wav` (its `.transcription.txt`).
pub const LIBRIVOX_TEXT: &str = "he was not an ill disposed young man";

/// The 16-bit samples of a canonical 16 kHz mono PCM WAV file.
pub fn wav_16k_mono(bytes: &[u8]) -> Vec<i16> {
    assert_eq!(&bytes[0..4], b"RIFF");
    assert_eq!(&bytes[8..12], b"WAVE");
    let mut at = 12;
    let mut format = None;
    while at + 8 <= bytes.len() {
        let id = &bytes[at..at + 4];
        let len = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().unwrap()) as usize;
        let body = &bytes[at + 8..(at + 8 + len).min(bytes.len())];
        if id == b"fmt " {
            let channels = u16::from_le_bytes([body[2], body[3]]);
            let rate = u32::from_le_bytes(body[4..8].try_into().unwrap());
            let bits = u16::from_le_bytes([body[14], body[15]]);
            format = Some((channels, rate, bits));
        } else if id == b"data" {
            assert_eq!(format, Some((1, 16_000, 16)), "a 16 kHz mono 16-bit WAV");
            return body
                .chunks_exact(2)
                .map(|c| i16::from_le_bytes([c[0], c[1]]))
                .collect();
        }
        at += 8 + len + (len & 1);
    }
    panic!("no data chunk");
}

/// The LibriVox clip's samples, `None` when the corpus is skipped.
pub fn librivox(test: &str) -> Option<Vec<i16>> {
    let root = corpus(test)?;
    let bytes = facekit_test_support::corpus::read(&root, "speech/pocketsphinx/librivox_0880.wav");
    Some(wav_16k_mono(&bytes))
}

/// A reference `-time yes` file of the corpus as phones (its hypothesis
/// line skipped; `hh_` -> `HH`, `<sil>` -> `SIL`; end = printed end + 10 ms).
pub fn reference(test: &str, name: &str) -> Option<Vec<TimedPhone>> {
    let root = corpus(test)?;
    let text = String::from_utf8(facekit_test_support::corpus::read(
        &root,
        &format!("speech/pocketsphinx/{name}"),
    ))
    .unwrap();
    let ms = |s: &str| (s.parse::<f64>().unwrap() * 1000.0).round() as u32;
    Some(
        text.lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                let base = f[0].trim_end_matches('_');
                let name = if base.starts_with('<') {
                    "SIL".to_owned()
                } else {
                    base.to_uppercase()
                };
                TimedPhone {
                    start_ms: ms(f[1]),
                    end_ms: ms(f[2]) + 10,
                    name,
                }
            })
            .collect(),
    )
}

/// A recogniser over Debian's models (which `scripts/install-test-deps`
/// installs: the test fails without them).
pub fn recogniser() -> Recogniser {
    Recogniser::new(Models::debian()).expect("pocketsphinx-en-us is installed")
}

/// The speech phones (no silence) of a list.
pub fn speech(phones: &[TimedPhone]) -> Vec<&TimedPhone> {
    phones.iter().filter(|p| !p.is_silence()).collect()
}

/// |onset difference| in ms of `ours` against `reference`, phone by phone,
/// when both have the same speech phones in the same order.
pub fn onset_errors(ours: &[TimedPhone], reference: &[TimedPhone]) -> Vec<u32> {
    let (a, b) = (speech(ours), speech(reference));
    let names = |v: &[&TimedPhone]| v.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b), "the same phones in the same order");
    a.iter()
        .zip(&b)
        .map(|(x, y)| x.start_ms.abs_diff(y.start_ms))
        .collect()
}
