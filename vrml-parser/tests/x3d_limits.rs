//! Hostile X3D XML: the node budget ([`Limits::max_nodes`]), the nesting limit
//! ([`Limits::max_depth`]) and the attribute and namespace bounds refuse a file at the
//! element that passes them, with its line and column, before a tree of it is built.

use vrml_parser::{ErrorKind, Limits, ParseError, parse_bytes};

fn load(text: &str, limits: &Limits) -> Result<vrml_parser::Document, ParseError> {
    match parse_bytes(text.as_bytes(), "hostile.x3d", limits) {
        Ok(doc) => Ok(doc),
        Err(vrml_parser::Error::Parse(e)) => Err(e),
        Err(e) => panic!("not a parse error: {e}"),
    }
}

/// A file whose Scene holds `scene`, each element on a line of its own after line 3.
fn file(scene: &str) -> String {
    format!(
        "<?xml version='1.0'?>\n<X3D profile='Interchange' version='3.3'>\n<Scene>\n{scene}</Scene>\n</X3D>\n"
    )
}

#[test]
fn a_file_of_more_groups_than_the_node_budget_is_refused_at_the_first_past_it() {
    let budget = Limits::default().max_nodes;
    assert_eq!(budget, 1 << 18);
    // 2^18 + 1 empty Groups (2.4 MB): the one past the budget is on line 3 + 2^18 + 1.
    let text = file(&"<Group/>\n".repeat(budget + 1));
    let e = load(&text, &Limits::default()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooDeep, "{e}");
    assert_eq!((e.line, e.column), (3 + budget + 1, 1), "{e}");
    assert_eq!(
        e.to_string(),
        format!(
            "hostile.x3d:{}:1: expected at most 262144 nodes in one file (Limits::max_nodes), found node 262145 'Group'",
            3 + budget + 1
        )
    );
}

#[test]
fn the_node_budget_counts_nodes_not_other_elements() {
    let small = Limits {
        max_nodes: 100,
        ..Limits::default()
    };
    // 100 nodes with a comment in each pair: within the budget.
    let hundred = "<Transform><!-- a note --><Shape/></Transform>\n".repeat(50);
    let doc = load(&file(&hundred), &small).unwrap();
    assert_eq!(doc.node_count(), 100);
    let e = load(&file(&format!("{hundred}<Group/>\n")), &small).unwrap_err();
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::TooDeep, 54, 1),
        "{e}"
    );
    assert!(e.expected.contains("at most 100 nodes"), "{e}");
    // Elements the scan takes for structure but the transcoder reads as nodes (lenient mode
    // keeps an unknown `Scene` inside a Group) are counted by the transcoder, exactly.
    let lenient = Limits {
        max_nodes: 10,
        ..Limits::lenient()
    };
    let text = file(&format!("<Group>\n{}</Group>\n", "<Scene/>\n".repeat(20)));
    let e = load(&text, &lenient).unwrap_err();
    assert_eq!((e.line, e.column), (4 + 10, 1), "{e}");
    assert_eq!(e.found, "node 11 'Scene'", "{e}");
}

#[test]
fn deep_nesting_is_refused_by_the_depth_limit_not_the_stack() {
    // 100,000 nested Groups (1.5 MB): the 257th is past the limit of 256.
    let n = 100_000;
    let text = file(&format!(
        "{}\n{}\n",
        "<Group>".repeat(n),
        "</Group>".repeat(n)
    ));
    let e = load(&text, &Limits::default()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooDeep, "{e}");
    assert_eq!((e.line, e.column), (4, 256 * 7 + 1), "{e}");
    assert_eq!(
        e.to_string(),
        "hostile.x3d:4:1793: expected nodes nested at most 256 deep (Limits::max_depth), found 'Group' at depth 257"
    );
    // The transcoding is then held to the classic limit, 256 brackets: a Group's children
    // are two levels (`Group { children [`), so 128 nested Groups are read and the 129th is
    // refused, at its name in the XML.
    let nested = |k: usize| {
        file(&format!(
            "{}{}\n",
            "<Group>".repeat(k),
            "</Group>".repeat(k)
        ))
    };
    assert_eq!(
        load(&nested(128), &Limits::default()).unwrap().node_count(),
        128
    );
    let e = load(&nested(129), &Limits::default()).unwrap_err();
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::TooDeep, 4, 128 * 7 + 2),
        "{e}"
    );
    // Wrappers that are not nodes (a ProtoInstance's fieldValue inside fieldValue, which no
    // X3D file has) are bounded too: at most 2 x 256 + 8 elements deep.
    let wrapped = file(&format!(
        "<ProtoInstance name='P'>{}",
        "<fieldValue name='f'>".repeat(n)
    ));
    let e = load(&wrapped, &Limits::lenient()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooDeep, "{e}");
    assert!(e.expected.contains("nested at most 520 deep"), "{e}");
}

#[test]
fn attributes_and_namespace_declarations_are_bounded() {
    // roxmltree compares each attribute with those before it: 100,000 attributes on one
    // element took 42 s. More than 256 are refused at the element.
    let attrs: String = (0..100_000).map(|i| format!(" a{i}='1'")).collect();
    let e = load(&file(&format!("<Group{attrs}/>\n")), &Limits::lenient()).unwrap_err();
    assert_eq!(
        (e.kind, e.line, e.column),
        (ErrorKind::TooDeep, 4, 1),
        "{e}"
    );
    assert!(
        e.expected.contains("at most 256 attributes on one element"),
        "{e}"
    );
    // 256 attributes are read (lenient: unknown fields are warnings).
    let attrs: String = (0..256).map(|i| format!(" a{i}='1'")).collect();
    let doc = load(&file(&format!("<Group{attrs}/>\n")), &Limits::lenient()).unwrap();
    assert_eq!(doc.warnings().len(), 256);
    // Each element declaring namespaces copies its ancestors' declarations.
    let ns = "<Group xmlns:a='urn:a' xmlns:b='urn:b'>".repeat(100);
    let e = load(&file(&ns), &Limits::default()).unwrap_err();
    assert!(e.expected.contains("namespace declarations"), "{e}");
    assert_eq!((e.line, e.column), (4, 32 * 39 + 1), "{e}");
}

#[test]
fn many_container_fields_and_proto_fields_read_in_one_pass() {
    // A node whose children name many container fields, a PROTO of many fields and an
    // instance giving each: the transcoder looks each up in a map (a list was searched).
    let n = 2_000;
    let fields: String = (0..n)
        .map(|i| {
            format!("<field name='f{i}' type='SFInt32' accessType='initializeOnly' value='0'/>\n")
        })
        .collect();
    let values: String = (0..n)
        .map(|i| format!("<fieldValue name='f{i}' value='{i}'/>\n"))
        .collect();
    let text = file(&format!(
        "<ProtoDeclare name='P'><ProtoInterface>\n{fields}</ProtoInterface><ProtoBody><Group/></ProtoBody></ProtoDeclare>\n<ProtoInstance name='P'>\n{values}</ProtoInstance>\n"
    ));
    let doc = load(&text, &Limits::default()).unwrap();
    let p = doc.protos().next().unwrap();
    assert_eq!(p.name(), "P");
    let inst = doc.roots().find(|r| r.type_name() == "P").unwrap();
    assert_eq!(
        inst.field("f1999"),
        Some(vrml_parser::FieldValue::SFInt32(1999))
    );
    let kids: String = (0..n)
        .map(|i| format!("<Shape containerField='c{i}'/>\n"))
        .collect();
    let doc = load(
        &file(&format!("<Group>\n{kids}</Group>\n")),
        &Limits::lenient(),
    )
    .unwrap();
    // Each unknown container field is a warning at its element's containerField.
    assert_eq!(doc.warnings().len(), n);
    let w = &doc.warnings()[n - 1];
    assert_eq!((w.line, w.column), (5 + n - 1, 24), "{w}");
}
