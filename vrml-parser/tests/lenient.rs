//! Lenient loading (`Mode::Lenient`): what browsers read is read, each problem a located
//! warning, the offending part kept in the document and left out of the scene; strict mode
//! refuses the same files at the same place.

use std::collections::HashMap;

use vrml_parser::{
    ErrorKind, FieldValue, Limits, Mode, Resolved, Resolver, Scene, parse_bytes, parse_string,
};

fn lenient(text: &str) -> vrml_parser::Document {
    parse_string(text.to_string(), "l.wrl", &Limits::lenient())
        .unwrap_or_else(|e| panic!("lenient mode refused it: {e}"))
}

fn strict_error(text: &str) -> vrml_parser::ParseError {
    match parse_string(text.to_string(), "l.wrl", &Limits::default()) {
        Err(vrml_parser::Error::Parse(e)) => e,
        other => panic!("strict mode did not refuse it: {other:?}"),
    }
}

/// The types of the scene's nodes, depth first from the roots.
fn types(scene: &Scene) -> Vec<String> {
    fn walk(s: &Scene, id: vrml_parser::NodeId, out: &mut Vec<String>) {
        let n = s.node(id);
        out.push(n.type_name.clone());
        for (_, v) in &n.fields {
            match v {
                FieldValue::SFNode(Some(c)) => walk(s, *c, out),
                FieldValue::MFNode(cs) => cs.iter().for_each(|c| walk(s, *c, out)),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    for &r in &scene.roots {
        walk(scene, r, &mut out);
    }
    out
}

#[test]
fn the_library_default_is_strict() {
    assert_eq!(Limits::default().mode, Mode::Strict);
    assert_eq!(Limits::lenient().mode, Mode::Lenient);
    let doc = vrml_parser::parse("#VRML V2.0 utf8\nGroup {}\n", "s.wrl").unwrap();
    assert!(doc.warnings().is_empty());
}

#[test]
fn unknown_nodes_and_fields_are_kept_typed_by_shape_and_left_out_of_the_scene() {
    let text = "#VRML V2.0 utf8\n\
        Group { children [\n\
        \x20 KambiOctreeProperties { maxDepth 10 detail 0.5 rgb 1 0 0 names [ \"a\" \"b\" ] on TRUE kid Box { } }\n\
        \x20 Shape { appearance Appearance { material Material { diffuseColor 1 0 0 mirror 0.5 } } geometry Box { } }\n\
        ] }\n";
    let doc = lenient(text);
    // Written back byte for byte.
    assert_eq!(doc.write_lossless(), text);
    let w = doc.warnings();
    assert_eq!(w.len(), 2, "{w:?}");
    assert_eq!((w[0].line, w[0].column), (3, 3));
    assert_eq!(w[0].kind, ErrorKind::UnknownNodeType);
    assert!(w[0].to_string().starts_with("l.wrl:3:3: "), "{}", w[0]);
    assert!(w[0].message.contains("'KambiOctreeProperties'"), "{}", w[0]);
    assert_eq!((w[1].line, w[1].kind), (4, ErrorKind::UnknownField));
    assert!(w[1].message.contains("'mirror'"), "{}", w[1]);
    // Typed by the shape of the value.
    let k = doc
        .nodes()
        .find(|n| n.type_name() == "KambiOctreeProperties")
        .unwrap();
    assert!(k.is_unknown());
    assert_eq!(k.field("maxDepth"), Some(FieldValue::SFInt32(10)));
    assert_eq!(k.field("detail"), Some(FieldValue::SFFloat(0.5)));
    assert_eq!(k.field("rgb"), Some(FieldValue::SFVec3f([1.0, 0.0, 0.0])));
    assert_eq!(
        k.field("names"),
        Some(FieldValue::MFString(vec!["a".into(), "b".into()]))
    );
    assert_eq!(k.field("on"), Some(FieldValue::SFBool(true)));
    assert!(matches!(k.field("kid"), Some(FieldValue::SFNode(Some(_)))));
    let m = doc.nodes().find(|n| n.type_name() == "Material").unwrap();
    let nt = m.fields().find(|f| f.name() == "mirror").unwrap();
    assert!(nt.is_dropped());
    assert_eq!(nt.value(), Some(FieldValue::SFFloat(0.5)));
    // The scene has what a browser draws, without the unknown parts.
    let scene = doc.scene().unwrap();
    assert_eq!(
        types(&scene),
        ["Group", "Shape", "Appearance", "Material", "Box"]
    );
    let mat = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "Material")
        .unwrap();
    assert!(mat.field("mirror").is_none());
    assert_eq!(
        mat.field("diffuseColor"),
        Some(&FieldValue::SFColor([1.0, 0.0, 0.0]))
    );
    // Strict mode refuses the file where the first warning was.
    let e = strict_error(text);
    assert_eq!(
        (e.line, e.column, e.kind),
        (3, 3, ErrorKind::UnknownNodeType)
    );
}

#[test]
fn x3d_nodes_and_fields_in_vrml97_files_are_typed_from_the_x3d_table_and_kept() {
    let text = "#VRML V2.0 utf8\n\
        Viewpoint { position 0 0 10 centerOfRotation 1 2 3 }\n\
        Shape {\n\
        \x20 appearance Appearance { texture MultiTexture { } }\n\
        \x20 geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 ]\n\
        \x20   color ColorRGBA { color [ 1 0 0 1, 0 1 0 1, 0 0 1 1 ] } }\n\
        }\n\
        Shape { geometry Cylinder { solid FALSE } }\n\
        DEF S IntegerSequencer { key [ 0 1 ] keyValue [ 1 2 ] }\n";
    let doc = lenient(text);
    assert_eq!(doc.write_lossless(), text);
    let w = doc.warnings();
    let named: Vec<&str> = w.iter().map(|w| w.message.as_str()).collect();
    assert_eq!(w.len(), 5, "{named:#?}");
    assert!(named.iter().all(|m| m.contains("typed from the X3D table")));
    let scene = doc.scene().unwrap();
    let vp = scene.node(scene.roots[0]);
    assert_eq!(
        vp.field("centerOfRotation"),
        Some(&FieldValue::SFVec3f([1.0, 2.0, 3.0]))
    );
    let all = types(&scene);
    for t in ["MultiTexture", "ColorRGBA", "Cylinder", "IntegerSequencer"] {
        assert!(all.iter().any(|x| x == t), "{t} in {all:?}");
    }
    let seq = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "IntegerSequencer")
        .unwrap();
    assert_eq!(
        seq.field("keyValue"),
        Some(&FieldValue::MFInt32(vec![1, 2]))
    );
    let cyl = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "Cylinder")
        .unwrap();
    assert_eq!(cyl.field("solid"), Some(&FieldValue::SFBool(false)));
    // Strict: the first X3D field is an error.
    let e = strict_error(text);
    assert_eq!((e.line, e.kind), (2, ErrorKind::UnknownField));
}

#[test]
fn recoverable_semantic_errors_leave_their_part_out_of_the_scene() {
    let text = "#VRML V2.0 utf8\n\
        PROTO P [ field SFVec3f where 0 0 0 ] {\n\
        \x20 Transform { translation IS nowhere rotation IS where children [ ] }\n\
        }\n\
        DEF T Transform { children [\n\
        \x20 USE Missing\n\
        \x20 Shape { geometry Material { } }\n\
        \x20 Appearance { }\n\
        \x20 Shape { geometry Box { size 1 2 } }\n\
        \x20 P { }\n\
        ] }\n\
        ROUTE T.nothing TO Q.set_translation\n";
    let doc = lenient(text);
    assert_eq!(doc.write_lossless(), text);
    let w = doc.warnings();
    let mut kinds: Vec<(usize, ErrorKind)> = w.iter().map(|w| (w.line, w.kind)).collect();
    kinds.sort_by_key(|k| k.0);
    assert_eq!(
        kinds,
        [
            (3, ErrorKind::BadIs),
            (3, ErrorKind::BadIs),
            (6, ErrorKind::UndefinedName),
            (7, ErrorKind::TypeMismatch),
            (8, ErrorKind::TypeMismatch),
            (9, ErrorKind::TypeMismatch),
            (12, ErrorKind::UndefinedName),
        ],
        "{w:#?}"
    );
    let scene = doc.scene().unwrap();
    // The Material in a geometry role, the Appearance among children, the USE of an unknown
    // name and the Box with a bad size are left out; the rest stays.
    assert_eq!(
        types(&scene),
        ["Transform", "Shape", "Shape", "Box", "Transform"]
    );
    let inst = scene.nodes.last().unwrap();
    assert_eq!(inst.proto.as_deref(), Some("P"));
    assert!(inst.field("translation").is_none() && inst.field("rotation").is_none());
    let bx = scene.nodes.iter().find(|n| n.type_name == "Box").unwrap();
    assert!(bx.field("size").is_none());
    assert!(scene.routes.is_empty());
    // Strict mode stops at the first.
    let e = strict_error(text);
    assert_eq!((e.line, e.kind), (3, ErrorKind::BadIs));
}

#[test]
fn syntax_errors_stay_errors_in_lenient_mode() {
    for (text, at) in [
        ("#VRML V2.0 utf8\nTransform { [ }", (2, 13)),
        ("#VRML V2.0 utf8\nGroup { children [ Box { } }\n", (2, 28)),
        ("#VRML V1.0 ascii\nSeparator { }\n", (1, 1)),
        ("#VRML V2.0 utf8\nDEF { }\n", (2, 5)),
    ] {
        let e = parse_string(text.to_string(), "s.wrl", &Limits::lenient()).unwrap_err();
        let vrml_parser::Error::Parse(e) = e else {
            panic!("{e}")
        };
        assert_eq!((e.line, e.column), at, "{e}");
    }
}

#[test]
fn an_edited_lenient_document_stays_lenient() {
    let text = "#VRML V2.0 utf8\nDEF T Transform { children [ Foo { x 1 } ] }\n";
    let mut doc = lenient(text);
    let t = doc.find_def("T").unwrap().id();
    doc.set_field(t, "translation", &FieldValue::SFVec3f([1.0, 2.0, 3.0]))
        .unwrap();
    assert!(doc.write_lossless().contains("Foo { x 1 }"));
    assert_eq!(doc.warnings().len(), 1);
}

#[test]
fn the_pretty_print_of_a_lenient_document_parses_back_in_lenient_mode() {
    let text = "#VRML V2.0 utf8\nGroup { children [ USE Nope Foo { a 1 2 } Shape { geometry Box { } } ] }\nShape { geometry USE Gone }\n";
    let doc = lenient(text);
    let again = lenient(&doc.to_pretty());
    assert_eq!(again.scene().unwrap(), doc.scene().unwrap());
}

/// Messages quote bounded, escaped text (issue 15).
#[test]
fn messages_quote_bounded_escaped_text() {
    let long = "N".repeat(10 << 20);
    let text = format!("#VRML V2.0 utf8\nGroup {{ children [ {long} {{ }} ] }}\n");
    let e = parse_string(text.clone(), "long.wrl", &Limits::default()).unwrap_err();
    let shown = e.to_string();
    assert!(shown.len() < 400, "{} bytes", shown.len());
    assert!(shown.contains(&format!("'{}…'", "N".repeat(80))), "{shown}");
    let doc = parse_string(text, "long.wrl", &Limits::lenient()).unwrap();
    let w = doc.warnings()[0].to_string();
    assert!(w.len() < 400 && w.contains('…'), "{w}");
    // A NUL byte, a tab and an escape character in a name are shown escaped.
    let text = "#VRML V2.0 utf8\nGroup { chil\0dr\te\x1bn [ ] }\n";
    let e = parse_string(text.to_string(), "nul.wrl", &Limits::default()).unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("'\\0dr'"), "{shown}");
    assert!(!shown.contains('\0'), "{shown:?}");
    let text = "#VRML V2.0 utf8\nGroup { children [ U\u{1}X { } ] }\n";
    let e = parse_string(text.to_string(), "c.wrl", &Limits::default()).unwrap_err();
    assert!(e.to_string().contains("'U\\x01X'"), "{e}");
    let e = parse_bytes(
        b"#VRML V2.0 utf8\nGroup { children [ \"a\0b\" ] }\n",
        "s.wrl",
        &Limits::default(),
    )
    .unwrap_err();
    assert!(!e.to_string().contains('\0'), "{e:?}");
    assert_eq!(vrml_parser::quote("a\0b\n"), "'a\\0b\\n'");
    assert_eq!(
        vrml_parser::quote(&"é".repeat(100)).chars().count(),
        vrml_parser::MAX_QUOTED_CHARS + 3
    );
}

/// A PROTO whose body instantiates the previous PROTO twice, `depth` deep: 2^depth leaves.
pub fn doubling_chain(depth: usize) -> String {
    let mut text = String::from("#VRML V2.0 utf8\nPROTO P0 [] { Group { } }\n");
    for i in 1..=depth {
        text.push_str(&format!(
            "PROTO P{i} [] {{ Group {{ children [ P{p} {{ }} P{p} {{ }} ] }} }}\n",
            p = i - 1
        ));
    }
    text.push_str(&format!("P{depth} {{ }}\n"));
    text
}

/// Issue 15: 30 doubling PROTOs fail on the byte budget as the scene grows (time and peak
/// memory: `cargo run --release -p vrml-parser --example proto_chain -- 30` under
/// `/usr/bin/time -v`), and a shallow chain within the budget expands whole.
#[test]
fn proto_doubling_chains_meet_the_scene_budget() {
    let doc = vrml_parser::parse(&doubling_chain(30), "chain.wrl").unwrap();
    let small = Limits {
        max_scene_bytes: 4 << 20,
        ..Limits::default()
    };
    let doc = parse_bytes(doc.text().as_bytes(), "chain.wrl", &small).unwrap();
    let e = doc.scene().unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooDeep);
    assert!(e.expected.contains("max_scene_bytes"), "{e}");
    let ok = vrml_parser::parse(&doubling_chain(8), "chain8.wrl").unwrap();
    assert_eq!(ok.scene().unwrap().nodes.len(), (1 << 9) - 1);
}

/// Files in memory, by name, as a resolver reads them.
struct Files(HashMap<String, String>, Vec<(String, String)>);

impl Resolver for Files {
    fn read(&mut self, from: &str, url: &str) -> Result<Resolved, String> {
        self.1.push((from.to_string(), url.to_string()));
        let name = url.to_string();
        match self.0.get(&name) {
            Some(t) => Ok(Resolved {
                name,
                bytes: t.clone().into_bytes(),
            }),
            None => Err("no such file".to_string()),
        }
    }
}

fn files(list: &[(&str, &str)]) -> Files {
    Files(
        list.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
        Vec::new(),
    )
}

#[test]
fn externprotos_and_inlines_are_resolved_through_the_resolver() {
    let main = "#VRML V2.0 utf8\n\
        EXTERNPROTO Red [ field SFFloat size ] [ \"lib.wrl#Red\" ]\n\
        EXTERNPROTO Gone [ ] [ \"urn:x\" \"gone.wrl\" ]\n\
        Red { size 2 }\n\
        Gone { }\n\
        DEF I Inline { url [ \"missing.wrl\" \"part.wrl\" ] }\n\
        Inline { url \"nowhere.wrl\" }\n";
    let lib = "#VRML V2.0 utf8\n\
        PROTO Blue [ ] { Group { } }\n\
        PROTO Red [ field SFFloat size 1 ] { Shape { geometry Sphere { radius IS size } } }\n";
    let part = "#VRML V2.0 utf8\nInline { url \"main.wrl\" } Shape { geometry Cone { } }\n";
    let mut r = files(&[("lib.wrl", lib), ("part.wrl", part), ("main.wrl", main)]);
    let mut doc = parse_string(main.to_string(), "main.wrl", &Limits::lenient()).unwrap();
    // Without resolving, the instances stay as declared and Inlines as they are.
    let before = doc.scene().unwrap();
    assert_eq!(types(&before), ["Red", "Gone", "Inline", "Inline"]);
    let added = doc.resolve(&mut r);
    let w: Vec<String> = doc.warnings().iter().map(|w| w.to_string()).collect();
    assert_eq!(added, 3, "{w:#?}");
    let gone = w
        .iter()
        .find(|m| m.starts_with("main.wrl:3:1: EXTERNPROTO 'Gone' not loaded"))
        .expect("a warning for Gone");
    assert!(gone.contains("'gone.wrl': no such file"), "{gone}");
    assert!(w.iter().any(|m| m.contains("a cycle")), "{w:#?}");
    assert!(
        w.iter()
            .any(|m| m.starts_with("main.wrl:7:1: Inline not loaded")),
        "{w:#?}"
    );
    let scene = doc.scene().unwrap();
    // Red expanded from lib.wrl, Gone and the unloadable Inlines left out, part.wrl inlined
    // (its Inline back to main.wrl is a cycle, left out).
    assert_eq!(
        types(&scene),
        ["Shape", "Sphere", "Inline", "Shape", "Cone"]
    );
    let sphere = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "Sphere")
        .unwrap();
    assert_eq!(sphere.field("radius"), Some(&FieldValue::SFFloat(2.0)));
    let inline = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "Inline")
        .unwrap();
    assert_eq!(inline.def.as_deref(), Some("I"));
    // Urls are resolved from the file that names them.
    assert!(r.1.contains(&("part.wrl".to_string(), "main.wrl".to_string())));
}

#[test]
fn resolution_is_bounded_in_depth_and_size() {
    // a0 inlines a1 inlines a2 ...: the chain stops at the depth limit.
    let texts: Vec<(String, String)> = (0..40)
        .map(|i| {
            (
                format!("a{i}.wrl"),
                format!("#VRML V2.0 utf8\nInline {{ url \"a{}.wrl\" }}\n", i + 1),
            )
        })
        .collect();
    let mut r = Files(texts.iter().cloned().collect(), Vec::new());
    let mut doc = parse_string(texts[0].1.clone(), "a0.wrl", &Limits::lenient()).unwrap();
    doc.resolve(&mut r);
    let limit = Limits::default().max_resolve_depth;
    assert!(r.1.len() <= limit + 1, "{} reads", r.1.len());
    assert!(
        doc.warnings()
            .iter()
            .any(|w| w.message.contains("max_resolve_depth")),
        "{:?}",
        doc.warnings()
    );
    doc.scene().unwrap();
    let big = format!("#VRML V2.0 utf8\nGroup {{ }}\n#{}\n", "x".repeat(5000));
    let mut r = files(&[("big.wrl", &big)]);
    let small = Limits {
        max_resolve_bytes: 1000,
        ..Limits::lenient()
    };
    let mut doc = parse_string(
        "#VRML V2.0 utf8\nInline { url \"big.wrl\" }\n".to_string(),
        "m.wrl",
        &small,
    )
    .unwrap();
    doc.resolve(&mut r);
    assert!(doc.warnings()[0].message.contains("max_resolve_bytes"));
    assert!(doc.scene().unwrap().roots.is_empty());
}

#[test]
fn header_variants_block_comments_and_bad_utf8_are_read_with_a_warning() {
    for header in [
        "# VRML V2.0 utf8",
        "#VRML 2.0 utf8",
        "#",
        "#VRML V2.0",
        "#VRMLV2.0utf8",
    ] {
        let text = format!("{header}\nGroup {{ }}\n");
        let doc = lenient(&text);
        assert_eq!(doc.encoding(), &vrml_parser::Encoding::Vrml97);
        assert_eq!(doc.warnings()[0].kind, ErrorKind::Header, "{header}");
        assert_eq!(doc.scene().unwrap().roots.len(), 1);
        assert_eq!(strict_error(&text).kind, ErrorKind::Header);
    }
    for other in ["#VRML V1.0 ascii", "#Inventor V2.1 ascii", "VRML V2.0 utf8"] {
        let text = format!("{other}\nGroup {{ }}\n");
        assert!(
            parse_string(text, "o.wrl", &Limits::lenient()).is_err(),
            "{other}"
        );
    }
    let text = "#X3D V3.3 utf8\nPROFILE Immersive\n#/* Group { children [ Box { } ] }\n  \"a # string\" ] } */#\nShape { geometry Box { } }\n";
    let doc = lenient(text);
    assert_eq!(doc.write_lossless(), text);
    assert_eq!(doc.text(), text);
    assert_eq!((doc.warnings()[0].line, doc.warnings()[0].column), (3, 1));
    assert_eq!(types(&doc.scene().unwrap()), ["Shape", "Box"]);
    assert!(parse_string(text.to_string(), "b.x3dv", &Limits::default()).is_err());
    let bytes = b"#VRML V2.0 utf8\nWorldInfo { title \"\x83\x4c\x83\x58\" }\n";
    let doc = parse_bytes(bytes, "sjis.wrl", &Limits::lenient()).unwrap();
    let w = &doc.warnings()[0];
    assert_eq!((w.line, w.column), (2, 20));
    assert!(w.message.contains("0x83"), "{w}");
    assert!(parse_bytes(bytes, "sjis.wrl", &Limits::default()).is_err());
}

#[test]
fn conflicting_proto_declarations_keep_the_first() {
    let text = "#VRML V2.0 utf8\nPROTO P [ exposedField SFFloat foo 1 eventIn SFFloat set_foo ] { Group { } }\nP { }\n";
    let doc = lenient(text);
    assert_eq!(doc.warnings()[0].kind, ErrorKind::BadDeclaration);
    assert_eq!(strict_error(text).kind, ErrorKind::BadDeclaration);
    doc.scene().unwrap();
}

/// Issue 15: a declared size is checked against what the file holds before anything is
/// allocated for it (SFImage width x height; gzip is inflated under `max_decompressed`).
#[test]
fn declared_sizes_are_checked_before_allocating() {
    let text = "#VRML V2.0 utf8\nShape { appearance Appearance { texture PixelTexture { image 65535 65535 4 255 } } }\n";
    let e = strict_error(text);
    assert_eq!(e.kind, ErrorKind::TypeMismatch);
    assert!(e.expected.contains("4294836225 pixels, found 1"), "{e}");
    let doc = lenient(text);
    assert_eq!(doc.warnings().len(), 1);
    let scene = doc.scene().unwrap();
    let pt = scene
        .nodes
        .iter()
        .find(|n| n.type_name == "PixelTexture")
        .unwrap();
    assert!(pt.field("image").is_none());
    let small = Limits {
        max_decompressed: 1 << 10,
        ..Limits::lenient()
    };
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(
        &mut gz,
        format!("#VRML V2.0 utf8\n#{}\n", "x".repeat(1 << 20)).as_bytes(),
    )
    .unwrap();
    let e = parse_bytes(&gz.finish().unwrap(), "big.wrl.gz", &small).unwrap_err();
    assert!(matches!(e, vrml_parser::Error::TooLarge { .. }), "{e}");
}

#[test]
fn a_node_used_inside_itself_is_a_cycle_refused_or_left_out() {
    // xj3d's parsetest field2.wrl: `DEF grp Group { children [ Shape {} USE grp ] }`.
    // A Script may still name itself (OpenVRML's self-referential-script.wrl).
    let text = "#VRML V2.0 utf8\n\
        DEF grp Group { children [ Shape { } USE grp ] }\n\
        DEF S Script { field SFNode me USE S }\n";
    let e = strict_error(text);
    assert_eq!(
        (e.line, e.column, e.kind),
        (2, 42, ErrorKind::UndefinedName)
    );
    assert!(e.to_string().contains("cannot contain itself"), "{e}");
    let doc = lenient(text);
    assert_eq!(doc.warnings().len(), 1, "{:?}", doc.warnings());
    assert_eq!(doc.write_lossless(), text);
    let scene = doc.scene().unwrap();
    // The Group keeps its Shape and loses the USE of itself, so a walk of its
    // children ends; the Script still names itself.
    let group = scene.node(scene.roots[0]);
    let kids: Vec<_> = group
        .fields
        .iter()
        .filter_map(|(_, v)| match v {
            FieldValue::MFNode(cs) => Some(cs.clone()),
            _ => None,
        })
        .flatten()
        .collect();
    assert_eq!(kids.len(), 1);
    assert_eq!(scene.node(kids[0]).type_name, "Shape");
    let script = scene.roots[1];
    assert!(
        scene
            .node(script)
            .fields
            .iter()
            .any(|(_, v)| matches!(v, FieldValue::SFNode(Some(n)) if *n == script))
    );
}

#[test]
fn many_warnings_are_kept_up_to_a_bound_and_the_rest_counted() {
    // One warning per unknown field: a hostile file can have a million. The first 10,000 are
    // kept with their line and column, the rest are counted in one last warning.
    let n = 12_000;
    let fields: String = (0..n).map(|i| format!("  unknown{i} 1\n")).collect();
    let text = format!("#VRML V2.0 utf8\nTransform {{\n{fields}}}\n");
    let doc = lenient(&text);
    assert_eq!(doc.warnings().len(), 10_001);
    let first = &doc.warnings()[0];
    assert_eq!((first.line, first.column), (3, 3), "{first}");
    assert!(first.message.contains("unknown0"), "{first}");
    let kept_last = &doc.warnings()[9_999];
    assert_eq!(
        (kept_last.line, kept_last.column),
        (3 + 9_999, 3),
        "{kept_last}"
    );
    let summary = doc.warnings().last().unwrap();
    assert!(
        summary.message.contains("2000 more warnings not kept"),
        "{summary}"
    );
    // The document still holds every field, written back byte for byte.
    assert_eq!(doc.write_lossless(), text);
}

#[test]
fn a_script_declaration_after_a_field_of_the_same_name_is_refused() {
    // The duplicate check looks at every field read so far, declared or given.
    let text = "#VRML V2.0 utf8\nScript {\n  url \"x.js\"\n  field SFInt32 url 1\n}\n";
    let e = parse_string(text.to_string(), "d.wrl", &Limits::default()).unwrap_err();
    assert!(e.to_string().contains("d.wrl:4:"), "{e}");
}
