//! The bit rate of dense low-level FAP streams, next to the paper's 2-6
//! kbit/s (Pandzic 2002, Table 1):
//! - the corpus's Live Link Face take (`tracking/livelinkface`, 150
//!   frames at 30 fps, ARKit's blendshapes and eye angles) through
//!   `fap-tracking`'s shipped mapping (54 FAPs: no tracker drives the
//!   tongue, ears or eyeball depth);
//! - a synthetic stream that moves all 66 low-level FAPs at once, each on
//!   a smooth motion of its own (a third of its predicted range each way,
//!   a period of 0.6-3.2 s), 20 s at 25 fps: what no tracker sends, the
//!   top of what a low-level stream costs.
//!
//! Each at `fap_quant` 1, 2 and 4, with an intra frame every second (as
//! `facekit serve` sends) and every 10 s.
//!
//! ```text
//! FACEKIT_CORPUS=../shared/corpus cargo run -p fap-codec --example low_level_rate
//! ```

use fap_codec::fba::{CodecSummary, Encoder, EncoderConfig, decode};
use fap_source::{FapSource, Pull};
use mpeg4_fap::FapFrame;
use mpeg4_fap::fap::FAPS;

fn live_link_take(corpus: &str) -> Result<(Vec<FapFrame>, f64), Box<dyn std::error::Error>> {
    let path = format!("{corpus}/tracking/livelinkface/alex_rom_3_rows1631-1780.csv");
    let config: fap_tracking::Config = serde_json::from_value(serde_json::json!({
        "format": "livelinkface", "path": path,
    }))?;
    let mut source = fap_tracking::open(&config)?;
    let fps = source.info().fps();
    let mut frames = Vec::new();
    loop {
        match source.pull()? {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => {}
            Pull::End => return Ok((frames, fps)),
        }
    }
}

fn all_66(seconds: f64, fps: f64) -> Vec<FapFrame> {
    let n = (seconds * fps) as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 / fps;
            let mut f = FapFrame {
                time_us: (t * 1e6).round() as i64,
                ..FapFrame::default()
            };
            for fap in 3..=68 {
                let info = &FAPS[fap - 1];
                let amplitude = f64::from(info.predicted_max) * f64::from(info.qp) / 3.0;
                let period = 0.6 + 2.6 * ((fap * 37) % 66) as f64 / 65.0;
                let phase = (fap * 11) as f64;
                let mut v = amplitude * (std::f64::consts::TAU * t / period + phase).sin();
                if !info.is_bidirectional() {
                    v = v.abs();
                }
                f.set(fap, v.round() as f32).unwrap();
            }
            f
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let corpus = std::env::var("FACEKIT_CORPUS").unwrap_or_else(|_| "../shared/corpus".into());
    let (take, take_fps) = live_link_take(&corpus)?;
    let streams = [
        ("Live Link Face take", take, take_fps),
        (
            "all 66 low-level FAPs moving (synthetic)",
            all_66(20.0, 25.0),
            25.0,
        ),
    ];
    println!(
        "| stream | FAPs a frame | frames | fps | fap_quant | intra period | kbit/s | wire kbit/s | RMS / max error (FAPU) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, frames, fps) in &streams {
        let faps = frames
            .iter()
            .map(|f| f.mask.iter().count())
            .max()
            .unwrap_or(0);
        for q in [1u8, 2, 4] {
            for seconds in [1.0, 10.0] {
                let intra_period = (fps * seconds).round() as u32;
                let e = Encoder::new(EncoderConfig {
                    fap_quant: q,
                    fps: *fps,
                    intra_period,
                    ..EncoderConfig::default()
                })?
                .encode_full(frames)?;
                let decoded = decode(&e.bytes)?;
                assert_eq!(decoded, e.reconstruction);
                let s = CodecSummary::compare(frames, &decoded, e.bytes.len(), *fps);
                let wire =
                    (e.bytes.len() + 5 * e.intra_frames) as f64 * 8.0 / s.duration_s / 1000.0;
                println!(
                    "| {name} | {faps} | {} | {fps:.1} | {q} | {intra_period} | {:.2} | {wire:.2} | {:.2} / {:.1} |",
                    frames.len(),
                    s.bitrate_kbps,
                    s.rms_error,
                    s.max_error
                );
            }
        }
    }
    Ok(())
}
