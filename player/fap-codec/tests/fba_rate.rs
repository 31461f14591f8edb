//! The bit rate of viseme-only streams (what a text-to-speech mouth sends)
//! and the encoder's settings for it: FAP 1 and FAP 2 in their stablest
//! equivalent form ([`EncoderConfig::stable_selects`]) and skipped frames
//! ([`EncoderConfig::skip_within`]).

use fap_codec::fba::{Decoder, Encoded, Encoder, EncoderConfig, decode};
use fap_lipsync::readers::{Format, PhonemeStreamSource};
use fap_lipsync::{Alphabet, LipSyncOptions};
use fap_source::{FapSource, Pull};
use mpeg4_fap::{FapFrame, FapMask, Viseme};
use proptest::prelude::*;

use crate::common::{corpus, proptest_config};

/// The corpus's espeak-ng sentence (2.4 s) as a lip-sync track at 25 fps:
/// FAP 1 alone, what `POST /say` sends for the mouth.
fn espeak_track(root: &std::path::Path) -> Vec<FapFrame> {
    let path = root.join("speech/espeak-ng/events_en-us_ascii.tsv");
    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let mut source = PhonemeStreamSource::new(
        Format::EspeakEvents(Alphabet::EspeakAscii),
        file,
        &path.display().to_string(),
        LipSyncOptions::at_fps(25.0),
    )
    .unwrap();
    let mut frames = Vec::new();
    loop {
        match source.pull().unwrap() {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => {}
            Pull::End => return frames,
        }
    }
}

/// The mask of FAP 1 alone.
fn fap1() -> FapMask {
    let mut m = FapMask::default();
    m.set(1, true);
    m
}

fn config(q: u8, stable_selects: bool, skip_within: Option<u8>) -> EncoderConfig {
    EncoderConfig {
        fap_quant: q,
        intra_period: 250,
        stable_selects,
        skip_within,
        ..EncoderConfig::default()
    }
}

/// Encodes `frames`, checking that the decoder gets the reconstruction.
fn encode(frames: &[FapFrame], config: EncoderConfig) -> Encoded {
    let e = Encoder::new(config).unwrap().encode_full(frames).unwrap();
    assert_eq!(decode(&e.bytes).unwrap(), e.reconstruction);
    e
}

/// The bits of each frame of `bytes`, in order (the first includes the
/// object start code).
fn frame_bits(bytes: &[u8]) -> Vec<u64> {
    let mut d = Decoder::new(bytes).unwrap();
    let mut at = 0;
    let mut out = Vec::new();
    while d.next_frame().unwrap().is_some() {
        out.push(d.bit_position() - at);
        at = d.bit_position();
    }
    out
}

/// What a player shows of a frame, as the values that interpolate: the
/// 66 low-level FAPs, the 15 viseme weights and 7 expression intensities
/// (in 63rds), as facekit's `FapState` resolves them.
fn shown(f: &FapFrame) -> Vec<f64> {
    let mut out: Vec<f64> = (3..=68).map(|k| f64::from(f.values[k - 1])).collect();
    let mut visemes = [0.0; 15];
    if f.mask.contains(1) {
        let b = f64::from(f.viseme.blend.min(63));
        visemes[usize::from(f.viseme.select1)] += b;
        visemes[usize::from(f.viseme.select2)] += 63.0 - b;
    }
    let mut expressions = [0.0; 7];
    if f.mask.contains(2) {
        let e = &f.expression;
        expressions[usize::from(e.select1)] += f64::from(e.intensity1.min(63));
        expressions[usize::from(e.select2)] += f64::from(e.intensity2.min(63));
    }
    out.extend(visemes);
    out.extend(expressions);
    out
}

/// What a player interpolating linearly between the frames of `sent`
/// (facekit's timeline) shows at `time_us`.
fn shown_at(sent: &[FapFrame], time_us: i64) -> Vec<f64> {
    let after = sent.partition_point(|s| s.time_us < time_us);
    match (after.checked_sub(1).map(|b| &sent[b]), sent.get(after)) {
        (_, Some(a)) if a.time_us == time_us => shown(a),
        (Some(b), Some(a)) => {
            let t = (time_us - b.time_us) as f64 / (a.time_us - b.time_us) as f64;
            let (sb, sa) = (shown(b), shown(a));
            sb.iter()
                .zip(&sa)
                .map(|(x, y)| x * (1.0 - t) + y * t)
                .collect()
        }
        (Some(b), None) => shown(b),
        (None, Some(a)) => shown(a),
        (None, None) => Vec::new(),
    }
}

/// The largest difference, value by value, between what a player shows of
/// `sent` and of `every` (a stream with every frame), at `every`'s times,
/// in units of each value's quantiser step at `q`.
fn steps_off(sent: &[FapFrame], every: &[FapFrame], q: u8) -> f64 {
    let step: Vec<f64> = (3..=68)
        .map(|k| f64::from(mpeg4_fap::fap::FAPS[k - 1].qp) * f64::from(q))
        .chain(std::iter::repeat_n(f64::from(q), 22))
        .collect();
    let mut worst = 0.0f64;
    for f in every {
        let (a, b) = (shown_at(sent, f.time_us), shown(f));
        for ((x, y), s) in a.iter().zip(&b).zip(&step) {
            worst = worst.max((x - y).abs() / s);
        }
    }
    worst
}

/// The viseme-only stream of the corpus sentence under a bit budget worked
/// out from the syntax. Every predicted frame costs 7 bits whatever it
/// carries: `is_intra` (1), `fba_object_mask` (2), `skip_frames` (1), the
/// viseme segment's flush (2) and `viseme_def` (1). Then the three
/// arithmetic-coded differences of select1, select2 and blend, from models
/// of 29, 29 and 127 symbols that start uniform at the intra frame: a
/// little under log2 29 + log2 29 + log2 127 = 16.7 bits while the models
/// learn. A lip-sync track names its two strongest visemes in order of
/// weight, so the selects swap every few frames (select1 jumping by up to
/// ±14): coded as given, the sentence's 58 predicted frames average 20.1
/// bits, 170 bytes in all. In their stablest equivalent form the select
/// differences are mostly 0, which the adaptive models learn to code in
/// about a bit each; and the frames inside runs of equal frames are not
/// sent. The budget, 19 bits a predicted frame (7 + 12) and 152 bytes (the
/// 32-bit object start and end codes, a 128-bit intra frame, the rest
/// predicted), holds only with both.
#[test]
fn a_viseme_only_stream_stays_under_its_bit_budget() {
    let Some(root) = corpus("a_viseme_only_stream_stays_under_its_bit_budget") else {
        return;
    };
    let track = espeak_track(&root);
    assert_eq!(track.len(), 59);
    assert!(track.iter().all(|f| f.mask == fap1()));
    let seconds = track.len() as f64 / 25.0;
    let budget = |e: &Encoded| {
        let bits = frame_bits(&e.bytes);
        let predicted = bits[1..].iter().sum::<u64>() as f64 / (bits.len() - 1) as f64;
        (e.bytes.len(), predicted)
    };
    let fits = |(bytes, predicted): (usize, f64)| bytes <= 152 && predicted <= 19.0;

    let plain = encode(&track, config(1, false, None));
    let low = encode(&track, config(1, true, Some(0)));
    eprintln!(
        "viseme-only corpus sentence, {seconds:.2} s: as given {} bytes ({:.3} kbit/s, {:.1} bits a predicted frame); \
         stable selects and held frames skipped {} bytes ({:.3} kbit/s, {:.1} bits), {} of {} frames sent",
        plain.bytes.len(),
        plain.bytes.len() as f64 * 8.0 / seconds / 1000.0,
        budget(&plain).1,
        low.bytes.len(),
        low.bytes.len() as f64 * 8.0 / seconds / 1000.0,
        budget(&low).1,
        low.reconstruction.len(),
        track.len(),
    );
    assert!(fits(budget(&low)), "{:?}", budget(&low));
    // Either setting alone, or neither, does not fit.
    for (stable, skip) in [(false, None), (true, None), (false, Some(0))] {
        let e = encode(&track, config(1, stable, skip));
        assert!(!fits(budget(&e)), "{stable} {skip:?}: {:?}", budget(&e));
    }
    // The face is the same: a player interpolating between the frames
    // sent shows every frame of the track exactly.
    assert!(low.reconstruction.len() < track.len());
    assert!(steps_off(&low.reconstruction, &plain.reconstruction, 1) < 1e-9);
}

/// A synthetic utterance: visemes cross-fading as a lip-sync track names
/// them (the stronger first, so the selects swap halfway through each
/// cross-fade), with pauses held.
fn cross_fades() -> Vec<FapFrame> {
    let visemes = [1u8, 10, 7, 12, 0, 0, 0, 0, 4, 14, 9, 0, 0, 0, 0, 0];
    let mut frames = Vec::new();
    for (k, pair) in visemes.windows(2).enumerate() {
        for step in 0..6u8 {
            // From `pair[0]` alone to `pair[1]` alone in six frames.
            let to = 63 * u16::from(step) / 5;
            let (a, b) = (63 - to as u8, to as u8);
            let viseme = if a >= b {
                Viseme {
                    select1: pair[0],
                    select2: pair[1],
                    blend: a,
                    def: false,
                }
            } else {
                Viseme {
                    select1: pair[1],
                    select2: pair[0],
                    blend: b,
                    def: false,
                }
            };
            frames.push(FapFrame {
                time_us: (k as i64 * 6 + i64::from(step)) * 40_000,
                mask: fap1(),
                viseme,
                ..FapFrame::default()
            });
        }
    }
    frames
}

/// The same budget on a synthetic utterance, without the corpus: 90
/// frames of cross-fades and pauses. Coded as given every predicted frame
/// pays for a select swap and a blend jump (the blend goes 63 → 50 → 38
/// → 38 → 50 → 63 across a swap); in the stable form the blend runs
/// 63 → 0 with fixed selects and the pauses are skipped.
#[test]
fn a_synthetic_utterance_stays_under_its_bit_budget() {
    let frames = cross_fades();
    let plain = encode(&frames, config(1, false, None));
    let low = encode(&frames, config(1, true, Some(0)));
    let kbit = |e: &Encoded| e.bytes.len() as f64 * 8.0 / (frames.len() as f64 / 25.0) / 1000.0;
    eprintln!(
        "synthetic cross-fades: {:.3} kbit/s as given, {:.3} stable and skipped ({} of {} frames sent)",
        kbit(&plain),
        kbit(&low),
        low.reconstruction.len(),
        frames.len()
    );
    // Stable, the selects change once a cross-fade (not at the swap) and
    // the blend falls in steps of 12-13, which the blend's model learns:
    // about 12 bits a predicted frame with its 7 fixed bits; the pauses
    // (18 and 24 frames) are not sent. 3.6 s: under the paper's
    // 0.3 kbit/s. As given, a select swap and a blend jump every third
    // frame: over 0.35.
    assert!(kbit(&low) < 0.3, "{:.3} kbit/s", kbit(&low));
    assert!(kbit(&plain) > 0.35, "{:.3} kbit/s", kbit(&plain));
    assert!(steps_off(&low.reconstruction, &plain.reconstruction, 1) < 1e-9);
}

proptest! {
    #![proptest_config(proptest_config("fba_rate", 64))]

    /// The stable form shows the same face as the frames as given: the
    /// same viseme weights and expression intensities, frame by frame, at
    /// every `fap_quant`.
    #[test]
    fn stable_selects_show_the_same_face(
        (frames, fps) in crate::fba::arb_frames(),
        q in prop_oneof![Just(1u8), Just(2), Just(4), Just(31)],
    ) {
        let config = |stable| EncoderConfig { fap_quant: q, fps, stable_selects: stable, ..EncoderConfig::default() };
        let plain = encode(&frames, config(false));
        let stable = encode(&frames, config(true));
        prop_assert_eq!(plain.reconstruction.len(), stable.reconstruction.len());
        for (a, b) in plain.reconstruction.iter().zip(&stable.reconstruction) {
            prop_assert_eq!(shown(a), shown(b));
            prop_assert_eq!(a.time_us, b.time_us);
        }
    }

    /// Skipped frames: the decoder gets exactly the reconstruction, and a
    /// player interpolating between the frames sent shows each frame within
    /// the steps allowed of the stream with every frame (exactly for 0).
    #[test]
    fn skipped_frames_are_shown_within_their_steps(
        (frames, fps) in crate::fba::arb_frames(),
        q in prop_oneof![Just(1u8), Just(4)],
        steps in 0u8..4,
        held in 1usize..5,
    ) {
        // Runs of equal frames, as a pause holds, on the frames' grid.
        let period = 1e6 / fps;
        let frames: Vec<FapFrame> = frames
            .iter()
            .flat_map(|f| std::iter::repeat_n(*f, held))
            .enumerate()
            .map(|(n, f)| FapFrame { time_us: (n as f64 * period).round() as i64, ..f })
            .collect();
        let config = |skip| EncoderConfig {
            fap_quant: q, fps, intra_period: 0, stable_selects: true, skip_within: skip,
            ..EncoderConfig::default()
        };
        let every = encode(&frames, config(None));
        let some = encode(&frames, config(Some(steps)));
        prop_assert_eq!(some.reconstruction.len() + some.skipped_frames, frames.len());
        prop_assert_eq!(some.reconstruction.len(), some.intra_frames + some.predicted_frames);
        if held > 2 {
            prop_assert!(some.skipped_frames > 0);
        }
        let off = steps_off(&some.reconstruction, &every.reconstruction, q);
        prop_assert!(off <= f64::from(steps) + 1e-6, "{} steps off, {} allowed", off, steps);
    }
}
