//! Why a face could not be cloned.

use std::fmt;

use fat::{FapuError, FeaturePoint, ModelError};
use thiserror::Error;

/// Which of the two faces an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// The face whose motion is copied.
    Source,
    /// The face that receives it.
    Target,
}

impl fmt::Display for Which {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Which::Source => "source",
            Which::Target => "target",
        })
    }
}

fn list(points: &[FeaturePoint]) -> String {
    points
        .iter()
        .map(|p| p.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why [`crate::clone_face`] failed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum CloneError {
    /// A face lacks feature points that the normalisation and alignment
    /// need (a face without an FDP lacks them all).
    #[error(
        "the {which} face {name:?} lacks feature point{s} {points}: give it an FDP with them (fat_cloning::suggest_fdp proposes one from the geometry)",
        s = if missing.len() == 1 { "" } else { "s" },
        points = list(missing)
    )]
    MissingFeaturePoints {
        /// Which face.
        which: Which,
        /// The face's name.
        name: String,
        /// The feature points it lacks, in order.
        missing: Vec<FeaturePoint>,
    },
    /// A feature point is bound to a vertex the face does not have.
    #[error(
        "the {which} face's feature point {point} is bound to vertex {vertex} of mesh {mesh}, which does not exist"
    )]
    BadBinding {
        /// Which face.
        which: Which,
        /// The feature point.
        point: FeaturePoint,
        /// Its mesh index.
        mesh: usize,
        /// Its vertex index.
        vertex: u32,
    },
    /// The FAPU of a face cannot be measured.
    #[error("the {which} face's FAPU: {source}")]
    Fapu {
        /// Which face.
        which: Which,
        /// What fat says.
        source: FapuError,
    },
    /// A face's feature points do not make a face the method can align
    /// (the nose behind the eyes, everything on one spot).
    #[error("the {which} face cannot be aligned: {what}")]
    Degenerate {
        /// Which face.
        which: Which,
        /// What is wrong.
        what: String,
    },
    /// The source face has no vertex to take motion from.
    #[error("the source face has no skin vertex to take motion from")]
    NoSourceSurface,
    /// spade refused a point of the alignment space (a NaN or an infinite
    /// coordinate).
    #[error("the {which} face's alignment space: {what}")]
    Triangulation {
        /// Which face.
        which: Which,
        /// spade's message.
        what: String,
    },
    /// The cloned model does not validate (a bug: the tables are built to be valid).
    #[error("the cloned model is not valid: {0}")]
    Invalid(#[source] ModelError),
}
