//! The signal analysis the model-free modes share, at 16 kHz: frame energy,
//! MFCCs (for DTW) and LPC formants (for the vowel class). Small and
//! self-contained; the FFT is `realfft`'s.

use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};

/// Analysis window: 25 ms at 16 kHz.
pub const WINDOW: usize = 400;
/// Hop between analysis frames: 10 ms at 16 kHz.
pub const HOP: usize = 160;
/// The hop in microseconds.
pub const HOP_US: i64 = 10_000;
/// FFT length (the window zero-padded).
const NFFT: usize = 512;
/// Mel filters.
const MELS: usize = 26;
/// Cepstral coefficients kept (c1..=c12; c0, the level, is left to the
/// energy features, since a synthetic and a real voice differ in level).
pub const CEPS: usize = 12;

/// The energy of each analysis frame in dB (full scale), frame `k` centred
/// on sample `k * HOP + WINDOW / 2`.
pub fn frame_energy_db(samples: &[f32]) -> Vec<f32> {
    frames(samples.len())
        .map(|start| energy_db(&samples[start..start + WINDOW]))
        .collect()
}

/// The energy of one window in dB.
pub fn energy_db(window: &[f32]) -> f32 {
    let e = window.iter().map(|s| s * s).sum::<f32>() / window.len().max(1) as f32;
    10.0 * (e + 1e-10).log10()
}

fn frames(len: usize) -> impl Iterator<Item = usize> {
    let count = if len >= WINDOW {
        (len - WINDOW) / HOP + 1
    } else {
        0
    };
    (0..count).map(|k| k * HOP)
}

fn hamming() -> Vec<f32> {
    (0..WINDOW)
        .map(|n| 0.54 - 0.46 * (2.0 * std::f32::consts::PI * n as f32 / (WINDOW - 1) as f32).cos())
        .collect()
}

fn mel(f: f32) -> f32 {
    2595.0 * (1.0 + f / 700.0).log10()
}

fn mel_inv(m: f32) -> f32 {
    700.0 * (10f32.powf(m / 2595.0) - 1.0)
}

/// MFCC analysis: a planned FFT, the window and the filter bank.
pub struct Mfcc {
    fft: Arc<dyn RealToComplex<f32>>,
    window: Vec<f32>,
    /// Per mel filter: the first bin and its weights.
    filters: Vec<(usize, Vec<f32>)>,
    dct: Vec<[f32; MELS]>,
}

impl Default for Mfcc {
    fn default() -> Self {
        Mfcc::new()
    }
}

impl Mfcc {
    /// The analysis at 16 kHz, filters from 100 Hz to 7,600 Hz.
    pub fn new() -> Mfcc {
        let fft = RealFftPlanner::<f32>::new().plan_fft_forward(NFFT);
        let (lo, hi) = (mel(100.0), mel(7600.0));
        let bin = |m: f32| mel_inv(m) * NFFT as f32 / 16_000.0;
        let edges: Vec<f32> = (0..MELS + 2)
            .map(|i| bin(lo + (hi - lo) * i as f32 / (MELS + 1) as f32))
            .collect();
        let filters = (0..MELS)
            .map(|m| {
                let (a, b, c) = (edges[m], edges[m + 1], edges[m + 2]);
                let first = a.ceil() as usize;
                let last = (c.floor() as usize).min(NFFT / 2);
                let weights = (first..=last)
                    .map(|k| {
                        let k = k as f32;
                        if k <= b {
                            (k - a) / (b - a).max(1e-6)
                        } else {
                            (c - k) / (c - b).max(1e-6)
                        }
                        .max(0.0)
                    })
                    .collect();
                (first, weights)
            })
            .collect();
        let dct = (1..=CEPS)
            .map(|c| {
                core::array::from_fn(|m| {
                    (std::f32::consts::PI * c as f32 * (m as f32 + 0.5) / MELS as f32).cos()
                })
            })
            .collect();
        Mfcc {
            fft,
            window: hamming(),
            filters,
            dct,
        }
    }

    /// The MFCCs (c1..=c12) of every analysis frame, with their deltas,
    /// cepstral mean and variance normalised over the whole signal (so
    /// that two voices on two channels compare).
    pub fn features(&self, samples: &[f32]) -> Vec<[f32; 2 * CEPS]> {
        let mut input = self.fft.make_input_vec();
        let mut spectrum = self.fft.make_output_vec();
        let mut scratch = self.fft.make_scratch_vec();
        let mut ceps: Vec<[f32; CEPS]> = Vec::new();
        for start in frames(samples.len()) {
            input.iter_mut().for_each(|x| *x = 0.0);
            let mut prev = if start > 0 { samples[start - 1] } else { 0.0 };
            for (i, (&s, &w)) in samples[start..start + WINDOW]
                .iter()
                .zip(&self.window)
                .enumerate()
            {
                // Pre-emphasis 0.97.
                input[i] = (s - 0.97 * prev) * w;
                prev = s;
            }
            // The lengths are the planned ones, so this cannot fail.
            if self
                .fft
                .process_with_scratch(&mut input, &mut spectrum, &mut scratch)
                .is_err()
            {
                continue;
            }
            let power: Vec<f32> = spectrum.iter().map(|c| c.norm_sqr()).collect();
            let mut logmel = [0f32; MELS];
            for (m, (first, weights)) in self.filters.iter().enumerate() {
                let e: f32 = weights
                    .iter()
                    .enumerate()
                    .map(|(i, w)| w * power[first + i])
                    .sum();
                logmel[m] = (e + 1e-8).ln();
            }
            let mut c = [0f32; CEPS];
            for (i, row) in self.dct.iter().enumerate() {
                c[i] = row.iter().zip(&logmel).map(|(a, b)| a * b).sum();
            }
            ceps.push(c);
        }
        normalise(&mut ceps);
        let n = ceps.len();
        (0..n)
            .map(|t| {
                let mut f = [0f32; 2 * CEPS];
                let (a, b) = (t.saturating_sub(2), (t + 2).min(n - 1));
                for i in 0..CEPS {
                    f[i] = ceps[t][i];
                    f[CEPS + i] = (ceps[b][i] - ceps[a][i]) / (b - a).max(1) as f32;
                }
                f
            })
            .collect()
    }
}

fn normalise(ceps: &mut [[f32; CEPS]]) {
    let n = ceps.len().max(1) as f32;
    for i in 0..CEPS {
        let mean = ceps.iter().map(|c| c[i]).sum::<f32>() / n;
        let var = ceps.iter().map(|c| (c[i] - mean).powi(2)).sum::<f32>() / n;
        let sd = var.sqrt().max(1e-3);
        for c in ceps.iter_mut() {
            c[i] = (c[i] - mean) / sd;
        }
    }
}

thread_local! {
    /// The FFT of the LPC envelope, planned once per thread.
    static ENVELOPE_FFT: Arc<dyn RealToComplex<f32>> =
        RealFftPlanner::<f32>::new().plan_fft_forward(NFFT);
}

/// LPC order for formants at 16 kHz.
pub const LPC_ORDER: usize = 14;

/// The LPC coefficients `a[1..=order]` of `x` (autocorrelation method,
/// Levinson-Durbin), `None` for a silent window.
pub fn lpc(x: &[f32], order: usize) -> Option<Vec<f64>> {
    let n = x.len();
    let r: Vec<f64> = (0..=order)
        .map(|lag| {
            (lag..n)
                .map(|i| f64::from(x[i]) * f64::from(x[i - lag]))
                .sum()
        })
        .collect();
    if r[0] <= 1e-9 {
        return None;
    }
    let mut a = vec![0f64; order + 1];
    a[0] = 1.0;
    let mut err = r[0] * (1.0 + 1e-6);
    for i in 1..=order {
        let mut acc = r[i];
        for j in 1..i {
            acc += a[j] * r[i - j];
        }
        let k = -acc / err;
        let prev = a.clone();
        for j in 1..i {
            a[j] = prev[j] + k * prev[i - j];
        }
        a[i] = k;
        err *= 1.0 - k * k;
        if err <= 0.0 {
            return None;
        }
    }
    Some(a)
}

/// The first two formants (Hz) of a 16 kHz window: the peaks of the LPC
/// envelope above 200 Hz, `None` if fewer than two are found.
pub fn formants(window: &[f32]) -> Option<(f32, f32)> {
    let mut prev = 0.0;
    let x: Vec<f32> = window
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let w = 0.54
                - 0.46
                    * (2.0 * std::f32::consts::PI * i as f32 / (window.len() - 1).max(1) as f32)
                        .cos();
            let y = (s - 0.63 * prev) * w;
            prev = s;
            y
        })
        .collect();
    let a = lpc(&x, LPC_ORDER)?;
    // The envelope 1/|A(e^jw)|^2 from one 512-point FFT of the
    // coefficients (31.25 Hz bins), up to 4 kHz.
    let mut input: Vec<f32> = vec![0.0; NFFT];
    for (i, c) in a.iter().enumerate() {
        input[i] = *c as f32;
    }
    let fft = ENVELOPE_FFT.with(|f| f.clone());
    let mut spectrum = fft.make_output_vec();
    fft.process(&mut input, &mut spectrum).ok()?;
    let step = 16_000.0 / NFFT as f64;
    let env: Vec<f64> = spectrum[..=NFFT / 4]
        .iter()
        .map(|c| 1.0 / f64::from(c.norm_sqr()).max(1e-12))
        .collect();
    let mut peaks = (1..env.len() - 1)
        .filter(|&k| env[k] > env[k - 1] && env[k] >= env[k + 1] && step * k as f64 >= 200.0)
        .map(|k| (step * k as f64) as f32);
    let f1 = peaks.next()?;
    let f2 = peaks.next()?;
    Some((f1, f2))
}

/// Zero crossings per sample of a window (high for fricatives).
pub fn zero_crossing_rate(window: &[f32]) -> f32 {
    let z = window
        .windows(2)
        .filter(|w| (w[0] >= 0.0) != (w[1] >= 0.0))
        .count();
    z as f32 / window.len().max(1) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vowel(f1: f32, f2: f32) -> Vec<f32> {
        // A 120 Hz pulse train through two resonators.
        let mut x: Vec<f32> = (0..WINDOW * 2)
            .map(|i| if i % 133 == 0 { 1.0 } else { 0.0 })
            .collect();
        for f in [f1, f2] {
            let r = 0.97f32;
            let th = 2.0 * std::f32::consts::PI * f / 16_000.0;
            let (a1, a2) = (2.0 * r * th.cos(), -r * r);
            let (mut y1, mut y2) = (0.0, 0.0);
            for s in x.iter_mut() {
                let y = *s + a1 * y1 + a2 * y2;
                y2 = y1;
                y1 = y;
                *s = y;
            }
        }
        let peak = x.iter().fold(0f32, |m, s| m.max(s.abs()));
        x.iter().map(|s| s / peak * 0.5).collect()
    }

    #[test]
    fn formants_of_synthetic_vowels() {
        for (f1, f2) in [(750.0, 1200.0), (300.0, 2300.0), (450.0, 900.0)] {
            let x = vowel(f1, f2);
            let (g1, g2) = formants(&x[WINDOW..]).expect("two formants");
            assert!((g1 - f1).abs() < 120.0, "F1 {g1} for {f1}");
            assert!((g2 - f2).abs() < 200.0, "F2 {g2} for {f2}");
        }
    }

    #[test]
    fn mfcc_frames_follow_the_hop() {
        let x: Vec<f32> = (0..16_000).map(|i| (i as f32 * 0.1).sin() * 0.1).collect();
        let f = Mfcc::new().features(&x);
        assert_eq!(f.len(), (16_000 - WINDOW) / HOP + 1);
        assert!(f.iter().flatten().all(|v| v.is_finite()));
        assert_eq!(frame_energy_db(&x).len(), f.len());
    }
}
