//! The model-free transcript mode (content-sources.md §1, §2.3): espeak-ng
//! says the transcript, so the synthetic audio's phoneme times are known
//! exactly; dynamic time warping of MFCCs maps the synthetic time axis onto
//! the recording's, and every phoneme boundary is carried through the
//! warping path.

use fap_espeak::espeak::{self, EventKind, Flow, PhonemeNames, SynthOptions};
use fap_lipsync::{Alphabet, TimedPhoneme};

use crate::dsp::{self, HOP_US, Mfcc};
use crate::wav::{SAMPLE_RATE, Speech};
use crate::{SpeechSyncError, Timing};

/// How the transcript is aligned.
#[derive(Clone, Debug, PartialEq)]
pub struct AlignOptions {
    /// The espeak-ng voice of the reference.
    pub voice: String,
    /// Its rate, words a minute.
    pub rate: u32,
    /// Frames more than this many dB below the loudest are silence when the
    /// two ends are trimmed.
    pub silence_db: f32,
    /// The DTW band's half-width as a fraction of the longer signal (at
    /// least one second), which bounds time and memory.
    pub band: f32,
}

impl Default for AlignOptions {
    fn default() -> Self {
        AlignOptions {
            voice: "en-us".into(),
            rate: espeak::DEFAULT_RATE,
            silence_db: 35.0,
            band: 0.25,
        }
    }
}

/// The most DTW cells filled (bounds memory: one byte each).
pub const MAX_DTW_CELLS: usize = 200_000_000;

/// The transcript said by espeak-ng: its audio at 16 kHz and its phonemes
/// (IPA) with their exact times. Pauses (empty names) are left out.
pub fn synthesize_reference(
    text: &str,
    options: &AlignOptions,
) -> Result<(Speech, Vec<TimedPhoneme>), SpeechSyncError> {
    let synth = SynthOptions {
        voice: options.voice.clone(),
        rate: options.rate,
        names: PhonemeNames::Ipa,
        ..SynthOptions::default()
    };
    let mut pcm: Vec<i16> = Vec::new();
    let mut starts: Vec<(i64, Option<String>)> = Vec::new();
    let result = espeak::synthesize(text, &synth, &mut |samples, events| {
        pcm.extend_from_slice(samples);
        for e in events {
            let t = i64::from(e.audio_ms) * 1000;
            match &e.kind {
                EventKind::Phoneme(name) => starts.push((t, Some(name.clone()))),
                EventKind::End => starts.push((t, None)),
                _ => {}
            }
        }
        Flow::Continue
    })?;
    let rate = result.sample_rate;
    let end_us = pcm.len() as i64 * 1_000_000 / i64::from(rate.max(1));
    let mut phonemes = Vec::new();
    for (i, (start, name)) in starts.iter().enumerate() {
        let Some(name) = name.as_ref().filter(|n| !n.trim().is_empty()) else {
            continue;
        };
        let end = starts
            .get(i + 1)
            .map_or(end_us, |(t, _)| *t)
            .clamp(*start, end_us.max(*start));
        if end > *start {
            phonemes.push(TimedPhoneme::new(*start, end, name.clone()));
        }
    }
    let speech = Speech::from_pcm(rate, 1, pcm, std::path::Path::new("<espeak-ng>"))?;
    Ok((speech, phonemes))
}

/// The first and one-past-last analysis frames louder than `silence_db`
/// below the loudest, widened by 50 ms each side.
pub(crate) fn speech_span(energy: &[f32], silence_db: f32) -> (usize, usize) {
    let peak = energy.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let loud = |e: &f32| *e > peak - silence_db;
    let first = energy.iter().position(loud).unwrap_or(0);
    let last = energy
        .iter()
        .rposition(loud)
        .map_or(energy.len(), |i| i + 1);
    (first.saturating_sub(5), (last + 5).min(energy.len()))
}

/// The DTW path between `a` and `b` (indices into each), within a band
/// around the diagonal: pairs `(i, j)` from `(0, 0)` to the two ends.
pub(crate) fn dtw(
    a: &[[f32; 2 * dsp::CEPS]],
    b: &[[f32; 2 * dsp::CEPS]],
    band: f32,
) -> Result<Vec<(usize, usize)>, SpeechSyncError> {
    let (n, m) = (a.len(), b.len());
    if n == 0 || m == 0 {
        return Err(SpeechSyncError::Config(
            "nothing to align: the recording or the transcript's speech is shorter than one analysis frame".into(),
        ));
    }
    let radius = ((band * n.max(m) as f32) as usize).max(100);
    let cells = n.saturating_mul((2 * radius + 1).min(m));
    if cells > MAX_DTW_CELLS {
        return Err(SpeechSyncError::Config(format!(
            "the recording is too long to align at once ({n} x {m} frames): at most about {} seconds were expected",
            (MAX_DTW_CELLS as f64 / (2 * radius + 1) as f64 / 100.0) as u64
        )));
    }
    // Row i covers columns lo[i]..hi[i] around the diagonal j = i * m / n.
    let lo: Vec<usize> = (0..n).map(|i| (i * m / n).saturating_sub(radius)).collect();
    let hi: Vec<usize> = (0..n).map(|i| (i * m / n + radius + 1).min(m)).collect();
    let mut offset = Vec::with_capacity(n + 1);
    offset.push(0usize);
    for i in 0..n {
        offset.push(offset[i] + hi[i] - lo[i]);
    }
    // 0: diagonal, 1: from (i-1, j), 2: from (i, j-1).
    let mut step = vec![0u8; offset[n]];
    let mut prev_row: Vec<f32> = Vec::new();
    let mut row: Vec<f32> = Vec::new();
    let dist = |x: &[f32; 2 * dsp::CEPS], y: &[f32; 2 * dsp::CEPS]| -> f32 {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f32>()
            .sqrt()
    };
    let at = |r: &Vec<f32>, i: usize, j: usize| -> f32 {
        if j >= lo[i] && j < hi[i] {
            r[j - lo[i]]
        } else {
            f32::INFINITY
        }
    };
    for i in 0..n {
        row.clear();
        for j in lo[i]..hi[i] {
            let d = dist(&a[i], &b[j]);
            let (best, s) = if i == 0 && j == 0 {
                (0.0, 0)
            } else {
                let diag = if i > 0 && j > 0 {
                    at(&prev_row, i - 1, j - 1)
                } else {
                    f32::INFINITY
                };
                let up = if i > 0 {
                    at(&prev_row, i - 1, j)
                } else {
                    f32::INFINITY
                };
                let left = if j > lo[i] {
                    row[j - 1 - lo[i]]
                } else {
                    f32::INFINITY
                };
                // The diagonal counts the distance twice (the symmetric
                // step pattern), so that no path is favoured by length.
                let diag = diag + d;
                if diag <= up && diag <= left {
                    (diag, 0)
                } else if up <= left {
                    (up, 1)
                } else {
                    (left, 2)
                }
            };
            row.push(best + d);
            step[offset[i] + j - lo[i]] = s;
        }
        std::mem::swap(&mut prev_row, &mut row);
    }
    if !(lo[n - 1]..hi[n - 1]).contains(&(m - 1)) {
        return Err(SpeechSyncError::Config(
            "the recording and the transcript's speech differ too much in length to align".into(),
        ));
    }
    let (mut i, mut j) = (n - 1, m - 1);
    let mut path = vec![(i, j)];
    while i > 0 || j > 0 {
        match step[offset[i] + j - lo[i]] {
            0 => {
                i -= 1;
                j -= 1;
            }
            1 => i -= 1,
            _ => j -= 1,
        }
        path.push((i, j));
    }
    path.reverse();
    Ok(path)
}

/// Aligns `text` onto `speech`: the phonemes (IPA) with their times in the
/// recording.
pub fn align_transcript(
    speech: &Speech,
    text: &str,
    options: &AlignOptions,
) -> Result<Timing, SpeechSyncError> {
    let (reference, phonemes) = synthesize_reference(text, options)?;
    let phonemes = align_reference(speech, &reference, &phonemes, options)?;
    Ok(Timing {
        alphabet: Alphabet::Ipa,
        phonemes,
    })
}

/// Carries `phonemes` of `reference` onto `speech` by DTW.
pub fn align_reference(
    speech: &Speech,
    reference: &Speech,
    phonemes: &[TimedPhoneme],
    options: &AlignOptions,
) -> Result<Vec<TimedPhoneme>, SpeechSyncError> {
    let mfcc = Mfcc::new();
    let (rs, re) = speech_span(
        &dsp::frame_energy_db(&reference.samples),
        options.silence_db,
    );
    let (ss, se) = speech_span(&dsp::frame_energy_db(&speech.samples), options.silence_db);
    let cut = |s: &Speech, from: usize, to: usize| -> Vec<f32> {
        let a = (from * dsp::HOP).min(s.samples.len());
        let b = (to * dsp::HOP + dsp::WINDOW).min(s.samples.len()).max(a);
        s.samples[a..b].to_vec()
    };
    let fa = mfcc.features(&cut(reference, rs, re));
    let fb = mfcc.features(&cut(speech, ss, se));
    let path = dtw(&fa, &fb, options.band)?;
    // For each reference frame, the mean recording frame it is paired with.
    let mut sum = vec![0f64; fa.len()];
    let mut count = vec![0u32; fa.len()];
    for &(i, j) in &path {
        sum[i] += j as f64;
        count[i] += 1;
    }
    let mapped: Vec<f64> = sum
        .iter()
        .zip(&count)
        .map(|(s, &c)| s / f64::from(c.max(1)))
        .collect();
    // Frame k is centred at from*HOP + k*HOP + WINDOW/2 samples.
    let half_window_us = (dsp::WINDOW as i64 / 2) * 1_000_000 / i64::from(SAMPLE_RATE);
    let ref_origin = rs as i64 * HOP_US + half_window_us;
    let rec_origin = ss as i64 * HOP_US + half_window_us;
    let last = fa.len() - 1;
    let map = |t: i64| -> i64 {
        let x = (t - ref_origin) as f64 / HOP_US as f64;
        let x = x.clamp(0.0, last as f64);
        let k = x.floor() as usize;
        let frac = x - k as f64;
        let y = if k < last {
            mapped[k] * (1.0 - frac) + mapped[k + 1] * frac
        } else {
            mapped[last]
        };
        rec_origin + (y * HOP_US as f64).round() as i64
    };
    let duration = speech.duration_us();
    let mut out: Vec<TimedPhoneme> = Vec::with_capacity(phonemes.len());
    let mut floor = 0i64;
    for p in phonemes {
        let start = map(p.start_us).max(floor).min(duration);
        let end = map(p.end_us).max(start).min(duration);
        floor = end;
        if end > start {
            out.push(TimedPhoneme::new(start, end, p.phoneme.clone()));
        }
    }
    Ok(out)
}
