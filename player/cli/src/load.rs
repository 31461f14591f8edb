//! Opening the inputs: face models and FAP sources.

use std::path::{Path, PathBuf};

use fap_source::FapSource;
use fat::FaceModel;
use player::render::{Texture, Textures};

use crate::fail::{self, Kind, Result};
use crate::output::extension;

/// A face model and where it came from (for textures and messages).
pub struct LoadedModel {
    pub model: FaceModel,
    /// The model file's folder; `None` for the built-in demo face.
    pub dir: Option<PathBuf>,
    pub label: String,
}

/// Opens MODEL: `demo` (the built-in face), a facekit face model file
/// (`.wrl`, `.wrl.gz`; a plain VRML97 scene otherwise), or a CANDIDE-3 `.wfm`.
pub fn model(arg: &str) -> Result<LoadedModel> {
    if arg == "demo" {
        return Ok(LoadedModel {
            model: player::demo::face(),
            dir: None,
            label: "the demo face".into(),
        });
    }
    let path = Path::new(arg);
    let bytes = fail::read_file(path)?;
    let name = path.display().to_string();
    let model = match extension(path).as_deref() {
        Some("wfm") => fat::import::candide3::import(&bytes, &name).map_err(fail::invalid)?,
        Some("wrl" | "wrl.gz" | "gz" | "x3dv") => vrml_model(&bytes, &name)?,
        _ if bytes.starts_with(b"#VRML") || bytes.starts_with(&[0x1f, 0x8b]) => {
            vrml_model(&bytes, &name)?
        }
        _ => {
            return Err(fail::usage(format!(
                "{name}: not a face model this command reads (a facekit face model file .wrl / .wrl.gz, a CANDIDE-3 .wfm, or `demo`)"
            )));
        }
    };
    let dir = path.parent().map(Path::to_owned);
    Ok(LoadedModel {
        model,
        dir,
        label: name,
    })
}

/// A VRML file: a facekit face model (or MPEG-4 BIFS face) through
/// `fat::format::read`, otherwise a plain VRML97 scene through
/// `fat::import::vrml`, said on stderr.
fn vrml_model(bytes: &[u8], name: &str) -> Result<FaceModel> {
    let doc = fat::import::vrml::parse(bytes, name).map_err(fail::invalid)?;
    if fat::import::vrml::is_face_model(&doc) {
        return fat::format::read(bytes, name).map_err(fail::invalid);
    }
    let model = fat::import::vrml::import_document(&doc, name).map_err(fail::invalid)?;
    eprintln!(
        "{name}: not a facekit face model; imported as a plain VRML97 scene: {} meshes",
        model.meshes.len()
    );
    Ok(model)
}

/// The texture files the model's materials name, read from `dir` (the
/// model file's folder). Missing files are reported and left out.
pub fn image_files(
    model: &FaceModel,
    dir: Option<&Path>,
    warn: &mut dyn FnMut(String),
) -> player::gltf::Images {
    let mut out = player::gltf::Images::new();
    let Some(dir) = dir else { return out };
    for mesh in &model.meshes {
        let Some(name) = &mesh.material.texture else {
            continue;
        };
        if out.contains_key(name) {
            continue;
        }
        let path = dir.join(name);
        match std::fs::read(&path) {
            // The GLB and the renderer take PNG; an uncompressed BMP is converted.
            Ok(bytes) if crate::bmp::is_bmp(&bytes) => match crate::bmp::to_png(&bytes) {
                Ok(png) => {
                    out.insert(name.clone(), png);
                }
                Err(e) => warn(format!(
                    "warning: texture {}: {e}; {} shows its colour only",
                    path.display(),
                    mesh.name
                )),
            },
            Ok(bytes) => {
                out.insert(name.clone(), bytes);
            }
            Err(e) => warn(format!(
                "warning: texture {}: {e}; {} shows its colour only",
                path.display(),
                mesh.name
            )),
        }
    }
    out
}

/// Decodes the PNG textures among `images` for the renderer; others are
/// reported and the surfaces render in their diffuse colour.
pub fn textures(images: &player::gltf::Images, warn: &mut dyn FnMut(String)) -> Textures {
    let mut out = Textures::new();
    for (name, bytes) in images {
        match Texture::from_png(name, bytes) {
            Ok(t) => {
                out.insert(name.clone(), t);
            }
            Err(e) => warn(format!("warning: {e}; it renders untextured")),
        }
    }
    out
}

/// A FAP source and a name for it.
pub struct OpenedSource {
    pub source: Box<dyn FapSource>,
    pub label: String,
    /// Whether the source reads a file whose failures mean the file is malformed.
    pub is_file: bool,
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
            source: Box::new(player::demo::sequence()),
            label: "the demo sequence".into(),
            is_file: false,
        });
    }
    let path = Path::new(arg);
    let ext = extension(path);
    if matches!(ext.as_deref(), Some("fap" | "fba")) {
        if config.is_some() {
            return Err(fail::usage(
                "--config is for plugins; a .fap or .fba file takes none",
            ));
        }
        if !path.exists() {
            return Err(fail::Failure::new(
                Kind::Missing,
                anyhow::anyhow!("{arg}: no such file"),
            ));
        }
        let source = fap_file::FapFileSource::open(path, fap_file::Format::Auto)
            .map_err(|e| source_error(arg, e, true))?;
        return Ok(OpenedSource {
            source: Box::new(source),
            label: arg.to_string(),
            is_file: true,
        });
    }
    let plugin = fap_plugin_host::load(arg, config.unwrap_or("{}")).map_err(host_error)?;
    let label = format!("plugin {}", plugin.plugin_info().id);
    Ok(OpenedSource {
        source: Box::new(plugin),
        label,
        is_file: false,
    })
}

/// Sorts a plugin host error into an exit code.
pub fn host_error(e: fap_plugin_host::HostError) -> fail::Failure {
    use fap_plugin_host::HostError as H;
    let kind = match &e {
        H::NotFound { .. } | H::NoFile { .. } => Kind::Missing,
        H::ConfigSyntax { .. } | H::InvalidConfig { .. } => Kind::Usage,
        _ => Kind::Runtime,
    };
    fail::Failure::new(kind, e)
}

/// Sorts a source's error: for a file source a failure means the file is
/// malformed (its message gives the position).
pub fn source_error(label: &str, e: fap_source::SourceError, is_file: bool) -> fail::Failure {
    use fap_source::SourceError as S;
    let kind = match &e {
        S::Io(io) if io.kind() == std::io::ErrorKind::NotFound => Kind::Missing,
        S::Failed(_) if is_file => Kind::Invalid,
        S::InvalidConfig(_) => Kind::Usage,
        _ => Kind::Runtime,
    };
    // A file source's messages already start with the file (and line:column).
    if is_file {
        fail::Failure::new(kind, e)
    } else {
        fail::Failure::new(kind, anyhow::anyhow!("{label}: {e}"))
    }
}
