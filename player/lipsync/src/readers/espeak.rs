//! espeak-ng event dumps.

use std::io::BufRead;

use super::lines::{Lines, line_reader, millis_us, tabs};
use super::{Located, ReadError};
use crate::track::TimedPhoneme;

/// The header line of an event dump.
pub const EVENTS_HEADER: &str = "audio_position_ms\tevent\ttext_position\tvalue";

/// Reads an espeak-ng event dump (`corpus/speech/espeak-ng/events_*.tsv`:
/// the events of `espeak_SetSynthCallback` with phoneme events on, one a
/// line): the header [`EVENTS_HEADER`], then `audio_position_ms TAB event
/// TAB text_position TAB value` with events `sentence`, `word`, `phoneme`,
/// `mark`, `end` (and `msg_terminated`, `play`, `list_terminated`,
/// `sample_rate`, which say nothing of the mouth); `#` starts a comment
/// line. A phoneme lasts until the next phoneme or `end` event (espeak-ng
/// reports starts only). The names are espeak-ng's ASCII mnemonics or, from
/// a run with `espeakINITIALIZE_PHONEME_IPA`, IPA (empty for pauses): the
/// caller picks the alphabet ([`sniff_alphabet`] can tell).
pub struct EspeakEventReader<R> {
    lines: Lines<R>,
    pending: Option<Located<TimedPhoneme>>,
    last_us: i64,
    header: bool,
    ended: bool,
}

/// The alphabet of an event dump's phoneme names: IPA if any name is
/// empty or not ASCII, else espeak-ng's ASCII mnemonics.
pub fn sniff_alphabet(text: &str) -> crate::Alphabet {
    let ipa = text.lines().any(|l| {
        let c: Vec<&str> = l.split('\t').collect();
        c.len() == 4 && c[1] == "phoneme" && (c[3].is_empty() || !c[3].is_ascii())
    });
    if ipa {
        crate::Alphabet::Ipa
    } else {
        crate::Alphabet::EspeakAscii
    }
}

const KNOWN_EVENTS: [&str; 9] = [
    "sentence",
    "word",
    "phoneme",
    "mark",
    "end",
    "msg_terminated",
    "play",
    "list_terminated",
    "sample_rate",
];

impl<R: BufRead> EspeakEventReader<R> {
    /// Reads `reader`, naming it `file` in errors.
    pub fn new(reader: R, file: &str) -> EspeakEventReader<R> {
        EspeakEventReader {
            lines: Lines::new(reader, file),
            pending: None,
            last_us: 0,
            header: false,
            ended: false,
        }
    }

    /// One line: `Some(time)` for an event that ends the pending phoneme,
    /// with the new phoneme if it is one.
    #[allow(clippy::type_complexity)]
    fn parse_event(
        &mut self,
        line: &str,
    ) -> Result<Option<(i64, Option<Located<TimedPhoneme>>)>, ReadError> {
        if !self.header {
            if line != EVENTS_HEADER {
                return Err(self
                    .lines
                    .expected(1, &format!("the header {EVENTS_HEADER:?}"), line));
            }
            self.header = true;
            return Ok(None);
        }
        if line.is_empty() || line.starts_with('#') {
            return Ok(None);
        }
        let f = tabs(line);
        if f.len() != 4 {
            let (col, found) = f.get(4).copied().unwrap_or((line.chars().count() + 1, ""));
            return Err(self.lines.expected(
                col,
                "4 tab-separated fields: audio_position_ms, event, text_position, value",
                found,
            ));
        }
        let t = millis_us(f[0].1).ok_or_else(|| {
            self.lines
                .expected(f[0].0, "an audio position in milliseconds", f[0].1)
        })?;
        if t < self.last_us {
            return Err(self.lines.expected(
                f[0].0,
                "an audio position not before the previous event's",
                f[0].1,
            ));
        }
        let event = f[1].1;
        if !KNOWN_EVENTS.contains(&event) {
            return Err(self.lines.expected(
                f[1].0,
                "an espeak-ng event name (sentence, word, phoneme, mark, end, ...)",
                event,
            ));
        }
        if f[2].1.parse::<u64>().is_err() {
            return Err(self.lines.expected(f[2].0, "a text position", f[2].1));
        }
        self.last_us = t;
        Ok(match event {
            "phoneme" => Some((
                t,
                Some(Located {
                    value: TimedPhoneme::new(t, t, f[3].1),
                    line: self.lines.line,
                    column: f[3].0,
                }),
            )),
            "end" | "msg_terminated" => Some((t, None)),
            _ => None,
        })
    }

    /// An event ends the pending phoneme, which is then complete.
    fn parse_line(&mut self, line: &str) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        let Some((t, next)) = self.parse_event(line)? else {
            return Ok(None);
        };
        let done = self.pending.take().map(|mut p| {
            p.value.end_us = t;
            p
        });
        self.pending = next;
        Ok(done)
    }

    /// The end of the input.
    fn finish(&mut self) -> Result<Option<Located<TimedPhoneme>>, ReadError> {
        if !self.header {
            return Err(self
                .lines
                .expected(1, &format!("the header {EVENTS_HEADER:?}"), ""));
        }
        // No end event: the last phoneme has no known length.
        Ok(self.pending.take())
    }
}

line_reader!(EspeakEventReader, Located<TimedPhoneme>, finish = finish);
