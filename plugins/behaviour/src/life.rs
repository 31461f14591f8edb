//! Idle life: what a face does when nothing drives it, and what a talking
//! face does besides its mouth. Blinks (FAPs 19-22), saccades and fixations
//! of both eyes (23-26), breathing (a slight head pitch, 48, and the
//! nostrils, 61-62) and small head drift (48-50), each from its own seeded
//! stream and each switchable.
//!
//! Every part is a pure function of the seed and the time: the events
//! (blink starts, saccades, breath cycles) are drawn in order from the seed,
//! and a query earlier than the last one starts the draw again, so the same
//! seed gives the same frames however the times are visited. Memory does
//! not grow with time: each part keeps the event in force and the next.
//!
//! The figures and where they come from are in `docs/behaviour.md`; the
//! constants below name them.

use fap_source::{FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::{FapFrame, FapMask};

use crate::rng::{SplitMix64, ease};

/// Spontaneous blinks a minute at rest, looking ahead: 17 (mean of 150
/// healthy adults, Bentivoglio et al. 1997, Movement Disorders 12(6)).
pub const REST_BLINKS_PER_MINUTE: f64 = 17.0;
/// Blinks a minute while talking: 26 (the same study's conversation
/// condition).
pub const TALKING_BLINKS_PER_MINUTE: f64 = 26.0;
/// The shape of the log-normal inter-blink interval (sigma of its
/// logarithm). Inter-blink intervals are right-skewed; a log-normal with
/// this shape puts about two thirds of them between 0.5x and 1.6x the
/// median.
pub const BLINK_INTERVAL_SIGMA: f64 = 0.6;
/// The shortest interval between two blink starts: a blink lasts
/// [`BLINK_US`], and the lid is open a moment before the next.
pub const MIN_BLINK_INTERVAL_US: i64 = 400_000;
/// The longest interval, as a multiple of the mean interval (draws beyond
/// it are redrawn: under 0.5 % of the log-normal).
pub const MAX_BLINK_INTERVAL_FACTOR: f64 = 4.0;
/// Lid closing (the down phase is the fast one: Evinger, Manning and
/// Sibony 1991, IOVS 32(2)).
pub const BLINK_CLOSE_US: i64 = 100_000;
/// Lid closed.
pub const BLINK_HOLD_US: i64 = 50_000;
/// Lid opening, slower than closing.
pub const BLINK_OPEN_US: i64 = 150_000;
/// A whole blink: 300 ms, inside the 100-400 ms usually given.
pub const BLINK_US: i64 = BLINK_CLOSE_US + BLINK_HOLD_US + BLINK_OPEN_US;

/// The main sequence of saccades: duration = 2.2 ms a degree + 21 ms
/// (Bahill, Clark and Stark 1975, Mathematical Biosciences 24), the
/// relation Lee, Badler and Badler (2002, "Eyes Alive") animate with.
pub const SACCADE_MS_PER_DEGREE: f64 = 2.2;
/// The main sequence's intercept, ms.
pub const SACCADE_BASE_MS: f64 = 21.0;
/// Gaze targets stay within this many degrees of straight ahead: most
/// natural saccades are 15 degrees or less (Bahill, Adler and Stark 1975,
/// IOVS 14).
pub const MAX_GAZE_DEGREES: f64 = 15.0;
/// Spread (standard deviation, degrees) of gaze targets left-right and
/// up-down about straight ahead: a face in conversation looks mostly near
/// the other face.
pub const GAZE_SPREAD_DEGREES: [f64; 2] = [5.0, 2.5];
/// Mean fixation (time between saccade starts), seconds, and its bounds.
pub const FIXATION_MEAN_S: f64 = 1.5;
/// The shortest fixation, seconds.
pub const FIXATION_MIN_S: f64 = 0.3;
/// The longest fixation, seconds.
pub const FIXATION_MAX_S: f64 = 5.0;

/// Breaths a minute at rest: 15, the middle of the adult resting range of
/// 12-20.
pub const REST_BREATHS_PER_MINUTE: f64 = 15.0;
/// The share of a breath spent breathing in (inspiration to expiration
/// about 1:1.5 at rest).
pub const INHALE_SHARE: f64 = 0.4;
/// Head pitch at full inhalation, AU (1e-5 rad): the head rises by about
/// 0.15 degree (negative pitch turns the face up).
pub const BREATH_HEAD_PITCH_AU: f32 = -250.0;
/// Nostril stretch (FAPs 61, 62) at full inhalation, ENS.
pub const BREATH_NOSTRIL_ENS: f32 = 30.0;

/// Head drift amplitudes (pitch, yaw, roll) in AU: about 1-2 degrees in
/// all, two slow sines each.
pub const HEAD_DRIFT_AU: [f32; 3] = [1_500.0, 2_500.0, 800.0];

const DEG_AU: f64 = std::f64::consts::PI / 180.0 * 1e5;

/// Which parts of idle life are on, and their rates.
#[derive(Clone, Debug, PartialEq)]
pub struct LifeParams {
    /// The seed every part draws from.
    pub seed: u64,
    /// Blinks (FAPs 19-22).
    pub blinks: bool,
    /// Mean blinks a minute.
    pub blinks_per_minute: f64,
    /// Saccades and fixations (FAPs 23-26).
    pub gaze: bool,
    /// Breathing (FAPs 48, 61, 62).
    pub breathing: bool,
    /// Mean breaths a minute.
    pub breaths_per_minute: f64,
    /// Head drift (FAPs 48-50).
    pub head: bool,
    /// Scales the head drift amplitudes ([`HEAD_DRIFT_AU`]).
    pub head_scale: f32,
}

impl LifeParams {
    /// A face at rest: every part on, resting rates.
    pub fn idle(seed: u64) -> LifeParams {
        LifeParams {
            seed,
            blinks: true,
            blinks_per_minute: REST_BLINKS_PER_MINUTE,
            gaze: true,
            breathing: true,
            breaths_per_minute: REST_BREATHS_PER_MINUTE,
            head: true,
            head_scale: 0.6,
        }
    }

    /// A talking face (what fap-espeak adds to its mouth): blinks at the
    /// talking rate and head drift, no gaze or breathing of its own.
    pub fn speaking(seed: u64, blinks: bool, head: bool) -> LifeParams {
        LifeParams {
            seed,
            blinks,
            blinks_per_minute: TALKING_BLINKS_PER_MINUTE,
            gaze: false,
            breathing: false,
            breaths_per_minute: REST_BREATHS_PER_MINUTE,
            head,
            head_scale: 1.0,
        }
    }

    /// The bounds of the interval between blink starts, microseconds:
    /// [`MIN_BLINK_INTERVAL_US`] and [`MAX_BLINK_INTERVAL_FACTOR`] times the
    /// mean.
    pub fn blink_interval_bounds_us(&self) -> (i64, i64) {
        let mean = self.mean_blink_interval_us();
        (
            MIN_BLINK_INTERVAL_US,
            ((mean * MAX_BLINK_INTERVAL_FACTOR) as i64).max(MIN_BLINK_INTERVAL_US),
        )
    }

    fn mean_blink_interval_us(&self) -> f64 {
        60e6 / self.blinks_per_minute.clamp(1.0, 120.0)
    }

    /// The FAPs the parts that are on drive.
    pub fn mask(&self) -> FapMask {
        let mut m = FapMask::default();
        let mut on = |faps: &[usize]| faps.iter().for_each(|&f| m.set(f, true));
        if self.blinks {
            on(&[19, 20, 21, 22]);
        }
        if self.gaze {
            on(&[23, 24, 25, 26]);
        }
        if self.breathing {
            on(&[48, 61, 62]);
        }
        if self.head {
            on(&[48, 49, 50]);
        }
        m
    }
}

// Stream numbers of the parts: each its own draws.
const BLINK_STREAM: u64 = 1;
const GAZE_STREAM: u64 = 2;
const BREATH_STREAM: u64 = 3;
const HEAD_STREAM: u64 = 4;

/// Blink starts, drawn in order.
#[derive(Clone, Debug)]
struct Blinks {
    seed: u64,
    mean_us: f64,
    bounds: (i64, i64),
    rng: SplitMix64,
    current: Option<i64>,
    next: i64,
}

impl Blinks {
    fn new(seed: u64, mean_us: f64, bounds: (i64, i64)) -> Blinks {
        let mut rng = SplitMix64::new(seed, BLINK_STREAM);
        // The first blink falls somewhere in a first interval, as if the face
        // had been alive before the stream began.
        let first = Self::draw(&mut rng, mean_us, bounds);
        let next = (rng.unit() * first as f64) as i64;
        Blinks {
            seed,
            mean_us,
            bounds,
            rng,
            current: None,
            next,
        }
    }

    fn draw(rng: &mut SplitMix64, mean_us: f64, (min, max): (i64, i64)) -> i64 {
        rng.lognormal_in(mean_us, BLINK_INTERVAL_SIGMA, min as f64, max as f64) as i64
    }

    /// The start of the last blink at or before `t`.
    fn last_start(&mut self, t: i64) -> Option<i64> {
        if self.current.is_some_and(|c| t < c) {
            *self = Blinks::new(self.seed, self.mean_us, self.bounds);
        }
        while self.next <= t {
            self.current = Some(self.next);
            self.next += Self::draw(&mut self.rng, self.mean_us, self.bounds);
        }
        self.current
    }
}

/// Saccades between fixations, drawn in order.
#[derive(Clone, Debug)]
struct Gaze {
    seed: u64,
    rng: SplitMix64,
    start: i64,
    from: [f64; 2],
    to: [f64; 2],
    duration_us: i64,
    next: i64,
}

impl Gaze {
    fn new(seed: u64) -> Gaze {
        let mut rng = SplitMix64::new(seed, GAZE_STREAM);
        let next = (rng.unit() * Self::fixation(&mut rng) as f64) as i64;
        Gaze {
            seed,
            rng,
            start: i64::MIN,
            from: [0.0; 2],
            to: [0.0; 2],
            duration_us: 1,
            next,
        }
    }

    fn fixation(rng: &mut SplitMix64) -> i64 {
        (rng.lognormal_in(FIXATION_MEAN_S, 0.5, FIXATION_MIN_S, FIXATION_MAX_S) * 1e6) as i64
    }

    /// Eye yaw and pitch at `t`, degrees.
    fn at(&mut self, t: i64) -> [f64; 2] {
        if t < self.start {
            *self = Gaze::new(self.seed);
        }
        while self.next <= t {
            self.from = self.to;
            let mut target = [0.0; 2];
            for (axis, spread) in target.iter_mut().zip(GAZE_SPREAD_DEGREES) {
                *axis = (self.rng.normal() * spread).clamp(-MAX_GAZE_DEGREES, MAX_GAZE_DEGREES);
            }
            self.to = target;
            let amplitude = (self.to[0] - self.from[0]).hypot(self.to[1] - self.from[1]);
            self.duration_us = saccade_duration_us(amplitude);
            self.start = self.next;
            self.next += Self::fixation(&mut self.rng).max(self.duration_us + 1);
        }
        if self.start == i64::MIN {
            return self.to;
        }
        let x = ease((t - self.start) as f64 / self.duration_us as f64);
        [0, 1].map(|i| self.from[i] + (self.to[i] - self.from[i]) * x)
    }
}

/// The main-sequence duration of a saccade of `degrees`, microseconds.
pub fn saccade_duration_us(degrees: f64) -> i64 {
    ((SACCADE_BASE_MS + SACCADE_MS_PER_DEGREE * degrees.abs()) * 1e3) as i64
}

/// Breath cycles, drawn in order.
#[derive(Clone, Debug)]
struct Breath {
    seed: u64,
    mean_us: f64,
    rng: SplitMix64,
    start: i64,
    period: i64,
}

impl Breath {
    fn new(seed: u64, per_minute: f64) -> Breath {
        let mut rng = SplitMix64::new(seed, BREATH_STREAM);
        let mean_us = 60e6 / per_minute.clamp(2.0, 60.0);
        let period = Self::draw(&mut rng, mean_us);
        // Start part-way through a breath.
        let start = -((rng.unit() * period as f64) as i64);
        Breath {
            seed,
            mean_us,
            rng,
            start,
            period,
        }
    }

    fn draw(rng: &mut SplitMix64, mean_us: f64) -> i64 {
        // Each breath within 10 % of the mean rate.
        (mean_us * (0.9 + 0.2 * rng.unit())) as i64
    }

    /// How far in the breath is at `t`, 0 (out) ..= 1 (in).
    fn at(&mut self, t: i64) -> f64 {
        if t < self.start {
            *self = Breath::new(self.seed, 60e6 / self.mean_us);
        }
        while self.start + self.period <= t {
            self.start += self.period;
            self.period = Self::draw(&mut self.rng, self.mean_us);
        }
        let p = (t - self.start) as f64 / self.period as f64;
        if p < INHALE_SHARE {
            ease(p / INHALE_SHARE)
        } else {
            1.0 - ease((p - INHALE_SHARE) / (1.0 - INHALE_SHARE))
        }
    }
}

/// Idle life: blinks, gaze, breathing and head drift as a function of the
/// seed and the time. [`IdleSource`] plays it as a [`FapSource`];
/// [`apply`](IdleLife::apply) adds it to frames of another source.
#[derive(Clone, Debug)]
pub struct IdleLife {
    params: LifeParams,
    blinks: Blinks,
    gaze: Gaze,
    breath: Breath,
    /// Per head FAP (48 pitch, 49 yaw, 50 roll): (amplitude in AU, period
    /// in seconds, phase) of each of two slow sines.
    head: [[(f32, f32, f32); 2]; 3],
}

impl IdleLife {
    /// Idle life as `params` say.
    pub fn new(params: LifeParams) -> IdleLife {
        let mut rng = SplitMix64::new(params.seed, HEAD_STREAM);
        let mut head = [[(0.0, 1.0, 0.0); 2]; 3];
        for (axis, amp) in head.iter_mut().zip(HEAD_DRIFT_AU) {
            for (k, wave) in axis.iter_mut().enumerate() {
                let period = if k == 0 { 2.5 } else { 5.5 } + rng.unit() as f32 * 2.0;
                let phase = rng.unit() as f32 * std::f32::consts::TAU;
                *wave = (amp * params.head_scale / (k as f32 + 1.0), period, phase);
            }
        }
        IdleLife {
            blinks: Blinks::new(
                params.seed,
                params.mean_blink_interval_us(),
                params.blink_interval_bounds_us(),
            ),
            gaze: Gaze::new(params.seed),
            breath: Breath::new(params.seed, params.breaths_per_minute),
            head,
            params,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LifeParams {
        &self.params
    }

    /// The start of the last blink at or before `time_us` (`None` before the
    /// first, or with blinks off).
    pub fn last_blink_start(&mut self, time_us: i64) -> Option<i64> {
        if !self.params.blinks {
            return None;
        }
        self.blinks.last_start(time_us)
    }

    /// How closed the eyes are at `time_us`, 0..=1.
    pub fn eyelid_closure(&mut self, time_us: i64) -> f32 {
        let Some(start) = self.last_blink_start(time_us) else {
            return 0.0;
        };
        let dt = time_us - start;
        let x = if dt < BLINK_CLOSE_US {
            dt as f64 / BLINK_CLOSE_US as f64
        } else if dt < BLINK_CLOSE_US + BLINK_HOLD_US {
            1.0
        } else if dt < BLINK_US {
            1.0 - (dt - BLINK_CLOSE_US - BLINK_HOLD_US) as f64 / BLINK_OPEN_US as f64
        } else {
            0.0
        };
        // Eyelids accelerate: ease in and out.
        ease(x) as f32
    }

    /// Eye yaw and pitch at `time_us`, AU (both eyes alike).
    pub fn gaze(&mut self, time_us: i64) -> [f32; 2] {
        if !self.params.gaze {
            return [0.0; 2];
        }
        self.gaze.at(time_us).map(|d| (d * DEG_AU) as f32)
    }

    /// How far in a breath is at `time_us`, 0 (out) ..= 1 (in).
    pub fn breath(&mut self, time_us: i64) -> f32 {
        if !self.params.breathing {
            return 0.0;
        }
        self.breath.at(time_us) as f32
    }

    /// Head drift: pitch, yaw and roll (FAPs 48, 49, 50) at `time_us`, AU.
    pub fn head(&self, time_us: i64) -> [f32; 3] {
        if !self.params.head {
            return [0.0; 3];
        }
        let t = time_us as f32 * 1e-6;
        self.head.map(|waves| {
            waves
                .iter()
                .map(|&(a, p, ph)| a * (std::f32::consts::TAU * t / p + ph).sin())
                .sum()
        })
    }

    /// Sets the FAPs of the parts that are on in `frame`, at its time.
    /// Breathing's head pitch adds to the drift's.
    pub fn apply(&mut self, frame: &mut FapFrame) {
        let t = frame.time_us;
        // Numbers 3..=68: `set` cannot fail.
        if self.params.blinks {
            let c = self.eyelid_closure(t);
            for (fap, full) in [(19, 1024.0), (20, 1024.0), (21, 120.0), (22, 120.0)] {
                let _ = frame.set(fap, full * c);
            }
        }
        if self.params.gaze {
            let [yaw, pitch] = self.gaze(t);
            for (fap, v) in [(23, yaw), (24, yaw), (25, pitch), (26, pitch)] {
                let _ = frame.set(fap, v);
            }
        }
        let mut head = self.head(t);
        if self.params.breathing {
            let b = self.breath(t);
            head[0] += BREATH_HEAD_PITCH_AU * b;
            let _ = frame.set(61, BREATH_NOSTRIL_ENS * b);
            let _ = frame.set(62, BREATH_NOSTRIL_ENS * b);
            let _ = frame.set(48, head[0]);
        }
        if self.params.head {
            for (fap, v) in (48..=50).zip(head) {
                let _ = frame.set(fap, v);
            }
        }
    }

    /// The frame idle life gives at `time_us`.
    pub fn frame_at(&mut self, time_us: i64) -> FapFrame {
        let mut f = FapFrame {
            time_us,
            ..FapFrame::default()
        };
        self.apply(&mut f);
        f
    }
}

/// Idle life as a [`FapSource`]: a frame every 1/fps seconds, for ever or
/// for `duration_us`. Seeks exactly (a frame is a function of its time).
#[derive(Clone, Debug)]
pub struct IdleSource {
    life: IdleLife,
    fps_num: u32,
    fps_den: u32,
    frame: u64,
    duration_us: Option<i64>,
}

impl IdleSource {
    /// Idle life at `fps` (a positive rate of at most 1000) for
    /// `duration_us` (`None`: endless).
    pub fn new(
        params: LifeParams,
        fps: f64,
        duration_us: Option<i64>,
    ) -> Result<IdleSource, SourceError> {
        let (fps_num, fps_den) = StreamInfo::fps_fraction(fps)
            .filter(|_| fps <= 1000.0)
            .ok_or_else(|| {
                SourceError::InvalidConfig(format!("`fps` {fps} is not in (0, 1000]"))
            })?;
        if duration_us.is_some_and(|d| d < 0) {
            return Err(SourceError::InvalidConfig(
                "`duration` is negative".to_string(),
            ));
        }
        Ok(IdleSource {
            life: IdleLife::new(params),
            fps_num,
            fps_den,
            frame: 0,
            duration_us,
        })
    }

    fn time_of(&self, frame: u64) -> i64 {
        (u128::from(frame) * 1_000_000 * u128::from(self.fps_den) / u128::from(self.fps_num))
            .min(i64::MAX as u128) as i64
    }
}

impl FapSource for IdleSource {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: self.fps_num,
            fps_den: self.fps_den,
            duration_us: self.duration_us,
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        let t = self.time_of(self.frame);
        if self.duration_us.is_some_and(|d| t >= d) {
            return Ok(Pull::End);
        }
        self.frame += 1;
        Ok(Pull::Frame(self.life.frame_at(t)))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let t = time_us.max(0) as u128;
        // The first frame at or after `time_us`.
        let per = 1_000_000 * u128::from(self.fps_den);
        let n = (t * u128::from(self.fps_num)).div_ceil(per);
        self.frame = n.min(u128::from(u64::MAX)) as u64;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blinks_close_the_eyes_fully_and_reopen_them() {
        let mut life = IdleLife::new(LifeParams::idle(1));
        let start = (0..60_000_000)
            .step_by(10_000)
            .find_map(|t| life.last_blink_start(t))
            .unwrap();
        let mut life = IdleLife::new(LifeParams::idle(1));
        assert_eq!(life.eyelid_closure(start - 1), 0.0);
        assert_eq!(life.eyelid_closure(start + BLINK_CLOSE_US + 10_000), 1.0);
        assert_eq!(life.eyelid_closure(start + BLINK_US), 0.0);
        let mut off = IdleLife::new(LifeParams {
            blinks: false,
            ..LifeParams::idle(1)
        });
        assert_eq!(off.eyelid_closure(start + BLINK_CLOSE_US + 10_000), 0.0);
    }

    #[test]
    fn a_saccade_lasts_its_main_sequence_time() {
        assert_eq!(saccade_duration_us(10.0), 43_000);
        assert_eq!(saccade_duration_us(0.0), 21_000);
    }

    #[test]
    fn breathing_goes_in_and_out_at_its_rate() {
        let mut life = IdleLife::new(LifeParams::idle(2));
        let samples: Vec<f32> = (0..60_000).map(|k| life.breath(k * 1_000)).collect();
        assert!(samples.iter().all(|b| (0.0..=1.0).contains(b)));
        // Full breaths: count the rises through one half.
        let rises = samples
            .windows(2)
            .filter(|w| w[0] < 0.5 && w[1] >= 0.5)
            .count();
        assert!((13..=17).contains(&rises), "{rises} breaths in a minute");
    }
}
