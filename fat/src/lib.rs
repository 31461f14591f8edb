//! The MPEG-4 face model: FAP tables, FAPU, FDP, Facial Animation Tables (FATs),
//! the facekit face model file, and importers for faces made elsewhere.
//!
//! Principal types: [`FapFrame`] (one frame of Facial Animation Parameters) and
//! [`FaceModel`] (meshes, transforms, FDP, FAPU and FATs).
//!
//! This crate does no I/O beyond parsing what it is given, and has no clocks,
//! plugins or rendering, so it builds for `wasm32-unknown-unknown`.
//!
//! The standard's tables are in [`fap`] (the 68 FAPs, their groups and units),
//! [`feature_points`] (the 84 feature points), [`viseme`] and [`expression`].
//!
//! ```
//! use fat::fap::{self, FapuKind};
//! use fat::{FapFrame, Fapu};
//!
//! let open_jaw = fap::by_name("open_jaw").unwrap();
//! assert_eq!((open_jaw.number, open_jaw.unit), (3, Some(FapuKind::MNS)));
//! assert_eq!(open_jaw.feature_points[0].to_string(), "2.1");
//!
//! // One MNS is the mouth-nose separation over 1024.
//! let fapu = Fapu { irisd0: 0.1, es0: 0.6, ens0: 0.4, mns0: 0.3, mw0: 0.5 };
//! assert_eq!(fapu.unit(FapuKind::MNS), 0.3 / 1024.0);
//!
//! let mut frame = FapFrame::default();
//! frame.set(3, 512.0);
//! assert!(frame.validate().is_ok());
//! frame.set(3, 7441.0); // beyond 1860 steps of open_jaw's QP 4
//! assert!(frame.validate().is_err());
//! ```
//!
//! A face, one FAT, its evaluation ([`eval`]), and the facekit face model file
//! ([`mod@format`], a VRML97 file; `docs/face-model-format.md`):
//!
//! ```
//! use fat::{FaceAnimationTable, FaceModel, FatTarget, Mesh, MeshTable};
//! use glam::Vec3;
//!
//! let mut face = FaceModel::default();
//! face.meshes.push(Mesh {
//!     name: "skin".into(),
//!     positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
//!     triangles: vec![[0, 1, 2]],
//!     ..Mesh::default()
//! });
//! // open_jaw moves vertex 2 down 0.1 at FAP value 1024, linearly.
//! face.fats.push(FaceAnimationTable {
//!     target: FatTarget::LowLevel(3),
//!     meshes: vec![MeshTable {
//!         mesh: 0,
//!         borders: vec![0.0, 1024.0],
//!         vertices: vec![2],
//!         displacements: vec![Vec3::ZERO, Vec3::new(0.0, -0.1, 0.0)],
//!     }],
//!     transforms: vec![],
//! });
//! face.validate().unwrap();
//!
//! let table = &face.fats[0].meshes[0];
//! assert_eq!(table.displacement_at(0, 512.0), Vec3::new(0.0, -0.05, 0.0));
//! let mut positions = face.meshes[0].positions.clone();
//! table.accumulate(1024.0, 1.0, &mut positions);
//! assert_eq!(positions[2], Vec3::new(0.0, 0.9, 0.0));
//!
//! let text = fat::format::write(&face).unwrap();
//! assert!(text.starts_with("#VRML V2.0 utf8"));
//! assert_eq!(fat::format::read(&text, "face.wrl").unwrap(), face);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod eval;
pub mod fapu;
pub mod format;
pub mod import;
pub mod model;
pub mod open;
mod summary;
pub mod validate;

// The MPEG-4 vocabulary lives in its own dependency-free crate; the face
// model re-exports it so that `fat` alone is enough to build faces.
pub use mpeg4_fap::{expression, fap, feature_points, frame, viseme};

pub use eval::{Segment, SlopeError, TransformField, TransformValue};
pub use fap::{FapInfo, FapuKind};
pub use fapu::FapuError;
pub use model::{
    Deformation, FaceAnimationTable, FaceModel, Fapu, FatTarget, Fdp, FeaturePointBinding,
    Material, Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
pub use mpeg4_fap::{
    Expression, FAP_COUNT, FapFrame, FapMask, FapNumberError, FeaturePoint, FrameError, RangeCheck,
    Viseme,
};
pub use summary::{MeshSummary, ModelSummary};
pub use validate::{ModelError, TableKind, TableProblem, TableRef};
