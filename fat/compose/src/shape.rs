//! A target file's shape, read from its bytes by `fat`'s importers.
//!
//! - `.obj`: [`fat::import::obj::import`] (one mesh per OBJ object or group;
//!   materials are not needed, the neutral face's are kept);
//! - `.wrl`, `.wrl.gz`, `.x3dv`, `.wrz`: parsed once
//!   ([`fat::import::vrml::parse`]); a facekit face model file or BIFS face
//!   is read with its transforms ([`fat::format::read_document`]), any other
//!   scene by the plain-scene importer ([`fat::import::vrml::import_document`]),
//!   which applies its Transforms to the positions. That importer keeps no
//!   Transform, so the scene's `DEF`'d `Transform` nodes are read here too
//!   ([`TargetShape::scene_transforms`]: `translation`, `rotation`, `scale`,
//!   `center`; `scaleOrientation` is not kept), for the compositor to match
//!   against the neutral face's transforms by name.

use fat::import::vrml;
use fat::{FaceModel, Transform};
use glam::Vec3;
use vrml_parser::FieldValue;

use crate::error::ComposeError;

/// A target file as read.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetShape {
    /// The file's name, for messages.
    pub file: String,
    /// Its meshes (and, for a face model file, its transforms).
    pub model: FaceModel,
    /// For a plain VRML97 scene, its `DEF`'d `Transform` nodes (name and
    /// values; no parent): the importer has already applied them to the
    /// meshes' positions. Empty for OBJ and face model files.
    pub scene_transforms: Vec<Transform>,
}

impl TargetShape {
    /// A shape from a model already read (by any importer).
    pub fn from_model(file: &str, model: FaceModel) -> TargetShape {
        TargetShape {
            file: file.to_string(),
            model,
            scene_transforms: Vec::new(),
        }
    }
}

/// Reads a target file's bytes; `file` (its name) decides the format by
/// its extension and names it in errors.
pub fn read_shape(bytes: &[u8], file: &str) -> Result<TargetShape, ComposeError> {
    let lower = file.to_ascii_lowercase();
    if lower.ends_with(".obj") {
        let model = fat::import::obj::import(bytes, file, &[])?;
        return Ok(TargetShape::from_model(file, model));
    }
    let is_vrml = [".wrl", ".wrl.gz", ".x3dv", ".wrz", ".gz"]
        .iter()
        .any(|e| lower.ends_with(e));
    if !is_vrml {
        return Err(ComposeError::UnknownFormat {
            file: file.to_string(),
        });
    }
    let doc = vrml::parse(bytes, file)?;
    if vrml::is_face_model(&doc) {
        let model = fat::format::read_document(&doc, file)?;
        return Ok(TargetShape::from_model(file, model));
    }
    let model = vrml::import_document(&doc, file)?;
    // `import_document` has walked the same scene without error.
    let scene = doc
        .scene()
        .map_err(|e| vrml::parse_error(&vrml_parser::Error::Parse(e), file))?;
    let scene_transforms = scene
        .nodes
        .iter()
        .filter(|n| n.type_name == "Transform")
        .filter_map(|n| {
            let name = n.def.clone()?;
            let vec3 = |field: &str, default: Vec3| match n.field(field) {
                Some(FieldValue::SFVec3f(v)) => Vec3::from(*v),
                _ => default,
            };
            let rotation = match n.field("rotation") {
                Some(FieldValue::SFRotation(r)) => *r,
                _ => [0.0, 0.0, 1.0, 0.0],
            };
            Some(Transform {
                name,
                translation: vec3("translation", Vec3::ZERO),
                rotation,
                scale: vec3("scale", Vec3::ONE),
                center: vec3("center", Vec3::ZERO),
                ..Transform::default()
            })
        })
        .collect();
    Ok(TargetShape {
        file: file.to_string(),
        model,
        scene_transforms,
    })
}
