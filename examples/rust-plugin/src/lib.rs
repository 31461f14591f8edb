//! An example content-source plugin written in Rust: a procedural face
//! that blinks and moves its jaw on a sine.
//!
//! Built as a `cdylib` (`libexample_rust_plugin.so`) it is the plugin
//! `example-rust-plugin` (id `org.facekit.example.procedural`); the host
//! finds it by that name on `FACEKIT_PLUGIN_PATH` or next to the facekit
//! executable (plugins/ABI.md §7). It is a `cdylib` only; its unit tests
//! play [`Procedural`] in process (the lines below are the test
//! `front_page_example_plays_five_frames`: a `cdylib` has no doctests).
//!
//! The principal type is [`Procedural`], configured by [`Config`] (JSON,
//! unknown keys refused). Each frame carries `open_jaw` (FAP 3) and the top
//! eyelids (FAPs 19 and 20); the source can seek, and gives a WAV path or a
//! generated PCM tone as its audio when configured to.
//!
//! ```ignore
//! use example_rust_plugin::Procedural;
//! use fap_plugin::{FapSource, Plugin, Pull};
//!
//! let mut face = Procedural::new(r#"{"fps": 10, "duration_s": 0.5}"#).unwrap();
//! assert_eq!(face.info().fps(), 10.0);
//! let mut frames = 0;
//! while let Pull::Frame(frame) = face.pull().unwrap() {
//!     assert!(frame.get(3).unwrap() >= 0.0); // open_jaw never goes negative
//!     frames += 1;
//! }
//! assert_eq!(frames, 5);
//! ```

#![forbid(unsafe_code)]

use std::f64::consts::TAU;
use std::ffi::CStr;
use std::path::PathBuf;

use fap_plugin::{Audio, FapFrame, FapSource, Plugin, Pull, SourceError, StreamInfo};

/// `open_jaw`.
pub const FAP_OPEN_JAW: usize = 3;
/// `close_t_l_eyelid`, `close_t_r_eyelid`.
pub const FAP_CLOSE_TOP_EYELIDS: [usize; 2] = [19, 20];
/// A top eyelid closed over the whole iris, in IRISD units (IRISD0 / 1024).
pub const EYELID_CLOSED: f64 = 1024.0;
/// Sample rate of the generated tone.
pub const TONE_SAMPLE_RATE: u32 = 16_000;
/// The longest stream a tone is generated for, so the PCM stays bounded.
pub const MAX_TONE_SECONDS: f64 = 600.0;

/// The configuration, as JSON; every key is optional and unknown keys are
/// errors.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Frames per second, 1..=1000.
    pub fps: u32,
    /// Length of the stream in seconds, more than 0 and at most a day.
    pub duration_s: f64,
    /// Widest `open_jaw`, in MNS units (0..=7440, the codable range).
    pub jaw_amplitude: f64,
    /// Jaw cycles per second, 0 or more.
    pub jaw_hz: f64,
    /// Seconds from one blink to the next, more than 0.
    pub blink_period_s: f64,
    /// How long a blink takes, more than 0 and at most `blink_period_s`.
    pub blink_duration_s: f64,
    /// A WAV file to give as the stream's audio.
    pub wav: Option<PathBuf>,
    /// Instead of `wav`: a sine tone of this frequency (Hz) as 16 kHz mono PCM.
    pub tone_hz: Option<f64>,
    /// Fault injection for testing hosts: panic when asked for this frame.
    pub panic_at_frame: Option<u64>,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            fps: 25,
            duration_s: 4.0,
            jaw_amplitude: 400.0,
            jaw_hz: 1.5,
            blink_period_s: 3.0,
            blink_duration_s: 0.15,
            wav: None,
            tone_hz: None,
            panic_at_frame: None,
        }
    }
}

/// The JSON Schema of [`Config`].
pub const CONFIG_SCHEMA: &CStr = c"{
  \"$schema\": \"https://json-schema.org/draft/2020-12/schema\",
  \"title\": \"example-rust-plugin configuration\",
  \"type\": \"object\",
  \"additionalProperties\": false,
  \"properties\": {
    \"fps\": {\"type\": \"integer\", \"minimum\": 1, \"maximum\": 1000, \"default\": 25},
    \"duration_s\": {\"type\": \"number\", \"exclusiveMinimum\": 0, \"maximum\": 86400, \"default\": 4.0},
    \"jaw_amplitude\": {\"type\": \"number\", \"minimum\": 0, \"maximum\": 7440, \"default\": 400},
    \"jaw_hz\": {\"type\": \"number\", \"minimum\": 0, \"default\": 1.5},
    \"blink_period_s\": {\"type\": \"number\", \"exclusiveMinimum\": 0, \"default\": 3.0},
    \"blink_duration_s\": {\"type\": \"number\", \"exclusiveMinimum\": 0, \"default\": 0.15},
    \"wav\": {\"type\": \"string\", \"description\": \"WAV file given as the audio\"},
    \"tone_hz\": {\"type\": \"number\", \"exclusiveMinimum\": 0, \"description\": \"16 kHz sine tone as the audio\"},
    \"panic_at_frame\": {\"type\": \"integer\", \"minimum\": 0, \"description\": \"fault injection: panic at this frame\"}
  }
}";

impl Config {
    fn check(&self) -> Result<(), String> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(1..=1000).contains(&self.fps) {
            return Err(format!("`fps` is {}, but it must be 1..=1000", self.fps));
        }
        if !positive(self.duration_s) || self.duration_s > 86_400.0 {
            return Err(format!(
                "`duration_s` is {}, but it must be in (0, 86400]",
                self.duration_s
            ));
        }
        if !(0.0..=7440.0).contains(&self.jaw_amplitude) {
            return Err(format!(
                "`jaw_amplitude` is {}, but it must be 0..=7440 MNS",
                self.jaw_amplitude
            ));
        }
        if !(self.jaw_hz.is_finite() && self.jaw_hz >= 0.0) {
            return Err(format!(
                "`jaw_hz` is {}, but it must be 0 or more",
                self.jaw_hz
            ));
        }
        if !positive(self.blink_period_s) {
            return Err(format!(
                "`blink_period_s` is {}, but it must be more than 0",
                self.blink_period_s
            ));
        }
        if !positive(self.blink_duration_s) || self.blink_duration_s > self.blink_period_s {
            return Err(format!(
                "`blink_duration_s` is {}, but it must be more than 0 and at most `blink_period_s` ({})",
                self.blink_duration_s, self.blink_period_s
            ));
        }
        match (&self.wav, self.tone_hz) {
            (Some(_), Some(_)) => return Err("give `wav` or `tone_hz`, not both".to_owned()),
            (None, Some(hz)) if !positive(hz) => {
                return Err(format!("`tone_hz` is {hz}, but it must be more than 0"));
            }
            (None, Some(_)) if self.duration_s > MAX_TONE_SECONDS => {
                return Err(format!(
                    "a tone is generated for at most {MAX_TONE_SECONDS} s, but `duration_s` is {}",
                    self.duration_s
                ));
            }
            _ => {}
        }
        Ok(())
    }
}

/// The procedural source.
#[derive(Debug)]
pub struct Procedural {
    config: Config,
    frames: u64,
    next: u64,
}

impl Procedural {
    /// Frame `n`'s presentation time in microseconds.
    pub fn time_us(&self, n: u64) -> i64 {
        (n * 1_000_000 / u64::from(self.config.fps)) as i64
    }

    /// The number of frames in the stream.
    pub fn frame_count(&self) -> u64 {
        self.frames
    }

    /// `open_jaw` at `t` seconds: `amplitude * (1 - cos(2 pi f t)) / 2`, so
    /// the jaw starts closed and never goes below closed.
    pub fn open_jaw(&self, t: f64) -> f64 {
        self.config.jaw_amplitude * 0.5 * (1.0 - (TAU * self.config.jaw_hz * t).cos())
    }

    /// How closed the top eyelids are at `t` seconds, 0..=1: a triangle of
    /// `blink_duration_s` centred in each blink period.
    pub fn blink(&self, t: f64) -> f64 {
        let (period, duration) = (self.config.blink_period_s, self.config.blink_duration_s);
        let phase = t.rem_euclid(period) - (period - duration) / 2.0;
        if (0.0..=duration).contains(&phase) {
            1.0 - (2.0 * phase / duration - 1.0).abs()
        } else {
            0.0
        }
    }

    /// Frame `n` of the stream.
    pub fn frame(&self, n: u64) -> FapFrame {
        let time_us = self.time_us(n);
        let t = time_us as f64 / 1e6;
        let mut frame = FapFrame {
            time_us,
            ..FapFrame::default()
        };
        // Constant low-level FAP numbers: `set` cannot refuse them.
        frame
            .set(FAP_OPEN_JAW, self.open_jaw(t) as f32)
            .expect("FAP 3");
        let eyelids = (EYELID_CLOSED * self.blink(t)) as f32;
        for fap in FAP_CLOSE_TOP_EYELIDS {
            frame.set(fap, eyelids).expect("FAPs 19, 20");
        }
        frame
    }
}

impl Plugin for Procedural {
    const ID: &'static CStr = c"org.facekit.example.procedural";
    const NAME: &'static CStr = c"Procedural blink and jaw (Rust example)";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static CStr> =
        Some(c"Blinks and opens the jaw on a sine; an example of a plugin written in Rust");
    const CONFIG_SCHEMA: Option<&'static CStr> = Some(CONFIG_SCHEMA);

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        config.check().map_err(SourceError::InvalidConfig)?;
        let frames = (config.duration_s * f64::from(config.fps)).round().max(1.0) as u64;
        fap_plugin::log::debug(&format!("{frames} frames at {} fps", config.fps));
        Ok(Procedural {
            config,
            frames,
            next: 0,
        })
    }
}

impl FapSource for Procedural {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: self.config.fps,
            fps_den: 1,
            duration_us: Some(self.time_us(self.frames)),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.config.panic_at_frame == Some(self.next) {
            panic!("panic_at_frame {} reached (fault injection)", self.next);
        }
        if self.next >= self.frames {
            return Ok(Pull::End);
        }
        let frame = self.frame(self.next);
        self.next += 1;
        Ok(Pull::Frame(frame))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let time_us = time_us.max(0) as u64;
        // The first frame at or after time_us: ceil(time_us * fps / 1e6).
        let n = time_us
            .saturating_mul(u64::from(self.config.fps))
            .div_ceil(1_000_000);
        self.next = n.min(self.frames);
        Ok(())
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        if let Some(wav) = &self.config.wav {
            return Ok(Some(Audio::WavPath(wav.clone())));
        }
        let Some(hz) = self.config.tone_hz else {
            return Ok(None);
        };
        let count = (self.config.duration_s * f64::from(TONE_SAMPLE_RATE)).round() as usize;
        let samples = (0..count)
            .map(|i| {
                let t = i as f64 / f64::from(TONE_SAMPLE_RATE);
                (8192.0 * (TAU * hz * t).sin()).round() as i16
            })
            .collect();
        Ok(Some(Audio::Pcm {
            sample_rate: TONE_SAMPLE_RATE,
            channels: 1,
            samples,
        }))
    }
}

fap_plugin::export_fap_source!(Procedural);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_page_example_plays_five_frames() {
        let mut face = Procedural::new(r#"{"fps": 10, "duration_s": 0.5}"#).unwrap();
        assert_eq!(face.info().fps(), 10.0);
        let mut frames = 0;
        while let Pull::Frame(frame) = face.pull().unwrap() {
            assert!(frame.get(3).unwrap() >= 0.0); // open_jaw never goes negative
            frames += 1;
        }
        assert_eq!(frames, 5);
    }

    #[test]
    fn defaults_give_four_seconds_at_25_fps() {
        let face = Procedural::new("{}").unwrap();
        assert_eq!(face.frame_count(), 100);
        assert_eq!(face.info().duration_us, Some(4_000_000));
    }

    #[test]
    fn jaw_follows_the_raised_cosine_and_eyelids_blink_mid_period() {
        let face = Procedural::new(
            r#"{"fps": 100, "jaw_amplitude": 300, "jaw_hz": 1, "blink_period_s": 2, "blink_duration_s": 0.2}"#,
        )
        .unwrap();
        let at = |n: u64| face.frame(n);
        assert_eq!(at(0).get(3), Some(0.0));
        assert!(
            (at(50).get(3).unwrap() - 300.0).abs() < 1e-3,
            "widest at half a cycle"
        );
        assert!((at(25).get(3).unwrap() - 150.0).abs() < 1e-3);
        assert_eq!(at(0).get(19), Some(0.0));
        assert_eq!(
            at(100).get(19),
            Some(1024.0),
            "closed at the centre of the period"
        );
        assert_eq!(at(100).get(20), at(100).get(19));
        assert!(
            (at(95).get(19).unwrap() - 512.0).abs() < 1e-2,
            "half closed halfway in"
        );
        assert_eq!(at(89).get(19), Some(0.0), "open before the blink");
        for n in 0..400 {
            at(n).validate().unwrap();
        }
    }

    #[test]
    fn seek_lands_on_the_first_frame_at_or_after() {
        let mut face = Procedural::new(r#"{"fps": 30}"#).unwrap();
        face.seek(1_000_001).unwrap();
        let Pull::Frame(frame) = face.pull().unwrap() else {
            panic!("no frame")
        };
        assert_eq!(frame.time_us, 1_033_333);
        face.seek(i64::MAX).unwrap();
        assert_eq!(face.pull().unwrap(), Pull::End);
    }

    #[test]
    fn config_is_checked_with_messages_naming_the_key() {
        let err = |json: &str| Procedural::new(json).unwrap_err().to_string();
        assert!(err(r#"{"fsp": 3}"#).contains("unknown field `fsp`"));
        assert!(err(r#"{"fps": "fast"}"#).contains("invalid type"));
        assert!(err(r#"{"fps": 0}"#).contains("`fps` is 0"));
        assert!(err(r#"{"blink_duration_s": 5}"#).contains("`blink_duration_s` is 5"));
        assert!(err(r#"{"wav": "a.wav", "tone_hz": 440}"#).contains("not both"));
        assert!(err(r#"{"tone_hz": 440, "duration_s": 601}"#).contains("at most 600"));
    }

    #[test]
    fn tone_is_pcm_for_the_whole_stream() {
        let mut face = Procedural::new(r#"{"duration_s": 0.5, "tone_hz": 1000}"#).unwrap();
        let Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        }) = face.audio().unwrap()
        else {
            panic!("no PCM")
        };
        assert_eq!((sample_rate, channels, samples.len()), (16_000, 1, 8_000));
        assert_eq!(samples[4], 8192, "a quarter cycle of 1 kHz at 16 kHz");
    }

    #[test]
    fn schema_is_json_and_names_exactly_the_config_keys() {
        let schema: serde_json::Value =
            serde_json::from_str(CONFIG_SCHEMA.to_str().unwrap()).unwrap();
        let props = schema["properties"].as_object().unwrap();
        assert_eq!(props.len(), 9, "one property per Config field");
        for key in props.keys() {
            if let Err(e) = Procedural::new(&format!("{{\"{key}\": null}}")) {
                assert!(!e.to_string().contains("unknown field"), "{key}: {e}");
            }
        }
    }
}
