//! What can go wrong composing a face; every error names the file it is about.

use fat::FatTarget;
use thiserror::Error;

/// Why a face could not be composed.
#[derive(Debug, Error)]
pub enum ComposeError {
    /// A target's file name (or a manifest entry) names no FAP, viseme or
    /// expression.
    #[error("{file}: `{name}` is not a target: {hint}")]
    UnknownTarget {
        /// The file (or the manifest, for a manifest entry).
        file: String,
        /// The name as written.
        name: String,
        /// What was expected, with the nearest names ("did you mean ...").
        hint: String,
    },
    /// The value after `@` (or in the manifest) is not a number.
    #[error("{file}: `{text}` is not a FAP value (a number such as 512 or -300)")]
    BadValue {
        /// The file (or the manifest).
        file: String,
        /// The text that should have been a number.
        text: String,
    },
    /// A value the target cannot show: 0 (the neutral face), a negative
    /// value of a unidirectional FAP, a viseme weight or expression
    /// intensity outside 0..=63, or a value so close to another file's that
    /// the two would make a degenerate interval.
    #[error("{file}: {target_name} at {value}: {why}")]
    BadTargetValue {
        /// The file.
        file: String,
        /// The target's name (`open_jaw`, `viseme_aa`, `joy`).
        target_name: String,
        /// The value it was given.
        value: f32,
        /// Why it cannot be.
        why: String,
    },
    /// The manifest is not valid TOML, or not of the manifest's shape.
    #[error("{file}: {message}")]
    Manifest {
        /// The manifest file.
        file: String,
        /// What was wrong (with the line and column TOML gives).
        message: String,
    },
    /// A target file could not be read by fat's importers.
    #[error(transparent)]
    Import(#[from] Box<fat::import::ImportError>),
    /// A target face model file (facekit or BIFS) is malformed.
    #[error(transparent)]
    Format(#[from] Box<fat::format::FormatError>),
    /// A target file is neither OBJ nor VRML97 by its name.
    #[error("{file}: a target is a .obj or a .wrl / .wrl.gz / .x3dv file")]
    UnknownFormat {
        /// The file.
        file: String,
    },
    /// The target has a different number of meshes than the neutral face.
    #[error("{file}: {found} meshes, the neutral face has {expected}")]
    MeshCountMismatch {
        /// The target file.
        file: String,
        /// The neutral's mesh count.
        expected: usize,
        /// The target's.
        found: usize,
    },
    /// A mesh of the target has a different number of vertices.
    #[error(
        "{file}: mesh {mesh} (`{name}`) has {found} vertices, the neutral face's has {expected}"
    )]
    VertexCountMismatch {
        /// The target file.
        file: String,
        /// Index of the mesh.
        mesh: usize,
        /// The neutral mesh's name.
        name: String,
        /// The neutral's vertex count.
        expected: usize,
        /// The target's.
        found: usize,
    },
    /// A mesh of the target joins its vertices into other faces.
    #[error(
        "{file}: mesh {mesh} (`{name}`): {detail}; a target must have the neutral face's topology"
    )]
    TopologyMismatch {
        /// The target file.
        file: String,
        /// Index of the mesh.
        mesh: usize,
        /// The neutral mesh's name.
        name: String,
        /// The first difference found.
        detail: String,
    },
    /// The target moves no vertex by more than the epsilon and no transform.
    #[error(
        "{file}: the target moves nothing (no vertex farther than {epsilon} model units from the neutral face, no transform); is it the neutral face?"
    )]
    MovesNothing {
        /// The target file.
        file: String,
        /// The absolute threshold used.
        epsilon: f32,
    },
    /// Two files show the same target at the same value.
    #[error("{file}: shows {target:?} at {value}, as {other} does already")]
    DuplicateValue {
        /// The second file.
        file: String,
        /// The target.
        target: FatTarget,
        /// The value both show.
        value: f32,
        /// The first file.
        other: String,
    },
    /// The neutral face itself is not a valid model.
    #[error("the neutral face: {0}")]
    Neutral(fat::ModelError),
    /// The composed model failed validation (a compositor bug or an
    /// inconsistency a file brought in).
    #[error("the composed face: {0}")]
    Composed(fat::ModelError),
}

impl From<fat::import::ImportError> for ComposeError {
    fn from(e: fat::import::ImportError) -> Self {
        ComposeError::Import(Box::new(e))
    }
}

impl From<fat::format::FormatError> for ComposeError {
    fn from(e: fat::format::FormatError) -> Self {
        ComposeError::Format(Box::new(e))
    }
}

impl ComposeError {
    /// Whether the error is about what a file holds (malformed or not a
    /// valid target) rather than about names and values the user gave.
    pub fn is_malformed_input(&self) -> bool {
        !matches!(
            self,
            ComposeError::UnknownTarget { .. }
                | ComposeError::BadValue { .. }
                | ComposeError::BadTargetValue { .. }
                | ComposeError::UnknownFormat { .. }
                | ComposeError::DuplicateValue { .. }
        )
    }
}
