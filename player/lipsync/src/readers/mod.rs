//! Timed phonemes from the files and event streams other tools write.
//!
//! Every reader takes a [`BufRead`](std::io::BufRead) (or, for JSON and the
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

use crate::tables::Alphabet;
use crate::track::TimedPhoneme;
use crate::viseme::Articulation;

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
