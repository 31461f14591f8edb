//! A [`FapSource`] over a timed-phoneme reader.

use std::io::BufRead;

use fap_source::{FapSource, Pull, SourceError, StreamInfo};

use super::{Format, PhonemeStream, ReadError, ReadErrorKind, push_located, read_phonemes};
use crate::track::{LipSyncOptions, PhonemeTrackSource};

/// Plays a timed-phoneme input (any [`Format`]) through a
/// [`PhonemeTrackSource`], reading only as far as the next frame's
/// lookahead needs: the phonemes of a streaming format are read while
/// frames are pulled, so memory stays bounded by the window. A malformed
/// line (or a phoneme in no table) is [`SourceError::Malformed`] with the
/// reader's [`ReadError`] (file:line:column) when playback reaches it.
pub struct PhonemeStreamSource {
    track: PhonemeTrackSource,
    stream: Option<PhonemeStream<'static>>,
    file: String,
    duration_us: Option<i64>,
}

impl PhonemeStreamSource {
    /// Reads `reader` (named `file` in errors) in `format`, playing with
    /// `options`. For the JSON formats the whole input is read (and
    /// checked) here, so [`FapSource::info`] knows the length at once; for
    /// the streaming ones it is known at the end, or before when given
    /// ([`PhonemeStreamSource::with_duration_us`]).
    pub fn new<R: BufRead + Send + 'static>(
        format: Format,
        reader: R,
        file: &str,
        options: LipSyncOptions,
    ) -> Result<PhonemeStreamSource, SourceError> {
        let track = PhonemeTrackSource::new(format.alphabet(), options)?;
        let stream = read_phonemes(format, reader, file).map_err(read_error)?;
        let mut source = PhonemeStreamSource {
            track,
            stream: Some(stream),
            file: file.to_owned(),
            duration_us: None,
        };
        if !format.streams() {
            // Parsed whole already: push it all, so errors and the length
            // are known before the first frame, and keep it to seek.
            source.track.keep_everything();
            for item in source.stream.take().into_iter().flatten() {
                let item = item.map_err(read_error)?;
                push_located(&mut source.track, item, file).map_err(read_error)?;
            }
            source.track.finish();
        }
        Ok(source)
    }

    /// The same source, saying it lasts `duration_us` until it knows
    /// ([`probe_duration_us`] measures a file in a first pass).
    pub fn with_duration_us(mut self, duration_us: Option<i64>) -> PhonemeStreamSource {
        self.duration_us = duration_us;
        self
    }

    /// The track being played (its options, its [`PhonemeTrackSource::weights`]).
    pub fn track(&self) -> &PhonemeTrackSource {
        &self.track
    }
}

/// The length a [`PhonemeStreamSource`] over the same input will have, read
/// in one pass without keeping the phonemes; `None` if the input is
/// malformed (playing it then reports where).
pub fn probe_duration_us<R: BufRead + Send>(
    format: Format,
    reader: R,
    file: &str,
    options: LipSyncOptions,
) -> Option<i64> {
    let stream = read_phonemes(format, reader, file).ok()?;
    let mut ok = true;
    let phonemes = stream.map_while(|r| match r {
        Ok(l) => Some(l.value),
        Err(_) => {
            ok = false;
            None
        }
    });
    let d = PhonemeTrackSource::duration_of(format.alphabet(), options, phonemes).ok();
    d.filter(|_| ok)
}

/// A reader's error as the [`SourceError`] it is: `Io` when the input could
/// not be read, `Malformed` (with the [`ReadError`] as cause) otherwise.
pub fn read_error(e: ReadError) -> SourceError {
    if let ReadErrorKind::Io(io) = &e.kind {
        let kind = io.kind();
        return SourceError::Io(std::io::Error::new(kind, e.to_string()));
    }
    SourceError::malformed(e)
}

impl PhonemeStreamSource {
    /// After a malformed input nothing more is read; a caller that pulls on
    /// gets the mouth back to neutral ([`PhonemeTrackSource::stop`]).
    fn fail(&mut self, e: ReadError) -> SourceError {
        self.stream = None;
        self.track.stop();
        read_error(e)
    }
}

impl FapSource for PhonemeStreamSource {
    fn info(&self) -> StreamInfo {
        let mut info = self.track.info();
        if info.duration_us.is_none() {
            info.duration_us = self.duration_us;
        }
        info
    }

    /// Anywhere for the JSON formats (held whole); forward only for the
    /// streaming ones, which forget what they have shown.
    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.track.seek(time_us)
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        loop {
            match self.track.pull()? {
                Pull::Pending => {}
                done => return Ok(done),
            }
            match self.stream.as_mut().and_then(Iterator::next) {
                Some(Ok(item)) => {
                    if let Err(e) = push_located(&mut self.track, item, &self.file) {
                        return Err(self.fail(e));
                    }
                }
                Some(Err(e)) => return Err(self.fail(e)),
                None => {
                    self.stream = None;
                    self.track.finish();
                }
            }
        }
    }
}
