//! Behaviour sources for facekit: what a face does besides what a speech
//! or tracking source drives.
//!
//! - [`life`]: **idle life**, a seeded procedural source of blinks at the
//!   intervals people blink, saccades between fixations, breathing and small
//!   head drift ([`IdleLife`], played by [`IdleSource`]); the same seed gives
//!   the same frames, and each part can be off. fap-espeak adds it to its
//!   mouth.
//! - [`mix`]: the **mixer**, a [`FapSource`](fap_source::FapSource) of layered sources: by FAP
//!   group (speech the mouth, tracking the head, idle life the eyes) or
//!   added by the player's blending rules ([`Mixer`], [`MixConfig`]).
//! - [`smil`]: a **SMIL-Agent subset** (Xface's scripts): speech with marks
//!   through a text-to-speech source the caller supplies ([`smil::Speaker`]),
//!   affect as expressions (FAP 2), gaze and head actions as timed FAP curves.
//! - [`expression`]: expressions in time (cues rising and handing over).
//! - [`groups`]: names for sets of FAPs (`eyes`, `head`, `group3`, `48-50`).
//!
//! The crate loads nothing dynamically (the command loads a mix's layers and
//! the speech source through `fap-plugin-host`) and exports no plugin entry,
//! so plugins such as fap-espeak can link it; the `fap-idle` plugin
//! (`plugins/behaviour/idle`, `libfap_idle.so`) plays idle life from an
//! [`IdleConfig`] (JSON):
//! ```json
//! {"seed": 0, "fps": 25, "duration": null, "blinks": true, "blinks_per_minute": 17,
//!  "gaze": true, "breathing": true, "breaths_per_minute": 15, "head": true, "head_scale": 0.6}
//! ```
//! (`duration` in seconds; without it the source is endless.)
//!
//! ```
//! use fap_behaviour::{IdleSource, LifeParams};
//! use fap_source::{FapSource, Pull};
//!
//! let mut a = IdleSource::new(LifeParams::idle(7), 25.0, Some(10_000_000))?;
//! let mut b = IdleSource::new(LifeParams::idle(7), 25.0, Some(10_000_000))?;
//! let mut frames = 0;
//! while let Pull::Frame(f) = a.pull()? {
//!     assert_eq!(Pull::Frame(f), b.pull()?, "the same seed, the same face");
//!     frames += 1;
//! }
//! assert_eq!(frames, 250);
//! # Ok::<(), fap_source::SourceError>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use fap_source::SourceError;

pub mod expression;
pub mod groups;
pub mod life;
pub mod mix;
mod rng;
pub mod smil;

pub use life::{IdleLife, IdleSource, LifeParams};
pub use mix::{Blend, EndPolicy, Layer, MixConfig, MixOptions, Mixer};

fn yes() -> bool {
    true
}

/// The idle-life plugin's configuration (see the crate docs).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdleConfig {
    /// The seed.
    #[serde(default)]
    pub seed: u64,
    /// Frames a second.
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Seconds to play (endless without).
    #[serde(default)]
    pub duration: Option<f64>,
    /// Blinks on.
    #[serde(default = "yes")]
    pub blinks: bool,
    /// Mean blinks a minute.
    #[serde(default = "default_blinks")]
    pub blinks_per_minute: f64,
    /// Saccades and fixations on.
    #[serde(default = "yes")]
    pub gaze: bool,
    /// Breathing on.
    #[serde(default = "yes")]
    pub breathing: bool,
    /// Mean breaths a minute.
    #[serde(default = "default_breaths")]
    pub breaths_per_minute: f64,
    /// Head drift on.
    #[serde(default = "yes")]
    pub head: bool,
    /// Head drift amplitude, 1 = [`life::HEAD_DRIFT_AU`].
    #[serde(default = "default_head_scale")]
    pub head_scale: f32,
}

fn default_fps() -> f64 {
    25.0
}
fn default_blinks() -> f64 {
    life::REST_BLINKS_PER_MINUTE
}
fn default_breaths() -> f64 {
    life::REST_BREATHS_PER_MINUTE
}
fn default_head_scale() -> f32 {
    0.6
}

impl IdleConfig {
    /// Parses and checks a configuration.
    pub fn parse(json: &str) -> Result<IdleConfig, SourceError> {
        let c: IdleConfig =
            serde_json::from_str(json).map_err(|e| SourceError::InvalidConfig(e.to_string()))?;
        let check = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(SourceError::InvalidConfig(format!(
                    "`{name}` {v} is not in {lo}..={hi}"
                )))
            }
        };
        check("blinks_per_minute", c.blinks_per_minute, 1.0, 120.0)?;
        check("breaths_per_minute", c.breaths_per_minute, 2.0, 60.0)?;
        check("head_scale", f64::from(c.head_scale), 0.0, 10.0)?;
        if let Some(d) = c.duration {
            check("duration", d, 0.0, 1e7)?;
        }
        Ok(c)
    }

    /// The source it describes.
    pub fn source(&self) -> Result<IdleSource, SourceError> {
        IdleSource::new(
            LifeParams {
                seed: self.seed,
                blinks: self.blinks,
                blinks_per_minute: self.blinks_per_minute,
                gaze: self.gaze,
                breathing: self.breathing,
                breaths_per_minute: self.breaths_per_minute,
                head: self.head,
                head_scale: self.head_scale,
            },
            self.fps,
            self.duration.map(|d| (d * 1e6).round() as i64),
        )
    }
}
