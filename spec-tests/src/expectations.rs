//! What each corpus file is expected to do, from `expectations.toml` and OpenVRML's
//! `testsuite.at`.
//!
//! Precedence, most specific first: a `[[file]]` entry; the `testsuite.at` case for the file;
//! the `[[folder]]` rule with the longest matching prefix; otherwise "accepted". Every
//! expectation that is not the default carries a reason, so a reader can check it.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::testsuite_at::{self, AtCase};

/// The bundled expectations file (kept beside the crate so it is reviewed with the code).
pub const EXPECTATIONS_TOML: &str = include_str!("../expectations.toml");

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Accept,
    Reject,
}

/// A 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Position {
    pub line: u32,
    pub column: u32,
}

impl std::fmt::Display for Position {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

impl std::str::FromStr for Position {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (l, c) = s
            .split_once(':')
            .ok_or_else(|| format!("`{s}` is not line:col"))?;
        Ok(Position {
            line: l.trim().parse().map_err(|_| format!("bad line in `{s}`"))?,
            column: c
                .trim()
                .parse()
                .map_err(|_| format!("bad column in `{s}`"))?,
        })
    }
}

/// Where an expectation came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    Default,
    Folder(String),
    TestsuiteAt,
    File,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expectation {
    pub outcome: Outcome,
    /// For a rejection: the position the error must be reported at.
    pub at: Option<Position>,
    /// For a rejection: the line the error must be reported on (when no `at` is given).
    pub line: Option<u32>,
    pub reason: String,
    pub source: Source,
}

/// An expectation that the parser does not meet today, recorded so the corpus tests can
/// pass while saying so. The runner still counts it as not held; the tests fail when a
/// known failure starts to hold (so the entry is removed) or when a failure is not known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KnownFailure {
    pub reason: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ExpectationsError {
    #[error("expectations.toml: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("expectations.toml: {0}")]
    Invalid(String),
    #[error("reading {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    At(#[from] testsuite_at::AtError),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    openvrml: Option<RawOpenvrml>,
    #[serde(default)]
    folder: Vec<RawRule>,
    #[serde(default)]
    file: Vec<RawRule>,
    #[serde(default)]
    known_failure: Vec<RawKnown>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOpenvrml {
    /// `testsuite.at`, relative to the corpus `vrml/` folder.
    testsuite: String,
    /// The folder that `$abs_top_srcdir` stands for, relative to the corpus `vrml/` folder.
    srcdir: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRule {
    path: String,
    expect: Outcome,
    at: Option<String>,
    line: Option<u32>,
    reason: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawKnown {
    path: String,
    reason: String,
}

/// All expectations over the VRML corpus.
#[derive(Debug, Clone, Default)]
pub struct Expectations {
    folders: Vec<(String, Expectation)>,
    files: BTreeMap<String, Expectation>,
    at_cases: BTreeMap<String, (AtCase, Expectation)>,
    known: BTreeMap<String, KnownFailure>,
}

impl Expectations {
    /// Reads `toml_text`; `vrml_root` is the corpus `vrml/` folder (for `testsuite.at`).
    pub fn load(toml_text: &str, vrml_root: &Path) -> Result<Expectations, ExpectationsError> {
        let raw: RawFile = toml::from_str(toml_text)?;
        let mut ex = Expectations::default();
        for r in raw.folder {
            let e = rule(&r, Source::Folder(r.path.clone()))?;
            ex.folders
                .push((r.path.trim_end_matches('/').to_string(), e));
        }
        for r in raw.file {
            let e = rule(&r, Source::File)?;
            if ex.files.insert(r.path.clone(), e).is_some() {
                return Err(ExpectationsError::Invalid(format!(
                    "{} is listed twice",
                    r.path
                )));
            }
        }
        for k in raw.known_failure {
            if k.reason.trim().is_empty() {
                return Err(ExpectationsError::Invalid(format!(
                    "known failure {} has no reason",
                    k.path
                )));
            }
            ex.known.insert(k.path, KnownFailure { reason: k.reason });
        }
        if let Some(o) = raw.openvrml {
            let at_path = vrml_root.join(&o.testsuite);
            let text =
                std::fs::read_to_string(&at_path).map_err(|source| ExpectationsError::Io {
                    path: at_path.display().to_string(),
                    source,
                })?;
            for case in testsuite_at::parse(&text)? {
                let key = format!("{}/{}", o.srcdir.trim_end_matches('/'), case.file);
                let e = Expectation {
                    outcome: if case.accept {
                        Outcome::Accept
                    } else {
                        Outcome::Reject
                    },
                    at: case
                        .diagnostic
                        .as_ref()
                        .filter(|d| !case.accept && d.severity == "error")
                        .map(|d| Position {
                            line: d.line,
                            column: d.column,
                        }),
                    line: None,
                    reason: match &case.diagnostic {
                        Some(d) => format!(
                            "testsuite.at \"{}\": {} {}:{}: {}",
                            case.title, d.severity, d.line, d.column, d.message
                        ),
                        None => format!("testsuite.at \"{}\"", case.title),
                    },
                    source: Source::TestsuiteAt,
                };
                ex.at_cases.insert(key, (case, e));
            }
        }
        Ok(ex)
    }

    /// The bundled expectations over the corpus `vrml/` folder at `vrml_root`.
    pub fn bundled(vrml_root: &Path) -> Result<Expectations, ExpectationsError> {
        Self::load(EXPECTATIONS_TOML, vrml_root)
    }

    /// The expectation for a file named by its corpus key (`xj3d-parsetest/vrml97/x.wrl`).
    pub fn for_key(&self, key: &str) -> Expectation {
        if let Some(e) = self.files.get(key) {
            return e.clone();
        }
        if let Some((_, e)) = self.at_cases.get(key) {
            return e.clone();
        }
        let best = self
            .folders
            .iter()
            .filter(|(p, _)| key.starts_with(p.as_str()) && key[p.len()..].starts_with('/'))
            .max_by_key(|(p, _)| p.len());
        if let Some((_, e)) = best {
            return e.clone();
        }
        Expectation {
            outcome: Outcome::Accept,
            at: None,
            line: None,
            reason: "a classic-encoded file in a corpus of valid files".to_string(),
            source: Source::Default,
        }
    }

    pub fn known_failure(&self, key: &str) -> Option<&KnownFailure> {
        self.known.get(key)
    }

    pub fn known_failures(&self) -> impl Iterator<Item = (&str, &KnownFailure)> {
        self.known.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// The files `testsuite.at` names, by corpus key.
    pub fn testsuite_cases(&self) -> impl Iterator<Item = (&str, &AtCase)> {
        self.at_cases.iter().map(|(k, (c, _))| (k.as_str(), c))
    }

    /// Keys named by `[[file]]` entries (so a test can check that each names a real file).
    pub fn file_keys(&self) -> impl Iterator<Item = &str> {
        self.files.keys().map(String::as_str)
    }
}

fn rule(r: &RawRule, source: Source) -> Result<Expectation, ExpectationsError> {
    if r.reason.trim().is_empty() {
        return Err(ExpectationsError::Invalid(format!(
            "{} has no reason",
            r.path
        )));
    }
    let at =
        r.at.as_deref()
            .map(str::parse)
            .transpose()
            .map_err(|e: String| ExpectationsError::Invalid(format!("{}: {e}", r.path)))?;
    if (at.is_some() || r.line.is_some()) && r.expect == Outcome::Accept {
        return Err(ExpectationsError::Invalid(format!(
            "{}: `at` and `line` only make sense for a rejection",
            r.path
        )));
    }
    Ok(Expectation {
        outcome: r.expect,
        at,
        line: r.line,
        reason: r.reason.clone(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOML: &str = r#"
[[folder]]
path = "x/neg"
expect = "reject"
reason = "negative tests"

[[folder]]
path = "x/neg/ok"
expect = "accept"
reason = "the positive ones inside"

[[file]]
path = "x/neg/odd.wrl"
expect = "accept"
reason = "the file does not do what its name says"

[[file]]
path = "x/bad.wrl"
expect = "reject"
at = "3:7"
reason = "a broken field"
"#;

    #[test]
    fn the_most_specific_rule_wins() {
        let ex = Expectations::load(TOML, Path::new("/nonexistent")).unwrap();
        assert_eq!(ex.for_key("x/neg/a.wrl").outcome, Outcome::Reject);
        assert_eq!(ex.for_key("x/neg/ok/a.wrl").outcome, Outcome::Accept);
        assert_eq!(ex.for_key("x/neg/odd.wrl").outcome, Outcome::Accept);
        assert_eq!(ex.for_key("x/negative.wrl").source, Source::Default);
        let bad = ex.for_key("x/bad.wrl");
        assert_eq!(bad.at, Some(Position { line: 3, column: 7 }));
    }

    #[test]
    fn a_rule_without_a_reason_is_refused() {
        let t = "[[file]]\npath = \"a.wrl\"\nexpect = \"reject\"\nreason = \" \"\n";
        assert!(Expectations::load(t, Path::new("/nonexistent")).is_err());
    }

    #[test]
    fn the_bundled_file_reads() {
        // Without the corpus the testsuite.at part cannot load; the TOML itself must.
        let raw: Result<RawFile, _> = toml::from_str(EXPECTATIONS_TOML);
        assert!(raw.is_ok(), "{:?}", raw.err());
    }
}
