//! [`PhonemeTrackSource`]: timed phonemes in, coarticulated FAP frames out.

use std::collections::VecDeque;

use fap_source::{Audio, FapFrame, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::FapMask;

use crate::coart::{
    self, DominanceModel, LOW_LEVEL_FAPS, Segment, VisemeWeights, fap1_of, low_level_values,
};
use crate::tables::{Alphabet, UnknownPhoneme, articulation_of};
use crate::viseme::{Articulation, DIPHTHONG_SPLIT, VisemeClass};

/// One phoneme with its interval, in microseconds from the start of the
/// utterance.
#[derive(Clone, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct TimedPhoneme {
    /// When it starts (≥ 0).
    pub start_us: i64,
    /// When it ends (≥ `start_us`).
    pub end_us: i64,
    /// Its name in the track's [`Alphabet`].
    pub phoneme: String,
}

impl TimedPhoneme {
    /// A phoneme from `start_us` to `end_us`.
    pub fn new(start_us: i64, end_us: i64, phoneme: impl Into<String>) -> TimedPhoneme {
        TimedPhoneme {
            start_us,
            end_us,
            phoneme: phoneme.into(),
        }
    }
}

/// How visemes blend in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Coarticulation {
    /// Cohen & Massaro's dominance model ([`crate::coart`]).
    Dominance(DominanceModel),
    /// Plain keyframe blending, to compare: each phoneme's viseme held over
    /// its core, linear transitions between neighbours, nothing spreads
    /// further. Uses the model's `window_us` as lookahead and `ramp_us` as
    /// the transition half-width.
    Keyframe(DominanceModel),
}

impl Coarticulation {
    /// The model's parameters (a keyframe track uses its window and ramp).
    pub fn model(&self) -> &DominanceModel {
        match self {
            Coarticulation::Dominance(m) | Coarticulation::Keyframe(m) => m,
        }
    }
}

impl Default for Coarticulation {
    fn default() -> Self {
        Coarticulation::Dominance(DominanceModel::default())
    }
}

/// What to do with a phoneme that is in no table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnUnknown {
    /// [`PhonemeTrackSource::push`] refuses it with
    /// [`LipSyncError::Unknown`] (the default).
    #[default]
    Error,
    /// It is kept as a transparent segment (its neighbours show) and listed
    /// in [`PhonemeTrackSource::unknowns`] with its index and time.
    Collect,
}

/// The options of a lip-sync track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LipSyncOptions {
    /// Frames per second (positive, at most 1000).
    pub fps: f64,
    /// How visemes blend ([`Coarticulation::Dominance`] by default).
    pub model: Coarticulation,
    /// Send FAP 1 (two visemes and a blend) in every frame (default true).
    pub visemes: bool,
    /// Send the jaw and lip FAPs of [`coart::LOW_LEVEL_FAPS`] as well, for
    /// models with low-level FATs (default false). A model with both viseme
    /// and low-level tables adds the two, so most callers want one of
    /// `visemes` and `low_level`.
    pub low_level: bool,
    /// After the last phoneme the track goes on with silence until it has
    /// ended on at least this much silence (default: the model's window,
    /// which makes the last frame exactly neutral), rounded up to a whole
    /// frame. 0 ends the track at the last phoneme's end.
    pub closing_us: i64,
    /// After [`PhonemeTrackSource::stop`], how long the mouth takes back to
    /// neutral (default 120 ms, at least one frame).
    pub release_us: i64,
    /// Unknown phonemes: refused or collected.
    pub on_unknown: OnUnknown,
    /// With the dominance model, make the lips close at every p, b, m
    /// (default true). The dominance model alone blends a short bilabial
    /// with its open neighbours (about 70 % closed for a 60 ms /p/ between
    /// long /ɑː/s); `content-sources.md` §1.5 proposes a hard constraint.
    /// Here it is a continuous one: over each bilabial's core the weights
    /// are mixed towards viseme 1 (PP) alone, the mix rising and falling
    /// as a raised cosine over the segment's ramp ([`DominanceModel::ramp_us`]
    /// beyond each end), so the lips close fully and the track stays
    /// continuous.
    pub bilabial_closure: bool,
}

impl Default for LipSyncOptions {
    fn default() -> Self {
        LipSyncOptions {
            fps: 25.0,
            model: Coarticulation::default(),
            visemes: true,
            low_level: false,
            closing_us: DominanceModel::default().window_us,
            release_us: 120_000,
            on_unknown: OnUnknown::Error,
            bilabial_closure: true,
        }
    }
}

impl LipSyncOptions {
    /// Defaults at `fps` frames per second.
    pub fn at_fps(fps: f64) -> LipSyncOptions {
        LipSyncOptions {
            fps,
            ..LipSyncOptions::default()
        }
    }

    /// The same options with plain keyframe blending instead of dominance.
    pub fn keyframe(mut self) -> LipSyncOptions {
        self.model = Coarticulation::Keyframe(*self.model.model());
        self
    }
}

/// Why a track refused its options or a phoneme.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LipSyncError {
    /// The options cannot be used; the message names the field.
    #[error("invalid lip-sync options: {0}")]
    InvalidOptions(String),
    /// A phoneme in no table (with [`OnUnknown::Error`]).
    #[error(transparent)]
    Unknown(#[from] UnknownPhoneme),
    /// A phoneme with a negative start or an end before its start.
    #[error("phoneme {} ({:?}) has the interval {start_us}..{end_us} µs: a start of at least 0 and an end not before it were expected", index + 1, phoneme)]
    BadInterval {
        /// 0-based index among the phonemes pushed.
        index: usize,
        /// Its name.
        phoneme: String,
        /// Its start.
        start_us: i64,
        /// Its end.
        end_us: i64,
    },
    /// A phoneme that starts before the one pushed before it.
    #[error("phoneme {} ({:?}) starts at {start_us} µs, before the previous one ({previous_start_us} µs): phonemes must come in time order", index + 1, phoneme)]
    OutOfOrder {
        /// 0-based index among the phonemes pushed.
        index: usize,
        /// Its name.
        phoneme: String,
        /// Its start.
        start_us: i64,
        /// The previous phoneme's start.
        previous_start_us: i64,
    },
    /// A push after [`PhonemeTrackSource::finish`] or
    /// [`PhonemeTrackSource::stop`].
    #[error("the track is already finished or stopped")]
    Finished,
}

impl From<LipSyncError> for SourceError {
    fn from(e: LipSyncError) -> SourceError {
        match e {
            LipSyncError::InvalidOptions(m) => SourceError::InvalidConfig(m),
            other => SourceError::malformed(other),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Release {
    first_frame: u64,
    frames: u64,
    from: VisemeWeights,
}

/// A streaming [`FapSource`] over timed phonemes.
///
/// Build it from a whole list ([`PhonemeTrackSource::from_phonemes`]) or
/// feed it as phonemes arrive ([`push`](Self::push), then
/// [`finish`](Self::finish)); `pull` answers [`Pull::Pending`] while the
/// next frame's lookahead (the model's window) is not yet covered by pushed
/// phonemes. Frames are at `k / fps` from 0; gaps between phonemes, the time
/// before the first and the closing tail ([`LipSyncOptions::closing_us`])
/// are silence. [`stop`](Self::stop) interrupts: the next frame already
/// leaves the utterance and the mouth returns to neutral over
/// [`LipSyncOptions::release_us`].
///
/// Memory is bounded by the window: segments behind it are dropped.
pub struct PhonemeTrackSource {
    alphabet: Alphabet,
    options: LipSyncOptions,
    fps_num: u32,
    fps_den: u32,
    segments: VecDeque<Segment>,
    /// The last key dropped from `segments` (keyframe blending needs the key
    /// before the frame).
    prev_key: Option<(i64, VisemeClass)>,
    pushed: usize,
    previous_start_us: i64,
    last_end_us: i64,
    trailing_silence_us: i64,
    finished_at_us: Option<i64>,
    next_frame: u64,
    last_weights: VisemeWeights,
    release: Option<Release>,
    ended: bool,
    unknowns: Vec<UnknownPhoneme>,
    audio: Option<Audio>,
    /// Keep only the last segment (a track that only measures its length).
    probe: bool,
    /// Keep every segment (a track built whole), so it can seek back.
    keep_all: bool,
}

fn silence_weights() -> VisemeWeights {
    let mut w = [0f32; 15];
    w[0] = 1.0;
    w
}

impl PhonemeTrackSource {
    /// An empty, unfinished track of phonemes in `alphabet`.
    pub fn new(alphabet: Alphabet, options: LipSyncOptions) -> Result<Self, LipSyncError> {
        let (fps_num, fps_den) = StreamInfo::fps_fraction(options.fps)
            .filter(|_| options.fps <= 1000.0)
            .ok_or_else(|| {
                LipSyncError::InvalidOptions(format!(
                    "fps is {}: a positive frame rate of at most 1000 was expected",
                    options.fps
                ))
            })?;
        options
            .model
            .model()
            .check()
            .map_err(LipSyncError::InvalidOptions)?;
        if !(0..=60_000_000).contains(&options.closing_us) {
            return Err(LipSyncError::InvalidOptions(
                "closing_us must be in 0..=60,000,000".into(),
            ));
        }
        if !(0..=10_000_000).contains(&options.release_us) {
            return Err(LipSyncError::InvalidOptions(
                "release_us must be in 0..=10,000,000".into(),
            ));
        }
        if !(options.visemes || options.low_level) {
            return Err(LipSyncError::InvalidOptions(
                "visemes and low_level are both off: the frames would carry nothing".into(),
            ));
        }
        Ok(PhonemeTrackSource {
            alphabet,
            options,
            fps_num,
            fps_den,
            segments: VecDeque::new(),
            prev_key: None,
            pushed: 0,
            previous_start_us: 0,
            last_end_us: 0,
            trailing_silence_us: 0,
            finished_at_us: None,
            next_frame: 0,
            last_weights: silence_weights(),
            release: None,
            ended: false,
            unknowns: Vec::new(),
            audio: None,
            probe: false,
            keep_all: false,
        })
    }

    /// A finished track of `phonemes`.
    pub fn from_phonemes(
        alphabet: Alphabet,
        options: LipSyncOptions,
        phonemes: impl IntoIterator<Item = TimedPhoneme>,
    ) -> Result<Self, LipSyncError> {
        let mut track = PhonemeTrackSource::new(alphabet, options)?;
        // Everything is held anyway: keep it, so the track can seek back.
        track.keep_all = true;
        for p in phonemes {
            track.push(p)?;
        }
        track.finish();
        Ok(track)
    }

    /// The length (as [`FapSource::info`] gives it once finished) of a
    /// track of `phonemes`, measured without keeping them: memory stays
    /// constant however long the input. Phonemes the track would refuse are
    /// refused here too.
    pub fn duration_of(
        alphabet: Alphabet,
        options: LipSyncOptions,
        phonemes: impl IntoIterator<Item = TimedPhoneme>,
    ) -> Result<i64, LipSyncError> {
        let mut track = PhonemeTrackSource::new(alphabet, options)?;
        track.probe = true;
        for p in phonemes {
            track.push(p)?;
        }
        track.finish();
        Ok(track
            .info()
            .duration_us
            .expect("a finished track knows its length"))
    }

    /// Keeps every segment from now on, so the track can seek back (what
    /// [`PhonemeTrackSource::from_phonemes`] does).
    pub(crate) fn keep_everything(&mut self) {
        self.keep_all = true;
    }

    /// The alphabet phoneme names are looked up in.
    pub fn alphabet(&self) -> Alphabet {
        self.alphabet
    }

    /// The options.
    pub fn options(&self) -> &LipSyncOptions {
        &self.options
    }

    /// How far past a frame the pushed phonemes must reach before it can be
    /// computed.
    pub fn lookahead_us(&self) -> i64 {
        self.options.model.model().window_us
    }

    /// The time of the next frame `pull` gives.
    pub fn next_frame_time_us(&self) -> i64 {
        self.frame_time(self.next_frame)
    }

    /// Phonemes kept as transparent because they are in no table (with
    /// [`OnUnknown::Collect`]), with their index and start time.
    pub fn unknowns(&self) -> &[UnknownPhoneme] {
        &self.unknowns
    }

    /// The weight of every viseme class (index = viseme number) in the
    /// last frame pulled (silence before the first): the whole mixture,
    /// of which FAP 1 carries the two strongest ([`coart::fap1_of`]). A
    /// renderer with a morph target per viseme (the Oculus set of 15) can
    /// use it directly.
    pub fn weights(&self) -> &VisemeWeights {
        &self.last_weights
    }

    /// Whether [`finish`](Self::finish) or [`stop`](Self::stop) was called.
    pub fn is_finished(&self) -> bool {
        self.finished_at_us.is_some() || self.release.is_some()
    }

    /// The audio [`FapSource::audio`] returns (a TTS source that wraps the
    /// track sets the speech it synthesised).
    pub fn set_audio(&mut self, audio: Option<Audio>) {
        self.audio = audio;
    }

    fn frame_time(&self, k: u64) -> i64 {
        let num = i128::from(self.fps_num);
        let t = (i128::from(k) * 1_000_000 * i128::from(self.fps_den) + num / 2) / num;
        i64::try_from(t).unwrap_or(i64::MAX)
    }

    fn add_segment(&mut self, s: Segment) {
        if s.end_us <= s.start_us {
            return;
        }
        let silent = s.class == VisemeClass::Silence && !s.transparent;
        // Neighbouring silences stay two segments: merging them would move
        // the first one's centre, and so frames already given.
        if silent {
            self.trailing_silence_us += s.end_us - s.start_us;
        } else {
            self.trailing_silence_us = 0;
        }
        self.last_end_us = self.last_end_us.max(s.end_us);
        self.segments.push_back(s);
        if self.probe && self.segments.len() > 1 {
            self.segments.pop_front();
        }
    }

    /// Adds the next phoneme. Phonemes come in time order; a gap before it
    /// is silence, an overlap with the previous one is cut from its start.
    /// A refused phoneme (unknown with [`OnUnknown::Error`], a bad interval,
    /// out of order) changes nothing, so the caller may go on.
    pub fn push(&mut self, phoneme: TimedPhoneme) -> Result<(), LipSyncError> {
        if self.is_finished() {
            return Err(LipSyncError::Finished);
        }
        let index = self.pushed;
        let TimedPhoneme {
            start_us,
            end_us,
            phoneme: name,
        } = phoneme;
        if start_us < 0 || end_us < start_us {
            return Err(LipSyncError::BadInterval {
                index,
                phoneme: name,
                start_us,
                end_us,
            });
        }
        if index > 0 && start_us < self.previous_start_us {
            return Err(LipSyncError::OutOfOrder {
                index,
                phoneme: name,
                start_us,
                previous_start_us: self.previous_start_us,
            });
        }
        let articulation = match articulation_of(self.alphabet, &name) {
            Ok(a) => a,
            Err(mut u) => {
                u.index = Some(index);
                u.start_us = Some(start_us);
                match self.options.on_unknown {
                    OnUnknown::Error => return Err(LipSyncError::Unknown(u)),
                    OnUnknown::Collect => {
                        self.unknowns.push(u);
                        Articulation::Transparent
                    }
                }
            }
        };
        self.pushed += 1;
        self.previous_start_us = start_us;
        let start = start_us.max(self.last_end_us);
        if start > self.last_end_us {
            self.add_segment(Segment {
                start_us: self.last_end_us,
                end_us: start,
                class: VisemeClass::Silence,
                transparent: false,
            });
        }
        if end_us <= start {
            return Ok(());
        }
        match articulation {
            Articulation::Transparent => self.add_segment(Segment {
                start_us: start,
                end_us,
                class: VisemeClass::Silence,
                transparent: true,
            }),
            Articulation::Visemes(vs) => {
                let n = vs.len().max(1);
                let dur = (end_us - start) as f64;
                let mut t = start;
                for (i, &v) in vs.iter().enumerate() {
                    let until = if i + 1 == n {
                        end_us
                    } else {
                        // The first takes DIPHTHONG_SPLIT, the rest share the remainder.
                        let first = DIPHTHONG_SPLIT * dur;
                        let share = (dur - first) / (n - 1) as f64;
                        start + (first + share * i as f64).round() as i64
                    };
                    self.add_segment(Segment {
                        start_us: t,
                        end_us: until,
                        class: v,
                        transparent: false,
                    });
                    t = until;
                }
            }
        }
        Ok(())
    }

    /// No more phonemes: the track closes with silence
    /// ([`LipSyncOptions::closing_us`]) and ends. Idempotent.
    pub fn finish(&mut self) {
        if self.is_finished() {
            return;
        }
        let mut end = self.last_end_us;
        if self.options.closing_us > 0 {
            let need = (self.options.closing_us - self.trailing_silence_us).max(0);
            // Round up to a frame, so the last frame is at the very end.
            let period = self.frame_time(1).max(1);
            let target = end + need;
            let k = (target + period - 1) / period;
            let mut rounded = self.frame_time(k as u64);
            while rounded < target {
                rounded = self.frame_time(k as u64 + 1);
            }
            if rounded > end {
                self.add_segment(Segment {
                    start_us: end,
                    end_us: rounded,
                    class: VisemeClass::Silence,
                    transparent: false,
                });
                end = rounded;
            }
        }
        self.finished_at_us = Some(end);
    }

    /// Interrupts the utterance: phonemes not yet shown are dropped, the
    /// next frame already moves away from the speech, and the mouth reaches
    /// neutral within [`LipSyncOptions::release_us`] (a raised-cosine ramp
    /// from the last frame's shape, at least one frame), then the source
    /// ends. Idempotent; a later push is refused.
    pub fn stop(&mut self) {
        if self.release.is_some() || self.ended {
            return;
        }
        let period = self.frame_time(1).max(1);
        let frames = ((self.options.release_us + period - 1) / period).max(1) as u64;
        self.release = Some(Release {
            first_frame: self.next_frame,
            frames,
            from: self.last_weights,
        });
        self.segments.clear();
    }

    fn has_key_after(&self, t: i64) -> bool {
        let ramp = self.options.model.model().ramp_us;
        self.segments
            .iter()
            .rev()
            .any(|s| !s.transparent && s.core(ramp).1 > t)
    }

    fn weights_at(&mut self, t: i64) -> VisemeWeights {
        let model = *self.options.model.model();
        // Segments wholly behind the window can no longer matter: a
        // streamed track forgets them, a whole one skips them.
        while let Some(front) = self.segments.front() {
            if !self.keep_all
                && front.core(model.ramp_us).1 + model.window_us < t
                && self.segments.len() > 1
            {
                let s = self.segments.pop_front().expect("front exists");
                if !s.transparent {
                    self.prev_key = Some((s.core(model.ramp_us).1, s.class));
                }
            } else {
                break;
            }
        }
        // Segments are contiguous and in order: none ending a window before t reaches it.
        let first = self
            .segments
            .partition_point(|s| s.end_us.saturating_add(model.window_us) < t);
        match self.options.model {
            Coarticulation::Dominance(m) => {
                // None starting past the window reaches t either.
                let reach = t.saturating_add(m.window_us);
                let near = self
                    .segments
                    .range(first..)
                    .take_while(|s| s.start_us < reach);
                let mut w = coart::dominance_weights(&m, near.clone(), t);
                if self.options.bilabial_closure {
                    let b = near
                        .filter(|s| s.class == VisemeClass::Pp && !s.transparent)
                        .map(|s| coart::closure(s, m.ramp_us, t))
                        .fold(0f32, f32::max);
                    if b > 0.0 {
                        for (i, x) in w.iter_mut().enumerate() {
                            *x = *x * (1.0 - b) + if i == 1 { b } else { 0.0 };
                        }
                    }
                }
                w
            }
            Coarticulation::Keyframe(m) => {
                // The key before t: the last keyed segment skipped, or forgotten.
                let before = self
                    .segments
                    .range(..first)
                    .rev()
                    .find(|s| !s.transparent)
                    .map(|s| (s.core(m.ramp_us).1, s.class));
                let mut keys: Vec<(i64, VisemeClass)> =
                    before.or(self.prev_key).into_iter().collect();
                for s in self.segments.range(first..).filter(|s| !s.transparent) {
                    let (c0, c1) = s.core(m.ramp_us);
                    keys.push((c0, s.class));
                    if c1 > c0 {
                        keys.push((c1, s.class));
                    }
                    // The first key after t is the last one needed.
                    if c0 > t {
                        break;
                    }
                }
                coart::keyframe_weights(&keys, t)
            }
        }
    }

    fn frame(&self, t: i64, weights: &VisemeWeights) -> FapFrame {
        let mut frame = FapFrame {
            time_us: t,
            mask: FapMask::default(),
            ..FapFrame::default()
        };
        if self.options.visemes {
            frame.mask.set(1, true);
            frame.viseme = fap1_of(weights);
        }
        if self.options.low_level {
            for (fap, value) in LOW_LEVEL_FAPS.iter().zip(low_level_values(weights)) {
                frame
                    .set(*fap, value)
                    .expect("LOW_LEVEL_FAPS are low-level FAP numbers");
            }
        }
        frame
    }
}

impl FapSource for PhonemeTrackSource {
    fn info(&self) -> StreamInfo {
        let period = self.frame_time(1);
        StreamInfo {
            fps_num: self.fps_num,
            fps_den: self.fps_den,
            duration_us: self.finished_at_us.map(|end| end + period),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.ended {
            return Ok(Pull::End);
        }
        let k = self.next_frame;
        let t = self.frame_time(k);
        if let Some(r) = self.release {
            let j = k - r.first_frame;
            if j >= r.frames {
                self.ended = true;
                return Ok(Pull::End);
            }
            let x = (j + 1) as f64 / r.frames as f64;
            let a = (0.5 - 0.5 * (std::f64::consts::PI * x).cos()) as f32;
            let mut w = r.from.map(|v| v * (1.0 - a));
            w[0] += a;
            if j + 1 == r.frames {
                w = silence_weights();
            }
            self.next_frame += 1;
            self.last_weights = w;
            return Ok(Pull::Frame(self.frame(t, &w)));
        }
        match self.finished_at_us {
            Some(end) if t > end => {
                self.ended = true;
                return Ok(Pull::End);
            }
            Some(_) => {}
            None => {
                let covered = t.saturating_add(self.lookahead_us()) <= self.last_end_us
                    && (matches!(self.options.model, Coarticulation::Dominance(_))
                        || self.has_key_after(t));
                if !covered {
                    return Ok(Pull::Pending);
                }
            }
        }
        let w = self.weights_at(t);
        self.next_frame += 1;
        self.last_weights = w;
        Ok(Pull::Frame(self.frame(t, &w)))
    }

    /// A track built whole ([`PhonemeTrackSource::from_phonemes`]) seeks
    /// anywhere; a pushed one only forward (it forgets what it has shown);
    /// a stopped one not at all.
    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        if self.release.is_some() {
            return Err(SourceError::Unsupported("seeking a stopped track"));
        }
        // The first frame at or after time_us.
        let num = i128::from(self.fps_num);
        let den = i128::from(self.fps_den) * 1_000_000;
        let t = i128::from(time_us.max(0));
        let mut k = u64::try_from((t * num + den - 1) / den).unwrap_or(u64::MAX);
        while k > 0 && self.frame_time(k - 1) >= time_us {
            k -= 1;
        }
        while self.frame_time(k) < time_us {
            k += 1;
        }
        if k < self.next_frame && !self.keep_all {
            return Err(SourceError::Unsupported("seeking back in a streamed track"));
        }
        self.next_frame = k;
        self.ended = false;
        Ok(())
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        Ok(self.audio.clone())
    }
}
