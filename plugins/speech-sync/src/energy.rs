//! The model-free mode without text, in real time: the jaw follows the
//! energy envelope, the vowel class comes from the first two formants
//! (LPC), and a dip in energy inside speech closes the lips.
//!
//! Latency: frame `k` (at `k / fps`) is sent as soon as the audio up to
//! `k / fps + lookahead` and the rest of the 25 ms analysis window centred
//! there (at most 12.5 ms more) has been pushed, so a frame is late by at
//! most the block it waited for plus the lookahead plus half a window; it
//! never waits for more audio than that. Without a whole frame's audio, [`EnergySource::pull`] answers
//! [`Pull::Pending`].

use std::collections::VecDeque;

use fap_lipsync::coart::{LOW_LEVEL_FAPS, fap1_of, low_level_values};
use fap_lipsync::{VisemeClass, VisemeWeights};
use fap_plugin::{Audio, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::{FapFrame, FapMask};

use crate::SpeechSyncError;
use crate::dsp::{self, HOP, WINDOW};
use crate::wav::SAMPLE_RATE;

/// The options of the energy mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyOptions {
    /// Frames per second.
    pub fps: f64,
    /// How much audio past a frame's time is analysed before it is sent.
    pub lookahead_ms: u32,
    /// Send FAP 1.
    pub visemes: bool,
    /// Send the jaw and lip FAPs.
    pub low_level: bool,
}

impl Default for EnergyOptions {
    fn default() -> Self {
        EnergyOptions {
            fps: 25.0,
            lookahead_ms: crate::DEFAULT_LOOKAHEAD_MS,
            visemes: true,
            low_level: false,
        }
    }
}

/// What one 10 ms analysis frame found.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Analysis {
    energy_db: f32,
    formants: Option<(f32, f32)>,
    zcr: f32,
    /// The loudest energy heard up to this frame (decaying): the level
    /// silence is judged against, as it was known then.
    peak_db: f32,
}

/// Energy 35 dB below the loudest heard so far counts as silence; the
/// mouth is fully open 30 dB above that.
const RANGE_DB: f32 = 35.0;
const OPEN_DB: f32 = 25.0;
/// A frame this much below the loudest of the last 100 ms, inside speech,
/// is a closure.
const DIP_DB: f32 = 12.0;
/// Analysis frames remembered for the dip test (100 ms).
const HISTORY: usize = 10;

/// The vowel class of the first two formants (Hz): Peterson & Barney's
/// averages for American English put /ɑ/ at F1 ≈ 730, /i/ at F1 ≈ 270 with
/// F2 ≈ 2290, /u/ at F2 ≈ 870 and /ɔ/ at F1 ≈ 570, F2 ≈ 840.
pub fn vowel_class(f1: f32, f2: f32) -> VisemeClass {
    if f1 >= 650.0 {
        VisemeClass::Aa
    } else if f2 < 1200.0 {
        if f1 >= 450.0 {
            VisemeClass::O
        } else {
            VisemeClass::U
        }
    } else if f2 >= 1900.0 && f1 < 450.0 {
        VisemeClass::I
    } else {
        VisemeClass::E
    }
}

/// The energy-mode source: PCM (16 kHz mono) in, FAP frames out.
pub struct EnergySource {
    options: EnergyOptions,
    fps_num: u32,
    fps_den: u32,
    /// Samples not yet analysed (from `consumed` on).
    pending: VecDeque<f32>,
    /// Samples pushed in all.
    pushed: u64,
    /// Analysis frames done, in order, the oldest dropped once unused.
    analyses: VecDeque<Analysis>,
    /// The index of `analyses[0]`.
    first_analysis: u64,
    /// The loudest energy heard (dB), slowly decaying.
    peak_db: f32,
    next_frame: u64,
    finished: bool,
    ended: bool,
    audio: Option<Audio>,
    smoothed: VisemeWeights,
    duration_us: Option<i64>,
}

impl EnergySource {
    /// An empty source.
    pub fn new(options: EnergyOptions) -> Result<EnergySource, SpeechSyncError> {
        let (fps_num, fps_den) = StreamInfo::fps_fraction(options.fps)
            .filter(|_| options.fps <= 1000.0)
            .ok_or_else(|| {
                SpeechSyncError::Config(format!(
                    "fps is {}: a positive frame rate of at most 1000 was expected",
                    options.fps
                ))
            })?;
        if options.lookahead_ms > 500 {
            return Err(SpeechSyncError::Config(format!(
                "lookahead_ms is {}: at most 500 was expected",
                options.lookahead_ms
            )));
        }
        if !(options.visemes || options.low_level) {
            return Err(SpeechSyncError::Config(
                "visemes and low_level are both off: the frames would carry nothing".into(),
            ));
        }
        let mut smoothed = [0f32; 15];
        smoothed[0] = 1.0;
        Ok(EnergySource {
            options,
            fps_num,
            fps_den,
            pending: VecDeque::new(),
            pushed: 0,
            analyses: VecDeque::new(),
            first_analysis: 0,
            // A quiet speaking level: before any speech is heard, sound
            // 35 dB below it (-60 dBFS) is silence.
            peak_db: -25.0,
            next_frame: 0,
            finished: false,
            ended: false,
            audio: None,
            smoothed,
            duration_us: None,
        })
    }

    /// The lookahead in microseconds.
    pub fn lookahead_us(&self) -> i64 {
        i64::from(self.options.lookahead_ms) * 1000
    }

    /// Pushes the next block of 16 kHz mono samples (±1).
    pub fn push_pcm(&mut self, samples: &[f32]) {
        if self.finished {
            return;
        }
        self.pending.extend(samples.iter().copied());
        self.pushed += samples.len() as u64;
        self.analyse();
    }

    /// Pushes 16-bit samples (16 kHz mono).
    pub fn push_i16(&mut self, samples: &[i16]) {
        let f: Vec<f32> = samples.iter().map(|&s| f32::from(s) / 32768.0).collect();
        self.push_pcm(&f);
    }

    /// No more audio: the frames up to its end are sent, then `End`.
    pub fn finish(&mut self) {
        if !self.finished {
            self.finished = true;
            self.duration_us = Some(self.pushed as i64 * 1_000_000 / i64::from(SAMPLE_RATE));
        }
    }

    /// The sound returned by [`FapSource::audio`].
    pub fn set_audio(&mut self, audio: Option<Audio>) {
        self.audio = audio;
    }

    fn analyse(&mut self) {
        while self.pending.len() >= WINDOW {
            let window: Vec<f32> = self.pending.iter().take(WINDOW).copied().collect();
            let energy_db = dsp::energy_db(&window);
            let formants = if energy_db > self.peak_db - RANGE_DB + 10.0 {
                dsp::formants(&window)
            } else {
                None
            };
            self.peak_db = (self.peak_db - 0.02).max(energy_db);
            self.analyses.push_back(Analysis {
                energy_db,
                formants,
                zcr: dsp::zero_crossing_rate(&window),
                peak_db: self.peak_db,
            });
            self.pending.drain(..HOP);
        }
    }

    fn frame_time_us(&self, k: u64) -> i64 {
        (k as i128 * 1_000_000 * i128::from(self.fps_den) / i128::from(self.fps_num)) as i64
    }

    /// The index of the analysis frame centred nearest `t_us`.
    fn analysis_at(t_us: i64) -> u64 {
        let centre = (dsp::WINDOW as i64 / 2) * 1_000_000 / i64::from(SAMPLE_RATE);
        ((t_us - centre).max(0) / dsp::HOP_US) as u64
    }

    fn weights_at(&mut self, t_us: i64) -> VisemeWeights {
        let mut w = [0f32; 15];
        let wanted_last = Self::analysis_at(t_us + self.lookahead_us());
        let have = self.first_analysis + self.analyses.len() as u64;
        let at = Self::analysis_at(t_us).min(have.saturating_sub(1));
        let last = wanted_last.min(have.saturating_sub(1));
        let get = |i: u64| -> Option<&Analysis> {
            i.checked_sub(self.first_analysis)
                .and_then(|k| self.analyses.get(k as usize))
        };
        let Some(now) = get(at).copied() else {
            w[0] = 1.0;
            return w;
        };
        // The loudest of the frame's past 100 ms and its lookahead.
        let around = (at.saturating_sub(HISTORY as u64)..=last)
            .filter_map(|i| get(i).map(|a| a.energy_db))
            .fold(f32::NEG_INFINITY, f32::max);
        // The level as known at the lookahead's edge, so that pushing the
        // audio in any blocks gives the same frames.
        let peak_db = get(last).map_or(now.peak_db, |a| a.peak_db);
        let floor = peak_db - RANGE_DB;
        let open = ((now.energy_db - floor) / OPEN_DB).clamp(0.0, 1.0);
        let in_speech = around > floor + 10.0;
        if in_speech && now.energy_db < around - DIP_DB {
            // A closure: a plosive or nasal between louder sounds.
            w[VisemeClass::Pp.number() as usize] = 1.0;
            return w;
        }
        let class = match now.formants {
            _ if now.zcr > 0.3 => VisemeClass::Ss,
            Some((f1, f2)) => vowel_class(f1, f2),
            None => VisemeClass::E,
        };
        w[class.number() as usize] = open;
        w[0] = 1.0 - open;
        w
    }

    fn forget_before(&mut self, t_us: i64) {
        let keep_from = Self::analysis_at(t_us).saturating_sub(HISTORY as u64 + 1);
        while self.first_analysis < keep_from && !self.analyses.is_empty() {
            self.analyses.pop_front();
            self.first_analysis += 1;
        }
    }
}

impl FapSource for EnergySource {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: self.fps_num,
            fps_den: self.fps_den,
            duration_us: self.duration_us,
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.ended {
            return Ok(Pull::End);
        }
        let t = self.frame_time_us(self.next_frame);
        let heard_us = self.pushed as i64 * 1_000_000 / i64::from(SAMPLE_RATE);
        if self.finished {
            if t > heard_us {
                self.ended = true;
                return Ok(Pull::End);
            }
        } else {
            // The analysis window centred at t + lookahead must be whole, so
            // that a frame never depends on how the audio was cut in blocks.
            let last = Self::analysis_at(t + self.lookahead_us());
            let needed = last * HOP as u64 + WINDOW as u64;
            if heard_us < t + self.lookahead_us() || self.pushed < needed {
                return Ok(Pull::Pending);
            }
        }
        let target = self.weights_at(t);
        // One-pole smoothing (time constant of about 30 ms): the mouth
        // moves, it does not jump; closures pass through at once.
        let a = if target[VisemeClass::Pp.number() as usize] > 0.5 {
            1.0
        } else {
            let dt = 1.0 / self.options.fps as f32;
            1.0 - (-dt / 0.03).exp()
        };
        for (s, t) in self.smoothed.iter_mut().zip(target) {
            *s += a * (t - *s);
        }
        let mut frame = FapFrame {
            time_us: t,
            ..FapFrame::default()
        };
        if self.options.visemes {
            frame.mask.set(1, true);
            frame.viseme = fap1_of(&self.smoothed);
        }
        if self.options.low_level {
            for (fap, v) in LOW_LEVEL_FAPS.iter().zip(low_level_values(&self.smoothed)) {
                // The FAP numbers are the fixed low-level ones.
                let _ = frame.set(*fap, v);
            }
        }
        let _: FapMask = frame.mask;
        self.forget_before(t);
        self.next_frame += 1;
        Ok(Pull::Frame(frame))
    }

    fn seek(&mut self, _time_us: i64) -> Result<(), SourceError> {
        Err(SourceError::Unsupported("seeking the energy mode"))
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        Ok(self.audio.clone())
    }
}
