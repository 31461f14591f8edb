//! An FDP label that names no feature point (`2.99`, `99.99`) is an error
//! with file, line, column and the valid range, in every reader that takes
//! labels: the visage text FDP, the Xface XML FDP, .obj + .fdp, and the
//! face model file's `featurePoints` / `positionPoints`. (The BIFS FDP's
//! `featurePointsCoord` carries no labels: its 84 points are positional
//! and their count is checked.)

use fat::import::ImportErrorKind;
use fat::import::visage_fdp::{self, parse_visage_fdp};
use fat::import::xface_fdp;

use crate::corpus::fixture;

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from} not in the fixture");
    text.replacen(from, to, 1)
}

#[test]
fn the_visage_fdp_names_an_unknown_point_where_it_is() {
    for (label, range) in [
        ("2.99", "2.1..=2.14"),
        ("99.99", "2..=11"),
        ("12.40", "12.1..=12.15"),
    ] {
        let text = format!("1.0 x.fdp\n2.1 0 0 0 0.1\n  {label} 0 0 0 0.2\n");
        let e = parse_visage_fdp(text.as_bytes(), "x.fdp").unwrap_err();
        assert!(
            matches!(e.kind, ImportErrorKind::UnknownFeaturePoint(_)),
            "{e}"
        );
        assert_eq!((e.line(), e.column()), (Some(3), Some(3)), "{e}");
        let msg = e.to_string();
        assert!(msg.starts_with("x.fdp:3:3:"), "{msg}");
        assert!(msg.contains(label) && msg.contains(range), "{msg}");
    }
    // visage's own non-standard groups still read.
    parse_visage_fdp(b"1.0 c.fdp\n12.1 0 0 0 0.3\n14.2 0 0 0 0.4\n", "c.fdp").unwrap();
}

#[test]
fn obj_with_a_visage_fdp_names_an_unknown_point() {
    let o = fixture("face-small.obj");
    let f = String::from_utf8(fixture("face-small.fdp")).unwrap();
    let bad = replace_once(&f, "\n2.2 ", "\n2.99 ");
    let line = bad.lines().position(|l| l.starts_with("2.99")).unwrap() + 1;
    let e = visage_fdp::import_obj(&[("face-small.obj", &o)], &[], bad.as_bytes(), "face.fdp")
        .unwrap_err();
    assert!(
        matches!(e.kind, ImportErrorKind::UnknownFeaturePoint(_)),
        "{e}"
    );
    assert_eq!((e.line(), e.column()), (Some(line), Some(1)), "{e}");
    assert!(
        e.to_string().contains("group 2 has points 2.1..=2.14"),
        "{e}"
    );
}

#[test]
fn the_xface_fdp_names_an_unknown_point_where_it_is() {
    let good = String::from_utf8(fixture("face-small-xface.fdp")).unwrap();
    let o = fixture("face-small.obj");
    for label in ["99.99", "2.99"] {
        let bad = replace_once(&good, "name=\"8.3\"", &format!("name=\"{label}\""));
        let line = bad.lines().position(|l| l.contains(label)).unwrap() + 1;
        let e = xface_fdp::import_obj(bad.as_bytes(), "x.fdp", &[("face-small.wrl_0", &o)], &[])
            .unwrap_err();
        assert!(
            matches!(e.kind, ImportErrorKind::UnknownFeaturePoint(_)),
            "{e}"
        );
        assert_eq!(e.line(), Some(line), "{e}");
        assert!(e.column().is_some(), "{e}");
        assert!(e.to_string().contains(label), "{e}");
    }
}

#[test]
fn the_face_model_file_names_an_unknown_point_where_it_is() {
    let text = fat::format::write(&crate::format::sample::sample_face()).unwrap();
    let at = text
        .rfind("featurePoints [")
        .expect("the sample has feature points");
    let first = text[at..].find('"').unwrap() + at;
    let end = text[first + 1..].find('"').unwrap() + first + 1;
    let bad = format!("{}\"99.99\"{}", &text[..first], &text[end + 1..]);
    let e = fat::format::read(&bad, "bad.wrl").unwrap_err();
    let (file, line, _) = e.position().expect("a position");
    assert_eq!(file, "bad.wrl");
    assert_eq!(line, text[..first].matches('\n').count() + 1);
    assert!(
        e.to_string().contains("feature point 99.99 does not exist"),
        "{e}"
    );
}
