//! The shared corpus (`$FACEKIT_CORPUS`, the folder holding `fap/`,
//! `faces/`, `vrml/` ...) and the files in it.
//!
//! [`root`] applies the crate's skip-or-fail rule; once a root is found the
//! corpus was asked for, so every other function here fails the test when
//! the folder or file it names is missing.

use std::path::{Path, PathBuf};

/// The variable that names the corpus root.
pub const VAR: &str = "FACEKIT_CORPUS";

/// Whether a missing corpus fails the test: `FACEKIT_CORPUS` or `CI` set.
pub fn required() -> bool {
    std::env::var_os(VAR).is_some() || crate::in_ci()
}

/// The corpus root for `test`: `$FACEKIT_CORPUS` (a relative path is taken
/// from the workspace root, since cargo runs each test in its crate's
/// folder). `None`, after a note, when neither `FACEKIT_CORPUS` nor `CI` is
/// set; a panic naming the variable's value when either is set and the
/// folder is missing.
#[track_caller]
pub fn root(test: &str) -> Option<PathBuf> {
    locate(
        test,
        std::env::var_os(VAR).map(PathBuf::from),
        crate::in_ci(),
    )
}

/// [`root`] with the environment given: `given` is `FACEKIT_CORPUS`.
#[track_caller]
fn locate(test: &str, given: Option<PathBuf>, ci: bool) -> Option<PathBuf> {
    let Some(given) = given else {
        crate::skip_or_fail(
            test,
            &format!(
                "the corpus is missing: {VAR} is not set (set it to the shared corpus folder, \
                 e.g. /work/shared/corpus)"
            ),
            ci,
        );
        return None;
    };
    let dir = if given.is_relative() {
        crate::workspace_root().join(&given)
    } else {
        given.clone()
    };
    assert!(
        dir.is_dir(),
        "{test}: the corpus is missing: {VAR}={} is not a folder (looked for {})",
        given.display(),
        dir.display()
    );
    Some(dir)
}

/// `root/rel`, which must exist (file or folder).
#[track_caller]
pub fn path(root: &Path, rel: &str) -> PathBuf {
    let p = root.join(rel);
    assert!(
        p.exists(),
        "the corpus has no {rel} (looked for {})",
        p.display()
    );
    p
}

/// The folder `root/rel`, which must exist.
#[track_caller]
pub fn folder(root: &Path, rel: &str) -> PathBuf {
    let p = root.join(rel);
    assert!(
        p.is_dir(),
        "the corpus has no folder {rel} (looked for {})",
        p.display()
    );
    p
}

/// The bytes of `root/rel`; a missing file fails the test.
#[track_caller]
pub fn read(root: &Path, rel: &str) -> Vec<u8> {
    let p = root.join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read corpus file {}: {e}", p.display()))
}

/// Every file under `dir` (recursively) whose name ends, ignoring ASCII
/// case, with one of `suffixes` (`".wrl"`, `".wrl.gz"`), sorted by path.
/// The folder must exist; unreadable entries fail the test.
#[track_caller]
pub fn files(dir: &Path, suffixes: &[&str]) -> Vec<PathBuf> {
    assert!(dir.is_dir(), "no corpus folder {}", dir.display());
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d)
            .unwrap_or_else(|e| panic!("cannot list corpus folder {}: {e}", d.display()));
        for e in entries {
            let p = e
                .unwrap_or_else(|e| panic!("cannot list corpus folder {}: {e}", d.display()))
                .path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().to_ascii_lowercase())
                    .unwrap_or_default();
                if suffixes
                    .iter()
                    .any(|s| name.ends_with(&s.to_ascii_lowercase()))
                {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

/// The files directly in `root/rel` whose names end with `suffix` (ASCII
/// case ignored), as `(file name, bytes)` sorted by name: what importers of
/// a set of files (MorphFaces) take. The folder must exist.
#[track_caller]
pub fn named_files(root: &Path, rel: &str, suffix: &str) -> Vec<(String, Vec<u8>)> {
    let dir = folder(root, rel);
    let entries = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list corpus folder {}: {e}", dir.display()));
    let mut out: Vec<(String, Vec<u8>)> = entries
        .map(|e| {
            e.unwrap_or_else(|e| panic!("cannot list corpus folder {}: {e}", dir.display()))
                .path()
        })
        .filter(|p| p.is_file())
        .filter_map(|p| {
            let name = p.file_name()?.to_string_lossy().into_owned();
            let wanted = name
                .to_ascii_lowercase()
                .ends_with(&suffix.to_ascii_lowercase());
            wanted.then(|| {
                let bytes = std::fs::read(&p)
                    .unwrap_or_else(|e| panic!("cannot read corpus file {}: {e}", p.display()));
                (name, bytes)
            })
        })
        .collect();
    out.sort();
    out
}

/// Every `.fap` file under the corpus's `fap/` folder, sorted.
#[track_caller]
pub fn fap_files(root: &Path) -> Vec<PathBuf> {
    files(&folder(root, "fap"), &[".fap"])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_finds_suffixes_recursively_sorted_and_ignoring_case() {
        let dir = std::env::temp_dir().join(format!("corpus-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("b/c")).unwrap();
        for f in ["a.fap", "b/c/d.FAP", "b/e.txt", "b/f.wrl.gz", "z.fap.txt"] {
            std::fs::write(dir.join(f), b"").unwrap();
        }
        let got: Vec<String> = files(&dir, &[".fap", ".wrl.gz"])
            .iter()
            .map(|p| p.strip_prefix(&dir).unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(got, ["a.fap", "b/c/d.FAP", "b/f.wrl.gz"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn no_variable_and_no_ci_skips() {
        assert_eq!(locate("t", None, false), None);
    }

    #[test]
    #[should_panic(expected = "t: the corpus is missing: FACEKIT_CORPUS is not set")]
    fn no_variable_in_ci_fails() {
        locate("t", None, true);
    }

    #[test]
    #[should_panic(
        expected = "t: the corpus is missing: FACEKIT_CORPUS=/no/such/corpus is not a folder"
    )]
    fn a_variable_naming_no_folder_fails_outside_ci_too() {
        locate("t", Some(PathBuf::from("/no/such/corpus")), false);
    }

    #[test]
    fn a_relative_variable_is_taken_from_the_workspace_root() {
        let found = locate("t", Some(PathBuf::from("spec-tests/support")), false).unwrap();
        assert!(found.join("src/corpus.rs").is_file(), "{}", found.display());
    }

    #[test]
    #[should_panic(expected = "the corpus has no folder fap")]
    fn a_missing_corpus_folder_fails() {
        fap_files(std::env::temp_dir().join("no-such-corpus").as_path());
    }
}
