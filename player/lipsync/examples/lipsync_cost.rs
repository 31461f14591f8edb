//! What lip-sync costs: frames per second of the dominance model and of
//! keyframe blending over a long utterance, and the streaming latency.
//!
//! `cargo run --release -p fap-lipsync --example lipsync_cost`

use std::time::Instant;

use fap_lipsync::{Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme};
use fap_source::{FapSource, Pull};

/// A deterministic utterance of `seconds` of phonemes 40-200 ms long, with
/// a pause now and then (a small LCG: no dependencies).
fn utterance(seconds: f64) -> Vec<TimedPhoneme> {
    const NAMES: &[&str] = &[
        "p", "b", "m", "f", "θ", "t", "d", "k", "ʃ", "s", "z", "n", "l", "ɹ", "ɑː", "æ", "ɛ", "ə",
        "ɪ", "iː", "ɒ", "ʊ", "uː", "aɪ", "oʊ", "h", "w", "j", "",
    ];
    let mut state = 0x2545_f491_u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize
    };
    let mut out = Vec::new();
    let mut t = 0i64;
    while (t as f64) < seconds * 1e6 {
        let d = 40_000 + (next() % 160) as i64 * 1000;
        out.push(TimedPhoneme::new(t, t + d, NAMES[next() % NAMES.len()]));
        t += d;
    }
    out
}

fn run(name: &str, options: LipSyncOptions, phonemes: &[TimedPhoneme], seconds: f64) {
    let start = Instant::now();
    let mut track =
        PhonemeTrackSource::from_phonemes(Alphabet::Ipa, options, phonemes.iter().cloned())
            .unwrap();
    let mut frames = 0u64;
    while let Pull::Frame(_) = track.pull().unwrap() {
        frames += 1;
    }
    let took = start.elapsed().as_secs_f64();
    println!(
        "{name:<34} {frames:>7} frames in {:>7.2} ms: {:>6.2} µs/frame, {:>8.0}x real time",
        took * 1e3,
        took * 1e6 / frames as f64,
        seconds / took
    );
}

fn main() {
    let seconds = 600.0;
    let phonemes = utterance(seconds);
    println!("{} phonemes, {seconds} s of speech", phonemes.len());
    for fps in [25.0, 100.0] {
        let o = LipSyncOptions::at_fps(fps);
        run(
            &format!("dominance, FAP 1, {fps} fps"),
            o,
            &phonemes,
            seconds,
        );
        let low = LipSyncOptions {
            low_level: true,
            ..o
        };
        run(
            &format!("dominance, FAP 1 + jaw/lips, {fps} fps"),
            low,
            &phonemes,
            seconds,
        );
        run(
            &format!("keyframe, FAP 1, {fps} fps"),
            o.keyframe(),
            &phonemes,
            seconds,
        );
    }
    // Streaming: the first frame needs the model's window of speech pushed.
    let mut track = PhonemeTrackSource::new(Alphabet::Ipa, LipSyncOptions::default()).unwrap();
    let start = Instant::now();
    let mut pushed_us = 0;
    for p in &phonemes {
        pushed_us = p.end_us;
        track.push(p.clone()).unwrap();
        if let Pull::Frame(_) = track.pull().unwrap() {
            break;
        }
    }
    println!(
        "streaming: first frame after {:.0} ms of speech pushed (lookahead {} ms), {:.1} µs of computing",
        pushed_us as f64 / 1e3,
        track.lookahead_us() / 1000,
        start.elapsed().as_secs_f64() * 1e6
    );
}
