//! The timeline: pulls frames from a [`FapSource`] and resamples them to an
//! output frame rate.

use fap_source::{FapSource, SourceError, StreamInfo};

use crate::state::FapState;

/// Why playing a stream failed.
#[derive(Debug, thiserror::Error)]
pub enum TimelineError {
    /// The source reported an error.
    #[error("the FAP source failed: {0}")]
    Source(#[from] SourceError),
    /// The output frame rate is not a positive number.
    #[error("invalid output frame rate {num}/{den}: both must be positive")]
    InvalidFrameRate {
        /// Numerator of the requested rate (`num / den` frames a second).
        num: u32,
        /// Denominator of the requested rate.
        den: u32,
    },
    /// A source frame came earlier than the one before it.
    #[error(
        "source frame at {found_us} us comes after a frame at {previous_us} us: frames must be in time order"
    )]
    OutOfOrder {
        /// Time of the frame before, in microseconds.
        previous_us: i64,
        /// Time of the offending frame, in microseconds.
        found_us: i64,
    },
    /// A seek back in time on a source that can neither seek nor restart.
    #[error(
        "cannot seek back from {from_us} us to {to_us} us: the FAP source supports neither seeking nor restarting"
    )]
    CannotSeekBack {
        /// Where the timeline was, in microseconds.
        from_us: i64,
        /// The earlier time asked for, in microseconds.
        to_us: i64,
    },
    /// A live source sent no frame for this long ([`Timeline::record`]).
    #[error("the FAP source sent no frame for {waited_s} s")]
    Stalled {
        /// How long the timeline waited, in seconds.
        waited_s: f64,
    },
}

/// One output frame of a [`Timeline`].
#[derive(Clone, Debug, PartialEq)]
pub struct OutputFrame {
    /// 0, 1, 2, ... at the output frame rate.
    pub index: u64,
    /// `index * fps_den / fps_num` seconds, in microseconds (rounded down).
    pub time_us: i64,
    /// The FAP values at `time_us`.
    pub state: FapState,
}

/// The answer to one [`Timeline::step`].
// Boxing the frame would cost an allocation per output frame for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// The next output frame.
    Frame(OutputFrame),
    /// The source has no frame yet (a live source); ask again later.
    Pending,
    /// Every output frame has been given.
    End,
}

/// Resamples a source's frames to `fps_num / fps_den` output frames a
/// second.
///
/// - Output frame `k` is at `t_k = k * fps_den / fps_num` s. When the source
///   knows its duration `d`, the frames are those with `t_k < d`; otherwise
///   those up to the last source frame's time (inclusive).
/// - Each source frame updates a running [`FapState`] (masked-off FAPs hold
///   their value). Between two source frames at `ta <= t < tb` the state is
///   [`FapState::lerp`] of the two running states at
///   `(t - ta) / (tb - ta)`: every low-level FAP linearly, and viseme
///   weights and expression intensities linearly (the selects themselves
///   never interpolate: see [`FapState`]).
/// - Before the first source frame the first frame's state holds; after the
///   last, the last one's.
/// - Two source frames at the same time: the later one wins. A frame earlier
///   than its predecessor is an error.
pub struct Timeline<S> {
    source: S,
    info: StreamInfo,
    fps_num: u32,
    fps_den: u32,
    next_index: u64,
    running: FapState,
    last_time: Option<i64>,
    /// The latest source frame at or before the current output time.
    before: Option<(i64, FapState)>,
    /// The first source frame after it.
    after: Option<(i64, FapState)>,
    source_ended: bool,
    finished: bool,
}

impl<S: FapSource> Timeline<S> {
    /// A timeline over `source` at `fps_num / fps_den` output frames a second.
    pub fn new(source: S, fps_num: u32, fps_den: u32) -> Result<Self, TimelineError> {
        if fps_num == 0 || fps_den == 0 {
            return Err(TimelineError::InvalidFrameRate {
                num: fps_num,
                den: fps_den,
            });
        }
        let info = source.info();
        Ok(Timeline {
            source,
            info,
            fps_num,
            fps_den,
            next_index: 0,
            running: FapState::default(),
            last_time: None,
            before: None,
            after: None,
            source_ended: false,
            finished: false,
        })
    }

    /// A timeline at the source's own frame rate.
    pub fn at_source_rate(source: S) -> Result<Self, TimelineError> {
        let info = source.info();
        Self::new(source, info.fps_num, info.fps_den)
    }

    /// What the source said about its stream.
    pub fn info(&self) -> &StreamInfo {
        &self.info
    }

    /// The number of output frames, when the source knows its duration.
    pub fn frame_count(&self) -> Option<u64> {
        let d = self.info.duration_us?;
        if d <= 0 {
            return Some(0);
        }
        // Smallest k with t_k >= d, i.e. the count of t_k < d.
        let per = 1_000_000u128 * u128::from(self.fps_den);
        let k = (d as u128 * u128::from(self.fps_num)).div_ceil(per);
        Some(k as u64)
    }

    /// The time of output frame `index`, in microseconds.
    pub fn time_of(&self, index: u64) -> i64 {
        let t = u128::from(index) * 1_000_000 * u128::from(self.fps_den) / u128::from(self.fps_num);
        i64::try_from(t).unwrap_or(i64::MAX)
    }

    /// The source, for example to ask for its audio.
    pub fn source_mut(&mut self) -> &mut S {
        &mut self.source
    }

    /// The first output frame at or after `time_us` (0 for times before 0).
    pub fn index_at(&self, time_us: i64) -> u64 {
        if time_us <= 0 {
            return 0;
        }
        let per = 1_000_000u128 * u128::from(self.fps_den);
        let k = (time_us as u128 * u128::from(self.fps_num)).div_ceil(per);
        u64::try_from(k).unwrap_or(u64::MAX)
    }

    /// Moves so that the next [`Timeline::step`] gives the first output
    /// frame at or after `time_us`.
    pub fn seek(&mut self, time_us: i64) -> Result<(), TimelineError> {
        self.seek_to_frame(self.index_at(time_us))
    }

    /// Moves so that the next [`Timeline::step`] gives output frame `index`.
    ///
    /// - Forward (`index` at or after the next frame) the timeline reads on
    ///   through the source, applying every frame it skips: the frames that
    ///   follow are exactly those a full play gives, on any source.
    /// - Back, it asks the source to [`FapSource::seek`] to one source frame
    ///   before the target (so the frame before it is there to interpolate
    ///   from) and starts the running state from neutral there: the result
    ///   is exact when the frames from that point on carry every FAP that
    ///   matters (as `facekit_demo::sequence`'s do); a FAP masked off in all
    ///   of them reads neutral, not the value an earlier frame left.
    /// - A source whose `seek` is unsupported is restarted with `seek(0)`
    ///   where it supports that, and read forward (exact); one that supports
    ///   neither gives [`TimelineError::CannotSeekBack`] and is left as it
    ///   was.
    pub fn seek_to_frame(&mut self, index: u64) -> Result<(), TimelineError> {
        if index >= self.next_index {
            self.next_index = index;
            return Ok(());
        }
        let target = self.time_of(index);
        let period = (1_000_000u64 * u64::from(self.info.fps_den))
            .div_ceil(u64::from(self.info.fps_num.max(1)));
        let from = target
            .saturating_sub(i64::try_from(period).unwrap_or(i64::MAX))
            .max(0);
        match self.source.seek(from) {
            Ok(()) => {}
            Err(SourceError::Unsupported(_)) => match self.source.seek(0) {
                Ok(()) => {}
                Err(SourceError::Unsupported(_)) => {
                    return Err(TimelineError::CannotSeekBack {
                        from_us: self.time_of(self.next_index),
                        to_us: target,
                    });
                }
                Err(e) => return Err(e.into()),
            },
            Err(e) => return Err(e.into()),
        }
        self.next_index = index;
        self.running = FapState::default();
        self.last_time = None;
        self.before = None;
        self.after = None;
        self.source_ended = false;
        self.finished = false;
        Ok(())
    }

    /// The next output frame, `Pending` when a live source has nothing yet,
    /// or `End`.
    pub fn step(&mut self) -> Result<Step, TimelineError> {
        if self.finished {
            return Ok(Step::End);
        }
        let t = self.time_of(self.next_index);
        if let Some(d) = self.info.duration_us
            && t >= d
        {
            self.finished = true;
            return Ok(Step::End);
        }
        loop {
            match &self.after {
                Some((tb, _)) if *tb > t => break,
                Some(_) => self.before = self.after.take(),
                None if self.source_ended => break,
                None => match self.source.pull()? {
                    fap_source::Pull::Frame(f) => {
                        if let Some(prev) = self.last_time
                            && f.time_us < prev
                        {
                            return Err(TimelineError::OutOfOrder {
                                previous_us: prev,
                                found_us: f.time_us,
                            });
                        }
                        self.last_time = Some(f.time_us);
                        self.running.apply(&f);
                        self.after = Some((f.time_us, self.running.clone()));
                    }
                    fap_source::Pull::Pending => return Ok(Step::Pending),
                    fap_source::Pull::End => self.source_ended = true,
                },
            }
        }
        let state = match (&self.before, &self.after) {
            (Some((ta, a)), Some((tb, b))) => {
                let u = ((t - ta) as f64 / (tb - ta) as f64) as f32;
                FapState::lerp(a, b, u)
            }
            (Some((ta, a)), None) => {
                if self.info.duration_us.is_none() && t > *ta {
                    self.finished = true;
                    return Ok(Step::End);
                }
                a.clone()
            }
            (None, Some((_, b))) => b.clone(),
            (None, None) => {
                self.finished = true;
                return Ok(Step::End);
            }
        };
        let index = self.next_index;
        self.next_index += 1;
        Ok(Step::Frame(OutputFrame {
            index,
            time_us: t,
            state,
        }))
    }
}
