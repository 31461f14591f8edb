//! A file written by facekit and then edited by a person still reads, and
//! bad edits get errors with file, line and column.

use fat::FatTarget;
use glam::Vec3;

use super::sample::sample_face;

fn written() -> String {
    fat::format::write(&sample_face()).unwrap()
}

#[test]
fn comments_whitespace_and_changed_values_still_read() {
    let text = written();
    // A comment on its own line, one after a value, commas dropped, a value changed.
    let edited = text
        .replacen(
            "FaceKitFAT {\n  fap 3",
            "# the jaw, tuned by hand\nFaceKitFAT {\n  fap 3",
            1,
        )
        .replacen("0 -0.18 -0.01 ]", "0 -0.25 -0.01 ] # deeper", 1)
        .replacen("vertices [ 3 4 ]", "vertices [ 3\n 4 ] ", 1)
        .replacen("key [ 0 512 1024 ]", "key [ 0, 512, 1024 ]", 1);
    assert_ne!(edited, text);
    let m = fat::format::read(&edited, "edited.wrl").unwrap();
    let jaw = m
        .fats
        .iter()
        .find(|f| f.target == FatTarget::LowLevel(3))
        .unwrap();
    assert_eq!(jaw.meshes[0].displacements[5], Vec3::new(0.0, -0.25, -0.01));
    let mut expect = sample_face();
    expect.fats[0].meshes[0].displacements[5] = Vec3::new(0.0, -0.25, -0.01);
    assert_eq!(m, expect);
}

#[test]
fn extra_nodes_and_a_wrapping_transform_are_ignored() {
    let text = written()
        .replacen(
            "DEF head Transform {",
            "Viewpoint { position 0 0 3 }\nTransform { children [\nDEF head Transform {",
            1,
        )
        .replacen(
            "\nFaceKitModel {",
            "] }\nNavigationInfo { type \"EXAMINE\" }\nFaceKitModel {",
            1,
        );
    let m = fat::format::read(&text, "wrapped.wrl").unwrap();
    assert_eq!(m, sample_face());
}

#[test]
fn renaming_a_def_renames_the_mesh() {
    let text = written().replace("skin", "face_skin");
    let m = fat::format::read(&text, "renamed.wrl").unwrap();
    assert_eq!(m.meshes[0].name, "face_skin");
}

fn error_at(text: &str) -> (usize, usize, String) {
    let e = fat::format::read(text, "bad.wrl").unwrap_err();
    let (file, line, column) = e.position().unwrap_or_else(|| panic!("no position in {e}"));
    assert_eq!(file, "bad.wrl");
    (line, column, e.to_string())
}

fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

#[test]
fn a_missing_value_points_at_the_interpolator() {
    let text = written().replacen("0 -0.08 0, 0 -0.18 -0.01 ]", "0 -0.08 0 ]", 1);
    let (line, _, msg) = error_at(&text);
    assert_eq!(
        line,
        line_of(
            &text,
            "keyValue [ 0 0 0, 0 0 0,\n                   0 -0.05"
        ),
        "{msg}"
    );
    assert!(
        msg.contains("5 values; 3 keys × 2 vertices expected"),
        "{msg}"
    );
}

#[test]
fn a_border_out_of_order_names_the_table() {
    let text = written().replacen("key [ 0 512 1024 ]", "key [ 0 1024 512 ]", 1);
    let (line, column, msg) = error_at(&text);
    assert_eq!(
        line,
        line_of(
            &text,
            "    FaceKitMeshTable {\n      target USE skin\n      vertices [ 3 4 ]"
        ),
        "{msg}"
    );
    assert_eq!(column, 5);
    assert!(
        msg.contains("FAP 3 open_jaw") && msg.contains("not strictly increasing"),
        "{msg}"
    );
}

#[test]
fn syntax_and_semantic_errors_carry_positions() {
    let text = written().replacen("fap 3", "fap 3 }", 1);
    let (line, column, msg) = error_at(&text);
    // The stray brace closes the FAT; the parser stops at the next field name.
    assert_eq!((line, column), (line_of(&text, "fap 3 }") + 1, 3), "{msg}");
    assert!(msg.contains("meshTables"), "{msg}");

    let text = written().replacen("fap 3", "fap 99", 1);
    let (_, _, msg) = error_at(&text);
    assert!(msg.contains("FAP 99"), "{msg}");

    let text = written().replacen(
        "transformRoles [ \"Head\" \"LeftEye\" ]",
        "transformRoles [ \"Head\" \"Nose\" ]",
        1,
    );
    let (line, _, msg) = error_at(&text);
    assert_eq!(line, line_of(&text, "transformRoles [ \"Head\""), "{msg}");
    assert!(msg.contains("\"Nose\""), "{msg}");

    let text = written().replacen("vertex [ 4 3 0 2 0 5 ]", "vertex [ 4 3 0 2 0 ]", 1);
    let (_, _, msg) = error_at(&text);
    assert!(msg.contains("featurePoints"), "{msg}");

    let text = "#VRML V2.0 utf8\nShape { }\n";
    let (line, column, msg) = error_at(text);
    assert_eq!((line, column), (1, 1));
    assert!(msg.contains("FaceKitModel"), "{msg}");
}

#[test]
fn crlf_line_ends_and_a_bom_still_read() {
    let text = written().replace('\n', "\r\n");
    assert_eq!(fat::format::read(&text, "crlf.wrl").unwrap(), sample_face());
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend_from_slice(written().as_bytes());
    assert_eq!(fat::format::read(&bytes, "bom.wrl").unwrap(), sample_face());
}
