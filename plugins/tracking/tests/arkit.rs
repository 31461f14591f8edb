//! The ARKit mapping: the shipped file, its errors, map and unmap.

use fap_tracking::arkit::{ARKIT_BLENDSHAPES, ArkitMapping, DEFAULT_ARKIT_TOML, index_of};
use fap_tracking::mapping::MappingError;

fn weight(name: &str, w: f32) -> [f32; 52] {
    let mut weights = [0.0; 52];
    weights[index_of(name).unwrap()] = w;
    weights
}

#[test]
fn the_names_are_those_fat_compose_bakes() {
    let baked: Vec<&str> = fat_compose::morph_sets::ARKIT
        .iter()
        .map(|s| s.name)
        .collect();
    assert_eq!(baked, ARKIT_BLENDSHAPES);
}

#[test]
fn the_shipped_mapping_is_the_table_fat_compose_bakes() {
    let mapping = ArkitMapping::default();
    for (shape, baked) in mapping.shapes.iter().zip(&fat_compose::morph_sets::ARKIT) {
        let mut want = baked.faps.to_vec();
        want.sort_by_key(|&(n, _)| n);
        assert_eq!(shape, &want, "{}", baked.name);
    }
}

#[test]
fn each_shape_moves_the_face_as_its_name_says() {
    let m = ArkitMapping::default();
    let f = |name: &str| m.map(&weight(name, 1.0), None, None);
    assert!(f("jawOpen").get(3).unwrap() > 0.0, "open_jaw");
    assert!(f("eyeBlinkLeft").get(19).unwrap() > 0.0, "close_t_l_eyelid");
    assert_eq!(
        f("eyeBlinkLeft").get(20),
        Some(0.0),
        "the right eyelid stays"
    );
    assert!(
        f("eyeBlinkRight").get(20).unwrap() > 0.0,
        "close_t_r_eyelid"
    );
    let smile = f("mouthSmileLeft");
    assert!(smile.get(53).unwrap() > 0.0, "stretch_l_cornerlip");
    assert!(smile.get(59).unwrap() > 0.0, "raise_l_cornerlip");
    assert!(
        f("mouthSmileRight").get(60).unwrap() > 0.0,
        "raise_r_cornerlip"
    );
    assert!(f("browInnerUp").get(31).unwrap() > 0.0, "raise_l_i_eyebrow");
    assert!(f("browDownLeft").get(31).unwrap() < 0.0);
    assert!(
        f("eyeLookOutLeft").get(23).unwrap() > 0.0,
        "yaw_l_eyeball to the face's left"
    );
    assert!(
        f("eyeLookDownLeft").get(25).unwrap() > 0.0,
        "pitch_l_eyeball down"
    );
    assert!(
        f("jawRight").get(15).unwrap() > 0.0,
        "shift_jaw to the face's right"
    );
    assert!(f("tongueOut").get(45).unwrap() > 0.0, "thrust_tongue_tip");
    // Weights scale linearly and add.
    assert_eq!(
        m.map(&weight("jawOpen", 0.25), None, None).get(3),
        Some(200.0)
    );
}

#[test]
fn head_and_eye_angles_follow_the_rotations_table() {
    let m = ArkitMapping::default();
    let rest = [0.0; 52];
    // Live Link Face's yaw is positive towards the face's right; FAP 49's
    // positive direction is the face's left.
    let f = m.map(&rest, Some([0.1, 0.0, 0.0]), None);
    assert_eq!(f.get(49), Some(-10_000.0));
    assert_eq!(f.get(48), Some(0.0));
    let f = m.map(&rest, Some([0.0, 0.2, 0.0]), None);
    assert!(f.get(48).unwrap() > 0.0, "pitch down");
    // Eye angles replace the eyeLook shapes' gaze terms but keep their lids.
    let look = weight("eyeLookDownLeft", 1.0);
    let without = m.map(&look, None, None);
    let with = m.map(&look, None, Some([0.0, 0.1, 0.0, 0.1]));
    assert_eq!(without.get(25), Some(40_000.0));
    assert_eq!(with.get(25), Some(10_000.0));
    assert_eq!(with.get(26), Some(10_000.0));
    assert_eq!(with.get(19), without.get(19));
}

#[test]
fn round_trip_keeps_the_strongest_shapes() {
    let m = ArkitMapping::default();
    let mut w = [0.0; 52];
    for (name, v) in [
        ("jawOpen", 0.8),
        ("mouthSmileLeft", 0.6),
        ("eyeBlinkRight", 0.9),
        ("browInnerUp", 0.4),
    ] {
        w[index_of(name).unwrap()] = v;
    }
    let back = m.unmap(&m.map(&w, None, None));
    let mut order: Vec<usize> = (0..52).collect();
    order.sort_by(|&a, &b| back[b].total_cmp(&back[a]));
    let top: Vec<&str> = order[..4].iter().map(|&i| ARKIT_BLENDSHAPES[i]).collect();
    for name in ["jawOpen", "mouthSmileLeft", "eyeBlinkRight", "browInnerUp"] {
        assert!(top.contains(&name), "{name} not among {top:?}: {back:?}");
        let i = index_of(name).unwrap();
        assert!(
            (back[i] - w[i]).abs() < 0.1,
            "{name}: {} for {}",
            back[i],
            w[i]
        );
    }
}

#[test]
fn a_bad_mapping_is_located() {
    let text = "[blendshapes]\njawOpen = { 3 = 800 }\neyeBlinkMiddle = { 19 = 1 }\n";
    match ArkitMapping::from_toml(text).unwrap_err() {
        MappingError::Invalid {
            line,
            column,
            message,
            ..
        } => {
            assert_eq!((line, column), (3, 1));
            assert!(message.contains("eyeBlinkMiddle"), "{message}");
        }
        e => panic!("{e}"),
    }
    let e = ArkitMapping::from_toml("[blendshapes]\njawOpen = { 99 = 800 }\n").unwrap_err();
    assert!(
        e.to_string().starts_with("<arkit mapping>:2:13: FAP 99"),
        "{e}"
    );
    let e = ArkitMapping::from_toml("[blendshapes]\njawOpen = { 3 = \"x\" }\n").unwrap_err();
    assert!(matches!(e, MappingError::Syntax { line: 2, .. }), "{e}");
    let e = ArkitMapping::from_toml("[rotations]\nhead_yaw = { fap = 49 }\n").unwrap_err();
    assert!(matches!(e, MappingError::Syntax { line: 2, .. }), "{e}");
}

#[test]
fn an_edited_mapping_changes_what_is_driven() {
    let text = DEFAULT_ARKIT_TOML.replace("jawOpen = { 3 = 800,", "jawOpen = { 3 = 400,");
    let m = ArkitMapping::from_toml(&text).unwrap();
    assert_eq!(
        m.map(&weight("jawOpen", 1.0), None, None).get(3),
        Some(400.0)
    );
    // A mapping of one shape drives only its FAPs.
    let m = ArkitMapping::from_toml("[blendshapes]\njawOpen = { 3 = 800 }\n").unwrap();
    let f = m.map(&weight("jawOpen", 1.0), Some([0.1, 0.1, 0.1]), None);
    assert_eq!(f.mask.iter().collect::<Vec<_>>(), [3]);
}
