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
}

impl PhonemeStreamSource {
    /// Reads `reader` (named `file` in errors) in `format`, playing with
    /// `options`. For the JSON formats the whole input is read here.
    pub fn new<R: BufRead + Send + 'static>(
        format: Format,
        reader: R,
        file: &str,
        options: LipSyncOptions,
    ) -> Result<PhonemeStreamSource, SourceError> {
        let track = PhonemeTrackSource::new(format.alphabet(), options)?;
        let stream = read_phonemes(format, reader, file).map_err(read_error)?;
        Ok(PhonemeStreamSource {
            track,
            stream: Some(stream),
            file: file.to_owned(),
        })
    }

    /// The track being played (its options, its [`PhonemeTrackSource::weights`]).
    pub fn track(&self) -> &PhonemeTrackSource {
        &self.track
    }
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
        self.track.info()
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
