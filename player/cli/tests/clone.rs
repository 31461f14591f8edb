//! `facekit clone` and `facekit fdp suggest`: a clone that works, a target
//! without feature points named and refused, suggested points used as an FDP.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn facekit(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("facekit runs")
}

/// A folder removed when dropped.
struct Tmp(PathBuf);

impl Drop for Tmp {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tmp(name: &str) -> Tmp {
    let t = Tmp(std::env::temp_dir().join(format!("facekit-clone-{}-{name}", std::process::id())));
    let _ = std::fs::remove_dir_all(&t.0);
    std::fs::create_dir_all(&t.0).unwrap();
    t
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn clone_copies_every_table_and_suggested_points_serve_as_the_targets_fdp() {
    let t = tmp("ok");
    let d = &t.0;
    let o = facekit(d, &["convert", "demo", "face.wrl"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = facekit(d, &["clone", "demo", "face.wrl", "--out", "cloned.wrl"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("cloned 86 FATs"), "{out}");
    let o = facekit(d, &["info", "cloned.wrl"]);
    let info = String::from_utf8_lossy(&o.stdout);
    assert!(info.contains("86 tables"), "{info}");

    let o = facekit(d, &["fdp", "suggest", "face.wrl", "--out", "points.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(d.join("points.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let fdp = std::fs::read_to_string(d.join("points.fdp")).unwrap();
    assert!(fdp.lines().any(|l| l.starts_with("9.3 ")), "{fdp}");
    let o = facekit(
        d,
        &[
            "clone",
            "demo",
            "face.wrl",
            "--target-fdp",
            "points.fdp",
            "--out",
            "cloned2.wrl",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_target_without_feature_points_is_refused_naming_them() {
    let t = tmp("bare");
    let d = &t.0;
    std::fs::write(
        d.join("plain.wrl"),
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 ] } }\n",
    )
    .unwrap();
    let o = facekit(d, &["clone", "demo", "plain.wrl", "--out", "cloned.wrl"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("9.3") && e.contains("8.3") && e.contains("--target-fdp"),
        "{e}"
    );
    assert!(!d.join("cloned.wrl").exists());
    let o = facekit(d, &["clone", "demo", "--out", "x.wrl"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// PNG width and height from the IHDR chunk.
fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes(png[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn compare_renders_the_source_and_the_clone_side_by_side() {
    let t = tmp("compare");
    let d = &t.0;
    let o = facekit(d, &["convert", "demo", "face.wrl"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let args = [
        "clone",
        "demo",
        "face.wrl",
        "--out",
        "cloned.wrl",
        "--compare",
        "pair.png",
        "--cell",
        "48",
    ];
    let o = facekit(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    // Two rows (source, clone) of seven cells (neutral and six poses).
    let (w, h) = png_size(&std::fs::read(d.join("pair.png")).unwrap());
    assert!(
        w > 7 * 48 && w < 8 * 48 && h > 2 * 48 && h < 3 * 48,
        "{w} x {h}"
    );
    assert!(d.join("cloned.wrl").exists());

    // A picture that is not a PNG is refused before anything is written.
    let o = facekit(
        d,
        &[
            "clone",
            "demo",
            "face.wrl",
            "--out",
            "c2.wrl",
            "--compare",
            "pair.jpg",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("pair.jpg"), "{}", stderr(&o));
    assert!(!d.join("c2.wrl").exists());
}
