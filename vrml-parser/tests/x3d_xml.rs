//! The X3D XML encoding (ISO/IEC 19776-1): read into the same document and scene as the
//! classic encoding, with errors and warnings at the XML file's line and column.

use std::io::Write;
use std::path::PathBuf;

use facekit_test_support::corpus;
use vrml_parser::{Error, ErrorKind, Limits, ParseError, parse, parse_bytes};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/x3d")
        .join(name)
}

fn gz(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

/// A one-file X3D document around `scene` (the Scene's content), strict.
fn x3d(scene: &str) -> Result<vrml_parser::Document, ParseError> {
    parse(&xml_text(scene), "t.x3d")
}

fn xml_text(scene: &str) -> String {
    format!(
        "<?xml version='1.0'?>\n<X3D profile='Immersive' version='3.3'>\n<Scene>\n{scene}\n</Scene>\n</X3D>\n"
    )
}

/// Line and column (1-based, characters) of the first `needle` in `text`, plus `skip` chars.
fn pos(text: &str, needle: &str, skip: usize) -> (usize, usize) {
    let at = text.find(needle).expect("needle") + skip;
    vrml_parser::line_col(text, at)
}

#[test]
fn xml_and_classic_encodings_give_the_same_document_meaning() {
    let xml = vrml_parser::load(data("world.x3d")).unwrap();
    let classic = vrml_parser::load(data("world.x3dv")).unwrap();
    assert!(xml.is_xml());
    assert!(!classic.is_xml());
    // Same nodes, fields, values, PROTO expansion, ROUTEs, profile, components, units, metas.
    assert!(xml.same_meaning(&classic));
    let scene = xml.scene().unwrap();
    assert_eq!(scene.routes.len(), 2);
    // DEF/USE: the USE'd Shape is the same node as the DEF'd one.
    let cube: Vec<_> = scene
        .nodes
        .iter()
        .filter(|n| n.def.as_deref() == Some("Cube"))
        .collect();
    assert_eq!(cube.len(), 1);
    assert!(xml.warnings().is_empty(), "{:?}", xml.warnings());
}

#[test]
fn gzipped_x3dz_reads_like_the_xml() {
    let bytes = std::fs::read(data("world.x3d")).unwrap();
    let doc = parse_bytes(&gz(&bytes), "world.x3dz", &Limits::default()).unwrap();
    let plain = vrml_parser::load(data("world.x3d")).unwrap();
    assert!(doc.is_xml() && doc.same_meaning(&plain));
}

#[test]
fn xml_that_is_not_well_formed_fails_at_its_line_and_column() {
    let text =
        "<?xml version='1.0'?>\n<X3D profile='Full'>\n<Scene>\n  <Group>\n</Scene>\n</X3D>\n";
    let e = parse(text, "bad.x3d").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Syntax);
    assert_eq!(e.file, "bad.x3d");
    assert_eq!(e.line, 5, "{e}");
}

#[test]
fn value_errors_point_into_the_attribute() {
    // Not a number: refused before transcoding, at the value.
    let text = xml_text("<Transform translation='1 2 x'/>");
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(e.kind, ErrorKind::TypeMismatch, "{e}");
    assert_eq!((e.line, e.column), pos(&text, "1 2 x", 0), "{e}");
    // Too few numbers: the classic parser's error, mapped back into the value.
    let text = xml_text("<Transform scale='1 2'/>");
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(e.kind, ErrorKind::TypeMismatch, "{e}");
    let (line, col) = pos(&text, "1 2'", 0);
    assert_eq!(e.line, line, "{e}");
    assert!((col..col + 4).contains(&e.column), "{e} vs {col}");
    // A boolean that is not one.
    let text = xml_text("<Box solid='yes'/>");
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::TypeMismatch, 4, 13),
        "{e}"
    );
    // A value cannot smuggle structure into the transcoding.
    let text = xml_text("<Transform translation='1 2 3 } Box {'/>");
    assert_eq!(
        parse(&text, "t.x3d").unwrap_err().kind,
        ErrorKind::TypeMismatch
    );
    let text = xml_text("<Transform DEF='a b'/>");
    assert_eq!(parse(&text, "t.x3d").unwrap_err().kind, ErrorKind::Syntax);
}

#[test]
fn names_are_checked_where_they_are_written() {
    let text = xml_text("<Group>\n  <Bogus size='1'/>\n</Group>");
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::UnknownNodeType, 5, 4),
        "{e}"
    );
    let text = xml_text("<Box sise='1 1 1'/>");
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::UnknownField, 4, 6),
        "{e}"
    );
    let text = xml_text("<Group>\n  <Shape USE='Nope'/>\n</Group>");
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(e.kind, ErrorKind::UndefinedName, "{e}");
    assert_eq!((e.line, e.column), pos(&text, "Nope", 0), "{e}");
    let text = xml_text(
        "<TimeSensor DEF='C'/>\n<Transform DEF='T'/>\n<ROUTE fromNode='C' fromField='fraction_changed' toNode='T' toField='set_translation'/>",
    );
    let e = parse(&text, "t.x3d").unwrap_err();
    assert_eq!(e.kind, ErrorKind::BadRoute, "{e}");
    assert_eq!(e.line, 6, "{e}");
    let e = parse("<?xml version='1.0'?>\n<Scene/>\n", "t.x3d").unwrap_err();
    assert_eq!((e.kind, e.line), (ErrorKind::Header, 2), "{e}");
}

#[test]
fn containers_are_the_defaults_or_what_containerfield_names() {
    let doc = x3d(
        "<LOD range='10'>\n  <Shape containerField='level'><Box/></Shape>\n  <Shape containerField='level'><Sphere/></Shape>\n</LOD>\n\
         <Shape><Appearance><TextureTransform scale='2 2'/></Appearance><Text string='\"a\" \"b\"'><FontStyle size='2'/></Text></Shape>",
    )
    .unwrap();
    let scene = doc.scene().unwrap();
    let lod = scene.nodes.iter().find(|n| n.type_name == "LOD").unwrap();
    assert!(matches!(lod.field("level"), Some(vrml_parser::FieldValue::MFNode(v)) if v.len() == 2));
    let text = scene.nodes.iter().find(|n| n.type_name == "Text").unwrap();
    assert!(matches!(
        text.field("fontStyle"),
        Some(vrml_parser::FieldValue::SFNode(Some(_)))
    ));
    let app = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "Appearance")
        .unwrap();
    assert!(matches!(
        app.field("textureTransform"),
        Some(vrml_parser::FieldValue::SFNode(Some(_)))
    ));
}

#[test]
fn scripts_keep_their_fields_and_inline_code() {
    let doc = x3d(
        "<Script DEF='S' directOutput='true'>\n<field name='n' type='SFInt32' accessType='initializeOnly' value='3'/>\n\
         <field name='out' type='SFFloat' accessType='outputOnly'/>\n<![CDATA[ecmascript: function initialize() { out = n; }]]>\n</Script>",
    )
    .unwrap();
    let scene = doc.scene().unwrap();
    let s = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "Script")
        .unwrap();
    match s.field("url") {
        Some(vrml_parser::FieldValue::MFString(u)) => {
            assert!(
                u[0].starts_with("ecmascript:") && u[0].contains("out = n;"),
                "{u:?}"
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(s.field("n"), Some(&vrml_parser::FieldValue::SFInt32(3)));
}

#[test]
fn lenient_mode_reads_what_browsers_read_with_warnings_at_xml_positions() {
    let text = xml_text(
        "<NavigationInfo type='EXAMINE'/>\n<Group>\n  <Bogus/>\n  <Shape><Box/></Shape>\n</Group>",
    );
    assert_eq!(
        parse(&text, "t.x3d").unwrap_err().kind,
        ErrorKind::TypeMismatch
    );
    let doc = parse_bytes(text.as_bytes(), "t.x3d", &Limits::lenient()).unwrap();
    let w: Vec<(usize, usize)> = doc.warnings().iter().map(|w| (w.line, w.column)).collect();
    assert_eq!(w, vec![(4, 23), (6, 4)], "{:?}", doc.warnings());
    let scene = doc.scene().unwrap();
    let nav = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "NavigationInfo")
        .unwrap();
    assert_eq!(
        nav.field("type"),
        Some(&vrml_parser::FieldValue::MFString(vec!["EXAMINE".into()]))
    );
    assert!(scene.nodes.iter().any(|n| n.type_name == "Box"));
    assert!(!scene.nodes.iter().any(|n| n.type_name == "Bogus"));
}

#[test]
fn hostile_xml_is_refused_quickly() {
    // Entity declarations (the way a small XML file expands to gigabytes) are refused.
    let text = "<?xml version='1.0'?>\n<!DOCTYPE X3D [ <!ENTITY a 'aaaaaaaa'> ]>\n<X3D profile='Full'><Scene/></X3D>";
    let e = parse(text, "t.x3d").unwrap_err();
    assert_eq!((e.kind, e.line), (ErrorKind::Syntax, 2), "{e}");
    // Deep nesting stops at the limit, without recursion beyond it.
    let deep = format!("{}{}", "<Group>".repeat(10_000), "</Group>".repeat(10_000));
    let e = x3d(&deep).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooDeep, "{e}");
    // gzip holding something else.
    let err = parse_bytes(&gz(b"PK\x03\x04"), "t.x3dz", &Limits::default()).unwrap_err();
    assert!(matches!(err, Error::Gzip { .. }), "{err}");
}

#[test]
fn corpus_x3d_files_load_leniently_and_build_their_scene() {
    let Some(dir) = corpus::root("corpus_x3d_files_load_leniently_and_build_their_scene") else {
        return;
    };
    let files = corpus::files(&corpus::folder(&dir, "vrml"), &[".x3d", ".x3dz"]);
    assert!(!files.is_empty());
    let (mut strict, mut lenient) = (0, 0);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        let name = f.display().to_string();
        if parse_bytes(&bytes, &name, &Limits::default()).is_ok() {
            strict += 1;
        }
        match parse_bytes(&bytes, &name, &Limits::lenient()) {
            Ok(doc) => {
                doc.scene().unwrap_or_else(|e| panic!("{e}"));
                lenient += 1;
            }
            Err(e) => panic!("{e}"),
        }
    }
    eprintln!(
        "X3D XML corpus files: strict {strict}, lenient {lenient} of {}",
        files.len()
    );
}
