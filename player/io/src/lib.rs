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

use std::path::PathBuf;

pub use images::{Warning, read_images};
pub use model::{OpenedModel, open_model};
pub use output::{FrameDir, extension, write_atomically, write_model};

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
    Model(#[from] fat::open::OpenError),
    /// An imported file is malformed (the cause says file:line:column).
    #[error(transparent)]
    Import(#[from] fat::import::ImportError),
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
        source: fat::ModelError,
    },
    /// The model cannot be played (it is invalid).
    #[error("{name}: cannot be played")]
    Engine {
        /// The model's name.
        name: String,
        /// Why.
        #[source]
        source: player::EngineError,
    },
    /// The GLB could not be made.
    #[error(transparent)]
    Gltf(#[from] facekit_gltf::GltfError),
    /// The output's name says no format [`write_model`] writes.
    #[error("{}: write a .glb, a .wrl or a .wrl.gz", path.display())]
    UnknownOutput {
        /// The output.
        path: PathBuf,
    },
}

impl Error {
    /// Whether an input is missing or cannot be opened (rather than
    /// malformed): the `facekit` command's exit code 4.
    pub fn is_missing_input(&self) -> bool {
        matches!(self, Error::Read { .. })
    }

    /// Whether an input is malformed (its message says where): exit code 3.
    pub fn is_malformed_input(&self) -> bool {
        matches!(
            self,
            Error::Model(fat::open::OpenError::FaceModel(_) | fat::open::OpenError::Import(_))
                | Error::Import(_)
                | Error::FaceModel { .. }
                | Error::Engine { .. }
        )
    }

    /// Whether the request itself is wrong (an unknown input or output
    /// format, a missing FDP): exit code 2.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Error::Model(fat::open::OpenError::UnknownFormat { .. })
                | Error::Usage(_)
                | Error::UnknownOutput { .. }
        )
    }
}

/// Reads a whole input file.
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })
}
