//! The `fap-phonemes` content-source plugin: lip-sync from a file of timed
//! phonemes or visemes, through `fap-lipsync`'s tables and coarticulation.
//!
//! Configuration (JSON):
//! ```json
//! {"path": "speech.pho", "format": "auto", "fps": 25, "coarticulation": true}
//! ```
//! - `path` (required): the file, absolute or relative to the host's working
//!   directory; a regular file of at most [`MAX_INPUT_BYTES`] (never a device
//!   or a pipe, as for `fap-file`).
//! - `format`: `"auto"` (the default: by the file's content and name,
//!   [`Format::sniff`]), `"mbrola"`, `"xface"`, `"pocketsphinx"` (phone-level
//!   `-time` output), `"rhubarb-tsv"`, `"rhubarb-xml"`, `"rhubarb-json"`,
//!   `"espeak-events"` (names in IPA or espeak-ng's ASCII, told apart by the
//!   content) or `"azure"` (viseme events).
//! - `fps` (default 25): the frame rate of the frames sent.
//! - `coarticulation` (default true): Cohen-Massaro dominance blending;
//!   `false` blends keyframes linearly, to compare.
//! - `visemes` (default true): send FAP 1; `low_level` (default false): send
//!   the jaw and lip FAPs, for models with low-level FATs but no viseme
//!   tables.
//!
//! The source itself is [`PhonemeStreamSource`], which Rust code uses in
//! process. A malformed line, or a phoneme in no table, is reported with
//! the `MALFORMED` status and file:line:column.
//!
//! The plugin library (`libfap_phonemes.so`, [`PhonemesPlugin`] behind the
//! plugin ABI) is built by the package `fap-phonemes-plugin`; this crate has
//! no entry symbol, so programs and other plugins link it freely.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::ffi::CStr;
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};

use fap_lipsync::readers::{Format, PhonemeStreamSource, probe_duration_us};
use fap_lipsync::{Alphabet, LipSyncOptions};
use fap_plugin::{FapSource, Plugin, Pull, SourceError, StreamInfo};

/// The largest input read (JSON formats are parsed whole): hours of speech.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// How many bytes [`Format::sniff`] sees.
const HEAD_BYTES: u64 = 4096;

/// The `format` key of the configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConfigFormat {
    /// By the content and name.
    #[default]
    Auto,
    /// MBROLA `.pho`.
    Mbrola,
    /// Xface `.pho`.
    Xface,
    /// PocketSphinx `-time yes` output (phone level).
    Pocketsphinx,
    /// Rhubarb TSV.
    RhubarbTsv,
    /// Rhubarb XML.
    RhubarbXml,
    /// Rhubarb JSON.
    RhubarbJson,
    /// An espeak-ng event dump.
    EspeakEvents,
    /// Azure Speech viseme events.
    Azure,
}

fn default_fps() -> f64 {
    25.0
}

fn yes() -> bool {
    true
}

/// The plugin's configuration.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The input file.
    pub path: PathBuf,
    /// How to read it.
    #[serde(default)]
    pub format: ConfigFormat,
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
}

fn io_error(path: &Path, e: std::io::Error) -> SourceError {
    SourceError::Io(std::io::Error::new(
        e.kind(),
        format!("{}: {e}", path.display()),
    ))
}

/// Opens `path` as the configuration's rules say
/// ([`fap_plugin::open_config_file`]: a regular file of at most
/// [`MAX_INPUT_BYTES`], read no further even if it grows). Returns the
/// reader at the start and the file's first bytes.
fn open_bounded(path: &Path) -> Result<(impl Read + Seek + Send + 'static, String), SourceError> {
    let mut file = fap_plugin::open_config_file(path, MAX_INPUT_BYTES, "a phoneme file")
        .map_err(|e| io_error(path, e))?
        .into_inner();
    let mut head = Vec::new();
    (&mut file)
        .take(HEAD_BYTES)
        .read_to_end(&mut head)
        .map_err(|e| io_error(path, e))?;
    file.rewind().map_err(|e| io_error(path, e))?;
    // A head cut inside a UTF-8 sequence: sniff the valid part.
    let head = match String::from_utf8(head) {
        Ok(s) => s,
        Err(e) => {
            let valid = e.utf8_error().valid_up_to();
            String::from_utf8_lossy(&e.as_bytes()[..valid]).into_owned()
        }
    };
    Ok((Bounded(file.take(MAX_INPUT_BYTES)), head))
}

/// `Take<File>` that can also be rewound (only at the start, before reading).
struct Bounded(std::io::Take<File>);

impl Read for Bounded {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf)
    }
}

impl Seek for Bounded {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.get_mut().seek(pos)
    }
}

/// The plugin: a [`PhonemeStreamSource`] over the configured file.
pub struct PhonemesPlugin {
    source: PhonemeStreamSource,
    format: Format,
}

impl PhonemesPlugin {
    /// The format the file is read in (never "auto").
    pub fn format(&self) -> Format {
        self.format
    }
}

impl Plugin for PhonemesPlugin {
    const ID: &'static CStr = c"org.facekit.fap-phonemes";
    const NAME: &'static CStr = c"Lip-sync from timed phonemes";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> = Some(
        c"Coarticulated visemes (FAP 1) and jaw/lip FAPs from MBROLA or Xface .pho, PocketSphinx -time output, Rhubarb TSV/XML/JSON, espeak-ng event dumps or Azure viseme events.",
    );
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","required":["path"],"additionalProperties":false,"properties":{"path":{"type":"string","description":"the timed-phoneme file"},"format":{"enum":["auto","mbrola","xface","pocketsphinx","rhubarb-tsv","rhubarb-xml","rhubarb-json","espeak-events","azure"],"default":"auto"},"fps":{"type":"number","exclusiveMinimum":0,"maximum":1000,"default":25},"coarticulation":{"type":"boolean","default":true,"description":"Cohen-Massaro dominance; false: keyframe blending"},"visemes":{"type":"boolean","default":true,"description":"send FAP 1"},"low_level":{"type":"boolean","default":false,"description":"send jaw and lip FAPs"}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        let (file, head) = open_bounded(&config.path)?;
        let name = config.path.display().to_string();
        let sniff = || Format::sniff(&name, &head);
        let format = match config.format {
            ConfigFormat::Auto => sniff().ok_or_else(|| {
                SourceError::InvalidConfig(format!(
                    "{name}: the format is not recognised by its content; give \"format\""
                ))
            })?,
            ConfigFormat::Mbrola => Format::Mbrola,
            ConfigFormat::Xface => Format::Xface,
            ConfigFormat::Pocketsphinx => Format::PocketSphinx,
            ConfigFormat::RhubarbTsv => Format::RhubarbTsv,
            ConfigFormat::RhubarbXml => Format::RhubarbXml,
            ConfigFormat::RhubarbJson => Format::RhubarbJson,
            ConfigFormat::EspeakEvents => match sniff() {
                Some(f @ Format::EspeakEvents(_)) => f,
                _ => Format::EspeakEvents(Alphabet::EspeakAscii),
            },
            ConfigFormat::Azure => Format::Azure,
        };
        let mut options = LipSyncOptions {
            visemes: config.visemes,
            low_level: config.low_level,
            ..LipSyncOptions::at_fps(config.fps)
        };
        if !config.coarticulation {
            options = options.keyframe();
        }
        let mut source = PhonemeStreamSource::new(format, BufReader::new(file), &name, options)?;
        if format.streams() {
            // A first pass for the length (the host and the command want it
            // before playing); the phonemes are not kept.
            let (again, _) = open_bounded(&config.path)?;
            let d = probe_duration_us(format, BufReader::new(again), &name, options);
            source = source.with_duration_us(d);
        }
        Ok(PhonemesPlugin { source, format })
    }
}

impl FapSource for PhonemesPlugin {
    fn info(&self) -> StreamInfo {
        self.source.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.source.pull()
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.source.seek(time_us)
    }
}
