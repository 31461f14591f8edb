//! Word- and character-level timestamps, as TTS services and recognisers
//! return them, turned into phonemes through a [`Phonemiser`].

use super::{
    Located, Phonemiser, PhonemiserError, ReadError, TimedWord, array_object_positions, json_error,
    spread_word,
};
use crate::track::TimedPhoneme;

/// Reads word timestamps: an object with `words: [{"word", "start", "end"}]`
/// (OpenAI's transcription `verbose_json` with word timestamps, Whisper-style
/// recognisers), or that list alone. Times are seconds; other fields are
/// ignored. Words come in time order.
pub fn read_word_timestamps(json: &str, file: &str) -> Result<Vec<TimedWord>, ReadError> {
    #[derive(serde::Deserialize)]
    struct Raw {
        word: String,
        start: f64,
        end: f64,
    }
    #[derive(serde::Deserialize)]
    struct Doc {
        words: Vec<Raw>,
    }
    let list = json.trim_start().starts_with('[');
    let raw: Vec<Raw> = if list {
        serde_json::from_str(json)
    } else {
        serde_json::from_str::<Doc>(json).map(|d| d.words)
    }
    .map_err(|e| json_error(file, &e))?;
    let positions = array_object_positions(json, (!list).then_some("words"));
    let mut words = Vec::with_capacity(raw.len());
    for (i, r) in raw.into_iter().enumerate() {
        let (line, column) = positions.get(i).copied().unwrap_or((1, 1));
        let ok = |v: f64| v.is_finite() && (0.0..=1e7).contains(&v);
        let start_us = (r.start * 1e6).round() as i64;
        if !(ok(r.start) && ok(r.end) && r.end >= r.start) {
            return Err(ReadError::expected(
                file,
                line,
                column,
                "a word with 0 ≤ start ≤ end (seconds)",
                format!("start {} end {}", r.start, r.end),
            ));
        }
        if words
            .last()
            .is_some_and(|w: &TimedWord| start_us < w.start_us)
        {
            return Err(ReadError::expected(
                file,
                line,
                column,
                "a word that starts not before the previous one",
                &r.word,
            ));
        }
        words.push(TimedWord {
            start_us,
            end_us: (r.end * 1e6).round() as i64,
            word: r.word,
        });
    }
    Ok(words)
}
/// Reads character timestamps: ElevenLabs' `alignment` object
/// (`{"characters": [...], "character_start_times_seconds": [...],
/// "character_end_times_seconds": [...]}`), or a response holding it as
/// `alignment` or `normalized_alignment` (the normalised one is used when
/// both are there: it spells out numbers and abbreviations as spoken).
/// Characters are grouped into words at whitespace; a word's interval runs
/// from its first character's start to its last one's end, and punctuation
/// at either end of a word is dropped.
pub fn read_character_timestamps(json: &str, file: &str) -> Result<Vec<TimedWord>, ReadError> {
    #[derive(serde::Deserialize)]
    struct Alignment {
        characters: Vec<String>,
        character_start_times_seconds: Vec<f64>,
        character_end_times_seconds: Vec<f64>,
    }
    #[derive(serde::Deserialize)]
    struct Response {
        alignment: Option<Alignment>,
        normalized_alignment: Option<Alignment>,
        characters: Option<Vec<String>>,
        character_start_times_seconds: Option<Vec<f64>>,
        character_end_times_seconds: Option<Vec<f64>>,
    }
    let r: Response = serde_json::from_str(json).map_err(|e| json_error(file, &e))?;
    let a = match (r.normalized_alignment, r.alignment, r.characters) {
        (Some(a), _, _) | (None, Some(a), _) => a,
        (None, None, Some(characters)) => Alignment {
            characters,
            character_start_times_seconds: r.character_start_times_seconds.unwrap_or_default(),
            character_end_times_seconds: r.character_end_times_seconds.unwrap_or_default(),
        },
        (None, None, None) => {
            return Err(ReadError::expected(
                file,
                1,
                1,
                "an object with `alignment`, `normalized_alignment` or `characters`",
                json.trim_start().chars().take(20).collect::<String>(),
            ));
        }
    };
    let n = a.characters.len();
    if a.character_start_times_seconds.len() != n || a.character_end_times_seconds.len() != n {
        return Err(ReadError::expected(
            file,
            1,
            1,
            format!("as many start and end times as characters ({n})"),
            format!(
                "{} starts and {} ends",
                a.character_start_times_seconds.len(),
                a.character_end_times_seconds.len()
            ),
        ));
    }
    let mut words = Vec::new();
    let mut current: Option<TimedWord> = None;
    let mut last_start = 0.0;
    for i in 0..n {
        let (c, s, e) = (
            &a.characters[i],
            a.character_start_times_seconds[i],
            a.character_end_times_seconds[i],
        );
        let ok = |v: f64| v.is_finite() && (0.0..=1e7).contains(&v);
        if !(ok(s) && ok(e) && e >= s && s >= last_start) {
            return Err(ReadError::expected(
                file,
                1,
                1,
                format!(
                    "character {} with 0 ≤ start ≤ end, not before the previous character",
                    i + 1
                ),
                format!("{c:?} at {s}-{e} s"),
            ));
        }
        last_start = s;
        if c.chars().all(char::is_whitespace) {
            words.extend(current.take());
            continue;
        }
        let w = current.get_or_insert_with(|| TimedWord {
            start_us: (s * 1e6).round() as i64,
            end_us: (e * 1e6).round() as i64,
            word: String::new(),
        });
        w.word.push_str(c);
        w.end_us = (e * 1e6).round() as i64;
    }
    words.extend(current);
    Ok(words
        .into_iter()
        .filter_map(|mut w| {
            let trimmed = trim_punctuation(&w.word).to_owned();
            (!trimmed.is_empty()).then(|| {
                w.word = trimmed;
                w
            })
        })
        .collect())
}

/// `word` without punctuation at either end (an apostrophe inside stays).
pub fn trim_punctuation(word: &str) -> &str {
    word.trim_matches(|c: char| !c.is_alphanumeric())
}

/// Phonemises each word with `phonemiser` and spreads its phonemes over the
/// word's interval ([`spread_word`]); the time between words is silence in
/// the track. Surrounding punctuation is dropped first; a word that is only
/// punctuation gives nothing. Each phoneme is located at its word's index
/// (line = word number, column 1), for the track's error messages.
pub fn phonemise_words(
    words: &[TimedWord],
    phonemiser: &mut dyn Phonemiser,
) -> Result<Vec<Located<TimedPhoneme>>, PhonemiserError> {
    let alphabet = phonemiser.alphabet();
    let mut out = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let word = trim_punctuation(&w.word);
        if word.is_empty() {
            continue;
        }
        let phonemes = phonemiser.phonemise(word)?;
        out.extend(
            spread_word(alphabet, w.start_us, w.end_us, &phonemes)
                .into_iter()
                .map(|p| Located {
                    value: p,
                    line: i + 1,
                    column: 1,
                }),
        );
    }
    Ok(out)
}
