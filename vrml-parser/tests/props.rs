//! Properties: any parsed text writes back identically; pretty printing keeps the meaning;
//! random edits never panic.

use proptest::prelude::*;
use vrml_parser::parse;

fn float() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1000i32..1000).prop_map(|i| i.to_string()),
        (-1e6f32..1e6).prop_map(|f| format!("{f}")),
        (-1e3f64..1e3).prop_map(|f| format!("{f:e}")),
        (0u32..1000).prop_map(|i| format!(".{i}")),
        (0u32..100).prop_map(|i| format!("+{i}.")),
    ]
}

fn blank() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(" ".to_string()),
        Just(",".to_string()),
        Just("\n  ".to_string()),
        Just(" # note\n".to_string()),
        Just("\r\n".to_string()),
        Just("\t".to_string())
    ]
}

fn floats(n: usize) -> impl Strategy<Value = String> {
    (
        prop::collection::vec(float(), n),
        prop::collection::vec(blank(), n),
    )
        .prop_map(|(f, b)| {
            f.iter()
                .zip(&b)
                .map(|(f, b)| format!("{f}{b}"))
                .collect::<String>()
        })
}

/// A random scene: transforms with shapes, arrays, strings, DEF/USE, a PROTO and a ROUTE.
fn scene() -> impl Strategy<Value = String> {
    let node = (floats(3), floats(4), prop::collection::vec(floats(3), 0..20), prop::collection::vec(0i32..50, 0..30), "[a-zA-Z \\\\\"]{0,12}", any::<bool>())
        .prop_map(|(t, r, pts, idx, s, b)| {
            let pts: String = pts.iter().map(|p| format!("{p}, ")).collect();
            let idx: String = idx.iter().map(|i| format!("{i} ")).collect();
            let s = s.replace('\\', "\\\\").replace('"', "\\\"");
            format!(
                "Transform {{ translation {t} rotation {r}\n children [ Shape {{ geometry IndexedFaceSet {{ coord Coordinate {{ point [ {pts}] }} coordIndex [ {idx}] solid {} }} }}\n WorldInfo {{ title \"{s}\" }} ] }}\n",
                if b { "TRUE" } else { "FALSE" }
            )
        });
    prop::collection::vec(node, 1..5).prop_map(|nodes| {
        let mut text = String::from("#VRML V2.0 utf8\nPROTO P [ field SFFloat r 1 exposedField MFString s [ \"x\" ] ] { Shape { geometry Sphere { radius IS r } } }\n");
        for (i, n) in nodes.iter().enumerate() {
            text.push_str(&format!("DEF N{i} {n}"));
        }
        text.push_str("DEF TS TimeSensor { } Group { children [ USE N0 P { r 2 } ] }\nROUTE TS.isActive TO TS.set_enabled\n");
        text
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn parsed_text_writes_back_identically(text in scene()) {
        let doc = parse(&text, "p.wrl").unwrap();
        prop_assert_eq!(doc.write_lossless(), text);
    }

    #[test]
    fn pretty_print_parses_back_equal(text in scene()) {
        let doc = parse(&text, "p.wrl").unwrap();
        let pretty = doc.to_pretty();
        let again = parse(&pretty, "pretty.wrl").unwrap();
        prop_assert!(again.same_meaning(&doc), "{}", pretty);
    }

    #[test]
    fn byte_edits_never_panic(text in scene(), edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let mut bytes = text.into_bytes();
        for (i, b) in edits {
            let k = i.index(bytes.len());
            bytes[k] = b;
        }
        let _ = vrml_parser::parse_bytes(&bytes, "e.wrl", &vrml_parser::Limits::default());
    }
}
