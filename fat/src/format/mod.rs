//! The facekit face model file: a VRML97 file whose neutral face any VRML97
//! browser shows, and whose FDP and Facial Animation Tables ride in PROTO
//! nodes that render nothing, holding standard Interpolator nodes.
//!
//! [`write()`] turns a [`crate::FaceModel`] into the file's text; [`read`]
//! reads it back (exactly: `read(write(m)) == m`), and also reads the MPEG-4
//! BIFS form of the same information ([`bifs`]). The format is specified in
//! `docs/face-model-format.md`. In short:
//!
//! - meshes are `DEF <name> Shape { ... IndexedFaceSet { ... } }`, transforms
//!   `DEF <name> Transform { ... children [...] }`, nested as in the model;
//! - `FaceKitModel { meshes [USE ...] transforms [USE ...] transformRoles [...]
//!   fapu [...] metadata [...] fdp FaceKitFDP { ... } }` lists them in model order;
//! - one `FaceKitFAT { fap 3 meshTables [...] transformTables [...] }` per FAT,
//!   each mesh table a `FaceKitMeshTable { target USE <mesh> vertices [...]
//!   interpolator CoordinateInterpolator { key [borders] keyValue [displacements] } }`,
//!   each transform table a `FaceKitTransformTable { target USE <transform>
//!   rotation OrientationInterpolator {...} translation PositionInterpolator {...}
//!   scale PositionInterpolator {...} }`.

pub mod bifs;
mod read;
mod write;

pub use read::{read, read_document};
pub use write::write;

use thiserror::Error;

/// Why a face model file could not be read.
#[derive(Debug, Error)]
pub enum FormatError {
    /// The file is not valid VRML (or could not be decoded); the parser's
    /// error carries file, line and column.
    #[error(transparent)]
    Parse(Box<vrml_parser::Error>),
    /// The VRML is valid but does not describe a face model as expected.
    #[error("{file}:{line}:{column}: {message}")]
    At {
        /// The file name the caller gave.
        file: String,
        /// 1-based line of the offending node or field.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What is wrong (including the cause's text, so the message reads
        /// whole on its own).
        message: String,
        /// The typed error behind the message, where there is one (a
        /// `ModelError` of the model the file describes, a `SlopeError` of a
        /// BIFS table, a feature point label that does not parse).
        #[source]
        cause: Option<Box<dyn std::error::Error + Send + Sync>>,
    },
}

impl FormatError {
    /// The file, line and column the error points at, when it has them.
    pub fn position(&self) -> Option<(&str, usize, usize)> {
        match self {
            FormatError::At {
                file, line, column, ..
            } => Some((file, *line, *column)),
            FormatError::Parse(e) => match e.as_ref() {
                vrml_parser::Error::Parse(p) => Some((&p.file, p.line, p.column)),
                vrml_parser::Error::Encoding {
                    file, line, column, ..
                } => Some((file, *line, *column)),
                _ => None,
            },
        }
    }
}

/// The format version this crate writes and reads.
pub const VERSION: i32 = 1;

/// The PROTO declarations every facekit face model file starts with. Their
/// bodies are an empty `Group`, so browsers render nothing for them.
pub const PROTOS: &str = r#"PROTO FaceKitModel [
  field SFInt32 version 1
  field SFString name ""
  field MFNode meshes []
  field MFString meshNames []
  field MFNode transforms []
  field MFString transformNames []
  field MFString transformRoles []
  field MFFloat fapu []
  field MFString metadata []
  field SFNode fdp NULL
] { Group {} }
PROTO FaceKitFDP [
  field MFString featurePoints []
  field MFInt32 mesh []
  field MFInt32 vertex []
  field MFString positionPoints []
  field MFVec3f positions []
] { Group {} }
PROTO FaceKitFAT [
  field SFInt32 fap 0
  field SFInt32 viseme 0
  field SFInt32 expression 0
  field MFNode meshTables []
  field MFNode transformTables []
] { Group {} }
PROTO FaceKitMeshTable [
  field SFNode target NULL
  field MFInt32 vertices []
  field SFNode interpolator NULL
] { Group {} }
PROTO FaceKitTransformTable [
  field SFNode target NULL
  field MFFloat key []
  field SFNode rotation NULL
  field SFNode translation NULL
  field SFNode scale NULL
] { Group {} }
PROTO FaceKitDeformation [
  field SFString kind ""
  field SFString name ""
  field SFNode target NULL
  field MFInt32 vertices []
  field MFVec3f displacements []
] { Group {} }
"#;

/// VRML97 reserved words, which cannot be DEF names.
const KEYWORDS: [&str; 14] = [
    "DEF",
    "EXTERNPROTO",
    "FALSE",
    "IS",
    "NULL",
    "PROTO",
    "ROUTE",
    "TO",
    "TRUE",
    "USE",
    "eventIn",
    "eventOut",
    "exposedField",
    "field",
];

/// Whether `s` is a VRML97 identifier (Annex A `Id`) that is not a keyword.
pub fn is_vrml_id(s: &str) -> bool {
    let bad_rest = |c: char| {
        matches!(
            c,
            '\0'..=' ' | '"' | '#' | '\'' | ',' | '.' | '[' | '\\' | ']' | '{' | '}' | '\u{7f}'
        )
    };
    let mut chars = s.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    if bad_rest(first) || first.is_ascii_digit() || first == '+' || first == '-' {
        return false;
    }
    chars.all(|c| !bad_rest(c)) && !KEYWORDS.contains(&s)
}

/// Whether `s` is an identifier every VRML97 reader accepts: ASCII letters,
/// digits, `_` and `-`, not starting with a digit or `-`, not a keyword.
/// The writer uses only these as DEF names; other names are kept in
/// `meshNames` / `transformNames`.
pub fn is_portable_id(s: &str) -> bool {
    s.bytes()
        .next()
        .is_some_and(|b| b.is_ascii_alphabetic() || b == b'_')
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        && !KEYWORDS.contains(&s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers() {
        for ok in ["skin", "_a", "left-eye", "a+b", "é", "x1"] {
            assert!(is_vrml_id(ok), "{ok}");
        }
        for bad in ["", "1a", "-a", "a.b", "a b", "USE", "a#", "a\"", "TRUE"] {
            assert!(!is_vrml_id(bad), "{bad}");
        }
    }
}
