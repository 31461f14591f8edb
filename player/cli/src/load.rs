//! Opening the inputs: face models and FAP sources, and sorting the
//! libraries' errors into exit codes.

use std::path::Path;

use facekit_gltf::Images;
use fap_source::FapSource;
use fat::FaceModel;

use crate::fail::{self, Kind, Result};

/// The input files this run reads, so that no output replaces one.
static INPUTS: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Records an input file of this run.
pub fn note_input(path: &Path) {
    INPUTS
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .push(path.to_owned());
}

/// The input files this run reads.
pub fn inputs() -> Vec<std::path::PathBuf> {
    INPUTS.lock().unwrap_or_else(|p| p.into_inner()).clone()
}

/// A face model and what came with it.
pub struct LoadedModel {
    pub model: FaceModel,
    /// The textures its materials name (PNG or JPEG bytes).
    pub images: Images,
    pub label: String,
}

/// Opens MODEL: `demo` (the built-in face) or any model file
/// `facekit_io::open_model` reads; its warnings go to stderr.
pub fn model(arg: &str) -> Result<LoadedModel> {
    if arg == "demo" {
        return Ok(LoadedModel {
            model: facekit_demo::face(),
            images: Images::new(),
            label: "the demo face".into(),
        });
    }
    note_input(Path::new(arg));
    let opened = facekit_io::open_model_allowing(Path::new(arg), &crate::commands::options().allow)
        .map_err(io_failure)?;
    for w in opened.warnings.iter().filter(|_| !crate::check::quiet()) {
        eprintln!("{w}");
    }
    Ok(LoadedModel {
        model: opened.model,
        images: opened.images,
        label: opened.label,
    })
}

/// Sorts a facekit-io error into an exit code.
pub fn io_failure(e: facekit_io::Error) -> fail::Failure {
    let kind = if e.is_missing_input() {
        Kind::Missing
    } else if e.is_malformed_input() {
        Kind::Invalid
    } else if e.is_usage() {
        Kind::Usage
    } else {
        Kind::Runtime
    };
    fail::Failure::new(kind, e)
}

/// A FAP source and a name for it.
pub struct OpenedSource {
    pub source: Box<dyn FapSource>,
    pub label: String,
}

/// Opens `--source`: `demo` (the built-in sequence), a `.fap` / `.fba`
/// file (read in-process), or a plugin by name or path with `config` JSON.
pub fn source(arg: &str, config: Option<&str>) -> Result<OpenedSource> {
    if arg == "demo" {
        if config.is_some() {
            return Err(fail::usage(
                "--config is for plugins; the demo sequence takes none",
            ));
        }
        return Ok(OpenedSource {
            source: Box::new(facekit_demo::sequence()),
            label: "the demo sequence".into(),
        });
    }
    if crate::mix::handles(arg) {
        return crate::mix::source(arg, config);
    }
    let path = Path::new(arg);
    if matches!(facekit_io::extension(path).as_deref(), Some("fap" | "fba")) {
        if config.is_some() {
            return Err(fail::usage(
                "--config is for plugins; a .fap or .fba file takes none",
            ));
        }
        note_input(path);
        let source = fap_codec::source::FapFileSource::open(path, fap_codec::source::Format::Auto)
            .map_err(|e| match e {
                // Opening: a file that cannot be read (missing, a device, a
                // pipe, too large) is an input that cannot be opened.
                fap_source::SourceError::Io(io) => {
                    fail::Failure::new(Kind::Missing, anyhow::Error::new(io))
                }
                e => source_error(arg, e),
            })?;
        return Ok(OpenedSource {
            source: Box::new(source),
            label: arg.to_string(),
        });
    }
    let plugin = fap_plugin_host::load(arg, config.unwrap_or("{}")).map_err(host_error)?;
    let label = format!("plugin {}", plugin.plugin_info().id);
    Ok(OpenedSource {
        source: Box::new(plugin),
        label,
    })
}

/// Sorts a plugin host error into an exit code.
pub fn host_error(e: fap_plugin_host::HostError) -> fail::Failure {
    use fap_plugin_host::HostError as H;
    let kind = match &e {
        // A file that is no plugin library (a text file, a library without the
        // entry symbol) is an input that cannot be opened as what was asked.
        H::NotFound { .. } | H::NoFile { .. } | H::Load { .. } | H::MissingEntry { .. } => {
            Kind::Missing
        }
        H::ConfigSyntax { .. } | H::InvalidConfig { .. } => Kind::Usage,
        _ => Kind::Runtime,
    };
    fail::Failure::new(kind, e)
}

/// Sorts a source's error into an exit code by what the source says it is:
/// malformed input (3), a missing input (4), a bad configuration (2), or a
/// failure (1).
pub fn source_error(label: &str, e: fap_source::SourceError) -> fail::Failure {
    use fap_source::SourceError as S;
    let kind = match &e {
        S::Io(io)
            if matches!(
                io.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::PermissionDenied
            ) =>
        {
            Kind::Missing
        }
        S::Malformed(_) => Kind::Invalid,
        S::InvalidConfig(_) => Kind::Usage,
        _ => Kind::Runtime,
    };
    // A file source's messages already start with the file (and line:column).
    if e.to_string().starts_with(label) {
        fail::Failure::new(kind, e)
    } else {
        fail::Failure::new(kind, anyhow::Error::new(e).context(label.to_string()))
    }
}
