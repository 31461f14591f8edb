//! `facekit check` and lenient loading in `info`: diagnostics like a compiler, exit codes as
//! the README promises, EXTERNPROTO and Inline files read from the model's folder only.

use std::path::Path;
use std::process::{Command, Output};

fn facekit(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("facekit runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A folder removed when dropped.
struct Tmp(std::path::PathBuf);

impl Tmp {
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Tmp {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A world with a browser extension node, an unknown field, an Inline in a subfolder, an
/// Inline that climbs out of the folder and an EXTERNPROTO whose file is missing.
fn world(name: &str) -> Tmp {
    let tmp =
        Tmp(std::env::temp_dir().join(format!("facekit-check-{}-{name}", std::process::id())));
    let _ = std::fs::remove_dir_all(&tmp.0);
    let d = tmp.path().join("world");
    std::fs::create_dir_all(d.join("parts")).unwrap();
    std::fs::write(
        tmp.path().join("outside.wrl"),
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 ] } }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("a.wrl"),
        "#VRML V2.0 utf8\n\
         EXTERNPROTO Gone [ ] \"gone.wrl\"\n\
         Transform { children [\n\
         \x20 KambiNavigationInfo { headlight TRUE }\n\
         \x20 Shape { appearance Appearance { material Material { diffuseColor 1 0 0 mirror 0.5 } } geometry Box { } }\n\
         \x20 Inline { url \"parts/p.wrl\" }\n\
         \x20 Inline { url \"../outside.wrl\" }\n\
         \x20 Gone { }\n\
         ] }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("parts/p.wrl"),
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0, 1 1 0 ] } coordIndex [ 0 1 2 -1 1 3 2 -1 ] } }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("bad.wrl"),
        "#VRML V2.0 utf8\nGroup { children [ Box { } } ]\n",
    )
    .unwrap();
    tmp
}

#[test]
fn check_prints_warnings_like_a_compiler_and_exits_0() {
    let tmp = world("warnings");
    let d = tmp.path().join("world");
    let o = facekit(&d, &["check", "a.wrl"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{err}");
    assert!(
        out.contains("a.wrl:4:3: warning: expected a VRML97 node type"),
        "{out}"
    );
    assert!(
        out.contains("4 |   KambiNavigationInfo { headlight TRUE }\n  |   ^\n"),
        "{out}"
    );
    assert!(
        out.contains("a.wrl:5:74: warning:") && out.contains("'mirror'"),
        "{out}"
    );
    assert!(
        out.contains("a.wrl:7:3: warning: Inline not loaded"),
        "{out}"
    );
    assert!(out.contains("outside the model's folder"), "{out}");
    assert!(
        out.contains("a.wrl:2:1: warning: EXTERNPROTO 'Gone' not loaded"),
        "{out}"
    );
    assert!(
        err.contains("checked 1 file: 0 with errors, 4 warnings"),
        "{err}"
    );
}

#[test]
fn check_strict_and_malformed_files_exit_3_missing_ones_4() {
    let tmp = world("exit");
    let d = tmp.path().join("world");
    let o = facekit(&d, &["check", "--strict", "a.wrl"]);
    let (out, _) = text(&o);
    assert_eq!(o.status.code(), Some(3), "{out}");
    assert!(
        out.contains("a.wrl:4:3: error: expected a VRML97 node type"),
        "{out}"
    );
    let o = facekit(&d, &["check", "bad.wrl", "a.wrl"]);
    let (out, _) = text(&o);
    assert_eq!(o.status.code(), Some(3), "{out}");
    assert!(out.contains("bad.wrl:2:28: error: expected"), "{out}");
    assert!(
        out.contains("2 | Group { children [ Box { } } ]\n  |                            ^"),
        "{out}"
    );
    let o = facekit(&d, &["check", "a.wrl", "nope.wrl"]);
    assert_eq!(o.status.code(), Some(4));
}

#[test]
fn info_loads_leniently_with_the_inline_and_quiet_hides_the_warnings() {
    let tmp = world("info");
    let d = tmp.path().join("world");
    let o = facekit(&d, &["info", "a.wrl"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{err}");
    // The Inline in parts/ was read (its two triangles), the one outside was not.
    assert!(
        out.contains("4 vertices") && out.contains("2 triangles"),
        "{out}"
    );
    assert!(
        err.contains("a.wrl:4:3: expected a VRML97 node type"),
        "{err}"
    );
    assert!(err.contains("Inline not loaded"), "{err}");
    let o = facekit(&d, &["--quiet", "info", "a.wrl"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{err}");
    assert!(!err.contains("a.wrl:4:3"), "{err}");
}
