//! Facial Motion Cloning: every Facial Animation Table (FAT) of one MPEG-4
//! face copied onto another face, given both faces' feature points (FDP).
//!
//! The method is Pandzic's (Web3D 2002, `docs/cloning.md`):
//! 1. **Normalised facial space**: positions are measured in the face's FAPU
//!    about its nose tip, and motion in the FAPU of its region (the units of
//!    the nearest feature points, blended), so a motion of a given size
//!    means the same on every face.
//! 2. **Facial motion** is the source's vertex displacement in that space.
//! 3. **Alignment space**: a cylindrical projection about the vertical
//!    axis, angle 0 at the nose tip, the axis behind the chin and the neck
//!    and the angle scaled so that the mouth spans [`MOUTH_ANGLE`] on every
//!    face.
//! 4. **Final alignment**: the target's feature points are moved onto the
//!    source's, every other vertex pulled along by the three feature points
//!    around it (barycentric).
//! 5. **Motion transfer**: each target vertex interpolates the motion of the
//!    three source vertices around it in a constrained Delaunay
//!    triangulation ([`spade`]) whose constraint edges run along the lip
//!    contact line and the eyelid openings, so upper and lower lips (and
//!    lids) never borrow each other's motion. Where the source is much
//!    coarser than the target, the weights are smoothed over the target's
//!    own mesh, so the bends of the linear interpolation along the source's
//!    edges do not show as creases (never across the lips or lids; the
//!    feature points keep their motion).
//! 6. **De-normalisation** in the target's own region FAPU.
//!
//! Eyes, teeth and tongue: meshes under eye, teeth, jaw or tongue
//! transforms take motion from the same kind of source mesh; transform
//! tables (eye rotations, jaw) are carried over to the target's transform
//! of the same role, translations scaled by the region FAPU at the pivots.
//!
//! Principal items: [`clone_face`] -> [`Cloned`] (the model and a
//! [`CloneReport`]), [`CloneError`] (a face lacking feature points names
//! them), [`suggest_fdp`] (feature points proposed from geometry for a
//! person to check), [`fdp_text`] (an FDP as a visage text `.fdp`) and
//! [`apply_visage_fdp`], and [`measure`] (the accuracy measurement on a
//! remeshed, stretched copy of a face, and how smooth cloned motion is).
//!
//! ```
//! let demo = facekit_demo::face();
//! // Onto a copy of itself, twice as large: every table comes along.
//! let mut big = demo.clone();
//! big.fats.clear();
//! fat_cloning::measure::stretch(&mut big, glam::Vec3::splat(2.0));
//! let cloned = fat_cloning::clone_face(&demo, &big)?;
//! assert_eq!(cloned.model.fats.len(), demo.fats.len());
//! cloned.model.validate()?;
//!
//! // A face without feature points is refused with the points it lacks.
//! let mut bare = demo.clone();
//! bare.fdp.points.clear();
//! let err = fat_cloning::clone_face(&demo, &bare).unwrap_err();
//! assert!(err.to_string().contains("9.3"), "{err}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod clone;
mod error;
pub mod fdp_file;
pub mod measure;
mod smooth;
mod space;
mod suggest;
mod surface;
mod tri;

pub use clone::{CloneOptions, CloneReport, Cloned, clone_face, clone_face_with};
pub use error::{CloneError, Which};
pub use fdp_file::{apply_visage_fdp, fdp_text};
pub use space::{Layer, MOUTH_ANGLE, mesh_layers};
pub use suggest::{SuggestError, Suggestion, suggest_fdp};

/// The feature points every face needs for cloning (besides the two lids
/// of one eye, 3.1 and 3.3 or 3.2 and 3.4): the FAPU's, the nose tip and
/// the mouth corners.
pub const REQUIRED_POINTS: [fat::FeaturePoint; 7] = {
    let r = space::REQUIRED;
    [
        fat::FeaturePoint::new(r[0].0, r[0].1),
        fat::FeaturePoint::new(r[1].0, r[1].1),
        fat::FeaturePoint::new(r[2].0, r[2].1),
        fat::FeaturePoint::new(r[3].0, r[3].1),
        fat::FeaturePoint::new(r[4].0, r[4].1),
        fat::FeaturePoint::new(r[5].0, r[5].1),
        fat::FeaturePoint::new(r[6].0, r[6].1),
    ]
};
