//! Error types: every error names the file, the line and column (1-based, columns in characters),
//! what was found and what was expected.

use std::fmt;

/// What kind of problem a [`ParseError`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The text does not follow the grammar.
    Syntax,
    /// The header line is missing or names a version/encoding this parser does not read.
    Header,
    /// A node type that is neither standard nor declared by a PROTO/EXTERNPROTO in scope.
    UnknownNodeType,
    /// A field or event name the node type does not have.
    UnknownField,
    /// A value that does not match its field's type.
    TypeMismatch,
    /// A `USE` (or ROUTE end) naming a node that was not `DEF`ined before, in the same scope.
    UndefinedName,
    /// `IS` outside a PROTO body, or an `IS` whose kinds or types do not match.
    BadIs,
    /// A ROUTE whose ends do not exist, have the wrong kinds, or whose types differ.
    BadRoute,
    /// An interface declaration that is not allowed here or clashes with an earlier one.
    BadDeclaration,
    /// A value given for an eventIn or eventOut.
    ValueForEvent,
    /// Nesting deeper than [`crate::Limits::max_depth`].
    TooDeep,
    /// Statements only valid in X3D (PROFILE, COMPONENT, META, IMPORT, EXPORT) or unknown components.
    X3d,
}

/// A problem at a position in a VRML file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// The file name given to the parser.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
    /// Byte offset into the text.
    pub offset: usize,
    /// What kind of problem it is.
    pub kind: ErrorKind,
    /// What was found there (a token, quoted, or `end of file`).
    pub found: String,
    /// What would have been correct there.
    pub expected: String,
}

impl ParseError {
    /// Makes an error at byte `offset` of `text`, computing line and column.
    pub fn at(
        text: &str,
        file: &str,
        offset: usize,
        kind: ErrorKind,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> ParseError {
        Self::at_position(file, offset, line_col(text, offset), kind, expected, found)
    }

    /// Makes an error at byte `offset` whose 1-based line and column are known already.
    pub(crate) fn at_position(
        file: &str,
        offset: usize,
        (line, column): (usize, usize),
        kind: ErrorKind,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> ParseError {
        ParseError {
            file: file.to_string(),
            line,
            column,
            offset,
            kind,
            found: found.into(),
            expected: expected.into(),
        }
    }
}

/// 1-based line and column (in characters) of a byte offset. CR LF, LF and lone CR end lines.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut off = offset.min(text.len());
    while !text.is_char_boundary(off) {
        off -= 1;
    }
    let before = &text.as_bytes()[..off];
    let lf = memchr::memchr_iter(b'\n', before).count();
    let lone_cr = memchr::memchr_iter(b'\r', before)
        .filter(|&i| {
            before.get(i + 1) != Some(&b'\n')
                && !(i + 1 == off && text.as_bytes().get(off) == Some(&b'\n'))
        })
        .count();
    let line_start = before
        .iter()
        .rposition(|&c| c == b'\n' || c == b'\r')
        .map_or(0, |p| p + 1);
    let column = text[line_start..off].chars().count() + 1;
    (lf + lone_cr + 1, column)
}

/// The line starts of one text, so that many positions are located in O(log lines) each:
/// a lenient parse may report a warning per field, and [`line_col`] from the top of the
/// text for each one made that quadratic (50,000 unknown fields: 5 s).
pub(crate) struct LineIndex {
    /// Byte offsets where lines 2, 3, ... start (after LF, or after a CR not followed by LF).
    starts: Vec<usize>,
}

impl LineIndex {
    pub(crate) fn new(text: &str) -> LineIndex {
        let b = text.as_bytes();
        let starts = memchr::memchr2_iter(b'\n', b'\r', b)
            .filter(|&i| b[i] == b'\n' || b.get(i + 1) != Some(&b'\n'))
            .map(|i| i + 1)
            .collect();
        LineIndex { starts }
    }

    /// The same answer as [`line_col`]`(text, offset)`; `text` is the one the index was made of.
    pub(crate) fn line_col(&self, text: &str, offset: usize) -> (usize, usize) {
        let mut off = offset.min(text.len());
        while !text.is_char_boundary(off) {
            off -= 1;
        }
        let before = self.starts.partition_point(|&s| s <= off);
        let line_start = if before == 0 {
            0
        } else {
            self.starts[before - 1]
        };
        // An offset on the LF of a CR LF: the line is the CR's, the column counts from the LF
        // (as `line_col` does).
        let column_from = if off > 0 && text.as_bytes()[off - 1] == b'\r' {
            off
        } else {
            line_start
        };
        (before + 1, text[column_from..off].chars().count() + 1)
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: expected {}, found {}",
            self.file, self.line, self.column, self.expected, self.found
        )
    }
}

impl std::error::Error for ParseError {}

/// A problem that lenient loading ([`crate::Mode::Lenient`]) reads past: what strict mode would
/// have refused with an error of the same [`ErrorKind`], at the same place. The part it names is
/// kept in the lossless [`crate::Document`] and left out of the typed [`crate::Scene`] (unless the
/// message says it was typed from the X3D table and kept).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The file name given to the parser.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
    /// Byte offset into the document's text.
    pub offset: usize,
    /// The error strict mode reports for the same problem.
    pub kind: ErrorKind,
    /// What was read past and what became of it (quoted text is bounded and escaped).
    pub message: String,
}

impl Warning {
    /// A warning at byte `offset` of `text`.
    pub(crate) fn at(
        text: &str,
        file: &str,
        offset: usize,
        kind: ErrorKind,
        message: impl Into<String>,
    ) -> Warning {
        let (line, column) = line_col(text, offset);
        Warning {
            file: file.to_string(),
            line,
            column,
            offset,
            kind,
            message: message.into(),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.file, self.line, self.column, self.message
        )
    }
}

/// The longest text a message quotes, in characters; longer text is cut and ends in `…`.
pub const MAX_QUOTED_CHARS: usize = 80;

/// Text from the input as a message shows it: in single quotes, control characters escaped
/// (`\0`, `\t`, `\n`, `\x1b`, `\u{7f}`), cut to [`MAX_QUOTED_CHARS`] characters with an
/// ellipsis, so that no input can flood a terminal or hide in a message.
pub fn quote(text: &str) -> String {
    let mut s = String::from("'");
    s.push_str(&escape_bounded(text, MAX_QUOTED_CHARS));
    s.push('\'');
    s
}

/// [`quote`] without the quotes, cut to `max` characters.
pub(crate) fn escape_bounded(text: &str, max: usize) -> String {
    let mut s = String::new();
    for (n, c) in text.chars().enumerate() {
        if n == max {
            s.push('…');
            break;
        }
        match c {
            '\0' => s.push_str("\\0"),
            '\t' => s.push_str("\\t"),
            '\n' => s.push_str("\\n"),
            '\r' => s.push_str("\\r"),
            c if (c as u32) < 0x20 => s.push_str(&format!("\\x{:02x}", c as u32)),
            c if c.is_control() => s.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => s.push(c),
        }
    }
    s
}

/// Errors of [`crate::parse_bytes`] and [`crate::load`]: reading, decompressing and decoding
/// come before parsing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The path.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The input (or its decompressed form) is larger than the limit.
    #[error("{file}: {what} is larger than the limit of {limit} bytes")]
    TooLarge {
        /// The file name.
        file: String,
        /// `input` or `decompressed input`.
        what: &'static str,
        /// The limit in bytes.
        limit: usize,
    },
    /// The gzip stream is corrupt.
    #[error("{file}: bad gzip data: {message}")]
    Gzip {
        /// The file name.
        file: String,
        /// What the decompressor said.
        message: String,
    },
    /// The text is not valid UTF-8 (or UTF-16 with a BOM).
    #[error("{file}:{line}:{column}: expected UTF-8 text, found invalid byte 0x{byte:02X}")]
    Encoding {
        /// The file name.
        file: String,
        /// 1-based line of the bad byte.
        line: usize,
        /// 1-based column of the bad byte.
        column: usize,
        /// The bad byte.
        byte: u8,
    },
    /// The text did not parse.
    #[error(transparent)]
    Parse(#[from] ParseError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_crlf_lf_and_cr() {
        let t = "ab\r\ncd\ne\rfg";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 4), (2, 1));
        assert_eq!(line_col(t, 5), (2, 2));
        assert_eq!(line_col(t, 7), (3, 1));
        assert_eq!(line_col(t, 10), (4, 2));
    }

    #[test]
    fn line_index_agrees_with_line_col_everywhere() {
        for t in [
            "ab\r\ncd\ne\rfg",
            "\r\n\r\n\n\r\r",
            "",
            "x",
            "é\rü\r\nß\n\n€x",
            "#VRML V2.0 utf8\r\nShape { }\r",
        ] {
            let index = LineIndex::new(t);
            for off in 0..=t.len() + 2 {
                assert_eq!(index.line_col(t, off), line_col(t, off), "{t:?} at {off}");
            }
        }
    }

    #[test]
    fn display_names_file_line_column() {
        let e = ParseError::at(
            "x\n  [",
            "f.wrl",
            4,
            ErrorKind::Syntax,
            "a field name or '}'",
            "'['",
        );
        assert_eq!(
            e.to_string(),
            "f.wrl:2:3: expected a field name or '}', found '['"
        );
    }
}
