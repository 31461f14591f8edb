//! Runs the parser over the shared corpus (`$FACEKIT_CORPUS`; skip or fail by
//! `facekit-test-support`'s rule).

use facekit_test_support::corpus;

#[test]
fn corpus_summary() {
    let Some(dir) = corpus::root("corpus_summary") else {
        return;
    };
    let files = corpus::files(
        &corpus::folder(&dir, "vrml"),
        &[".wrl", ".x3dv", ".wrz", ".x3dvz", ".gz"],
    );
    let mut accepted = 0;
    let mut rejected = Vec::new();
    for f in &files {
        match vrml_parser::load(f) {
            Ok(doc) => {
                accepted += 1;
                let raw = std::fs::read(f).unwrap();
                if !raw.starts_with(&[0x1f, 0x8b])
                    && !raw.starts_with(&[0xff])
                    && !raw.starts_with(&[0xfe])
                {
                    assert!(
                        doc.write_lossless().as_bytes() == &raw[..],
                        "{}",
                        f.display()
                    );
                }
            }
            Err(e) => rejected.push(e.to_string()),
        }
    }
    for r in &rejected {
        eprintln!("REJECT {r}");
    }
    eprintln!(
        "accepted {accepted} rejected {} of {}",
        rejected.len(),
        files.len()
    );
    assert!(
        files.len() >= 600,
        "only {} corpus files found",
        files.len()
    );
}

/// Every corpus file as `(path, strict accepted, lenient accepted, lenient warnings)`.
fn both_modes(files: &[std::path::PathBuf]) -> Vec<(std::path::PathBuf, bool, bool, usize)> {
    files
        .iter()
        .map(|f| {
            let strict = vrml_parser::load(f).is_ok();
            let lenient = vrml_parser::load_with(f, &vrml_parser::Limits::lenient());
            let warnings = lenient.as_ref().map_or(0, |d| d.warnings().len());
            if let Ok(doc) = &lenient {
                // Lenient documents write back byte for byte too, and build a scene.
                let raw = std::fs::read(f).unwrap();
                let lossy = doc
                    .warnings()
                    .iter()
                    .any(|w| w.message.contains("does not write back"));
                if !lossy
                    && !raw.starts_with(&[0x1f, 0x8b])
                    && !raw.starts_with(&[0xff])
                    && !raw.starts_with(&[0xfe])
                {
                    assert!(
                        doc.write_lossless().as_bytes() == &raw[..],
                        "{}",
                        f.display()
                    );
                }
                doc.scene()
                    .unwrap_or_else(|e| panic!("{}: lenient scene: {e}", f.display()));
            }
            (f.clone(), strict, lenient.is_ok(), warnings)
        })
        .collect()
}

/// Issue 9: every corpus file that a browser loads is accepted in lenient mode. The browser is
/// X_ITE under Node (`fat/tests/xite`, installed by `scripts/install-test-deps`): a file it
/// loads is one it does not throw on (it logs what it reads past). Prints the shares accepted
/// in strict and lenient mode.
#[test]
fn every_file_a_browser_loads_is_accepted_in_lenient_mode() {
    let Some(dir) = corpus::root("every_file_a_browser_loads_is_accepted_in_lenient_mode") else {
        return;
    };
    let xite = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fat/tests/xite");
    let Some(()) = facekit_test_support::node::require(
        "every_file_a_browser_loads_is_accepted_in_lenient_mode",
        &xite,
        &["x_ite-node"],
    ) else {
        return;
    };
    let vrml = corpus::folder(&dir, "vrml");
    // Classic-encoded text files (X_ITE reads text; gzip and UTF-16 are left to the parser's
    // own tests).
    let files: Vec<std::path::PathBuf> = corpus::files(&vrml, &[".wrl", ".x3dv", ".WRL"])
        .into_iter()
        .filter(|f| {
            let head = std::fs::read(f)
                .map(|b| b[..b.len().min(4)].to_vec())
                .unwrap_or_default();
            head.starts_with(b"#") || head.starts_with(&[0xef, 0xbb, 0xbf])
        })
        .collect();
    assert!(files.len() >= 600, "only {} classic files", files.len());
    let out = std::process::Command::new("node")
        .current_dir(&xite)
        .args(["-r", "./preload.js", "parse.js"])
        .args(&files)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut loads = std::collections::HashMap::new();
    for line in stdout.lines().filter(|l| l.starts_with('{')) {
        let v: serde_json::Value = serde_json::from_str(line).expect("parse.js prints JSON");
        let file = v["file"].as_str().expect("file").to_string();
        loads.insert(file, v.get("error").is_none());
    }
    assert_eq!(loads.len(), files.len(), "X_ITE answered for every file");
    let results = both_modes(&files);
    let n = results.len() as f64;
    let strict = results.iter().filter(|r| r.1).count();
    let lenient = results.iter().filter(|r| r.2).count();
    let browser: Vec<_> = results
        .iter()
        .filter(|r| loads[&r.0.display().to_string()])
        .collect();
    let browser_lenient = browser.iter().filter(|r| r.2).count();
    let browser_strict = browser.iter().filter(|r| r.1).count();
    eprintln!(
        "corpus classic files: {} ; strict accepts {strict} ({:.1}%), lenient accepts {lenient} ({:.1}%); X_ITE loads {} of which strict accepts {browser_strict} ({:.1}%), lenient {browser_lenient} ({:.1}%)",
        results.len(),
        100.0 * strict as f64 / n,
        100.0 * lenient as f64 / n,
        browser.len(),
        100.0 * browser_strict as f64 / browser.len() as f64,
        100.0 * browser_lenient as f64 / browser.len() as f64,
    );
    let refused: Vec<String> = browser
        .iter()
        .filter(|r| !r.2)
        .map(|r| {
            let e = vrml_parser::load_with(&r.0, &vrml_parser::Limits::lenient()).unwrap_err();
            e.to_string()
        })
        .collect();
    assert!(
        refused.is_empty(),
        "{} files X_ITE loads are refused in lenient mode:\n  {}",
        refused.len(),
        refused.join("\n  ")
    );
    // Lenient mode is a superset of strict mode.
    assert!(results.iter().all(|r| r.2 || !r.1));
    assert!(browser.len() >= 500, "X_ITE loaded only {}", browser.len());
}
