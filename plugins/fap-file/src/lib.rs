//! The `fap-file` content-source plugin: plays MPEG-4 FAP text files
//! (`.fap`) and FBA bitstreams (`.fba`) through the plugin ABI.
//!
//! Configuration (JSON):
//! ```json
//! {"path": "anger.fap", "format": "auto"}
//! ```
//! - `path` (required): the file, absolute or relative to the host's working
//!   directory.
//! - `format`: `"auto"` (the default: an FBA stream if the file starts with
//!   the `fba_object_start_code` 00 00 01 BA, else a .fap text file),
//!   `"fap"` or `"fba"`.
//!
//! The plugin is a thin shell: the source itself is
//! [`fap_codec::source::FapFileSource`], which Rust code that plays files
//! in-process uses directly (no plugin, no dynamic loading). Malformed files
//! are reported with the `MALFORMED` status, so the host tells them apart
//! from a plugin that failed.
//!
//! The plugin library (`libfap_file.so`, [`FapFilePlugin`] behind the
//! plugin ABI) is built by the package `fap-file-plugin`; this crate has no
//! entry symbol, so programs and other plugins link it freely.
//!
//! ```no_run
//! use fap_file::FapFilePlugin;
//! use fap_plugin::{FapSource, Plugin, Pull};
//!
//! // What the loaded plugin does with its configuration:
//! let mut source = FapFilePlugin::new(r#"{"path": "anger.fap"}"#)?;
//! while let Pull::Frame(frame) = source.pull()? {
//!     println!("{} µs: open_jaw {:?}", frame.time_us, frame.get(3));
//! }
//! # Ok::<(), fap_plugin::SourceError>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::ffi::CStr;
use std::path::PathBuf;

use fap_codec::source::{FapFileSource, Format};
use fap_plugin::{Audio, FapSource, Plugin, Pull, SourceError, StreamInfo};

/// The `format` key of the configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConfigFormat {
    /// By the file's first bytes.
    #[default]
    Auto,
    /// MPEG-4 FAP text file.
    Fap,
    /// FBA bitstream.
    Fba,
}

impl From<ConfigFormat> for Format {
    fn from(f: ConfigFormat) -> Format {
        match f {
            ConfigFormat::Auto => Format::Auto,
            ConfigFormat::Fap => Format::Fap,
            ConfigFormat::Fba => Format::Fba,
        }
    }
}

/// The plugin's configuration.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The .fap or .fba file.
    pub path: PathBuf,
    /// How to read it.
    #[serde(default)]
    pub format: ConfigFormat,
}

/// The plugin: a [`FapFileSource`] opened from the configuration.
pub struct FapFilePlugin(pub FapFileSource);

impl Plugin for FapFilePlugin {
    const ID: &'static CStr = c"org.facekit.fap-file";
    const NAME: &'static CStr = c"MPEG-4 FAP file player";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> =
        Some(c"Plays MPEG-4 FAP text files (.fap) and FBA bitstreams (.fba).");
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","required":["path"],"additionalProperties":false,"properties":{"path":{"type":"string","description":"the .fap or .fba file"},"format":{"enum":["auto","fap","fba"],"default":"auto","description":"auto: by the file's first bytes"}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        FapFileSource::open(&config.path, config.format.into()).map(FapFilePlugin)
    }
}

impl FapSource for FapFilePlugin {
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
