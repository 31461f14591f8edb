//! Quoting input text in messages: bounded and escaped.
//!
//! Every reader of the facekit crates that puts a piece of its input into an
//! error or warning (a token, a name, an identifier) goes through
//! [`quote`] or [`quote_bytes`], so a hostile file can neither flood the
//! terminal (a 10 MB identifier is cut to [`QUOTE_CHARS`] characters) nor
//! drive it (a NUL byte is shown as `\0`, an escape character as `\x1b`).
//! It lives in the vocabulary crate because every reader outside the VRML
//! parser already depends on it.
//!
//! ```
//! use mpeg4_fap::quote::{quote, quote_bytes};
//! assert_eq!(quote("a\0b"), "a\\0b");
//! assert_eq!(quote(&"x".repeat(10_000_000)).chars().count(), 81); // 80 and `…`
//! assert_eq!(quote_bytes(b"\xff\x1b[2J"), "\\xff\\x1b[2J");
//! ```

use std::fmt::Write as _;

/// The most characters of input a message quotes; longer text is cut here
/// and ends in `…`.
pub const QUOTE_CHARS: usize = 80;

/// `text`, at most [`QUOTE_CHARS`] characters of it (then `…`), with control
/// characters escaped: `\0`, `\t`, `\n`, `\r`, `\xNN` for the other C0
/// controls and DEL, `\u{NN}` for the C1 controls and the bidirectional
/// overrides. Other
/// characters (accents, CJK) are kept as they are.
pub fn quote(text: &str) -> String {
    quote_limited(text, QUOTE_CHARS)
}

/// [`quote`] with another bound, for longer text that is still not to be
/// trusted (a plugin's own error message: [`quote_bytes_limited`]).
pub fn quote_limited(text: &str, max_chars: usize) -> String {
    let mut out = String::with_capacity(text.len().min(max_chars * 4) + 3);
    for (count, c) in text.chars().enumerate() {
        if count == max_chars {
            out.push('…');
            break;
        }
        push_char(&mut out, c);
    }
    out
}

/// [`quote`] for bytes that may not be UTF-8: each invalid byte is shown as
/// `\xNN` (and counts as one character).
pub fn quote_bytes(bytes: &[u8]) -> String {
    quote_bytes_limited(bytes, QUOTE_CHARS)
}

/// [`quote_bytes`] with another bound on the characters kept.
pub fn quote_bytes_limited(bytes: &[u8], max_chars: usize) -> String {
    let mut out = String::with_capacity(bytes.len().min(max_chars * 4) + 3);
    let mut count = 0;
    let mut rest = bytes;
    while !rest.is_empty() {
        let (valid, bad) = match std::str::from_utf8(rest) {
            Ok(s) => (s, None),
            Err(e) => {
                // The prefix before `valid_up_to` is UTF-8 by definition.
                let s = std::str::from_utf8(&rest[..e.valid_up_to()]).unwrap_or_default();
                (
                    s,
                    Some(e.error_len().unwrap_or(rest.len() - e.valid_up_to())),
                )
            }
        };
        for c in valid.chars() {
            if count == max_chars {
                out.push('…');
                return out;
            }
            push_char(&mut out, c);
            count += 1;
        }
        rest = &rest[valid.len()..];
        if let Some(n) = bad {
            for &b in &rest[..n] {
                if count == max_chars {
                    out.push('…');
                    return out;
                }
                let _ = write!(out, "\\x{b:02x}");
                count += 1;
            }
            rest = &rest[n..];
        }
    }
    out
}

fn push_char(out: &mut String, c: char) {
    match c {
        '\0' => out.push_str("\\0"),
        '\t' => out.push_str("\\t"),
        '\n' => out.push_str("\\n"),
        '\r' => out.push_str("\\r"),
        c if (c as u32) < 0x20 || c as u32 == 0x7f => {
            let _ = write!(out, "\\x{:02x}", c as u32);
        }
        c if (0x80..0xa0).contains(&(c as u32)) => {
            let _ = write!(out, "\\u{{{:x}}}", c as u32);
        }
        // Bidirectional overrides reorder what a terminal shows.
        '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' => {
            let _ = write!(out, "\\u{{{:x}}}", c as u32);
        }
        c => out.push(c),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_are_escaped() {
        assert_eq!(
            quote("a\0b\tc\nd\re\x1bf\x7f"),
            "a\\0b\\tc\\nd\\re\\x1bf\\x7f"
        );
        assert_eq!(quote("\u{85}\u{202e}é日"), "\\u{85}\\u{202e}é日");
    }

    #[test]
    fn long_text_is_cut_to_80_characters() {
        let q = quote(&"é".repeat(10 << 20));
        assert_eq!(q.chars().count(), QUOTE_CHARS + 1);
        assert!(q.ends_with('…'));
        assert_eq!(quote(&"x".repeat(80)), "x".repeat(80));
    }

    #[test]
    fn invalid_utf8_is_shown_as_hex() {
        assert_eq!(quote_bytes(b"ok\xff\xfe\0"), "ok\\xff\\xfe\\0");
        assert_eq!(quote_bytes("é".as_bytes()), "é");
        assert_eq!(quote_bytes(b"\xe2\x82"), "\\xe2\\x82");
        let q = quote_bytes(&[0xffu8; 1000]);
        assert_eq!(q, format!("{}…", "\\xff".repeat(80)));
        assert_eq!(quote_bytes(b""), "");
    }
}
