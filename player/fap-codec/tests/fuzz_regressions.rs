//! Every input the fuzz targets (player/fap-codec/fuzz) found a fault with,
//! kept as a test named after what it caught.

use fap_codec::text::{FapFileReader, TextErrorKind};

/// fap_text, crash-050ecb9f: a header whose name holds control characters (0x1F, NULs, a bare CR)
/// was read, and then the writer refused the name. The reader now refuses
/// control characters in the name, with the column.
#[test]
fn fuzz_fap_text_control_characters_in_the_header_name() {
    let input: &[u8] = b"2.0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1 1 1 1 0 0 \xff\x1f0 01\x00\x00\r.fap 25 1\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 \n0 0 0  0  \n";
    let e = FapFileReader::new(input)
        .err()
        .expect("a name with control characters is refused");
    assert!(matches!(e.kind, TextErrorKind::BadHeader { .. }), "{e}");
    assert_eq!(e.line, 1);
    assert!(input[e.column as usize - 1].is_ascii_control());
}

/// fba_round_trip, crash-a4a19c3c (input `00 00 00 06 04 d9`): frames whose
/// viseme and expression fields were set while their mask did not carry
/// FAP 1 and 2 came back with those fields at their defaults. That is the
/// codec's meaning (a stream carries only masked FAPs); the harness now sets
/// them only when masked, and this test pins the meaning down.
#[test]
fn fuzz_fba_round_trip_unmasked_high_level_fields_are_not_carried() {
    use fap_codec::fba::{Encoder, EncoderConfig, decode};
    use mpeg4_fap::{FapFrame, Viseme};
    let frames: Vec<FapFrame> = (0..2)
        .map(|i| FapFrame {
            time_us: i * 40_000,
            viseme: Viseme {
                select1: 4,
                select2: 9,
                blend: 17,
                def: true,
            },
            ..FapFrame::default()
        })
        .collect();
    let bytes = Encoder::new(EncoderConfig {
        fap_quant: 0,
        ..EncoderConfig::default()
    })
    .unwrap()
    .encode(&frames)
    .unwrap();
    let decoded = decode(&bytes).unwrap();
    assert_eq!(decoded.len(), 2);
    for (a, b) in frames.iter().zip(&decoded) {
        assert_eq!((a.time_us, a.mask), (b.time_us, b.mask));
        assert_eq!(b.viseme, Viseme::default());
    }
}
