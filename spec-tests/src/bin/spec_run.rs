//! `spec-run`: checks VRML files against the corpus expectations.
//!
//! ```text
//! spec-run [--expectations FILE] [--quiet] <folder or file>...
//! ```
//!
//! Prints one JSON line per file, then a summary table per corpus folder and every expectation
//! that did not hold. The exit status is 0 only when every expectation held (known failures
//! of the parser count as not held: they are reported, not hidden).

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use spec_tests::{Expectations, check_all, corpus, json_line, summarise, summary_table};

fn main() -> ExitCode {
    match run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("spec-run: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<bool> {
    let mut expectations_file: Option<PathBuf> = None;
    let mut quiet = false;
    let mut paths = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--expectations" => {
                expectations_file = Some(args.next().context("--expectations FILE")?.into())
            }
            "--quiet" | "-q" => quiet = true,
            "-h" | "--help" => {
                println!("usage: spec-run [--expectations FILE] [--quiet] <folder or file>...");
                return Ok(true);
            }
            s if s.starts_with('-') => bail!("unknown option {s}"),
            _ => paths.push(PathBuf::from(a)),
        }
    }
    if paths.is_empty() {
        bail!("give a corpus folder or files, e.g. spec-run \"$FACEKIT_CORPUS/vrml\"");
    }
    let files = corpus::discover(&paths).context("listing the files")?;
    if files.is_empty() {
        bail!("no scene files under {paths:?}");
    }
    let vrml_root = vrml_root_for(&paths);
    let ex = match &expectations_file {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            Expectations::load(&text, &vrml_root)?
        }
        None => Expectations::bundled(&vrml_root)?,
    };
    let records = check_all(&files, &ex);
    if !quiet {
        for r in &records {
            println!("{}", json_line(r));
        }
    }
    let summary = summarise(&records);
    eprintln!();
    eprint!("{}", summary_table(&summary));
    let failures: Vec<_> = records.iter().filter(|r| !r.held()).collect();
    if !failures.is_empty() {
        eprintln!();
        eprintln!("{} expectation(s) did not hold:", failures.len());
        for r in &failures {
            eprintln!(
                "  {}{}: {}",
                r.file.key,
                if r.known_failure.is_some() {
                    " [known]"
                } else {
                    ""
                },
                r.failure.as_deref().unwrap_or("")
            );
        }
    }
    Ok(failures.is_empty())
}

/// The corpus `vrml/` folder that holds the given paths (for `testsuite.at`): the parent of the
/// first corpus folder found, else `$FACEKIT_CORPUS/vrml`.
fn vrml_root_for(paths: &[PathBuf]) -> PathBuf {
    for p in paths {
        let mut dir = if p.is_dir() {
            Some(p.as_path())
        } else {
            p.parent()
        };
        while let Some(d) = dir {
            if d.join("SOURCES.md").is_file() {
                return d.parent().unwrap_or(d).to_path_buf();
            }
            if d.join("openvrml-tests").is_dir() {
                return d.to_path_buf();
            }
            dir = d.parent();
        }
    }
    spec_tests::check::vrml_root_from_env().unwrap_or_else(|| PathBuf::from("."))
}
