//! The `fap-tracking` content-source plugin: MPEG-4 FAPs from what face
//! trackers write, through mapping files a user can read and edit.
//!
//! - [`arkit`]: ARKit's 52 blendshapes to FAPs and back
//!   ([`arkit::ArkitMapping`], the shipped `mappings/arkit.toml`), used by
//!   the Live Link Face, ARKit and MediaPipe readers here and by the Live
//!   Link Face network receiver and the ARKit exporter elsewhere.
//! - [`openface`]: OpenFace 2.x CSV and its AU -> FAP mapping
//!   ([`openface::AuMapping`], `mappings/openface-au.toml` from Greta's
//!   `aulibrary.xml`, or that XML itself).
//! - [`blendshapes`]: Live Link Face CSV takes, ARKit and MediaPipe
//!   blendshape CSV and JSON.
//! - [`cleanup`]: the One-Euro filter, neutral calibration and the summary
//!   of channels a tracker never moves.
//! - [`source`]: [`source::TrackingSource`], any reader as a `FapSource`.
//!
//! Configuration of the plugin (JSON):
//! ```json
//! {"format": "livelinkface", "path": "take.csv",
//!  "mapping": "my-arkit.toml",
//!  "filter": {"enabled": true, "min_cutoff": 1.5, "beta": 0.5, "d_cutoff": 1.0},
//!  "calibration": {"neutral_frames": 10},
//!  "min_confidence": 0.75, "fps": 30}
//! ```
//! - `format` (required): `"openface"`, `"livelinkface"`, `"arkit-csv"`,
//!   `"arkit-json"`, `"mediapipe-csv"` or `"mediapipe-json"`.
//! - `path` (required): the file, absolute or relative to the host's
//!   working directory; a regular file (never a device or a pipe, as for
//!   `fap-file`) of at most [`MAX_INPUT_BYTES`].
//! - `mapping`: a mapping file in place of the shipped one: an ARKit TOML
//!   for the blendshape formats, an OpenFace TOML or Greta's
//!   `aulibrary.xml` for `openface`. Same file rules, at most
//!   [`mapping::MAX_MAPPING_BYTES`].
//! - `filter`: [`cleanup::OneEuroConfig`] (on by default; `{"enabled":
//!   false}` turns it off).
//! - `calibration`: [`cleanup::CalibrationConfig`], `{"neutral_frames": N}`
//!   or `{"neutral": {"jawOpen": 0.08}}` (off by default).
//! - `min_confidence` (OpenFace, default 0.75): frames below it, or with
//!   `success` 0, hold the last good pose.
//! - `fps`: the rate of files without times (default 30); for OpenFace it
//!   replaces the `timestamp` column.
//!
//! The plugin library (`libfap_tracking.so`, [`TrackingPlugin`] behind the
//! plugin ABI) is built by the package `fap-tracking-plugin`; this crate has
//! no entry symbol, so other plugins and programs link it freely.
//!
//! When it starts, the plugin logs a summary of the file
//! ([`cleanup::ChannelSummary`]): frames, duration and rate, values
//! clamped, frames not tracked, and the channels the file never moves or
//! does not have, so that a FAP which stays at 0 is explained rather than
//! silent. A malformed file is the `MALFORMED` status with
//! file:line:column: at the start for a bad header, else from the `pull`
//! that reaches the bad frame, after the frames before it.
//!
//! ```no_run
//! use fap_tracking::{FapSource, Plugin, Pull, TrackingPlugin};
//!
//! let mut source = TrackingPlugin::new(r#"{"format": "livelinkface", "path": "take.csv"}"#)?;
//! println!("{}", source.source().summary());
//! while let Pull::Frame(frame) = source.pull()? {
//!     println!("{} µs: open_jaw {:?}", frame.time_us, frame.get(3));
//! }
//! # Ok::<(), fap_tracking::SourceError>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod arkit;
pub mod blendshapes;
pub mod cleanup;
pub mod mapping;
pub mod openface;
pub mod read;
pub mod source;

use std::ffi::CStr;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

// The SDK's traits and types, for Rust code that plays tracking in
// process without naming fap-plugin itself.
pub use fap_plugin::{FapFrame, FapSource, Plugin, Pull, SourceError, StreamInfo};

use crate::arkit::ArkitMapping;
use crate::blendshapes::{BlendshapeCsvReader, BlendshapeJsonReader, CsvFlavour};
use crate::cleanup::{CalibrationConfig, OneEuroConfig};
use crate::openface::{AuMapping, OpenFaceReader};
use crate::read::TrackReader;
use crate::source::{Mapper, Reopen, TrackingSource};

/// The largest input read (JSON files are parsed whole): hours of tracking.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The `format` key of the configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConfigFormat {
    /// OpenFace 2.x (or older) FeatureExtraction CSV.
    Openface,
    /// Epic Live Link Face CSV take.
    Livelinkface,
    /// A CSV of ARKit blendshape columns.
    ArkitCsv,
    /// A JSON file of ARKit blendshape frames.
    ArkitJson,
    /// MediaPipe Face Landmarker blendshapes as CSV.
    MediapipeCsv,
    /// MediaPipe Face Landmarker results as JSON.
    MediapipeJson,
}

fn default_confidence() -> f32 {
    0.75
}

/// The plugin's configuration.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// How to read the file.
    pub format: ConfigFormat,
    /// The input file.
    pub path: PathBuf,
    /// A mapping file in place of the shipped one.
    #[serde(default)]
    pub mapping: Option<PathBuf>,
    /// The One-Euro filter.
    #[serde(default)]
    pub filter: OneEuroConfig,
    /// Neutral calibration.
    #[serde(default)]
    pub calibration: CalibrationConfig,
    /// OpenFace: frames below this confidence hold the last good pose.
    #[serde(default = "default_confidence")]
    pub min_confidence: f32,
    /// Frames per second of files without times.
    #[serde(default)]
    pub fps: Option<f64>,
}

fn io_error(path: &Path, e: std::io::Error) -> SourceError {
    SourceError::Io(std::io::Error::new(
        e.kind(),
        format!("{}: {e}", path.display()),
    ))
}

/// Opens `path` as the configuration's rules say
/// ([`fap_plugin::open_config_file`]: a regular file of at most
/// [`MAX_INPUT_BYTES`], read no further even if it grows).
fn open_bounded(path: &Path) -> Result<std::io::Take<File>, SourceError> {
    fap_plugin::open_config_file(path, MAX_INPUT_BYTES, "a tracking file")
        .map_err(|e| io_error(path, e))
}

fn mapping_error(e: mapping::MappingError) -> SourceError {
    SourceError::InvalidConfig(format!("mapping: {e}"))
}

/// The reader of `format` over the file at `path` (opened anew).
fn open_reader(config: &Config) -> Result<Box<dyn TrackReader>, SourceError> {
    let path = &config.path;
    let name = path.display().to_string();
    let fps = config.fps.unwrap_or(openface::DEFAULT_FPS);
    let file = open_bounded(path)?;
    let err = source::source_error;
    Ok(match config.format {
        ConfigFormat::Openface => Box::new(
            OpenFaceReader::new(
                BufReader::new(file),
                &name,
                config.min_confidence,
                config.fps,
            )
            .map_err(err)?,
        ),
        ConfigFormat::Livelinkface => Box::new(
            BlendshapeCsvReader::new(BufReader::new(file), &name, CsvFlavour::LiveLinkFace, fps)
                .map_err(err)?,
        ),
        ConfigFormat::ArkitCsv | ConfigFormat::MediapipeCsv => Box::new(
            BlendshapeCsvReader::new(BufReader::new(file), &name, CsvFlavour::Generic, fps)
                .map_err(err)?,
        ),
        ConfigFormat::ArkitJson | ConfigFormat::MediapipeJson => {
            let mut text = String::new();
            let mut file = file;
            file.read_to_string(&mut text)
                .map_err(|e| io_error(path, e))?;
            Box::new(BlendshapeJsonReader::new(&text, &name, fps).map_err(err)?)
        }
    })
}

/// Opens a [`TrackingSource`] for a configuration (what the plugin does,
/// for Rust code that plays tracking in-process).
pub fn open(config: &Config) -> Result<TrackingSource, SourceError> {
    if !(config.min_confidence.is_finite() && (0.0..=1.0).contains(&config.min_confidence)) {
        return Err(SourceError::InvalidConfig(
            "min_confidence: expected a number from 0 to 1".into(),
        ));
    }
    if let Some(fps) = config.fps
        && StreamInfo::fps_fraction(fps).is_none()
    {
        return Err(SourceError::InvalidConfig(
            "fps: expected a positive number of frames a second".into(),
        ));
    }
    let mapper = match config.format {
        ConfigFormat::Openface => {
            let m = match &config.mapping {
                Some(p) => AuMapping::from_file(p).map_err(mapping_error)?,
                None => AuMapping::default(),
            };
            // The channels are the file's: compile against its header.
            let reader = open_reader(config)?;
            Mapper::Channels(m.compile(reader.channels()))
        }
        _ => Mapper::Arkit(match &config.mapping {
            Some(p) => ArkitMapping::from_file(p).map_err(mapping_error)?,
            None => ArkitMapping::default(),
        }),
    };
    let owned = config.clone();
    let reopen: Reopen = Box::new(move || open_reader(&owned));
    TrackingSource::new(
        reopen,
        mapper,
        config.filter,
        config.calibration.clone(),
        config.fps.unwrap_or(openface::DEFAULT_FPS),
    )
}

/// The exported plugin: a [`TrackingSource`] over the configured file.
pub struct TrackingPlugin {
    source: TrackingSource,
}

impl TrackingPlugin {
    /// The source, for its summary and channels.
    pub fn source(&self) -> &TrackingSource {
        &self.source
    }
}

impl Plugin for TrackingPlugin {
    const ID: &'static CStr = c"org.facekit.fap-tracking";
    const NAME: &'static CStr = c"Face tracking";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> = Some(
        c"FAPs from OpenFace 2.x CSV, Live Link Face CSV takes, ARKit and MediaPipe blendshapes (CSV, JSON), through editable mapping files, with a One-Euro filter and neutral calibration.",
    );
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","required":["format","path"],"additionalProperties":false,"properties":{"format":{"enum":["openface","livelinkface","arkit-csv","arkit-json","mediapipe-csv","mediapipe-json"]},"path":{"type":"string","description":"the tracker's file"},"mapping":{"type":"string","description":"a mapping file in place of the shipped one (ARKit TOML; OpenFace TOML or Greta aulibrary.xml)"},"filter":{"type":"object","additionalProperties":false,"properties":{"enabled":{"type":"boolean","default":true},"min_cutoff":{"type":"number","exclusiveMinimum":0,"default":1.5},"beta":{"type":"number","minimum":0,"default":0.5},"d_cutoff":{"type":"number","exclusiveMinimum":0,"default":1.0}}},"calibration":{"type":"object","additionalProperties":false,"properties":{"neutral_frames":{"type":"integer","minimum":0,"maximum":10000,"default":0},"neutral":{"type":"object","additionalProperties":{"type":"number"}}}},"min_confidence":{"type":"number","minimum":0,"maximum":1,"default":0.75},"fps":{"type":"number","exclusiveMinimum":0,"maximum":1000}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        let source = open(&config)?;
        let summary = source.summary();
        fap_plugin::log::info(&format!("{}: {summary}", config.path.display()));
        if !summary.never_moved.is_empty() || !summary.missing.is_empty() {
            fap_plugin::log::warn(&format!(
                "{}: FAPs driven only by these channels stay at rest: never moved: [{}]; not in the file: [{}]",
                config.path.display(),
                summary.never_moved.join(", "),
                summary.missing.join(", ")
            ));
        }
        if summary.clamped > 0 {
            fap_plugin::log::warn(&format!(
                "{}: {} blendshape values were outside [0, 1] and were clamped",
                config.path.display(),
                summary.clamped
            ));
        }
        if let Some(e) = &summary.error {
            fap_plugin::log::warn(&format!("the stream will stop at {e}"));
        }
        Ok(TrackingPlugin { source })
    }
}

impl FapSource for TrackingPlugin {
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
