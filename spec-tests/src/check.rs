//! Checking one file: parse it with `vrml-parser`, write it back losslessly, pretty-print it and
//! parse the print again, then compare the outcome with the file's expectation.

use std::path::Path;

use crate::corpus::{Encoding, SceneFile, classify};
use crate::expectations::{Expectation, Expectations, Outcome, Position};

/// Whether the parser accepted the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Accepted,
    Rejected,
    Skipped,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Accepted => "accepted",
            Status::Rejected => "rejected",
            Status::Skipped => "skipped",
        }
    }
}

/// The error the parser reported.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportedError {
    /// 1-based, when the error has a position (I/O and gzip errors have none).
    pub position: Option<Position>,
    pub message: String,
}

/// Everything found out about one file.
#[derive(Debug, Clone)]
pub struct Record {
    pub file: SceneFile,
    pub status: Status,
    /// Why the file was skipped.
    pub skipped: Option<&'static str>,
    pub error: Option<ReportedError>,
    /// For an accepted file: whether the lossless writer gave the input back byte for byte.
    pub lossless: Option<bool>,
    /// For an accepted file: whether its pretty print parsed back to a document equal in
    /// meaning (`Err` says what went wrong when it did not even parse).
    pub pretty: Option<Result<bool, String>>,
    pub expectation: Expectation,
    /// `None` when every expectation held, else what did not.
    pub failure: Option<String>,
    /// Set when the failure is a recorded known failure of the parser.
    pub known_failure: Option<String>,
}

impl Record {
    pub fn held(&self) -> bool {
        self.failure.is_none()
    }
}

/// Checks one scene file against `ex`.
pub fn check_file(file: &SceneFile, ex: &Expectations) -> Record {
    let expectation = ex.for_key(&file.key);
    let known_failure = ex.known_failure(&file.key).map(|k| k.reason.clone());
    let mut rec = Record {
        file: file.clone(),
        status: Status::Rejected,
        skipped: None,
        error: None,
        lossless: None,
        pretty: None,
        expectation,
        failure: None,
        known_failure,
    };
    let bytes = match std::fs::read(&file.path) {
        Ok(b) => b,
        Err(e) => {
            rec.error = Some(ReportedError {
                position: None,
                message: format!("reading {}: {e}", file.path.display()),
            });
            rec.failure = Some("the file could not be read".to_string());
            return rec;
        }
    };
    let encoding = classify(&file.path, &bytes[..bytes.len().min(64)]);
    if encoding != Encoding::Classic {
        rec.status = Status::Skipped;
        rec.skipped = encoding.skip_reason();
        return rec;
    }
    let name = file.key.clone();
    match parse(&bytes, &name) {
        Ok(doc) => {
            rec.status = Status::Accepted;
            rec.lossless = Some(lossless_identical(&doc, &bytes));
            rec.pretty = Some(pretty_round_trip(&doc, &name));
        }
        Err(e) => {
            rec.error = Some(e);
        }
    }
    rec.failure = judge(&rec, &bytes);
    rec
}

/// Parses bytes as the loading edge does (gzip, BOM, UTF-16 handled by the parser).
fn parse(bytes: &[u8], name: &str) -> Result<vrml_parser::Document, ReportedError> {
    vrml_parser::parse_bytes(bytes, name, &vrml_parser::Limits::default()).map_err(|e| {
        let position = error_position(&e);
        let shown = e.to_string();
        // The position is reported apart; keep the message without `file:line:col: `.
        let message = match position {
            Some(p) => shown
                .strip_prefix(&format!("{name}:{p}: "))
                .map(str::to_string)
                .unwrap_or(shown),
            None => shown,
        };
        ReportedError { position, message }
    })
}

fn error_position(e: &vrml_parser::Error) -> Option<Position> {
    match e {
        vrml_parser::Error::Parse(p) => Some(Position {
            line: p.line as u32,
            column: p.column as u32,
        }),
        vrml_parser::Error::Encoding { line, column, .. } => Some(Position {
            line: *line as u32,
            column: *column as u32,
        }),
        _ => None,
    }
}

/// The lossless writer must give back the input. For compressed or UTF-16 input the parser
/// works on the decoded text, so that is what is compared.
fn lossless_identical(doc: &vrml_parser::Document, bytes: &[u8]) -> bool {
    let written = doc.write_lossless();
    if written.as_bytes() == bytes {
        return true;
    }
    decoded_text(bytes).is_some_and(|t| t.as_bytes() == written.as_bytes())
}

/// The text of gzip-compressed or UTF-16 (with BOM) input, decoded here independently of
/// the parser.
fn decoded_text(bytes: &[u8]) -> Option<String> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        use std::io::Read;
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(bytes)
            .read_to_end(&mut out)
            .ok()?;
        return decoded_text(&out).or_else(|| String::from_utf8(out).ok());
    }
    let le = bytes.starts_with(&[0xff, 0xfe]);
    if le || bytes.starts_with(&[0xfe, 0xff]) {
        let units = bytes[2..].chunks_exact(2).map(|c| {
            if le {
                u16::from_le_bytes([c[0], c[1]])
            } else {
                u16::from_be_bytes([c[0], c[1]])
            }
        });
        return char::decode_utf16(units)
            .collect::<Result<String, _>>()
            .ok();
    }
    None
}

fn pretty_round_trip(doc: &vrml_parser::Document, name: &str) -> Result<bool, String> {
    let printed = doc.to_pretty();
    let again = vrml_parser::parse_bytes(
        printed.as_bytes(),
        &format!("{name} (pretty)"),
        &vrml_parser::Limits::default(),
    )
    .map_err(|e| format!("the pretty print does not parse: {e}"))?;
    Ok(doc.same_meaning(&again))
}

/// Compares the outcome with the expectation; `None` when it held.
fn judge(rec: &Record, bytes: &[u8]) -> Option<String> {
    let e = &rec.expectation;
    match (e.outcome, rec.status) {
        (_, Status::Skipped) => None,
        (Outcome::Accept, Status::Rejected) => Some(format!(
            "expected to be accepted ({}), rejected: {}",
            e.reason,
            rec.error
                .as_ref()
                .map(|e| e.message.as_str())
                .unwrap_or("?")
        )),
        (Outcome::Reject, Status::Accepted) => {
            Some(format!("expected to be rejected ({}), accepted", e.reason))
        }
        (Outcome::Reject, Status::Rejected) => {
            let got = rec.error.as_ref().and_then(|e| e.position);
            if let Some(want) = e.at {
                let text = decoded_text(bytes)
                    .unwrap_or_else(|| String::from_utf8_lossy(bytes).into_owned());
                match got {
                    Some(g) if position_matches(&text, want, g) => None,
                    Some(g) => Some(format!(
                        "rejected at {g}, expected at {want} ({})",
                        e.reason
                    )),
                    None => Some(format!("rejected without a position, expected at {want}")),
                }
            } else if let Some(line) = e.line {
                let text = decoded_text(bytes)
                    .unwrap_or_else(|| String::from_utf8_lossy(bytes).into_owned());
                match got {
                    Some(g) if on_line(&text, g, line) => None,
                    Some(g) => Some(format!(
                        "rejected at {g}, expected on line {line} ({})",
                        e.reason
                    )),
                    None => Some(format!(
                        "rejected without a position, expected on line {line}"
                    )),
                }
            } else {
                None
            }
        }
        (Outcome::Accept, Status::Accepted) => {
            let mut problems = Vec::new();
            if rec.lossless == Some(false) {
                problems.push("the lossless write-back differs from the input".to_string());
            }
            match &rec.pretty {
                Some(Ok(true)) | None => {}
                Some(Ok(false)) => {
                    problems.push("the pretty print parses to a different scene".to_string())
                }
                Some(Err(e)) => problems.push(e.clone()),
            }
            if problems.is_empty() {
                None
            } else {
                Some(problems.join("; "))
            }
        }
    }
}

/// Whether an error reported at `got` is the one a reference names at `want`.
///
/// OpenVRML reports a syntax error at the start of the offending token, but a semantic error
/// (unknown interface, IS or ROUTE mismatch, conflicting declaration) just past the end of the
/// token it has consumed, and an error found on entering a body just past the `{` it read
/// before skipping the white space. So a position names the token at `got` when it is `got`
/// itself, lies within or just past the end of the token that starts at `got`, or is separated
/// from `got` by nothing but white space, commas and comments.
pub fn position_matches(text: &str, want: Position, got: Position) -> bool {
    if want == got {
        return true;
    }
    let (Some(w), Some(g)) = (offset_of(text, want), offset_of(text, got)) else {
        return false;
    };
    let b = text.as_bytes();
    if w > g {
        let end = token_end(b, g);
        return w <= end;
    }
    only_separators(&b[w..g])
}

/// Whether an error at `got` is about line `line`: it is on that line, or (OpenVRML's
/// convention, followed by vrml-parser for some errors) just past the last token before it,
/// with only white space, commas and comments between `got` and the line's first token.
pub fn on_line(text: &str, got: Position, line: u32) -> bool {
    if got.line == line {
        return true;
    }
    if got.line > line {
        return false;
    }
    let Some(g) = offset_of(text, got) else {
        return false;
    };
    let b = text.as_bytes();
    let mut i = g;
    while i < b.len() {
        if b[i] == b'#' {
            while i < b.len() && b[i] != b'\n' && b[i] != b'\r' {
                i += 1;
            }
        } else if is_separator(b[i]) {
            i += 1;
        } else {
            break;
        }
    }
    let (l, _) = line_col(text, i);
    l == line
}

fn line_col(text: &str, offset: usize) -> (u32, u32) {
    let mut line = 1u32;
    let mut col = 1u32;
    let mut prev_cr = false;
    for (i, c) in text.char_indices() {
        if i >= offset {
            break;
        }
        match c {
            '\n' if prev_cr => {}
            '\n' | '\r' => {
                line += 1;
                col = 1;
            }
            _ => col += 1,
        }
        prev_cr = c == '\r';
    }
    (line, col)
}

fn offset_of(text: &str, p: Position) -> Option<usize> {
    let mut line = 1u32;
    let mut start = 0usize;
    if p.line > 1 {
        let mut it = text.char_indices().peekable();
        while let Some((i, c)) = it.next() {
            let end_of_line = match c {
                '\n' => true,
                '\r' => it.peek().map(|(_, n)| *n) != Some('\n'),
                _ => false,
            };
            if end_of_line {
                line += 1;
                start = i + 1;
                if line == p.line {
                    break;
                }
            }
        }
        if line != p.line {
            return None;
        }
    }
    let col = p.column.checked_sub(1)? as usize;
    let rest = &text[start..];
    let off = rest
        .char_indices()
        .nth(col)
        .map(|(i, _)| i)
        .unwrap_or(rest.len());
    Some(start + off)
}

fn is_separator(c: u8) -> bool {
    c.is_ascii_whitespace() || c == b','
}

fn is_punct(c: u8) -> bool {
    matches!(c, b'{' | b'}' | b'[' | b']' | b'"' | b'#')
}

fn token_end(b: &[u8], start: usize) -> usize {
    if start < b.len() && is_punct(b[start]) {
        return start + 1;
    }
    let mut i = start;
    while i < b.len() && !is_separator(b[i]) && !is_punct(b[i]) {
        i += 1;
    }
    i
}

fn only_separators(gap: &[u8]) -> bool {
    let mut i = 0;
    while i < gap.len() {
        if gap[i] == b'#' {
            while i < gap.len() && gap[i] != b'\n' && gap[i] != b'\r' {
                i += 1;
            }
        } else if is_separator(gap[i]) {
            i += 1;
        } else {
            return false;
        }
    }
    true
}

/// Checks every file; the order of `files` is kept.
pub fn check_all(files: &[SceneFile], ex: &Expectations) -> Vec<Record> {
    files.iter().map(|f| check_file(f, ex)).collect()
}

/// The corpus `vrml/` folder from `$FACEKIT_CORPUS` (which names the corpus root).
pub fn vrml_root_from_env() -> Option<std::path::PathBuf> {
    let root = std::env::var_os("FACEKIT_CORPUS")?;
    Some(Path::new(&root).join("vrml"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(line: u32, column: u32) -> Position {
        Position { line, column }
    }

    #[test]
    fn openvrml_semantic_errors_point_past_the_token() {
        // is-value-type-mismatch.wrl: OpenVRML 3:26, just past `val`, which starts at 3:23.
        let t = "#VRML V2.0 utf8\nPROTO Node [ exposedField SFBool val TRUE ] {\n  Group { children IS val }\n}\n";
        assert!(position_matches(t, p(3, 26), p(3, 23)));
        assert!(position_matches(t, p(3, 26), p(3, 26)));
        // ... but not the start of `IS`, two tokens earlier.
        assert!(!position_matches(t, p(3, 26), p(3, 20)));
    }

    #[test]
    fn openvrml_body_errors_point_past_the_brace() {
        // exposedfield-in-script.wrl: OpenVRML 2:9, just past `Script {`; the token is at 3:3.
        let t = "#VRML V2.0 utf8\nScript {\n  exposedField SFBool val TRUE\n}\n";
        assert!(position_matches(t, p(2, 9), p(3, 3)));
        assert!(!position_matches(t, p(2, 9), p(3, 16)));
    }

    #[test]
    fn an_error_just_past_the_previous_line_is_on_the_next() {
        let t = "Script {\r\n  directOutput FALSE\r\n  # why\r\n  exposedField SFInt32 x 2\r\n}";
        assert!(on_line(t, p(2, 21), 4));
        assert!(on_line(t, p(4, 3), 4));
        assert!(!on_line(t, p(2, 3), 4));
        assert!(!on_line(t, p(5, 1), 4));
    }

    #[test]
    fn a_comment_in_the_gap_is_white_space() {
        let t = "Group { # note\n  bad 1 }";
        assert!(position_matches(t, p(1, 8), p(2, 3)));
        assert!(!position_matches(t, p(1, 1), p(2, 3)));
    }
}
