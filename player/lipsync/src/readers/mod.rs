//! Timed phonemes from the files and event streams other tools write.
//!
//! Every reader takes a [`BufRead`] (or, for JSON and the
//! alignment shapes, a `&str`) and the name to report errors under; it
//! yields [`Located`] items (the phoneme and the line and column it came
//! from) one at a time, and rejects a malformed line with a [`ReadError`]
//! naming file:line:column and what was expected there. Lines are read with
//! a length limit ([`MAX_LINE_BYTES`]), so no input makes a reader hold
//! unbounded memory.
//!
//! Word- and character-level timings (TTS services, Whisper-style
//! recognisers) need a [`Phonemiser`]: each word becomes phonemes that are
//! spread over the word's interval ([`spread_word`]).

use core::fmt;
use std::io::BufRead;

use crate::tables::Alphabet;
use crate::track::{LipSyncError, PhonemeTrackSource, TimedPhoneme};
use crate::viseme::Articulation;

mod alignment;
mod azure;
mod espeak;
mod lines;
mod pho;
mod pocketsphinx;
mod rhubarb;
mod source;

pub use alignment::{
    phonemise_words, read_character_timestamps, read_word_timestamps, trim_punctuation,
};
pub use azure::{AzureViseme, read_azure_visemes};
pub use espeak::{EVENTS_HEADER, EspeakEventReader, sniff_alphabet};
pub use pho::{MbrolaReader, XfacePhoReader};
pub use pocketsphinx::{FRAME_US, PocketSphinxReader, PocketSphinxSegment};
pub use rhubarb::{RhubarbTsvReader, RhubarbXmlReader, read_rhubarb_json};
pub use source::{PhonemeStreamSource, probe_duration_us, read_error};

/// The longest line a reader accepts.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// An item with the line and column (1-based) it was read at.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Located<T> {
    /// The item.
    pub value: T,
    /// Its line (1-based).
    pub line: usize,
    /// Its column (1-based, in characters).
    pub column: usize,
}

/// What went wrong at a place in an input.
#[derive(Debug, thiserror::Error)]
pub enum ReadErrorKind {
    /// The input has something else than what the format has there.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What the format has there.
        expected: String,
        /// What the input has (quoted, shortened).
        found: String,
    },
    /// A line longer than [`MAX_LINE_BYTES`].
    #[error("a line longer than {0} bytes")]
    LineTooLong(usize),
    /// Reading failed.
    #[error("read failed: {0}")]
    Io(#[source] std::io::Error),
}

/// A malformed input, with where: `file:line:column: expected X, found Y`.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{column}: {kind}")]
pub struct ReadError {
    /// The input's name (a path, or what the caller calls it).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// What is wrong.
    #[source]
    pub kind: ReadErrorKind,
}

impl ReadError {
    /// An "expected X, found Y" error at `line:column` of `file`.
    pub fn expected(
        file: &str,
        line: usize,
        column: usize,
        expected: impl Into<String>,
        found: impl AsRef<str>,
    ) -> ReadError {
        ReadError {
            file: file.to_owned(),
            line,
            column,
            kind: ReadErrorKind::Expected {
                expected: expected.into(),
                found: quote(found.as_ref()),
            },
        }
    }

    /// Whether the input could not be read at all (rather than being
    /// malformed).
    pub fn is_io(&self) -> bool {
        matches!(self.kind, ReadErrorKind::Io(_))
    }
}

/// `s` quoted for an error message, shortened to 40 characters; "the end of
/// the line" for an empty string.
pub(crate) fn quote(s: &str) -> String {
    if s.is_empty() {
        return "nothing".to_owned();
    }
    let mut q: String = s.chars().take(40).collect();
    if q.len() < s.len() {
        q.push('…');
    }
    format!("{q:?}")
}

/// Turns words into phonemes: what word- and character-level timings need.
/// The espeak-ng plugin supplies one over espeak-ng; tests use tables.
pub trait Phonemiser {
    /// The alphabet of the phonemes it gives.
    fn alphabet(&self) -> Alphabet;

    /// The phonemes of `word` (already stripped of surrounding punctuation),
    /// in order; an empty list for a word with no sound of its own.
    fn phonemise(&mut self, word: &str) -> Result<Vec<String>, PhonemiserError>;
}

/// A word the [`Phonemiser`] could not turn into phonemes.
#[derive(Debug, thiserror::Error)]
#[error("cannot phonemise {word:?}: {reason}")]
pub struct PhonemiserError {
    /// The word.
    pub word: String,
    /// Why.
    pub reason: String,
}

/// A word and its interval, as alignment JSON gives them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TimedWord {
    /// When it starts, µs.
    pub start_us: i64,
    /// When it ends, µs.
    pub end_us: i64,
    /// The word.
    pub word: String,
}

/// Spreads `phonemes` over `start_us..end_us`: vowels (a phoneme whose
/// first viseme is 10-14) take two shares, other phonemes one, so
/// consonants are shorter as they are in speech (a rough rule; a TTS that
/// gives phoneme timings should be read directly instead). Names not in
/// `alphabet`'s tables take one share; the track reports them when pushed.
pub fn spread_word(
    alphabet: Alphabet,
    start_us: i64,
    end_us: i64,
    phonemes: &[String],
) -> Vec<TimedPhoneme> {
    let shares: Vec<u32> = phonemes
        .iter()
        .map(|p| match crate::tables::articulation_of(alphabet, p) {
            Ok(Articulation::Visemes(v)) if v.first().is_some_and(|c| c.is_vowel()) => 2,
            _ => 1,
        })
        .collect();
    let total: u32 = shares.iter().sum();
    let span = (end_us - start_us).max(0) as f64;
    let mut out = Vec::with_capacity(phonemes.len());
    let mut acc = 0u32;
    let mut t = start_us;
    for (p, share) in phonemes.iter().zip(&shares) {
        acc += share;
        let until = if acc == total {
            end_us.max(start_us)
        } else {
            start_us + (span * f64::from(acc) / f64::from(total)).round() as i64
        };
        out.push(TimedPhoneme::new(t, until, p.clone()));
        t = until;
    }
    out
}

impl fmt::Display for TimedWord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:?} {:.3}-{:.3} s",
            self.word,
            self.start_us as f64 / 1e6,
            self.end_us as f64 / 1e6
        )
    }
}

/// serde_json's error as a [`ReadError`] at its line and column.
pub(crate) fn json_error(file: &str, e: &serde_json::Error) -> ReadError {
    let msg = e.to_string();
    // serde_json appends " at line L column C"; the position is ours to say.
    let msg = match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_owned(),
        None => msg,
    };
    let (expected, found) = if let Some((a, b)) = msg.split_once(", found ") {
        (a.trim_start_matches("expected ").to_owned(), b.to_owned())
    } else if let Some(field) = msg.strip_prefix("missing field ") {
        (
            format!("the field {field}"),
            "an object without it".to_owned(),
        )
    } else if msg.starts_with("EOF while parsing") {
        ("more JSON".to_owned(), "the end of the input".to_owned())
    } else if let Some(rest) = msg.strip_prefix("invalid type: ") {
        match rest.split_once(", expected ") {
            Some((found, expected)) => (expected.to_owned(), found.to_owned()),
            None => ("another type".to_owned(), rest.to_owned()),
        }
    } else {
        ("JSON of the documented shape".to_owned(), msg)
    };
    ReadError {
        file: file.to_owned(),
        line: e.line().max(1),
        column: e.column().max(1),
        kind: ReadErrorKind::Expected { expected, found },
    }
}

/// The timed-phoneme formats the readers know.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// MBROLA `.pho` ([`MbrolaReader`]).
    Mbrola,
    /// Xface `.pho` ([`XfacePhoReader`]).
    Xface,
    /// PocketSphinx `-time yes` output, phone level ([`PocketSphinxReader`]).
    PocketSphinx,
    /// Rhubarb TSV ([`RhubarbTsvReader`]).
    RhubarbTsv,
    /// Rhubarb XML ([`RhubarbXmlReader`]).
    RhubarbXml,
    /// Rhubarb JSON ([`read_rhubarb_json`]).
    RhubarbJson,
    /// An espeak-ng event dump with names in the given alphabet
    /// ([`Alphabet::EspeakAscii`] or [`Alphabet::Ipa`]; [`EspeakEventReader`]).
    EspeakEvents(Alphabet),
    /// Azure Speech viseme events ([`read_azure_visemes`]).
    Azure,
}

impl Format {
    /// The alphabet of the phoneme names the format carries.
    pub fn alphabet(self) -> Alphabet {
        match self {
            Format::Mbrola | Format::Xface => Alphabet::Sampa,
            Format::PocketSphinx => Alphabet::Arpabet,
            Format::RhubarbTsv | Format::RhubarbXml | Format::RhubarbJson => Alphabet::Rhubarb,
            Format::EspeakEvents(a) => a,
            Format::Azure => Alphabet::Azure,
        }
    }

    /// Whether the reader streams (else the whole input is parsed at once).
    pub fn streams(self) -> bool {
        !matches!(self, Format::RhubarbJson | Format::Azure)
    }

    /// The format of a file by its content (`head`: its first few KiB) and
    /// name: JSON by its keys (`mouthCues`, `visemeId`), XML by
    /// `<rhubarbResult`, an event dump by its header, PocketSphinx by its
    /// `token start end confidence` lines, a `.pho` as Xface's when every
    /// phoneme line has one number with a decimal point (cumulative
    /// seconds) and MBROLA's otherwise, Rhubarb TSV by `seconds<TAB>shape`.
    pub fn sniff(name: &str, head: &str) -> Option<Format> {
        let t = head.trim_start_matches('\u{feff}').trim_start();
        if t.starts_with('{') || t.starts_with('[') {
            if head.contains("\"mouthCues\"") {
                return Some(Format::RhubarbJson);
            }
            if [
                "\"visemeId\"",
                "\"VisemeId\"",
                "\"audioOffset\"",
                "\"AudioOffset\"",
            ]
            .iter()
            .any(|k| head.contains(k))
            {
                return Some(Format::Azure);
            }
            return None;
        }
        if t.starts_with('<') {
            return head
                .contains("<rhubarbResult")
                .then_some(Format::RhubarbXml);
        }
        if t.starts_with(EVENTS_HEADER) {
            return Some(Format::EspeakEvents(sniff_alphabet(head)));
        }
        let data: Vec<Vec<&str>> = head
            .lines()
            .take(40)
            .map(|l| l.split(';').next().unwrap_or(""))
            .map(|l| l.split_whitespace().collect::<Vec<_>>())
            .filter(|f| !f.is_empty())
            .collect();
        let num = |s: &str| s.parse::<f64>().is_ok();
        // A last line may be cut short by the head's length.
        let data = &data[..data.len().saturating_sub(1).max(data.len().min(1))];
        if data.is_empty() {
            return None;
        }
        let tsv = head.lines().take(40).filter(|l| !l.is_empty()).all(|l| {
            let c: Vec<&str> = l.split('\t').collect();
            c.len() == 2 && num(c[0]) && c[1].len() == 1
        });
        if tsv {
            return Some(Format::RhubarbTsv);
        }
        let sphinx_lines = data
            .iter()
            .filter(|f| f.len() == 4 && f[1..].iter().all(|s| num(s)))
            .count();
        if sphinx_lines + 1 >= data.len() && sphinx_lines > 0 {
            return Some(Format::PocketSphinx);
        }
        let is_pho = name.to_ascii_lowercase().ends_with(".pho");
        let phoneme_lines = data.iter().filter(|f| f.len() >= 2 && num(f[1])).count();
        if phoneme_lines == data.len() || is_pho {
            let xface = data.iter().all(|f| f.len() == 2 && f[1].contains('.'));
            return Some(if xface { Format::Xface } else { Format::Mbrola });
        }
        None
    }
}

/// A boxed stream of located phonemes.
pub type PhonemeStream<'a> =
    Box<dyn Iterator<Item = Result<Located<TimedPhoneme>, ReadError>> + Send + 'a>;

/// The phonemes of `reader` in `format` (named `file` in errors), streamed
/// where the format allows ([`Format::streams`]; JSON is parsed whole).
/// PocketSphinx output must be phone level: a word is an error naming its
/// place (word-level output needs [`phonemise_words`]).
pub fn read_phonemes<'a, R: BufRead + Send + 'a>(
    format: Format,
    mut reader: R,
    file: &str,
) -> Result<PhonemeStream<'a>, ReadError> {
    let whole = |reader: &mut R| -> Result<String, ReadError> {
        let mut s = String::new();
        reader.read_to_string(&mut s).map_err(|e| ReadError {
            file: file.to_owned(),
            line: 1,
            column: 1,
            kind: if e.kind() == std::io::ErrorKind::InvalidData {
                ReadErrorKind::Expected {
                    expected: "UTF-8 text".to_owned(),
                    found: "bytes that are not UTF-8".to_owned(),
                }
            } else {
                ReadErrorKind::Io(e)
            },
        })?;
        Ok(s)
    };
    Ok(match format {
        Format::Mbrola => Box::new(MbrolaReader::new(reader, file)),
        Format::Xface => Box::new(XfacePhoReader::new(reader, file)),
        Format::RhubarbTsv => Box::new(RhubarbTsvReader::new(reader, file)),
        Format::RhubarbXml => Box::new(RhubarbXmlReader::new(reader, file)),
        Format::EspeakEvents(_) => Box::new(EspeakEventReader::new(reader, file)),
        Format::PocketSphinx => {
            let name = file.to_owned();
            Box::new(PocketSphinxReader::new(reader, file).map(move |r| {
                let seg = r?;
                if !seg.value.is_phone() {
                    return Err(ReadError::expected(
                        &name,
                        seg.line,
                        seg.column,
                        "an ARPAbet phone or a filler (word-level output needs a phonemiser)",
                        &seg.value.token,
                    ));
                }
                Ok(Located {
                    value: seg.value.to_phoneme(),
                    line: seg.line,
                    column: seg.column,
                })
            }))
        }
        Format::RhubarbJson => Box::new(
            read_rhubarb_json(&whole(&mut reader)?, file)?
                .into_iter()
                .map(Ok),
        ),
        Format::Azure => Box::new(
            read_azure_visemes(&whole(&mut reader)?, file)?
                .into_iter()
                .map(Ok),
        ),
    })
}

/// Pushes a phoneme read at a place into `track`; a phoneme the track
/// refuses (unknown, a bad interval, out of order) becomes a [`ReadError`]
/// at that place.
pub fn push_located(
    track: &mut PhonemeTrackSource,
    item: Located<TimedPhoneme>,
    file: &str,
) -> Result<(), ReadError> {
    let (line, column) = (item.line, item.column);
    track.push(item.value).map_err(|e| {
        let (expected, found) = match &e {
            LipSyncError::Unknown(u) => (
                format!("a phoneme of the {} table", u.alphabet),
                u.phoneme.clone(),
            ),
            LipSyncError::BadInterval {
                phoneme,
                start_us,
                end_us,
                ..
            } => (
                "a phoneme whose end is not before its start".to_owned(),
                format!("{phoneme} at {start_us}..{end_us} µs"),
            ),
            LipSyncError::OutOfOrder {
                phoneme,
                start_us,
                previous_start_us,
                ..
            } => (
                format!("a phoneme starting at or after {previous_start_us} µs"),
                format!("{phoneme} at {start_us} µs"),
            ),
            other => (other.to_string(), String::new()),
        };
        ReadError::expected(file, line, column, expected, found)
    })
}

/// The line and column of the `{` of every object in the JSON array that
/// is the document (`key` None) or the value of the first `"key"`: where
/// serde_json does not say (values that parsed but break a rule).
pub(crate) fn array_object_positions(json: &str, key: Option<&str>) -> Vec<(usize, usize)> {
    let at = match key {
        None => 0,
        Some(k) => match json.find(&format!("\"{k}\"")) {
            Some(i) => i,
            None => return Vec::new(),
        },
    };
    let before = &json[..at];
    let mut line = 1 + before.matches('\n').count();
    let mut col = before.rsplit('\n').next().map_or(0, |l| l.chars().count());
    let mut depth = 0usize;
    let mut in_string = false;
    let mut escaped = false;
    let mut out = Vec::new();
    let mut started = false;
    for c in json[at..].chars() {
        col += 1;
        if c == '\n' {
            line += 1;
            col = 0;
            continue;
        }
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '[' if !started => {
                started = true;
                depth = 1;
            }
            '[' | '{' if started => {
                if c == '{' && depth == 1 {
                    out.push((line, col));
                }
                depth += 1;
            }
            ']' | '}' if started => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            _ => {}
        }
    }
    out
}
