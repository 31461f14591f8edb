//! The FBA bitstream: exact round trips, lossless mode, the corpus, and
//! damaged streams.

use fap_codec::fba::{
    CodecSummary, Decoder, EncodeError, Encoder, EncoderConfig, FbaErrorKind, decode,
};
use fap_codec::text::read_fap_file;
use mpeg4_fap::{Expression, FapFrame, FapMask, Viseme};
use proptest::prelude::*;

use crate::common::{corpus, fap_files, proptest_config};

fn encoder(fap_quant: u8, fps: f64) -> Encoder {
    Encoder::new(EncoderConfig {
        fap_quant,
        fps,
        ..EncoderConfig::default()
    })
    .unwrap()
}

fn frames_at(fps: f64, n: usize, f: impl Fn(usize) -> FapFrame) -> Vec<FapFrame> {
    (0..n)
        .map(|i| FapFrame {
            time_us: (i as f64 * 1e6 / fps).round() as i64,
            ..f(i)
        })
        .collect()
}

fn jaw_and_brows(i: usize) -> FapFrame {
    let mut f = FapFrame::default();
    let t = i as f32 / 10.0;
    f.set(3, (200.0 * t.sin().abs()).round()).unwrap();
    f.set(31, (80.0 * (t * 0.7).cos()).round()).unwrap();
    f.set(32, (80.0 * (t * 0.7).cos()).round()).unwrap();
    f.set(48, (3000.0 * (t * 0.3).sin()).round()).unwrap();
    f
}

#[test]
fn decode_gives_the_encoders_reconstruction_exactly() {
    let frames = frames_at(25.0, 300, jaw_and_brows);
    for q in [1, 2, 4, 8, 16, 31] {
        let enc = encoder(q, 25.0).encode_full(&frames).unwrap();
        let dec = decode(&enc.bytes).unwrap();
        assert_eq!(dec, enc.reconstruction, "fap_quant {q}");
        assert_eq!(dec.len(), frames.len());
        // The error stays within a quantiser step of each FAP.
        for (a, b) in frames.iter().zip(&dec) {
            assert_eq!(a.time_us, b.time_us);
            for fap in a.mask.iter() {
                let s = f32::from(mpeg4_fap::fap::FAPS[fap - 1].qp) * f32::from(q);
                assert!(
                    (a.values[fap - 1] - b.values[fap - 1]).abs() <= s / 2.0 + 0.5,
                    "FAP {fap} at q {q}"
                );
            }
        }
    }
}

#[test]
fn fap_quant_0_is_lossless() {
    let frames = frames_at(25.0, 120, jaw_and_brows);
    let bytes = encoder(0, 25.0).encode(&frames).unwrap();
    assert_eq!(decode(&bytes).unwrap(), frames);
}

#[test]
fn high_level_faps_round_trip() {
    let frames = frames_at(30.0, 60, |i| {
        let mut f = FapFrame {
            mask: FapMask(0b11),
            viseme: Viseme {
                select1: (i % 15) as u8,
                select2: ((i / 3) % 15) as u8,
                blend: (i * 7 % 64) as u8,
                def: i % 5 == 0,
            },
            expression: Expression {
                select1: (i % 7) as u8,
                intensity1: (i * 5 % 64) as u8,
                select2: ((i + 3) % 7) as u8,
                intensity2: 63,
                init_face: i == 0,
                def: i % 2 == 1,
            },
            ..FapFrame::default()
        };
        f.set(3, 10.0 * i as f32).unwrap();
        f
    });
    let bytes = encoder(0, 30.0).encode(&frames).unwrap();
    assert_eq!(decode(&bytes).unwrap(), frames, "lossless");
    let enc = encoder(8, 30.0).encode_full(&frames).unwrap();
    let dec = decode(&enc.bytes).unwrap();
    assert_eq!(dec, enc.reconstruction);
    for (a, b) in frames.iter().zip(&dec) {
        assert_eq!(
            (a.viseme.select1, a.viseme.select2),
            (b.viseme.select1, b.viseme.select2)
        );
        assert!(a.viseme.blend.abs_diff(b.viseme.blend) <= 4);
        assert_eq!(a.viseme.def, b.viseme.def);
        assert_eq!(a.expression.def, b.expression.def);
    }
}

#[test]
fn skipped_frames_mask_changes_and_time_codes() {
    // Frames from 1 with gaps of up to 40 periods, a mask that changes.
    let mut n = 1u64;
    let frames: Vec<FapFrame> = (0..80)
        .map(|i| {
            let mut f = FapFrame::default();
            f.set(19, (i * 13 % 700) as f32).unwrap();
            if i >= 40 {
                f.set(20, -((i * 7 % 300) as f32)).unwrap();
            }
            f.time_us = (n as f64 * 1e6 / 12.5) as i64;
            n += 1 + (i as u64 * 7 % 41) * u64::from(i % 9 == 0);
            f
        })
        .collect();
    for time_codes in [false, true] {
        let enc = Encoder::new(EncoderConfig {
            fap_quant: 0,
            fps: 12.5,
            time_codes,
            intra_period: 16,
            ..EncoderConfig::default()
        })
        .unwrap()
        .encode_full(&frames)
        .unwrap();
        assert!(enc.intra_frames >= 6, "{} intra frames", enc.intra_frames);
        let dec = decode(&enc.bytes).unwrap();
        assert_eq!(dec, frames, "time codes {time_codes}");
    }
}

#[test]
fn ntsc_frame_rate_and_the_decoder_reports_it() {
    let fps = 30_000.0 / 1001.0;
    let frames = frames_at(fps, 50, jaw_and_brows);
    let bytes = encoder(2, fps).encode(&frames).unwrap();
    let mut d = Decoder::new(&bytes[..]).unwrap();
    let first = d.next_frame().unwrap().unwrap();
    assert_eq!(first.time_us, 0);
    let p = d.params().unwrap();
    assert!((p.fps - fps).abs() < 1e-9);
    assert_eq!((p.fps_num, p.fps_den), (30_000, 1001));
    assert_eq!(p.fap_quant, 2);
    let rest: Vec<_> = d.map(Result::unwrap).collect();
    assert_eq!(rest.len(), 49);
    for (a, b) in frames[1..].iter().zip(&rest) {
        assert!((a.time_us - b.time_us).abs() <= 1);
    }
}

#[test]
fn the_encoder_rejects_what_it_cannot_code() {
    let e = encoder(1, 25.0);
    let mut f = FapFrame::default();
    f.set(3, 7441.0).unwrap();
    assert!(matches!(
        e.encode(&[f]),
        Err(EncodeError::BadFrame { index: 0, .. })
    ));
    let mut f = FapFrame::default();
    f.set(3, f32::NAN).unwrap();
    assert!(matches!(e.encode(&[f]), Err(EncodeError::BadFrame { .. })));
    let a = FapFrame {
        time_us: 40_000,
        ..FapFrame::default()
    };
    let b = FapFrame {
        time_us: 45_000,
        ..FapFrame::default()
    };
    assert!(matches!(
        e.encode(&[a, b]),
        Err(EncodeError::FrameOrder { index: 1, .. })
    ));
    assert!(
        Encoder::new(EncoderConfig {
            fap_quant: 32,
            ..EncoderConfig::default()
        })
        .is_err()
    );
    assert!(
        Encoder::new(EncoderConfig {
            fps: 0.0,
            ..EncoderConfig::default()
        })
        .is_err()
    );
    // An empty stream is a valid stream.
    assert_eq!(decode(&e.encode(&[]).unwrap()).unwrap(), vec![]);
}

#[test]
fn corpus_every_fap_file_round_trips_at_every_fap_quant() {
    let Some(dir) = corpus("corpus_every_fap_file_round_trips") else {
        return;
    };
    let mut checked = 0;
    for path in fap_files(&dir) {
        let (h, frames) = read_fap_file(&path).unwrap();
        for q in [0u8, 1, 4, 31] {
            let enc = encoder(q, h.fps).encode_full(&frames).unwrap();
            let dec = decode(&enc.bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(dec, enc.reconstruction, "{} at {q}", path.display());
            if q == 0 {
                assert_eq!(dec, frames, "{} lossless", path.display());
            }
            let s = CodecSummary::compare(&frames, &dec, enc.bytes.len(), h.fps);
            assert_eq!(s.frames, frames.len());
            if q == 0 {
                assert_eq!(s.max_error, 0.0);
            }
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} corpus files");
}

#[test]
fn corpus_xface_rate_is_in_the_papers_range() {
    let Some(dir) = corpus("corpus_xface_rate") else {
        return;
    };
    let (h, frames) = read_fap_file(dir.join("fap/xface/anger.fap")).unwrap();
    let bytes = encoder(1, h.fps).encode(&frames).unwrap();
    let s = CodecSummary::compare(&frames, &decode(&bytes).unwrap(), bytes.len(), h.fps);
    // Pandzic 2002 Table 1: 2-6 kbit/s for low-level FAP streams; an
    // adaptive coder on 48 smooth FAPs must do no worse than 8.
    assert!(s.bitrate_kbps < 8.0, "{s:?}");
    // Each FAP within half its quantiser step (170 AU for the head: Xface's
    // small head angles quantise to 0 at fap_quant 1).
    assert!(s.max_error <= 85.0, "{s:?}");
}

fn damaged_streams(bytes: &[u8]) -> impl Iterator<Item = Vec<u8>> + '_ {
    let cuts = (0..bytes.len()).map(move |n| bytes[..n].to_vec());
    let flips = (0..bytes.len() * 8).step_by(3).map(move |bit| {
        let mut b = bytes.to_vec();
        b[bit / 8] ^= 0x80 >> (bit % 8);
        b
    });
    cuts.chain(flips)
}

#[test]
fn truncated_and_bit_flipped_streams_end_in_errors_not_panics() {
    let frames = frames_at(25.0, 40, jaw_and_brows);
    let bytes = encoder(2, 25.0).encode(&frames).unwrap();
    let mut errors = 0;
    for (i, damaged) in damaged_streams(&bytes).enumerate() {
        let Ok(d) = Decoder::new(&damaged[..]) else {
            errors += 1;
            continue;
        };
        let mut n = 0;
        for r in d {
            n += 1;
            assert!(n <= 2 * damaged.len() + 1, "stream {i} does not end");
            if r.is_err() {
                errors += 1;
                break;
            }
        }
        if i < bytes.len() {
            // Every cut stream lacks its end code: an error, always.
            assert!(errors > 0);
        }
    }
    assert!(errors >= bytes.len(), "{errors} errors");
}

#[test]
fn a_cut_stream_gives_its_whole_frames_then_says_where() {
    let frames = frames_at(25.0, 40, jaw_and_brows);
    let bytes = encoder(2, 25.0).encode(&frames).unwrap();
    let cut = &bytes[..bytes.len() / 2];
    let mut d = Decoder::new(cut).unwrap();
    let mut good = Vec::new();
    let err = loop {
        match d.next_frame() {
            Ok(Some(f)) => good.push(f),
            Ok(None) => panic!("a cut stream decoded to its end"),
            Err(e) => break e,
        }
    };
    assert!(!good.is_empty() && good.len() < frames.len());
    assert_eq!(good, decode(&bytes).unwrap()[..good.len()].to_vec());
    assert!(
        matches!(
            err.kind,
            FbaErrorKind::Truncated(_) | FbaErrorKind::NoEndCode
        ),
        "{err}"
    );
    assert_eq!(err.frame, good.len() as u64);
    assert!(
        err.to_string()
            .starts_with(&format!("FBA stream, frame {}", good.len()))
    );
}

#[test]
fn resync_goes_on_at_the_next_intra_frame() {
    let frames = frames_at(25.0, 100, jaw_and_brows);
    let enc = Encoder::new(EncoderConfig {
        intra_period: 25,
        ..EncoderConfig::default()
    })
    .unwrap()
    .encode_full(&frames)
    .unwrap();
    let mut bytes = enc.bytes.clone();
    let mid = bytes.len() / 3;
    bytes[mid] ^= 0xFF;
    bytes[mid + 1] ^= 0xFF;
    let mut d = Decoder::new(&bytes[..]).unwrap();
    let mut decoded = Vec::new();
    let mut resyncs = 0;
    loop {
        match d.next_frame() {
            Ok(Some(f)) => decoded.push(f),
            Ok(None) => break,
            Err(_) => {
                resyncs += 1;
                assert!(resyncs < 10);
                if !d.resync() {
                    break;
                }
            }
        }
    }
    // The last intra period decodes as it was encoded.
    let tail = &enc.reconstruction[75..];
    assert!(
        decoded.ends_with(tail),
        "resynced {resyncs} times, {} frames",
        decoded.len()
    );
}

#[test]
fn decoder_rejects_streams_that_are_not_fba() {
    assert!(matches!(
        Decoder::new(&b""[..]).err().unwrap().kind,
        FbaErrorKind::NoObjectStart
    ));
    assert!(matches!(
        Decoder::new(&b"2.1 x 25 1\n"[..]).err().unwrap().kind,
        FbaErrorKind::NoObjectStart
    ));
    let e = decode(&[0, 0, 1, 0xBA, 0, 0, 1, 0xB6]).unwrap_err();
    assert_eq!(e.kind, FbaErrorKind::UnexpectedStartCode(0xB6));
    let e = decode(&[0, 0, 1, 0xBA]).unwrap_err();
    assert_eq!(e.kind, FbaErrorKind::NoEndCode);
    // A predicted plane first.
    let e = decode(&[0, 0, 1, 0xBA, 0b0010_0000, 0x7F, 0, 0, 1, 0xB1]).unwrap_err();
    assert_eq!(e.kind, FbaErrorKind::PredictedBeforeIntra);
    // BAPs.
    let e = decode(&[0, 0, 1, 0xBA, 0, 0, 1, 0xBB, 0b1110_0000, 0, 0, 0x80]).unwrap_err();
    assert!(matches!(e.kind, FbaErrorKind::Unsupported(_)), "{e}");
}

pub(crate) fn arb_frames() -> impl Strategy<Value = (Vec<FapFrame>, f64)> {
    let frame = (
        any::<u128>(),
        proptest::collection::vec(-1860i32..=1860, 68),
        (0u8..=14, 0u8..=14, 0u8..=63, any::<bool>()),
        (
            0u8..=6,
            0u8..=63,
            0u8..=6,
            0u8..=63,
            any::<bool>(),
            any::<bool>(),
        ),
        0u64..4,
    );
    (
        proptest::collection::vec(frame, 1..40),
        prop_oneof![Just(25.0), Just(10.0), Just(12.5), Just(30_000.0 / 1001.0)],
        any::<u128>(),
        any::<bool>(),
    )
        .prop_map(|(raw, fps, base_mask, steady)| {
            let mut n = 0u64;
            let frames = raw
                .into_iter()
                .enumerate()
                .map(|(i, (mask, vals, v, e, gap))| {
                    // Often the same mask for a while, sometimes a new one.
                    let mask = if steady || i % 7 != 3 {
                        base_mask
                    } else {
                        mask
                    };
                    let mut f = FapFrame {
                        mask: FapMask(mask & FapMask::ALL.0),
                        time_us: (n as f64 * 1e6 / fps).round() as i64,
                        ..FapFrame::default()
                    };
                    n += 1 + gap;
                    for fap in f.mask.iter().filter(|&k| k >= 3) {
                        let qp = i32::from(mpeg4_fap::fap::FAPS[fap - 1].qp);
                        // Within ±1860 QP, often near the previous value.
                        let v = if steady {
                            vals[fap - 1] / 16
                        } else {
                            vals[fap - 1]
                        };
                        f.values[fap - 1] = (v * qp) as f32;
                    }
                    if f.mask.contains(1) {
                        f.viseme = Viseme {
                            select1: v.0,
                            select2: v.1,
                            blend: v.2,
                            def: v.3,
                        };
                    }
                    if f.mask.contains(2) {
                        f.expression = Expression {
                            select1: e.0,
                            intensity1: e.1,
                            select2: e.2,
                            intensity2: e.3,
                            init_face: e.4,
                            def: e.5,
                        };
                    }
                    f
                })
                .collect();
            (frames, fps)
        })
}

proptest! {
    #![proptest_config(proptest_config("fba", 64))]

    #[test]
    fn encode_decode_is_exact((frames, fps) in arb_frames(), q in prop_oneof![Just(1u8), Just(2), Just(5), Just(16), Just(31)]) {
        let enc = encoder(q, fps).encode_full(&frames).unwrap();
        let dec = decode(&enc.bytes).unwrap();
        prop_assert_eq!(&dec, &enc.reconstruction);
        for (a, b) in frames.iter().zip(&dec) {
            prop_assert_eq!(a.mask, b.mask);
            prop_assert!((a.time_us - b.time_us).abs() <= 1);
            for fap in a.mask.iter().filter(|&k| k >= 3) {
                let s = f64::from(mpeg4_fap::fap::FAPS[fap - 1].qp) * f64::from(q);
                // Half a step, or one step where a value at the edge of the
                // codable range was clamped.
                let err = (f64::from(a.values[fap - 1]) - f64::from(b.values[fap - 1])).abs();
                prop_assert!(err <= s, "FAP {} error {} step {}", fap, err, s);
            }
        }
    }

    #[test]
    fn lossless_mode_is_lossless((frames, fps) in arb_frames()) {
        let bytes = encoder(0, fps).encode(&frames).unwrap();
        let dec = decode(&bytes).unwrap();
        prop_assert_eq!(dec.len(), frames.len());
        for (a, b) in frames.iter().zip(&dec) {
            prop_assert!((a.time_us - b.time_us).abs() <= 1);
            prop_assert_eq!(FapFrame { time_us: 0, ..*a }, FapFrame { time_us: 0, ..*b });
        }
    }

    #[test]
    fn damaged_streams_never_panic(
        (frames, fps) in arb_frames(),
        cut in any::<prop::sample::Index>(),
        flips in proptest::collection::vec(any::<prop::sample::Index>(), 0..4),
    ) {
        let bytes = encoder(1, fps).encode(&frames).unwrap();
        let mut b = bytes[..cut.index(bytes.len()) + 1].to_vec();
        for f in flips {
            let bit = f.index(b.len() * 8);
            b[bit / 8] ^= 0x80 >> (bit % 8);
        }
        if let Ok(d) = Decoder::new(&b[..]) {
            let mut n = 0;
            for r in d {
                n += 1;
                prop_assert!(n <= 2 * b.len() + 1);
                if r.is_err() { break; }
            }
        }
    }
}

#[test]
fn decoder_streams_from_a_reader() {
    let frames = frames_at(25.0, 30, jaw_and_brows);
    let enc = encoder(4, 25.0).encode_full(&frames).unwrap();
    let d = Decoder::from_reader(std::io::Cursor::new(enc.bytes.clone())).unwrap();
    let got: Vec<FapFrame> = d.map(Result::unwrap).collect();
    assert_eq!(got, enc.reconstruction);
    let e = Decoder::from_reader(&b"not fba"[..]).err().unwrap();
    assert_eq!(e.kind, FbaErrorKind::NoObjectStart);
}

/// FNV-1a, 64 bits: a fixed hash (std's hashers may change between
/// releases), so that pinned values stay valid.
fn fnv1a(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= u64::from(b);
        *h = h.wrapping_mul(0x0100_0000_01b3);
    }
}

/// Everything a decoded frame says, in a fixed byte order.
fn hash_frames(frames: &[FapFrame]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    for f in frames {
        fnv1a(&mut h, &f.time_us.to_le_bytes());
        for k in 1..=68 {
            fnv1a(&mut h, &[u8::from(f.mask.contains(k))]);
            fnv1a(&mut h, &f.values[k - 1].to_bits().to_le_bytes());
        }
        let (v, e) = (&f.viseme, &f.expression);
        fnv1a(&mut h, &[v.select1, v.select2, v.blend, u8::from(v.def)]);
        fnv1a(&mut h, &[e.select1, e.intensity1, e.select2, e.intensity2]);
        fnv1a(&mut h, &[u8::from(e.init_face), u8::from(e.def)]);
    }
    h
}

/// The bitstream is pinned: these corpus files encode to the same bytes and
/// decode to the same frames as when the decoder was made faster (the hashes
/// were taken from the decoder before that change). They detect change, not
/// correctness: `fba_by_hand` checks small streams bit by bit against the
/// syntax.
#[test]
fn corpus_streams_encode_and_decode_as_pinned() {
    let Some(dir) = corpus("corpus_streams_encode_and_decode_as_pinned") else {
        return;
    };
    const PINNED: &[(&str, u8, u64, u64)] = &[
        ("xface/joy.fap", 1, 0xcacfadf40c2a641f, 0xc8150911095e8c82),
        ("xface/joy.fap", 0, 0x70a88e2857906191, 0x6c2b7024d7f37ed1),
        ("xface/anger.fap", 1, 0xbfbbf00c34425acd, 0xdad6b7cc3645fba9),
        ("xface/test.fap", 4, 0xfee540f13731441d, 0x0bef4550ba626baf),
        (
            "greta/AU_Interpolation_1111.fap",
            1,
            0x47f1d1b8874f328a,
            0x57b4ffecbd0e1b41,
        ),
        (
            "greta/AU_Interpolation_1134.fap",
            0,
            0x79f155fe7a2b87e0,
            0x65c6ac16f2b228b5,
        ),
        ("vreng/joy.fap", 1, 0x67658524c214ba66, 0x706c6f8cebd14612),
        ("vreng/eyes.fap", 31, 0xe456bb1f7413b631, 0xab88f256505cfebb),
        (
            "synthetic/highlevel_example.fap",
            1,
            0xdad3f9eb0dd4ada9,
            0xe4d6a242980b4edc,
        ),
        (
            "synthetic/highlevel_example.fap",
            0,
            0x29525a3a5276840d,
            0xe4d6a242980b4edc,
        ),
    ];
    let mut checked = 0;
    for &(file, q, bytes_hash, frames_hash) in PINNED {
        let (h, frames) = read_fap_file(dir.join("fap").join(file)).unwrap();
        let bytes = encoder(q, h.fps).encode(&frames).unwrap();
        let mut bh = 0xcbf2_9ce4_8422_2325;
        fnv1a(&mut bh, &bytes);
        let dec = decode(&bytes).unwrap();
        assert_eq!(bh, bytes_hash, "{file} at fap_quant {q}: encoded bytes");
        assert_eq!(
            hash_frames(&dec),
            frames_hash,
            "{file} at fap_quant {q}: decoded frames"
        );
        checked += 1;
    }
    assert!(checked >= 8, "only {checked} pinned streams checked");
}
