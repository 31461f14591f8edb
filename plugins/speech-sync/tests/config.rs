//! Bad configurations are typed errors that say what was expected.

use fap_plugin::{Plugin, SourceError};
use fap_speech_sync::{Config, Mode, SpeechSyncPlugin};

fn invalid(json: &str) -> String {
    match SpeechSyncPlugin::new(json) {
        Err(SourceError::InvalidConfig(m)) => m,
        Err(e) => panic!("{json}: not a configuration error: {e}"),
        Ok(_) => panic!("{json}: accepted"),
    }
}

#[test]
fn unknown_keys_and_modes_are_refused() {
    assert!(invalid(r#"{"wav": "a.wav", "speed": 2}"#).contains("speed"));
    let m = invalid(r#"{"wav": "a.wav", "mode": "guess"}"#);
    assert!(
        m.contains("recognise") && m.contains("align") && m.contains("energy"),
        "{m}"
    );
    assert!(invalid(r#"{"mode": "energy"}"#).contains("wav"));
}

#[test]
fn out_of_range_options_are_refused() {
    assert!(invalid(r#"{"wav": "a.wav", "fps": 0}"#).contains("fps"));
    assert!(invalid(r#"{"wav": "a.wav", "lookahead_ms": 9000}"#).contains("lookahead_ms"));
}

#[test]
fn the_mode_defaults_by_the_transcript() {
    let mut c = Config::new("a.wav");
    assert_eq!(c.mode(), Mode::Energy);
    c.transcript = Some("Hello.".into());
    assert_eq!(c.mode(), Mode::Align);
    c.transcript_file = Some("t.txt".into());
    assert!(c.transcript().is_err(), "both transcript keys");
    assert_eq!("recognise".parse::<Mode>(), Ok(Mode::Recognise));
}
