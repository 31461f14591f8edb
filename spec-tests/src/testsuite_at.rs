//! Reads OpenVRML's autotest script `tests/testsuite.at`: for each test file, whether the
//! OpenVRML parser must accept it (exit status 0) or reject it (1), and the diagnostic it
//! prints (`file:line:col: error|warning: message`).
//!
//! Only the `parse-vrml97` and `parse-x3dvrml` checks are taken; the `browser-parse-vrml`
//! block repeats the VRML97 "good" files through another OpenVRML entry point and adds no
//! expectation of its own.

use std::collections::BTreeMap;

/// What `testsuite.at` says about one file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AtCase {
    /// The file, relative to OpenVRML's source root (e.g. `tests/vrml97/bad/route-to-field.wrl`).
    pub file: String,
    /// The `AT_SETUP` title, which says what the case is about.
    pub title: String,
    /// `true` when the expected exit status is 0 (the file is accepted).
    pub accept: bool,
    /// The expected diagnostic, when the case names one.
    pub diagnostic: Option<AtDiagnostic>,
}

/// A `file:line:col: severity: message` line from an expected standard error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AtDiagnostic {
    pub line: u32,
    pub column: u32,
    /// `error` or `warning`.
    pub severity: String,
    pub message: String,
}

/// A malformed `testsuite.at`.
#[derive(Debug, thiserror::Error)]
pub enum AtError {
    #[error("testsuite.at line {line}: {what}")]
    Malformed { line: usize, what: String },
}

const SRCDIR: &str = "$abs_top_srcdir/";

/// Parses the text of `testsuite.at`. Files checked by several entry points keep the
/// expectation of the first `parse-vrml97`/`parse-x3dvrml` check.
pub fn parse(text: &str) -> Result<Vec<AtCase>, AtError> {
    let mut cases: BTreeMap<String, AtCase> = BTreeMap::new();
    let mut order = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    let mut title = String::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if let Some(rest) = line.strip_prefix("AT_SETUP([") {
            title = rest.trim_end_matches("])").to_string();
            i += 1;
            continue;
        }
        if !(line.starts_with("AT_CHECK(") || line.starts_with("AT_CHECK_NOESCAPE(")) {
            i += 1;
            continue;
        }
        // An AT_CHECK spans lines up to the AT_CLEANUP that closes its AT_SETUP.
        let start = i;
        let mut block = String::new();
        while i < lines.len() && !lines[i].starts_with("AT_CLEANUP") {
            block.push_str(lines[i]);
            block.push('\n');
            i += 1;
        }
        let case = parse_check(&block, &title).map_err(|what| AtError::Malformed {
            line: start + 1,
            what,
        })?;
        if let Some(case) = case
            && !cases.contains_key(&case.file)
        {
            order.push(case.file.clone());
            cases.insert(case.file.clone(), case);
        }
    }
    Ok(order.into_iter().filter_map(|f| cases.remove(&f)).collect())
}

/// One `AT_CHECK[_NOESCAPE]([command], [status], [stdout], [stderr])` block.
fn parse_check(block: &str, title: &str) -> Result<Option<AtCase>, String> {
    let args = bracket_args(block);
    let command = args.first().ok_or("AT_CHECK without a command")?;
    let mut words = command.split_whitespace();
    let program = words.next().ok_or("empty command")?;
    if program != "parse-vrml97" && program != "parse-x3dvrml" {
        return Ok(None);
    }
    let file = words
        .next()
        .and_then(|w| w.strip_prefix(SRCDIR))
        .ok_or_else(|| format!("command `{command}` names no $abs_top_srcdir file"))?
        .to_string();
    // Autotest: an omitted status means 0.
    let accept = match args.get(1).map(|s| s.trim()) {
        None | Some("") | Some("0") => true,
        Some("1") => false,
        Some(other) => return Err(format!("unexpected exit status `{other}`")),
    };
    let diagnostic = match args.get(3) {
        Some(stderr) if stderr.trim() != "ignore" => stderr
            .lines()
            .find_map(|l| parse_diagnostic(l, &file))
            .transpose()?,
        _ => None,
    };
    if !accept && diagnostic.is_none() {
        return Err(format!("rejected file {file} without a diagnostic"));
    }
    Ok(Some(AtCase {
        file,
        title: title.to_string(),
        accept,
        diagnostic,
    }))
}

fn parse_diagnostic(line: &str, file: &str) -> Option<Result<AtDiagnostic, String>> {
    let rest = line.trim().strip_prefix(SRCDIR)?.strip_prefix(file)?;
    let rest = rest.strip_prefix(':')?;
    let mut parts = rest.splitn(4, ':');
    let l = parts.next()?;
    let c = parts.next()?;
    let severity = parts.next()?.trim().to_string();
    let message = unquadrigraph(parts.next()?.trim());
    Some(match (l.parse(), c.parse()) {
        (Ok(line), Ok(column)) => Ok(AtDiagnostic {
            line,
            column,
            severity,
            message,
        }),
        _ => Err(format!("bad position in `{line}`")),
    })
}

/// Autotest writes `[` and `]` as the quadrigraphs `@<:@` and `@:>@`, and escapes quotes.
fn unquadrigraph(s: &str) -> String {
    s.replace("@<:@", "[")
        .replace("@:>@", "]")
        .replace("\\\"", "\"")
}

/// The top-level `[...]` arguments of an m4 macro call, in order; nested brackets are kept.
fn bracket_args(block: &str) -> Vec<String> {
    let mut args = Vec::new();
    let mut depth = 0usize;
    let mut cur = String::new();
    for ch in block.chars() {
        match ch {
            '[' => {
                if depth > 0 {
                    cur.push(ch);
                }
                depth += 1;
            }
            ']' if depth > 0 => {
                depth -= 1;
                if depth == 0 {
                    args.push(std::mem::take(&mut cur));
                } else {
                    cur.push(ch);
                }
            }
            _ if depth > 0 => cur.push(ch),
            _ => {}
        }
    }
    args
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"AT_INIT
AT_SETUP([Minimal world])
AT_CHECK([parse-vrml97 $abs_top_srcdir/tests/vrml97/good/minimal.wrl])
AT_CLEANUP

AT_SETUP([Occurrence of IS outside a PROTO])
AT_CHECK_NOESCAPE(
[parse-vrml97 $abs_top_srcdir/tests/vrml97/bad/is-outside-proto.wrl], [1], [],
[$abs_top_srcdir/tests/vrml97/bad/is-outside-proto.wrl:3:12: error: expected a node or @<:@
])
AT_CLEANUP

AT_SETUP([Unrecognized EXTERNPROTO])
AT_CHECK([parse-vrml97 $abs_top_srcdir/tests/vrml97/good/unrecognized-externproto.wrl],
         [0],
         [ignore],
         [ignore])
AT_CLEANUP

AT_SETUP([Minimal world])
AT_CHECK([browser-parse-vrml $abs_top_srcdir/tests/vrml97/good/minimal.wrl])
AT_CLEANUP
"#;

    #[test]
    fn reads_accepts_rejects_and_positions() {
        let cases = parse(SAMPLE).unwrap();
        assert_eq!(cases.len(), 3, "{cases:#?}");
        assert_eq!(cases[0].file, "tests/vrml97/good/minimal.wrl");
        assert!(cases[0].accept);
        assert!(cases[0].diagnostic.is_none());
        let bad = &cases[1];
        assert!(!bad.accept);
        let d = bad.diagnostic.as_ref().unwrap();
        assert_eq!((d.line, d.column), (3, 12));
        assert_eq!(d.severity, "error");
        assert_eq!(d.message, "expected a node or [");
        assert!(cases[2].accept);
    }

    #[test]
    fn a_rejection_without_a_position_is_malformed() {
        let text =
            "AT_SETUP([x])\nAT_CHECK([parse-vrml97 $abs_top_srcdir/a.wrl], [1])\nAT_CLEANUP\n";
        assert!(parse(text).is_err());
    }
}
