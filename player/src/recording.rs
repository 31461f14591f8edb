//! A FAP stream sampled at an output rate and kept: what a GLB animation or a
//! folder of frames is made from.

use crate::state::FapState;
use crate::timeline::{OutputFrame, Timeline};
#[cfg(not(target_arch = "wasm32"))]
use crate::timeline::{Step, TimelineError};
use fap_source::FapSource;

/// One recorded output frame: its time and the FAP values in force then.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Seconds from the start of the stream.
    pub time_s: f32,
    /// The FAP values at that time.
    pub state: FapState,
}

// The renderer takes any slice of things that are states, so a recording's
// samples render without copying their states out first.
impl std::borrow::Borrow<FapState> for Sample {
    fn borrow(&self) -> &FapState {
        &self.state
    }
}

/// Output frames in time order. Times and states are kept together, one
/// [`Sample`] each, and [`Recording::push`] refuses a time that does not come
/// after the last, so a recording always has strictly increasing, finite
/// times (what glTF animation samplers require).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    samples: Vec<Sample>,
}

/// A sample [`Recording::push`] refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("a sample at {time_s} s does not come after the last one (at {last_s} s)")]
pub struct NotAfter {
    /// The refused time.
    pub time_s: f32,
    /// The last time recorded (NaN when the refused time is not finite).
    pub last_s: f32,
}

impl Recording {
    /// An empty recording.
    pub fn new() -> Recording {
        Recording::default()
    }

    /// Appends a sample; its time must be finite and after the last one's.
    pub fn push(&mut self, time_s: f32, state: FapState) -> Result<(), NotAfter> {
        let last_s = self.samples.last().map_or(f32::NEG_INFINITY, |s| s.time_s);
        if !time_s.is_finite() || time_s <= last_s {
            return Err(NotAfter {
                time_s,
                last_s: if time_s.is_finite() { last_s } else { f32::NAN },
            });
        }
        self.samples.push(Sample { time_s, state });
        Ok(())
    }

    /// Appends an output frame of a [`Timeline`].
    pub fn push_frame(&mut self, frame: OutputFrame) -> Result<(), NotAfter> {
        self.push(frame.time_us as f32 * 1e-6, frame.state)
    }

    /// The samples, in time order.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The sample times, in seconds.
    pub fn times(&self) -> impl ExactSizeIterator<Item = f32> + '_ {
        self.samples.iter().map(|s| s.time_s)
    }

    /// The states, in time order.
    pub fn states(&self) -> impl ExactSizeIterator<Item = &FapState> + '_ {
        self.samples.iter().map(|s| &s.state)
    }
}

/// How long [`Timeline::record`] plays and waits.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordLimits {
    /// Stop at this time (s): frames at or after it are not recorded.
    pub duration_s: Option<f64>,
    /// Stop after this many frames.
    pub max_frames: Option<u64>,
    /// Give up when a live source has sent nothing for this long (s).
    pub pending_timeout_s: f64,
}

impl Default for RecordLimits {
    fn default() -> Self {
        RecordLimits {
            duration_s: None,
            max_frames: None,
            pending_timeout_s: 30.0,
        }
    }
}

impl<S: FapSource> Timeline<S> {
    /// Plays the source to its end (or `limits`) and records every output
    /// frame; `on_frame` sees each one as it comes (for progress). The
    /// recording grows with the stream: for a stream of any length, use
    /// [`Timeline::play`], which keeps nothing. Not on wasm32 (see
    /// [`Timeline::play`]).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn record(
        &mut self,
        limits: &RecordLimits,
        on_frame: &mut dyn FnMut(&OutputFrame),
    ) -> Result<Recording, TimelineError> {
        let mut recording = Recording::new();
        self.play(limits, &mut |f: OutputFrame| {
            on_frame(&f);
            let time_us = f.time_us;
            let previous_us = (recording.samples().last().map_or(0.0, |s| s.time_s) * 1e6) as i64;
            recording
                .push_frame(f)
                .map_err(|_| TimelineError::OutOfOrder {
                    previous_us,
                    found_us: time_us,
                })
        })?;
        Ok(recording)
    }

    /// Plays the source to its end (or `limits`), handing each output frame
    /// to `on_frame` as it comes and keeping none, so memory does not grow
    /// with the stream's length; an error from `on_frame` stops the play
    /// and is returned. Returns the number of frames given. When the source
    /// is pending, this waits (2 ms at a time) until it sends again, failing
    /// with [`TimelineError::Stalled`] after `limits.pending_timeout_s`
    /// without a frame. Not on wasm32, where a page drives
    /// [`Timeline::step`] from its own animation loop instead.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn play<E: From<TimelineError>>(
        &mut self,
        limits: &RecordLimits,
        on_frame: &mut dyn FnMut(OutputFrame) -> Result<(), E>,
    ) -> Result<u64, E> {
        use std::time::{Duration, Instant};
        let mut given = 0u64;
        let mut waited = Instant::now();
        loop {
            if limits.max_frames.is_some_and(|m| given >= m) {
                break;
            }
            match self.step()? {
                Step::Frame(f) => {
                    if limits
                        .duration_s
                        .is_some_and(|d| f.time_us as f64 * 1e-6 >= d)
                    {
                        break;
                    }
                    on_frame(f)?;
                    given += 1;
                    waited = Instant::now();
                }
                Step::Pending => {
                    if waited.elapsed().as_secs_f64() > limits.pending_timeout_s {
                        return Err(TimelineError::Stalled {
                            waited_s: limits.pending_timeout_s,
                        }
                        .into());
                    }
                    std::thread::sleep(Duration::from_millis(2));
                }
                Step::End => break,
            }
        }
        Ok(given)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_refuses_times_that_do_not_increase() {
        let mut r = Recording::new();
        r.push(0.0, FapState::default()).unwrap();
        r.push(0.04, FapState::default()).unwrap();
        assert!(r.push(0.04, FapState::default()).is_err());
        assert!(r.push(0.01, FapState::default()).is_err());
        assert!(r.push(f32::NAN, FapState::default()).is_err());
        assert!(r.push(f32::INFINITY, FapState::default()).is_err());
        assert_eq!(r.times().collect::<Vec<_>>(), [0.0, 0.04]);
        assert_eq!(r.len(), 2);
    }
}
