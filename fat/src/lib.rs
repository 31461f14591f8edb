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

pub mod eval;
pub mod expression;
pub mod fap;
pub mod fapu;
pub mod feature_points;
pub mod format;
pub mod frame;
pub mod import;
pub mod model;
pub mod validate;
pub mod viseme;

pub use eval::{Segment, SlopeError, TransformField, TransformValue};
pub use fap::{FapInfo, FapuKind};
pub use fapu::FapuError;
pub use frame::{Expression, FAP_COUNT, FapFrame, FapMask, FrameError, RangeCheck, Viseme};
pub use model::{
    Deformation, FaceAnimationTable, FaceModel, Fapu, FatTarget, Fdp, FeaturePoint,
    FeaturePointBinding, Material, Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
pub use validate::{ModelError, TableKind, TableProblem, TableRef};
