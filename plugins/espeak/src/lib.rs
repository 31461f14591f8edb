//! The `fap-espeak` content-source plugin: visual text-to-speech over
//! espeak-ng. A text (or SSML) becomes speech and, in sync with it, MPEG-4
//! FAP frames: visemes (FAP 1) from espeak-ng's phoneme events through the
//! lip-sync core `fap-lipsync`, expressions (FAP 2) at SSML marks named
//! after them, blinks and small head motion from a seed.
//!
//! **Licence:** this crate links Debian's libespeak-ng (GPL-3.0-or-later)
//! and is itself GPL-3.0-or-later. The rest of facekit (MIT OR Apache-2.0)
//! never links it: the `facekit` command loads it at run time as a plugin
//! (`libfap_espeak.so`) through `fap-plugin-host`.
//!
//! Configuration (JSON):
//! ```json
//! {"text": "Hello there.", "voice": "en-us", "rate": 175, "pitch": 50,
//!  "seed": 0, "coarticulation": true, "blinks": true, "head_motion": true, "fps": 25}
//! ```
//! - `text` or `ssml` (exactly one): what to say. SSML is espeak-ng's:
//!   `<speak>`, `<prosody rate=".." pitch="..">`, `<break>`, and
//!   `<mark name="joy"/>`, where a mark named after an MPEG-4 expression
//!   (`joy`, `sadness`, `anger`, `fear`, `disgust`, `surprise`, or
//!   `neutral`) starts that expression (other marks are ignored).
//! - `voice`: any installed espeak-ng voice by language (`en-us`, `it`), file
//!   (`gmw/en-US`) or name; an unknown one is an invalid configuration that
//!   lists the installed ones. Default `en-us`.
//! - `rate` (words a minute, 80..=450, default 175), `pitch` (0..=100,
//!   default 50).
//! - `seed` (default 0): blinks and head motion are a pure function of it.
//! - `coarticulation` (default true): Cohen-Massaro dominance blending;
//!   false gives plain keyframe blending.
//! - `blinks`, `head_motion` (default true).
//! - `fps` (default 25).
//!
//! espeak-ng is one global, non-thread-safe state per process: every call
//! into it here holds one process-wide lock ([`espeak`]), so sources in
//! several threads take turns synthesising. The lock is this crate's: a
//! process must speak through one copy of it, either linked in process or
//! loaded as the plugin, never both (the two would share libespeak-ng but
//! not the lock).
//!
//! In process, Rust code uses [`EspeakSource`] directly; [`EspeakPhonemiser`]
//! is the [`Phonemiser`] that turns words into phonemes for word-timing
//! inputs (`fap_lipsync::readers`).
//!
//! ```no_run
//! use fap_espeak::{EspeakSource, Utterance};
//! use fap_plugin::{Audio, FapSource, Pull};
//!
//! let mut source = EspeakSource::new(&Utterance {
//!     text: "He was not an ill disposed young man.".into(),
//!     ..Utterance::default()
//! })?;
//! let mut frames = 0;
//! loop {
//!     match source.pull()? {
//!         Pull::Frame(_) => frames += 1,
//!         Pull::Pending => std::thread::sleep(std::time::Duration::from_millis(1)),
//!         Pull::End => break,
//!     }
//! }
//! if let Some(Audio::Pcm { samples, .. }) = source.audio()? {
//!     println!("{frames} frames, {} samples", samples.len());
//! }
//! # Ok::<(), fap_plugin::SourceError>(())
//! ```

#![warn(missing_docs)]

pub mod espeak;
mod ffi;
mod source;

use std::ffi::CStr;

use fap_lipsync::Alphabet;
use fap_lipsync::readers::{Phonemiser, PhonemiserError};
use fap_plugin::{Audio, FapSource, Plugin, Pull, SourceError, StreamInfo};

pub use source::{EspeakSource, MAX_TEXT_BYTES, Utterance};

/// The plugin's configuration.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Plain text to say.
    #[serde(default)]
    pub text: Option<String>,
    /// SSML to say (instead of `text`).
    #[serde(default)]
    pub ssml: Option<String>,
    /// An installed espeak-ng voice.
    #[serde(default = "default_voice")]
    pub voice: String,
    /// Words a minute.
    #[serde(default = "default_rate")]
    pub rate: u32,
    /// Base pitch.
    #[serde(default = "default_pitch")]
    pub pitch: u32,
    /// The seed of blinks and head motion.
    #[serde(default)]
    pub seed: u64,
    /// Dominance coarticulation (true) or keyframe blending.
    #[serde(default = "yes")]
    pub coarticulation: bool,
    /// Blinks.
    #[serde(default = "yes")]
    pub blinks: bool,
    /// Small head motion.
    #[serde(default = "yes")]
    pub head_motion: bool,
    /// Frames a second.
    #[serde(default = "default_fps")]
    pub fps: f64,
}

fn default_voice() -> String {
    "en-us".into()
}
fn default_rate() -> u32 {
    espeak::DEFAULT_RATE
}
fn default_pitch() -> u32 {
    espeak::DEFAULT_PITCH
}
fn default_fps() -> f64 {
    25.0
}
fn yes() -> bool {
    true
}

impl Config {
    /// The utterance the configuration asks for.
    pub fn utterance(&self) -> Result<Utterance, SourceError> {
        let (text, ssml) = match (&self.text, &self.ssml) {
            (Some(t), None) => (t.clone(), false),
            (None, Some(s)) => (s.clone(), true),
            (Some(_), Some(_)) => {
                return Err(SourceError::InvalidConfig(
                    "give `text` or `ssml`, not both".into(),
                ));
            }
            (None, None) => {
                return Err(SourceError::InvalidConfig(
                    "missing field `text` (or `ssml`): what to say".into(),
                ));
            }
        };
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(SourceError::InvalidConfig(format!(
                "`fps` {}: give a rate in (0, 1000]",
                self.fps
            )));
        }
        Ok(Utterance {
            text,
            ssml,
            voice: self.voice.clone(),
            rate: self.rate,
            pitch: self.pitch,
            fps: self.fps,
            coarticulation: self.coarticulation,
            blinks: self.blinks,
            head_motion: self.head_motion,
            seed: self.seed,
        })
    }
}

/// The exported plugin: an [`EspeakSource`] from the configuration.
pub struct EspeakPlugin(pub EspeakSource);

impl Plugin for EspeakPlugin {
    const ID: &'static CStr = c"org.facekit.espeak";
    const NAME: &'static CStr = c"espeak-ng visual text-to-speech";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> = Some(
        c"Speaks a text or SSML with espeak-ng: audio, visemes from its phoneme events, expressions at SSML marks, blinks and head motion. GPL-3.0-or-later.",
    );
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","additionalProperties":false,"oneOf":[{"required":["text"]},{"required":["ssml"]}],"properties":{"text":{"type":"string","description":"plain text to say"},"ssml":{"type":"string","description":"SSML to say; <mark name=\"joy\"/> etc. start MPEG-4 expressions"},"voice":{"type":"string","default":"en-us","description":"an installed espeak-ng voice"},"rate":{"type":"integer","minimum":80,"maximum":450,"default":175,"description":"words a minute"},"pitch":{"type":"integer","minimum":0,"maximum":100,"default":50},"seed":{"type":"integer","minimum":0,"default":0,"description":"blinks and head motion"},"coarticulation":{"type":"boolean","default":true,"description":"Cohen-Massaro dominance (true) or keyframe blending"},"blinks":{"type":"boolean","default":true},"head_motion":{"type":"boolean","default":true},"fps":{"type":"number","exclusiveMinimum":0,"maximum":1000,"default":25}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        EspeakSource::new(&config.utterance()?).map(EspeakPlugin)
    }
}

impl FapSource for EspeakPlugin {
    fn info(&self) -> StreamInfo {
        self.0.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        let pull = self.0.pull()?;
        if pull == Pull::End {
            for u in self.0.unknown_phonemes() {
                fap_plugin::log::log(
                    fap_plugin::log::Level::Warn,
                    &format!("{u}: shown as its neighbours"),
                );
            }
        }
        Ok(pull)
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        self.0.audio()
    }
}

/// A [`Phonemiser`] over espeak-ng (`espeak_TextToPhonemes`): each word
/// becomes the IPA phonemes the voice would say, stress marks left out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EspeakPhonemiser {
    voice: String,
}

impl EspeakPhonemiser {
    /// A phonemiser speaking `voice` (checked to be installed).
    pub fn new(voice: &str) -> Result<EspeakPhonemiser, espeak::EspeakError> {
        let voices = espeak::voices()?;
        if !voices.iter().any(|v| v.answers_to(voice)) {
            return Err(espeak::EspeakError::UnknownVoice {
                voice: voice.to_owned(),
                installed: espeak::installed_names(&voices),
            });
        }
        Ok(EspeakPhonemiser {
            voice: voice.to_owned(),
        })
    }
}

impl Phonemiser for EspeakPhonemiser {
    fn alphabet(&self) -> Alphabet {
        Alphabet::Ipa
    }

    fn phonemise(&mut self, word: &str) -> Result<Vec<String>, PhonemiserError> {
        espeak::text_to_phonemes(word, &self.voice)
            .map(|words| words.into_iter().flatten().collect())
            .map_err(|e| PhonemiserError {
                word: word.to_owned(),
                reason: e.to_string(),
            })
    }
}
