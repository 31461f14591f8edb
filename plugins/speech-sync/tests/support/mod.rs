//! Helpers shared by the tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use fap_plugin::{FapFrame, FapSource, Pull};

/// A fresh folder for one test.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fap-speech-sync-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A vowel-like sound at 16 kHz: a 120 Hz pulse train through resonators
/// at the formants `f1`, `f2`, of `seconds`.
pub fn vowel(f1: f32, f2: f32, seconds: f32) -> Vec<f32> {
    let n = (seconds * 16_000.0) as usize;
    let mut x: Vec<f32> = (0..n)
        .map(|i| if i % 133 == 0 { 1.0 } else { 0.0 })
        .collect();
    for f in [f1, f2, 2800.0] {
        let r = 0.96f32;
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
    let peak = x.iter().fold(0f32, |m, s| m.max(s.abs())).max(1e-6);
    x.iter().map(|s| s / peak * 0.4).collect()
}

/// `seconds` of near silence (a little noise, as a microphone has).
pub fn silence(seconds: f32) -> Vec<f32> {
    let mut state = 12345u32;
    (0..(seconds * 16_000.0) as usize)
        .map(|_| {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            ((state >> 16) as f32 / 65_536.0 - 0.5) * 2e-4
        })
        .collect()
}

/// Every frame of a finished source (a whole recording is never pending).
pub fn frames_of(source: &mut dyn FapSource) -> Vec<FapFrame> {
    let mut frames = Vec::new();
    loop {
        match source.pull().expect("the source plays") {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => panic!("a whole recording is never pending"),
            Pull::End => return frames,
        }
    }
}

/// Writes 16-bit PCM as a WAV file.
pub fn write_wav(path: &Path, rate: u32, channels: u16, samples: &[i16]) {
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for &s in samples {
        w.write_sample(s).unwrap();
    }
    w.finalize().unwrap();
}

/// f32 samples (±1) as 16-bit.
pub fn pcm16(samples: &[f32]) -> Vec<i16> {
    samples
        .iter()
        .map(|s| (s.clamp(-1.0, 1.0) * 32767.0) as i16)
        .collect()
}

/// How open the mouth of a frame is: the weight it shows on anything but
/// silence and the closed lips (viseme 1).
pub fn openness(f: &FapFrame) -> f32 {
    let w = fap_lipsync::coart::shown_weights(&f.viseme);
    1.0 - w[0] - w[1]
}
