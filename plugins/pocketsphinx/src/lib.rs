//! Timed ARPAbet phones from recorded speech, with Debian's PocketSphinx
//! (`pocketsphinx` 0.8+5prealpha) through a small hand-written FFI.
//!
//! - [`Recogniser::recognise`]: phone recognition without text
//!   (PocketSphinx's allphone search over `en-us-phone.lm.bin`).
//! - [`Recogniser::align`]: phone-level forced alignment to a transcript
//!   with the public API only: the transcript's words become ARPAbet
//!   through the pronouncing dictionary ([`Pronunciations`],
//!   `cmudict-en-us.dict`), every phone is a dictionary word (`hh_` = `HH`),
//!   and the phone string (each word the alternatives of its
//!   pronunciations) is the JSGF grammar. Silence between words is
//!   optional: the grammar search inserts it where the audio has it.
//!
//! Both take 16 kHz mono 16-bit PCM and return [`TimedPhone`]s (start and
//! end in ms, at PocketSphinx's 10 ms frames). The models come from
//! Debian's `pocketsphinx-en-us` ([`Models::debian`]); a missing one is a
//! [`RecogniserError::MissingModel`] naming the package. Every call into
//! the library holds one process-wide lock (SphinxBase has global state),
//! so recognisers on several threads are safe, one at a time inside the
//! library; SphinxBase's log is silenced.
//!
//! ```no_run
//! use fap_pocketsphinx::{Models, Recogniser};
//!
//! // 1 s of 16 kHz silence stands in for a recording.
//! let pcm = vec![0i16; 16_000];
//! let mut recogniser = Recogniser::new(Models::debian())?;
//! for phone in recogniser.recognise(&pcm)? {
//!     println!("{} {} {}", phone.start_ms, phone.end_ms, phone.name);
//! }
//! # Ok::<(), fap_pocketsphinx::RecogniserError>(())
//! ```

#![warn(missing_docs)]

mod decoder;
mod dict;
mod ffi;

use std::path::{Path, PathBuf};

pub use dict::{Pronunciations, Word, phone_grammar, phone_word};

use decoder::{Decoder, Segment};

/// The 39 phones of the en-us acoustic model (CMUdict's ARPAbet without
/// stress), silence apart.
pub const ARPABET: [&str; 39] = [
    "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER", "EY", "F", "G", "HH",
    "IH", "IY", "JH", "K", "L", "M", "N", "NG", "OW", "OY", "P", "R", "S", "SH", "T", "TH", "UH",
    "UW", "V", "W", "Y", "Z", "ZH",
];

/// The sample rate the acoustic model was trained on and the input must
/// have.
pub const SAMPLE_RATE: u32 = 16_000;

/// PocketSphinx's frame: 100 frames a second.
pub const FRAME_MS: u32 = 10;

/// The shortest input decoded: five frames (50 ms).
pub const MIN_SAMPLES: usize = 800;

/// Where Debian's `pocketsphinx-en-us` puts the US English models.
pub const DEBIAN_MODEL_DIR: &str = "/usr/share/pocketsphinx/model/en-us";

/// The model files a [`Recogniser`] reads.
#[derive(Clone, Debug, PartialEq)]
pub struct Models {
    /// The acoustic model folder (`mdef`, `means`, `feat.params`, ...).
    pub acoustic_model: PathBuf,
    /// The phonetic language model of phone recognition.
    pub phone_lm: PathBuf,
    /// The pronouncing dictionary that turns a transcript into phones.
    pub dictionary: PathBuf,
}

impl Models {
    /// Debian's `pocketsphinx-en-us` files under [`DEBIAN_MODEL_DIR`].
    pub fn debian() -> Models {
        Models::in_dir(Path::new(DEBIAN_MODEL_DIR))
    }

    /// The files of a folder laid out as Debian's: `en-us/`,
    /// `en-us-phone.lm.bin`, `cmudict-en-us.dict`.
    pub fn in_dir(dir: &Path) -> Models {
        Models {
            acoustic_model: dir.join("en-us"),
            phone_lm: dir.join("en-us-phone.lm.bin"),
            dictionary: dir.join("cmudict-en-us.dict"),
        }
    }

    fn check(what: &'static str, path: &Path, is_dir: bool) -> Result<(), RecogniserError> {
        let ok = if is_dir {
            path.join("mdef").is_file()
        } else {
            path.is_file()
        };
        if ok {
            Ok(())
        } else {
            Err(RecogniserError::MissingModel {
                what,
                path: path.to_owned(),
                package: "pocketsphinx-en-us",
            })
        }
    }
}

impl Default for Models {
    fn default() -> Models {
        Models::debian()
    }
}

/// The search settings of phone recognition (`pocketsphinx_continuous`'s
/// flags of the same names). The defaults are those that made
/// `corpus/speech/pocketsphinx/librivox_0880.allphone.txt`.
#[derive(Clone, Debug, PartialEq)]
pub struct AllphoneOptions {
    /// `-beam`: the HMM pruning beam (smaller is wider and slower).
    pub beam: f64,
    /// `-pbeam`: the phone-exit pruning beam.
    pub phone_beam: f64,
    /// `-lw`: the weight of the phonetic language model.
    pub language_weight: f32,
    /// `-allphone_ci`: context-independent phone models only (one model a
    /// phone instead of every triphone): many times faster, less accurate.
    pub context_independent: bool,
}

impl Default for AllphoneOptions {
    fn default() -> AllphoneOptions {
        AllphoneOptions {
            beam: 1e-20,
            phone_beam: 1e-20,
            language_weight: 2.0,
            context_independent: false,
        }
    }
}

impl AllphoneOptions {
    /// The default settings with context-independent phone models: on one
    /// core of the machine it was measured on, over ten times faster than
    /// real time, where the triphone search of the defaults is slower than
    /// real time (`bench/src/bin/recogniser.rs` gives both).
    pub fn fast() -> AllphoneOptions {
        AllphoneOptions {
            context_independent: true,
            ..AllphoneOptions::default()
        }
    }
}

/// A phone with its time: ARPAbet (one of [`ARPABET`]), `SIL` for silence
/// and non-speech fillers, or `+SPN+` for speech the recogniser could not
/// label.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TimedPhone {
    /// The start of its first frame, ms from the start of the audio.
    pub start_ms: u32,
    /// The end of its last frame, ms.
    pub end_ms: u32,
    /// The phone's name.
    pub name: String,
}

impl TimedPhone {
    /// Whether this is silence (`SIL`).
    pub fn is_silence(&self) -> bool {
        self.name == "SIL"
    }
}

/// Why recognition or alignment failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecogniserError {
    /// A model file or folder is not there.
    #[error("the {what} {path} is missing: install Debian's {package} (apt-get install {package})")]
    MissingModel {
        /// Which model ("acoustic model", "phonetic language model", "pronouncing dictionary").
        what: &'static str,
        /// Where it was looked for.
        path: PathBuf,
        /// The Debian package that provides it.
        package: &'static str,
    },
    /// The audio is too short to decode.
    #[error(
        "the audio has {samples} samples: at least {MIN_SAMPLES} (50 ms at 16 kHz mono) were expected"
    )]
    TooLittleAudio {
        /// How many samples it has.
        samples: usize,
    },
    /// The transcript has no word.
    #[error("the transcript has no words: forced alignment needs the text that was spoken")]
    EmptyTranscript,
    /// A word of the transcript is not in the pronouncing dictionary.
    #[error(
        "transcript, line {line}, column {column}: the word {word:?} is not in the pronouncing dictionary {}; a word it holds was expected (spell numbers out)",
        dictionary.display()
    )]
    UnknownWord {
        /// The word, as it stands in the transcript without punctuation.
        word: String,
        /// Its line in the transcript, from 1.
        line: usize,
        /// Its column (characters from 1).
        column: usize,
        /// The dictionary it was looked up in.
        dictionary: PathBuf,
    },
    /// A line of the pronouncing dictionary is not `word PHONE...`.
    #[error("{}, line {line}, column {column}: {message}", path.display())]
    Dictionary {
        /// The dictionary file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// The column, from 1.
        column: usize,
        /// What was expected and found.
        message: String,
    },
    /// A model file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// No path through the transcript's phone grammar fits the audio.
    #[error(
        "the audio does not fit the transcript: PocketSphinx found no alignment of its {phones} phones (is it the text that was spoken, and is the audio 16 kHz speech?)"
    )]
    NoAlignment {
        /// The phones of the transcript's first pronunciations.
        phones: usize,
    },
    /// A call into PocketSphinx failed.
    #[error("PocketSphinx's {call} failed{}{detail}", if detail.is_empty() { "" } else { ": " })]
    Engine {
        /// The C function.
        call: &'static str,
        /// What was asked of it.
        detail: String,
    },
}

/// Phone recognition and phone forced alignment over one set of models.
///
/// The decoders load on first use (the acoustic model takes a fraction of
/// a second; the pronouncing dictionary, read for [`Recogniser::align`],
/// too) and are reused for every later utterance.
pub struct Recogniser {
    models: Models,
    allphone_options: AllphoneOptions,
    allphone: Option<Decoder>,
    aligner: Option<Decoder>,
    /// The aligner with far wider beams, tried when the first finds no path
    /// (espeak-ng's synthetic voice, for one, falls out of the default
    /// beams before the grammar's end).
    wide_aligner: Option<Decoder>,
    dictionary: Option<Pronunciations>,
}

impl Recogniser {
    /// A recogniser over `models`, with the default [`AllphoneOptions`]. The
    /// acoustic model must be there (checked now); the others are checked
    /// when first needed.
    pub fn new(models: Models) -> Result<Recogniser, RecogniserError> {
        Recogniser::with_options(models, AllphoneOptions::default())
    }

    /// A recogniser whose phone recognition searches with `allphone`.
    pub fn with_options(
        models: Models,
        allphone: AllphoneOptions,
    ) -> Result<Recogniser, RecogniserError> {
        Models::check("acoustic model", &models.acoustic_model, true)?;
        Ok(Recogniser {
            models,
            allphone_options: allphone,
            allphone: None,
            aligner: None,
            wide_aligner: None,
            dictionary: None,
        })
    }

    /// The models it reads.
    pub fn models(&self) -> &Models {
        &self.models
    }

    fn base_args(&self) -> Vec<(&'static str, String)> {
        // `-dict` is required; the phone words are added one by one, so an
        // empty dictionary spares loading CMUdict into the decoder.
        vec![
            ("-hmm", self.models.acoustic_model.display().to_string()),
            ("-dict", "/dev/null".to_owned()),
        ]
    }

    /// Phone recognition without text: the most likely phone sequence of
    /// `pcm` (16 kHz mono) under the phonetic language model.
    pub fn recognise(&mut self, pcm: &[i16]) -> Result<Vec<TimedPhone>, RecogniserError> {
        check_audio(pcm)?;
        if self.allphone.is_none() {
            Models::check("phonetic language model", &self.models.phone_lm, false)?;
            let o = &self.allphone_options;
            let mut args = self.base_args();
            args.push(("-beam", format!("{:e}", o.beam)));
            args.push(("-pbeam", format!("{:e}", o.phone_beam)));
            args.push(("-lw", format!("{}", o.language_weight)));
            let ci = if o.context_independent { "yes" } else { "no" };
            args.push(("-allphone_ci", ci.to_owned()));
            let mut d = Decoder::new(&args)?;
            d.set_allphone("allphone", &self.models.phone_lm.display().to_string())?;
            self.allphone = Some(d);
        }
        let d = self.allphone.as_mut().expect("made above");
        Ok(to_phones(d.decode(pcm)?))
    }

    /// The pronouncing dictionary, read on first use.
    pub fn dictionary(&mut self) -> Result<&Pronunciations, RecogniserError> {
        if self.dictionary.is_none() {
            Models::check("pronouncing dictionary", &self.models.dictionary, false)?;
            self.dictionary = Some(Pronunciations::read(&self.models.dictionary)?);
        }
        Ok(self.dictionary.as_ref().expect("read above"))
    }

    /// Phone forced alignment: the phones of `transcript` (through the
    /// pronouncing dictionary, each word in whichever of its pronunciations
    /// fits best) placed on `pcm` (16 kHz mono), with `SIL` where the
    /// speaker paused.
    pub fn align(
        &mut self,
        pcm: &[i16],
        transcript: &str,
    ) -> Result<Vec<TimedPhone>, RecogniserError> {
        let grammar;
        let phones;
        {
            let words = self.dictionary()?.transcribe(transcript)?;
            grammar = phone_grammar(&words);
            phones = words.iter().map(|w| w.pronunciations[0].len()).sum();
        }
        check_audio(pcm)?;
        // PocketSphinx's default beams first: with them the alignment is
        // `pocketsphinx_continuous`'s (the corpus reference); wide beams
        // only when those lose every path to the grammar's end.
        let base = self.base_args();
        for wide in [false, true] {
            let slot = if wide {
                &mut self.wide_aligner
            } else {
                &mut self.aligner
            };
            if slot.is_none() {
                let mut args = base.clone();
                if wide {
                    args.push(("-beam", "1e-80".to_owned()));
                    args.push(("-pbeam", "1e-80".to_owned()));
                    args.push(("-wbeam", "1e-60".to_owned()));
                }
                let mut d = Decoder::new(&args)?;
                for (i, p) in ARPABET.iter().enumerate() {
                    d.add_word(&phone_word(p), p, i + 1 == ARPABET.len())?;
                }
                *slot = Some(d);
            }
            let d = slot.as_mut().expect("made above");
            d.set_jsgf("align", &grammar)?;
            let segments = d.decode(pcm)?;
            if segments.iter().any(|s| s.word.ends_with('_')) {
                return Ok(to_phones(segments));
            }
        }
        Err(RecogniserError::NoAlignment { phones })
    }
}

fn check_audio(pcm: &[i16]) -> Result<(), RecogniserError> {
    if pcm.len() < MIN_SAMPLES {
        return Err(RecogniserError::TooLittleAudio { samples: pcm.len() });
    }
    Ok(())
}

/// The segments as phones: phone words lose their `_`, fillers other than
/// spoken noise become `SIL`, and neighbouring silences merge.
fn to_phones(segments: Vec<Segment>) -> Vec<TimedPhone> {
    let mut out: Vec<TimedPhone> = Vec::with_capacity(segments.len());
    for s in segments {
        let base = s.word.split('(').next().unwrap_or_default();
        let name = if let Some(p) = base.strip_suffix('_').filter(|p| !p.is_empty()) {
            p.to_uppercase()
        } else if base == "+SPN+" || base == "[SPEECH]" {
            "+SPN+".to_owned()
        } else if ARPABET.contains(&base) {
            base.to_owned()
        } else {
            "SIL".to_owned()
        };
        let start_ms = s.first_frame.max(0) as u32 * FRAME_MS;
        let end_ms = (s.last_frame.max(s.first_frame).max(0) as u32 + 1) * FRAME_MS;
        match out.last_mut() {
            Some(last) if name == "SIL" && last.name == "SIL" => last.end_ms = end_ms,
            _ => out.push(TimedPhone {
                start_ms,
                end_ms,
                name,
            }),
        }
    }
    out
}
