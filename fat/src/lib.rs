//! The MPEG-4 face model: FAP tables, FAPU, FDP, Facial Animation Tables (FATs),
//! the facekit face model file, and importers for faces made elsewhere.
//!
//! Principal types: [`FapFrame`] (one frame of Facial Animation Parameters) and
//! [`FaceModel`] (meshes, transforms, FDP, FAPU and FATs).
//!
//! This crate does no I/O beyond parsing what it is given, and has no clocks,
//! plugins or rendering, so it builds for `wasm32-unknown-unknown`.

pub mod frame;
pub mod model;

pub use frame::{Expression, FapFrame, FapMask, Viseme, FAP_COUNT};
pub use model::{
    Deformation, FaceAnimationTable, FaceModel, FatTarget, Fapu, Fdp, FeaturePoint, FeaturePointBinding,
    Material, Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
