//! PocketSphinx `-time yes` output.

use std::io::BufRead;

use super::lines::{Lines, fields, line_reader, seconds_us};
use super::{Located, ReadError, TimedWord};
use crate::tables::{Alphabet, articulation_of};
use crate::track::TimedPhoneme;

/// PocketSphinx's frame length: its `-time` end times name the last frame,
/// so a segment lasts until 10 ms after its printed end.
pub const FRAME_US: i64 = 10_000;

/// One line of PocketSphinx's `-time yes` output: a phone or a word (or a
/// filler such as `<sil>`, `<s>`, `[SPEECH]`, `+SPN+`) with its frames.
#[derive(Clone, Debug, PartialEq)]
pub struct PocketSphinxSegment {
    /// The token as printed (`was(2)`, `hh_`, `AA`).
    pub token: String,
    /// Its first frame's start, µs.
    pub start_us: i64,
    /// Its last frame's end (the printed end + [`FRAME_US`]), µs.
    pub end_us: i64,
    /// The printed confidence (posterior probability).
    pub confidence: f64,
}

impl PocketSphinxSegment {
    /// The token without an alternative-pronunciation suffix (`was(2)` ->
    /// `was`) and without the trailing `_` of a phone spelt as a word (the
    /// phone forced-alignment dictionary `hh_ HH`).
    pub fn base(&self) -> &str {
        let t = match self.token.find('(') {
            Some(i) if self.token.ends_with(')') => &self.token[..i],
            _ => &self.token,
        };
        t.strip_suffix('_').filter(|s| !s.is_empty()).unwrap_or(t)
    }

    /// Whether the token is an ARPAbet phone or a filler (so the output is
    /// phone-level), rather than a word.
    pub fn is_phone(&self) -> bool {
        self.is_filler() || articulation_of(Alphabet::Arpabet, self.base()).is_ok()
    }

    /// Whether the token is a silence or noise filler (`<s>`, `</s>`,
    /// `<sil>`, `SIL`, `[NOISE]`, `+NSN+`).
    pub fn is_filler(&self) -> bool {
        let b = self.base();
        matches!(b, "<s>" | "</s>" | "<sil>" | "SIL" | "sil")
            || (b.len() > 2 && b.starts_with('[') && b.ends_with(']'))
            || (b.len() > 2 && b.starts_with('+') && b.ends_with('+'))
    }

    /// The segment as a phoneme ([`Alphabet::Arpabet`]): fillers other
    /// than `+SPN+` (spoken noise) become `SIL`.
    pub fn to_phoneme(&self) -> TimedPhoneme {
        let b = self.base();
        let name = if self.is_filler() && b != "+SPN+" {
            "SIL"
        } else {
            b
        };
        TimedPhoneme::new(self.start_us, self.end_us, name)
    }

    /// The segment as a word, `None` for a filler.
    pub fn to_word(&self) -> Option<TimedWord> {
        (!self.is_filler()).then(|| TimedWord {
            start_us: self.start_us,
            end_us: self.end_us,
            word: self.base().to_owned(),
        })
    }
}

/// Reads PocketSphinx `-time yes` output (`pocketsphinx_continuous ...
/// -time yes`): an optional first line with the hypothesis, then one
/// `token start_s end_s confidence` line per segment. Segments come in time
/// order. Phone-level output (`-allphone`, or phone forced alignment) goes
/// straight into a track with [`PocketSphinxSegment::to_phoneme`];
/// word-level output needs a [`super::Phonemiser`].
pub struct PocketSphinxReader<R> {
    lines: Lines<R>,
    last_start_us: i64,
    hypothesis: Option<String>,
    ended: bool,
}

impl<R: BufRead> PocketSphinxReader<R> {
    /// Reads `reader`, naming it `file` in errors.
    pub fn new(reader: R, file: &str) -> PocketSphinxReader<R> {
        PocketSphinxReader {
            lines: Lines::new(reader, file),
            last_start_us: 0,
            hypothesis: None,
            ended: false,
        }
    }

    /// The hypothesis line, once read past it.
    pub fn hypothesis(&self) -> Option<&str> {
        self.hypothesis.as_deref()
    }

    fn parse_line(
        &mut self,
        line: &str,
    ) -> Result<Option<Located<PocketSphinxSegment>>, ReadError> {
        let f = fields(line);
        if f.is_empty() {
            return Ok(None);
        }
        let numeric = |s: &str| s.parse::<f64>().is_ok();
        let is_segment = f.len() == 4 && f[1..].iter().all(|(_, s)| numeric(s));
        if !is_segment && self.lines.line == 1 {
            self.hypothesis = Some(line.trim().to_owned());
            return Ok(None);
        }
        let expected = "`token start_s end_s confidence` (a PocketSphinx -time line)";
        if f.len() != 4 {
            let (col, found) = f.get(4).copied().unwrap_or((line.chars().count() + 1, ""));
            return Err(self.lines.expected(col, expected, found));
        }
        let (col, token) = f[0];
        let start = seconds_us(f[1].1).ok_or_else(|| {
            self.lines
                .expected(f[1].0, "a start time in seconds", f[1].1)
        })?;
        let last = seconds_us(f[2].1).ok_or_else(|| {
            self.lines
                .expected(f[2].0, "an end time in seconds", f[2].1)
        })?;
        if last < start {
            return Err(self
                .lines
                .expected(f[2].0, "an end time not before the start", f[2].1));
        }
        if start < self.last_start_us {
            return Err(self.lines.expected(
                f[1].0,
                "a start time not before the previous segment's",
                f[1].1,
            ));
        }
        let confidence = match f[3].1.parse::<f64>() {
            Ok(c) if c.is_finite() => c,
            _ => return Err(self.lines.expected(f[3].0, "a confidence", f[3].1)),
        };
        self.last_start_us = start;
        Ok(Some(Located {
            value: PocketSphinxSegment {
                token: token.to_owned(),
                start_us: start,
                end_us: last + FRAME_US,
                confidence,
            },
            line: self.lines.line,
            column: col,
        }))
    }
}

line_reader!(PocketSphinxReader, Located<PocketSphinxSegment>);
