//! CANDIDE-3: the real v3.1.6 file and its variant from the corpus, and
//! files written here to break the parser.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use fat::fap::{self, Motion};
use fat::import::candide3::{
    self, ACTION_UNIT, KNOWN_DEVIATIONS, LEFT_PUPIL_VERTICES, RIGHT_PUPIL_VERTICES, SHAPE_UNIT,
    WfmDialect,
};
use fat::import::{ImportError, ImportErrorKind};
use fat::{FaceModel, Fapu, FatTarget, FeaturePoint, FeaturePointBinding, MeshTable};
use glam::Vec3;
use proptest::prelude::*;

use facekit_test_support::mesh::same_way_edges;

use crate::corpus;

const V316: &str = "faces/candide3/candide3-v3.1.6.wfm";
const VARIANT: &str = "faces/candide3/candide3-hunger720-variant.wfm";

fn load(rel: &str, test: &str) -> Option<FaceModel> {
    let dir = corpus::dir(test)?;
    let bytes = corpus::read(&dir, rel);
    let model = candide3::import(&bytes, rel).unwrap_or_else(|e| panic!("{e}"));
    model.validate().unwrap_or_else(|e| panic!("{rel}: {e}"));
    Some(model)
}

fn table(model: &FaceModel, fap: usize) -> &MeshTable {
    let fat = model
        .fats
        .iter()
        .find(|t| t.target == FatTarget::LowLevel(fap))
        .unwrap_or_else(|| panic!("no table for FAP {fap}"));
    assert_eq!(fat.meshes.len(), 1);
    &fat.meshes[0]
}

/// The displacement of `vertex` at the table's border `value` (exact there).
fn at_border(t: &MeshTable, value: f32, vertex: u32) -> Vec3 {
    let k = t.borders.iter().position(|&b| b == value).expect("border");
    match t.vertices.iter().position(|&v| v == vertex) {
        Some(m) => t.at_border(k)[m],
        None => Vec3::ZERO,
    }
}

/// The displacement of `vertex` for the FAP value `v` (fat's evaluation).
fn at_value(t: &MeshTable, v: f32, vertex: u32) -> Vec3 {
    t.displacements_at(v)
        .find(|&(i, _)| i == vertex)
        .map_or(Vec3::ZERO, |(_, d)| d)
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn candide3_v316_has_its_mesh_54_fap_tables_and_its_units() {
    let Some(m) = load(
        V316,
        "candide3_v316_has_its_mesh_54_fap_tables_and_its_units",
    ) else {
        return;
    };
    assert_eq!(m.meshes.len(), 1);
    assert_eq!(m.meshes[0].positions.len(), 113);
    assert_eq!(m.meshes[0].triangles.len(), 184);
    assert_eq!(m.fats.len(), 54);
    let faps: Vec<usize> = m
        .fats
        .iter()
        .map(|t| match t.target {
            FatTarget::LowLevel(n) => n,
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    let expected: Vec<usize> = (3..=42).chain(51..=64).collect();
    assert_eq!(faps, expected, "FAPs 3-42 and 51-64, in the file's order");
    let aus = m
        .extra_deformations
        .iter()
        .filter(|d| d.kind == ACTION_UNIT)
        .count();
    let sus: Vec<&str> = m
        .extra_deformations
        .iter()
        .filter(|d| d.kind == SHAPE_UNIT)
        .map(|d| d.name.as_str())
        .collect();
    assert_eq!(aus, 11);
    // The report's 12 shape units, plus the two v3.1.6 added ("Eyes vertical
    // difference", "Chin width", see the file's history).
    assert_eq!(sus.len(), 14);
    assert_eq!(sus.first(), Some(&"Head height"));
    assert!(sus.contains(&"Eyes vertical difference") && sus.contains(&"Chin width"));
    assert!(
        m.extra_deformations
            .iter()
            .any(|d| d.name == "AUV11 Jaw drop (AU26/27)")
    );
    assert_eq!(m.name, "Candide-3.1.6");
    assert!(
        m.meshes[0].tex_coords.is_empty(),
        "v3.1.6 has no texture coordinates"
    );
    for t in &m.fats {
        let mt = &t.meshes[0];
        assert!(
            mt.vertices.windows(2).all(|w| w[0] < w[1]),
            "{:?}: vertices ascending",
            t.target
        );
        assert_eq!(mt.displacements.len(), mt.borders.len() * mt.vertices.len());
        let zero = mt.borders.iter().position(|&b| b == 0.0).expect("border 0");
        assert!(
            mt.displacements[zero * mt.vertices.len()..][..mt.vertices.len()]
                .iter()
                .all(|d| *d == Vec3::ZERO)
        );
    }
}

#[test]
fn candide3_fapu_are_the_report_table2_figures() {
    let Some(m) = load(V316, "candide3_fapu_are_the_report_table2_figures") else {
        return;
    };
    let f = m.fapu_override.expect("CANDIDE's FAPU are given");
    let p = &m.meshes[0].positions;
    // Table 2: MW = 31.x - 64.x, MNS = 6.y - 87.y, IRISD = 73.y - 74.y, on the
    // file's coordinates (vertex 31 at x = 0.246, 64 at -0.246 ...).
    assert!(close(f.mw0, 0.492), "MW0 {}", f.mw0);
    assert!(close(f.mw0, p[31].x - p[64].x));
    assert!(close(f.mns0, 0.196), "MNS0 {}", f.mns0);
    assert!(close(f.irisd0, 0.085), "IRISD0 {}", f.irisd0);
    // ENS = pupil.y - 6.y with the pupils at the iris boxes' centres (y 0.1575).
    assert!(close(f.ens0, 0.4225), "ENS0 {}", f.ens0);
    // ES = the pupils' separation, 2 × 0.3065.
    assert!(close(f.es0, 0.613), "ES0 {}", f.es0);
    f.validate().unwrap();
}

#[test]
fn candide3_fdp_fapu_agree_with_table2_except_irisd() {
    let Some(m) = load(V316, "candide3_fdp_fapu_agree_with_table2_except_irisd") else {
        return;
    };
    let table2 = m.fapu_override.unwrap();
    let fdp = Fapu::from_fdp(&m.fdp, &m.meshes).unwrap();
    assert!(close(fdp.mw0, table2.mw0) && close(fdp.mns0, table2.mns0));
    assert!(close(fdp.es0, table2.es0) && close(fdp.ens0, table2.ens0));
    // The standard measures IRISD0 between the eyelids (3.1.y - 3.3.y = 0.204 -
    // 0.122); CANDIDE's Table 2 on its iris box. That is why the importer
    // sets the FAPU explicitly.
    assert!(close(fdp.irisd0, 0.082), "{}", fdp.irisd0);
    assert!(!close(fdp.irisd0, table2.irisd0));
}

#[test]
fn candide3_report_example_fap53_at_256_moves_8_3_a_quarter_mw_to_the_left() {
    let Some(m) = load(
        V316,
        "candide3_report_example_fap53_at_256_moves_8_3_a_quarter_mw_to_the_left",
    ) else {
        return;
    };
    let mw0 = m.fapu_override.unwrap().mw0;
    let t = table(&m, 53);
    assert_eq!(t.vertices, [31]);
    // Linear through 0: at 256 the displacement is a quarter of that at 1024.
    let d = at_border(t, 1024.0, 31) * (256.0 / 1024.0);
    assert!(close(d.x, 0.25 * mw0) && d.y == 0.0 && d.z == 0.0, "{d}");
    // open_jaw (unidirectional): 1024 MNS move the chin 2.1 (vertex 10) one MNS0 down.
    let t = table(&m, 3);
    assert_eq!(t.borders, [0.0, 1024.0]);
    let d = at_border(t, 1024.0, 10);
    assert!(close(d.y, -m.fapu_override.unwrap().mns0), "{d}");
    // Bidirectional FAPs are tabulated on both sides.
    assert_eq!(table(&m, 6).borders, [-1024.0, 0.0, 1024.0]);
}

#[test]
fn candide3_shift_jaw_is_measured_in_mw_not_the_files_mns_tag() {
    let Some(m) = load(
        V316,
        "candide3_shift_jaw_is_measured_in_mw_not_the_files_mns_tag",
    ) else {
        return;
    };
    assert_eq!(fap::info(15).unwrap().unit, Some(fap::FapuKind::MW));
    let d = at_border(table(&m, 15), 1024.0, 10);
    assert!(close(d.x, -m.fapu_override.unwrap().mw0), "{d}");
    assert!(m.metadata["candide3.corrections"].contains("FAP 15 shift_jaw: tagged MNS"));
    assert!(m.metadata["candide3.corrections"].contains("`strecth_l_nose` read as stretch_l_nose"));
}

/// How far a FAP value moves a feature point: its bound vertex, or for the
/// pupils (bound to positions) the mean of their iris box.
fn motion_of(m: &FaceModel, t: &MeshTable, fp: FeaturePoint, value: f32) -> Vec3 {
    let box_mean = |vs: &[u32; 4]| vs.iter().map(|&v| at_value(t, value, v)).sum::<Vec3>() / 4.0;
    match m.fdp.points[&fp] {
        FeaturePointBinding::Vertex { mesh: 0, vertex } => at_value(t, value, vertex),
        FeaturePointBinding::Position(_) if fp == FeaturePoint::new(3, 5) => {
            box_mean(&LEFT_PUPIL_VERTICES)
        }
        FeaturePointBinding::Position(_) if fp == FeaturePoint::new(3, 6) => {
            box_mean(&RIGHT_PUPIL_VERTICES)
        }
        other => panic!("{fp} is bound to {other:?}"),
    }
}

#[test]
fn candide3_every_fap_table_moves_its_feature_point_in_the_standard_direction() {
    let Some(m) = load(
        V316,
        "candide3_every_fap_table_moves_its_feature_point_in_the_standard_direction",
    ) else {
        return;
    };
    let deviations: BTreeMap<usize, &str> = KNOWN_DEVIATIONS.into_iter().collect();
    let mut checked = 0;
    for fat in &m.fats {
        let FatTarget::LowLevel(n) = fat.target else {
            unreachable!()
        };
        let info = fap::info(n).unwrap();
        let t = &fat.meshes[0];
        let top = *t.borders.last().unwrap();
        assert!(top > 0.0);
        if info.motion == Motion::Dilation {
            // Dilation: every corner of the iris box moves away from its pupil.
            let (fp, vs) = if n == 29 {
                ((3, 5), LEFT_PUPIL_VERTICES)
            } else {
                ((3, 6), RIGHT_PUPIL_VERTICES)
            };
            let FeaturePointBinding::Position(c) = m.fdp.points[&FeaturePoint::new(fp.0, fp.1)]
            else {
                panic!()
            };
            assert_eq!(info.feature_points, [FeaturePoint::new(fp.0, fp.1)]);
            for v in vs {
                let p = m.meshes[0].positions[v as usize];
                let out = (p - c).truncate();
                assert!(
                    at_border(t, top, v).truncate().dot(out) > 0.0,
                    "FAP {n}: vertex {v} moves outwards"
                );
            }
            checked += 1;
            continue;
        }
        let dir = Vec3::from(info.direction.expect("a translation or rotation direction"));
        assert!(
            !info.feature_points.is_empty(),
            "FAP {n} names a feature point"
        );
        for &fp in info.feature_points {
            // A typical FAP value, inside the default intra range of every FAP.
            let d = motion_of(&m, t, fp, 300.0);
            if info.is_bidirectional() {
                let back = motion_of(&m, t, fp, -300.0);
                assert!(
                    (back + d).length() < 1e-7,
                    "FAP {n}: -300 moves {fp} by {back}, not by -({d})"
                );
            }
            assert!(d.length() > 0.0, "FAP {n} {} does not move {fp}", info.name);
            let along = d.normalize().dot(dir);
            if let Some(why) = deviations.get(&n) {
                assert!(
                    along < -0.9,
                    "FAP {n} is a named deviation ({why}) but moves {fp} by {d}"
                );
            } else {
                // Mostly along the standard's direction (the eyelids also move
                // a little forward, over the eyeball).
                assert!(
                    along > 0.9,
                    "FAP {n} {} moves {fp} by {d}, not along {dir}",
                    info.name
                );
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 54);
    // The examples from the issue, spelt out.
    let jaw = motion_of(&m, table(&m, 3), FeaturePoint::new(2, 1), 1024.0);
    assert!(jaw.y < 0.0 && jaw.x == 0.0);
    let corner = motion_of(&m, table(&m, 6), FeaturePoint::new(2, 4), 1024.0);
    assert!(
        corner.x > 0.0,
        "stretch_l_cornerlip moves 2.4 to +x, the face's left"
    );
    assert!(m.metadata["candide3.deviations"].contains("FAP 18 depress_chin"));
}

#[test]
fn candide3_feature_points_lie_on_the_standards_side_of_the_face() {
    let Some(m) = load(
        V316,
        "candide3_feature_points_lie_on_the_standards_side_of_the_face",
    ) else {
        return;
    };
    // The standard's figure: these are on the face's left (+x); their
    // partners on the right; the rest on the midline.
    let left = [
        (2, 4),
        (2, 6),
        (2, 8),
        (2, 11),
        (2, 13),
        (3, 1),
        (3, 3),
        (3, 5),
        (3, 7),
        (3, 9),
        (3, 11),
        (3, 13),
        (4, 1),
        (4, 3),
        (4, 5),
        (5, 1),
        (5, 3),
        (8, 3),
        (8, 5),
        (8, 7),
        (8, 10),
        (9, 1),
        (9, 5),
        (9, 7),
        (9, 13),
        (10, 7),
        (10, 9),
        (11, 3),
    ];
    let right = [
        (2, 5),
        (2, 7),
        (2, 9),
        (2, 12),
        (2, 14),
        (3, 2),
        (3, 4),
        (3, 6),
        (3, 8),
        (3, 10),
        (3, 12),
        (3, 14),
        (4, 2),
        (4, 4),
        (4, 6),
        (5, 2),
        (5, 4),
        (8, 4),
        (8, 6),
        (8, 8),
        (8, 9),
        (9, 2),
        (9, 4),
        (9, 6),
        (9, 14),
        (10, 8),
        (10, 10),
        (11, 2),
    ];
    let middle = [
        (2, 1),
        (2, 2),
        (2, 3),
        (2, 10),
        (8, 1),
        (8, 2),
        (9, 3),
        (9, 12),
        (9, 15),
        (11, 1),
        (11, 4),
    ];
    let x = |(g, i): (u8, u8)| {
        let fp = FeaturePoint::new(g, i);
        m.fdp
            .position(fp, &m.meshes)
            .unwrap_or_else(|| panic!("{fp} is not bound"))
            .unwrap()
            .x
    };
    for p in left {
        assert!(x(p) > 0.0, "{p:?} should be on the left");
    }
    for p in right {
        assert!(x(p) < 0.0, "{p:?} should be on the right");
    }
    for p in middle {
        assert!(x(p) == 0.0, "{p:?} should be on the midline");
    }
    assert_eq!(m.fdp.points.len(), left.len() + right.len() + middle.len());
    // 2.6 lies between 2.2 and 2.4 (the report's text says 2.5).
    assert!(x((2, 6)) > x((2, 2)) && x((2, 6)) < x((2, 4)));
    // The corrected ear points: 10.7 is vertex 28.
    assert_eq!(
        m.fdp.points[&FeaturePoint::new(10, 7)],
        FeaturePointBinding::Vertex {
            mesh: 0,
            vertex: 28
        }
    );
}

#[test]
fn candide3_triangles_face_the_viewer() {
    let Some(m) = load(V316, "candide3_triangles_face_the_viewer") else {
        return;
    };
    let mesh = &m.meshes[0];
    // The nose tip's triangles point forward (+z) once the winding is fixed.
    let facing = mesh
        .triangles
        .iter()
        .filter(|t| t.contains(&5))
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            (b - a).cross(c - a).z
        })
        .collect::<Vec<_>>();
    assert!(
        !facing.is_empty() && facing.iter().all(|&z| z > 0.0),
        "{facing:?}"
    );
    assert!(m.metadata.contains_key("candide3.winding"));
}

/// The triangles v3.1.6 winds against their neighbours (counted from 0):
/// where its cheeks rendered dark.
const V316_AGAINST_NEIGHBOURS: [u32; 24] = [
    71, 72, 73, 74, 75, 76, 79, 80, 83, 84, 88, 89, 90, 91, 92, 95, 96, 97, 98, 122, 123, 124, 125,
    143,
];

#[test]
fn candide3_v316_winding_is_made_consistent_across_shared_edges() {
    let test = "candide3_v316_winding_is_made_consistent_across_shared_edges";
    let Some(dir) = corpus::dir(test) else { return };
    let bytes = corpus::read(&dir, V316);
    let w = candide3::parse_wfm(&bytes, V316).unwrap();
    // As written: 29 shared edges run the same way in both their triangles.
    assert_eq!(same_way_edges(&w.faces).len(), 29);
    let m = candide3::import(&bytes, V316).unwrap();
    let mesh = &m.meshes[0];
    assert_eq!(same_way_edges(&mesh.triangles), []);
    // The flipped triangles are those the file winds against their
    // neighbours, and every other one is reversed from CANDIDE's clockwise order.
    let mut kept = 0;
    for (k, (t, f)) in mesh.triangles.iter().zip(&w.faces).enumerate() {
        let reversed = [f[0], f[2], f[1]];
        let rotations_of = |x: [u32; 3]| {
            (0..3).any(|r| {
                let mut y = x;
                y.rotate_left(r);
                y == *t
            })
        };
        if V316_AGAINST_NEIGHBOURS.contains(&(k as u32)) {
            assert!(
                rotations_of(*f),
                "triangle {k} {t:?} should keep the file's {f:?}"
            );
            kept += 1;
        } else {
            assert!(
                rotations_of(reversed),
                "triangle {k} {t:?} should reverse {f:?}"
            );
        }
    }
    assert_eq!(kept, 24);
    let note = &m.metadata["candide3.winding"];
    assert!(
        note.starts_with("24 of the file's 184 triangles (71-76, 79-80, 83-84, 88-92, 95-98, 122-125, 143, counted from 0)"),
        "{note}"
    );
    assert!(note.contains("29 shared edges"), "{note}");
    assert!(
        note.ends_with("160 of 184 triangles flipped in all"),
        "{note}"
    );
    assert!(
        m.metadata["candide3.corrections"]
            .lines()
            .any(|l| l.starts_with("winding: 24 of the file's 184 triangles")),
        "{}",
        m.metadata["candide3.corrections"]
    );
    // The variant's file has these triangles wound like their neighbours
    // already (some starting at another corner): both import to the same
    // triangles, wound the same way.
    let variant = candide3::import(&corpus::read(&dir, VARIANT), VARIANT).unwrap();
    let canonical = |ts: &[[u32; 3]]| -> Vec<[u32; 3]> {
        ts.iter()
            .map(|t| {
                let mut t = *t;
                let first = (0..3).min_by_key(|&k| t[k]).unwrap();
                t.rotate_left(first);
                t
            })
            .collect()
    };
    assert_eq!(
        canonical(&variant.meshes[0].triangles),
        canonical(&mesh.triangles)
    );
    let note = &variant.metadata["candide3.winding"];
    assert!(
        note.starts_with("the file's triangles run clockwise"),
        "{note}"
    );
    assert!(!variant.metadata["candide3.corrections"].contains("winding"));
}

#[test]
fn candide3_vertex_normals_no_longer_cancel_on_the_cheeks() {
    let Some(m) = load(
        V316,
        "candide3_vertex_normals_no_longer_cancel_on_the_cheeks",
    ) else {
        return;
    };
    let mesh = &m.meshes[0];
    // Area-weighted vertex normals, as a renderer computes them.
    let mut normals = vec![Vec3::ZERO; mesh.positions.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            normals[i as usize] += n;
        }
    }
    // Every vertex of the front of the face (z above the ears') has a
    // normal toward the viewer; the cheek vertices among them are the ones
    // v3.1.6's flipped triangles touch.
    let cheek: BTreeSet<u32> = V316_AGAINST_NEIGHBOURS
        .iter()
        .flat_map(|&k| mesh.triangles[k as usize])
        .collect();
    assert!(cheek.len() >= 20, "{cheek:?}");
    for &v in &cheek {
        let n = normals[v as usize];
        assert!(
            n.length() > 1e-4 && n.normalize().z > 0.2,
            "vertex {v}: normal {n}"
        );
    }
}

#[test]
fn candide3_hunger720_variant_imports_its_units_and_texture() {
    let test = "candide3_hunger720_variant_imports_its_units_and_texture";
    let Some(dir) = corpus::dir(test) else { return };
    let bytes = corpus::read(&dir, VARIANT);
    let w = candide3::parse_wfm(&bytes, VARIANT).unwrap();
    assert_eq!(w.dialect, WfmDialect::Implicit);
    assert_eq!((w.vertices.len(), w.faces.len()), (113, 184));
    assert_eq!((w.animation_units.len(), w.shape_units.len()), (14, 38));
    assert_eq!(w.tex_coords.len(), 113);
    assert!(w.global_motion.is_none() && w.texture_file.is_none());
    // The same geometry as v3.1.6, so the report's tables apply.
    let v316 = candide3::parse_wfm(&corpus::read(&dir, V316), V316).unwrap();
    let same = w
        .vertices
        .iter()
        .zip(&v316.vertices)
        .all(|(a, b)| (*a - *b).length() < 1e-5);
    assert!(same, "the variant's vertices are v3.1.6's");
    let m = candide3::import(&bytes, VARIANT).unwrap();
    assert!(m.fats.is_empty(), "the variant has no FAP units");
    assert_eq!(m.extra_deformations.len(), 14 + 38);
    assert!(
        m.extra_deformations
            .iter()
            .any(|d| d.kind == ACTION_UNIT && d.name == "Jaw drop")
    );
    assert_eq!(m.meshes[0].tex_coords.len(), 113);
    // Top of the skull (vertex 0) is near the top of the image: v flipped to 1 - 0.135053.
    assert!(close(m.meshes[0].tex_coords[0].y, 1.0 - 0.135053));
    assert_eq!(m.fapu_override, v316_fapu(&v316));
    assert_eq!(m.fdp.points.len(), 67);
}

fn v316_fapu(w: &candide3::Wfm) -> Option<Fapu> {
    candide3::table2_fapu(&w.vertices)
}

// ---- files written here -------------------------------------------------

/// A CANDIDE-like file with 113 vertices: mirror-symmetric positions where
/// Table 2 measures, a few faces, two action units and three FAP units, a
/// shape unit, parameters, texture and global motion, in Appendix D form.
fn synthetic(extra_header: &str) -> String {
    let mut p = vec![[0.0f32; 3]; 113];
    for (i, v) in p.iter_mut().enumerate() {
        let a = i as f32 * 0.7;
        *v = [0.5 * a.sin(), 0.5 * a.cos(), 0.1];
    }
    p[31] = [0.25, -0.46, 0.0];
    p[64] = [-0.25, -0.46, 0.0];
    p[6] = [0.0, -0.26, 0.12];
    p[87] = [0.0, -0.46, 0.12];
    for (v, x, y) in [
        (67, 0.35, 0.2),
        (68, 0.35, 0.11),
        (71, 0.26, 0.2),
        (72, 0.26, 0.11),
    ] {
        p[v] = [x, y, -0.03];
        p[v + 2] = [-x, y, -0.03];
    }
    let mut s = String::new();
    s.push_str("# Candide-test\n");
    s.push_str(extra_header);
    s.push_str("\n# VERTEX LIST:\n113\n");
    for v in &p {
        writeln!(s, "{:.6}\t{:.6}\t{:.6}", v[0], v[1], v[2]).unwrap();
    }
    s.push_str("\n# FACE LIST:\n3\n0 1 2\n2 3 4\n31 64 6\n\n# ANIMATION UNITS LIST:\n4\n\n");
    s.push_str("# AUV0 Upper lip raiser (AU10)\n2\n7 0 0.08 0.02\n33 0 0.06 0.02\n\n");
    s.push_str("# FAP 3 open_jaw\n# MNS\n2\n10 0 -1 0\n32 0 -1 0\n\n");
    s.push_str("# FAP 6 stretch_l_cornerlip\n# MW\n1\n88 1 0 0\n\n");
    s.push_str("# FAP62 strecth_r_nose\n# ENS\n1\n59 -1 0 0\n\n");
    s.push_str("# SHAPE UNITS LIST:\n1\n\n# Head height\n2\n0 0 0.2 0\n1 0 0.2 0\n\n");
    s.push_str("# ANIMATION PARAMETERS:\n1\n0 0.5\n\n# SHAPE PARAMETERS:\n1\n0 0.5\n\n");
    s.push_str("# TEXTURE:\n2\n0 0.5 0.1\n1 0.4 0.2\nface texture.bmp\n\n");
    s.push_str("# GLOBAL MOTION:\n0 0 0\n1 1 1\n0 0 0\n\n# END OF FILE\n");
    s
}

fn err_of(text: &str) -> ImportError {
    candide3::import(text.as_bytes(), "bad.wfm").expect_err("should be rejected")
}

#[test]
fn synthetic_file_imports_all_its_parts() {
    let m = candide3::import(synthetic("").as_bytes(), "t.wfm").unwrap();
    assert_eq!(m.fats.len(), 3);
    assert_eq!(m.extra_deformations.len(), 2);
    // Shape parameter 0.5 of "Head height" is applied to the neutral face.
    let w = candide3::parse_wfm(synthetic("").as_bytes(), "t.wfm").unwrap();
    assert!(close(m.meshes[0].positions[0].y, w.vertices[0].y + 0.1));
    assert_eq!(
        m.meshes[0].material.texture.as_deref(),
        Some("face texture.bmp")
    );
    assert_eq!(m.meshes[0].tex_coords.len(), 113);
    assert!(close(m.meshes[0].tex_coords[1].y, 0.8));
    assert!(m.metadata["candide3.animation_parameters"].contains("0 0.5"));
    assert!(m.metadata["candide3.corrections"].contains("`strecth_r_nose` read as stretch_r_nose"));
}

#[test]
fn latin1_bytes_in_the_header_decode_as_iso_8859_1() {
    let mut bytes = synthetic("").into_bytes();
    let at = bytes.iter().position(|&b| b == b'\n').unwrap();
    bytes.splice(
        at..at,
        b"\n# J\xF6rgen Ahlberg, Link\xF6ping".iter().copied(),
    );
    let m = candide3::import(&bytes, "latin1.wfm").unwrap();
    assert!(m.metadata["candide3.header"].contains("Jörgen Ahlberg, Linköping"));
}

#[test]
fn malformed_files_name_the_line_column_and_what_was_wrong() {
    let good = synthetic("");
    let line_of = |needle: &str| good.lines().position(|l| l == needle).unwrap() + 1;

    // A number that is not one.
    let e = err_of(&good.replacen("0.250000\t-0.460000", "0.250000\t-0.46x", 1));
    assert_eq!(
        (e.line(), e.column()),
        (Some(line_of("0.250000\t-0.460000\t0.000000")), Some(10)),
        "{e}"
    );
    assert!(e.to_string().starts_with("bad.wfm:"), "{e}");

    // A unit that moves a vertex past the end.
    let e = err_of(&good.replace("88 1 0 0", "188 1 0 0"));
    assert!(
        matches!(
            e.kind,
            ImportErrorKind::IndexOutOfRange {
                index: 188,
                count: 113,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        (e.line(), e.column()),
        (Some(line_of("88 1 0 0")), Some(1)),
        "{e}"
    );

    // A unit with too many vertices declared runs into the next unit's header.
    let e = err_of(&good.replace("# MW\n1\n", "# MW\n2\n"));
    assert!(matches!(e.kind, ImportErrorKind::Expected { .. }), "{e}");

    // The animation unit count too small: the shape unit header is expected.
    let e = err_of(&good.replace(
        "# ANIMATION UNITS LIST:\n4\n",
        "# ANIMATION UNITS LIST:\n3\n",
    ));
    assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");
    assert_eq!(e.line(), Some(line_of("# FAP62 strecth_r_nose") + 2), "{e}");

    // A FAP whose name is another FAP's.
    let e = err_of(&good.replace("# FAP 6 stretch_l_cornerlip", "# FAP 6 open_jaw"));
    assert!(matches!(e.kind, ImportErrorKind::Inconsistent(_)), "{e}");
    assert_eq!(e.line(), Some(line_of("# FAP 6 stretch_l_cornerlip")));

    // A FAPU tag that contradicts the standard (and is not a known label error).
    let e = err_of(&good.replace(
        "# FAP 6 stretch_l_cornerlip\n# MW",
        "# FAP 6 stretch_l_cornerlip\n# ENS",
    ));
    assert!(e.to_string().contains("tagged ENS"), "{e}");

    // The same vertex twice in one unit adds up (the variant's brow units do
    // this for vertex 3, once per side).
    let m = candide3::import(
        good.replace("10 0 -1 0\n32 0 -1 0", "10 0 -1 0\n10 0 -0.5 0")
            .as_bytes(),
        "t.wfm",
    )
    .unwrap();
    let t = table(&m, 3);
    assert_eq!(t.vertices, [10]);
    assert!(close(
        at_border(t, 1024.0, 10).y,
        -1.5 * m.fapu_override.unwrap().mns0
    ));

    // A low-level FAP that does not exist.
    let e = err_of(&good.replace("# FAP 3 open_jaw", "# FAP 70 open_jaw"));
    assert!(e.to_string().contains("3..=68"), "{e}");

    // Data after the end.
    let e = err_of(&format!("{good}1 2 3\n"));
    assert!(e.to_string().contains("the end of the file"), "{e}");

    // Not CANDIDE-3's 113 vertices.
    let small = "# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n# FACE LIST:\n1\n0 1 2\n";
    let e = err_of(small);
    assert!(
        matches!(e.kind, ImportErrorKind::Unsupported(_)) && e.line().is_none(),
        "{e}"
    );

    // A huge count cannot make the parser reserve memory for it.
    let e = err_of(&good.replace("# VERTEX LIST:\n113\n", "# VERTEX LIST:\n4000000000\n"));
    assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");

    // A mirrored face has negative FAPU.
    let e = err_of(&good.replace(
        "\n0.250000\t-0.460000\t0.000000\n",
        "\n-0.350000\t-0.460000\t0.000000\n",
    ));
    assert!(e.to_string().contains("MW"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any prefix of a good file either imports (a file may end after any
    /// complete section) or fails with a line inside the file; never a panic.
    #[test]
    fn truncated_files_fail_cleanly(cut in 0usize..10_000) {
        let good = synthetic("");
        let cut = cut % (good.len() + 1);
        let text = &good.as_bytes()[..cut];
        let lines = good[..cut].lines().count().max(1);
        if let Err(e) = candide3::parse_wfm(text, "cut.wfm") {
            prop_assert!(e.line().is_some_and(|l| l >= 1 && l <= lines), "{} (of {} lines)", e, lines);
        }
        let _ = candide3::import(text, "cut.wfm");
    }

    /// Random bytes spliced into a good file never panic the importer.
    #[test]
    fn corrupted_files_never_panic(at in 0usize..10_000, junk in proptest::collection::vec(any::<u8>(), 1..8)) {
        let mut bytes = synthetic("").into_bytes();
        let at = at % bytes.len();
        bytes.splice(at..at, junk);
        let _ = candide3::import(&bytes, "junk.wfm");
    }
}

#[test]
fn every_wfm_in_the_corpus_parses() {
    let Some(dir) = corpus::dir("every_wfm_in_the_corpus_parses") else {
        return;
    };
    let folder = dir.join("faces/candide3");
    let mut checked = 0;
    for path in facekit_test_support::corpus::files(&folder, &[".wfm"]) {
        let bytes = std::fs::read(&path).unwrap();
        let name = path.display().to_string();
        let m = candide3::import(&bytes, &name).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.meshes[0].positions.len(), 113, "{name}");
        checked += 1;
    }
    assert!(
        checked >= 2,
        "only {checked} .wfm files in {}",
        folder.display()
    );
}
