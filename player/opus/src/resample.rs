//! Sample-rate conversion for speech: a windowed-sinc interpolator.
//!
//! espeak-ng speaks at 22,050 Hz and Opus codes at 8, 12, 16, 24 or 48 kHz,
//! so the voice is converted before coding. Going down, the kernel's cutoff
//! is the lower rate's Nyquist frequency (no aliasing of the 8-11 kHz
//! fricative energy into the band); going up, the input's. The kernel is
//! tabulated at [`PHASES`] fractional positions, the nearest taken: a timing
//! error under 1/2048 of a sample, far below what the ear or the lips see.

/// Zero crossings of the sinc on each side, at the lower rate.
const HALF_WIDTH: f64 = 16.0;
/// Fractional positions tabulated between two input samples.
const PHASES: usize = 1024;

/// `input` (mono) at `from` Hz, converted to `to` Hz. The output holds
/// `round(len * to / from)` samples, time-aligned with the input (sample 0
/// at time 0 in both).
pub fn resample(input: &[i16], from: u32, to: u32) -> Vec<i16> {
    if from == to || input.is_empty() || from == 0 || to == 0 {
        return input.to_vec();
    }
    let step = f64::from(from) / f64::from(to);
    // Kernel bandwidth relative to the input rate (1: the input's Nyquist).
    let scale = (f64::from(to) / f64::from(from)).min(1.0) * 0.97;
    let reach = (HALF_WIDTH / scale).ceil() as usize;
    let taps = 2 * reach;
    // table[p][k]: weight of input sample floor(x) - reach + 1 + k for
    // fractional position p / PHASES.
    let mut table = vec![0f32; PHASES * taps];
    for p in 0..PHASES {
        let frac = p as f64 / PHASES as f64;
        let row = &mut table[p * taps..(p + 1) * taps];
        let mut sum = 0.0;
        for (k, w) in row.iter_mut().enumerate() {
            let t = (k as f64 - reach as f64 + 1.0) - frac;
            let v = scale * sinc(scale * t) * blackman(t / (reach as f64));
            *w = v as f32;
            sum += v;
        }
        // Unit gain at DC for every phase (no ripple from the table).
        for w in row.iter_mut() {
            *w = (f64::from(*w) / sum) as f32;
        }
    }
    let out_len = ((input.len() as f64) / step).round() as usize;
    let last = input.len() as isize - 1;
    let mut out = Vec::with_capacity(out_len);
    for j in 0..out_len {
        let x = j as f64 * step;
        let base = x.floor();
        let p = (((x - base) * PHASES as f64).round() as usize).min(PHASES - 1);
        let row = &table[p * taps..(p + 1) * taps];
        let first = base as isize - reach as isize + 1;
        let mut acc = 0f32;
        for (k, w) in row.iter().enumerate() {
            let i = first + k as isize;
            if (0..=last).contains(&i) {
                acc += w * f32::from(input[i as usize]);
            }
        }
        out.push(acc.round().clamp(-32768.0, 32767.0) as i16);
    }
    out
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

/// The Blackman window over [-1, 1] (zero outside).
fn blackman(u: f64) -> f64 {
    if u.abs() >= 1.0 {
        return 0.0;
    }
    let a = std::f64::consts::PI * (u + 1.0);
    0.42 - 0.5 * a.cos() + 0.08 * (2.0 * a).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(rate: u32, hz: f64, n: usize) -> Vec<i16> {
        (0..n)
            .map(|i| {
                (10_000.0 * (2.0 * std::f64::consts::PI * hz * i as f64 / f64::from(rate)).sin())
                    as i16
            })
            .collect()
    }

    fn rms(x: &[i16]) -> f64 {
        (x.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn a_tone_in_the_band_keeps_its_level_and_phase() {
        let input = tone(22_050, 440.0, 22_050);
        let out = resample(&input, 22_050, 16_000);
        assert_eq!(out.len(), 16_000);
        let want = tone(16_000, 440.0, 16_000);
        // Away from the edges the converted tone is the tone at the new rate.
        let err: f64 = out[200..15_800]
            .iter()
            .zip(&want[200..15_800])
            .map(|(&a, &b)| (f64::from(a) - f64::from(b)).powi(2))
            .sum::<f64>()
            / 15_600.0;
        assert!(err.sqrt() < 50.0, "rms error {}", err.sqrt());
    }

    #[test]
    fn a_tone_above_the_new_nyquist_is_removed() {
        // 10 kHz at 22,050 Hz: above 16 kHz's 8 kHz Nyquist, it would fold
        // to 6 kHz if it were let through.
        let input = tone(22_050, 10_000.0, 22_050);
        let out = resample(&input, 22_050, 16_000);
        assert!(
            rms(&out[200..15_800]) < 0.01 * rms(&input),
            "{}",
            rms(&out[200..15_800])
        );
    }

    #[test]
    fn up_and_same_rate() {
        let input = tone(16_000, 300.0, 1_600);
        assert_eq!(resample(&input, 16_000, 16_000), input);
        let up = resample(&input, 16_000, 48_000);
        assert_eq!(up.len(), 4_800);
        assert!((rms(&up[300..4_500]) - rms(&input[100..1_500])).abs() < 100.0);
    }
}
