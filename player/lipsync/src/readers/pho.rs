//! MBROLA and Xface `.pho` files.

use std::io::BufRead;

use super::lines::{Lines, fields, line_reader, millis_us, seconds_us};
use super::{Located, ReadError};
use crate::track::TimedPhoneme;

/// MBROLA's `.pho` input: one phoneme a line, `name duration_ms [position%
/// pitch_Hz]...` (SAMPA names, [`crate::Alphabet::Sampa`]); `;` starts a
/// comment, blank lines are skipped, and a lone `#` (MBROLA's flush
/// command) ends nothing and is skipped. Phonemes follow each other: each
/// starts where the previous ended. Pitch pairs are checked (positions
/// 0-100, pitches positive) but not used.
pub struct MbrolaReader<R> {
    lines: Lines<R>,
    t_us: i64,
    ended: bool,
}

impl<R: BufRead> MbrolaReader<R> {
    /// Reads `reader`, naming it `file` in errors.
    pub fn new(reader: R, file: &str) -> MbrolaReader<R> {
        MbrolaReader {
            lines: Lines::new(reader, file),
            t_us: 0,
            ended: false,
        }
    }

    fn parse_line(&mut self, line: &str) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        let data = line.split(';').next().unwrap_or("");
        let f = fields(data);
        let Some(&(col, name)) = f.first() else {
            return Ok(None);
        };
        if name == "#" && f.len() == 1 {
            return Ok(None);
        }
        let Some(&(dcol, dur)) = f.get(1) else {
            return Err(self.lines.expected(
                data.chars().count() + 1,
                "a duration in milliseconds after the phoneme",
                "",
            ));
        };
        let dur_us = millis_us(dur).ok_or_else(|| {
            self.lines
                .expected(dcol, "a duration in milliseconds (a number ≥ 0)", dur)
        })?;
        let pitch = &f[2..];
        for pair in pitch.chunks(2) {
            let (pcol, pos) = pair[0];
            match pos.parse::<f64>() {
                Ok(p) if (0.0..=100.0).contains(&p) => {}
                _ => {
                    return Err(self.lines.expected(
                        pcol,
                        "a pitch position in percent (0-100)",
                        pos,
                    ));
                }
            }
            let Some(&(hcol, hz)) = pair.get(1) else {
                return Err(self.lines.expected(
                    data.chars().count() + 1,
                    "a pitch in Hz after the position",
                    "",
                ));
            };
            match hz.parse::<f64>() {
                Ok(h) if h.is_finite() && h > 0.0 => {}
                _ => return Err(self.lines.expected(hcol, "a pitch in Hz (> 0)", hz)),
            }
        }
        let start = self.t_us;
        self.t_us = start.saturating_add(dur_us);
        Ok(Some(Located {
            value: TimedPhoneme::new(start, self.t_us, name),
            line: self.lines.line,
            column: col,
        }))
    }
}

line_reader!(MbrolaReader, Located<TimedPhoneme>);

/// Xface's `.pho` variant (its `PHOLoader`): one phoneme a line, `name
/// end_s`, the end a cumulative time in seconds (Festival's phone names,
/// read as [`crate::Alphabet::Sampa`]). Each phoneme starts where the
/// previous ended; ends must not decrease. Blank lines are skipped.
pub struct XfacePhoReader<R> {
    lines: Lines<R>,
    t_us: i64,
    ended: bool,
}

impl<R: BufRead> XfacePhoReader<R> {
    /// Reads `reader`, naming it `file` in errors.
    pub fn new(reader: R, file: &str) -> XfacePhoReader<R> {
        XfacePhoReader {
            lines: Lines::new(reader, file),
            t_us: 0,
            ended: false,
        }
    }

    fn parse_line(&mut self, line: &str) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        let f = fields(line);
        let Some(&(col, name)) = f.first() else {
            return Ok(None);
        };
        let Some(&(ecol, end)) = f.get(1) else {
            return Err(self.lines.expected(
                line.chars().count() + 1,
                "the phoneme's end time in seconds after its name",
                "",
            ));
        };
        if let Some(&(xcol, extra)) = f.get(2) {
            return Err(self.lines.expected(xcol, "the end of the line", extra));
        }
        let end_us = seconds_us(end).ok_or_else(|| {
            self.lines
                .expected(ecol, "an end time in seconds (≥ 0)", end)
        })?;
        if end_us < self.t_us {
            return Err(self.lines.expected(
                ecol,
                &format!(
                    "an end time of at least {:.3} s (the previous phoneme's end)",
                    self.t_us as f64 / 1e6
                ),
                end,
            ));
        }
        let start = self.t_us;
        self.t_us = end_us;
        Ok(Some(Located {
            value: TimedPhoneme::new(start, end_us, name),
            line: self.lines.line,
            column: col,
        }))
    }
}

line_reader!(XfacePhoReader, Located<TimedPhoneme>);
