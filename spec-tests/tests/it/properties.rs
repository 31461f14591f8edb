//! Properties of the parser over generated scenes: they parse, write back byte for byte,
//! and their pretty print parses back equal in meaning; random byte edits of valid files
//! never panic or hang.

use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

use crate::scene_gen::{self, NodeDef};

fn catalogue() -> Vec<NodeDef> {
    crate::catalogue()
}

fn tape() -> impl Strategy<Value = Vec<u32>> {
    proptest::collection::vec(any::<u32>(), 0..600)
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // The tests live in tests/it/, where proptest cannot find a crate root to write beside.
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/properties.txt",
        ))),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(96))]

    /// A generated scene parses; the lossless writer gives it back unchanged; its pretty print
    /// parses back to a document equal in meaning, and printing that again changes nothing.
    #[test]
    fn generated_scenes_survive_pretty_print(t in tape()) {
        let text = scene_gen::render(&catalogue(), &t);
        round_trip(&text)?;
    }

    /// Random edits (insert, delete, overwrite, duplicate a slice) of valid scenes give a
    /// result or a typed error, never a panic, and return promptly.
    #[test]
    fn byte_edits_never_panic(t in tape(), edits in proptest::collection::vec((any::<u16>(), any::<u8>(), 0u8..4), 1..12)) {
        let bytes = apply_edits(scene_gen::render(&catalogue(), &t).into_bytes(), &edits);
        parse_promptly(bytes)?;
    }
}

/// Small real files to damage: the classic-encoded corpus files under 16 KiB (empty when the
/// corpus is absent; the generated scenes above still run).
fn corpus_seeds() -> &'static [Vec<u8>] {
    static SEEDS: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let Some(root) =
            facekit_test_support::corpus::root("byte_edits_of_corpus_files_never_panic")
        else {
            return Vec::new();
        };
        let vrml = facekit_test_support::corpus::folder(&root, "vrml");
        let files = spec_tests::corpus::discover(&[vrml]).unwrap_or_default();
        files
            .iter()
            .filter_map(|f| std::fs::read(&f.path).ok())
            .filter(|b| {
                b.len() < 16 * 1024 && !b.starts_with(&[0x1f, 0x8b]) && b.first() == Some(&b'#')
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(config(64))]

    /// The same damage applied to real corpus files.
    #[test]
    fn byte_edits_of_corpus_files_never_panic(pick in any::<usize>(), edits in proptest::collection::vec((any::<u16>(), any::<u8>(), 0u8..4), 1..12)) {
        let seeds = corpus_seeds();
        if seeds.is_empty() {
            // Skipped (the note was given once); with FACEKIT_CORPUS or CI
            // set a missing corpus failed in `corpus_seeds`.
            prop_assert!(!facekit_test_support::corpus::required(), "no small corpus files to damage");
            return Ok(());
        }
        prop_assert!(seeds.len() >= 300, "only {} small corpus files to damage", seeds.len());
        let bytes = apply_edits(seeds[pick % seeds.len()].clone(), &edits);
        parse_promptly(bytes)?;
    }
}

/// Inserts, deletes, overwrites a byte or duplicates a short slice, then bounds the size.
fn apply_edits(mut bytes: Vec<u8>, edits: &[(u16, u8, u8)]) -> Vec<u8> {
    for &(at, byte, op) in edits {
        let at = if bytes.is_empty() {
            0
        } else {
            at as usize % bytes.len()
        };
        match op {
            0 => bytes.insert(at, byte),
            1 if !bytes.is_empty() => {
                bytes.remove(at);
            }
            2 if !bytes.is_empty() => bytes[at] = byte,
            _ => {
                // Duplicate a short slice: nesting and repetition are what stress a parser.
                let end = (at + byte as usize % 64).min(bytes.len());
                let slice = bytes[at..end].to_vec();
                bytes.splice(at..at, slice);
            }
        }
    }
    // Bound the input so that a case is cheap and a hang is a bug, not a big file.
    bytes.truncate(64 * 1024);
    bytes
}

/// Parse, lossless write, pretty print, re-parse, compare, print again.
fn round_trip(text: &str) -> Result<(), TestCaseError> {
    let doc = match vrml_parser::parse_bytes(
        text.as_bytes(),
        "generated.wrl",
        &vrml_parser::Limits::default(),
    ) {
        Ok(d) => d,
        Err(e) => {
            return Err(TestCaseError::fail(format!(
                "a valid generated scene was rejected: {e}\n{text}"
            )));
        }
    };
    prop_assert_eq!(doc.write_lossless(), text);
    let printed = doc.to_pretty();
    let again = match vrml_parser::parse_bytes(
        printed.as_bytes(),
        "pretty.wrl",
        &vrml_parser::Limits::default(),
    ) {
        Ok(d) => d,
        Err(e) => {
            return Err(TestCaseError::fail(format!(
                "the pretty print does not parse: {e}\n--- input\n{text}\n--- pretty\n{printed}"
            )));
        }
    };
    prop_assert!(
        doc.same_meaning(&again),
        "pretty print changed the scene\n--- input\n{}\n--- pretty\n{}",
        text,
        printed
    );
    prop_assert_eq!(
        again.to_pretty(),
        printed,
        "the pretty print is not a fixed point"
    );
    Ok(())
}

/// One scene for each of the 54 node types, so that every type is round-tripped on every run.
#[test]
fn every_node_type_round_trips() {
    let cat = catalogue();
    for (i, n) in cat.iter().enumerate() {
        for seed in 0..3u64 {
            let t = xorshift_tape(0x9e37_79b9 ^ (i as u64) << 8 ^ seed, 300);
            let text = scene_gen::render_with_focus(&cat, &t, Some(&n.name));
            if let Err(e) = round_trip(&text) {
                panic!("{} (seed {seed}): {e}", n.name);
            }
        }
    }
}

fn xorshift_tape(mut state: u64, len: usize) -> Vec<u32> {
    state |= 1;
    (0..len)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u32
        })
        .collect()
}

/// Deep nesting and long MF lists: an error or a document, no stack overflow or hang.
#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let depth = 100_000;
    let mut s = String::from("#VRML V2.0 utf8\n");
    for _ in 0..depth {
        s.push_str("Group { children [ ");
    }
    parse_promptly(s.into_bytes()).unwrap();
    let mut s = String::from("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndex [");
    for i in 0..200_000 {
        s.push_str(&format!("{i} "));
    }
    parse_promptly(s.into_bytes()).unwrap();
}

/// Parses on another thread and waits for it. The limit is a hang guard (the inputs are at
/// most 64 KiB or trivially regular), not a speed requirement.
fn parse_promptly(bytes: Vec<u8>) -> Result<(), TestCaseError> {
    let (tx, rx) = mpsc::channel();
    let shown = String::from_utf8_lossy(&bytes[..bytes.len().min(2000)]).into_owned();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let r = std::panic::catch_unwind(|| {
                if let Ok(doc) =
                    vrml_parser::parse_bytes(&bytes, "edited.wrl", &vrml_parser::Limits::default())
                {
                    // What parses must also write back and print. (Edits can make a UTF-16 BOM
                    // or the gzip magic, whose text is not the bytes themselves.)
                    let decoded = bytes.starts_with(&[0xff, 0xfe])
                        || bytes.starts_with(&[0xfe, 0xff])
                        || bytes.starts_with(&[0x1f, 0x8b]);
                    if !decoded {
                        assert_eq!(doc.write_lossless().as_bytes(), &bytes[..]);
                    }
                    let _ = doc.to_pretty();
                }
            });
            let _ = tx.send(r.is_ok());
        })
        .expect("spawn a parser thread");
    match rx.recv_timeout(Duration::from_secs(60)) {
        Ok(true) => Ok(()),
        Ok(false) => Err(TestCaseError::fail(format!(
            "the parser panicked on:\n{shown}"
        ))),
        Err(_) => Err(TestCaseError::fail(format!(
            "the parser did not return within 60 s on:\n{shown}"
        ))),
    }
}

/// The generator has a place for every standard node type (every_node_type_round_trips uses
/// it) and declares every VRML97 field type.
#[test]
fn the_generator_covers_every_node_and_field_type() {
    let cat = catalogue();
    assert_eq!(cat.len(), 54, "the VRML97 catalogue has 54 node types");
    let reachable = scene_gen::reachable_types();
    for n in &cat {
        assert!(
            reachable.contains(&n.name.as_str()),
            "{} is never generated",
            n.name
        );
    }
    // Over a few hundred scenes (a fixed seed) every VRML97 field type is declared somewhere.
    let mut seen_types = std::collections::BTreeSet::new();
    for s in 0..400u64 {
        let text = scene_gen::render(&cat, &xorshift_tape(0x2545_f491 + s, 600));
        for ty in scene_gen::FIELD_TYPES {
            if text.contains(&format!(" {ty} ")) {
                seen_types.insert(*ty);
            }
        }
    }
    let missing: Vec<_> = scene_gen::FIELD_TYPES
        .iter()
        .filter(|t| !seen_types.contains(*t))
        .collect();
    assert!(
        missing.is_empty(),
        "field types never declared: {missing:?}"
    );
}

/// The comparison the round trip relies on can say "different": one changed value, one
/// missing ROUTE or a renamed DEF is a different scene, while spacing and spelling are not.
#[test]
fn same_meaning_tells_scenes_apart() {
    let parse = |t: &str| vrml_parser::parse(t, "t.wrl").unwrap();
    let base = "#VRML V2.0 utf8\nDEF T Transform { translation 1 2 3 children Shape { geometry Box {} } }\nDEF S TimeSensor {}\nROUTE S.isActive TO S.set_enabled\n";
    let a = parse(base);
    let respaced = parse(
        &base
            .replace("1 2 3", "1.0,2e0 , +3")
            .replace("Box {}", "Box{} # c\n"),
    );
    assert!(a.same_meaning(&respaced));
    for changed in [
        base.replace("1 2 3", "1 2 3.001"),
        base.replace("ROUTE S.isActive TO S.set_enabled\n", ""),
        base.replace("Box {}", "Sphere {}"),
        base.replace("DEF T ", "DEF U "),
    ] {
        assert!(
            !a.same_meaning(&parse(&changed)),
            "not told apart:\n{changed}"
        );
    }
}
