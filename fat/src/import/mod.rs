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
//! - [`obj`]: Wavefront OBJ meshes (through `tobj`).
//! - [`visage_fdp`]: OBJ meshes with a visage-style text FDP.
//! - [`xface_fdp`]: OBJ meshes with an Xface XML FDP, its regions of influence
//!   turned into FATs.
//! - [`morphfaces`]: the Wild Magic MorphFaces morph-target set, as viseme,
//!   expression and head-rotation tables.
//! - [`vrml`]: plain VRML97 scenes (Shapes with IndexedFaceSets, transforms
//!   applied, CoordinateInterpolators kept as deformations), for `.wrl`
//!   files that are not facekit face models.
//!
//! Every importer makes its meshes' triangle winding agree across shared
//! edges ([`mesh_fix`]): a triangle wound against its neighbours makes the
//! vertex normals cancel and shades dark. CANDIDE-3 faces its mask toward
//! +z; the others keep the side their file's normals (or most of its
//! triangles) give. What was flipped is noted in the metadata (`winding`,
//! `candide3.winding`).
//!
//! ```
//! use fat::import::{ImportErrorKind, obj};
//!
//! let model = obj::import(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "tri.obj", &[]).unwrap();
//! assert_eq!(model.meshes[0].triangles, [[0, 1, 2]]);
//!
//! let err = obj::import(b"v 0 0 0\nf 1 2 3\n", "bad.obj", &[]).unwrap_err();
//! assert_eq!(err.to_string(), "bad.obj:2:5: vertex 2 is out of range: there are 1");
//! assert!(matches!(err.kind, ImportErrorKind::IndexOutOfRange { .. }));
//! ```
//!
//! The text importers read UTF-8 or ISO-8859-1 ([`decode_latin1_or_utf8`]).

pub mod candide3;
mod error;
pub mod mesh_fix;
pub mod morphfaces;
pub mod obj;
mod text;
pub mod triangulate;
pub mod visage_fdp;
pub mod vrml;
pub mod xface_fdp;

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

/// A file name without its folders and extension, as a default model name.
fn file_stem(file: &str) -> String {
    let base = file.rsplit(['/', '\\']).next().unwrap_or(file);
    base.rsplit_once('.').map_or(base, |(s, _)| s).to_owned()
}
