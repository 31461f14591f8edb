//! What tracking users otherwise write by hand: a One-Euro filter against
//! jitter, neutral calibration, and a summary of the channels a tracker
//! never moves.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use crate::read::{Channel, ChannelKind, Sample};

/// The One-Euro filter's parameters (Casiez, Roussel, Vogel, CHI 2012): a
/// low-pass filter whose cutoff rises with the signal's speed, so a face at
/// rest is steady and a blink still closes in time.
///
/// The defaults are for values of order 1 (blendshape weights 0..=1,
/// angles in radians, OpenFace intensities 0..=5) at 25-60 frames a
/// second: `min_cutoff` 1.5 Hz (the cutoff at rest: jitter above it is
/// smoothed), `beta` 0.5 (how much the cutoff rises per unit/second of
/// speed: a blink at about 10 weight/s lifts it to 6.5 Hz), `d_cutoff`
/// 1.0 Hz (the cutoff of the speed estimate). `enabled: false` passes
/// values through.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OneEuroConfig {
    /// Whether to filter at all.
    pub enabled: bool,
    /// Cutoff at rest, Hz.
    pub min_cutoff: f64,
    /// Cutoff increase per unit/second of speed.
    pub beta: f64,
    /// Cutoff of the derivative, Hz.
    pub d_cutoff: f64,
}

impl Default for OneEuroConfig {
    fn default() -> Self {
        OneEuroConfig {
            enabled: true,
            min_cutoff: 1.5,
            beta: 0.5,
            d_cutoff: 1.0,
        }
    }
}

impl OneEuroConfig {
    /// Checks the numbers: cutoffs positive, beta not negative, all finite.
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(self.min_cutoff) && ok(self.d_cutoff) && self.beta.is_finite() && self.beta >= 0.0)
        {
            return Err(format!(
                "filter: min_cutoff and d_cutoff must be positive and beta not negative (got {}, {}, {})",
                self.min_cutoff, self.d_cutoff, self.beta
            ));
        }
        Ok(())
    }
}

/// One channel's One-Euro state.
#[derive(Clone, Copy, Debug, Default)]
struct OneEuroState {
    last: Option<(f64, f64, f64)>, // time s, filtered value, filtered speed
}

fn alpha(cutoff: f64, dt: f64) -> f64 {
    let tau = 1.0 / (2.0 * PI * cutoff);
    1.0 / (1.0 + tau / dt)
}

impl OneEuroState {
    fn filter(&mut self, c: &OneEuroConfig, t: f64, x: f64) -> f64 {
        let Some((t0, x0, dx0)) = self.last else {
            self.last = Some((t, x, 0.0));
            return x;
        };
        let dt = t - t0;
        if dt <= 0.0 {
            // Two frames at one instant: keep the filtered value.
            return x0;
        }
        let dx = (x - x0) / dt;
        let a_d = alpha(c.d_cutoff, dt);
        let dx_hat = dx0 + a_d * (dx - dx0);
        let cutoff = c.min_cutoff + c.beta * dx_hat.abs();
        let x_hat = x0 + alpha(cutoff, dt) * (x - x0);
        self.last = Some((t, x_hat, dx_hat));
        x_hat
    }
}

/// A One-Euro filter over every channel of a stream.
#[derive(Clone, Debug)]
pub struct OneEuro {
    config: OneEuroConfig,
    states: Vec<OneEuroState>,
}

impl OneEuro {
    /// A filter for `channels` channels.
    pub fn new(config: OneEuroConfig, channels: usize) -> OneEuro {
        OneEuro {
            config,
            states: vec![OneEuroState::default(); channels],
        }
    }

    /// Filters one sample's values in place.
    pub fn apply(&mut self, sample: &mut Sample) {
        if !self.config.enabled {
            return;
        }
        let t = sample.time_us as f64 / 1e6;
        for (s, v) in self.states.iter_mut().zip(&mut sample.values) {
            *v = s.filter(&self.config, t, f64::from(*v)) as f32;
        }
    }
}

/// Neutral calibration: what the face at rest reads, subtracted from every
/// frame so that it drives no FAPs.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationConfig {
    /// The mean of the first this many good frames is the neutral (0: none).
    pub neutral_frames: usize,
    /// Or the neutral given by channel name (`{"jawOpen": 0.08, "AU12":
    /// 0.4}`); names not given are 0. Not with `neutral_frames`.
    pub neutral: BTreeMap<String, f32>,
}

/// The most frames `neutral_frames` may ask for (they are held in memory
/// before the first frame is sent).
pub const MAX_NEUTRAL_FRAMES: usize = 10_000;

impl CalibrationConfig {
    /// Checks the configuration against the reader's channels.
    pub fn validate(&self, channels: &[Channel]) -> Result<(), String> {
        if self.neutral_frames > MAX_NEUTRAL_FRAMES {
            return Err(format!(
                "calibration: neutral_frames {} is more than {MAX_NEUTRAL_FRAMES}",
                self.neutral_frames
            ));
        }
        if self.neutral_frames > 0 && !self.neutral.is_empty() {
            return Err("calibration: give neutral_frames or neutral, not both".into());
        }
        for (name, v) in &self.neutral {
            if !v.is_finite() {
                return Err(format!(
                    "calibration: neutral {name:?} is not a finite number"
                ));
            }
            if !channels.iter().any(|c| c.name.eq_ignore_ascii_case(name)) {
                let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
                return Err(format!(
                    "calibration: neutral {name:?} is not a channel of this source (its channels: {})",
                    names.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// The neutral of `channels` from the `neutral` names (zeros where not given).
    pub fn given(&self, channels: &[Channel]) -> Vec<f32> {
        channels
            .iter()
            .map(|c| {
                self.neutral
                    .iter()
                    .find(|(n, _)| n.eq_ignore_ascii_case(&c.name))
                    .map_or(0.0, |(_, v)| *v)
            })
            .collect()
    }
}

/// Subtracts `neutral` from `sample`; weights stay at or above 0 (a
/// blendshape or AU has no negative side).
pub fn subtract_neutral(channels: &[Channel], neutral: &[f32], sample: &mut Sample) {
    for ((c, n), v) in channels.iter().zip(neutral).zip(&mut sample.values) {
        *v -= n;
        if c.kind == ChannelKind::Weight {
            *v = v.max(0.0);
        }
    }
}

/// The mean of the good samples' values (all samples if none is good).
pub fn mean_of(samples: &[Sample], channels: usize) -> Vec<f32> {
    let good: Vec<&Sample> = samples.iter().filter(|s| s.good).collect();
    let pick: Vec<&Sample> = if good.is_empty() {
        samples.iter().collect()
    } else {
        good
    };
    let mut sum = vec![0.0f64; channels];
    for s in &pick {
        for (a, v) in sum.iter_mut().zip(&s.values) {
            *a += f64::from(*v);
        }
    }
    let n = pick.len().max(1) as f64;
    sum.iter().map(|a| (a / n) as f32).collect()
}

/// What a whole file's channels did: counted in one pass over the file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChannelSummary {
    /// Frames in the file.
    pub frames: usize,
    /// Frames not good (tracking lost, low confidence), which hold the last
    /// good pose.
    pub held: usize,
    /// Values clamped into range.
    pub clamped: usize,
    /// Channels the file has whose value never changes (a tracker that
    /// does not estimate them: MediaPipe's `cheekPuff`, Live Link Face's
    /// head angles when the head is not streamed).
    pub never_moved: Vec<String>,
    /// Channels the file does not have (MediaPipe's `tongueOut`).
    pub missing: Vec<String>,
    /// The duration from the first frame to the last, microseconds.
    pub duration_us: i64,
    /// The frame rate the frames' times give (frames - 1 over the
    /// duration), if there are two frames or more.
    pub fps: Option<f64>,
    /// The error the file stops at, if it has one (the counts are of the
    /// frames before it).
    pub error: Option<String>,
}

/// A [`ChannelSummary`] being gathered.
#[derive(Clone, Debug)]
pub struct SummaryBuilder {
    min: Vec<f32>,
    max: Vec<f32>,
    summary: ChannelSummary,
}

impl SummaryBuilder {
    /// For `channels` channels.
    pub fn new(channels: usize) -> SummaryBuilder {
        SummaryBuilder {
            min: vec![f32::INFINITY; channels],
            max: vec![f32::NEG_INFINITY; channels],
            summary: ChannelSummary::default(),
        }
    }

    /// Counts one sample.
    pub fn add(&mut self, sample: &Sample) {
        self.summary.frames += 1;
        self.summary.held += usize::from(!sample.good);
        self.summary.duration_us = sample.time_us;
        if sample.good {
            for ((lo, hi), v) in self.min.iter_mut().zip(&mut self.max).zip(&sample.values) {
                *lo = lo.min(*v);
                *hi = hi.max(*v);
            }
        }
    }

    /// The summary, with the channels' names.
    pub fn finish(mut self, channels: &[Channel], clamped: usize) -> ChannelSummary {
        for ((c, lo), hi) in channels.iter().zip(&self.min).zip(&self.max) {
            if !c.present {
                self.summary.missing.push(c.name.clone());
            } else if self.summary.frames > 1
                && (hi - lo).partial_cmp(&1e-6) != Some(std::cmp::Ordering::Greater)
            {
                self.summary.never_moved.push(c.name.clone());
            }
        }
        self.summary.clamped = clamped;
        let s = &mut self.summary;
        if s.frames > 1 && s.duration_us > 0 {
            s.fps = Some((s.frames - 1) as f64 * 1e6 / s.duration_us as f64);
        }
        self.summary
    }
}

impl std::fmt::Display for ChannelSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} frames", self.frames)?;
        if let Some(fps) = self.fps {
            write!(
                f,
                " ({:.3} s at {fps:.2} fps)",
                self.duration_us as f64 / 1e6
            )?;
        }
        if self.held > 0 {
            write!(f, "; {} not tracked (the last good pose held)", self.held)?;
        }
        if self.clamped > 0 {
            write!(f, "; {} values clamped into [0, 1]", self.clamped)?;
        }
        if !self.never_moved.is_empty() {
            write!(f, "; never moved: {}", self.never_moved.join(", "))?;
        }
        if !self.missing.is_empty() {
            write!(f, "; not in the file: {}", self.missing.join(", "))?;
        }
        if let Some(e) = &self.error {
            write!(f, "; stops at {e}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: i64, v: f32) -> Sample {
        Sample {
            time_us: t,
            values: vec![v],
            good: true,
        }
    }

    #[test]
    fn one_euro_smooths_jitter_and_follows_steps() {
        let mut f = OneEuro::new(OneEuroConfig::default(), 1);
        // Jitter of +-0.05 around 0.5 at 60 fps.
        let mut out = Vec::new();
        for k in 0..120 {
            let mut s = sample(k * 16_667, 0.5 + if k % 2 == 0 { 0.05 } else { -0.05 });
            f.apply(&mut s);
            out.push(s.values[0]);
        }
        let late = &out[60..];
        let spread = late.iter().cloned().fold(f32::MIN, f32::max)
            - late.iter().cloned().fold(f32::MAX, f32::min);
        assert!(spread < 0.03, "jitter left: {spread}");
        // A step to 1.0 is reached within a quarter second.
        let mut last = 0.0;
        for k in 120..135 {
            let mut s = sample(k * 16_667, 1.0);
            f.apply(&mut s);
            last = s.values[0];
        }
        assert!(last > 0.9, "{last}");
        // Off: values pass through.
        let mut off = OneEuro::new(
            OneEuroConfig {
                enabled: false,
                ..OneEuroConfig::default()
            },
            1,
        );
        let mut s = sample(0, 0.3);
        off.apply(&mut s);
        let mut s = sample(16_667, 0.9);
        off.apply(&mut s);
        assert_eq!(s.values[0], 0.9);
    }
}
