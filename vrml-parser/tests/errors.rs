//! Errors: kind, line, column, found and expected; no panic on bad input.

use vrml_parser::{ErrorKind, Limits, parse, parse_bytes};

fn err(text: &str) -> vrml_parser::ParseError {
    match parse(text, "t.wrl") {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e,
    }
}

#[test]
fn display_is_file_line_column_expected_found() {
    let e = err("#VRML V2.0 utf8\nTransform {\n  translation 1 2 3\n    [ ]\n}\n");
    assert_eq!(
        e.to_string(),
        "t.wrl:4:5: expected a field name or '}', found '['"
    );
    assert_eq!(e.kind, ErrorKind::Syntax);
}

#[test]
fn other_versions_are_refused_naming_the_version() {
    let e = err("#VRML V1.0 ascii\nSeparator { }\n");
    assert_eq!(e.kind, ErrorKind::Header);
    assert!(
        e.expected.contains("VRML 1.0 files are not supported") && e.found.contains("V1.0 ascii"),
        "{e}"
    );
    let e = err("#X3D V2.0 utf8\n");
    assert!(e.expected.contains("X3D version V2.0"), "{e}");
    let e = err("Group { }\n");
    assert_eq!((e.line, e.column), (1, 1));
    assert!(err("# VRML V2.0 utf8\n").expected.contains("header line"));
    assert!(err("#VRML V2.0\n").expected.contains("utf8"));
}

#[test]
fn names_are_checked_with_positions() {
    let e = err("#VRML V2.0 utf8\nGroup { children [ Fooo { } ] }\n");
    assert_eq!(
        (e.kind, e.line, e.column, e.found.as_str()),
        (ErrorKind::UnknownNodeType, 2, 20, "'Fooo'")
    );
    let e = err("#VRML V2.0 utf8\nTransform { translatoin 1 2 3 }\n");
    assert_eq!((e.kind, e.column), (ErrorKind::UnknownField, 13));
    let e = err("#VRML V2.0 utf8\nShape { geometry USE B }\nDEF B Box { }\n");
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::UndefinedName, 2, 22)
    );
    // A PROTO body is its own name scope.
    let e = err(
        "#VRML V2.0 utf8\nShape { geometry DEF B Box { } }\nPROTO P [] { Shape { geometry USE B } }\n",
    );
    assert_eq!(e.kind, ErrorKind::UndefinedName);
}

#[test]
fn values_are_checked_against_field_types() {
    let e = err("#VRML V2.0 utf8\nTransform { translation 1 2 }\n");
    assert_eq!((e.kind, e.column), (ErrorKind::TypeMismatch, 25));
    let e = err("#VRML V2.0 utf8\nIndexedFaceSet { coordIndex [ 0 1 2.5 ] }\n");
    assert_eq!(
        (e.kind, e.column, e.found.as_str()),
        (ErrorKind::TypeMismatch, 35, "'2.5'")
    );
    let e = err("#VRML V2.0 utf8\nWorldInfo { title [ \"a\" ] }\n");
    assert_eq!(e.kind, ErrorKind::TypeMismatch);
    let e = err("#VRML V2.0 utf8\nShape { geometry \"box\" }\n");
    assert_eq!(e.kind, ErrorKind::TypeMismatch);
    let e = err("#VRML V2.0 utf8\nPixelTexture { image 2 1 1 0xFF }\n");
    assert!(e.expected.contains("2 pixels"), "{e}");
    let e = err("#VRML V2.0 utf8\nTransform { set_translation 1 2 3 }\n");
    assert_eq!((e.kind, e.column), (ErrorKind::ValueForEvent, 29));
    let e = err("#VRML V2.0 utf8\nMaterial { shininess 0x10 }\n");
    assert_eq!(e.kind, ErrorKind::TypeMismatch);
}

#[test]
fn is_and_routes_are_checked() {
    let e = err("#VRML V2.0 utf8\nGroup { children IS kids }\n");
    assert_eq!((e.kind, e.column), (ErrorKind::BadIs, 18));
    let e = err("#VRML V2.0 utf8\nPROTO P [ field SFFloat r 1 ] { Sphere { radius IS rr } }\n");
    assert_eq!(e.kind, ErrorKind::BadIs);
    let e = err("#VRML V2.0 utf8\nPROTO P [ field SFBool r TRUE ] { Sphere { radius IS r } }\n");
    assert_eq!((e.kind, e.column), (ErrorKind::BadIs, 55));
    let base = "#VRML V2.0 utf8\nDEF T TimeSensor { }\nDEF P PositionInterpolator { }\n";
    let e = err(&format!(
        "{base}ROUTE T.fraction_changed TO P.value_changed\n"
    ));
    assert_eq!((e.kind, e.line, e.column), (ErrorKind::BadRoute, 4, 44));
    let e = err(&format!("{base}ROUTE T.cycleTime TO P.set_fraction\n"));
    assert!(e.expected.contains("does not match"), "{e}");
    let e = err(&format!("{base}ROUTE T.loop_changd TO P.set_fraction\n"));
    assert!(e.expected.contains("eventOut"), "{e}");
    let e = err(&format!(
        "{base}ROUTE X.fraction_changed TO P.set_fraction\n"
    ));
    assert_eq!((e.kind, e.column), (ErrorKind::UndefinedName, 7));
    parse(
        &format!(
            "{base}ROUTE T.fraction_changed TO P.set_fraction\nROUTE T.enabled TO T.enabled\n"
        ),
        "ok.wrl",
    )
    .unwrap();
}

#[test]
fn declarations_are_checked() {
    let e = err(
        "#VRML V2.0 utf8\nPROTO P [ exposedField SFFloat a 1 eventIn SFFloat set_a ] { Group {} }\n",
    );
    assert_eq!(e.kind, ErrorKind::BadDeclaration);
    let e = err("#VRML V2.0 utf8\nScript { inputOnly SFFloat a }\n");
    assert_eq!(
        e.kind,
        ErrorKind::BadDeclaration,
        "X3D keywords are not VRML97"
    );
    let e = err("#VRML V2.0 utf8\nScript { field SFDouble a 1 }\n");
    assert_eq!(
        e.kind,
        ErrorKind::BadDeclaration,
        "X3D types are not VRML97"
    );
    let e = err("#VRML V2.0 utf8\nGroup { field SFFloat a 1 }\n");
    assert_eq!(e.kind, ErrorKind::BadDeclaration);
    let e = err("#VRML V2.0 utf8\nEXTERNPROTO E [ field SFFloat a 1 ] \"e.wrl\"\n");
    assert_eq!(e.kind, ErrorKind::Syntax);
    let e = err("#VRML V2.0 utf8\nPROFILE Core\n");
    assert_eq!(e.kind, ErrorKind::X3d);
    let e = err("#X3D V3.0 utf8\nGroup { }\n");
    assert!(e.expected.contains("PROFILE"), "{e}");
}

#[test]
fn nesting_depth_is_bounded() {
    let mut text = String::from("#VRML V2.0 utf8\n");
    for _ in 0..200 {
        text.push_str("Group { children [ ");
    }
    let e = err(&text);
    assert_eq!(e.kind, ErrorKind::TooDeep);
    assert_eq!((e.line, e.column), (2, 19 * 128 + 7));
    let deep = "[".repeat(1_000_000);
    assert_eq!(
        err(&format!("#VRML V2.0 utf8\nGroup {{ children {deep}")).kind,
        ErrorKind::TooDeep
    );
    let shallow = Limits {
        max_depth: 4,
        ..Limits::default()
    };
    let e = parse_bytes(
        b"#VRML V2.0 utf8\nGroup { children [ Group { children [ Group { } ] } ] }",
        "d.wrl",
        &shallow,
    )
    .unwrap_err();
    assert!(e.to_string().contains("at most 4 nested brackets"), "{e}");
}

#[test]
fn input_size_is_bounded() {
    let small = Limits {
        max_input: 10,
        ..Limits::default()
    };
    let e = parse_bytes(b"#VRML V2.0 utf8\n", "big.wrl", &small).unwrap_err();
    assert!(
        e.to_string().contains("larger than the limit of 10 bytes"),
        "{e}"
    );
    let e = parse_bytes(
        b"#VRML V2.0 utf8\nWorldInfo { title \"\xff\" }",
        "enc.wrl",
        &Limits::default(),
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "enc.wrl:2:20: expected UTF-8 text, found invalid byte 0xFF"
    );
}

#[test]
fn truncations_of_a_valid_file_never_panic() {
    let (text, _) = crate::fixture("protos.wrl");
    for cut in 0..text.len() {
        if text.is_char_boundary(cut) {
            let _ = parse(&text[..cut], "cut.wrl");
        }
    }
}

#[test]
fn the_deepest_accepted_nesting_parses_on_a_small_stack() {
    // 127 levels of `Transform { children [` plus a leaf: 255 brackets, just inside the limit.
    let mut text = String::from("#VRML V2.0 utf8\n");
    for _ in 0..127 {
        text.push_str("Transform { children [ ");
    }
    text.push_str("Shape { }");
    for _ in 0..127 {
        text.push_str(" ] }");
    }
    // Test threads have 2 MiB of stack; a browser's wasm stack is about 1 MiB.
    let t = std::thread::Builder::new()
        .stack_size(1 << 20)
        .spawn(move || {
            let doc = parse(&text, "deep.wrl").unwrap();
            assert_eq!(doc.node_count(), 128);
            let again = parse(&doc.to_pretty(), "deep2.wrl").unwrap();
            assert!(again.same_meaning(&doc));
        });
    t.unwrap().join().unwrap();
}

#[test]
fn node_fields_hold_nodes_of_their_role() {
    let e = err("#VRML V2.0 utf8\nShape { geometry Material { } }\n");
    assert_eq!((e.kind, e.line, e.column), (ErrorKind::TypeMismatch, 2, 18));
    assert!(
        e.expected.contains("geometry node for Shape.geometry"),
        "{e}"
    );
    let e = err("#VRML V2.0 utf8\nGroup { children [ Shape { } Box { } ] }\n");
    assert_eq!((e.column, e.found.as_str()), (30, "'Box'"));
    let e = err(
        "#VRML V2.0 utf8\nShape { appearance Appearance { material DEF M Material { } } }\nShape { appearance USE M }\n",
    );
    assert_eq!((e.line, e.column), (3, 20));
    // Root nodes are children nodes (ISO/IEC 14772-1 4.4.2.1), in VRML97 files.
    let e = err("#VRML V2.0 utf8\nGroup { }\n  Coordinate { point [ 0 0 0 ] }\n");
    assert_eq!((e.kind, e.line, e.column), (ErrorKind::TypeMismatch, 3, 3));
    assert!(
        e.expected
            .contains("children node for a root node of the file"),
        "{e}"
    );
    let e = err("#VRML V2.0 utf8\nPROTO Red [] { Material { } }\nRed { }\n");
    assert_eq!((e.line, e.found.as_str()), (3, "'Red' (a Material)"));
    parse(
        "#VRML V2.0 utf8\nPROTO G [] { Group { } Material { } }\nEXTERNPROTO E [] \"e.wrl\"\nG { } E { }\n",
        "ok.wrl",
    )
    .unwrap();
    parse(
        "#X3D V3.0 utf8\nPROFILE Immersive\nCoordinate { }\n",
        "ok.x3dv",
    )
    .unwrap();
    // A PROTO instance stands for the first node of its body; EXTERNPROTOs for anything.
    let e = err(
        "#VRML V2.0 utf8\nPROTO Red [] { Material { diffuseColor 1 0 0 } }\nShape { geometry Red { } }\n",
    );
    assert_eq!(e.found, "'Red' (a Material)");
    parse("#VRML V2.0 utf8\nPROTO Red [] { Material { diffuseColor 1 0 0 } }\nShape { appearance Appearance { material Red { } } }\n", "ok.wrl").unwrap();
    parse(
        "#VRML V2.0 utf8\nEXTERNPROTO E [] \"e.wrl\"\nShape { geometry E { } appearance E { } }\n",
        "ok.wrl",
    )
    .unwrap();
    // Script and PROTO fields hold any node.
    parse("#VRML V2.0 utf8\nScript { field SFNode n Material { } }\nPROTO Q [ field MFNode k [ Box { } ] ] { Group { } }\n", "ok.wrl").unwrap();
}

/// A classic file of millions of empty nodes is refused at the first node body past
/// `Limits::max_nodes`, before pest runs (3 million `Group {}` took 13 s and 1.1 GB).
#[test]
fn a_file_of_more_node_bodies_than_the_node_budget_is_refused_at_the_first_past_it() {
    let budget = Limits::default().max_nodes;
    assert_eq!(budget, 1 << 18);
    let text = format!("#VRML V2.0 utf8\n{}", "Group {}\n".repeat(budget + 1));
    let e = err(&text);
    assert_eq!(e.kind, ErrorKind::TooDeep, "{e}");
    assert_eq!(
        e.to_string(),
        format!(
            "t.wrl:{}:7: expected at most 262144 node bodies ('{{') in one file (Limits::max_nodes), found node body 262145",
            1 + budget + 1
        )
    );
    // At the budget exactly, the file loads.
    let text = format!("#VRML V2.0 utf8\n{}", "Group {}\n".repeat(budget));
    assert_eq!(parse(&text, "t.wrl").unwrap().node_count(), budget);
}

#[test]
fn the_node_budget_does_not_count_braces_in_strings_or_comments() {
    let two = Limits {
        max_nodes: 2,
        ..Limits::default()
    };
    let text = "#VRML V2.0 utf8\n# {{{{ not nodes\nWorldInfo { info [ \"{{{{\" ] }\nGroup { }\n";
    let doc = parse_bytes(text.as_bytes(), "t.wrl", &two).unwrap();
    assert_eq!(doc.node_count(), 2);
    let three = format!("{text}Group {{ }}\n");
    match parse_bytes(three.as_bytes(), "t.wrl", &two) {
        Err(vrml_parser::Error::Parse(e)) => {
            assert_eq!(
                (e.kind, e.line, e.column),
                (ErrorKind::TooDeep, 5, 7),
                "{e}"
            );
        }
        other => panic!(
            "not refused by the node budget: {:?}",
            other.map(|d| d.node_count())
        ),
    }
}
