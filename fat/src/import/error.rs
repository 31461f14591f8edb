//! The error every importer returns: where in which file, and what was wrong.

use std::fmt;

use thiserror::Error;

/// Where an import error is: the file name the caller gave, and the 1-based
/// line and column when the format has them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file name as the caller gave it.
    pub file: String,
    /// 1-based line; `None` when the error is about the file as a whole.
    pub line: Option<usize>,
    /// 1-based column in characters; `None` when it does not apply.
    pub column: Option<usize>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        Ok(())
    }
}

/// What was wrong with the input.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ImportErrorKind {
    /// The file ended where more was required.
    #[error("unexpected end of file: expected {expected}")]
    UnexpectedEof {
        /// What was required.
        expected: String,
    },
    /// Something else was found where `expected` was required.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What was required.
        expected: String,
        /// What the input had instead.
        found: String,
    },
    /// An index (vertex, texture coordinate ...) points past the end of what it indexes.
    #[error("{what} {index} is out of range: there are {count}")]
    IndexOutOfRange {
        /// What kind of index (`vertex`, `texture coordinate`, ...).
        what: &'static str,
        /// The index as written in the file.
        index: i64,
        /// How many there are to index.
        count: usize,
    },
    /// A section came in the wrong place (usually: a count that was too large
    /// ran into the next section).
    #[error("{0}")]
    Structure(String),
    /// Inconsistent data between parts of a file or between files.
    #[error("{0}")]
    Inconsistent(String),
    /// The file is well-formed but its content is not something the importer
    /// can turn into a face model.
    #[error("{0}")]
    Unsupported(String),
    /// The XML layer rejected the file.
    #[error("malformed XML: {0}")]
    Xml(String),
    /// A feature point label that names no point (`2.99`, `99.99`); the
    /// message gives the valid range.
    #[error("{0}")]
    UnknownFeaturePoint(crate::feature_points::UnknownFeaturePoint),
}

/// An importer's error: [`Location`] and [`ImportErrorKind`].
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{location}: {kind}")]
pub struct ImportError {
    /// Where the error is.
    pub location: Location,
    /// What was wrong.
    pub kind: ImportErrorKind,
}

impl ImportError {
    /// An error at `line` (1-based) and optional `column` of `file`.
    pub fn at(file: &str, line: usize, column: Option<usize>, kind: ImportErrorKind) -> Self {
        ImportError {
            location: Location {
                file: file.to_owned(),
                line: Some(line),
                column,
            },
            kind,
        }
    }

    /// An error about `file` as a whole.
    pub fn in_file(file: &str, kind: ImportErrorKind) -> Self {
        ImportError {
            location: Location {
                file: file.to_owned(),
                line: None,
                column: None,
            },
            kind,
        }
    }

    /// The 1-based line, when the error has one.
    pub fn line(&self) -> Option<usize> {
        self.location.line
    }

    /// The 1-based column, when the error has one.
    pub fn column(&self) -> Option<usize> {
        self.location.column
    }
}
