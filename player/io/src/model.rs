//! Opening a model file.

use std::path::{Path, PathBuf};

use facekit_gltf::Images;
use fat::FaceModel;
use fat::open::ModelKind;

use crate::{Error, ReadPolicy, Warning, read_file, read_images};

/// A model read from a file, with what came with it.
#[derive(Clone, Debug)]
pub struct OpenedModel {
    /// The model.
    pub model: FaceModel,
    /// What the file held.
    pub kind: ModelKind,
    /// The file's folder (textures are read from there).
    pub dir: PathBuf,
    /// The file, as given: what messages call it.
    pub label: String,
    /// The textures the materials name, as PNG or JPEG bytes.
    pub images: Images,
    /// What was left out or guessed (a missing texture, a plain scene read
    /// as a face).
    pub warnings: Vec<Warning>,
}

/// Opens any model file facekit reads ([`fat::open::read`] tells which it
/// is, parsing the file once) and reads the textures it names from the
/// model's folder tree ([`ReadPolicy::for_model`]).
pub fn open_model(path: &Path) -> Result<OpenedModel, Error> {
    open_model_allowing(path, &[])
}

/// [`open_model`], with textures also read from the folders `allow` (the
/// command's `--allow-path`).
pub fn open_model_allowing(path: &Path, allow: &[PathBuf]) -> Result<OpenedModel, Error> {
    let bytes = read_file(path)?;
    let label = path.display().to_string();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let policy = allow
        .iter()
        .fold(ReadPolicy::for_model(&dir), |p, d| p.allow(d));
    // EXTERNPROTO and Inline urls under the same rule as textures.
    let mut resolver = crate::resolve::ConfinedResolver::new(&label, policy.clone());
    let opened = fat::open::read_resolving(&bytes, &label, Some(&mut resolver))?;
    let (images, mut warnings) = read_images(&opened.model, &policy);
    warnings.extend(opened.warnings.iter().cloned().map(Warning));
    warnings.extend(
        opened
            .model
            .warnings()
            .into_iter()
            .map(|w| Warning(format!("{label}: {w}"))),
    );
    if opened.kind == ModelKind::PlainScene {
        warnings.insert(
            0,
            Warning(format!(
                "{label}: not a facekit face model; imported as a plain VRML97 scene: {} meshes (no FDP, no FATs)",
                opened.model.meshes.len()
            )),
        );
    }
    Ok(OpenedModel {
        model: opened.model,
        kind: opened.kind,
        dir,
        label,
        images,
        warnings,
    })
}
