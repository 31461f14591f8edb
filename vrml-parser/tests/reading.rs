//! Reading every construct into typed values.

use vrml_parser::{Access, Encoding, FieldType, FieldValue, Image, Limits, parse, parse_bytes};

use crate::fixture;

#[test]
fn every_vrml97_field_type_reads_typed() {
    let (_, doc) = fixture("all_fields.wrl");
    let s = doc.find_def("S").unwrap();
    let v = |n: &str| s.field(n).unwrap_or_else(|| panic!("{n}"));
    assert_eq!(v("b"), FieldValue::SFBool(false));
    assert_eq!(v("c"), FieldValue::SFColor([1.0, 0.5, 0.25]));
    assert_eq!(v("f"), FieldValue::SFFloat(-150.0));
    assert_eq!(
        v("img"),
        FieldValue::SFImage(Image {
            width: 2,
            height: 2,
            components: 3,
            pixels: vec![0xFF0000, 0xFF00, 0xFF, 0xFFFFFF]
        })
    );
    assert_eq!(v("i"), FieldValue::SFInt32(i32::MAX));
    assert_eq!(v("n"), FieldValue::SFNode(None));
    assert_eq!(v("r"), FieldValue::SFRotation([0.0, 1.0, 0.0, 2.5]));
    assert_eq!(v("s"), FieldValue::SFString("say \"hi\" \\ there".into()));
    assert_eq!(v("t"), FieldValue::SFTime(1e9));
    assert_eq!(v("v2"), FieldValue::SFVec2f([1.0, 2.0]));
    assert_eq!(v("v3"), FieldValue::SFVec3f([1.0, -2.0, 3.0]));
    assert_eq!(
        v("mc"),
        FieldValue::MFColor(vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    );
    assert_eq!(
        v("mf"),
        FieldValue::MFFloat(vec![0.5]),
        "an MF value without brackets"
    );
    assert_eq!(v("mi"), FieldValue::MFInt32(vec![1, 2, -3, 16]));
    match v("mn") {
        FieldValue::MFNode(ids) => {
            assert_eq!(ids.len(), 2);
            assert_eq!(doc.node(ids[0]).type_name(), "Group");
            assert_eq!(ids[1], s.id(), "USE S inside S names S itself");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(v("mr"), FieldValue::MFRotation(vec![[0.0, 0.0, 1.0, 0.0]]));
    assert_eq!(
        v("ms"),
        FieldValue::MFString(vec!["a".into(), "b".into(), "c".into()])
    );
    assert_eq!(v("mt"), FieldValue::MFTime(vec![]));
    assert_eq!(v("m2"), FieldValue::MFVec2f(vec![[0.0, 0.0], [1.0, 1.0]]));
    assert_eq!(v("m3"), FieldValue::MFVec3f(vec![[0.0; 3], [1.0; 3]]));
    let decl: Vec<_> = s
        .fields()
        .filter(|f| f.is_declaration())
        .map(|f| (f.name(), f.access()))
        .collect();
    assert!(
        decl.contains(&("set_f", Access::EventIn))
            && decl.contains(&("f_changed", Access::EventOut))
    );
    assert_eq!(
        s.field_or_default("mustEvaluate"),
        Some(FieldValue::SFBool(false))
    );
}

#[test]
fn header_variants_bom_crlf_and_commas() {
    for text in [
        "#VRML V2.0 utf8\n",
        "#VRML    V2.0 utf8 CosmoWorlds V1.0\n",
        "#VRML V2.0 utf8",
        "#VRML V2.0 utf8\rGroup {}\r",
    ] {
        parse(text, "h.wrl").unwrap_or_else(|e| panic!("{text:?}: {e}"));
    }
    let (_, doc) = fixture("crlf.wrl");
    let t = doc.roots().next().unwrap();
    assert_eq!(
        t.field("translation"),
        Some(FieldValue::SFVec3f([1.0, 2.0, 3.0]))
    );
    assert_eq!(t.child_nodes().len(), 1);
    let (text, doc) = fixture("bom.wrl");
    assert!(text.starts_with('\u{feff}'));
    assert_eq!(doc.header(), "#VRML V2.0 utf8");
    assert_eq!(
        doc.roots().next().unwrap().field("info"),
        Some(FieldValue::MFString(vec!["café".into()]))
    );
}

#[test]
fn identifiers_follow_annex_a() {
    // '+' and '-' may follow the first character; non-ASCII is allowed.
    let doc = parse("#VRML V2.0 utf8\nDEF a-b+c Group {} DEF Ünï Group {} ROUTE a-b+c.children_changed TO Ünï.set_children\n", "i.wrl").unwrap();
    assert_eq!(doc.find_def("a-b+c").unwrap().type_name(), "Group");
    assert_eq!(doc.routes().count(), 1);
    assert!(parse("#VRML V2.0 utf8\nDEF 1a Group {}\n", "i.wrl").is_err());
    assert!(parse("#VRML V2.0 utf8\nDEF -a Group {}\n", "i.wrl").is_err());
}

#[test]
fn float_spellings_all_read() {
    let doc = parse(
        "#VRML V2.0 utf8\nScalarInterpolator { key [ 1 -1 +1 1. .5 -.5 1e3 1E-3 +2.5e+2 0.0 ] }\n",
        "f.wrl",
    )
    .unwrap();
    let k = doc.roots().next().unwrap().field("key").unwrap();
    assert_eq!(
        k,
        FieldValue::MFFloat(vec![
            1.0, -1.0, 1.0, 1.0, 0.5, -0.5, 1000.0, 0.001, 250.0, 0.0
        ])
    );
}

#[test]
fn x3d_classic_reads_into_the_same_tree() {
    let (_, doc) = fixture("scene.x3dv");
    assert_eq!(
        doc.encoding(),
        &Encoding::X3d {
            version: "3.2".into()
        }
    );
    assert_eq!(doc.profile(), Some("Immersive"));
    assert_eq!(doc.components(), &[("Geospatial".to_string(), 1)]);
    assert_eq!(doc.metas()[0].1, "an X3D fixture");
    assert_eq!(
        doc.units(),
        &[("length".to_string(), "centimetre".to_string(), 0.01)]
    );
    let g = doc.find_def("G").unwrap();
    let meta = g.fields().find(|f| f.name() == "metadata").unwrap();
    assert_eq!(
        meta.field_type(),
        FieldType::SFNode,
        "X3D-added fields are typed by shape"
    );
    let its = doc
        .nodes()
        .find(|n| n.type_name() == "IndexedTriangleSet")
        .unwrap();
    assert_eq!(its.field("index"), Some(FieldValue::MFInt32(vec![0, 1, 2])));
    let p = doc.protos().next().unwrap();
    assert_eq!(p.default("d"), Some(FieldValue::SFDouble(1.5)));
    assert_eq!(
        p.default("flags"),
        Some(FieldValue::MFBool(vec![true, false]))
    );
    let inst = doc.roots().last().unwrap();
    assert_eq!(inst.field("d"), Some(FieldValue::SFDouble(2.25)));
    assert_eq!(
        inst.field_or_default("flags"),
        Some(FieldValue::MFBool(vec![true, false]))
    );
}

#[test]
fn gzip_input_is_detected_by_magic_and_bounded() {
    use std::io::Write;
    let text = "#VRML V2.0 utf8\nGroup { children [ Shape { geometry Sphere { radius 2 } } ] }\n";
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(text.as_bytes()).unwrap();
    let gz = enc.finish().unwrap();
    let doc = parse_bytes(&gz, "x.wrl.gz", &Limits::default()).unwrap();
    assert_eq!(doc.write_lossless(), text);
    let small = Limits {
        max_decompressed: 20,
        ..Limits::default()
    };
    let e = parse_bytes(&gz, "x.wrl.gz", &small).unwrap_err();
    assert!(
        e.to_string().contains("larger than the limit of 20 bytes"),
        "{e}"
    );
    let e = parse_bytes(&gz[..gz.len() / 2], "cut.wrl.gz", &Limits::default()).unwrap_err();
    assert!(
        matches!(
            e,
            vrml_parser::Error::Gzip { .. } | vrml_parser::Error::Parse(_)
        ),
        "{e}"
    );
}

#[test]
fn utf16_with_bom_is_decoded() {
    let text = "#X3D V3.0 utf8\nPROFILE Core\n";
    let mut b = vec![0xff, 0xfe];
    for u in text.encode_utf16() {
        b.extend_from_slice(&u.to_le_bytes());
    }
    let doc = parse_bytes(&b, "u16.x3dv", &Limits::default()).unwrap();
    assert_eq!(doc.profile(), Some("Core"));
}

#[test]
fn huge_number_arrays_keep_spans_and_values() {
    // Larger than the size at which arrays are cut out of pest's input.
    let mut text = String::from(
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord DEF C Coordinate { point [\n",
    );
    for i in 0..5000 {
        text.push_str(&format!("{i} {}.5 -{i}e-1,\n", i % 7));
    }
    text.push_str(
        "] } } }\nShape { geometry DEF I IndexedFaceSet { coordIndex [ 0 1 2 -1 ] coord USE C } }\n",
    );
    let doc = parse(&text, "big.wrl").unwrap();
    assert_eq!(doc.write_lossless(), text);
    let Some(FieldValue::MFVec3f(p)) = doc.find_def("C").unwrap().field("point") else {
        panic!()
    };
    assert_eq!(p.len(), 5000);
    assert_eq!(p[4999], [4999.0, 1.5, -499.9]);
    let f = doc.find_def("C").unwrap().fields().next().unwrap();
    assert!(f.value_text().starts_with("[\n0 0.5 -0e-1") && f.value_text().ends_with(",\n]"));
    let i = doc.find_def("I").unwrap();
    assert_eq!(
        i.field("coord"),
        Some(FieldValue::SFNode(Some(doc.find_def("C").unwrap().id())))
    );
    // An error inside a cut-out array still points at the right place.
    let bad = text.replacen("4000 3.5", "4000 x3.5", 1);
    let e = parse(&bad, "big.wrl").unwrap_err();
    assert_eq!((e.line, e.column, e.found.as_str()), (4003, 6, "'x3.5'"));
}

#[test]
fn x3d_3x_files_read_the_names_x3d4_replaced() {
    let curve = |v: &str, value: &str| {
        parse(
            &format!(
                "#X3D V{v} utf8\nPROFILE Immersive\nShape {{ geometry NurbsCurve {{ controlPoint {value} }} }}\n"
            ),
            "n.x3dv",
        )
    };
    // NurbsCurve.controlPoint is an SFNode from X3D 3.0 on (x3d-3.0.dtd).
    assert!(curve("3.0", "[ 1 0 0, 0 1 0 ]").is_err());
    curve("3.0", "Coordinate { point [ 1 0 0 ] }").unwrap();
    // Names X3D 4.0 replaced are read in 3.x files only.
    let lod = |v: &str| {
        parse(
            &format!("#X3D V{v} utf8\nPROFILE Immersive\nLOD {{ level [ Group {{ }} ] }}\n"),
            "l.x3dv",
        )
    };
    let doc = lod("3.2").unwrap();
    assert_eq!(
        doc.roots()
            .next()
            .unwrap()
            .fields()
            .next()
            .unwrap()
            .field_type(),
        FieldType::MFNode
    );
    assert_eq!(
        lod("4.0").unwrap_err().kind,
        vrml_parser::ErrorKind::UnknownField
    );
}

#[test]
fn mpeg4_face_nodes_read_undeclared_only_when_asked() {
    let text = "#VRML V2.0 utf8\n\
        Group { children [ DEF F FDP {\n\
          featurePointsCoord Coordinate { point [ 0 0 0 ] }\n\
          faceDefTables [ FaceDefTables { fapID 3 highLevelSelect 0 faceDefMesh [\n\
            FaceDefMesh { intervalBorders [ -1000 0 1000 ] coordIndex [ 0 ]\n\
                          displacements [ 0 -1 0, 0 -0.5 0 ] } ] } ]\n\
          faceSceneGraph [ Shape { } ] } ] }\n\
        Face { fap FAP { open_jaw 100 viseme Viseme { viseme_select1 3 } } fdp USE F }\n";
    let e = parse(text, "f.wrl").unwrap_err();
    assert_eq!(e.kind, vrml_parser::ErrorKind::UnknownNodeType);
    assert_eq!((e.line, e.found.as_str()), (2, "'FDP'"));

    let on = Limits {
        mpeg4_face_nodes: true,
        ..Limits::default()
    };
    let doc = parse_bytes(text.as_bytes(), "f.wrl", &on).unwrap();
    assert_eq!(doc.write_lossless(), text);
    let f = doc.find_def("F").unwrap();
    assert_eq!(
        f.field_or_default("useOrthoTexture"),
        Some(FieldValue::SFBool(false))
    );
    let tables = doc
        .nodes()
        .find(|n| n.type_name() == "FaceDefTables")
        .unwrap();
    assert_eq!(tables.field("fapID"), Some(FieldValue::SFInt32(3)));
    let mesh = doc
        .nodes()
        .find(|n| n.type_name() == "FaceDefMesh")
        .unwrap();
    assert_eq!(
        mesh.field("displacements"),
        Some(FieldValue::MFVec3f(vec![
            [0.0, -1.0, 0.0],
            [0.0, -0.5, 0.0]
        ]))
    );
    let fap = doc.nodes().find(|n| n.type_name() == "FAP").unwrap();
    assert_eq!(fap.field("open_jaw"), Some(FieldValue::SFInt32(100)));
    assert_eq!(
        fap.field_or_default("raise_b_midlip"),
        Some(FieldValue::SFInt32(0))
    );

    // Fields are still checked against the BIFS interface.
    let bad = text.replace("fapID 3", "fapID 3.5");
    let e = parse_bytes(bad.as_bytes(), "f.wrl", &on)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.wrl:4:"), "{e}");
    let bad = text.replace("open_jaw", "open_jaws");
    let e = parse_bytes(bad.as_bytes(), "f.wrl", &on)
        .unwrap_err()
        .to_string();
    assert!(e.contains("a field or event of FAP"), "{e}");

    // A file's own PROTO of the name wins over the catalogue.
    let declared = text.replace(
        "#VRML V2.0 utf8\n",
        "#VRML V2.0 utf8\nPROTO FDP [ field MFNode faceSceneGraph [] field SFNode featurePointsCoord NULL \
         field MFNode faceDefTables [] field SFFloat extra 1 ] { Group { } }\n",
    );
    let doc = parse_bytes(declared.as_bytes(), "f.wrl", &on).unwrap();
    let f = doc.find_def("F").unwrap();
    assert_eq!(f.field_or_default("extra"), Some(FieldValue::SFFloat(1.0)));
}

/// Issue 15's rule "inputs regular and bounded": `load` refuses a device
/// (its length reads 0, so `/dev/zero` was read until memory ran out) and a
/// FIFO (opening one blocks until something writes to it) before reading.
#[cfg(unix)]
#[test]
fn load_refuses_devices_and_fifos_before_reading() {
    let dir = std::env::temp_dir().join(format!("vrml-load-fifo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("pipe.wrl");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo (coreutils) runs");
    assert!(made.success());
    let (tx, rx) = std::sync::mpsc::channel();
    for path in [std::path::PathBuf::from("/dev/zero"), fifo] {
        let tx = tx.clone();
        std::thread::spawn(move || {
            let _ = tx.send(vrml_parser::load(&path).err().map(|e| e.to_string()));
        });
    }
    for _ in 0..2 {
        // A generous bound against a hang, never a timing assertion.
        let err = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .expect("load returns instead of blocking")
            .expect("refused");
        assert!(err.contains("not a regular file"), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
