//! Lossless writing and one-field edits.

use vrml_parser::{FieldValue, parse};

use crate::fixture;

const FIXTURES: &[&str] = &[
    "all_fields.wrl",
    "crlf.wrl",
    "bom.wrl",
    "protos.wrl",
    "scene.x3dv",
    "morph.wrl",
];

#[test]
fn every_fixture_writes_back_byte_for_byte() {
    for name in FIXTURES {
        let (text, doc) = fixture(name);
        assert_eq!(doc.write_lossless(), text, "{name}");
    }
}

#[test]
fn editing_one_field_rewrites_only_its_bytes() {
    let (text, mut doc) = fixture("morph.wrl");
    let coord = doc.find_def("FaceCoord").unwrap().id();
    let before = doc
        .find_def("FaceCoord")
        .unwrap()
        .fields()
        .next()
        .unwrap()
        .value_span();
    let pts = vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
    ];
    doc.set_field(coord, "point", &FieldValue::MFVec3f(pts.clone()))
        .unwrap();
    let out = doc.write_lossless();
    let new_value = "[ 0 0 0, 2 0 0, 2 2 0, 0 2 0 ]";
    assert_eq!(&out[..before.start], &text[..before.start]);
    assert_eq!(
        &out[before.start..before.start + new_value.len()],
        new_value
    );
    assert_eq!(&out[before.start + new_value.len()..], &text[before.end..]);
    assert_eq!(
        doc.find_def("FaceCoord").unwrap().field("point"),
        Some(FieldValue::MFVec3f(pts))
    );
    // A field that was not written is added before the closing brace.
    let clock = doc.find_def("Clock").unwrap().id();
    doc.set_field(clock, "enabled", &FieldValue::SFBool(false))
        .unwrap();
    assert!(doc.write_lossless().contains("loop TRUE enabled FALSE }"));
    // Wrong types and unknown fields are refused, leaving the document as it was.
    let kept = doc.write_lossless();
    assert!(
        doc.set_field(clock, "loop", &FieldValue::SFFloat(1.0))
            .is_err()
    );
    assert!(
        doc.set_field(clock, "lop", &FieldValue::SFBool(true))
            .is_err()
    );
    assert!(doc.set_field_text(clock, "loop", "MAYBE").is_err());
    assert_eq!(doc.write_lossless(), kept);
    // Node values through text.
    let face = doc.find_def("Face").unwrap().id();
    // Dropping the DEF that a ROUTE names is refused.
    let e = doc
        .set_field_text(face, "children", "[ Shape { geometry Sphere { } } ]")
        .unwrap_err();
    assert_eq!(e.found, "'FaceCoord'");
    doc.set_field_text(
        face,
        "children",
        "Shape { geometry PointSet { coord DEF FaceCoord Coordinate { } } }",
    )
    .unwrap();
    assert_eq!(
        doc.find_def("Face").unwrap().child_nodes()[0].type_name(),
        "Shape"
    );
    assert_eq!(doc.find_def("FaceCoord").unwrap().field("point"), None);
}

#[test]
fn number_spellings_and_comments_survive() {
    let text = "#VRML V2.0 utf8\n# head\nTransform { # why\n  translation 1.000 +2e0 0x0A # hex is not a float\n}\n";
    // 0x0A in a float field is an error; the spelling test uses decimal forms.
    assert!(parse(text, "t.wrl").is_err());
    let text = text.replace("0x0A", ".30");
    let doc = parse(&text, "t.wrl").unwrap();
    assert_eq!(doc.write_lossless(), text);
    let f = doc.roots().next().unwrap().fields().next().unwrap();
    assert_eq!(f.value_text(), "1.000 +2e0 .30");
}

#[test]
fn pretty_print_parses_back_equal_in_meaning() {
    for name in FIXTURES {
        let (_, doc) = fixture(name);
        let pretty = doc.to_pretty();
        let again =
            parse(&pretty, "pretty.wrl").unwrap_or_else(|e| panic!("{name}: {e}\n{pretty}"));
        assert!(again.same_meaning(&doc), "{name}:\n{pretty}");
        assert_eq!(
            again.to_pretty(),
            pretty,
            "{name}: the canonical form is a fixed point"
        );
    }
}

#[test]
fn same_meaning_sees_value_changes() {
    let (_, doc) = fixture("morph.wrl");
    let mut other = doc.clone();
    let id = other.find_def("Smile").unwrap().id();
    other
        .set_field(id, "key", &FieldValue::MFFloat(vec![0.0, 0.5]))
        .unwrap();
    assert!(!doc.same_meaning(&other));
    let spaced = parse(
        &doc.write_lossless()
            .replace("key [ 0 1 ]", "key [ 0.0,1.0 ] # same"),
        "s.wrl",
    )
    .unwrap();
    assert!(doc.same_meaning(&spaced));
}

#[test]
fn script_declarations_can_be_edited() {
    let (_, mut doc) = fixture("all_fields.wrl");
    let s = doc.find_def("S").unwrap().id();
    doc.set_field(s, "i", &vrml_parser::FieldValue::SFInt32(-5))
        .unwrap();
    assert!(doc.write_lossless().contains("field SFInt32 i -5\n"));
    assert_eq!(
        doc.find_def("S").unwrap().field("i"),
        Some(vrml_parser::FieldValue::SFInt32(-5))
    );
    assert!(
        doc.set_field(s, "set_f", &vrml_parser::FieldValue::SFFloat(1.0))
            .is_err(),
        "an eventIn has no value"
    );
    let ev = doc
        .find_def("S")
        .unwrap()
        .fields()
        .find(|f| f.name() == "set_f")
        .unwrap();
    assert_eq!(ev.value(), None);
}
