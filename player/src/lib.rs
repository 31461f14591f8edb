//! The MPEG-4 Facial Animation player: it applies FAP streams to faces.
//!
//! Principal types:
//! - [`Engine`], built once from a [`fat::FaceModel`]: it flattens the
//!   model's Facial Animation Tables and evaluates a [`FapState`] into a
//!   [`DeformedFace`] (per mesh deformed positions and normals, per
//!   transform its world matrix).
//! - [`FapState`], the FAP values in force at one instant; `apply` a
//!   [`fat::FapFrame`] to it, `lerp` two of them.
//! - [`Timeline`], which pulls frames from a [`fap_source::FapSource`] and
//!   gives [`OutputFrame`]s at an output frame rate.
//!
//! # The blending rule
//! For every vertex `V` of a mesh, with neutral position `V0`:
//!
//! ```text
//! V = V0 + L + H
//! L = sum over low-level FAPs f (3..=68) of  D_f(value_f)
//! Vis = sum over visemes v (1..=14)     of  D_v(63 * w_v)
//! Exp = sum over expressions e (1..=6)  of  D_e(63 * i_e)
//! H = (Vis + Exp) / 2   when a viseme and an expression are both active,
//!     Vis or Exp        when only one of them is, 0 when neither.
//! ```
//!
//! `D_t(x)` is target `t`'s FAT displacement of `V` at variable `x` (linear
//! between interval borders, zero at 0, the outermost slope beyond; several
//! tables for one target add up). `w_v` is the viseme weight from FAP 1:
//! `blend/63` for `select1` plus `1 - blend/63` for `select2`; `i_e` is
//! `intensity/63` of each of FAP 2's two expressions. A viseme (expression)
//! is *active* when some viseme 1..=14 (expression 1..=6) has a non-zero
//! weight (intensity). Averaging the two high-level movements is the rule of
//! Pandzic's web player (Web3D 2002): a viseme and an expression on the same
//! mouth would otherwise add up to twice the movement. The low-level FAPs
//! add on top, unscaled, so a stream can refine a viseme with FAPs.
//!
//! The `viseme_def`, `expression_def` and `init_face` bits are not
//! interpreted: the model's FATs define what visemes and expressions do.
//!
//! The same rule holds for transforms: the tables of a transform add their
//! rotation vectors (axis x angle, as `fat::eval` evaluates them, so their
//! order does not matter), add their translation offsets and multiply their
//! scale factors; each high-level contribution is halved (rotation vector,
//! offset, scale - 1) when both kinds are active.
//!
//! # Transforms
//! A transform's local matrix is VRML's `T * C * R * S * -C` with the FAT
//! contributions inserted: `(T + dT) * C * (dR * R) * (S * dS) * -C`, so
//! rotations turn about the transform's pivot (`center`); `dR` is the
//! standard eyeball rotation (below) times the tables' rotation. Where the model
//! has no FAT for a FAP, the standard motion applies:
//! - eyeballs (roles `LeftEye` / `RightEye`): yaw (FAP 23/24, positive to
//!   the face's left, about +y), pitch (25/26, positive down, about +x) in
//!   AU = 1e-5 rad about the eye's pivot, thrust (27/28, forward +z) in ES;
//! - the head: FAPs 48 (pitch, positive down, about +x), 49 (yaw, positive
//!   left, about +y), 50 (roll, positive right, about +z), in AU, composed
//!   as `yaw * pitch * roll` about feature point 7.1. It turns the `Head`
//!   transform, or when the model has none, every root mesh and transform.
//!   When the FDP has no 7.1 the pivot is estimated at the bottom centre of
//!   the meshes' bounding box.
//!
//! # Normals
//! Recomputed every frame from the deformed positions: each vertex's normal
//! is the normalised sum of the (area-weighted) normals of its triangles.
//!
//! # Determinism
//! The same model and state give the same bits: every sum runs in a fixed
//! order (tables in model order, triangles around a vertex in ascending
//! order), no hash-map order is involved, and the rayon path (feature
//! `parallel`, on by default) cuts the work at the same places as the
//! single-threaded one, with no reduction across threads.
//!
//! # Example
//! ```
//! use fat::{FaceAnimationTable, FaceModel, FapFrame, FatTarget, Mesh, MeshTable};
//! use glam::Vec3;
//! use player::{Engine, FapState};
//!
//! // One triangle; FAP 3 (open_jaw) moves vertex 0 down 0.001 per unit.
//! let model = FaceModel {
//!     meshes: vec![Mesh {
//!         positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
//!         triangles: vec![[0, 1, 2]],
//!         ..Default::default()
//!     }],
//!     fats: vec![FaceAnimationTable {
//!         target: FatTarget::LowLevel(3),
//!         meshes: vec![MeshTable {
//!             mesh: 0,
//!             borders: vec![0.0, 1000.0],
//!             vertices: vec![0],
//!             displacements: vec![Vec3::ZERO, Vec3::new(0.0, -1.0, 0.0)],
//!         }],
//!         transforms: vec![],
//!     }],
//!     ..Default::default()
//! };
//! let engine = Engine::new(&model)?;
//! let mut frame = FapFrame::default();
//! frame.set(3, 500.0);
//! let mut state = FapState::default();
//! state.apply(&frame);
//! let mut out = engine.new_output();
//! engine.evaluate(&state, &mut out);
//! assert_eq!(out.meshes[0].positions[0], Vec3::new(0.0, -0.5, 0.0));
//! # Ok::<(), player::EngineError>(())
//! ```

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod engine;
mod recording;
mod state;
mod timeline;

pub use engine::{AU, DeformedFace, DeformedMesh, Engine, EngineError, TableInput, Threads};
pub use recording::{NotAfter, RecordLimits, Recording, Sample};
pub use state::{EXPRESSION_COUNT, FapState, VISEME_COUNT};
pub use timeline::{OutputFrame, Step, Timeline, TimelineError};
