//! The pronouncing dictionary (CMUdict as PocketSphinx ships it), the
//! transcript's words looked up in it, and the phone grammar of forced
//! alignment.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::{ARPABET, RecogniserError};

/// CMUdict: lower-case words to their pronunciations (ARPAbet phones
/// without stress, as `cmudict-en-us.dict` writes them), the first one the
/// dictionary's `word`, then `word(2)`, `word(3)`...
pub struct Pronunciations {
    path: PathBuf,
    words: HashMap<String, Vec<Vec<&'static str>>>,
}

/// The phone of `ARPABET` spelt `name`, as a `'static` name.
fn phone(name: &str) -> Option<&'static str> {
    ARPABET.iter().copied().find(|p| *p == name)
}

impl Pronunciations {
    /// Reads the dictionary at `path` (`word PH PH ...` lines, alternatives
    /// `word(2) ...`). A phone outside the acoustic model's 39 is an error
    /// naming the line.
    pub fn read(path: &Path) -> Result<Pronunciations, RecogniserError> {
        let text = std::fs::read_to_string(path).map_err(|source| RecogniserError::Io {
            path: path.to_owned(),
            source,
        })?;
        Pronunciations::parse(&text, path)
    }

    /// Parses dictionary text, naming it `path` in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Pronunciations, RecogniserError> {
        let mut words: HashMap<String, Vec<Vec<&'static str>>> = HashMap::new();
        for (i, line) in text.lines().enumerate() {
            let mut fields = line.split_whitespace();
            let Some(word) = fields.next() else { continue };
            let bad = |column: usize, message: String| RecogniserError::Dictionary {
                path: path.to_owned(),
                line: i + 1,
                column,
                message,
            };
            let mut phones = Vec::new();
            for f in fields {
                // Past the word, a `#` starts a comment (CMUdict 0.7b).
                if f.starts_with('#') {
                    break;
                }
                let column = f.as_ptr() as usize - line.as_ptr() as usize + 1;
                let stressless = f.trim_end_matches(['0', '1', '2']);
                phones.push(phone(stressless).ok_or_else(|| {
                    bad(
                        column,
                        format!("an ARPAbet phone of the acoustic model was expected, found {f:?}"),
                    )
                })?);
            }
            if phones.is_empty() {
                return Err(bad(
                    line.len() + 1,
                    format!("the word {word:?} has no phones"),
                ));
            }
            let base = match word.find('(') {
                Some(p) if word.ends_with(')') && p > 0 => &word[..p],
                _ => word,
            };
            let prons = words.entry(base.to_lowercase()).or_default();
            if !prons.contains(&phones) {
                prons.push(phones);
            }
        }
        Ok(Pronunciations {
            path: path.to_owned(),
            words,
        })
    }

    /// The pronunciations of `word` (any case), none if it is not in the
    /// dictionary.
    pub fn get(&self, word: &str) -> Option<&[Vec<&'static str>]> {
        self.words.get(&word.to_lowercase()).map(Vec::as_slice)
    }

    /// How many words the dictionary holds.
    pub fn len(&self) -> usize {
        self.words.len()
    }

    /// Whether the dictionary holds no word.
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// The words of `transcript` with their pronunciations. Words are split
    /// at white space; punctuation around a word is dropped (an apostrophe
    /// inside stays: "don't"); a hyphenated word not in the dictionary is
    /// looked up part by part. A word still missing is an error naming it,
    /// its line and column.
    pub fn transcribe<'a>(&'a self, transcript: &str) -> Result<Vec<Word<'a>>, RecogniserError> {
        let mut out = Vec::new();
        for (line_no, line) in transcript.lines().enumerate() {
            for token in line.split_whitespace() {
                let trimmed = token.trim_matches(|c: char| !(c.is_alphanumeric() || c == '\''));
                let trimmed = trimmed.trim_matches('\'');
                if trimmed.is_empty() {
                    continue;
                }
                let offset = trimmed.as_ptr() as usize - line.as_ptr() as usize;
                let column = line[..offset].chars().count() + 1;
                if let Some(p) = self.get(trimmed) {
                    out.push(Word {
                        text: trimmed.to_lowercase(),
                        pronunciations: p,
                    });
                    continue;
                }
                let parts: Vec<&str> = trimmed.split('-').filter(|s| !s.is_empty()).collect();
                let found: Option<Vec<_>> = (parts.len() > 1)
                    .then(|| {
                        parts
                            .iter()
                            .map(|p| self.get(p).map(|pr| (*p, pr)))
                            .collect()
                    })
                    .flatten();
                match found {
                    Some(found) => out.extend(found.into_iter().map(|(t, p)| Word {
                        text: t.to_lowercase(),
                        pronunciations: p,
                    })),
                    None => {
                        return Err(RecogniserError::UnknownWord {
                            word: trimmed.to_owned(),
                            line: line_no + 1,
                            column,
                            dictionary: self.path.clone(),
                        });
                    }
                }
            }
        }
        if out.is_empty() {
            return Err(RecogniserError::EmptyTranscript);
        }
        Ok(out)
    }
}

/// A word of the transcript and its pronunciations.
#[derive(Clone, Debug, PartialEq)]
pub struct Word<'a> {
    /// The word, lower case, punctuation dropped.
    pub text: String,
    /// Its pronunciations in the dictionary (at least one).
    pub pronunciations: &'a [Vec<&'static str>],
}

/// The dictionary word standing for the ARPAbet phone `phone` in phone
/// forced alignment (`HH` -> `hh_`, as `corpus/speech/pocketsphinx`'s
/// `phones_as_words.dict` spells it).
pub fn phone_word(phone: &str) -> String {
    format!("{}_", phone.to_lowercase())
}

/// The JSGF grammar of phone forced alignment: the words in order, each the
/// alternatives of its pronunciations as phone words. Silence between words
/// needs no rule: PocketSphinx's grammar search lets silence and fillers in
/// at every state (`-silprob`, `-fillprob`).
pub fn phone_grammar(words: &[Word<'_>]) -> String {
    let mut g = String::from("#JSGF V1.0;\ngrammar align;\npublic <s> =");
    for w in words {
        let alternatives: Vec<String> = w
            .pronunciations
            .iter()
            .map(|p| {
                p.iter()
                    .map(|ph| phone_word(ph))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        if alternatives.len() == 1 {
            g.push(' ');
            g.push_str(&alternatives[0]);
        } else {
            g.push_str(" ( ");
            g.push_str(&alternatives.join(" | "));
            g.push_str(" )");
        }
    }
    g.push_str(" ;\n");
    g
}
