//! Frames made from the bytes, encoded and decoded: the decoder gives the
//! encoder's reconstruction exactly (with or without the rate settings:
//! stable selects, skipped frames), and fap_quant 0 gives the frames back.
#![no_main]

use fap_codec::fba::{Encoder, EncoderConfig, decode};
use mpeg4_fap::{Expression, FapFrame, FapMask, Viseme};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let fap_quant = data[0] % 32;
    // The three bits left: stable selects, and the frames skipped.
    let stable_selects = data[0] & 0x20 != 0;
    let skip_within = [None, Some(0), Some(1), Some(3)][usize::from(data[0] >> 6)];
    let fps = [25.0, 10.0, 12.5, 30_000.0 / 1001.0, 2.0][usize::from(data[1] % 5)];
    let mut mask = FapMask(u128::from(data[2]) * 0x0101_0101_0101_0101_0101 & FapMask::ALL.0);
    let mut frames = Vec::new();
    let mut n = 0u64;
    let mut bytes = data[3..].iter().copied();
    while let Some(b) = bytes.next() {
        if b == 0xFF {
            mask = FapMask(
                (u128::from(bytes.next().unwrap_or(1)) << 40 | u128::from(b)) & FapMask::ALL.0,
            );
        }
        n += 1 + u64::from(b >> 6);
        let mut f = FapFrame {
            mask,
            time_us: (n as f64 * 1e6 / fps).round() as i64,
            ..FapFrame::default()
        };
        for fap in mask.iter().filter(|&k| k >= 3) {
            let qp = f32::from(mpeg4_fap::fap::FAPS[fap - 1].qp);
            let v = i8::from_ne_bytes([bytes.next().unwrap_or(b)]);
            f.values[fap - 1] = f32::from(v) * 14.0 * qp;
        }
        let s = bytes.next().unwrap_or(0);
        // FAP 1 and 2 only where the mask carries them: the stream carries
        // nothing else (and the decoder leaves the rest at its defaults).
        if mask.contains(1) {
            f.viseme = Viseme {
                select1: s % 15,
                select2: (s / 15) % 15,
                blend: s % 64,
                def: s & 1 == 1,
            };
        }
        if mask.contains(2) {
            f.expression = Expression {
                select1: s % 7,
                intensity1: s % 64,
                select2: (s / 7) % 7,
                intensity2: s / 4 % 64,
                init_face: s & 2 == 2,
                def: s & 4 == 4,
            };
        }
        frames.push(f);
    }
    let encoder = Encoder::new(EncoderConfig {
        fap_quant,
        fps,
        intra_period: u32::from(data[1] / 5),
        stable_selects,
        skip_within,
        ..EncoderConfig::default()
    })
    .unwrap();
    let encoded = encoder.encode_full(&frames).unwrap();
    let decoded = decode(&encoded.bytes).unwrap();
    assert_eq!(decoded, encoded.reconstruction);
    assert_eq!(decoded.len() + encoded.skipped_frames, frames.len());
    if fap_quant == 0 && skip_within.is_none() {
        assert_eq!(decoded, frames);
    }
});
