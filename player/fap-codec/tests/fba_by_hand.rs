//! Two small FBA streams whose every bit is worked out by hand from the
//! bitstream syntax (`reference/mpeg4-fba.md` §5, the `fba` module docs):
//! start codes, the plane header fields, the group masks, `fap_quant`, the
//! quantised values, and the arithmetic-coded segments (H.263 Annex E SAC,
//! §5.3), so the encoder is checked against the description, not against
//! itself (the pinned corpus hashes only catch change).
//!
//! The arithmetic coder, as §5.3 and `arith.rs` give it: 16-bit registers,
//! `low = 0, high = 65535` at a segment's start; coding the symbol with
//! cumulative counts `[lo, hi)` of `total` sets `r = high - low + 1`,
//! `high = low + r*hi/total - 1`, `low = low + r*lo/total` (integer
//! division), then renormalises: while `high < Q2` emit 0; while
//! `low >= Q2` emit 1 and subtract Q2; while `Q1 <= low`, `high < Q3` count
//! an opposite bit and subtract Q1; each time doubling (`low <<= 1`,
//! `high = 2*high + 1`). An emitted bit is followed by the pending opposite
//! bits, inverted. The flush counts one more opposite bit and emits
//! `low >= Q1`. (Q1 = 16384, Q2 = 32768, Q3 = 49152.)
//! Models are uniform at an intra frame, so intra value `s` of `n` symbols
//! (symbol k stands for k + range minimum) has `lo = n - s - 1`,
//! `hi = n - s`, `total = n` (`cumul[j] = n - j`); a fresh predicted model
//! codes the same way.

use fap_codec::fba::{Encoder, EncoderConfig, decode};
use mpeg4_fap::FapFrame;

/// 25 fps, `fap_quant` 1, time codes, and the default predicted ranges
/// (no fitted ranges, so no range block is sent).
fn encoder() -> Encoder {
    Encoder::new(EncoderConfig {
        fap_quant: 1,
        fps: 25.0,
        intra_period: 256,
        time_codes: true,
        fit_ranges: false,
        stable_selects: false,
        skip_within: None,
    })
    .unwrap()
}

/// Packs `(field, bits)` pairs (`'0'`/`'1'`, spaces ignored) into bytes;
/// they must fill whole bytes.
fn pack(fields: &[(&str, &str)]) -> Vec<u8> {
    let bits: Vec<bool> = fields
        .iter()
        .flat_map(|(name, b)| {
            assert!(
                b.chars().all(|c| matches!(c, '0' | '1' | ' ')),
                "{name}: {b}"
            );
            b.chars().filter(|&c| c != ' ').map(|c| c == '1')
        })
        .collect();
    assert_eq!(bits.len() % 8, 0, "{} bits do not fill bytes", bits.len());
    // No run of 22 zeros in the payload, so no stuffed 1 (bits.rs) is due.
    let mut run = 0;
    for &b in &bits {
        run = if b { 0 } else { run + 1 };
        assert!(run < 22, "a zero run this derivation does not stuff");
    }
    bits.chunks(8)
        .map(|c| c.iter().fold(0u8, |acc, &b| (acc << 1) | u8::from(b)))
        .collect()
}

/// The intra plane header of these streams up to the mask types: frame 0
/// at 0 s, 25 fps, fap_quant 1.
const INTRA_HEADER: &[(&str, &str)] = &[
    ("is_intra", "1"),
    ("fba_object_mask: FAPs", "01"),
    ("is_frame_rate", "1"),
    ("frame_rate 25", "00011001"),
    ("seconds (sixteenths) 0", "0000"),
    ("frequency_offset", "0"),
    // The frame is at 0 s, a whole second, so the time code keeps it on
    // the grid and is sent: 00:00:00.
    ("is_time_code", "1"),
    ("hours", "00000"),
    ("minutes", "000000"),
    ("marker", "1"),
    ("seconds", "000000"),
    // A frame with a time code is `skip` periods after it: 0.
    ("skip_frames", "0"),
    ("fap_quant 1", "00001"),
];

/// Groups 3..=10 carry nothing: marker 1, fap_mask_type 00 each.
const EMPTY_GROUPS_3_TO_10: &[(&str, &str)] = &[
    ("group 3", "1 00"),
    ("group 4", "1 00"),
    ("group 5", "1 00"),
    ("group 6", "1 00"),
    ("group 7", "1 00"),
    ("group 8", "1 00"),
    ("group 9", "1 00"),
    ("group 10", "1 00"),
];

/// After the masks: gender 0, coding type 0 (predictive), and the four
/// is_{i,p}_new_{max,min} flags 0: every value fits its default range.
const INTRA_TAIL: &[(&str, &str)] = &[
    ("fba_suggested_gender", "0"),
    ("fba_object_coding_type: predictive", "0"),
    (
        "is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min",
        "0000",
    ),
];

fn stream(payload: Vec<(&str, &str)>) -> Vec<u8> {
    let mut bytes = vec![0x00, 0x00, 0x01, 0xBA]; // fba_object_start_code
    bytes.extend([0x00, 0x00, 0x01, 0xBB]); // fba_object_plane_start_code (byte-aligned)
    bytes.extend(pack(&payload));
    bytes.extend([0x00, 0x00, 0x01, 0xB1]); // visual_object_sequence_end_code
    bytes
}

/// One intra frame with open_jaw (FAP 3) = 400 and lower_t_midlip (FAP 4)
/// = -60 FAPU.
#[test]
fn an_intra_frame_with_two_faps_is_coded_as_the_syntax_says() {
    let mut f = FapFrame::default();
    f.set(3, 400.0).unwrap();
    f.set(4, -60.0).unwrap();

    // Quantised values (§5.3, quant(x, s) = sign(x) (|x| + s/2) / s):
    // - FAP 3: QP 4, step 4 × fap_quant 1 = 4: q = (400 + 2) / 4 = 100.
    //   Unidirectional, intra default +1080 -> range value 18 (18 × 60 =
    //   1080, §5.4), minimum 0: alphabet 0..=1080, n = 1081, s = 100.
    // - FAP 4: QP 2, step 2: q = -((60 + 1) / 2) = -30. Bidirectional,
    //   ±600 -> value 10: alphabet -600..=600, n = 1201, s = -30 + 600 = 570.
    //
    // The low-level segment, FAP 3 then FAP 4:
    // FAP 3: lo = 980, hi = 981, total 1081; r = 65536:
    //   high = 65536*981/1081 - 1 = 59473 - 1 = 59472,
    //   low = 65536*980/1081 = 59412.
    //   low >= Q2: 1 (26644, 26704 -> 53288, 53409); 1 (20520, 20641 ->
    //   41040, 41283); 1 (8272, 8515 -> 16544, 17031); high < Q2: 0 (33088,
    //   34063); low >= Q2: 1 (320, 1295 -> 640, 2591); then 0 0 0 0 (1280,
    //   5183; 2560, 10367; 5120, 20735; 10240, 41471); low < Q1: stop.
    //   Bits 1 1 1 0 1 0 0 0 0.
    // FAP 4: lo = 630, hi = 631, total 1201; r = 41471 - 10240 + 1 = 31232:
    //   high = 10240 + 31232*631/1201 - 1 = 10240 + 16409 - 1 = 26648,
    //   low = 10240 + 31232*630/1201 = 10240 + 16383 = 26623.
    //   high < Q2: 0 (53246, 53297); low >= Q2: 1 (20478, 20529 -> 40956,
    //   41059); 1 (8188, 8291 -> 16376, 16583); high < Q2: 0 (32752, 33167);
    //   then six opposite bits (Q1 <= low, high < Q3): (32736, 33567),
    //   (32704, 34367), (32640, 35967), (32512, 39167), (32256, 45567),
    //   (31744, 58367); high >= Q3: stop. Bits 0 1 1 0, 6 pending.
    // Flush: 7 pending, low = 31744 >= Q1: 1 then seven 0s.
    let payload: Vec<(&str, &str)> = [
        INTRA_HEADER,
        &[
            ("group 1 (viseme, expression): none", "1 00"),
            (
                "group 2: mask follows, FAPs 3 and 4 of 3..=18",
                "1 01 1100000000000000",
            ),
        ],
        EMPTY_GROUPS_3_TO_10,
        INTRA_TAIL,
        &[
            ("FAP 3 = 100 of 1081", "111010000"),
            ("FAP 4 = 570 of 1201", "0110"),
            ("flush", "1 0000000"),
            // 115 bits so far: next_start_code() stuffs 0 then 1s to the byte.
            ("next_start_code", "0 1111"),
        ],
    ]
    .concat();
    let expected = stream(payload);

    let bytes = encoder().encode(std::slice::from_ref(&f)).unwrap();
    assert_eq!(
        hex(&bytes),
        hex(&expected),
        "the encoder's bytes against the hand derivation"
    );

    // And it decodes to the reconstruction: q × step.
    let decoded = decode(&expected).unwrap();
    assert_eq!(decoded.len(), 1);
    assert_eq!(decoded[0].time_us, 0);
    assert_eq!(decoded[0].mask.iter().collect::<Vec<_>>(), [3, 4]);
    assert_eq!(decoded[0].values[2], 400.0);
    assert_eq!(decoded[0].values[3], -60.0);
}

/// An intra frame (open_jaw 400 at 0 s) and a predicted one (open_jaw 440
/// at 40 ms, the next frame at 25 fps).
#[test]
fn an_intra_and_a_predicted_frame_are_coded_as_the_syntax_says() {
    let frame = |time_us, v| {
        let mut f = FapFrame {
            time_us,
            ..FapFrame::default()
        };
        f.set(3, v).unwrap();
        f
    };
    let frames = [frame(0, 400.0), frame(40_000, 440.0)];

    // The intra frame: as above with FAP 3 alone (s = 100 of 1081, the
    // same first symbol, so the same bits 1 1 1 0 1 0 0 0 0 and state
    // low = 10240, high = 41471); flush: 1 pending, low < Q1: 0 then 1.
    //
    // The predicted plane follows at once (no start code, no alignment):
    // is_intra 0, mask 01, and skip_frames 0 (the frame is the next one
    // on the 25 fps grid: index 1 = 0 + skip + 1).
    // Its value: d = 440 - 400 = 40, q = (40 + 2) / 4 = 10. Predicted
    // default ±360 -> value 6: alphabet -360..=360, n = 721, a fresh
    // (uniform) model: s = 10 + 360 = 370, lo = 350, hi = 351, total 721.
    //   high = 65536*351/721 - 1 = 31904 - 1 = 31903,
    //   low = 65536*350/721 = 31813.
    //   high < Q2: 0 (63626, 63807); low >= Q2: 1 (30858, 31039 -> 61716,
    //   62079); 1 (57896, 58623); 1 (50256, 51711); 1 (34976, 37887);
    //   1 (2208, 5119 -> 4416, 10239); high < Q2: 0 (8832, 20479); 0
    //   (17664, 40959); one opposite bit (2560, 49151); stop.
    //   Bits 0 1 1 1 1 1 0 0, 1 pending.
    // Flush: 2 pending, low = 2560 < Q1: 0 then 1 1.
    let payload: Vec<(&str, &str)> = [
        INTRA_HEADER,
        &[
            ("group 1: none", "1 00"),
            ("group 2: mask follows, FAP 3", "1 01 1000000000000000"),
        ],
        EMPTY_GROUPS_3_TO_10,
        INTRA_TAIL,
        &[
            ("FAP 3 = 100 of 1081", "111010000"),
            ("flush", "0 1"),
            ("is_intra", "0"),
            ("fba_object_mask: FAPs", "01"),
            ("skip_frames", "0"),
            ("FAP 3 difference 10 = 370 of 721", "01111100"),
            ("flush", "0 11"),
            // 120 bits: byte-aligned, so no next_start_code() stuffing
            // before the end code.
        ],
    ]
    .concat();
    let expected = stream(payload);

    let encoded = encoder().encode_full(&frames).unwrap();
    assert_eq!((encoded.intra_frames, encoded.predicted_frames), (1, 1));
    assert_eq!(
        hex(&encoded.bytes),
        hex(&expected),
        "the encoder's bytes against the hand derivation"
    );

    let decoded = decode(&expected).unwrap();
    let got: Vec<(i64, f32)> = decoded.iter().map(|f| (f.time_us, f.values[2])).collect();
    assert_eq!(got, [(0, 400.0), (40_000, 440.0)]);
    assert!(decoded.iter().all(|f| f.mask.iter().eq([3])));
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x} ")).collect()
}
