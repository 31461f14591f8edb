//! facekit's files: everything that touches the file system, so that the
//! libraries below it (`fat`, `player`, the renderer and the GLB writer) only
//! ever see bytes and the `facekit` command only parses arguments.
//!
//! - [`open_model`]: any model file facekit reads (a facekit face model
//!   file, an MPEG-4 BIFS face, a CANDIDE-3 `.wfm`, a plain VRML97 scene),
//!   parsed once, with the texture files its materials name read from beside
//!   it and converted where a GLB needs it ([`read_images`]).
//! - [`import`]: the importers that read several files (OBJ with its `.mtl`
//!   files and an FDP, a MorphFaces folder).
//! - [`write_atomically`], [`FrameDir`], [`write_model`]: outputs written
//!   whole or not at all (a temporary file or folder beside the target,
//!   renamed over it only when complete).
//!
//! ```no_run
//! let opened = facekit_io::open_model("face.wrl".as_ref())?;
//! println!("{}: {}", opened.label, opened.kind.describe());
//! println!("{}", opened.model.summary());
//! facekit_io::write_model(&opened.model, &opened.images, "face.glb".as_ref())?;
//! # Ok::<(), facekit_io::Error>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod images;
pub mod import;
mod model;
mod output;
mod paths;
pub mod resolve;
pub mod video;

use std::path::PathBuf;

pub use images::{Warning, read_images};
pub use model::{OpenedModel, open_model, open_model_allowing};
pub use output::{
    FrameDir, ScratchDir, create_parents, extension, refuse_input_as_output,
    remove_unfinished_outputs, write_atomically, write_atomically_with, write_model,
};
pub use paths::{DEFAULT_MAX_URL_BYTES, ReadPolicy, UrlRefusal, read_regular_file};

/// Why reading or writing a file failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file could not be read (missing, unreadable, not a file).
    #[error("cannot read {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The model file is not one facekit reads, or is malformed (the cause
    /// says file:line:column).
    #[error(transparent)]
    Model(Box<fat::open::OpenError>),
    /// An imported file is malformed (the cause says file:line:column).
    #[error(transparent)]
    Import(Box<fat::import::ImportError>),
    /// The import needs other inputs (e.g. one OBJ file without an FDP).
    #[error("{0}")]
    Usage(String),
    /// An output could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The model cannot be written as a face model file (it is invalid).
    #[error("{name}: cannot be written as a face model file")]
    FaceModel {
        /// The model's name.
        name: String,
        /// Why.
        #[source]
        source: Box<fat::ModelError>,
    },
    /// The model cannot be played (it is invalid).
    #[error("{name}: cannot be played")]
    Engine {
        /// The model's name.
        name: String,
        /// Why.
        #[source]
        source: Box<player::EngineError>,
    },
    /// The GLB could not be made.
    #[error(transparent)]
    Gltf(Box<facekit_gltf::GltfError>),
    /// The output's folder does not exist (and was not to be made).
    #[error("cannot write {}: the folder {} does not exist (--parents creates it)", path.display(), folder.display())]
    NoFolder {
        /// The output.
        path: PathBuf,
        /// Its missing folder.
        folder: PathBuf,
    },
    /// The output is one of the inputs (the same file, however spelled).
    #[error("{}: the output is the input {}; write to another file", output.display(), input.display())]
    OutputIsInput {
        /// The output as given.
        output: PathBuf,
        /// The input it is.
        input: PathBuf,
    },
    /// The output's name says no format [`write_model`] writes.
    #[error("{}: write a .glb, a .wrl or a .wrl.gz", path.display())]
    UnknownOutput {
        /// The output.
        path: PathBuf,
    },
}

// The parsers' errors are large (file names, positions, messages); boxed,
// they keep every `Result` of this crate small.
impl From<fat::open::OpenError> for Error {
    fn from(e: fat::open::OpenError) -> Error {
        Error::Model(Box::new(e))
    }
}

impl From<fat::import::ImportError> for Error {
    fn from(e: fat::import::ImportError) -> Error {
        Error::Import(Box::new(e))
    }
}

impl From<facekit_gltf::GltfError> for Error {
    fn from(e: facekit_gltf::GltfError) -> Error {
        Error::Gltf(Box::new(e))
    }
}

impl Error {
    /// Whether an input is missing or cannot be opened (rather than
    /// malformed): the `facekit` command's exit code 4.
    pub fn is_missing_input(&self) -> bool {
        matches!(self, Error::Read { .. })
    }

    /// Whether an input is malformed (its message says where): exit code 3.
    pub fn is_malformed_input(&self) -> bool {
        match self {
            Error::Model(e) => !matches!(**e, fat::open::OpenError::UnknownFormat { .. }),
            Error::Import(_) | Error::FaceModel { .. } | Error::Engine { .. } => true,
            _ => false,
        }
    }

    /// Whether the request itself is wrong (an unknown input or output
    /// format, a missing FDP): exit code 2.
    pub fn is_usage(&self) -> bool {
        matches!(self, Error::Model(e) if matches!(**e, fat::open::OpenError::UnknownFormat { .. }))
            || matches!(
                self,
                Error::Usage(_)
                    | Error::UnknownOutput { .. }
                    | Error::OutputIsInput { .. }
                    | Error::NoFolder { .. }
            )
    }
}

/// The largest input file read whole (a model, an OBJ, an FDP): the VRML
/// parser's own input limit.
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// Reads a whole input file the user named: a regular file (not a device or
/// a pipe that never ends) of at most [`MAX_INPUT_BYTES`].
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>, Error> {
    read_regular_file(path, MAX_INPUT_BYTES).map_err(|e| match e {
        UrlRefusal::Unreadable { path, source } => Error::Read { path, source },
        other => Error::Read {
            path: path.to_owned(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, other.to_string()),
        },
    })
}
