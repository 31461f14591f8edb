//! The `fap-speech-sync` content-source plugin: lips that follow a recorded
//! voice, with or without its transcript.
//!
//! A WAV recording (any rate, any channel count; read by `hound`, mixed to
//! mono and resampled to 16 kHz by `rubato`) becomes MPEG-4 FAP frames in
//! one of three modes:
//!
//! - [`Mode::Align`] (a transcript is needed): espeak-ng renders the
//!   transcript with exactly known phoneme timings; MFCCs of both signals
//!   (after trimming leading and trailing silence by energy) are aligned by
//!   dynamic time warping, and each synthetic phoneme's start is carried
//!   through the warping path onto the recording. The phonemes play through
//!   `fap-lipsync`'s coarticulation ([`PhonemeTrackSource`]).
//! - [`Mode::Energy`] (no text, real time): jaw opening from the energy
//!   envelope, a vowel class from the formants (LPC), lip closures at energy
//!   dips; PCM may be pushed block by block ([`EnergySource::push_pcm`]) and
//!   a frame is sent once the frame and the stated lookahead are covered.
//! - [`Mode::Recognise`]: PocketSphinx phone recognition or phone-level
//!   forced alignment (see `recognise.rs` when it is built in).
//!
//! Configuration (JSON):
//! ```json
//! {"wav": "speech.wav", "mode": "align", "transcript": "He was not an ill disposed young man.",
//!  "voice": "en-us", "fps": 25, "lookahead_ms": 20}
//! ```
//! - `wav` (required): the recording, a regular file of at most
//!   [`wav::MAX_WAV_BYTES`].
//! - `mode`: `"recognise"`, `"align"` or `"energy"`; default `align` when a
//!   transcript is given, else `energy`.
//! - `transcript` or `transcript_file` (at most one): what is said.
//! - `voice` (align): the espeak-ng voice of the transcript, default `en-us`.
//! - `hmm`, `dict`, `phone_lm` (recognise): PocketSphinx's acoustic model,
//!   pronunciation dictionary and phone language model; the defaults are
//!   those of Debian's `pocketsphinx-en-us` ([`DEFAULT_HMM`] ...).
//! - `lookahead_ms` (energy, default [`DEFAULT_LOOKAHEAD_MS`]): how much
//!   audio past a frame's time the energy mode waits for.
//! - `fps` (default 25), `coarticulation` (default true), `visemes`
//!   (default true), `low_level` (default false): as for `fap-phonemes`.
//!
//! **Licence:** GPL-3.0-or-later, because the align mode links `fap-espeak`
//! (libespeak-ng). facekit loads it at run time as `libfap_speech_sync.so`,
//! built by the package `fap-speech-sync-plugin` (`plugins/speech-sync/plugin`),
//! which exports [`SpeechSyncPlugin`]. The entry point is not exported from this
//! library itself: `fap-espeak`, which it links, exports the espeak-ng plugin's,
//! and a binary (a test, a benchmark) linking both would hold two.

#![warn(missing_docs)]

mod align;
pub mod cues;
mod dsp;
mod energy;
mod recognise;
pub mod wav;

use std::ffi::CStr;
use std::path::{Path, PathBuf};

use fap_lipsync::{Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme};
use fap_plugin::{Audio, FapSource, Plugin, Pull, SourceError, StreamInfo};

pub use align::{AlignOptions, align_transcript, synthesize_reference};
pub use energy::{EnergyOptions, EnergySource};
pub use wav::{SAMPLE_RATE, Speech, WavError};

/// Debian's `pocketsphinx-en-us` acoustic model.
pub const DEFAULT_HMM: &str = "/usr/share/pocketsphinx/model/en-us/en-us";
/// Debian's `pocketsphinx-en-us` pronunciation dictionary (CMUdict).
pub const DEFAULT_DICT: &str = "/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict";
/// Debian's `pocketsphinx-en-us` phone language model (for `-allphone`).
pub const DEFAULT_PHONE_LM: &str = "/usr/share/pocketsphinx/model/en-us/en-us-phone.lm.bin";
/// The energy mode's default lookahead: half a 25 fps frame.
pub const DEFAULT_LOOKAHEAD_MS: u32 = 20;
/// The longest transcript aligned at once.
pub const MAX_TRANSCRIPT_BYTES: usize = 64 << 10;

/// How the recording becomes phonemes or mouth shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// PocketSphinx: phone recognition, or forced alignment with a transcript.
    Recognise,
    /// espeak-ng + MFCC/DTW alignment of the transcript (no model).
    Align,
    /// Energy envelope and formants, no text, real time.
    Energy,
}

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 3] = [Mode::Recognise, Mode::Align, Mode::Energy];

    /// Its name in configurations and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Recognise => "recognise",
            Mode::Align => "align",
            Mode::Energy => "energy",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;

    fn from_str(s: &str) -> Result<Mode, String> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("mode {s:?}: one of recognise, align, energy was expected"))
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

fn default_fps() -> f64 {
    25.0
}
fn yes() -> bool {
    true
}
fn default_voice() -> String {
    "en-us".into()
}
fn default_hmm() -> PathBuf {
    DEFAULT_HMM.into()
}
fn default_dict() -> PathBuf {
    DEFAULT_DICT.into()
}
fn default_phone_lm() -> PathBuf {
    DEFAULT_PHONE_LM.into()
}
fn default_lookahead() -> u32 {
    DEFAULT_LOOKAHEAD_MS
}

/// The plugin's configuration.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The recording.
    pub wav: PathBuf,
    /// The mode (default: align with a transcript, else energy).
    #[serde(default)]
    pub mode: Option<Mode>,
    /// What is said.
    #[serde(default)]
    pub transcript: Option<String>,
    /// A file holding what is said (UTF-8 text).
    #[serde(default)]
    pub transcript_file: Option<PathBuf>,
    /// The espeak-ng voice of the align mode.
    #[serde(default = "default_voice")]
    pub voice: String,
    /// PocketSphinx's acoustic model folder.
    #[serde(default = "default_hmm")]
    pub hmm: PathBuf,
    /// PocketSphinx's pronunciation dictionary.
    #[serde(default = "default_dict")]
    pub dict: PathBuf,
    /// PocketSphinx's phone language model.
    #[serde(default = "default_phone_lm")]
    pub phone_lm: PathBuf,
    /// The energy mode's lookahead in milliseconds (0..=500).
    #[serde(default = "default_lookahead")]
    pub lookahead_ms: u32,
    /// Frames per second.
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Dominance coarticulation (else keyframe blending).
    #[serde(default = "yes")]
    pub coarticulation: bool,
    /// Send FAP 1.
    #[serde(default = "yes")]
    pub visemes: bool,
    /// Send jaw and lip FAPs.
    #[serde(default)]
    pub low_level: bool,
    /// Also write the cues found to this TSV file ([`cues`]), whole or
    /// not at all, when the source is made.
    #[serde(default)]
    pub cues_tsv: Option<PathBuf>,
}

impl Config {
    /// A configuration of `wav` with every default.
    pub fn new(wav: impl Into<PathBuf>) -> Config {
        Config {
            wav: wav.into(),
            mode: None,
            transcript: None,
            transcript_file: None,
            voice: default_voice(),
            hmm: default_hmm(),
            dict: default_dict(),
            phone_lm: default_phone_lm(),
            lookahead_ms: DEFAULT_LOOKAHEAD_MS,
            fps: default_fps(),
            coarticulation: true,
            visemes: true,
            low_level: false,
            cues_tsv: None,
        }
    }

    /// The mode used: the configured one, else align with a transcript and
    /// energy without.
    pub fn mode(&self) -> Mode {
        self.mode.unwrap_or(
            if self.transcript.is_some() || self.transcript_file.is_some() {
                Mode::Align
            } else {
                Mode::Energy
            },
        )
    }

    /// The lip-sync options of the phoneme modes.
    pub fn lipsync_options(&self) -> LipSyncOptions {
        let mut options = LipSyncOptions {
            visemes: self.visemes,
            low_level: self.low_level,
            on_unknown: fap_lipsync::OnUnknown::Collect,
            ..LipSyncOptions::at_fps(self.fps)
        };
        if !self.coarticulation {
            options = options.keyframe();
        }
        options
    }

    /// The transcript, read from `transcript_file` if that is given; `None`
    /// without one. Errors: both given, an unreadable or oversized file.
    pub fn transcript(&self) -> Result<Option<String>, SpeechSyncError> {
        let text = match (&self.transcript, &self.transcript_file) {
            (Some(_), Some(_)) => {
                return Err(SpeechSyncError::Config(
                    "transcript and transcript_file are both given: at most one was expected"
                        .into(),
                ));
            }
            (Some(t), None) => t.clone(),
            (None, Some(path)) => read_transcript(path)?,
            (None, None) => return Ok(None),
        };
        if text.len() > MAX_TRANSCRIPT_BYTES {
            return Err(SpeechSyncError::Config(format!(
                "the transcript has {} bytes; at most {MAX_TRANSCRIPT_BYTES} were expected",
                text.len()
            )));
        }
        if text.trim().is_empty() {
            return Err(SpeechSyncError::Config(
                "the transcript is empty: some words were expected".into(),
            ));
        }
        Ok(Some(text))
    }

    fn check(&self) -> Result<(), SpeechSyncError> {
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(SpeechSyncError::Config(format!(
                "fps is {}: a positive frame rate of at most 1000 was expected",
                self.fps
            )));
        }
        if self.lookahead_ms > 500 {
            return Err(SpeechSyncError::Config(format!(
                "lookahead_ms is {}: at most 500 was expected",
                self.lookahead_ms
            )));
        }
        Ok(())
    }
}

fn read_transcript(path: &Path) -> Result<String, SpeechSyncError> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut fap_plugin::open_config_file(path, MAX_TRANSCRIPT_BYTES as u64, "a transcript")
            .map_err(|e| SpeechSyncError::Io(path.into(), e))?,
        &mut bytes,
    )
    .map_err(|e| SpeechSyncError::Io(path.into(), e))?;
    String::from_utf8(bytes).map_err(|e| {
        SpeechSyncError::Config(format!(
            "{}: byte {}: UTF-8 text was expected",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Why speech synchronisation failed.
#[derive(Debug, thiserror::Error)]
pub enum SpeechSyncError {
    /// The configuration is wrong (the message names the key and what was
    /// expected).
    #[error("{0}")]
    Config(String),
    /// The recording is not a WAV file this crate reads.
    #[error(transparent)]
    Wav(#[from] WavError),
    /// A file could not be read.
    #[error("{0}: {1}")]
    Io(PathBuf, #[source] std::io::Error),
    /// espeak-ng failed (align mode).
    #[error("espeak-ng: {0}")]
    Espeak(#[from] fap_espeak::espeak::EspeakError),
    /// The lip-sync track refused its phonemes or options.
    #[error(transparent)]
    LipSync(#[from] fap_lipsync::LipSyncError),
    /// Playing a source failed.
    #[error("playing: {0}")]
    Play(String),
    /// The recogniser failed.
    #[error("recogniser: {0}")]
    Recogniser(String),
}

impl From<SpeechSyncError> for SourceError {
    fn from(e: SpeechSyncError) -> SourceError {
        match e {
            SpeechSyncError::Config(m) => SourceError::InvalidConfig(m),
            SpeechSyncError::Wav(e) => SourceError::malformed(e),
            SpeechSyncError::Io(path, e) => SourceError::Io(std::io::Error::new(
                e.kind(),
                format!("{}: {e}", path.display()),
            )),
            SpeechSyncError::LipSync(e) => e.into(),
            other => SourceError::failed(other),
        }
    }
}

/// Timed phonemes in one alphabet: what the phoneme modes find.
#[derive(Clone, Debug, PartialEq)]
pub struct Timing {
    /// The alphabet of the names (IPA for align, ARPAbet for recognise).
    pub alphabet: Alphabet,
    /// The phonemes in time order, times in microseconds of the recording.
    pub phonemes: Vec<TimedPhoneme>,
}

/// The phonemes of `speech` by a phoneme mode (`Align` or `Recognise`).
/// `Energy` has no phonemes: it is an error here (use [`EnergySource`]).
pub fn phonemes(config: &Config, speech: &Speech) -> Result<Timing, SpeechSyncError> {
    let transcript = config.transcript()?;
    match config.mode() {
        Mode::Align => {
            let Some(text) = transcript else {
                return Err(SpeechSyncError::Config(
                    "mode align needs the words said: transcript or transcript_file was expected"
                        .into(),
                ));
            };
            let options = AlignOptions {
                voice: config.voice.clone(),
                ..AlignOptions::default()
            };
            align_transcript(speech, &text, &options)
        }
        // The recogniser (PocketSphinx) plugs in here: `recognise.rs` gives
        // a `Timing` in ARPAbet for `speech` (16 kHz mono), with the
        // transcript (forced alignment) or without (phone recognition).
        Mode::Recognise => recognise::phonemes(config, speech, transcript.as_deref()),
        Mode::Energy => Err(SpeechSyncError::Config(
            "mode energy gives mouth shapes, not phonemes: align or recognise was expected".into(),
        )),
    }
}

/// The source of any mode over a recording already read.
pub enum SpeechSyncSource {
    /// A phoneme mode: the track of the phonemes found.
    Phonemes {
        /// The lip-sync track.
        track: Box<PhonemeTrackSource>,
        /// The phonemes it plays.
        timing: Timing,
    },
    /// The energy mode.
    Energy(Box<EnergySource>),
}

impl SpeechSyncSource {
    /// The source `config` asks for, over `speech`.
    pub fn new(config: &Config, speech: &Speech) -> Result<SpeechSyncSource, SpeechSyncError> {
        config.check()?;
        let audio = Some(speech.audio());
        match config.mode() {
            Mode::Energy => {
                let options = EnergyOptions {
                    fps: config.fps,
                    lookahead_ms: config.lookahead_ms,
                    visemes: config.visemes,
                    low_level: config.low_level,
                };
                let mut source = EnergySource::new(options)?;
                source.push_pcm(&speech.samples);
                source.finish();
                source.set_audio(audio);
                Ok(SpeechSyncSource::Energy(Box::new(source)))
            }
            Mode::Align | Mode::Recognise => {
                let timing = phonemes(config, speech)?;
                let mut track = PhonemeTrackSource::from_phonemes(
                    timing.alphabet,
                    config.lipsync_options(),
                    timing.phonemes.iter().cloned(),
                )?;
                track.set_audio(audio);
                Ok(SpeechSyncSource::Phonemes {
                    track: Box::new(track),
                    timing,
                })
            }
        }
    }

    /// The phonemes a phoneme mode found (`None` in energy mode).
    pub fn timing(&self) -> Option<&Timing> {
        match self {
            SpeechSyncSource::Phonemes { timing, .. } => Some(timing),
            SpeechSyncSource::Energy(_) => None,
        }
    }

    /// The cues this source shows: its phonemes in a phoneme mode; in
    /// energy mode, the runs of the viseme shown (from a second pass over
    /// `speech`, so this source's frames are left for the player).
    pub fn cues(
        &self,
        config: &Config,
        speech: &Speech,
    ) -> Result<Vec<cues::Cue>, SpeechSyncError> {
        match self {
            SpeechSyncSource::Phonemes { timing, .. } => Ok(cues::cues_of_timing(timing)),
            SpeechSyncSource::Energy(_) => {
                let mut again = SpeechSyncSource::new(config, speech)?;
                cues::cues_of_frames(&mut again)
            }
        }
    }

    fn inner(&mut self) -> &mut dyn FapSource {
        match self {
            SpeechSyncSource::Phonemes { track, .. } => track.as_mut(),
            SpeechSyncSource::Energy(e) => e.as_mut(),
        }
    }
}

impl FapSource for SpeechSyncSource {
    fn info(&self) -> StreamInfo {
        match self {
            SpeechSyncSource::Phonemes { track, .. } => track.info(),
            SpeechSyncSource::Energy(e) => e.info(),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.inner().pull()
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.inner().seek(time_us)
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        self.inner().audio()
    }
}

/// The exported plugin: a [`SpeechSyncSource`] over the configured WAV.
pub struct SpeechSyncPlugin(SpeechSyncSource);

impl Plugin for SpeechSyncPlugin {
    const ID: &'static CStr = c"org.facekit.fap-speech-sync";
    const NAME: &'static CStr = c"Speech synchronisation";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> = Some(
        c"Visemes that follow a recorded voice: espeak-ng + MFCC/DTW alignment of a transcript, a real-time energy/formant mode without text, or PocketSphinx.",
    );
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","required":["wav"],"additionalProperties":false,"properties":{"wav":{"type":"string","description":"the recording (WAV, any rate and channels)"},"mode":{"enum":["recognise","align","energy"],"description":"default: align with a transcript, else energy"},"transcript":{"type":"string"},"transcript_file":{"type":"string"},"voice":{"type":"string","default":"en-us"},"hmm":{"type":"string","default":"/usr/share/pocketsphinx/model/en-us/en-us"},"dict":{"type":"string","default":"/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict"},"phone_lm":{"type":"string","default":"/usr/share/pocketsphinx/model/en-us/en-us-phone.lm.bin"},"lookahead_ms":{"type":"integer","minimum":0,"maximum":500,"default":20},"fps":{"type":"number","exclusiveMinimum":0,"maximum":1000,"default":25},"coarticulation":{"type":"boolean","default":true},"visemes":{"type":"boolean","default":true},"low_level":{"type":"boolean","default":false},"cues_tsv":{"type":"string","description":"also write the cues found to this TSV file"}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        config.check()?;
        let speech = Speech::read(&config.wav).map_err(SpeechSyncError::from)?;
        let source = SpeechSyncSource::new(&config, &speech)?;
        if let Some(path) = &config.cues_tsv {
            let cues = source.cues(&config, &speech)?;
            cues::write_atomically(path, &cues::tsv(&cues))?;
        }
        Ok(SpeechSyncPlugin(source))
    }
}

impl FapSource for SpeechSyncPlugin {
    fn info(&self) -> StreamInfo {
        self.0.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.0.pull()
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.0.seek(time_us)
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        self.0.audio()
    }
}
