//! Runs the parser over the shared corpus (`$FACEKIT_CORPUS`, default `../shared/corpus`).

use std::path::{Path, PathBuf};

fn corpus_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("FACEKIT_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus"));
    let alt = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus");
    for d in [dir, alt] {
        if d.join("vrml").is_dir() {
            return Some(d);
        }
    }
    if std::env::var_os("CI").is_some() {
        panic!("the corpus is missing (set FACEKIT_CORPUS)");
    }
    eprintln!("skipped: corpus not found (set FACEKIT_CORPUS)");
    None
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = rd.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else {
            let name = p.file_name().unwrap().to_string_lossy().to_lowercase();
            if [".wrl", ".x3dv", ".wrz", ".x3dvz", ".gz"]
                .iter()
                .any(|e| name.ends_with(e))
            {
                out.push(p);
            }
        }
    }
}

#[test]
fn corpus_summary() {
    let Some(dir) = corpus_dir() else { return };
    let mut files = Vec::new();
    walk(&dir.join("vrml"), &mut files);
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
