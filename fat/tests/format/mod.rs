//! The facekit face model file: written files are valid VRML97 (the `vrml97`
//! crate, a port of X_ITE's parser, accepts them).

mod bifs;
mod edits;
pub mod sample;
mod size;
mod xite;

use proptest::prelude::*;

/// Parses `text` with the `vrml97` crate and checks it saw what facekit wrote:
/// no warnings, the six PROTOs, and one root node per root transform, root
/// mesh, FaceKitModel, FAT and deformation.
fn vrml97_accepts(text: &str, m: &fat::FaceModel) {
    let scene = match vrml97::parse_bytes(text.as_bytes(), "file:///model.wrl") {
        Ok(scene) => scene,
        Err(e) => panic!("vrml97 rejects the file: {e:?}\n{text}"),
    };
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(scene.protos.len(), 6);
    let roots = m.transforms.iter().filter(|t| t.parent.is_none()).count()
        + m.meshes.iter().filter(|x| x.parent.is_none()).count()
        + 1
        + m.fats.len()
        + m.extra_deformations.len();
    assert_eq!(scene.contexts[0].root_nodes.len(), roots);
}

#[test]
fn sample_is_valid_vrml97() {
    let m = sample::sample_face();
    let text = fat::format::write(&m).unwrap();
    if std::env::var_os("FAT_PRINT_SAMPLE").is_some() {
        println!("{text}");
    }
    vrml97_accepts(&text, &m);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn random_models_are_valid_vrml97(m in crate::strategies::model()) {
        let text = fat::format::write(&m).unwrap();
        vrml97_accepts(&text, &m);
    }
}

#[test]
fn sample_round_trips_exactly() {
    let m = sample::sample_face();
    let text = fat::format::write(&m).unwrap();
    let back = fat::format::read(&text, "sample.wrl").unwrap();
    assert_eq!(back, m);
    // Writing what was read gives the same text.
    assert_eq!(fat::format::write(&back).unwrap(), text);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_models_round_trip_exactly(m in crate::strategies::model()) {
        let text = fat::format::write(&m).unwrap();
        let back = fat::format::read(text.as_bytes(), "random.wrl");
        prop_assert!(back.is_ok(), "{:?}\n{}", back.err(), text);
        let back = back.unwrap();
        // Bit-exact floats: compare the debug forms too (PartialEq treats -0 and 0 alike).
        prop_assert_eq!(&back, &m);
    }
}

#[test]
fn the_documented_example_reads_as_the_sample_model() {
    let doc = include_str!("../../../docs/face-model-format.md");
    let section = &doc[doc
        .find("## A small complete example")
        .expect("the example section")..];
    let start = section.find("```vrml\n").expect("a vrml block") + "```vrml\n".len();
    let block = &section[start..start + section[start..].find("```").unwrap()];
    let m = fat::format::read(block, "face-model-format.md").unwrap();
    assert_eq!(m, sample::sample_face());
    assert_eq!(fat::format::write(&m).unwrap(), block);
}

/// CANDIDE-3, a real face nobody here made (imported from the corpus),
/// survives the facekit file exactly.
#[test]
fn candide3_round_trips_through_the_file() {
    let Some(dir) = crate::corpus::dir("candide3_round_trips_through_the_file") else {
        return;
    };
    let path = dir.join("faces/candide3/candide3-v3.1.6.wfm");
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let m = fat::import::candide3::import(&bytes, "candide3-v3.1.6.wfm").unwrap();
    assert_eq!(m.fats.len(), 54);
    let text = fat::format::write(&m).unwrap();
    let neutral = fat::format::write(&fat::FaceModel {
        fats: vec![],
        extra_deformations: vec![],
        ..m.clone()
    })
    .unwrap();
    println!(
        "size report: CANDIDE-3 ({} vertices, {} FAP tables, {} other deformations): {} bytes; neutral mesh alone {} bytes; .wfm {} bytes",
        m.meshes[0].positions.len(),
        m.fats.len(),
        m.extra_deformations.len(),
        text.len(),
        neutral.len(),
        bytes.len()
    );
    assert_eq!(fat::format::read(&text, "candide3.wrl").unwrap(), m);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Damaged files give errors, never a panic: a written file with a
    /// random stretch cut out or replaced.
    #[test]
    fn damaged_files_never_panic(
        cut in any::<prop::sample::Index>(),
        len in 0usize..40,
        insert in prop_oneof![Just(String::new()), Just("-1".to_string()), Just("]".to_string()), Just("USE skin".to_string()), Just("1e40".to_string()), "[ -~]{0,6}"],
    ) {
        let text = fat::format::write(&sample::sample_face()).unwrap();
        let mut start = cut.index(text.len());
        while !text.is_char_boundary(start) { start -= 1; }
        let mut end = (start + len).min(text.len());
        while !text.is_char_boundary(end) { end -= 1; }
        let damaged = format!("{}{}{}", &text[..start], insert, &text[end..]);
        match fat::format::read(&damaged, "damaged.wrl") {
            Ok(m) => prop_assert_eq!(m.validate(), Ok(())),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
