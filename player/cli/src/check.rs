//! `facekit check FILE... [--strict]`: reads VRML97 / X3D classic files as
//! `info`, `convert` and `import` do (leniently, EXTERNPROTO and Inline urls
//! loaded from the file's folder), or by the standard with `--strict`, and
//! prints every diagnostic like a compiler: `file:line:col: warning: ...`
//! (or `error:`), the source line, a caret under the column. Exit codes: 0
//! when every file loads (warnings or not), 3 when one is malformed, 4 when
//! one cannot be read (the worst wins).
//!
//! Also holds `--quiet` (the warnings `info`, `convert` and `import` print
//! when loading are hidden).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;
use vrml_parser::{Limits, Mode};

use crate::fail::{self, Kind, Result};

static QUIET: AtomicBool = AtomicBool::new(false);

/// `--quiet`: loading warnings are not printed.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether loading warnings are hidden.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// The files (.wrl, .wrl.gz, .x3dv).
    #[arg(required = true)]
    pub files: Vec<String>,
    /// Read by ISO/IEC 14772-1 / 19776-2 alone: everything lenient loading
    /// reads past (unknown nodes and fields, X3D nodes in VRML97 files, ...)
    /// is an error. EXTERNPROTO and Inline files are not loaded.
    #[arg(long)]
    pub strict: bool,
}

/// How one file went.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Verdict {
    Clean,
    Warnings,
    Malformed,
    Unreadable,
}

pub fn run(args: &CheckArgs) -> Result<()> {
    let mut worst = Verdict::Clean;
    let (mut warnings, mut errors) = (0usize, 0usize);
    for file in &args.files {
        let (v, w) = check_file(file, args.strict);
        warnings += w;
        if v >= Verdict::Malformed {
            errors += 1;
        }
        worst = worst.max(v);
    }
    let n = args.files.len();
    let summary = format!(
        "checked {n} file{}: {errors} with errors, {warnings} warning{} ({} mode)",
        if n == 1 { "" } else { "s" },
        if warnings == 1 { "" } else { "s" },
        if args.strict { "strict" } else { "lenient" }
    );
    match worst {
        Verdict::Clean | Verdict::Warnings => {
            eprintln!("{summary}");
            Ok(())
        }
        Verdict::Malformed => Err(fail::Failure::new(
            Kind::Invalid,
            anyhow::anyhow!("{summary}"),
        )),
        Verdict::Unreadable => Err(fail::Failure::new(
            Kind::Missing,
            anyhow::anyhow!("{summary}"),
        )),
    }
}

/// Checks one file, printing its diagnostics; the verdict and the number of
/// warnings.
fn check_file(file: &str, strict: bool) -> (Verdict, usize) {
    let path = Path::new(file);
    let bytes = match facekit_io::read_file(path) {
        Ok(b) => b,
        Err(e) => {
            say!("{file}: error: {}", chain(&e));
            return (Verdict::Unreadable, 0);
        }
    };
    let limits = Limits {
        mode: if strict { Mode::Strict } else { Mode::Lenient },
        // facekit's own face files carry the MPEG-4 face nodes.
        mpeg4_face_nodes: true,
        ..Limits::default()
    };
    let mut doc = match vrml_parser::parse_bytes(&bytes, file, &limits) {
        Ok(doc) => doc,
        Err(vrml_parser::Error::Parse(e)) => {
            let text = decoded(&bytes);
            diagnostic(
                &e.file,
                e.line,
                e.column,
                "error",
                &format!("expected {}, found {}", e.expected, e.found),
                text.as_deref(),
            );
            return (Verdict::Malformed, 0);
        }
        Err(e) => {
            say!("{file}: error: {e}");
            return (Verdict::Malformed, 0);
        }
    };
    if !strict {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => std::path::PathBuf::from("."),
        };
        let policy = crate::commands::options()
            .allow
            .iter()
            .fold(facekit_io::ReadPolicy::for_model(&dir), |p, d| p.allow(d));
        let mut resolver = facekit_io::resolve::ConfinedResolver::new(file, policy);
        doc.resolve(&mut resolver);
    }
    // A document read from X3D XML holds its classic transcoding: quote the XML.
    let xml = doc.is_xml().then(|| decoded(&bytes)).flatten();
    let top = if doc.is_xml() {
        xml.as_deref()
    } else {
        Some(doc.text())
    };
    for w in doc.warnings() {
        let own;
        let text = if w.file == file {
            top
        } else {
            // A warning in a file an Inline or EXTERNPROTO loaded: its name
            // is the path the confined resolver read.
            own = std::fs::read(&w.file).ok().and_then(|b| decoded(&b));
            own.as_deref()
        };
        diagnostic(&w.file, w.line, w.column, "warning", &w.message, text);
    }
    let n = doc.warnings().len();
    // The typed scene is what the tools use: its budget is part of loading.
    if let Err(e) = doc.scene() {
        diagnostic(
            &e.file,
            e.line,
            e.column,
            "error",
            &format!("expected {}, found {}", e.expected, e.found),
            top,
        );
        return (Verdict::Malformed, n);
    }
    (
        if n == 0 {
            Verdict::Clean
        } else {
            Verdict::Warnings
        },
        n,
    )
}

/// The text of a file as the parser decodes it, for quoting its lines.
fn decoded(bytes: &[u8]) -> Option<String> {
    // A gzip file's lines are not quoted (the message still says where).
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return None;
    }
    Some(String::from_utf8_lossy(bytes).into_owned())
}

/// Prints `file:line:col: level: message`, then the line and a caret.
fn diagnostic(
    file: &str,
    line: usize,
    column: usize,
    level: &str,
    message: &str,
    text: Option<&str>,
) {
    say!("{file}:{line}:{column}: {level}: {message}");
    let Some(src) = text.and_then(|t| t.lines().nth(line.saturating_sub(1))) else {
        return;
    };
    let (shown, caret) = excerpt(src, column);
    let gutter = line.to_string();
    say!("{:w$} |", "", w = gutter.len());
    say!("{gutter} | {shown}");
    say!("{:w$} | {:c$}^", "", "", w = gutter.len(), c = caret);
}

/// A bounded, printable window of a source line around `column` (1-based,
/// in characters), and where the caret goes in it.
fn excerpt(line: &str, column: usize) -> (String, usize) {
    const BEFORE: usize = 60;
    const WIDTH: usize = 120;
    let chars: Vec<char> = line.chars().collect();
    let at = column.saturating_sub(1).min(chars.len());
    let start = at.saturating_sub(BEFORE);
    let end = (start + WIDTH).min(chars.len());
    let mut shown = String::new();
    let mut caret = 0;
    if start > 0 {
        shown.push('…');
        caret += 1;
    }
    for (i, &c) in chars[start..end].iter().enumerate() {
        let s = match c {
            '\t' => " ".to_string(),
            c if c.is_control() => "?".to_string(),
            c => c.to_string(),
        };
        if start + i < at {
            caret += s.chars().count();
        }
        shown.push_str(&s);
    }
    if end < chars.len() {
        shown.push('…');
    }
    (shown, caret)
}

fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        cause = c.source();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::excerpt;

    #[test]
    fn the_caret_stands_under_the_column_of_a_bounded_line() {
        assert_eq!(
            excerpt("Group { Foo { } }", 9),
            ("Group { Foo { } }".to_string(), 8)
        );
        let long = format!("{}X{}", "a".repeat(500), "b".repeat(500));
        let (shown, caret) = excerpt(&long, 501);
        assert!(shown.chars().count() <= 122, "{}", shown.len());
        assert_eq!(shown.chars().nth(caret), Some('X'));
        assert_eq!(excerpt("\tx", 2), (" x".to_string(), 1));
    }
}
