//! Importers for faces made elsewhere.
//!
//! Each importer takes the bytes (or text) of a file and the file's name, which
//! it uses only in error messages: `fat` does no I/O, the caller reads files.
//! Bad input gives an [`ImportError`] with the file, the line (and column where
//! the format has them) and what was expected; no importer panics on any input.
//!
//! - [`candide3`]: CANDIDE-3 `.wfm` files (Ahlberg 2001), with the FAP units as
//!   FATs, the action and shape units kept as [`Deformation`](crate::Deformation)s
//!   and the FDP from the report's vertex tables.
//!
//! The text importers read UTF-8 or ISO-8859-1 ([`decode_latin1_or_utf8`]).

pub mod candide3;
mod error;
mod text;

pub use error::{ImportError, ImportErrorKind, Location};
pub use text::decode_latin1_or_utf8;

/// The last step of every importer: the model must pass
/// [`FaceModel::validate`](crate::FaceModel::validate); an importer bug or an
/// inconsistency it did not catch becomes an error naming the file, not a
/// model that fails later.
fn checked(model: crate::FaceModel, file: &str) -> Result<crate::FaceModel, ImportError> {
    model
        .validate()
        .map_err(|e| ImportError::in_file(file, ImportErrorKind::Inconsistent(e.to_string())))?;
    Ok(model)
}
