//! A [`FapSource`] that plays one MPEG-4 FAP text file (`.fap`) or FBA
//! bitstream (`.fba`): what the `fap-file` plugin exports, for Rust code that
//! plays files in-process.
//!
//! A .fap file is read line by line as it plays; an .fba file is read into
//! memory (they are small) and decoded frame by frame. The stream info comes
//! from the file: the .fap header's frame rate and frame count, or the FBA
//! stream's frame rate and the time of its last frame (found by a decoding
//! pass at open, which takes well under a millisecond a minute of stream).
//! Seeking restarts the file and skips to the first frame at or after the
//! time.
//!
//! ```no_run
//! use fap_codec::source::{FapFileSource, Format};
//! use fap_source::{FapSource, Pull};
//!
//! let mut source = FapFileSource::open("anger.fap".as_ref(), Format::Auto)?;
//! println!("{} fps", source.info().fps());
//! while let Pull::Frame(frame) = source.pull()? {
//!     println!("{} µs: open_jaw {:?}", frame.time_us, frame.get(3));
//! }
//! # Ok::<(), fap_source::SourceError>(())
//! ```

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use fap_source::{FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::FapFrame;

use crate::fba::Decoder;
use crate::text::FapFileReader;

/// Which reader a file needs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    /// By the file's first bytes.
    #[default]
    Auto,
    /// MPEG-4 FAP text file.
    Fap,
    /// FBA bitstream.
    Fba,
}

enum Reader {
    Fap(Box<FapFileReader<BufReader<File>>>),
    Fba(Box<Decoder<Vec<u8>>>),
}

/// Plays one .fap or .fba file.
pub struct FapFileSource {
    path: PathBuf,
    format: Format,
    reader: Reader,
    info: StreamInfo,
    /// A frame read ahead (by `seek`), to give before reading on.
    pending: Option<FapFrame>,
}

const FBA_MAGIC: [u8; 4] = [0, 0, 1, 0xBA];

/// The largest .fba file read (they are read whole): at the 5 kbit/s of a
/// rich FAP stream, about four days of animation.
pub const MAX_FBA_BYTES: u64 = 256 << 20;

/// Reads a whole file of at most `limit` bytes (checked before reading and
/// while reading, so a file that grows cannot pass either).
fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, SourceError> {
    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let len = file.metadata().map_err(|e| io_error(path, e))?.len();
    let too_large = || {
        io_error(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("larger than the {limit} bytes an .fba may have"),
            ),
        )
    };
    if len > limit {
        return Err(too_large());
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

impl FapFileSource {
    /// Opens `path` in `format`.
    pub fn open(path: &Path, format: Format) -> Result<FapFileSource, SourceError> {
        // A file the user (or a plugin config) named: a regular file, never
        // a device or a pipe that would be read without end.
        let meta = std::fs::metadata(path).map_err(|e| io_error(path, e))?;
        if !meta.is_file() {
            return Err(io_error(
                path,
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"),
            ));
        }
        let format = match format {
            Format::Auto => {
                let mut magic = [0u8; 4];
                let mut file = File::open(path).map_err(|e| io_error(path, e))?;
                let n = read_up_to(&mut file, &mut magic).map_err(|e| io_error(path, e))?;
                let named_fba = path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("fba"));
                if n == 4 && magic == FBA_MAGIC {
                    Format::Fba
                } else if named_fba {
                    // Named .fba but not one: say so rather than read binary
                    // bytes as text (and quote them back).
                    return Err(SourceError::malformed(FbaFileError {
                        path: path.to_owned(),
                        error: crate::fba::FbaError {
                            bit: 0,
                            frame: 0,
                            kind: crate::fba::FbaErrorKind::NoObjectStart,
                        },
                    }));
                } else {
                    Format::Fap
                }
            }
            f => f,
        };
        let (reader, info) = Self::start(path, format)?;
        Ok(FapFileSource {
            path: path.to_owned(),
            format,
            reader,
            info,
            pending: None,
        })
    }

    /// The format the file is read as (never `Auto`).
    pub fn format(&self) -> Format {
        self.format
    }

    fn start(path: &Path, format: Format) -> Result<(Reader, StreamInfo), SourceError> {
        match format {
            Format::Fba => {
                let bytes = read_bounded(path, MAX_FBA_BYTES)?;
                let failed = |error| {
                    SourceError::malformed(FbaFileError {
                        path: path.to_owned(),
                        error,
                    })
                };
                // A decoding pass for the frame rate and the duration; an
                // error here is reported when playback reaches it.
                let mut probe = Decoder::new(&bytes[..]).map_err(failed)?;
                let mut params = None;
                let (mut first, mut last) = (None, None);
                while let Ok(Some(frame)) = probe.next_frame() {
                    if params.is_none() {
                        params = probe.params();
                    }
                    first.get_or_insert(frame.time_us);
                    last = Some(frame.time_us);
                }
                let (fps_num, fps_den) = params.map_or((25, 1), |p| (p.fps_num, p.fps_den));
                let period_us = 1e6 * f64::from(fps_den) / f64::from(fps_num);
                let info = StreamInfo {
                    fps_num,
                    fps_den,
                    duration_us: last.zip(first).map(|(l, _)| l + period_us.round() as i64),
                };
                let decoder = Decoder::new(bytes).map_err(failed)?;
                Ok((Reader::Fba(Box::new(decoder)), info))
            }
            _ => {
                let reader = FapFileReader::open(path).map_err(text_error)?;
                let h = reader.header();
                // A header rate that is no positive number plays at 25 fps.
                let (fps_num, fps_den) = StreamInfo::fps_fraction(h.fps).unwrap_or((25, 1));
                let info = StreamInfo {
                    fps_num,
                    fps_den,
                    duration_us: (h.frame_count > 0).then(|| h.frame_time_us(h.frame_count)),
                };
                Ok((Reader::Fap(Box::new(reader)), info))
            }
        }
    }

    fn next(&mut self) -> Result<Option<FapFrame>, SourceError> {
        if let Some(f) = self.pending.take() {
            return Ok(Some(f));
        }
        match &mut self.reader {
            Reader::Fap(r) => r.next().transpose().map_err(text_error),
            Reader::Fba(d) => d.next_frame().map_err(|error| {
                SourceError::malformed(FbaFileError {
                    path: self.path.clone(),
                    error,
                })
            }),
        }
    }
}

impl FapSource for FapFileSource {
    fn info(&self) -> StreamInfo {
        self.info.clone()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        Ok(match self.next()? {
            Some(f) => Pull::Frame(f),
            None => Pull::End,
        })
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let (reader, _) = Self::start(&self.path, self.format)?;
        self.reader = reader;
        self.pending = None;
        // Frames come in time order: skip those before `time_us`. Every
        // frame read consumes input, so this ends.
        while let Some(f) = self.next()? {
            if f.time_us >= time_us {
                self.pending = Some(f);
                break;
            }
        }
        Ok(())
    }
}

/// An FBA stream that does not decode, and the file it came from.
#[derive(Debug, thiserror::Error)]
#[error("{}: {error}", path.display())]
pub struct FbaFileError {
    /// The file.
    pub path: PathBuf,
    /// What the decoder found.
    pub error: crate::fba::FbaError,
}

/// A .fap file's error: malformed text, or the file could not be read.
fn text_error(e: crate::text::TextError) -> SourceError {
    match &e.kind {
        // The kind (not found, denied) is what callers sort by; the message
        // keeps the file's name.
        crate::text::TextErrorKind::Io(io) => {
            SourceError::Io(std::io::Error::new(io.kind(), e.to_string()))
        }
        _ => SourceError::malformed(e),
    }
}

fn io_error(path: &Path, e: std::io::Error) -> SourceError {
    SourceError::Io(std::io::Error::new(
        e.kind(),
        format!("{}: {e}", path.display()),
    ))
}

fn read_up_to(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}
