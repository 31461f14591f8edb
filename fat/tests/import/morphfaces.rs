//! The Wild Magic MorphFaces set from the corpus, and small sets written here.

use std::collections::BTreeMap;

use fat::import::ImportErrorKind;
use fat::import::morphfaces::{self, MORPH_TARGET, TEXTURE};
use fat::{FaceModel, FatTarget, MeshTable};
use glam::Vec3;
use proptest::prelude::*;

use crate::corpus;

const DIR: &str = "faces/wildmagic-morphfaces";

fn table(m: &FaceModel, target: FatTarget, mesh: usize) -> Option<&MeshTable> {
    m.fats
        .iter()
        .find(|t| t.target == target)?
        .meshes
        .iter()
        .find(|t| t.mesh == mesh)
}

fn moved(t: Option<&MeshTable>, v: f32, vertex: u32) -> Vec3 {
    t.and_then(|t| t.displacements_at(v).find(|e| e.0 == vertex))
        .map_or(Vec3::ZERO, |e| e.1)
}

#[test]
fn morphfaces_set_imports_visemes_expressions_and_head_turns() {
    let Some(dir) = corpus::dir("morphfaces_set_imports_visemes_expressions_and_head_turns") else {
        return;
    };
    let folder = dir.join(DIR);
    let files = corpus::named_files(&dir, DIR, ".txt");
    assert!(
        files.len() >= 27,
        "only {} .txt files in {}",
        files.len(),
        folder.display()
    );
    let given: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let set = morphfaces::import(&given).unwrap_or_else(|e| panic!("{e}"));
    let m = &set.model;
    m.validate().unwrap();

    let names: Vec<&str> = m.meshes.iter().map(|x| x.name.as_str()).collect();
    assert_eq!(names, ["skin", "eyes", "hair", "mouth"]);
    let tris: Vec<usize> = m.meshes.iter().map(|x| x.triangles.len()).collect();
    assert_eq!(tris, [1768, 762, 186, 36]);
    let eyes = &m.meshes[1];
    assert_eq!(eyes.material.texture.as_deref(), Some(TEXTURE));
    assert_eq!(eyes.tex_coords.len(), eyes.positions.len());
    assert!(m.meshes[0].tex_coords.is_empty());

    let targets: Vec<FatTarget> = m.fats.iter().map(|t| t.target).collect();
    for t in [
        FatTarget::Viseme(6),
        FatTarget::Viseme(10),
        FatTarget::Viseme(2),
        FatTarget::Expression(1),
        FatTarget::Expression(3),
        FatTarget::LowLevel(48),
        FatTarget::LowLevel(49),
    ] {
        assert_eq!(
            targets.iter().filter(|&&x| x == t).count(),
            1,
            "{t:?} in {targets:?}"
        );
    }
    assert_eq!(m.fats.len(), 7);
    // Tables hold the vertices a target moves, not the neutral file's rounding:
    // Viseam01 moves only the skin and mouth.
    let ch: Vec<usize> = m
        .fats
        .iter()
        .find(|t| t.target == FatTarget::Viseme(6))
        .unwrap()
        .meshes
        .iter()
        .map(|t| t.mesh)
        .collect();
    assert_eq!(ch, [0, 3]);
    assert!(table(m, FatTarget::Viseme(6), 0).unwrap().vertices.len() < 200);
    assert!(
        m.metadata["morphfaces.duplicates"].contains("Viseam03b is the same shape as Viseam03a")
    );
    assert!(
        m.extra_deformations
            .iter()
            .all(|d| d.kind == MORPH_TARGET && d.name == "TheNoLook")
    );
    assert!(!m.extra_deformations.is_empty());
    assert_eq!(
        set.tracks.len(),
        11,
        "every target but the two unused head pitches has a track"
    );
    let anger = &set.tracks["Anger"];
    assert!(
        anger.values.iter().copied().fold(0.0, f32::max) > 1.25,
        "the sample drives anger past 1"
    );

    // The face looks along +z: its skin's triangles face outwards, and the
    // mouth is in front of the head's centre.
    let skin = &m.meshes[0];
    let centre = skin.positions.iter().sum::<Vec3>() / skin.positions.len() as f32;
    let outward: f32 = skin
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| skin.positions[i as usize]);
            (b - a).cross(c - a).dot((a + b + c) / 3.0 - centre)
        })
        .sum();
    assert!(outward > 0.0);
    // The set's winding is consistent and agrees with its normals: the
    // importer's orientation pass leaves every triangle as written.
    assert!(
        !m.metadata.contains_key("winding"),
        "{:?}",
        m.metadata.get("winding")
    );
    for mesh in &m.meshes {
        let mut directed = std::collections::BTreeSet::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                assert!(
                    directed.insert((t[k], t[(k + 1) % 3])),
                    "mesh {}: edge {}-{} traversed twice the same way",
                    mesh.name,
                    t[k],
                    t[(k + 1) % 3]
                );
            }
        }
    }
    let mouth = &m.meshes[3];
    let mouth_centre = mouth.positions.iter().sum::<Vec3>() / mouth.positions.len() as f32;
    assert!(
        mouth_centre.z > centre.z + 10.0,
        "{mouth_centre} vs {centre}"
    );

    // The lips, on the mouth mesh: the lowest midline vertex is the lower
    // lip, the outermost the corners.
    let lower = (0..mouth.positions.len() as u32)
        .filter(|&v| mouth.positions[v as usize].x.abs() < 2.5)
        .min_by(|&a, &b| {
            mouth.positions[a as usize]
                .y
                .total_cmp(&mouth.positions[b as usize].y)
        })
        .unwrap();
    let corner = (0..mouth.positions.len() as u32)
        .max_by(|&a, &b| {
            mouth.positions[a as usize]
                .x
                .total_cmp(&mouth.positions[b as usize].x)
        })
        .unwrap();
    let lip = |t: FatTarget| moved(table(m, t, 3), 63.0, lower).y;
    assert!(lip(FatTarget::Viseme(10)) < -3.0, "aa drops the lower lip");
    assert!(
        lip(FatTarget::Viseme(2)) > 3.0,
        "FF lifts the lower lip to the upper teeth"
    );
    assert!(lip(FatTarget::Viseme(6)) > 1.0, "CH closes the teeth");
    assert!(
        moved(table(m, FatTarget::Expression(1), 3), 63.0, corner).y > 3.0,
        "joy lifts the corners"
    );
    assert!(
        moved(table(m, FatTarget::Expression(3), 3), 63.0, corner).y < -1.5,
        "anger lowers them"
    );
    // Weight 63 is the whole target; halfway is half.
    let half = moved(table(m, FatTarget::Viseme(10), 3), 31.5, lower);
    assert!((half * 2.0 - moved(table(m, FatTarget::Viseme(10), 3), 63.0, lower)).length() < 1e-4);

    // Head turns: borders at the measured angles (in AU), ordered as named.
    let a = &set.head_angles;
    assert!(a["FullRight"] < a["HalfRight"] && a["HalfRight"] < 0.0);
    assert!(
        0.0 < a["HalfLeft"] && a["HalfLeft"] < a["FullLeft"],
        "{a:?}"
    );
    assert!(a["UpNotUsed"] < 0.0 && a["DownNotUsed"] > 0.0, "{a:?}");
    assert!((a["FullLeft"].to_degrees() - 33.0).abs() < 6.0, "{a:?}");
    let yaw = table(m, FatTarget::LowLevel(49), 0).unwrap();
    assert_eq!(yaw.borders.len(), 5);
    assert_eq!(yaw.borders[2], 0.0);
    assert_eq!(
        yaw.borders[4],
        (a["FullLeft"] / fat::fap::AU_RADIANS).round()
    );
    // At FullLeft's angle the skin is exactly the FullLeft target.
    let target = morphfaces_positions(&files, "M10FullLeftPosNor.txt");
    let base = morphfaces_positions(&files, "M0BasePosNor.txt");
    let nose = base
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.z.total_cmp(&y.1.z))
        .unwrap()
        .0;
    let local = skin
        .positions
        .iter()
        .position(|p| *p == base[nose])
        .expect("the front-most vertex is skin") as u32;
    let d = moved(Some(yaw), yaw.borders[4], local);
    assert!(
        (base[nose] + d - target[nose]).length() < 1e-3,
        "{} vs {}",
        base[nose] + d,
        target[nose]
    );
    assert!(d.x > 0.0, "turning to its left moves the nose to +x");
}

/// A PosNor file's positions in MPEG-4 axes, read here independently.
fn morphfaces_positions(files: &[(String, Vec<u8>)], name: &str) -> Vec<Vec3> {
    let text = std::str::from_utf8(&files.iter().find(|f| f.0 == name).unwrap().1).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f32> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            Vec3::new(v[0], v[2], -v[1])
        })
        .collect()
}

// ---- small sets written here -------------------------------------------

fn small_set() -> BTreeMap<&'static str, String> {
    let mut s = BTreeMap::new();
    s.insert(
        "SharedTexTri.txt",
        "4\n0 0\n1 0\n0 1\n1 1\n1\n0 1 2\n1\n1 3 2\n0\n0\n".to_owned(),
    );
    s.insert(
        "M0BasePosNor.txt",
        "0 0 0 0 -1 0\n1 0 0 0 -1 0\n0 0 1 0 -1 0\n1 0 1 0 -1 0\n".to_owned(),
    );
    s.insert(
        "M5SmilePosNor.txt",
        "0 0 0 0 -1 0\n1 0 0.5 0 -1 0\n0 0 1 0 -1 0\n1 0 1 0 -1 0\n".to_owned(),
    );
    s.insert("M5SmileWeights.txt", "2\n0 1\n0 1\n0 0\n0 0\n".to_owned());
    s
}

fn run(
    set: &BTreeMap<&'static str, String>,
) -> Result<morphfaces::MorphFaces, fat::import::ImportError> {
    let given: Vec<(&str, &[u8])> = set.iter().map(|(n, t)| (*n, t.as_bytes())).collect();
    morphfaces::import(&given)
}

#[test]
fn small_set_imports_a_joy_table_in_mpeg4_axes() {
    let set = run(&small_set()).unwrap();
    let m = &set.model;
    let t = table(m, FatTarget::Expression(1), 0).unwrap();
    assert_eq!(t.borders, [0.0, 63.0]);
    // The sample's +z is MPEG-4's +y.
    assert_eq!(moved(Some(t), 63.0, 1), Vec3::new(0.0, 0.5, 0.0));
    assert_eq!(
        m.meshes[0].normals[0],
        Vec3::new(0.0, 0.0, 1.0),
        "facing the sample's camera is facing +z"
    );
    assert_eq!(m.meshes[1].positions.len(), 3);
}

#[test]
fn malformed_sets_name_file_line_and_column() {
    let mut s = small_set();
    s.insert(
        "SharedTexTri.txt",
        "4\n0 0\n1 0\n0 1\n1 1\n1\n0 1 7\n1\n1 3 2\n0\n0\n".to_owned(),
    );
    let e = run(&s).unwrap_err();
    assert_eq!(
        (e.location.file.as_str(), e.line(), e.column()),
        ("SharedTexTri.txt", Some(7), Some(5)),
        "{e}"
    );
    assert!(matches!(
        e.kind,
        ImportErrorKind::IndexOutOfRange {
            index: 7,
            count: 4,
            ..
        }
    ));

    let mut s = small_set();
    s.insert(
        "M5SmilePosNor.txt",
        "0 0 0 0 -1 0\n1 0 0.5 0 -1\n0 0 1 0 -1 0\n1 0 1 0 -1 0\n".to_owned(),
    );
    let e = run(&s).unwrap_err();
    assert_eq!(
        (e.location.file.as_str(), e.line()),
        ("M5SmilePosNor.txt", Some(2)),
        "{e}"
    );

    let mut s = small_set();
    s.insert(
        "M0BasePosNor.txt",
        "0 0 0 0 -1 0\n1 0 0 0 -1 0\n".to_owned(),
    );
    let e = run(&s).unwrap_err();
    assert!(e.to_string().contains("2 more vertices"), "{e}");

    let mut s = small_set();
    s.insert("M5SmileWeights.txt", "2\n0 1\n0 nan\n0 0\n0 0\n".to_owned());
    let e = run(&s).unwrap_err();
    assert_eq!((e.line(), e.column()), (Some(3), Some(3)), "{e}");

    let mut s = small_set();
    s.remove("SharedTexTri.txt");
    assert!(
        run(&s)
            .unwrap_err()
            .to_string()
            .contains("SharedTexTri.txt")
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A truncated file of the set fails cleanly or still imports.
    #[test]
    fn truncated_set_files_fail_cleanly(which in 0usize..4, cut in 0usize..200) {
        let mut s = small_set();
        let key = *s.keys().nth(which).unwrap();
        let text = s[key].clone();
        let cut = cut % (text.len() + 1);
        s.insert(key, text[..cut].to_owned());
        if let Err(e) = run(&s) {
            prop_assert!(!e.location.file.is_empty(), "{}", e);
        }
    }
}
