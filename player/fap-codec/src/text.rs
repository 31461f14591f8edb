//! The ASCII FAP file (`.fap`, `reference/mpeg4-fba.md` §4.1).
//!
//! ```text
//! # comment lines start with '#'
//! <version> <name> <fps> <number of frames>
//! <mask: 68 (or Greta's 69) entries 0/1, FAP 1..68>
//! <frame number> [FAP 1: 4 values] [FAP 2: 6 values] <one value per other masked FAP, ascending>
//! <mask>
//! <frame line>
//! ...
//! ```
//!
//! What the reader accepts, because real files do it: versions `2.0`, `2.1`
//! and `2.2` (any `2.x`); a name that holds spaces or a Windows path (the name
//! is everything between the version and the last two tokens); spaces or TABs
//! between tokens; LF or CRLF line ends; comment and blank lines anywhere;
//! frame numbers from 0 or 1, with gaps; 68 or 69 mask entries. Greta writes
//! 69 entries whose first is FAP 1 (its 69th slot is past FAP 68): the 69th
//! entry is read and ignored, and if it is 1 the frame line carries one more
//! value, which is skipped. Values may be written as decimals (`12.5`); the
//! files in the wild hold integers.
//!
//! What it rejects, with line, column and what was expected
//! ([`TextError`]): a header that is not `<2.x> <name> <fps> <frames>`, a
//! mask of the wrong length or with entries other than 0/1, a short or long
//! frame line, a number that does not parse, a value out of range, frame
//! numbers that do not increase (or that put a frame later than 142 years,
//! [`MAX_TIME_US`], or more than an hour after the frame before it,
//! [`crate::MAX_FRAME_GAP_US`]), a frame rate outside 0.001..=1000000, and a file that
//! ends before the number of frames its header declares (a header count of
//! 0 means "not known" and is not checked).
//!
//! The ranges: viseme selects 0..=14, blend 0..=63; expression selects 0..=6,
//! intensities 0..=63; the def and init bits 0/1; a low-level FAP at most
//! 1860 × QP in magnitude (see [`low_level_limit`]), the most the FBA
//! bitstream can carry. The limit is symmetric, also for the unidirectional
//! FAPs, because the real Xface files hold small negative `open_jaw` and
//! `lift_*_cheek` values and the bitstream can carry them (a new intra
//! minimum).
//!
//! Time: frame `n` of a file at `fps` frames per second is presented at
//! `n / fps` seconds; the writer turns `time_us` back into the nearest frame
//! number.

use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use mpeg4_fap::{Expression, FAP_COUNT, FapFrame, FapMask, Viseme};

/// The longest line the reader takes (a frame line of 68 values is well under
/// 2 KiB); longer lines are an error rather than unbounded memory.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// The frame rates the reader takes: at most a frame per microsecond (so
/// that every frame number has its own `time_us`), at least one per 1000 s.
pub const MIN_FPS: f64 = 1e-3;
/// The highest frame rate the reader takes (see [`MIN_FPS`]).
pub const MAX_FPS: f64 = 1e6;

/// The latest frame time the reader takes, 2^52 µs (142 years): below it a
/// frame's time converts back to its frame number exactly.
pub const MAX_TIME_US: i64 = 1 << 52;

/// The first line of a .fap file.
#[derive(Clone, Debug, PartialEq)]
pub struct FapHeader {
    /// As written, e.g. `2.1`.
    pub version: String,
    /// The name field, which may hold spaces or a path.
    pub name: String,
    /// Frames per second.
    pub fps: f64,
    /// The number of frames the header declares (0: not known).
    pub frame_count: u64,
    /// Mask entries per mask line: 68 (the standard) or 69 (Greta).
    pub mask_columns: usize,
}

impl FapHeader {
    /// A version 2.1 header with 68 mask columns.
    pub fn new(name: impl Into<String>, fps: f64, frame_count: u64) -> Self {
        FapHeader {
            version: "2.1".to_owned(),
            name: name.into(),
            fps,
            frame_count,
            mask_columns: FAP_COUNT,
        }
    }

    /// The presentation time of frame `number`, in microseconds.
    pub fn frame_time_us(&self, number: u64) -> i64 {
        (number as f64 * 1e6 / self.fps).round() as i64
    }

    /// The frame number nearest to `time_us`.
    pub fn frame_number(&self, time_us: i64) -> i64 {
        (time_us as f64 * self.fps / 1e6).round() as i64
    }
}

/// The largest magnitude a low-level FAP may have in a .fap file: 1860
/// quantiser steps (31 × 60, the widest range the FBA bitstream codes) of the
/// FAP's QP, in FAPU counts.
pub fn low_level_limit(fap: usize) -> f64 {
    mpeg4_fap::fap::info(fap).map_or(0.0, |i| f64::from(i.codable_range().1))
}

/// A malformed or unreadable .fap file: where, and what was expected.
#[derive(Debug, thiserror::Error)]
pub struct TextError {
    /// The file, when the reader was opened on a path.
    pub path: Option<PathBuf>,
    /// 1-based line; 0 when the error is not tied to a line.
    pub line: u64,
    /// 1-based column (byte offset + 1) of the offending token; for a short
    /// line, the column just past its end.
    pub column: u64,
    /// What is wrong.
    pub kind: TextErrorKind,
}

impl fmt::Display for TextError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "{}:", p.display())?;
        }
        if self.line > 0 {
            write!(f, "{}:{}: ", self.line, self.column)?;
        } else if self.path.is_some() {
            write!(f, " ")?;
        }
        write!(f, "{}", self.kind)
    }
}

/// What is wrong, in the format's terms.
#[derive(Debug, thiserror::Error)]
pub enum TextErrorKind {
    /// Reading the file failed.
    #[error("reading failed: {0}")]
    Io(#[from] io::Error),
    /// The file has no header line.
    #[error("the file is empty: expected the header `<version> <name> <fps> <frames>`")]
    MissingHeader,
    /// A header field is missing or malformed.
    #[error("bad header: expected {expected}, found `{found}`")]
    BadHeader {
        /// What the field should be.
        expected: &'static str,
        /// The text found instead.
        found: String,
    },
    /// The header's version is not a FAP file's 2.x.
    #[error("unsupported version `{0}`: expected a FAP file version 2.x (3.x is a BAP file)")]
    UnsupportedVersion(String),
    /// A mask line without one entry per FAP.
    #[error("the mask line has {found} entries; expected 68 (or Greta's 69)")]
    MaskLength {
        /// Entries on the line.
        found: usize,
    },
    /// A mask entry other than 0 or 1.
    #[error("mask entry {index} is `{found}`; expected 0 or 1")]
    BadMaskEntry {
        /// 1-based position of the entry on the line (the FAP number).
        index: usize,
        /// The entry's text.
        found: String,
    },
    /// The file ends after a mask line, without its frame line.
    #[error("the file ends after a mask line; expected the frame line that follows it")]
    MissingFrameLine,
    /// A token that is not the number expected.
    #[error("{what} is `{found}`; expected {expected}")]
    BadNumber {
        /// Which number: a header field, the frame number, a FAP value, a
        /// viseme or expression parameter.
        what: String,
        /// The token's text.
        found: String,
        /// What kind of number was expected.
        expected: &'static str,
    },
    /// A frame line with fewer values than its mask line sets.
    #[error(
        "the frame line has {found} values after the frame number; the mask asks for {expected}"
    )]
    ShortFrameLine {
        /// Values the mask line asks for.
        expected: usize,
        /// Values on the frame line.
        found: usize,
    },
    /// A frame line with more values than its mask line sets.
    #[error(
        "the frame line has {found} values after the frame number; the mask asks for only {expected}"
    )]
    LongFrameLine {
        /// Values the mask line asks for.
        expected: usize,
        /// Values on the frame line.
        found: usize,
    },
    /// A number outside the range the reader takes.
    #[error("{what} is {value}, outside {min}..={max}")]
    OutOfRange {
        /// Which number: the frame number, a FAP value, a viseme or
        /// expression parameter (`viseme_blend`).
        what: String,
        /// Its value.
        value: f64,
        /// The smallest value taken.
        min: f64,
        /// The largest value taken.
        max: f64,
    },
    /// A frame number not larger than the one before it.
    #[error("frame number {found} does not follow frame {previous}; expected a larger number")]
    FrameOrder {
        /// The frame number before.
        previous: u64,
        /// The offending frame number.
        found: u64,
    },
    /// A frame more than [`crate::MAX_FRAME_GAP_US`] (one hour) after the
    /// frame before it (the first frame: after time 0).
    #[error(
        "frame number {found} is {gap_s:.0} s after {}; frames may be at most {} s apart (the first at most that after frame 0)",
        previous.map_or("the start".to_string(), |p| format!("frame {p}")),
        crate::MAX_FRAME_GAP_US / 1_000_000
    )]
    FrameGap {
        /// The frame number before (`None` for the first frame).
        previous: Option<u64>,
        /// The offending frame number.
        found: u64,
        /// The gap, in seconds.
        gap_s: f64,
    },
    /// Fewer frames than the header declares.
    #[error("the file ends after {found} frames, but its header declares {declared}")]
    Truncated {
        /// Frames the header declares.
        declared: u64,
        /// Frames the file holds.
        found: u64,
    },
    /// More frames than the header declares.
    #[error("more frames follow than the {declared} the header declares")]
    TooManyFrames {
        /// Frames the header declares.
        declared: u64,
    },
    /// A line longer than [`MAX_LINE_BYTES`].
    #[error("the line is longer than {limit} bytes")]
    LineTooLong {
        /// The limit, in bytes.
        limit: usize,
    },
}

/// A frame as read, with the number the file gave it.
#[derive(Clone, Debug, PartialEq)]
pub struct NumberedFrame {
    /// The frame number at the start of the frame line.
    pub number: u64,
    /// The frame: its FAP values, mask and time.
    pub frame: FapFrame,
}

/// Reads a .fap file frame by frame from any [`BufRead`]; it holds one line
/// at a time, so a long file is never loaded whole.
///
/// As an [`Iterator`] it yields `Result<FapFrame, TextError>`; after the
/// first error it yields `None`.
pub struct FapFileReader<R> {
    input: R,
    path: Option<PathBuf>,
    header: FapHeader,
    buf: Vec<u8>,
    line: u64,
    frames_read: u64,
    previous: Option<u64>,
    done: bool,
}

impl FapFileReader<BufReader<File>> {
    /// Opens `path` and reads its header. `path` must be a regular file: a
    /// device would be read without end, and opening a FIFO blocks until
    /// something writes to it (so it is refused before it is opened).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, TextError> {
        let path = path.as_ref();
        let io = |e| TextError {
            path: Some(path.to_owned()),
            line: 0,
            column: 0,
            kind: TextErrorKind::Io(e),
        };
        if !std::fs::metadata(path).map_err(io)?.is_file() {
            return Err(io(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a regular file",
            )));
        }
        let file = File::open(path).map_err(io)?;
        Self::with_path(BufReader::new(file), Some(path.to_owned()))
    }
}

impl<R: BufRead> FapFileReader<R> {
    /// Reads the header from `input`.
    pub fn new(input: R) -> Result<Self, TextError> {
        Self::with_path(input, None)
    }

    /// Reads the header from `input`; errors name `path`.
    pub fn with_path(input: R, path: Option<PathBuf>) -> Result<Self, TextError> {
        let mut reader = FapFileReader {
            input,
            path,
            header: FapHeader::new("", 25.0, 0),
            buf: Vec::new(),
            line: 0,
            frames_read: 0,
            previous: None,
            done: false,
        };
        if !reader.next_line()? {
            return Err(reader.error(0, TextErrorKind::MissingHeader));
        }
        reader.header = reader.parse_header()?;
        Ok(reader)
    }

    /// The file's header. `mask_columns` is 68 until the first frame is read.
    pub fn header(&self) -> &FapHeader {
        &self.header
    }

    /// The next frame with its frame number, `None` at the end of the file.
    pub fn next_numbered(&mut self) -> Option<Result<NumberedFrame, TextError>> {
        if self.done {
            return None;
        }
        let r = self.read_frame();
        if !matches!(r, Ok(Some(_))) {
            self.done = true;
        }
        r.transpose()
    }

    fn error(&self, column: usize, kind: TextErrorKind) -> TextError {
        TextError {
            path: self.path.clone(),
            line: self.line,
            column: column as u64,
            kind,
        }
    }

    /// Loads the next line that is not blank or a comment into `buf`, without
    /// its line end. `false` at the end of the input.
    fn next_line(&mut self) -> Result<bool, TextError> {
        loop {
            self.buf.clear();
            let limit = MAX_LINE_BYTES as u64 + 1;
            let read =
                <&mut R as io::Read>::take(&mut self.input, limit).read_until(b'\n', &mut self.buf);
            let n = read.map_err(|e| {
                let mut err = self.error(0, TextErrorKind::Io(e));
                err.line = self.line + 1;
                err
            })?;
            if n == 0 {
                return Ok(false);
            }
            self.line += 1;
            if self.buf.last() == Some(&b'\n') {
                self.buf.pop();
            } else if self.buf.len() > MAX_LINE_BYTES {
                return Err(self.error(
                    1,
                    TextErrorKind::LineTooLong {
                        limit: MAX_LINE_BYTES,
                    },
                ));
            }
            if self.buf.last() == Some(&b'\r') {
                self.buf.pop();
            }
            match self.buf.iter().find(|b| !b.is_ascii_whitespace()) {
                None | Some(b'#') => continue,
                Some(_) => return Ok(true),
            }
        }
    }

    fn parse_header(&self) -> Result<FapHeader, TextError> {
        let toks = tokens(&self.buf);
        const EXPECTED: &str = "`<version> <name> <fps> <frames>`";
        if toks.len() < 4 {
            return Err(self.error(
                self.buf.len() + 1,
                TextErrorKind::BadHeader {
                    expected: EXPECTED,
                    found: quoted(&self.buf),
                },
            ));
        }
        let (vcol, version) = toks[0];
        let version_s = lossy(version);
        let major = version_s.split('.').next().unwrap_or("");
        if major != "2" || version_s.parse::<f64>().is_err() {
            return Err(self.error(vcol + 1, TextErrorKind::UnsupportedVersion(quoted(version))));
        }
        let (fcol, fps_tok) = toks[toks.len() - 2];
        let fps = std::str::from_utf8(fps_tok)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|f| (MIN_FPS..=MAX_FPS).contains(f))
            .ok_or_else(|| {
                self.error(
                    fcol + 1,
                    TextErrorKind::BadNumber {
                        what: "the frame rate".into(),
                        found: quoted(fps_tok),
                        expected: "frames per second in 0.001..=1000000",
                    },
                )
            })?;
        let (ccol, count_tok) = toks[toks.len() - 1];
        let frame_count = parse_u64(count_tok).ok_or_else(|| {
            self.error(
                ccol + 1,
                TextErrorKind::BadNumber {
                    what: "the number of frames".into(),
                    found: quoted(count_tok),
                    expected: "a whole number",
                },
            )
        })?;
        let name_start = vcol + version.len();
        let name_bytes = &self.buf[name_start..fcol];
        if let Some(i) = name_bytes
            .iter()
            .position(|&b| b.is_ascii_control() && b != b'\t')
        {
            return Err(self.error(
                name_start + i + 1,
                TextErrorKind::BadHeader {
                    expected: "a name without control characters",
                    found: quoted(trim_bytes(name_bytes)),
                },
            ));
        }
        let name = lossy(name_bytes).trim().to_owned();
        Ok(FapHeader {
            version: version_s,
            name,
            fps,
            frame_count,
            mask_columns: FAP_COUNT,
        })
    }

    fn read_frame(&mut self) -> Result<Option<NumberedFrame>, TextError> {
        if !self.next_line()? {
            let declared = self.header.frame_count;
            if declared != 0 && self.frames_read < declared {
                let mut e = self.error(
                    0,
                    TextErrorKind::Truncated {
                        declared,
                        found: self.frames_read,
                    },
                );
                e.line = self.line;
                return Err(e);
            }
            return Ok(None);
        }
        if self.header.frame_count != 0 && self.frames_read == self.header.frame_count {
            return Err(self.error(
                1,
                TextErrorKind::TooManyFrames {
                    declared: self.header.frame_count,
                },
            ));
        }
        let (mask, extra) = self.parse_mask()?;
        if !self.next_line()? {
            let mut e = self.error(0, TextErrorKind::MissingFrameLine);
            e.column = 0;
            return Err(e);
        }
        let frame = self.parse_values(mask, extra)?;
        self.frames_read += 1;
        Ok(Some(frame))
    }

    fn parse_mask(&mut self) -> Result<(FapMask, bool), TextError> {
        let toks = tokens(&self.buf);
        if toks.len() != FAP_COUNT && toks.len() != FAP_COUNT + 1 {
            let col = toks
                .get(FAP_COUNT + 1)
                .map_or(self.buf.len() + 1, |t| t.0 + 1);
            return Err(self.error(col, TextErrorKind::MaskLength { found: toks.len() }));
        }
        self.header.mask_columns = toks.len();
        let mut mask = FapMask::default();
        let mut extra = false;
        for (i, &(col, t)) in toks.iter().enumerate() {
            let on = match t {
                b"0" => false,
                b"1" => true,
                _ => {
                    return Err(self.error(
                        col + 1,
                        TextErrorKind::BadMaskEntry {
                            index: i + 1,
                            found: quoted(t),
                        },
                    ));
                }
            };
            if i < FAP_COUNT {
                mask.set(i + 1, on);
            } else {
                extra = on;
            }
        }
        Ok((mask, extra))
    }

    fn parse_values(&mut self, mask: FapMask, extra: bool) -> Result<NumberedFrame, TextError> {
        let toks = tokens(&self.buf);
        let expected = mask
            .iter()
            .map(|f| match f {
                1 => 4,
                2 => 6,
                _ => 1,
            })
            .sum::<usize>()
            + usize::from(extra);
        let (ncol, ntok) = toks[0];
        let number = parse_u64(ntok).ok_or_else(|| {
            self.error(
                ncol + 1,
                TextErrorKind::BadNumber {
                    what: "the frame number".into(),
                    found: quoted(ntok),
                    expected: "a whole number ≥ 0",
                },
            )
        })?;
        if let Some(previous) = self.previous
            && number <= previous
        {
            return Err(self.error(
                ncol + 1,
                TextErrorKind::FrameOrder {
                    previous,
                    found: number,
                },
            ));
        }
        let found = toks.len() - 1;
        if found < expected {
            return Err(self.error(
                self.buf.len() + 1,
                TextErrorKind::ShortFrameLine { expected, found },
            ));
        }
        if found > expected {
            return Err(self.error(
                toks[expected + 1].0 + 1,
                TextErrorKind::LongFrameLine { expected, found },
            ));
        }
        let max_number = (MAX_TIME_US as f64 * self.header.fps / 1e6).floor();
        if number as f64 > max_number {
            return Err(self.error(
                ncol + 1,
                TextErrorKind::OutOfRange {
                    what: "the frame number".into(),
                    value: number as f64,
                    min: 0.0,
                    max: max_number,
                },
            ));
        }
        let time_us = self.header.frame_time_us(number);
        let previous_us = self.previous.map(|p| self.header.frame_time_us(p));
        if !crate::frame_gap_ok(previous_us, time_us) {
            return Err(self.error(
                ncol + 1,
                TextErrorKind::FrameGap {
                    previous: self.previous,
                    found: number,
                    gap_s: (time_us - previous_us.unwrap_or(0)) as f64 / 1e6,
                },
            ));
        }
        let mut frame = FapFrame {
            time_us,
            mask,
            ..FapFrame::default()
        };
        let mut it = toks[1..].iter();
        for fap in mask.iter() {
            match fap {
                1 => {
                    let mut v = [0u8; 4];
                    for (k, (name, max)) in [
                        ("viseme_select1", 14),
                        ("viseme_select2", 14),
                        ("viseme_blend", 63),
                        ("viseme_def", 1),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        v[k] = self.small(it.next(), name, max)?;
                    }
                    frame.viseme = Viseme {
                        select1: v[0],
                        select2: v[1],
                        blend: v[2],
                        def: v[3] == 1,
                    };
                }
                2 => {
                    let mut v = [0u8; 6];
                    for (k, (name, max)) in [
                        ("expression_select1", 6),
                        ("expression_intensity1", 63),
                        ("expression_select2", 6),
                        ("expression_intensity2", 63),
                        ("init_face", 1),
                        ("expression_def", 1),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        v[k] = self.small(it.next(), name, max)?;
                    }
                    frame.expression = Expression {
                        select1: v[0],
                        intensity1: v[1],
                        select2: v[2],
                        intensity2: v[3],
                        init_face: v[4] == 1,
                        def: v[5] == 1,
                    };
                }
                n => {
                    let &(col, t) = it.next().expect("counted above");
                    let info = &mpeg4_fap::fap::FAPS[n - 1];
                    let what = || format!("FAP {n} ({})", info.name);
                    let value = std::str::from_utf8(t)
                        .ok()
                        .and_then(|s| s.parse::<f64>().ok())
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            self.error(
                                col + 1,
                                TextErrorKind::BadNumber {
                                    what: what(),
                                    found: quoted(t),
                                    expected: "a number of FAPU",
                                },
                            )
                        })?;
                    let limit = low_level_limit(n);
                    if value.abs() > limit {
                        return Err(self.error(
                            col + 1,
                            TextErrorKind::OutOfRange {
                                what: what(),
                                value,
                                min: -limit,
                                max: limit,
                            },
                        ));
                    }
                    frame.values[n - 1] = value as f32;
                }
            }
        }
        self.previous = Some(number);
        Ok(NumberedFrame { number, frame })
    }

    fn small(&self, tok: Option<&(usize, &[u8])>, name: &str, max: u8) -> Result<u8, TextError> {
        let &(col, t) = tok.expect("counted above");
        let expected = if max == 1 { "0 or 1" } else { "a whole number" };
        let v = parse_u64(t).ok_or_else(|| {
            self.error(
                col + 1,
                TextErrorKind::BadNumber {
                    what: name.to_owned(),
                    found: quoted(t),
                    expected,
                },
            )
        })?;
        if v > u64::from(max) {
            return Err(self.error(
                col + 1,
                TextErrorKind::OutOfRange {
                    what: name.to_owned(),
                    value: v as f64,
                    min: 0.0,
                    max: f64::from(max),
                },
            ));
        }
        Ok(v as u8)
    }
}

impl<R: BufRead> Iterator for FapFileReader<R> {
    type Item = Result<FapFrame, TextError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_numbered().map(|r| r.map(|n| n.frame))
    }
}

/// Reads only the header of a .fap file.
pub fn read_header<R: BufRead>(input: R) -> Result<FapHeader, TextError> {
    FapFileReader::new(input).map(|r| r.header().clone())
}

/// Reads a whole .fap file into memory (for small files and tests; use
/// [`FapFileReader`] to stream).
pub fn read_fap_file(path: impl AsRef<Path>) -> Result<(FapHeader, Vec<FapFrame>), TextError> {
    let mut reader = FapFileReader::open(path)?;
    let mut frames = Vec::new();
    for f in reader.by_ref() {
        frames.push(f?);
    }
    Ok((reader.header().clone(), frames))
}

/// Why a frame cannot be written to a .fap file.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Writing failed.
    #[error("writing failed: {0}")]
    Io(#[from] io::Error),
    /// A header field that the format cannot hold.
    #[error("the header's {field} cannot be written: {reason}")]
    BadHeader {
        /// Which field.
        field: &'static str,
        /// Why it cannot be written.
        reason: String,
    },
    /// A frame that the format cannot hold.
    #[error("frame {index}: {reason}")]
    BadFrame {
        /// 0-based index of the frame among those written.
        index: usize,
        /// Why it cannot be written.
        reason: String,
    },
    /// A frame whose time gives a frame number not after the one before.
    #[error(
        "frame {index} at {time_us} µs falls on frame number {number}, not after the previous frame's {previous}"
    )]
    FrameOrder {
        /// 0-based index of the frame among those written.
        index: usize,
        /// Its time in microseconds.
        time_us: i64,
        /// The frame number its time gives at the header's frame rate.
        number: i64,
        /// The previous frame's number.
        previous: i64,
    },
}

/// Writes a .fap file frame by frame: the header on creation, then a mask
/// line and a frame line per [`write_frame`](Self::write_frame).
pub struct FapFileWriter<W: Write> {
    out: W,
    header: FapHeader,
    index: usize,
    previous: Option<i64>,
    line: String,
}

impl<W: Write> FapFileWriter<W> {
    /// Writes `header`. Its `frame_count` must be the number of frames that
    /// will follow (or 0 for "not known").
    pub fn new(mut out: W, header: &FapHeader) -> Result<Self, WriteError> {
        if !(MIN_FPS..=MAX_FPS).contains(&header.fps) {
            return Err(WriteError::BadHeader {
                field: "frame rate",
                reason: format!("{} is not in {MIN_FPS}..={MAX_FPS}", header.fps),
            });
        }
        if header.version.split('.').next() != Some("2") || header.version.parse::<f64>().is_err() {
            return Err(WriteError::BadHeader {
                field: "version",
                reason: format!("`{}` is not 2.x", header.version),
            });
        }
        if header
            .name
            .chars()
            .any(|c| c.is_ascii_control() && c != '\t')
        {
            return Err(WriteError::BadHeader {
                field: "name",
                reason: "it holds a control character".into(),
            });
        }
        if header.mask_columns != FAP_COUNT && header.mask_columns != FAP_COUNT + 1 {
            return Err(WriteError::BadHeader {
                field: "mask_columns",
                reason: format!("{} is not 68 or 69", header.mask_columns),
            });
        }
        let name = if header.name.trim().is_empty() {
            "facekit"
        } else {
            header.name.trim()
        };
        writeln!(
            out,
            "{} {} {} {}",
            header.version, name, header.fps, header.frame_count
        )?;
        Ok(FapFileWriter {
            out,
            header: header.clone(),
            index: 0,
            previous: None,
            line: String::with_capacity(512),
        })
    }

    /// Writes one frame. Its `time_us` gives the frame number (the nearest
    /// at the header's frame rate), which must increase.
    pub fn write_frame(&mut self, frame: &FapFrame) -> Result<(), WriteError> {
        use std::fmt::Write as _;
        let bad = |reason: String| WriteError::BadFrame {
            index: self.index,
            reason,
        };
        let number = self.header.frame_number(frame.time_us);
        if number < 0 {
            return Err(bad(format!(
                "its time {} µs is before the start",
                frame.time_us
            )));
        }
        if let Some(previous) = self.previous
            && number <= previous
        {
            return Err(WriteError::FrameOrder {
                index: self.index,
                time_us: frame.time_us,
                number,
                previous,
            });
        }
        if frame.mask.0 & !FapMask::ALL.0 != 0 {
            return Err(bad("its mask has bits beyond FAP 68".into()));
        }
        self.line.clear();
        for fap in 1..=self.header.mask_columns {
            if fap > 1 {
                self.line.push(' ');
            }
            self.line
                .push(if frame.mask.contains(fap) { '1' } else { '0' });
        }
        self.line.push('\n');
        let _ = write!(self.line, "{number}");
        for fap in frame.mask.iter() {
            match fap {
                1 => {
                    let v = frame.viseme;
                    if v.select1 > 14 || v.select2 > 14 || v.blend > 63 {
                        return Err(bad(format!("its viseme {v:?} is out of range")));
                    }
                    let _ = write!(
                        self.line,
                        " {} {} {} {}",
                        v.select1,
                        v.select2,
                        v.blend,
                        u8::from(v.def)
                    );
                }
                2 => {
                    let e = frame.expression;
                    if e.select1 > 6 || e.select2 > 6 || e.intensity1 > 63 || e.intensity2 > 63 {
                        return Err(bad(format!("its expression {e:?} is out of range")));
                    }
                    let _ = write!(
                        self.line,
                        " {} {} {} {} {} {}",
                        e.select1,
                        e.intensity1,
                        e.select2,
                        e.intensity2,
                        u8::from(e.init_face),
                        u8::from(e.def)
                    );
                }
                n => {
                    let v = frame.values[n - 1];
                    let limit = low_level_limit(n);
                    if !v.is_finite() || f64::from(v).abs() > limit {
                        return Err(bad(format!("FAP {n} is {v}, outside ±{limit}")));
                    }
                    // f32's Display is the shortest text that reads back as
                    // the same f32, so writing then reading is exact.
                    let _ = write!(self.line, " {v}");
                }
            }
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())?;
        self.previous = Some(number);
        self.index += 1;
        Ok(())
    }

    /// Flushes and returns the output.
    pub fn finish(mut self) -> Result<W, WriteError> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Writes a whole .fap file. The header's `frame_count` is replaced by the
/// number of frames given.
pub fn write_fap_file<'a, W: Write>(
    out: W,
    header: &FapHeader,
    frames: impl IntoIterator<Item = &'a FapFrame, IntoIter: ExactSizeIterator>,
) -> Result<W, WriteError> {
    let frames = frames.into_iter();
    let header = FapHeader {
        frame_count: frames.len() as u64,
        ..header.clone()
    };
    let mut w = FapFileWriter::new(out, &header)?;
    for f in frames {
        w.write_frame(f)?;
    }
    w.finish()
}

/// The tokens of a line with their byte offsets.
fn tokens(line: &[u8]) -> Vec<(usize, &[u8])> {
    let mut out = Vec::with_capacity(80);
    let mut i = 0;
    while i < line.len() {
        while i < line.len() && (line[i] == b' ' || line[i] == b'\t') {
            i += 1;
        }
        let start = i;
        while i < line.len() && line[i] != b' ' && line[i] != b'\t' {
            i += 1;
        }
        if i > start {
            out.push((start, &line[start..i]));
        }
    }
    out
}

fn parse_u64(t: &[u8]) -> Option<u64> {
    if t.is_empty() || !t.iter().all(u8::is_ascii_digit) {
        return None;
    }
    std::str::from_utf8(t).ok()?.parse().ok()
}

fn lossy(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Input text as an error quotes it: bounded and escaped.
fn quoted(b: &[u8]) -> String {
    crate::quote_bytes(b)
}

fn trim_bytes(b: &[u8]) -> &[u8] {
    let start = b
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(b.len());
    let end = b
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(start, |e| e + 1);
    &b[start..end.max(start)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask_line(faps: &[usize]) -> String {
        (1..=68)
            .map(|f| if faps.contains(&f) { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" ")
    }

    #[test]
    fn header_name_keeps_spaces_and_paths() {
        let h = read_header(&b"2.1 AU Interpolation_1111.fap 25 1\n"[..]).unwrap();
        assert_eq!(
            (h.name.as_str(), h.fps, h.frame_count),
            ("AU Interpolation_1111.fap", 25.0, 1)
        );
        let h = read_header(&b"2.0\tC:\\Users\\x\\Temp File\t10\t3\r\n"[..]).unwrap();
        assert_eq!(h.name, "C:\\Users\\x\\Temp File");
        assert_eq!(h.version, "2.0");
    }

    #[test]
    fn reads_high_level_faps_with_4_and_6_values() {
        let text = format!(
            "# c\n2.2 hl 25 1\n{}\n0 1 10 63 1 1 40 6 20 1 0 120\n",
            mask_line(&[1, 2, 3])
        );
        let mut r = FapFileReader::new(text.as_bytes()).unwrap();
        let f = r.next().unwrap().unwrap();
        assert_eq!(
            f.viseme,
            Viseme {
                select1: 1,
                select2: 10,
                blend: 63,
                def: true
            }
        );
        assert_eq!(
            f.expression,
            Expression {
                select1: 1,
                intensity1: 40,
                select2: 6,
                intensity2: 20,
                init_face: true,
                def: false
            }
        );
        assert_eq!(f.get(3), Some(120.0));
        assert!(r.next().is_none());
    }

    /// Rule "only regular files": a device (read without end) and a FIFO
    /// (whose opening blocks while nothing writes to it) are refused before
    /// they are opened.
    #[test]
    fn open_refuses_devices_and_fifos_without_blocking() {
        let dir = std::env::temp_dir().join(format!("fap-text-fifo-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("in.fap");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo (coreutils) runs");
        assert!(made.success());
        let (tx, rx) = std::sync::mpsc::channel();
        for path in [PathBuf::from("/dev/zero"), fifo] {
            let tx = tx.clone();
            std::thread::spawn(move || {
                let _ = tx.send(FapFileReader::open(&path).err().map(|e| e.to_string()));
            });
        }
        for _ in 0..2 {
            // A generous bound against the hang, never a timing assertion.
            let err = rx
                .recv_timeout(std::time::Duration::from_secs(120))
                .expect("open returns instead of blocking");
            let err = err.expect("refused");
            assert!(err.contains("not a regular file"), "{err}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn tokens_split_on_spaces_and_tabs() {
        let t = tokens(b" a\t bb  c");
        assert_eq!(t, vec![(1, &b"a"[..]), (4, &b"bb"[..]), (8, &b"c"[..])]);
    }
}
