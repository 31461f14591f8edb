//! The compact sequence (src/sequence.rs), how a `.fap` text file reaches
//! the page's core: the frames survive it, bad bytes are a located error.

use facekit_web::sequence::{self, SequenceError};
use facekit_web::{Player, WebError};

fn mask(on: &[usize]) -> String {
    (1..=68)
        .map(|f| if on.contains(&f) { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A .fap file with low-level FAPs, a viseme and an expression.
fn fap_text() -> String {
    let m = mask(&[1, 2, 3, 48]);
    let l = mask(&[3]);
    format!(
        "2.1 test 25 4\n{m}\n0 3 7 40 1 2 50 0 0 0 0 120 -200\n{l}\n1 300\n{m}\n2 5 0 0 0 4 63 0 0 1 0 600 1500\n{l}\n3 -75.5\n"
    )
}

#[test]
fn a_fap_file_through_the_compact_sequence_plays_as_the_file_does() {
    let text = fap_text();
    let (info, frames) = facekit_web::fap_text(text.as_bytes(), "face.fap").unwrap();
    let bytes = sequence::write(&info, &frames);
    let (info2, frames2) = sequence::read(&bytes).unwrap();
    assert_eq!(info2, info);
    assert_eq!(frames2, frames);
    let mut direct = Player::demo();
    direct.load_fap(text.as_bytes(), "face.fap").unwrap();
    let mut compact = Player::demo();
    compact.load_stream(&bytes, "ignored").unwrap();
    assert_eq!(compact.frame_count(), direct.frame_count());
    assert!((compact.duration_s() - direct.duration_s()).abs() < 1e-12);
    for t in [0.0, 0.03, 0.05, 0.1, 0.15] {
        assert_eq!(compact.sequence_state(t), direct.sequence_state(t), "{t} s");
    }
}

#[test]
fn a_bad_compact_sequence_is_a_located_error_not_a_panic_or_a_huge_allocation() {
    let text = fap_text();
    let (info, frames) = facekit_web::fap_text(text.as_bytes(), "face.fap").unwrap();
    let good = sequence::write(&info, &frames);
    // Cut anywhere: an error naming a byte, never a panic.
    for n in 0..good.len() {
        let e = sequence::read(&good[..n]).unwrap_err();
        assert!(
            matches!(
                e,
                SequenceError::Magic
                    | SequenceError::Truncated { .. }
                    | SequenceError::Invalid { .. }
            ),
            "{n}: {e}"
        );
    }
    // "FKS1", the rate, the duration (declared: 4 frames); then the count.
    const COUNT_AT: usize = 4 + 8 + 1 + 8;
    // A frame count of 2^32 - 1 allocates nothing: beyond the bytes left.
    let mut huge = good[..COUNT_AT].to_vec();
    huge.extend(u32::MAX.to_le_bytes());
    assert!(matches!(sequence::read(&huge), Err(SequenceError::TooLong)));
    let mut many = good[..COUNT_AT].to_vec();
    many.extend(50_000u32.to_le_bytes());
    let e = sequence::read(&many).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("stream.fks: the data ends at byte {COUNT_AT}, inside the frames")
    );
    // A non-finite FAP value, bits beyond FAP 68, a viseme out of range,
    // bytes after the end: each named at its byte.
    // The first frame: its time and mask, then its values.
    let first_value = COUNT_AT + 4 + 8 + 16;
    let mut nan = good.clone();
    nan[first_value..first_value + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(
        sequence::read(&nan)
            .unwrap_err()
            .to_string()
            .contains(&format!("byte {first_value}: a FAP value is not finite"))
    );
    let mut mask = good.clone();
    mask[first_value - 1] = 0x80;
    assert!(
        sequence::read(&mask)
            .unwrap_err()
            .to_string()
            .contains("FAPs 1..=68")
    );
    let mut viseme = good.clone();
    // The first frame has 4 values; its viseme follows them.
    viseme[first_value + 16] = 15;
    assert!(
        sequence::read(&viseme)
            .unwrap_err()
            .to_string()
            .contains("selects 0..=14")
    );
    let mut long = good.clone();
    long.push(0);
    assert!(
        sequence::read(&long)
            .unwrap_err()
            .to_string()
            .contains("the end of the sequence")
    );
    // Through the player: a typed error, and the sequence before stays.
    let mut p = Player::demo();
    let before = p.frame_count();
    let err = p.load_stream(&nan, "x").unwrap_err();
    assert!(matches!(err, WebError::Sequence(_)), "{err}");
    assert_eq!(p.frame_count(), before);
}
