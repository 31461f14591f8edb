//! Hostile face model files: messages quote the file's text bounded and
//! escaped (`mpeg4_fap::quote`), never a whole 10 MB string or a raw NUL.

use super::sample::sample_face;

/// The written sample with its second transform role replaced by `role`.
fn with_role(role: &str) -> String {
    let text = fat::format::write(&sample_face()).unwrap();
    let edited = text.replacen(
        "transformRoles [ \"Head\" \"LeftEye\" ]",
        &format!("transformRoles [ \"Head\" \"{role}\" ]"),
        1,
    );
    assert_ne!(edited, text, "the sample names a LeftEye role");
    edited
}

#[test]
fn a_10_mb_transform_role_with_a_nul_is_quoted_bounded_and_escaped() {
    let role = format!("No\0se{}", "x".repeat(10 << 20));
    let text = with_role(&role);
    let err = fat::format::read(&text, "hostile.wrl").unwrap_err();
    let msg = err.to_string();
    assert!(err.position().is_some(), "{msg}");
    assert!(msg.contains("transformRoles"), "{msg}");
    assert!(msg.contains("No\\0sexxx"), "{msg}");
    assert!(!msg.contains('\0'), "{msg:?}");
    assert!(msg.contains('…'), "{msg}");
    assert!(
        msg.len() < 400,
        "{} bytes: {}",
        msg.len(),
        &msg[..msg.floor_char_boundary(400)]
    );
}

/// A file's own PROTO declaration wins, so a file can declare `version` as
/// an MFString and fill it with 10 MB: the type error quotes the value.
#[test]
fn a_10_mb_string_where_numbers_belong_is_quoted_bounded() {
    let text = fat::format::write(&sample_face()).unwrap();
    let text = text.replacen("field SFInt32 version 1", "field MFString version []", 1);
    let at = text.rfind("version ").expect("a version field");
    let end = at + text[at..].find('\n').unwrap();
    let long = format!("version [ \"a\0b{}\" ]", "y".repeat(10 << 20));
    let bad = format!("{}{long}{}", &text[..at], &text[end..]);
    let err = fat::format::read(&bad, "hostile.wrl").unwrap_err();
    let msg = err.to_string();
    let head = &msg[..msg.floor_char_boundary(400)];
    assert!(err.position().is_some(), "{head}");
    assert!(msg.contains("version: expected an integer"), "{head}");
    assert!(msg.contains("a\\0byyy"), "{head}");
    assert!(!msg.contains('\0'), "{head:?}");
    assert!(msg.len() < 400, "{} bytes: {head}", msg.len());
}

/// A feature point label's parse error shows the label: quoted there too.
#[test]
fn a_10_mb_feature_point_label_with_a_nul_is_quoted_bounded_and_escaped() {
    let text = fat::format::write(&sample_face()).unwrap();
    let fdp = text.rfind("FaceKitFDP {").expect("an FDP node");
    let label = fdp + text[fdp..].find("\"2.1\"").expect("2.1 bound");
    let long = format!("\"2.\0{}\"", "z".repeat(10 << 20));
    let bad = format!("{}{long}{}", &text[..label], &text[label + 5..]);
    let err = fat::format::read(&bad, "hostile.wrl").unwrap_err();
    let msg = err.to_string();
    let head = &msg[..msg.floor_char_boundary(400)];
    assert!(err.position().is_some(), "{head}");
    assert!(msg.contains("2.\\0zzz"), "{head}");
    assert!(!msg.contains('\0'), "{head:?}");
    assert!(msg.len() < 400, "{} bytes: {head}", msg.len());
}

/// The model's own checks name meshes and transforms: a 10 MB name given
/// twice in `transformNames` is quoted in the duplicate-name error.
#[test]
fn a_10_mb_duplicate_transform_name_with_a_nul_is_quoted_bounded() {
    let m = sample_face();
    let text = fat::format::write(&m).unwrap();
    let name = format!("\"t\0{}\"", "w".repeat(10 << 20));
    let names = vec![name.as_str(); m.transforms.len()].join(" ");
    let at = text.rfind("FaceKitModel {").expect("a FaceKitModel node") + "FaceKitModel {".len();
    let bad = format!(
        "{}\n  transformNames [ {names} ]{}",
        &text[..at],
        &text[at..]
    );
    let err = fat::format::read(&bad, "hostile.wrl").unwrap_err();
    let msg = err.to_string();
    let head = &msg[..msg.floor_char_boundary(400)];
    assert!(err.position().is_some(), "{head}");
    assert!(msg.contains("names must be unique"), "{head}");
    assert!(msg.contains("t\\0www"), "{head}");
    assert!(!msg.contains('\0'), "{head:?}");
    assert!(msg.len() < 400, "{} bytes: {head}", msg.len());
}
