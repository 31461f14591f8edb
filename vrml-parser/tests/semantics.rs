//! The typed scene: DEF/USE sharing, PROTO expansion with IS, ROUTEs.

use vrml_parser::{FieldValue, parse};

use crate::fixture;

#[test]
fn proto_instances_expand_into_standard_nodes() {
    let (_, doc) = fixture("protos.wrl");
    let a = doc.find_def("A").unwrap();
    assert_eq!(a.proto().unwrap().name(), "Box2");
    assert_eq!(a.field("size"), Some(FieldValue::SFVec3f([1.0, 2.0, 3.0])));
    assert_eq!(
        a.field_or_default("color"),
        Some(FieldValue::SFColor([1.0, 0.0, 0.0]))
    );
    let far = doc.find_def("F").unwrap().proto().unwrap();
    assert!(far.is_extern());
    assert_eq!(
        far.urls(),
        &["far.wrl#Far".to_string(), "urn:example:far".to_string()]
    );

    let scene = doc.scene().unwrap();
    let root = |name: &str| {
        scene
            .roots
            .iter()
            .map(|&r| scene.node(r))
            .find(|n| n.def.as_deref() == Some(name))
            .unwrap()
    };
    let a = root("A");
    assert_eq!(
        (a.type_name.as_str(), a.proto.as_deref()),
        ("Shape", Some("Box2"))
    );
    let Some(FieldValue::SFNode(Some(geom))) = a.field("geometry") else {
        panic!("{a:?}")
    };
    assert_eq!(
        scene.node(*geom).field("size"),
        Some(&FieldValue::SFVec3f([1.0, 2.0, 3.0]))
    );
    let b = root("B");
    let Some(FieldValue::SFNode(Some(geom))) = b.field("geometry") else {
        panic!()
    };
    assert_eq!(
        scene.node(*geom).field("size"),
        Some(&FieldValue::SFVec3f([2.0, 2.0, 2.0])),
        "the default"
    );
    assert_eq!(
        root("F").type_name,
        "Far",
        "EXTERNPROTO instances stay unexpanded"
    );
    // ROUTEs to the PROTO's interface.
    assert_eq!(scene.routes.len(), 3);
    // Each instance has its own copy of the body.
    let Some(FieldValue::SFNode(Some(ga))) = a.field("geometry") else {
        panic!()
    };
    let Some(FieldValue::SFNode(Some(gb))) = b.field("geometry") else {
        panic!()
    };
    assert_ne!(ga, gb);
}

#[test]
fn def_use_shares_one_node() {
    let doc = parse(
        "#VRML V2.0 utf8\nDEF S Shape { geometry Box { } }\nTransform { children USE S }\n",
        "u.wrl",
    )
    .unwrap();
    let scene = doc.scene().unwrap();
    assert_eq!(scene.nodes.len(), 3);
    let t = scene.node(scene.roots[1]);
    assert_eq!(
        t.field("children"),
        Some(&FieldValue::MFNode(vec![scene.roots[0]]))
    );
}

#[test]
fn morph_routes_resolve() {
    let (_, doc) = fixture("morph.wrl");
    let routes: Vec<_> = doc
        .routes()
        .map(|r| (r.from_node, r.from_field, r.to_node, r.to_field))
        .collect();
    assert_eq!(routes[1], ("Smile", "value_changed", "FaceCoord", "point"));
    let r = doc.routes().nth(1).unwrap();
    assert_eq!(doc.node(r.to.unwrap()).type_name(), "Coordinate");
    let Some(FieldValue::MFVec3f(kv)) = doc.find_def("Smile").unwrap().field("keyValue") else {
        panic!()
    };
    assert_eq!(kv.len(), 8);
    assert_eq!(kv[6], [1.0, 1.2, 0.0]);
}

#[test]
fn proto_expansion_is_bounded() {
    // Each level instantiates the previous one 10 times: 10^7 leaves.
    let mut text = String::from("#VRML V2.0 utf8\nPROTO L0 [] { Group { } }\n");
    for i in 1..8 {
        let kids = format!("L{} {{ }} ", i - 1).repeat(10);
        text.push_str(&format!(
            "PROTO L{i} [] {{ Group {{ children [ {kids}] }} }}\n"
        ));
    }
    text.push_str("L7 { }\n");
    let doc = parse(&text, "bomb.wrl").unwrap();
    let small = vrml_parser::Limits {
        max_scene_nodes: 10_000,
        ..vrml_parser::Limits::default()
    };
    let doc = vrml_parser::parse_bytes(doc.text().as_bytes(), "bomb.wrl", &small).unwrap();
    let e = doc.scene().unwrap_err();
    assert!(e.expected.contains("at most 10000 nodes"), "{e}");
}

#[test]
fn routes_in_proto_bodies_are_instantiated_per_instance() {
    let text = "#VRML V2.0 utf8\nPROTO Blink [ exposedField SFTime period 1 ] {\n  DEF TS TimeSensor { cycleInterval IS period }\n  Group { children DEF S Switch { } ROUTE TS.isActive TO TS.set_enabled }\n  ROUTE TS.cycleTime TO TS.set_startTime\n}\nDEF A Blink { period 2 } DEF B Blink { }\n";
    let doc = parse(text, "b.wrl").unwrap();
    let scene = doc.scene().unwrap();
    assert_eq!(scene.routes.len(), 4);
    let a = scene.node(scene.roots[0]);
    assert_eq!(
        (a.type_name.as_str(), a.def.as_deref()),
        ("TimeSensor", Some("A"))
    );
    assert_eq!(a.field("cycleInterval"), Some(&FieldValue::SFTime(2.0)));
    assert_eq!(
        scene.node(scene.roots[1]).field("cycleInterval"),
        Some(&FieldValue::SFTime(1.0))
    );
    assert!(scene.routes.iter().all(|r| r.from == r.to));
    let pretty = parse(&doc.to_pretty(), "p.wrl").unwrap();
    assert!(pretty.same_meaning(&doc), "{}", doc.to_pretty());
}

/// An expanded PROTO instance keeps its interface values (written, else
/// the declared default) beside its body's node, so data the body does not
/// bind through IS (a VRML97 H-Anim Displacer's displacements) is not lost.
#[test]
fn proto_instances_keep_their_interface_values() {
    let text = "#VRML V2.0 utf8\n\
        PROTO Displacer [ exposedField SFString name \"\" exposedField MFInt32 coordIndex [ ] exposedField MFVec3f displacements [ 0 1 0 ] ] { WorldInfo { } }\n\
        DEF D Displacer { name \"smile\" coordIndex [ 3 4 ] }\n\
        Transform { }\n";
    let scene = parse(text, "d.wrl").unwrap().scene().unwrap();
    let d = scene.roots[0];
    assert_eq!(scene.node(d).type_name, "WorldInfo");
    assert_eq!(
        scene.interface(d),
        [
            ("name".to_string(), FieldValue::SFString("smile".into())),
            ("coordIndex".to_string(), FieldValue::MFInt32(vec![3, 4])),
            (
                "displacements".to_string(),
                FieldValue::MFVec3f(vec![[0.0, 1.0, 0.0]])
            ),
        ]
    );
    assert!(
        scene.interface(scene.roots[1]).is_empty(),
        "not an instance"
    );
}

/// Large number arrays are decoded while the parser checks them and the scene takes those
/// values; they must be the values the text gives, every time a scene is built, and the
/// document must still write back its text.
#[test]
fn large_number_arrays_read_the_same_decoded_at_parse_time() {
    let n = 2000;
    let mut text = String::from(
        "#VRML V2.0 utf8\nShape { geometry DEF F IndexedFaceSet {\n coord Coordinate { point [\n",
    );
    for i in 0..n {
        text.push_str(&format!(" {i}.5 -{i}e-3 1{i},\n"));
    }
    text.push_str(" ] }\n color Color { color [ ");
    for i in 0..n {
        text.push_str(&format!("0.{i} 1 0 # c {i}\n"));
    }
    text.push_str("] }\n coordIndex [ ");
    for i in 0..n {
        text.push_str(&format!("{i} 0x{i:X} -{i}, # c\n"));
    }
    text.push_str("-1 ] } }\n");
    // Kept (as `facekit convert` asks) and not (the default: decoded from the text).
    for keep in [true, false] {
        let limits = vrml_parser::Limits {
            keep_decoded_arrays: keep,
            ..vrml_parser::Limits::default()
        };
        let doc = vrml_parser::parse_bytes(text.as_bytes(), "big.wrl", &limits).unwrap();
        same_values_every_time(&doc, &text, n);
    }
}

fn same_values_every_time(doc: &vrml_parser::Document, text: &str, n: usize) {
    assert_eq!(doc.write_lossless(), text);
    let f = doc.find_def("F").unwrap();
    let from_text = f.field("coordIndex").unwrap();
    let FieldValue::MFInt32(ix) = &from_text else {
        panic!("{from_text:?}")
    };
    assert_eq!(ix.len(), 3 * n + 1);
    assert_eq!(ix[3 * 7..3 * 7 + 3], [7, 7, -7]);
    let first = doc.scene().unwrap();
    let second = doc.scene().unwrap();
    for scene in [&first, &second] {
        let shape = scene.node(scene.roots[0]);
        let Some(FieldValue::SFNode(Some(g))) = shape.field("geometry") else {
            panic!("{shape:?}")
        };
        let g = scene.node(*g);
        assert_eq!(g.field("coordIndex"), Some(&from_text));
        let Some(FieldValue::SFNode(Some(c))) = g.field("coord") else {
            panic!("{g:?}")
        };
        let Some(FieldValue::MFVec3f(p)) = scene.node(*c).field("point") else {
            panic!()
        };
        assert_eq!(p.len(), n);
        assert_eq!(p[3], [3.5, -3e-3, 13.0]);
        let Some(FieldValue::SFNode(Some(c))) = g.field("color") else {
            panic!("{g:?}")
        };
        let Some(FieldValue::MFColor(c)) = scene.node(*c).field("color") else {
            panic!()
        };
        assert_eq!(c[12], [0.12, 1.0, 0.0]);
    }
}
