//! The MPEG-4 BIFS form (FDP, FaceDefTables, FaceDefMesh, FaceDefTransform)
//! reads into the same model, declared by PROTO or used undeclared.

use fat::{FapuKind, FatTarget, FeaturePoint, FeaturePointBinding};
use glam::Vec3;

fn data(name: &str) -> Vec<u8> {
    std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(name),
    )
    .unwrap()
}

fn check(m: &fat::FaceModel) {
    assert_eq!(m.meshes.len(), 2);
    assert_eq!(m.meshes[0].name, "Skin");
    assert_eq!(m.meshes[1].name, "mesh_1");
    assert_eq!(
        m.transforms
            .iter()
            .map(|t| t.name.as_str())
            .collect::<Vec<_>>(),
        vec!["Head", "LeftEye"]
    );
    assert_eq!(m.transforms[1].parent, Some(0));
    assert_eq!((m.meshes[0].parent, m.meshes[1].parent), (Some(0), Some(1)));
    // The quad 0 4 2 3 is fanned into two triangles.
    assert_eq!(
        m.meshes[0].triangles,
        vec![[0, 3, 1], [1, 3, 2], [0, 4, 2], [0, 2, 3]]
    );

    assert_eq!(m.fdp.points.len(), 84);
    let at = |g, i| m.fdp.points[&FeaturePoint::new(g, i)];
    assert_eq!(at(2, 2), FeaturePointBinding::Vertex { mesh: 0, vertex: 1 });
    assert_eq!(at(8, 3), FeaturePointBinding::Vertex { mesh: 0, vertex: 2 });
    assert_eq!(at(3, 5), FeaturePointBinding::Vertex { mesh: 1, vertex: 0 });
    assert_eq!(
        at(7, 1),
        FeaturePointBinding::Position(Vec3::new(0.0, -0.6, -0.1))
    );

    let fapu = m.fapu().unwrap();
    assert!(
        (fapu.mns0 - 0.3).abs() < 1e-6
            && (fapu.mw0 - 0.5).abs() < 1e-6
            && (fapu.es0 - 0.6).abs() < 1e-6
    );
    let mns = fapu.unit(FapuKind::MNS);

    let jaw = m
        .fats
        .iter()
        .find(|f| f.target == FatTarget::LowLevel(3))
        .unwrap();
    let t = &jaw.meshes[0];
    assert_eq!(t.vertices, vec![3, 4]);
    assert_eq!(t.borders, vec![0.0, 500.0, 1000.0]);
    let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-6;
    // Vertex 4: slope -1 MNS per unit to 500, then -2.
    assert!(close(
        t.displacement_at(1, 500.0),
        Vec3::new(0.0, -500.0 * mns, 0.0)
    ));
    assert!(close(
        t.displacement_at(1, 1000.0),
        Vec3::new(0.0, -1500.0 * mns, 0.0)
    ));
    assert!(close(
        t.displacement_at(0, 1000.0),
        Vec3::new(0.0, -750.0 * mns, 0.0)
    ));
    // open_jaw moves 2.1's neighbour, the chin vertex, down.
    assert!(t.displacement_at(1, 300.0).y < 0.0);

    let eye = m
        .fats
        .iter()
        .find(|f| f.target == FatTarget::LowLevel(23))
        .unwrap();
    let r = eye.transforms[0].rotation_at(100_000.0).unwrap();
    assert!(
        (r[1] - 1.0).abs() < 1e-6 && (r[3] - 1.0).abs() < 1e-5,
        "{r:?}"
    );
    assert_eq!(eye.transforms[0].transform, 1);

    let th = m
        .fats
        .iter()
        .find(|f| f.target == FatTarget::Viseme(3))
        .unwrap();
    let t = &th.meshes[0];
    assert!(close(
        t.displacement_at(0, 63.0),
        Vec3::new(0.0, 0.0, 0.126)
    ));
    assert!(close(
        t.displacement_at(0, -63.0),
        Vec3::new(0.0, 0.0, -0.063)
    ));
}

#[test]
fn undeclared_bifs_nodes_read() {
    let m = fat::format::read(data("bifs-undeclared.wrl"), "bifs-undeclared.wrl").unwrap();
    check(&m);
    assert_eq!(m.name, "bifs-undeclared");
}

/// Undeclared BIFS nodes read in every encoding the parser reads, not only UTF-8 text.
#[test]
fn undeclared_bifs_nodes_read_from_gzip_and_utf16() {
    use std::io::Write;
    let plain = data("bifs-undeclared.wrl");
    let want = fat::format::read(&plain, "bifs-undeclared.wrl").unwrap();
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(&plain).unwrap();
    let gz = enc.finish().unwrap();
    assert_eq!(&gz[..2], b"\x1f\x8b");
    let m = fat::format::read(&gz, "bifs-undeclared.wrl.gz").unwrap();
    check(&m);
    assert_eq!(m, want);

    let text = String::from_utf8(plain).unwrap();
    let mut utf16 = vec![0xFF, 0xFE];
    utf16.extend(text.encode_utf16().flat_map(u16::to_le_bytes));
    assert_eq!(
        fat::format::read(&utf16, "bifs-undeclared.wrl").unwrap(),
        want
    );
}

#[test]
fn declared_bifs_nodes_read_the_same() {
    let a = fat::format::read(data("bifs-declared.wrl"), "bifs-declared.wrl").unwrap();
    check(&a);
    let mut b = fat::format::read(data("bifs-undeclared.wrl"), "bifs-undeclared.wrl").unwrap();
    b.name = a.name.clone();
    assert_eq!(a, b);
}

#[test]
fn a_bifs_model_round_trips_through_the_facekit_file() {
    let m = fat::format::read(data("bifs-undeclared.wrl"), "bifs-undeclared.wrl").unwrap();
    let text = fat::format::write(&m).unwrap();
    assert_eq!(fat::format::read(&text, "converted.wrl").unwrap(), m);
}

#[test]
fn errors_in_undeclared_bifs_point_into_the_file_as_written() {
    let text = String::from_utf8(data("bifs-undeclared.wrl")).unwrap();
    let bad = text.replacen("fapID 23", "fapID 99", 1);
    let e = fat::format::read(&bad, "b.wrl").unwrap_err();
    let line = bad[..bad.find("fapID 99").unwrap()].matches('\n').count() + 1;
    assert_eq!(e.position().map(|p| p.1), Some(line), "{e}");
    let bad = text.replacen("coordIndex [ 4 3 ]", "coordIndex [ 4 3 ", 1);
    let e = fat::format::read(&bad, "b.wrl").unwrap_err();
    let (_, l, _) = e.position().unwrap();
    assert!(
        l > text[..text.find("coordIndex [ 4 3 ]").unwrap()]
            .matches('\n')
            .count(),
        "{e}"
    );
    let bad = text.replacen(
        "displacements [ 0 -1 0, 0 -2 0,   0 -0.5 0, 0 -1 0 ]",
        "displacements [ 0 -1 0 ]",
        1,
    );
    let e = fat::format::read(&bad, "b.wrl").unwrap_err();
    let line = bad[..bad.find("displacements [ 0 -1 0 ]").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert_eq!(e.position().map(|p| p.1), Some(line), "{e}");
    assert!(e.to_string().contains("2 vertices × 2 intervals"), "{e}");
}
