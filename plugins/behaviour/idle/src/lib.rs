//! The `fap-idle` content-source plugin: idle life from `fap-behaviour`
//! (blinks at the intervals people blink, saccades between fixations,
//! breathing, small head drift), seeded and reproducible. The
//! configuration is [`fap_behaviour::IdleConfig`]'s JSON:
//! ```json
//! {"seed": 0, "fps": 25, "duration": 10, "blinks": true, "gaze": true,
//!  "breathing": true, "head": true}
//! ```
//!
//! The plugin library (`libfap_idle.so`, [`IdlePlugin`] behind the plugin
//! ABI) is built by the package `fap-idle-plugin`; this crate has no entry
//! symbol, so programs and other plugins link it freely.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::ffi::CStr;

use fap_behaviour::{IdleConfig, IdleSource};
use fap_plugin::{FapSource, Plugin, Pull, SourceError, StreamInfo};

/// The plugin: idle life.
pub struct IdlePlugin(IdleSource);

impl Plugin for IdlePlugin {
    const ID: &'static CStr = c"org.facekit.fap-behaviour.idle";
    const NAME: &'static CStr = c"Idle life";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> = Some(
        c"Seeded idle life: blinks at human intervals, saccades and fixations, breathing and small head drift (FAPs 19-26, 48-50, 61-62).",
    );
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","additionalProperties":false,"properties":{"seed":{"type":"integer","minimum":0,"default":0},"fps":{"type":"number","exclusiveMinimum":0,"maximum":1000,"default":25},"duration":{"type":"number","minimum":0,"description":"seconds; endless without"},"blinks":{"type":"boolean","default":true},"blinks_per_minute":{"type":"number","minimum":1,"maximum":120,"default":17},"gaze":{"type":"boolean","default":true},"breathing":{"type":"boolean","default":true},"breaths_per_minute":{"type":"number","minimum":2,"maximum":60,"default":15},"head":{"type":"boolean","default":true},"head_scale":{"type":"number","minimum":0,"maximum":10,"default":0.6}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        Ok(IdlePlugin(IdleConfig::parse(config_json)?.source()?))
    }
}

impl FapSource for IdlePlugin {
    fn info(&self) -> StreamInfo {
        self.0.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.0.pull()
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.0.seek(time_us)
    }
}
