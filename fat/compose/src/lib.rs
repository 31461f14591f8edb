//! The Morph Target Compositor: a neutral face and any subset of the 86
//! MPEG-4 targets (66 low-level FAPs, 14 visemes, 6 expressions), each shown
//! by a separate OBJ or VRML97 file, composed into one [`fat::FaceModel`]
//! with Facial Animation Tables; and [`morph_sets`], FAT deformations baked
//! into the ARKit and Oculus morph-target sets engines expect.
//!
//! Principal items: [`compose()`] (neutral + [`Target`]s -> [`Composed`]),
//! [`names`] (the naming convention: `open_jaw@512.obj`, `viseme_aa.wrl`,
//! `joy.obj`), [`manifest`] (a TOML file -> target table for files named
//! otherwise), [`read_shape`] (a target file's bytes through `fat`'s
//! importers), [`ComposeError`] (every error names its file).
//!
//! Like `fat`, this crate does no I/O: it takes models already parsed, or
//! bytes and the file's name; `facekit compose` reads the files
//! (`docs/compose.md`).
//!
//! **What a FAT is made of.** The files of one target, sorted by the value
//! they show, give the interval borders (with 0, the neutral face); the
//! displacement of a vertex at a border is the file's position minus the
//! neutral's, so the table is exact at every shown value and linear between
//! them (and beyond the outermost, by its slope). A vertex is stored only
//! when it moves farther than [`Options::epsilon`] times the neutral face's
//! size in some file of the target. Transforms are matched by name (a plain
//! VRML97 neutral face gets its Transforms back from [`restore_transforms`]): a
//! target that is a facekit face model file, or a VRML97 scene with a
//! `DEF`'d `Transform` of the name of one of the neutral face's transforms
//! (eyes, jaw, teeth, tongue, head), gives that transform a table of
//! rotations, translations and scales. An OBJ has no transforms: an eye
//! turned in an OBJ becomes vertex motion of the eye's mesh (exact at the
//! shown values, a chord of the arc between them).
//!
//! ```
//! use fat::{FaceModel, FatTarget, Mesh};
//! use fat_compose::{Options, Target, compose, names, read_shape};
//! use glam::Vec3;
//!
//! let neutral = FaceModel {
//!     meshes: vec![Mesh {
//!         name: "skin".into(),
//!         positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
//!         triangles: vec![[0, 1, 2]],
//!         ..Mesh::default()
//!     }],
//!     ..FaceModel::default()
//! };
//! // The jaw open by 512 MNS: vertex 2 (0-based) drops by 0.25.
//! let file = "open_jaw@512.obj";
//! let obj = b"v 0 0 0\nv 1 0 0\nv 0 0.75 0\nf 1 2 3\n";
//! let target = Target {
//!     spec: names::target_from_file_name(file)?,
//!     shape: read_shape(obj, file)?,
//! };
//! let composed = compose(&neutral, &[target], &Options::default())?;
//! let fat = &composed.model.fats[0];
//! assert_eq!(fat.target, FatTarget::LowLevel(3));
//! let table = &fat.meshes[0];
//! assert_eq!((table.borders.as_slice(), table.vertices.as_slice()), (&[0.0, 512.0][..], &[2][..]));
//! assert_eq!(table.displacement_at(0, 256.0), Vec3::new(0.0, -0.125, 0.0));
//!
//! // A target that moves nothing is an error naming the file.
//! let same = Target {
//!     spec: names::target_from_file_name("joy.obj")?,
//!     shape: read_shape(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "joy.obj")?,
//! };
//! let err = compose(&neutral, &[same], &Options::default()).unwrap_err();
//! assert!(err.to_string().starts_with("joy.obj: the target moves nothing"));
//! # Ok::<(), fat_compose::ComposeError>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod compose;
mod error;
pub mod manifest;
pub mod morph_sets;
pub mod names;
pub mod neutral;
mod shape;

pub use compose::{
    Composed, DEFAULT_EPSILON, Options, TRANSFORM_EPSILON, Target, TargetReport, compose,
};
pub use error::ComposeError;
pub use names::{TargetSpec, target_from_file_name};
pub use neutral::restore_transforms;
pub use shape::{TargetShape, read_shape};
