//! The Xface FDP: a small one written here, and the real alice.fdp on a
//! stand-in mesh (alice's own meshes are not public).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use fat::fap;
use fat::import::ImportErrorKind;
use fat::import::candide3;
use fat::import::xface_fdp::{self, XFACE_DIRECTIONS, parse_xface_fdp};
use fat::{FaceModel, FatTarget, FeaturePoint, FeaturePointBinding, MeshTable, TransformRole};
use glam::Vec3;
use proptest::prelude::*;

use crate::corpus::{self, fixture};

fn table(m: &FaceModel, fap: usize, mesh: usize) -> &MeshTable {
    m.fats
        .iter()
        .find(|t| t.target == FatTarget::LowLevel(fap))
        .and_then(|t| t.meshes.iter().find(|mt| mt.mesh == mesh))
        .unwrap_or_else(|| panic!("no table for FAP {fap} on mesh {mesh}"))
}

fn at_1024(t: &MeshTable, vertex: u32) -> Vec3 {
    t.displacements_at(1024.0)
        .find(|&(v, _)| v == vertex)
        .map_or(Vec3::ZERO, |(_, d)| d)
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() <= 1e-5 * (1.0 + a.length().max(b.length()))
}

#[test]
fn small_xface_fdp_makes_raised_cosine_tables() {
    let (o, f) = (fixture("face-small.obj"), fixture("face-small-xface.fdp"));
    let m = xface_fdp::import_obj(&f, "face-small-xface.fdp", &[("face-small.wrl_0", &o)], &[])
        .unwrap_or_else(|e| panic!("{e}"));
    m.validate().unwrap();
    let fapu = m.fapu_override.unwrap();
    assert_eq!((fapu.mns0, fapu.mw0, fapu.irisd0), (0.19, 0.5, 0.08));
    // fap="2" is FAP 3 (0-based), fap="52" is FAP 53, fap="18" FAP 19; the
    // weight-0 influence makes nothing.
    let faps: Vec<FatTarget> = m.fats.iter().map(|t| t.target).collect();
    assert_eq!(
        faps,
        [
            FatTarget::LowLevel(3),
            FatTarget::LowLevel(19),
            FatTarget::LowLevel(53)
        ]
    );
    assert_eq!(
        m.metadata["xface.skipped_influences"],
        "1 influences of weight 0 or over an empty region"
    );

    // open_jaw (unidirectional): the point itself gets 2w = 1.0 of one MNS0 per
    // 1024, down; the farthest region vertex nothing.
    let t = table(&m, 3, 0);
    assert_eq!(t.borders, [0.0, 1024.0]);
    assert_eq!(
        t.vertices,
        [0, 2, 3, 4],
        "the region, sorted, its repeated index once"
    );
    assert!(
        close(at_1024(t, 0), Vec3::new(0.0, -0.19, 0.0)),
        "{}",
        at_1024(t, 0)
    );
    let p = &m.meshes[0].positions;
    let far = *t
        .vertices
        .iter()
        .max_by(|&&a, &&b| {
            p[a as usize]
                .distance(p[0])
                .total_cmp(&p[b as usize].distance(p[0]))
        })
        .unwrap();
    assert!(at_1024(t, far).length() < 1e-7);
    // Between: (cos(π d / max) + 1) · w.
    let max = t
        .vertices
        .iter()
        .map(|&v| p[v as usize].distance(p[0]))
        .fold(0.0, f32::max);
    let d2 = p[2].distance(p[0]);
    let w2 = ((std::f32::consts::PI * d2 / max).cos() + 1.0) * 0.5;
    assert!(close(at_1024(t, 2), Vec3::new(0.0, -0.19 * w2, 0.0)));

    // stretch_l_cornerlip_o (bidirectional), a wave along x: vertices 1 and
    // 2 are as far in x from 8.3, so both get nothing.
    let t = table(&m, 53, 0);
    assert_eq!(t.borders, [-1024.0, 0.0, 1024.0]);
    assert!(close(at_1024(t, 3), Vec3::new(0.8 * 0.5, 0.0, 0.0)));
    assert!(at_1024(t, 1).length() < 1e-7 && at_1024(t, 2).length() < 1e-7);
    assert!(close(
        t.displacements_at(-1024.0).find(|e| e.0 == 3).unwrap().1,
        Vec3::new(-0.4, 0.0, 0.0)
    ));

    // close_t_l_eyelid in IRISD (Xface itself scales it by MNS), with
    // Xface's forward component; a one-vertex region gets 2w.
    let t = table(&m, 19, 0);
    assert!(
        close(at_1024(t, 8), Vec3::new(0.0, -1.0, 0.5) * 0.08 * 2.0),
        "{}",
        at_1024(t, 8)
    );

    assert_eq!(
        m.fdp.points[&FeaturePoint::new(8, 3)],
        FeaturePointBinding::Vertex { mesh: 0, vertex: 3 }
    );
    assert!(m.metadata["xface.entities"].contains("Smile (Expression): face-small_Smile.wrl"));
}

#[test]
fn malformed_xface_fdp_names_line_and_column() {
    let good = String::from_utf8(fixture("face-small-xface.fdp")).unwrap();
    let o = fixture("face-small.obj");
    let run = |text: &str| {
        xface_fdp::import_obj(text.as_bytes(), "bad.fdp", &[("face-small.wrl_0", &o)], &[])
    };
    let line_of = |needle: &str| good.lines().position(|l| l.contains(needle)).unwrap() + 1;

    let e = run(&good.replace(
        "</fdp>\n  <fdp affects=\"face-small.wrl_0\" index=\"8\"",
        "\n  <fdp affects=\"face-small.wrl_0\" index=\"8\"",
    ))
    .unwrap_err();
    assert!(
        matches!(e.kind, ImportErrorKind::Xml(_)) && e.line().is_some() && e.column().is_some(),
        "{e}"
    );

    let e = run(&good.replace("fap=\"52\"", "fap=\"1\"")).unwrap_err();
    assert_eq!(
        (e.line(), e.column()),
        (Some(line_of("fap=\"52\"")), Some(21)),
        "{e}"
    );
    assert!(e.to_string().contains("0-based"), "{e}");

    let e = run(&good.replace("RaisedCosInfluenceWaveY", "RaisedCosInfluenceBlob")).unwrap_err();
    assert!(e.to_string().contains("RaisedCosInfluenceBlob"), "{e}");

    let e =
        run(&good.replace("<indices>3 1 2</indices>", "<indices>3 1 99</indices>")).unwrap_err();
    assert!(
        matches!(
            e.kind,
            ImportErrorKind::IndexOutOfRange {
                index: 99,
                count: 16,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        (e.line(), e.column()),
        (Some(line_of("<indices>3 1 2")), Some(18)),
        "{e}"
    );

    let e = run(&good.replace("<indices>8</indices>", "<indices>8 x</indices>")).unwrap_err();
    assert!(e.to_string().contains("`x`"), "{e}");

    let e = run(&good.replace(
        "affects=\"face-small.wrl_0\" index=\"8\"",
        "affects=\"face-small.wrl_1\" index=\"8\"",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("no mesh was given"), "{e}");
    assert_eq!(e.line(), Some(line_of("index=\"8\"")));

    let e = run(&good.replace("MNS0=\"0.19\"", "MNS0=\"-0.19\"")).unwrap_err();
    assert!(e.to_string().contains("MNS"), "{e}");

    let e = run(&good.replace(" MW0=\"0.5\"", "")).unwrap_err();
    assert!(e.to_string().contains("`MW0`"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any prefix of the XML fails cleanly (an XML error with its position) or imports.
    #[test]
    fn truncated_xface_fdp_fails_cleanly(cut in 0usize..2000) {
        let f = fixture("face-small-xface.fdp");
        let f = &f[..cut % (f.len() + 1)];
        let o = fixture("face-small.obj");
        if let Err(e) = xface_fdp::import_obj(f, "cut.fdp", &[("face-small.wrl_0", &o)], &[]) {
            prop_assert!(e.line().is_some(), "{}", e);
        }
    }
}

#[test]
fn truncated_alice_fdp_fails_with_a_position() {
    let Some(dir) = corpus::dir("truncated_alice_fdp_fails_with_a_position") else {
        return;
    };
    let bytes = corpus::read(&dir, "faces/xface-alice/alice.fdp");
    let mut checked = 0;
    // Cut at 97 places through the file, always inside the document.
    for k in 1..98 {
        let cut = bytes.len() * k / 98;
        let e = parse_xface_fdp(&bytes[..cut], "alice.fdp")
            .expect_err("a cut file is not a whole document");
        assert!(e.line().is_some() && e.column().is_some(), "{e}");
        checked += 1;
    }
    assert_eq!(checked, 97);
}

/// A stand-in for alice's meshes: for each submesh the FDP names, an OBJ
/// with a vertex at every index it uses. The feature points sit where
/// CANDIDE-3 has them (scaled to alice's eye separation ES0 = 69), their
/// regions' vertices around them, the other vertices on the back of the head.
fn alice_stand_in(fdp: &xface_fdp::XfaceFdp, candide: &FaceModel) -> BTreeMap<String, String> {
    let scale = fdp.fapu.es0 / candide.fapu_override.unwrap().es0;
    let fp_pos = |fp: FeaturePoint| {
        candide
            .fdp
            .position(fp, &candide.meshes)
            .and_then(Result::ok)
            .map(|p| p * scale)
    };
    let mut by_mesh: BTreeMap<String, BTreeMap<u32, Vec3>> = BTreeMap::new();
    let mut sizes: BTreeMap<String, u32> = BTreeMap::new();
    for item in &fdp.items {
        let size = sizes.entry(item.affects.clone()).or_insert(0);
        *size = (*size)
            .max(item.index + 1)
            .max(item.indices.last().map_or(0, |&i| i + 1));
        let pivot = fp_pos(item.point).unwrap_or(Vec3::new(0.0, 0.0, 10.0));
        let placed = by_mesh.entry(item.affects.clone()).or_default();
        placed.entry(item.index).or_insert(pivot);
        for (k, &i) in item.indices.iter().enumerate() {
            // Spread the region over a disc of radius 2..9 about the point.
            let a = i as f32 * 2.399;
            let r = 2.0 + (k % 8) as f32;
            placed
                .entry(i)
                .or_insert(pivot + Vec3::new(r * a.cos(), r * a.sin(), -0.2 * r));
        }
    }
    let mut out = BTreeMap::new();
    for (name, size) in sizes {
        let placed = &by_mesh[&name];
        let mut s = format!("# stand-in for {name}, generated by the test\no {name}\n");
        for v in 0..size {
            let p = placed.get(&v).copied().unwrap_or_else(|| {
                let a = v as f32 * 0.01;
                Vec3::new(60.0 * a.cos(), 60.0 * a.sin(), -80.0)
            });
            writeln!(s, "v {} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in 0..size / 3 {
            writeln!(s, "f {} {} {}", 3 * t + 1, 3 * t + 2, 3 * t + 3).unwrap();
        }
        out.insert(name, s);
    }
    out
}

#[test]
fn alice_fdp_on_a_stand_in_mesh() {
    let Some(dir) = corpus::dir("alice_fdp_on_a_stand_in_mesh") else {
        return;
    };
    let rel = "faces/xface-alice/alice.fdp";
    let bytes = corpus::read(&dir, rel);
    let fdp = parse_xface_fdp(&bytes, rel).unwrap_or_else(|e| panic!("{e}"));
    let f = fdp.fapu;
    assert_eq!(
        (f.ens0, f.es0, f.irisd0, f.mns0, f.mw0),
        (51.0, 69.0, 16.0, 30.0, 50.0)
    );
    assert_eq!(fdp.items.len(), 35);
    assert!(fdp.entities.len() >= 25, "{} entities", fdp.entities.len());
    let rest = fdp.entities.iter().find(|e| e.alias == "Rest").unwrap();
    assert_eq!(rest.mesh_files, ["alice.wrl"]);
    let left = rest.binds.iter().find(|b| b.item == "LeftEye").unwrap();
    assert_eq!(
        (left.submesh.as_str(), left.pivot),
        ("alice.wrl_1", Some(Vec3::new(-33.8, -33.2, -28.8)))
    );

    let candide_bytes = corpus::read(&dir, "faces/candide3/candide3-v3.1.6.wfm");
    let candide = candide3::import(&candide_bytes, "candide3-v3.1.6.wfm").unwrap();
    let objs = alice_stand_in(&fdp, &candide);
    assert_eq!(
        objs.keys().map(String::as_str).collect::<Vec<_>>(),
        ["alice.wrl_1", "alice.wrl_3", "alice.wrl_5"]
    );
    let given: Vec<(&str, &[u8])> = objs
        .iter()
        .map(|(n, s)| (n.as_str(), s.as_bytes()))
        .collect();
    let m = xface_fdp::import_obj(&bytes, rel, &given, &[]).unwrap_or_else(|e| panic!("{e}"));
    m.validate().unwrap();

    // One binding per feature point, on the first listing: 2.1 on the skin.
    let names: BTreeSet<FeaturePoint> = fdp.items.iter().map(|i| i.point).collect();
    assert_eq!(m.fdp.points.len(), names.len());
    assert!(names.len() >= 32);
    let skin = given.iter().position(|g| g.0 == "alice.wrl_3").unwrap();
    let teeth = given.iter().position(|g| g.0 == "alice.wrl_5").unwrap();
    assert_eq!(
        m.fdp.points[&FeaturePoint::new(2, 1)],
        FeaturePointBinding::Vertex {
            mesh: skin,
            vertex: 2395
        }
    );

    // The eyes and teeth hang under transforms; the left eye about its pivot.
    let eye = m
        .transforms
        .iter()
        .position(|t| t.role == TransformRole::LeftEye)
        .unwrap();
    assert_eq!(m.transforms[eye].center, Vec3::new(-33.8, -33.2, -28.8));
    let eye_mesh = given.iter().position(|g| g.0 == "alice.wrl_1").unwrap();
    assert_eq!(m.meshes[eye_mesh].parent, Some(eye));
    assert!(
        m.transforms
            .iter()
            .any(|t| t.role == TransformRole::LowerTeeth)
    );

    // open_jaw (fap="2", 0-based) moves 2.1 down on the skin and the lower teeth.
    assert!(
        m.fats.iter().all(|t| t.target != FatTarget::LowLevel(2)),
        "fap=\"2\" is FAP 3, not 2"
    );
    assert!(at_1024(table(&m, 3, skin), 2395).y < 0.0);
    assert!(at_1024(table(&m, 3, teeth), 0).y < 0.0);

    // Where one influence alone drives a FAP on a mesh, its point moves by
    // exactly 2 w D FAPU0 at 1024 (the raised cosine is 2 at distance 0).
    let mut drivers: BTreeMap<(usize, String), Vec<(&xface_fdp::XfaceItem, f32)>> = BTreeMap::new();
    for item in &fdp.items {
        for inf in item.influences.iter().filter(|i| i.weight != 0.0) {
            drivers
                .entry((inf.fap, item.affects.clone()))
                .or_default()
                .push((item, inf.weight));
        }
    }
    let mut checked = 0;
    for ((fap_n, affects), list) in &drivers {
        let [(item, w)] = list.as_slice() else {
            continue;
        };
        if !item.indices.contains(&item.index) {
            continue;
        }
        let mesh = given.iter().position(|g| g.0 == affects).unwrap();
        let unit = fap::info(*fap_n).unwrap().unit.unwrap();
        let expected = Vec3::from(XFACE_DIRECTIONS[*fap_n - 1]) * (2.0 * w * 1024.0 * f.unit(unit));
        let got = at_1024(table(&m, *fap_n, mesh), item.index);
        assert!(
            close(got, expected),
            "FAP {fap_n} on {affects}: {} moves by {got}, expected {expected}",
            item.point
        );
        checked += 1;
    }
    assert!(
        checked >= 25,
        "only {checked} single-influence tables checked"
    );
    let driven: BTreeSet<usize> = drivers.keys().map(|k| k.0).collect();
    assert_eq!(m.fats.len(), driven.len());
    assert!(m.fats.len() >= 35, "{} FATs", m.fats.len());
}
