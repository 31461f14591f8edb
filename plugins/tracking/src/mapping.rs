//! What the mapping files share: their errors, with file:line:column, and
//! the position of a byte offset in a text.

use std::path::Path;

/// A mapping file (ARKit TOML, OpenFace AU TOML, Greta XML) that cannot be
/// used. Each variant says where: the file's name as given, and the line
/// and column (1-based, columns in characters) of the offending text.
#[derive(Debug, thiserror::Error)]
pub enum MappingError {
    /// The text is not valid TOML or XML, or a key has the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The mapping's name (a path, or `<default arkit.toml>`).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// The text parses but says something that cannot be: a blendshape or
    /// action unit with no such name, a FAP outside 3..=68, a value that is
    /// not a finite number.
    #[error("{file}:{line}:{column}: {message}")]
    Invalid {
        /// The mapping's name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The mapping file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The path.
        file: String,
        /// Why.
        source: std::io::Error,
    },
}

/// The largest mapping file read: a mapping is a few kilobytes.
pub const MAX_MAPPING_BYTES: u64 = 1 << 20;

/// The 1-based line and column (in characters) of byte `offset` of `text`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// An [`MappingError::Invalid`] at byte `offset` of `text`.
pub(crate) fn invalid(file: &str, text: &str, offset: usize, message: String) -> MappingError {
    let (line, column) = line_col(text, offset);
    MappingError::Invalid {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// A `toml` error as a [`MappingError::Syntax`] (its span gives the place).
pub(crate) fn toml_syntax(file: &str, text: &str, e: &toml::de::Error) -> MappingError {
    let (line, column) = line_col(text, e.span().map_or(0, |s| s.start));
    MappingError::Syntax {
        file: file.to_string(),
        line,
        column,
        message: e.message().trim_end().replace('\n', " "),
    }
}

/// Reads a mapping file (a regular file of at most [`MAX_MAPPING_BYTES`]).
pub(crate) fn read_mapping(path: &Path) -> Result<String, MappingError> {
    let io = |source| MappingError::Io {
        file: path.display().to_string(),
        source,
    };
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut fap_plugin::open_config_file(path, MAX_MAPPING_BYTES, "a mapping file").map_err(io)?,
        &mut text,
    )
    .map_err(io)?;
    Ok(text)
}

/// A FAP number a mapping may drive: a low-level FAP, 3..=68.
pub(crate) fn check_fap(fap: usize) -> Result<usize, String> {
    if (3..=68).contains(&fap) {
        Ok(fap)
    } else {
        Err(format!(
            "FAP {fap} is not a low-level FAP: expected a number from 3 to 68"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn offsets_become_lines_and_columns() {
        let t = "ab\ncdé\nf";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 3), (2, 1));
        assert_eq!(line_col(t, 7), (2, 4));
        assert_eq!(line_col(t, 8), (3, 1));
        assert_eq!(line_col(t, 99), (3, 2));
    }
}
