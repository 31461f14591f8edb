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
