//! Behaviour sources of `facekit play --source`: `idle` (idle life),
//! `mix` (layers of sources, each loaded as `--source` would load it), and
//! `smil` / a `.smil` file (a SMIL-Agent script whose speech goes through
//! the fap-espeak plugin, loaded at run time as `say` loads it). The
//! sources themselves are fap-behaviour's; this module only opens their
//! inputs and loads the layers.

use std::path::{Path, PathBuf};

use fap_behaviour::smil::{SmilConfig, SmilSource, Speaker, Spoken};
use fap_behaviour::{IdleConfig, MixConfig, MixOptions, Mixer};
use fap_source::{FapSource, SourceError};

use crate::fail::{self, Kind, Result};
use crate::load::OpenedSource;

/// The longest speech segment collected from the speaker, frames.
const MAX_SPEECH_FRAMES: usize = 1_000_000;

/// Whether `--source ARG` is one of this module's.
pub fn handles(arg: &str) -> bool {
    matches!(arg, "idle" | "mix" | "smil")
        || facekit_io::extension(Path::new(arg)).as_deref() == Some("smil")
}

/// Opens `--source ARG` with its `--config`.
pub fn source(arg: &str, config: Option<&str>) -> Result<OpenedSource> {
    match arg {
        "idle" => idle(config),
        "mix" => mix(config),
        "smil" => smil(None, config),
        path => smil(Some(Path::new(path)), config),
    }
}

fn config_error(what: &str, e: SourceError) -> fail::Failure {
    crate::load::source_error(what, e)
}

fn idle(config: Option<&str>) -> Result<OpenedSource> {
    let c = IdleConfig::parse(config.unwrap_or("{}")).map_err(|e| config_error("idle", e))?;
    let source = c.source().map_err(|e| config_error("idle", e))?;
    Ok(OpenedSource {
        source: Box::new(source),
        label: format!("idle life (seed {})", c.seed),
    })
}

/// A layer's source name as the user gives it: `espeak` is the fap-espeak
/// plugin, `idle` idle life; others as `--source` takes them.
fn layer_source(name: &str) -> &str {
    match name {
        "espeak" => crate::say::ESPEAK_PLUGIN,
        other => other,
    }
}

fn mix(config: Option<&str>) -> Result<OpenedSource> {
    let Some(config) = config else {
        return Err(fail::usage(
            "--source mix needs --config '{\"layers\": [{\"source\": ..., \"groups\": [...]}, ...]}'",
        ));
    };
    let c = MixConfig::parse(config).map_err(|e| config_error("mix", e))?;
    let mut layers = Vec::new();
    let mut names = Vec::new();
    for (i, l) in c.layers.iter().enumerate() {
        let name = layer_source(&l.source);
        if name == "mix" {
            return Err(fail::usage(format!(
                "layers[{i}]: a mix cannot be a layer of a mix"
            )));
        }
        let json = l.config.as_ref().map(|v| v.to_string());
        let opened = crate::load::source(name, json.as_deref()).map_err(|f| {
            fail::Failure::new(f.kind, f.error.context(format!("mix layers[{i}] ({name})")))
        })?;
        // Idle life without a duration never ends; it does not hold the mix open.
        let endless = name == "idle" && opened.source.info().duration_us.is_none();
        names.push(opened.label.clone());
        layers.push(
            l.layer(opened.source, endless)
                .map_err(|e| config_error("mix", e))?,
        );
    }
    let mixer = Mixer::new(
        layers,
        MixOptions {
            fps: c.fps,
            end: c.end,
        },
    )
    .map_err(|e| config_error("mix", e))?;
    Ok(OpenedSource {
        source: Box::new(mixer),
        label: format!("mix of {}", names.join(", ")),
    })
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The espeak-ng voice for a script's `system-language`.
fn voice_of(language: Option<&str>) -> String {
    let l = language.unwrap_or("english").trim().to_ascii_lowercase();
    match l.as_str() {
        "english" | "en" => "en-us",
        "italian" | "italiano" => "it",
        "german" | "deutsch" => "de",
        "french" | "français" => "fr",
        "spanish" | "español" => "es",
        other => return other.to_string(),
    }
    .to_string()
}

/// Speech through the fap-espeak plugin, one utterance a segment.
struct Espeak {
    voice: Option<String>,
    rate: Option<u32>,
    /// The host's error, when loading the plugin failed (its exit code is
    /// the host's, not the script's).
    host_failure: Option<fap_plugin_host::HostError>,
}

impl Speaker for Espeak {
    fn speak(
        &mut self,
        text: &str,
        language: Option<&str>,
        fps: f64,
    ) -> std::result::Result<Spoken, SourceError> {
        let voice = self.voice.clone().unwrap_or_else(|| voice_of(language));
        let mut config = format!(
            "{{\"text\": {}, \"voice\": {}, \"fps\": {fps}, \"blinks\": false, \"head_motion\": false",
            json_string(text),
            json_string(&voice)
        );
        if let Some(rate) = self.rate {
            config += &format!(", \"rate\": {rate}");
        }
        config.push('}');
        let mut plugin = match fap_plugin_host::load(crate::say::ESPEAK_PLUGIN, &config) {
            Ok(p) => p,
            Err(e) => {
                let message = e.to_string();
                self.host_failure = Some(e);
                return Err(SourceError::failed(message));
            }
        };
        Spoken::collect(&mut plugin, MAX_SPEECH_FRAMES, &mut || {
            std::thread::sleep(std::time::Duration::from_millis(1))
        })
    }
}

fn smil(path: Option<&Path>, config: Option<&str>) -> Result<OpenedSource> {
    let c = SmilConfig::parse(config.unwrap_or("{}")).map_err(|e| config_error("smil", e))?;
    let path: PathBuf = match (path, &c.path) {
        (Some(p), None) => p.to_owned(),
        (None, Some(p)) => p.clone(),
        (Some(_), Some(_)) => {
            return Err(fail::usage(
                "give the script once: --source x.smil, or --source smil --config '{\"path\": \"x.smil\"}'",
            ));
        }
        (None, None) => {
            return Err(fail::usage(
                "--source smil needs --config '{\"path\": \"x.smil\"}'",
            ));
        }
    };
    crate::load::note_input(&path);
    let text = read_script(&path)?;
    let name = path.display().to_string();
    let script = fap_behaviour::smil::Script::parse(&text, &name)
        .map_err(|e| fail::Failure::new(Kind::Invalid, e))?;
    if !crate::check::quiet() {
        for w in script.warnings() {
            eprintln!("{name}:{w} (warning)");
        }
    }
    let mut speaker = Espeak {
        voice: c.voice.clone(),
        rate: c.rate,
        host_failure: None,
    };
    let schedule = match script.schedule(&mut speaker, c.fps) {
        Ok(s) => s,
        Err(e) => {
            return Err(match speaker.host_failure.take() {
                Some(h) => crate::load::host_error(h),
                None => crate::load::source_error(&name, e),
            });
        }
    };
    if !crate::check::quiet() {
        // Warnings found while timing (references to nothing).
        for w in &schedule.warnings[script.warnings().len()..] {
            eprintln!("{name}:{w} (warning)");
        }
    }
    Ok(OpenedSource {
        source: Box::new(SmilSource::new(schedule)),
        label: name,
    })
}

/// Reads a script: a regular file of at most `MAX_SCRIPT_BYTES`, UTF-8.
fn read_script(path: &Path) -> Result<String> {
    use std::io::Read;
    let missing = |e: std::io::Error| {
        fail::Failure::new(Kind::Missing, anyhow::anyhow!("{}: {e}", path.display()))
    };
    let meta = std::fs::metadata(path).map_err(missing)?;
    if !meta.is_file() {
        return Err(fail::Failure::new(
            Kind::Missing,
            anyhow::anyhow!("{}: not a regular file", path.display()),
        ));
    }
    let max = fap_behaviour::smil::MAX_SCRIPT_BYTES;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(missing)?
        .take(max as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(missing)?;
    if bytes.len() > max {
        return Err(fail::Failure::new(
            Kind::Invalid,
            anyhow::anyhow!(
                "{}: larger than the {max} bytes a script may have",
                path.display()
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        fail::Failure::new(
            Kind::Invalid,
            anyhow::anyhow!(
                "{}: not UTF-8 (byte {})",
                path.display(),
                e.utf8_error().valid_up_to()
            ),
        )
    })
}
