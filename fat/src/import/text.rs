//! Shared pieces of the line-based text importers: decoding, tokens with
//! their columns, and numbers that are checked to be finite.

use std::borrow::Cow;

use super::error::{ImportError, ImportErrorKind};

/// Decodes a text file that may be UTF-8 or ISO-8859-1.
///
/// Valid UTF-8 (which includes plain ASCII) is taken as it is, without a
/// byte-order mark. Anything else is read as ISO-8859-1, where every byte is
/// the code point of the same value, so decoding never fails. (This is true
/// ISO-8859-1, not windows-1252: bytes 0x80-0x9F become C1 controls.) The old
/// CANDIDE files are Latin-1 (the "ö" of Jörgen and Linköping), and some copies
/// found in the wild were re-encoded to UTF-8 along the way.
pub fn decode_latin1_or_utf8(bytes: &[u8]) -> Cow<'_, str> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(bytes.iter().map(|&b| char::from(b)).collect()),
    }
}

/// One whitespace-separated token and its 1-based column (in characters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Token<'a> {
    pub text: &'a str,
    pub column: usize,
}

/// Splits a line at ASCII whitespace, keeping each token's column.
pub fn tokens(line: &str) -> Vec<Token<'_>> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None; // (byte, column)
    let mut column = 0;
    for (byte, ch) in line.char_indices() {
        column += 1;
        if ch.is_ascii_whitespace() {
            if let Some((b, c)) = start.take() {
                out.push(Token {
                    text: &line[b..byte],
                    column: c,
                });
            }
        } else if start.is_none() {
            start = Some((byte, column));
        }
    }
    if let Some((b, c)) = start {
        out.push(Token {
            text: &line[b..],
            column: c,
        });
    }
    out
}

/// Lines of a text with their 1-based numbers; `\n`, `\r\n` and a lone `\r`
/// all end a line.
pub fn numbered_lines(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => {
                out.push(&text[start..i]);
                start = i + 1;
            }
            b'\r' => {
                out.push(&text[start..i]);
                if bytes.get(i + 1) == Some(&b'\n') {
                    i += 1;
                }
                start = i + 1;
            }
            _ => {}
        }
        i += 1;
    }
    if start < text.len() {
        out.push(&text[start..]);
    }
    out.into_iter()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .collect()
}

/// Shortens what was found for an error message.
pub fn show(found: &str) -> String {
    // Bounded and escaped, as every facekit message quotes input.
    format!("`{}`", mpeg4_fap::quote::quote(found))
}

/// Parses a finite `f32` (Rust's parser also accepts `nan` and `inf`, which
/// no face file means).
pub fn parse_f32(file: &str, line: usize, tok: Token<'_>, what: &str) -> Result<f32, ImportError> {
    match tok.text.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ImportError::at(
            file,
            line,
            Some(tok.column),
            ImportErrorKind::Expected {
                expected: format!("{what} (a finite number)"),
                found: show(tok.text),
            },
        )),
    }
}

/// Parses a non-negative integer that fits `u32`.
pub fn parse_u32(file: &str, line: usize, tok: Token<'_>, what: &str) -> Result<u32, ImportError> {
    tok.text.parse::<u32>().map_err(|_| {
        ImportError::at(
            file,
            line,
            Some(tok.column),
            ImportErrorKind::Expected {
                expected: format!("{what} (a whole number ≥ 0)"),
                found: show(tok.text),
            },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latin1_bytes_decode_to_their_code_points() {
        assert_eq!(decode_latin1_or_utf8(b"J\xF6rgen"), "Jörgen");
        assert_eq!(decode_latin1_or_utf8("Jörgen".as_bytes()), "Jörgen");
        assert_eq!(decode_latin1_or_utf8(b"\xEF\xBB\xBFabc"), "abc");
    }

    #[test]
    fn tokens_carry_character_columns() {
        let t = tokens("  ö 12\t-3.5 ");
        assert_eq!(
            t.iter().map(|t| (t.text, t.column)).collect::<Vec<_>>(),
            [("ö", 3), ("12", 5), ("-3.5", 8)]
        );
    }

    #[test]
    fn all_line_ends_split_lines() {
        let l = numbered_lines("a\r\nb\rc\nd");
        assert_eq!(l, [(1, "a"), (2, "b"), (3, "c"), (4, "d")]);
        assert_eq!(numbered_lines("a\n"), [(1, "a")]);
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        let tok = Token {
            text: "nan",
            column: 4,
        };
        let e = parse_f32("f", 2, tok, "x").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(2), Some(4)));
        assert!(
            parse_f32(
                "f",
                1,
                Token {
                    text: "inf",
                    column: 1
                },
                "x"
            )
            .is_err()
        );
        assert_eq!(
            parse_f32(
                "f",
                1,
                Token {
                    text: "-0.25",
                    column: 1
                },
                "x"
            )
            .unwrap(),
            -0.25
        );
    }
}
