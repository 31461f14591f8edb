//! The facekit face model file: written files are valid VRML97 (the `vrml97`
//! crate, a port of X_ITE's parser, accepts them).

mod bifs;
mod edits;
mod hostile;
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
        prop_assert_eq!(&back, &m);
        // Bit-exact floats: PartialEq treats -0.0 and 0.0 alike, so compare
        // every float's bits too (the strategies make both zeros).
        prop_assert_eq!(float_bits(&back), float_bits(&m));
    }
}

/// Every f32 of a model, in a fixed order, as bits (`f32::to_bits`), so a
/// comparison sees the sign of a zero.
fn float_bits(m: &fat::FaceModel) -> Vec<u32> {
    let mut out = Vec::new();
    let mut put = |v: &[f32]| out.extend(v.iter().map(|x| x.to_bits()));
    for mesh in &m.meshes {
        for p in mesh.positions.iter().chain(&mesh.normals) {
            put(&p.to_array());
        }
        for t in &mesh.tex_coords {
            put(&t.to_array());
        }
        let mat = &mesh.material;
        put(&mat.diffuse);
        put(&mat.specular);
        put(&mat.emissive);
        put(&[mat.ambient_intensity, mat.shininess, mat.transparency]);
    }
    for t in &m.transforms {
        put(&t.translation.to_array());
        put(&t.rotation);
        put(&t.scale.to_array());
        put(&t.center.to_array());
    }
    for b in m.fdp.points.values() {
        if let fat::FeaturePointBinding::Position(p) = b {
            put(&p.to_array());
        }
    }
    if let Some(f) = &m.fapu_override {
        put(&[f.irisd0, f.es0, f.ens0, f.mns0, f.mw0]);
    }
    for fat in &m.fats {
        for t in &fat.meshes {
            put(&t.borders);
            for d in &t.displacements {
                put(&d.to_array());
            }
        }
        for t in &fat.transforms {
            put(&t.borders);
            for r in &t.rotations {
                put(r);
            }
            for v in t.translations.iter().chain(&t.scales) {
                put(&v.to_array());
            }
        }
    }
    for d in &m.extra_deformations {
        for v in &d.displacements {
            put(&v.to_array());
        }
    }
    out
}

/// A model whose floats include -0.0 in every kind of place the file
/// writes (positions, normals, texture coordinates, material, transform,
/// feature point, FAPU, table displacements) comes back with each sign bit.
#[test]
fn negative_zero_keeps_its_sign_bit_through_the_file() {
    let mut m = sample::sample_face();
    let mesh = &mut m.meshes[0];
    mesh.positions[0].x = -0.0;
    if let Some(n) = mesh.normals.first_mut() {
        n.x = -0.0;
    }
    if let Some(t) = mesh.tex_coords.first_mut() {
        t.y = -0.0;
    }
    mesh.material.diffuse = [0.9, -0.0, 0.6];
    if let Some(t) = m.transforms.first_mut() {
        t.center.x = -0.0;
    }
    for b in m.fdp.points.values_mut() {
        if let fat::FeaturePointBinding::Position(p) = b {
            p.x = -0.0;
        }
    }
    if let Some(f) = &mut m.fapu_override {
        f.irisd0 = -0.0;
    }
    let table = &mut m.fats[0].meshes[0];
    let last = table.displacements.len() - 1;
    table.displacements[last].z = -0.0;
    let before = float_bits(&m);
    let negative_zeros = before.iter().filter(|&&b| b == (-0.0f32).to_bits()).count();
    assert!(
        negative_zeros >= 3,
        "the model holds only {negative_zeros} -0.0s"
    );
    let text = fat::format::write(&m).unwrap();
    let back = fat::format::read(&text, "negative-zero.wrl").unwrap();
    assert_eq!(back, m);
    let after = float_bits(&back);
    assert_eq!(after.len(), before.len());
    for (k, (a, b)) in after.iter().zip(&before).enumerate() {
        assert_eq!(
            a,
            b,
            "float {k}: read back {} (bits {a:#010x}), written {} (bits {b:#010x})",
            f32::from_bits(*a),
            f32::from_bits(*b)
        );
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
    let bytes = crate::corpus::read(&dir, "faces/candide3/candide3-v3.1.6.wfm");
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

/// `format::write` leaves out a Material or Transform field equal to its
/// default; it compares bits, so `specularColor 0 -0 0` is written and reads
/// back with its sign bit (it compared with `==` and dropped it).
#[test]
fn negative_zero_in_a_field_equal_to_its_default_keeps_its_sign_bit() {
    let mut m = sample::sample_face();
    m.meshes[0].material.specular = [0.0, -0.0, 0.0];
    let text = fat::format::write(&m).unwrap();
    let back = fat::format::read(&text, "negative-zero.wrl").unwrap();
    assert_eq!(
        back.meshes[0].material.specular.map(f32::to_bits),
        m.meshes[0].material.specular.map(f32::to_bits)
    );
}

/// A malformed file says where (file:line:column) and keeps the typed error
/// behind its message as the source.
#[test]
fn a_bad_feature_point_label_keeps_its_typed_cause() {
    let m = sample::sample_face();
    let text = fat::format::write(&m).unwrap();
    // The FDP node (after the PROTO declarations) binds 2.1 first.
    let fdp = text.rfind("FaceKitFDP {").expect("an FDP node");
    let label = fdp + text[fdp..].find("\"2.1\"").expect("2.1 bound");
    let bad = format!("{}\"2.x\"{}", &text[..label], &text[label + 5..]);
    let err = fat::format::read(&bad, "bad-label.wrl").unwrap_err();
    assert!(err.position().is_some(), "{err}");
    let cause = std::error::Error::source(&err).expect("a cause");
    assert!(
        cause
            .downcast_ref::<fat::feature_points::ParseFeaturePointError>()
            .is_some(),
        "{cause:?}"
    );
    assert!(err.to_string().contains("2.x"), "{err}");
}
