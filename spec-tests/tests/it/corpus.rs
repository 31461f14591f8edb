//! The runner over each corpus folder: every expectation holds, except the recorded known
//! failures of the parser (a known failure that starts to hold is reported, not failed).

use std::path::PathBuf;

use spec_tests::{Expectations, Record, check_all, corpus, summarise, summary_table};

/// The corpus `vrml/` folder, or `None` (after a note) when neither
/// `FACEKIT_CORPUS` nor `CI` is set; with either set, a missing corpus or
/// `vrml/` folder fails `test` (`facekit-test-support`'s rule).
fn vrml_root(test: &str) -> Option<PathBuf> {
    let root = facekit_test_support::corpus::root(test)?;
    Some(facekit_test_support::corpus::folder(&root, "vrml"))
}

/// Runs one corpus folder and checks the outcome; returns the records for more checks.
fn run_folder(folder: &str, floor: usize) -> Option<Vec<Record>> {
    let vrml = vrml_root(folder)?;
    facekit_test_support::corpus::folder(&vrml, folder);
    let ex = Expectations::bundled(&vrml).expect("expectations.toml and testsuite.at load");
    let files = corpus::discover(&[vrml.join(folder)]).expect("the folder lists");
    let records = check_all(&files, &ex);
    let summary = summarise(&records);
    eprint!("{}", summary_table(&summary));
    let s = summary.get(folder).cloned().unwrap_or_default();
    assert!(
        s.checked >= floor,
        "{folder}: only {} classic files were checked, expected at least {floor}",
        s.checked
    );
    let unexpected: Vec<String> = records
        .iter()
        .filter(|r| !r.held() && r.known_failure.is_none())
        .map(|r| format!("{}: {}", r.file.key, r.failure.as_deref().unwrap_or("")))
        .collect();
    let stale: Vec<&str> = records
        .iter()
        .filter(|r| r.held() && r.known_failure.is_some())
        .map(|r| r.file.key.as_str())
        .collect();
    assert!(
        unexpected.is_empty(),
        "{folder}: {} expectation(s) did not hold:\n  {}",
        unexpected.len(),
        unexpected.join("\n  ")
    );
    // A parser fix makes a known failure hold; say so loudly, but do not fail the parser's
    // landing for it (the entry is then removed from expectations.toml).
    for key in &stale {
        crate::loud(&format!(
            "NOTE: known failure {key} now holds; remove it from expectations.toml"
        ));
    }
    for r in records.iter().filter(|r| !r.held()) {
        eprintln!(
            "known failure {}: {} ({})",
            r.file.key,
            r.failure.as_deref().unwrap_or(""),
            r.known_failure.as_deref().unwrap_or("")
        );
    }
    Some(records)
}

#[test]
fn xj3d_parsetest() {
    let Some(records) = run_folder("xj3d-parsetest", 600) else {
        return;
    };
    // The error_handling negatives (classic-encoded ones) are all checked.
    let negatives = records
        .iter()
        .filter(|r| r.file.key.starts_with("xj3d-parsetest/error_handling/"))
        .filter(|r| r.status != spec_tests::Status::Skipped)
        .count();
    assert!(
        negatives >= 14,
        "only {negatives} error_handling files checked"
    );
}

#[test]
fn openvrml_tests() {
    let Some(records) = run_folder("openvrml-tests", 56) else {
        return;
    };
    // Every file testsuite.at names was found and checked.
    let vrml = vrml_root("openvrml_tests").expect("present: run_folder found it");
    let ex = Expectations::bundled(&vrml).unwrap();
    let named: Vec<&str> = ex.testsuite_cases().map(|(k, _)| k).collect();
    assert!(
        named.len() >= 38,
        "testsuite.at gave only {} cases",
        named.len()
    );
    for key in named {
        assert!(
            records.iter().any(|r| r.file.key == key),
            "testsuite.at names {key}, which the corpus folder does not have"
        );
    }
}

#[test]
fn assimp_wrl() {
    run_folder("assimp-wrl", 4);
}

#[test]
fn threejs_vrml() {
    run_folder("threejs-vrml", 6);
}

/// Every `[[file]]` and `[[known_failure]]` entry names a file that exists, so a typo cannot
/// silently leave a file on the default expectation.
#[test]
fn expectation_entries_name_real_files() {
    let Some(vrml) = vrml_root("expectation_entries_name_real_files") else {
        return;
    };
    let ex = Expectations::bundled(&vrml).unwrap();
    let mut n = 0;
    for key in ex.file_keys().chain(ex.known_failures().map(|(k, _)| k)) {
        assert!(
            vrml.join(key).is_file(),
            "expectations.toml names {key}, which does not exist"
        );
        n += 1;
    }
    assert!(n >= 50, "only {n} entries");
}
