//! vrml-parser on any bytes, with the default limits, with strict ones and in lenient mode:
//! never a panic or a hang; a parsed document writes back its text byte for
//! byte (the input itself when it is plain UTF-8), its pretty form parses to
//! the same meaning, and (under the strict limits) its scene expands.
#![no_main]

use libfuzzer_sys::fuzz_target;
use vrml_parser::{Limits, parse_bytes, parse_string};

fn strict() -> Limits {
    Limits {
        max_input: 1 << 20,
        max_decompressed: 1 << 20,
        max_depth: 32,
        max_scene_nodes: 10_000,
        mpeg4_face_nodes: true,
        ..Limits::default()
    }
}

fuzz_target!(|data: &[u8]| {
    let plain_utf8 = !data.starts_with(&[0x1f, 0x8b])
        && !data.starts_with(&[0xff, 0xfe])
        && !data.starts_with(&[0xfe, 0xff]);
    let lenient = Limits {
        max_scene_bytes: 16 << 20,
        ..Limits::lenient()
    };
    for (limits, is_strict) in [(Limits::default(), false), (strict(), true), (lenient, true)] {
        let doc = match parse_bytes(data, "fuzz.wrl", &limits) {
            Ok(doc) => doc,
            Err(e) => {
                let _ = e.to_string();
                continue;
            }
        };
        let lossless = doc.write_lossless();
        assert_eq!(lossless, doc.text(), "write_lossless differs from the text");
        // Lenient mode reads bytes that are not UTF-8 as U+FFFD (and says so).
        if plain_utf8 && std::str::from_utf8(data).is_ok() {
            assert!(
                lossless.as_bytes() == data,
                "write_lossless differs from the input"
            );
        }
        for n in doc.nodes() {
            let _ = (n.type_name(), n.def_name(), n.child_nodes());
            for f in n.fields() {
                let _ = (f.name(), f.field_type(), f.value(), f.is_target());
            }
        }
        let _ = doc.routes().count();
        let _ = doc.protos().count();
        let pretty = doc.to_pretty();
        match parse_string(pretty.clone(), "pretty.wrl", &limits) {
            Ok(again) => assert!(
                doc.same_meaning(&again),
                "the pretty form means something else:\n{pretty}"
            ),
            Err(e) => panic!("the pretty form does not parse: {e}\n{pretty}"),
        }
        if is_strict {
            let _ = doc.scene();
        }
    }
});
