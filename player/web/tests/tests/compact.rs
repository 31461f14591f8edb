//! The compact face (src/compact.rs): what the face modules and the page's
//! GLB reader hand the core wasm.

use facekit_web::Player;
use facekit_web::compact::{self, CompactError};

#[test]
fn the_demo_face_survives_the_compact_form_and_plays_the_same() {
    let face = facekit_demo::face();
    let bytes = compact::write(&face);
    let back = compact::read(&bytes).unwrap();
    // Everything the page plays is kept (texture coordinates, extra
    // deformations and metadata are not carried).
    assert_eq!(back.meshes.len(), face.meshes.len());
    for (a, b) in back.meshes.iter().zip(&face.meshes) {
        assert_eq!(
            (&a.positions, &a.normals, &a.triangles),
            (&b.positions, &b.normals, &b.triangles)
        );
        assert_eq!(
            (a.parent, &a.material.diffuse, a.solid),
            (b.parent, &b.material.diffuse, b.solid)
        );
    }
    assert!(back.meshes.iter().any(|m| m.solid) && back.meshes.iter().any(|m| !m.solid));
    assert_eq!(back.transforms, face.transforms);
    assert_eq!(back.fdp, face.fdp);
    assert_eq!(back.fapu_override, face.fapu_override);
    assert_eq!(back.fats, face.fats);
    let mut a = Player::demo();
    let mut b = Player::from_compact(&bytes).unwrap();
    b.load_demo_sequence().unwrap();
    a.evaluate(2.6);
    b.evaluate(2.6);
    assert_eq!(a.positions(), b.positions());
}

#[test]
fn a_bad_compact_face_is_a_located_error_not_a_panic_or_a_huge_allocation() {
    let bytes = compact::write(&facekit_demo::face());
    assert!(matches!(
        compact::read(b"glTF...."),
        Err(CompactError::Magic)
    ));
    // Cut anywhere: an error naming the byte, never a panic.
    for cut in [4, 9, 100, bytes.len() / 2, bytes.len() - 1] {
        let e = compact::read(&bytes[..cut]).unwrap_err();
        assert!(e.to_string().starts_with("face.fkf: "), "{e}");
    }
    // A count of 4 billion meshes in a 12-byte file allocates nothing.
    let mut hostile = b"FKF1\0\0\0\0".to_vec();
    hostile.extend(u32::MAX.to_le_bytes());
    let e = compact::read(&hostile).unwrap_err();
    assert_eq!(
        e.to_string(),
        "face.fkf: the data ends at byte 8, inside the mesh count"
    );
    // A table naming no standard target is left out (ARKit's jawOpen in a
    // GLB), a bad kind is an error at its byte.
    assert_eq!(
        compact::target_by_name("open_jaw"),
        Some(fat::FatTarget::LowLevel(3))
    );
    assert_eq!(
        compact::target_by_name("viseme_aa"),
        Some(fat::FatTarget::Viseme(10))
    );
    assert_eq!(
        compact::target_by_name("joy"),
        Some(fat::FatTarget::Expression(1))
    );
    assert_eq!(compact::target_by_name("jawOpen"), None);
}

/// "FKF2" carries each mesh's `solid`; "FKF1" (before it did) still reads,
/// its meshes drawn from both sides; a flag other than 0 or 1 is an error.
#[test]
fn the_solid_flag_and_the_first_layout() {
    let mesh = fat::Mesh {
        name: "quad".into(),
        positions: vec![glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y],
        triangles: vec![[0, 1, 2]],
        solid: true,
        ..Default::default()
    };
    let model = fat::FaceModel {
        meshes: vec![mesh],
        ..Default::default()
    };
    let v2 = compact::write(&model);
    assert!(v2.starts_with(b"FKF2"));
    assert!(compact::read(&v2).unwrap().meshes[0].solid);
    // After the mesh: no transforms, no feature points, no FAPU, no FATs.
    let flag = v2.len() - 14;
    assert_eq!(v2[flag], 1);
    let mut v1 = b"FKF1".to_vec();
    v1.extend(&v2[4..flag]);
    v1.extend(&v2[flag + 1..]);
    let old = compact::read(&v1).unwrap();
    assert_eq!(old.meshes[0].triangles, model.meshes[0].triangles);
    assert!(!old.meshes[0].solid);
    let mut bad = v2.clone();
    bad[flag] = 2;
    assert_eq!(
        compact::read(&bad).unwrap_err().to_string(),
        format!("face.fkf: byte {flag}: expected a solid flag 0 or 1")
    );
}
