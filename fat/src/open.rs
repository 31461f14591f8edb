//! One call that reads any face or scene file facekit takes, from its bytes:
//! a facekit face model file or an MPEG-4 BIFS face (`.wrl`, `.wrl.gz`,
//! `.x3dv`), a CANDIDE-3 `.wfm`, or a plain VRML97 / X3D classic scene (its
//! meshes, no FDP). The VRML is parsed once and the document decides which it
//! is. Reading the file and its textures from disk is `facekit-io`'s job;
//! this module, like the rest of the crate, only parses what it is given.
//!
//! ```
//! let text = fat::format::write(&fat::FaceModel::default()).unwrap();
//! let opened = fat::open::read(text.as_bytes(), "face.wrl").unwrap();
//! assert_eq!(opened.kind, fat::open::ModelKind::FaceModel);
//! ```

use thiserror::Error;

use crate::FaceModel;
use crate::format::FormatError;
use crate::import::ImportError;

/// What a file turned out to hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// A facekit face model file (a `FaceKitModel` node).
    FaceModel,
    /// An MPEG-4 BIFS face (`FDP` with `FaceDefTables`).
    Bifs,
    /// A CANDIDE-3 `.wfm`.
    Candide3,
    /// A plain VRML97 / X3D classic scene: meshes only, no FDP, no FATs.
    PlainScene,
}

impl ModelKind {
    /// How to say it to a person.
    pub fn describe(self) -> &'static str {
        match self {
            ModelKind::FaceModel => "a facekit face model file",
            ModelKind::Bifs => "an MPEG-4 BIFS face",
            ModelKind::Candide3 => "a CANDIDE-3 model",
            ModelKind::PlainScene => "a plain VRML97 scene",
        }
    }
}

/// A model read by [`read`].
#[derive(Clone, Debug, PartialEq)]
pub struct Opened {
    /// The model.
    pub model: FaceModel,
    /// What the file held.
    pub kind: ModelKind,
    /// What the lenient parse read past (`file:line:column: ...`), and the
    /// EXTERNPROTO and Inline urls that could not be loaded.
    pub warnings: Vec<String>,
}

/// Why [`read`] could not read a file.
#[derive(Debug, Error)]
pub enum OpenError {
    /// The file is neither VRML (by its first bytes or its name) nor a `.wfm`.
    #[error(
        "{file}: not a model facekit reads (a facekit face model file .wrl / .wrl.gz, an MPEG-4 BIFS face, a plain VRML97 scene, or a CANDIDE-3 .wfm)"
    )]
    UnknownFormat {
        /// The file's name.
        file: String,
    },
    /// A face model file (facekit or BIFS) that is malformed.
    #[error(transparent)]
    FaceModel(#[from] FormatError),
    /// A `.wfm` or a plain scene that is malformed.
    #[error(transparent)]
    Import(#[from] ImportError),
}

/// Reads the model in `bytes`; `file` is its name, for errors and to tell a
/// `.wfm` by its extension.
pub fn read(bytes: &[u8], file: &str) -> Result<Opened, OpenError> {
    read_resolving(bytes, file, None)
}

/// [`read`], with the EXTERNPROTO and Inline urls of a VRML file loaded
/// through `resolver` (fat does no I/O: `facekit-io` gives one confined to
/// the model's folder).
pub fn read_resolving(
    bytes: &[u8],
    file: &str,
    resolver: Option<&mut dyn vrml_parser::Resolver>,
) -> Result<Opened, OpenError> {
    let lower = file.to_ascii_lowercase();
    if lower.ends_with(".wfm") {
        let model = crate::import::candide3::import(bytes, file)?;
        return Ok(Opened {
            model,
            kind: ModelKind::Candide3,
            warnings: Vec::new(),
        });
    }
    let vrml_name = [".wrl", ".wrl.gz", ".gz", ".x3dv", ".wrz", ".x3d", ".x3dz"]
        .iter()
        .any(|e| lower.ends_with(e));
    let vrml_bytes = bytes.starts_with(b"#VRML")
        || bytes.starts_with(b"#X3D")
        || bytes.starts_with(&[0x1f, 0x8b])
        || bytes.starts_with(&[0xef, 0xbb, 0xbf, b'#'])
        || bytes.starts_with(&[0xff, 0xfe])
        || bytes.starts_with(&[0xfe, 0xff]);
    if !(vrml_name || vrml_bytes) {
        return Err(OpenError::UnknownFormat {
            file: file.to_string(),
        });
    }
    let mut doc = crate::import::vrml::parse(bytes, file)?;
    if let Some(r) = resolver {
        doc.resolve(r);
    }
    let warnings = doc.warnings().iter().map(|w| w.to_string()).collect();
    if crate::import::vrml::is_face_model(&doc) {
        let kind = if doc.roots().any(|n| n.type_name() == "FaceKitModel") {
            ModelKind::FaceModel
        } else {
            ModelKind::Bifs
        };
        let model = crate::format::read_document(&doc, file)?;
        return Ok(Opened {
            model,
            kind,
            warnings,
        });
    }
    let model = crate::import::vrml::import_document(&doc, file)?;
    Ok(Opened {
        model,
        kind: ModelKind::PlainScene,
        warnings,
    })
}
