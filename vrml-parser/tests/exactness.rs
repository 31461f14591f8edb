//! Every f32-typed value is the f32 nearest to its text: parsed straight to f32, never rounded
//! to f64 first (that double rounding can land one ulp off).

use proptest::prelude::*;
use vrml_parser::{FieldValue, parse};

/// Decimals that round differently through f64: just above the midpoint between `x` and the next
/// f32 up, by less than half an f64 ulp, so f64 rounds them onto the midpoint and the f32 tie then
/// goes to even (down) while the nearest f32 is the one above.
fn double_rounding_candidates() -> Vec<(String, f32)> {
    let mut out = Vec::new();
    for i in 0..64u32 {
        let x = f32::from_bits(1.0f32.to_bits() + i * 1237);
        let up = f32::from_bits(x.to_bits() + 1);
        let mid = (f64::from(x) + f64::from(up)) / 2.0;
        // `{:.60}` prints the midpoint exactly (it has fewer than 60 fraction digits).
        let text = format!("{mid:.60}1");
        let direct: f32 = text.parse().unwrap();
        let via_f64 = text.parse::<f64>().unwrap() as f32;
        if direct != via_f64 {
            assert_eq!(
                direct, up,
                "{text}: the nearest f32 is the one above the midpoint"
            );
            out.push((text, direct));
        }
    }
    out
}

/// One scene that puts `t` into every VRML97 f32 field type.
fn scene(t: &str) -> String {
    format!(
        "#VRML V2.0 utf8\n\
         DEF T Transform {{ translation {t} {t} {t} rotation {t} {t} {t} {t} }}\n\
         Shape {{ appearance Appearance {{\n\
           material DEF M Material {{ transparency {t} diffuseColor {t} {t} {t} }}\n\
           textureTransform DEF X TextureTransform {{ center {t} {t} }} }}\n\
         geometry IndexedFaceSet {{\n\
           coord DEF C Coordinate {{ point [ {t} {t} {t} ] }}\n\
           color DEF K Color {{ color [ {t} {t} {t} ] }}\n\
           texCoord DEF U TextureCoordinate {{ point [ {t} {t} ] }} }} }}\n\
         DEF S ScalarInterpolator {{ key [ {t} {t} ] }}\n\
         DEF O OrientationInterpolator {{ keyValue [ {t} {t} {t} {t} ] }}\n"
    )
}

/// Every f32 the scene holds, by field, as bit patterns (so -0 and 0 differ).
fn all_f32s(text: &str) -> Vec<(&'static str, Vec<u32>)> {
    let doc = parse(text, "exact.wrl").unwrap_or_else(|e| panic!("{e}"));
    let get = |def: &str, field: &str| doc.find_def(def).unwrap().field(field).unwrap();
    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
    let flat = |v: FieldValue| -> Vec<u32> {
        match v {
            FieldValue::SFFloat(x) => bits(&[x]),
            FieldValue::SFVec2f(a) => bits(&a),
            FieldValue::SFVec3f(a) | FieldValue::SFColor(a) => bits(&a),
            FieldValue::SFRotation(a) => bits(&a),
            FieldValue::MFFloat(v) => bits(&v),
            FieldValue::MFVec2f(v) => bits(&v.concat()),
            FieldValue::MFVec3f(v) | FieldValue::MFColor(v) => bits(&v.concat()),
            FieldValue::MFRotation(v) => bits(&v.concat()),
            other => panic!("not an f32 field: {other:?}"),
        }
    };
    let fields = [
        ("SFVec3f", "T", "translation"),
        ("SFRotation", "T", "rotation"),
        ("SFFloat", "M", "transparency"),
        ("SFColor", "M", "diffuseColor"),
        ("SFVec2f", "X", "center"),
        ("MFFloat", "S", "key"),
        ("MFRotation", "O", "keyValue"),
        ("MFVec3f", "C", "point"),
        ("MFColor", "K", "color"),
        ("MFVec2f", "U", "point"),
    ];
    fields
        .iter()
        .map(|&(ty, def, field)| (ty, flat(get(def, field))))
        .collect()
}

#[test]
fn a_double_rounding_decimal_reads_as_its_nearest_f32_in_every_f32_type() {
    let cands = double_rounding_candidates();
    assert!(
        cands.len() >= 8,
        "expected several double-rounding decimals, found {}",
        cands.len()
    );
    for (text, direct) in cands.iter().take(8) {
        for (ty, got) in all_f32s(&scene(text)) {
            assert!(!got.is_empty(), "{ty}");
            for g in got {
                assert_eq!(
                    f32::from_bits(g),
                    *direct,
                    "{ty} read {text} through f64 (double rounding)"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn any_f32_written_shortest_reads_back_exactly(
        x in prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO
    ) {
        let text = format!("{x}");
        for (ty, got) in all_f32s(&scene(&text)) {
            for g in got {
                prop_assert_eq!(g, x.to_bits(), "{} from {}", ty, text);
            }
        }
    }
}
