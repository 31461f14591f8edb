//! What every reader yields, its errors, and the line-by-line CSV reading
//! the CSV readers share.

use std::io::{BufRead, Read};

/// How a channel's values behave under calibration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelKind {
    /// A blendshape weight or action-unit intensity: 0 at rest, one-sided,
    /// so after the neutral is subtracted it is kept at or above 0.
    Weight,
    /// An angle in radians, signed.
    Angle,
}

/// One value a tracker writes per frame (a blendshape, an AU, an angle).
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The name the mapping knows it by (`jawOpen`, `AU12`, `pose_Ry`).
    pub name: String,
    /// Weight or angle.
    pub kind: ChannelKind,
    /// Whether the file has it at all (MediaPipe has no `tongueOut`): a
    /// channel that is not present is 0 in every frame and said so in the
    /// [summary](crate::cleanup::ChannelSummary).
    pub present: bool,
}

/// One frame of tracker values, before mapping.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Time from the first frame of the file, microseconds.
    pub time_us: i64,
    /// One value per [`Channel`], in the reader's channel order.
    pub values: Vec<f32>,
    /// Whether the tracker trusted this frame (OpenFace's `success` and
    /// `confidence`); an untrusted frame holds the last good pose.
    pub good: bool,
}

/// A tracker file read frame by frame.
pub trait TrackReader: Send {
    /// The channels of every [`Sample`], in order.
    fn channels(&self) -> &[Channel];
    /// The next frame, or `None` at the end of the file.
    fn next_sample(&mut self) -> Result<Option<Sample>, ReadError>;
    /// Values outside their range that were clamped so far (Live Link
    /// Face's slight overshoots).
    fn clamped(&self) -> usize {
        0
    }
}

/// A tracker file that cannot be read: where, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// Malformed content at a place in the file.
    #[error("{file}:{line}:{column}: {message}")]
    Malformed {
        /// The file's name as given.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What was found and what was expected.
        message: String,
    },
    /// Reading failed.
    #[error("{file}: {source}")]
    Io {
        /// The file's name as given.
        file: String,
        /// Why.
        source: std::io::Error,
    },
}

/// The longest CSV line read: OpenFace's 714 columns take about 8 KB.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// A CSV file read one line at a time, with the position of every field.
pub(crate) struct CsvLines<R> {
    input: R,
    pub(crate) file: String,
    /// The 1-based number of the line last read.
    pub(crate) line: usize,
    buf: Vec<u8>,
}

/// One field of a line: its text, trimmed, and its 1-based column.
pub(crate) struct Field<'a> {
    pub(crate) text: &'a str,
    pub(crate) column: usize,
}

impl<R: BufRead> CsvLines<R> {
    pub(crate) fn new(input: R, file: &str) -> CsvLines<R> {
        CsvLines {
            input,
            file: file.to_string(),
            line: 0,
            buf: Vec::new(),
        }
    }

    pub(crate) fn error(&self, column: usize, message: impl Into<String>) -> ReadError {
        ReadError::Malformed {
            file: self.file.clone(),
            line: self.line,
            column,
            message: message.into(),
        }
    }

    /// Reads the next line that is not blank; `false` at the end. Its
    /// fields are then [`CsvLines::fields`].
    pub(crate) fn next_line(&mut self) -> Result<bool, ReadError> {
        loop {
            self.buf.clear();
            let n = self
                .input
                .by_ref()
                .take(MAX_LINE_BYTES as u64 + 1)
                .read_until(b'\n', &mut self.buf)
                .map_err(|source| ReadError::Io {
                    file: self.file.clone(),
                    source,
                })?;
            if n == 0 {
                return Ok(false);
            }
            self.line += 1;
            if self.buf.len() > MAX_LINE_BYTES {
                return Err(self.error(1, format!("a line longer than {MAX_LINE_BYTES} bytes")));
            }
            if let Err(e) = std::str::from_utf8(&self.buf) {
                let valid = &self.buf[..e.valid_up_to()];
                let col = String::from_utf8_lossy(valid).chars().count() + 1;
                return Err(self.error(col, "bytes that are not UTF-8 text"));
            }
            if !self.text().trim().is_empty() {
                return Ok(true);
            }
        }
    }

    /// The line last read, without its line end (and a byte-order mark).
    fn text(&self) -> &str {
        // next_line checked the bytes.
        let text = std::str::from_utf8(&self.buf).unwrap_or("");
        let text = if self.line == 1 {
            text.strip_prefix('\u{feff}').unwrap_or(text)
        } else {
            text
        };
        text.trim_end_matches(['\n', '\r'])
    }

    /// The fields of the line last read, split at commas and trimmed
    /// (OpenFace writes `", "` separators).
    pub(crate) fn fields(&self) -> Vec<Field<'_>> {
        let text = self.text();
        let mut fields = Vec::new();
        let mut column = 1;
        for raw in text.split(',') {
            let lead = raw.len() - raw.trim_start().len();
            fields.push(Field {
                text: raw.trim(),
                column: column + raw[..lead].chars().count(),
            });
            column += raw.chars().count() + 1;
        }
        fields
    }

    /// The column just past the end of the line last read.
    pub(crate) fn end_column(&self) -> usize {
        self.text().chars().count() + 1
    }
}

/// A number field: a finite decimal number, or an error at its column.
pub(crate) fn number<R: BufRead>(
    lines: &CsvLines<R>,
    field: &Field<'_>,
    what: &str,
) -> Result<f64, ReadError> {
    match field.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(lines.error(
            field.column,
            format!(
                "{what}: expected a finite number, found {}",
                quote(field.text)
            ),
        )),
    }
}

/// `text` quoted for a message, at most 40 characters of it.
pub(crate) fn quote(text: &str) -> String {
    let short: String = text.chars().take(40).collect();
    let more = if short.len() < text.len() { "..." } else { "" };
    format!("{:?}{more}", short)
}
