//! The bit rate of a viseme-only FBA stream (FAP 1 alone, what a
//! text-to-speech mouth sends) under the encoder's settings, next to the
//! paper's 0.3 kbit/s (Pandzic 2002, Table 1), with the error a player
//! shows for it: the viseme weights of the decoded stream, interpolated
//! linearly between the frames sent as facekit's timeline does, against
//! the lip-sync track's own frames.
//!
//! ```text
//! FACEKIT_CORPUS=../shared/corpus cargo run -p fap-codec --example viseme_rate [EVENTS.tsv] [FPS] [REPEATS]
//! ```
//!
//! `REPEATS` says the sentence that many times in a row (a longer
//! stream: the rate without the stream's start and end codes and first
//! intra frame weighing in).
//!
//! The track is the corpus's espeak-ng sentence (`speech/espeak-ng/
//! events_en-us_ascii.tsv`, 2.4 s) through `fap-lipsync` (Cohen-Massaro
//! coarticulation), what `facekit serve`'s `POST /say` sends without blinks
//! and head motion. "wire" adds the 5-byte record head `facekit serve` puts
//! before each group of frames.

use fap_codec::fba::{Encoder, EncoderConfig, decode};
use fap_lipsync::readers::{Format, PhonemeStreamSource};
use fap_lipsync::{Alphabet, LipSyncOptions};
use fap_source::{FapSource, Pull};
use mpeg4_fap::{FapFrame, Viseme};

/// The weights a player gives the 15 visemes for FAP 1 `v` (in 63rds).
fn weights(v: &Viseme) -> [f64; 15] {
    let mut w = [0.0; 15];
    let b = f64::from(v.blend.min(63));
    w[usize::from(v.select1.min(14))] += b;
    w[usize::from(v.select2.min(14))] += 63.0 - b;
    w
}

/// The largest and the RMS error (in 63rds of a viseme weight) of `sent`,
/// interpolated linearly between its frames, at every frame of `track`.
fn error(track: &[FapFrame], sent: &[FapFrame]) -> (f64, f64) {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for f in track {
        let after = sent.partition_point(|s| s.time_us < f.time_us);
        let shown = match (after.checked_sub(1).map(|b| &sent[b]), sent.get(after)) {
            (_, Some(a)) if a.time_us == f.time_us => weights(&a.viseme),
            (Some(b), Some(a)) => {
                let t = (f.time_us - b.time_us) as f64 / (a.time_us - b.time_us) as f64;
                let (wb, wa) = (weights(&b.viseme), weights(&a.viseme));
                std::array::from_fn(|k| wb[k] * (1.0 - t) + wa[k] * t)
            }
            (Some(b), None) => weights(&b.viseme),
            (None, Some(a)) => weights(&a.viseme),
            (None, None) => [0.0; 15],
        };
        let want = weights(&f.viseme);
        for k in 0..15 {
            let e = (shown[k] - want[k]).abs();
            max = max.max(e);
            sum += e * e;
            n += 1;
        }
    }
    (max, (sum / n.max(1) as f64).sqrt())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let corpus = std::env::var("FACEKIT_CORPUS").unwrap_or_else(|_| "../shared/corpus".into());
    let path = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| format!("{corpus}/speech/espeak-ng/events_en-us_ascii.tsv"));
    let fps: f64 = args.get(2).map_or(Ok(25.0), |s| s.parse())?;
    let repeats: i64 = args.get(3).map_or(Ok(1), |s| s.parse())?;
    let events = std::fs::read_to_string(&path)?;
    // The sentence again after itself: its events shifted by its length.
    let rows: Vec<(i64, &str)> = events
        .lines()
        .skip(1)
        .filter_map(|l| l.split_once('\t').map(|(ms, rest)| (ms.parse().ok(), rest)))
        .filter_map(|(ms, rest)| Some((ms?, rest)))
        .collect();
    let length_ms = rows.iter().map(|r| r.0).max().unwrap_or(0) + 200;
    let mut text = events.lines().next().unwrap_or("").to_string() + "\n";
    for k in 0..repeats {
        for (ms, rest) in &rows {
            text += &format!("{}\t{rest}\n", ms + k * length_ms);
        }
    }
    let mut source = PhonemeStreamSource::new(
        Format::EspeakEvents(Alphabet::EspeakAscii),
        std::io::Cursor::new(text.into_bytes()),
        &path,
        LipSyncOptions::at_fps(fps),
    )?;
    let mut track = Vec::new();
    loop {
        match source.pull()? {
            Pull::Frame(f) => track.push(f),
            Pull::Pending => {}
            Pull::End => break,
        }
    }
    let seconds = track.len() as f64 / fps;
    println!(
        "{path}: {} frames at {fps} fps, {seconds:.2} s",
        track.len()
    );
    println!(
        "| fap_quant | intra period | stable selects | skip within | frames sent | FBA kbit/s | wire kbit/s | bits a frame sent | weight error max / RMS (63rds) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut cases = vec![(1u8, 25u32, false, None)];
    for q in [1u8, 4] {
        for period in [25u32, 250] {
            for skip in [None, Some(0u8), Some(1), Some(2), Some(4)] {
                cases.push((q, period, true, skip));
            }
        }
    }
    for (fap_quant, intra_period, stable_selects, skip_within) in cases {
        let encoder = Encoder::new(EncoderConfig {
            fap_quant,
            fps,
            intra_period,
            stable_selects,
            skip_within,
            ..EncoderConfig::default()
        })?;
        let e = encoder.encode_full(&track)?;
        let decoded = decode(&e.bytes)?;
        assert_eq!(
            decoded, e.reconstruction,
            "the decoder gets the reconstruction"
        );
        let wire = e.bytes.len() + 5 * e.intra_frames;
        let (max, rms) = error(&track, &decoded);
        println!(
            "| {fap_quant} | {intra_period} | {} | {} | {} of {} | {:.3} | {:.3} | {:.1} | {max:.1} / {rms:.2} |",
            if stable_selects { "yes" } else { "no" },
            skip_within.map_or("-".to_string(), |s| format!("{s} step")),
            decoded.len(),
            track.len(),
            e.bytes.len() as f64 * 8.0 / seconds / 1000.0,
            wire as f64 * 8.0 / seconds / 1000.0,
            e.bytes.len() as f64 * 8.0 / decoded.len() as f64,
        );
    }
    Ok(())
}
