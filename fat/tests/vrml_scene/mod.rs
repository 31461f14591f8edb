//! `fat::import::vrml`: plain VRML97 scenes (fixtures written for these
//! tests in `tests/data/vrml/`, and the shared corpus).

use std::path::{Path, PathBuf};

use fat::import::{ImportErrorKind, vrml};
use glam::Vec3;
use proptest::prelude::*;

mod polygons;

fn fixture(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/vrml")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read fixture {}: {e}", p.display()))
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn scene_fixture_meshes_transforms_use_and_proto() {
    let m = vrml::import(&fixture("scene.wrl"), "scene.wrl").unwrap();
    let names: Vec<&str> = m.meshes.iter().map(|x| x.name.as_str()).collect();
    assert_eq!(names, ["Ell", "Ell_2", "Shape3", "TileA"]);
    assert!(
        m.transforms.is_empty(),
        "transforms are applied to the positions"
    );
    // Ell under Outer (translate 10) and Inner (scale 2).
    let ell = &m.meshes[0];
    assert!(
        close(ell.positions[1], Vec3::new(14.0, 0.0, 0.0)),
        "{}",
        ell.positions[1]
    );
    // The USE'd Inner under an extra translation of 0 5 0.
    assert!(close(m.meshes[1].positions[1], Vec3::new(14.0, 5.0, 0.0)));
    // The PROTO instance's IS-bound colour and DEF name.
    assert_eq!(m.meshes[3].material.diffuse, [0.0, 0.0, 1.0]);
    assert_eq!(m.meshes[3].triangles, [[0, 1, 2], [0, 2, 3]]);
    // Material and texture (the first url).
    assert_eq!(ell.material.diffuse, [0.0, 1.0, 0.0]);
    assert_eq!(ell.material.shininess, 0.5);
    assert_eq!(ell.material.texture.as_deref(), Some("skin.png"));
    assert!(m.fdp.points.is_empty() && m.fapu_override.is_none() && m.fats.is_empty());
    assert!(m.fapu().is_err(), "no FDP, so no FAPU");
}

#[test]
fn concave_polygon_is_cut_inside_with_its_own_texture_index() {
    let m = vrml::import(&fixture("scene.wrl"), "scene.wrl").unwrap();
    let ell = &m.meshes[0];
    assert_eq!(ell.triangles.len(), 4);
    let area: f32 = ell
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| ell.positions[i as usize]);
            (b - a).cross(c - a).z / 2.0
        })
        .sum();
    // The L of area 3, scaled by 2: 12, every triangle facing +z (a fan would
    // cover the notch and overlap).
    assert!((area - 12.0).abs() < 1e-4, "{area}");
    assert!(ell.triangles.iter().all(|t| {
        let [a, b, c] = t.map(|i| ell.positions[i as usize]);
        (b - a).cross(c - a).z > 0.0
    }));
    assert_eq!(ell.tex_coords.len(), 3);
    assert_eq!(ell.tex_triangles.len(), 4);
    // Corners 0 and 1 keep texture coordinates 0 and 1; the others map to 2.
    for (t, tt) in ell.triangles.iter().zip(&ell.tex_triangles) {
        for (v, k) in t.iter().zip(tt) {
            assert_eq!(*k, (*v).min(2), "vertex {v} texture {k}");
        }
    }
    assert!(m.metadata["vrml.concave_polygons"].starts_with("2 polygons"));
}

#[test]
fn ccw_false_is_rewound_and_normals_kept() {
    let m = vrml::import(&fixture("scene.wrl"), "scene.wrl").unwrap();
    let mouth = &m.meshes[2];
    assert_eq!(mouth.triangles, [[0, 2, 1]]);
    assert_eq!(mouth.normals, vec![Vec3::new(0.0, 0.0, -1.0); 3]);
    assert!(close(mouth.positions[2], Vec3::new(0.0, 0.0, 0.0)));
}

#[test]
fn coordinate_interpolator_becomes_deformations() {
    let m = vrml::import(&fixture("scene.wrl"), "scene.wrl").unwrap();
    let d = &m.extra_deformations;
    assert_eq!(d.len(), 2);
    assert_eq!(d[0].kind, "coordinate interpolator key 0");
    assert_eq!(d[0].name, "Open key 0 at 0");
    assert_eq!(d[0].mesh, 2);
    assert!(d[0].vertices.is_empty(), "key 0 equals the neutral");
    assert_eq!(d[1].kind, "coordinate interpolator key 1");
    assert_eq!(d[1].vertices, [2]);
    assert!(close(d[1].displacements[0], Vec3::new(0.0, 0.5, 0.0)));
}

#[test]
fn scaled_interpolator_displacements_follow_the_transform() {
    let text = "#VRML V2.0 utf8\nTransform { scale 3 3 3 children Shape { geometry IndexedFaceSet {\n coord DEF C Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } } }\nDEF I CoordinateInterpolator { key [0.5] keyValue [0 0 1, 1 0 0, 0 1 0] }\nROUTE I.value_changed TO C.set_point\n";
    let m = vrml::import(text.as_bytes(), "s.wrl").unwrap();
    assert_eq!(m.extra_deformations[0].vertices, [0]);
    assert!(close(
        m.extra_deformations[0].displacements[0],
        Vec3::new(0.0, 0.0, 3.0)
    ));
}

#[test]
fn negative_scale_keeps_triangles_facing_out() {
    let text = "#VRML V2.0 utf8\nTransform { scale -1 1 1 children Shape { geometry IndexedFaceSet {\n coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } } }\n";
    let m = vrml::import(text.as_bytes(), "s.wrl").unwrap();
    let [a, b, c] = m.meshes[0].triangles[0].map(|i| m.meshes[0].positions[i as usize]);
    assert!(
        (b - a).cross(c - a).z > 0.0,
        "the mirror turns the winding; the importer undoes it"
    );
}

#[test]
fn errors_name_file_line_and_column() {
    let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] }\n  coordIndex [0 1 7 -1] } }\n";
    let e = vrml::import(text.as_bytes(), "oops.wrl").unwrap_err();
    assert_eq!((e.line(), e.column()), (Some(4), Some(14)));
    assert!(
        matches!(
            e.kind,
            ImportErrorKind::IndexOutOfRange {
                index: 7,
                count: 3,
                ..
            }
        ),
        "{e}"
    );

    let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] }\n  coordIndex [0 1 2 -1]\n  texCoord TextureCoordinate { point [0 0] }\n  texCoordIndex [0 0 3] } }\n";
    let e = vrml::import(text.as_bytes(), "tex.wrl").unwrap_err();
    assert_eq!(
        e.to_string(),
        "tex.wrl:6:17: texture coordinate 3 is out of range: there are 1"
    );

    let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0] } coordIndex [0 0 0] } }\n";
    // The only polygon is degenerate: nothing to import, said plainly.
    let e = vrml::import(text.as_bytes(), "empty.wrl").unwrap_err();
    assert!(matches!(e.kind, ImportErrorKind::Unsupported(_)), "{e}");

    let e = vrml::import(
        b"#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndex [0 1",
        "cut.wrl",
    )
    .unwrap_err();
    assert_eq!(e.line(), Some(2));
    assert!(e.to_string().starts_with("cut.wrl:2:"), "{e}");
}

#[test]
fn face_models_are_told_apart_from_plain_scenes() {
    let face = fat::format::write(&fat::FaceModel {
        name: "tri".into(),
        meshes: vec![fat::Mesh {
            name: "Skin".into(),
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            triangles: vec![[0, 1, 2]],
            ..Default::default()
        }],
        ..Default::default()
    })
    .unwrap();
    let doc = vrml::parse(face.as_bytes(), "face.wrl").unwrap();
    assert!(vrml::is_face_model(&doc));
    let doc = vrml::parse(&fixture("scene.wrl"), "scene.wrl").unwrap();
    assert!(!vrml::is_face_model(&doc));
}

/// Meshes and vertices per file, counted independently (a Python count of
/// the Coordinate points and the polygons of each coordIndex or X3D
/// IndexedTriangleSet index, USEs placed).
const CORPUS: &[(&str, usize, usize, usize)] = &[
    ("vrml/assimp-wrl/WRL/Wuson.wrl", 1, 3205, 3732),
    ("vrml/threejs-vrml/creaseAngle.wrl", 2, 21, 28),
    ("vrml/threejs-vrml/pixelTexture.wrl", 4, 16, 8),
    ("vrml/xj3d-parsetest/geometry/ifs-01.wrl", 1, 5, 6),
    ("vrml/xj3d-parsetest/geometry/ifs-concave.wrl", 2, 22, 7),
    ("vrml/xj3d-parsetest/geometry/ifs_solid.wrl", 3, 9, 3),
    ("vrml/xj3d-parsetest/Appearance/Texture-png.wrl", 1, 8, 12),
    ("vrml/xj3d-parsetest/proto/geoprop-coord.wrl", 2, 10, 12),
    ("vrml/xj3d-parsetest/events/coordmorph_ifs.wrl", 1, 4, 3),
    (
        "vrml/xj3d-parsetest/exporter/NancyPrototypes.wrl",
        24,
        1478,
        2090,
    ),
    (
        "vrml/xj3d-parsetest/filter/IFSToITS/pyramids_ifs.x3dv",
        4,
        72,
        24,
    ),
    (
        "vrml/xj3d-parsetest/geometry/indexedtriangleset.x3dv",
        3,
        12,
        6,
    ),
    ("vrml/xj3d-parsetest/filter/obj/its.x3dv", 1, 4160, 4096),
    (
        "vrml/xj3d-parsetest/filter/CombineTransform/shapeuse13.x3dv",
        3,
        9,
        3,
    ),
];

#[test]
fn corpus_scenes_import_with_the_counted_meshes() {
    let Some(dir) = crate::corpus::dir("corpus_scenes_import_with_the_counted_meshes") else {
        return;
    };
    let mut checked = 0;
    for &(rel, meshes, vertices, triangles) in CORPUS {
        let bytes = std::fs::read(dir.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let m = vrml::import(&bytes, rel).unwrap_or_else(|e| panic!("{e}"));
        let v: usize = m.meshes.iter().map(|x| x.positions.len()).sum();
        let t: usize = m.meshes.iter().map(|x| x.triangles.len()).sum();
        assert_eq!(
            (m.meshes.len(), v, t),
            (meshes, vertices, triangles),
            "{rel}"
        );
        checked += 1;
    }
    assert!(checked >= 14, "checked {checked} files");
}

#[test]
fn corpus_coordmorph_keeps_its_keyframes() {
    let Some(dir) = crate::corpus::dir("corpus_coordmorph_keeps_its_keyframes") else {
        return;
    };
    let rel = "vrml/xj3d-parsetest/events/coordmorph_ifs.wrl";
    let m = vrml::import(&std::fs::read(dir.join(rel)).unwrap(), rel).unwrap();
    assert_eq!(m.extra_deformations.len(), 2);
    assert!(m.extra_deformations.iter().any(|d| !d.vertices.is_empty()));
}

/// Every .wrl/.x3dv with an IndexedFaceSet under the xj3d, three.js and
/// assimp folders either imports or fails with a positioned, typed error.
#[test]
fn corpus_ifs_files_import_or_fail_cleanly() {
    let Some(dir) = crate::corpus::dir("corpus_ifs_files_import_or_fail_cleanly") else {
        return;
    };
    let mut files = Vec::new();
    for sub in [
        "vrml/assimp-wrl",
        "vrml/threejs-vrml",
        "vrml/xj3d-parsetest",
    ] {
        walk(&dir.join(sub), &mut files);
    }
    let (mut imported, mut seen) = (0, 0);
    for f in files {
        let bytes = std::fs::read(&f).unwrap();
        if !bytes.windows(14).any(|w| w == b"IndexedFaceSet") || bytes.len() > 4 << 20 {
            continue;
        }
        seen += 1;
        let name = f.display().to_string();
        match vrml::import(&bytes, &name) {
            Ok(m) => {
                assert!(!m.meshes.is_empty() && m.validate().is_ok(), "{name}");
                imported += 1;
            }
            Err(e) => assert_eq!(e.location.file, name, "{e}"),
        }
    }
    assert!(seen >= 50, "saw {seen} files");
    assert!(imported >= 35, "imported {imported} of {seen}");
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else if p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("wrl") || e == "x3dv")
        {
            out.push(p);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A truncated scene imports or fails with a position inside the file; never a panic.
    #[test]
    fn truncated_scenes_fail_cleanly(cut in 0usize..4000) {
        let bytes = fixture("scene.wrl");
        let cut = &bytes[..cut % (bytes.len() + 1)];
        let lines = cut.iter().filter(|&&c| c == b'\n').count() + 1;
        if let Err(e) = vrml::import(cut, "cut.wrl") {
            prop_assert!(e.line().is_none_or(|l| l <= lines), "{}", e);
        }
    }

    /// Junk spliced into the scene never panics the importer.
    #[test]
    fn corrupted_scenes_never_panic(at in 0usize..4000, junk in proptest::collection::vec(any::<u8>(), 1..8)) {
        let mut bytes = fixture("scene.wrl");
        let at = at % bytes.len();
        bytes.splice(at..at, junk);
        let _ = vrml::import(&bytes, "junk.wrl");
    }
}

/// Truncations of a corpus file (Wuson, 222 KB) at a few dozen places.
#[test]
fn truncated_corpus_file_fails_cleanly() {
    let Some(dir) = crate::corpus::dir("truncated_corpus_file_fails_cleanly") else {
        return;
    };
    let bytes = std::fs::read(dir.join("vrml/assimp-wrl/WRL/Wuson.wrl")).unwrap();
    let mut cuts = 0;
    for k in 0..24 {
        let cut = &bytes[..bytes.len() * k / 24 + k];
        if let Err(e) = vrml::import(cut, "Wuson.wrl") {
            assert_eq!(e.location.file, "Wuson.wrl");
        }
        cuts += 1;
    }
    assert_eq!(cuts, 24);
}

#[test]
fn x3d_triangle_sets_become_meshes() {
    let text = "#X3D V3.0 utf8\nPROFILE Interchange\nShape { geometry IndexedTriangleSet { index [0 1 2 2 3 0] coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } } }\nShape { geometry TriangleSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0, 5 5 5] } } }\n";
    let m = vrml::import(text.as_bytes(), "its.x3dv").unwrap();
    assert_eq!(m.meshes[0].triangles, [[0, 1, 2], [2, 3, 0]]);
    // The incomplete trailing triangle of a TriangleSet is left out.
    assert_eq!(m.meshes[1].triangles, [[0, 1, 2]]);
    let bad = "#X3D V3.0 utf8\nPROFILE Interchange\nShape { geometry IndexedTriangleSet { index [0 1 9] coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } } }\n";
    let e = vrml::import(bad.as_bytes(), "bad.x3dv").unwrap_err();
    assert_eq!(e.line(), Some(3), "{e}");
    assert!(
        matches!(e.kind, ImportErrorKind::IndexOutOfRange { index: 9, .. }),
        "{e}"
    );
}

/// DEF/USE sharing costs what the file holds, not the square of its USEs,
/// and USEs nested in USEs meet a budget as the walk grows.
mod sharing {
    use super::*;

    const SHAPE: &str = "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }";

    #[test]
    fn sixteen_thousand_uses_of_one_shape_import_with_unique_names() {
        let mut text = format!("#VRML V2.0 utf8\nDEF S {SHAPE}\n");
        text.push_str(&"USE S\n".repeat(16_000));
        let m = vrml::import(text.as_bytes(), "uses.wrl").unwrap();
        assert_eq!(m.meshes.len(), 16_001);
        assert_eq!(m.meshes[0].name, "S");
        assert_eq!(m.meshes[1].name, "S_2");
        assert_eq!(m.meshes[16_000].name, "S_16001");
        let names: std::collections::HashSet<&str> =
            m.meshes.iter().map(|x| x.name.as_str()).collect();
        assert_eq!(names.len(), 16_001, "every name unique");
    }

    fn doubling(depth: usize, leaf: &str) -> String {
        let mut text = format!("#VRML V2.0 utf8\nDEF B0 {leaf}\n");
        for i in 1..=depth {
            text.push_str(&format!(
                "DEF B{i} Group {{ children [ USE B{} USE B{} ] }}\n",
                i - 1,
                i - 1
            ));
        }
        text
    }

    #[test]
    fn doubling_chains_succeed_or_meet_the_budget() {
        // 16 deep: 2^17 - 1 Shapes, within the budget.
        let m = vrml::import(doubling(16, SHAPE).as_bytes(), "double16.wrl").unwrap();
        assert_eq!(m.meshes.len(), (1 << 17) - 1);
        // 24 deep: 2^25 Shapes would be placed; the Shape budget stops it.
        let err = vrml::import(doubling(24, SHAPE).as_bytes(), "double24.wrl").unwrap_err();
        assert!(matches!(err.kind, ImportErrorKind::Unsupported(_)), "{err}");
        assert!(err.to_string().contains("Shapes"), "{err}");
        // Empty Groups doubled: no Shape at all, the node budget stops the walk.
        let err = vrml::import(doubling(30, "Group {}").as_bytes(), "groups.wrl").unwrap_err();
        assert!(err.to_string().contains("nodes"), "{err}");
    }
}

/// `solid` (VRML97's default TRUE) is kept on the mesh, for IndexedFaceSet
/// and X3D's triangle sets alike.
#[test]
fn solid_is_kept_and_defaults_to_true() {
    let text = "#VRML V2.0 utf8\n\
        DEF Open Shape { geometry IndexedFaceSet { solid FALSE\n coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } }\n\
        DEF Closed Shape { geometry IndexedFaceSet {\n coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } }\n\
        DEF Tris Shape { geometry IndexedTriangleSet { solid FALSE index [0 1 2]\n coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } } }\n";
    let m = vrml::import(text.as_bytes(), "solid.wrl").unwrap();
    let solid: Vec<(&str, bool)> = m
        .meshes
        .iter()
        .map(|m| (m.name.as_str(), m.solid))
        .collect();
    assert_eq!(solid, [("Open", false), ("Closed", true), ("Tris", false)]);
    // Through the face model file and back: unchanged.
    let back = fat::format::read(fat::format::write(&m).unwrap(), "solid.wrl").unwrap();
    let kept: Vec<bool> = back.meshes.iter().map(|m| m.solid).collect();
    assert_eq!(kept, [false, true, false]);
}
