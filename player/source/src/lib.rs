//! The `FapSource` trait: what the player pulls FAP frames from.
//!
//! In-tree sources (the .fap/.fba decoder, scripted sequences) implement it
//! directly; dynamically loaded plugins are wrapped into it by
//! `fap-plugin-host`. This crate has no dynamic loading, so the player that
//! depends on it builds for `wasm32-unknown-unknown`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::PathBuf;

pub use mpeg4_fap::FapFrame;

/// What a source says about its stream before the first frame.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamInfo {
    /// Frame rate as a rational, `fps_num / fps_den` frames per second.
    pub fps_num: u32,
    /// The seconds that `fps_num` frames take.
    pub fps_den: u32,
    /// Length of the stream in microseconds, when known.
    pub duration_us: Option<i64>,
}

impl StreamInfo {
    /// Frames per second as a float.
    pub fn fps(&self) -> f64 {
        f64::from(self.fps_num) / f64::from(self.fps_den.max(1))
    }

    /// A frame rate as the fraction [`StreamInfo`] holds: whole rates
    /// exactly, the NTSC family as n*1000/1001 (29.97 is 30000/1001, 23.976
    /// is 24000/1001), others to a thousandth. `None` for a rate that is not
    /// a positive finite number of at most 1,000,000 frames a second.
    pub fn fps_fraction(fps: f64) -> Option<(u32, u32)> {
        if !(fps.is_finite() && fps > 0.0 && fps <= 1e6) {
            return None;
        }
        if fps.fract() == 0.0 {
            return Some((fps as u32, 1));
        }
        let ntsc = fps * 1001.0 / 1000.0;
        if (ntsc - ntsc.round()).abs() < 1e-3 && ntsc.round() >= 1.0 {
            return Some(((ntsc.round() as u32).saturating_mul(1000), 1001));
        }
        let num = ((fps * 1000.0).round() as u32).max(1);
        let g = gcd(num, 1000).max(1);
        Some((num / g, 1000 / g))
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Sound that goes with the animation.
#[derive(Clone, Debug, PartialEq)]
pub enum Audio {
    /// A WAV file on disk.
    WavPath(PathBuf),
    /// Interleaved 16-bit PCM.
    Pcm {
        /// Samples a second, per channel.
        sample_rate: u32,
        /// Channels, interleaved in `samples`.
        channels: u16,
        /// The samples, channel by channel within each instant.
        samples: Vec<i16>,
    },
}

/// The answer to one [`FapSource::pull`].
// A frame is pulled 25-60 times a second and moved straight into the engine;
// boxing it would cost an allocation per frame to save stack bytes.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Pull {
    /// The next frame, in presentation order.
    Frame(FapFrame),
    /// No frame yet (a live source); ask again later.
    Pending,
    /// The stream is over.
    End,
}

/// Why a source failed.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The source cannot do this (seeking a live stream, audio).
    #[error("{0} is not supported by this source")]
    Unsupported(&'static str),
    /// The configuration is wrong; the message names the key (and, for
    /// JSON, the line and column).
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// Reading the source's input (a file, a device) failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The source's input is malformed. The cause is the reader's own typed
    /// error (e.g. fap-codec's `TextError`, reachable by downcasting), whose
    /// message says where: file:line:column or a byte offset.
    #[error(transparent)]
    Malformed(BoxError),
    /// Any other failure (a plugin's internal error, a lost connection);
    /// the cause says what.
    #[error(transparent)]
    Failed(BoxError),
}

/// A boxed error that can cross threads: the cause a [`SourceError`] keeps.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

impl SourceError {
    /// The input is malformed: `cause` (a typed error, or a message) says where.
    pub fn malformed(cause: impl Into<BoxError>) -> SourceError {
        SourceError::Malformed(cause.into())
    }

    /// The source failed: `cause` (a typed error, or a message) says why.
    pub fn failed(cause: impl Into<BoxError>) -> SourceError {
        SourceError::Failed(cause.into())
    }
}

/// A stream of FAP frames: files, text-to-speech, speech synchronisation,
/// tracking, procedural sequences.
pub trait FapSource: Send {
    /// Frame rate and duration.
    fn info(&self) -> StreamInfo;

    /// The next frame, `Pending` or `End`.
    fn pull(&mut self) -> Result<Pull, SourceError>;

    /// Moves so that the next frame pulled is the first at or after `time_us`.
    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let _ = time_us;
        Err(SourceError::Unsupported("seeking"))
    }

    /// Sound to play along, if the source has any.
    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        Ok(None)
    }
}

impl<S: FapSource + ?Sized> FapSource for Box<S> {
    fn info(&self) -> StreamInfo {
        (**self).info()
    }
    fn pull(&mut self) -> Result<Pull, SourceError> {
        (**self).pull()
    }
    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        (**self).seek(time_us)
    }
    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        (**self).audio()
    }
}

#[cfg(test)]
mod tests {
    use super::StreamInfo;

    #[test]
    fn frame_rates_become_fractions() {
        assert_eq!(StreamInfo::fps_fraction(25.0), Some((25, 1)));
        assert_eq!(StreamInfo::fps_fraction(12.5), Some((25, 2)));
        assert_eq!(
            StreamInfo::fps_fraction(29.97002997002997),
            Some((30_000, 1001))
        );
        assert_eq!(StreamInfo::fps_fraction(23.976), Some((24_000, 1001)));
        assert_eq!(StreamInfo::fps_fraction(0.5), Some((1, 2)));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 2e6] {
            assert_eq!(StreamInfo::fps_fraction(bad), None, "{bad}");
        }
    }
}
