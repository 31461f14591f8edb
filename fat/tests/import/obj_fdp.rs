//! OBJ meshes (through tobj) and the visage text FDP, on fixtures written here.

use fat::import::ImportErrorKind;
use fat::import::obj::{self, parse_obj, parse_obj_mesh};
use fat::import::visage_fdp::{self, parse_visage_fdp};
use fat::{FeaturePoint, FeaturePointBinding};
use glam::Vec3;
use proptest::prelude::*;

use crate::corpus::fixture;

fn mtl() -> Vec<u8> {
    fixture("face-small.mtl")
}

#[test]
fn obj_with_visage_fdp_binds_the_feature_points_and_gives_fapu() {
    let (o, m, f) = (fixture("face-small.obj"), mtl(), fixture("face-small.fdp"));
    let model = visage_fdp::import_obj(
        &[("face-small.obj", &o)],
        &[("face-small.mtl", &m)],
        &f,
        "face-small.fdp",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    model.validate().unwrap();
    assert_eq!(model.meshes.len(), 1);
    let mesh = &model.meshes[0];
    assert_eq!((mesh.positions.len(), mesh.triangles.len()), (16, 16));
    assert_eq!((mesh.tex_coords.len(), mesh.tex_triangles.len()), (16, 16));
    assert_eq!(mesh.material.texture.as_deref(), Some("face-small.png"));
    assert_eq!(mesh.material.diffuse, [0.9, 0.7, 0.6]);
    assert_eq!(model.fdp.points.len(), 14);
    assert_eq!(
        model.fdp.points[&FeaturePoint::new(9, 3)],
        FeaturePointBinding::Vertex {
            mesh: 0,
            vertex: 15
        }
    );
    assert_eq!(
        model.fdp.points[&FeaturePoint::new(7, 1)],
        FeaturePointBinding::Position(Vec3::new(0.0, -0.6, -0.4))
    );
    assert!(!model.metadata.contains_key("fdp.position_mismatches"));
    // FAPU from the FDP: IRISD0 = 3.1.y - 3.3.y, ES0 = 3.5.x - 3.6.x,
    // ENS0 = 3.5.y - 9.15.y, MNS0 = 9.15.y - 2.2.y, MW0 = 8.3.x - 8.4.x.
    let f = model.fapu().unwrap();
    let close = |a: f32, b: f32| (a - b).abs() < 1e-6;
    assert!(
        close(f.irisd0, 0.08) && close(f.es0, 0.6) && close(f.ens0, 0.41),
        "{f:?}"
    );
    assert!(close(f.mns0, 0.19) && close(f.mw0, 0.5), "{f:?}");
}

#[test]
fn obj_without_its_mtl_keeps_the_default_material_and_says_so() {
    let o = fixture("face-small.obj");
    let model = obj::import(&o, "face-small.obj", &[]).unwrap();
    assert_eq!(model.meshes[0].material, fat::Material::default());
    assert_eq!(model.metadata["obj.missing_mtl"], "face-small.mtl");
}

#[test]
fn an_obj_face_wound_against_its_neighbours_is_flipped_and_noted() {
    // Three faces of a strip in the z = 0 plane; the middle one runs the
    // other way, so its two shared edges are traversed twice the same way.
    let text = "o strip\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\n\
                vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 1 0.5\n\
                f 1/1 2/2 3/3\nf 2/2 3/3 4/4\nf 2/2 5/5 4/4\n";
    let model = obj::import(text.as_bytes(), "strip.obj", &[]).unwrap();
    let mesh = &model.meshes[0];
    assert_eq!(mesh.triangles, [[0, 1, 2], [1, 3, 2], [1, 4, 3]]);
    assert_eq!(mesh.tex_triangles, [[0, 1, 2], [1, 3, 2], [1, 4, 3]]);
    assert_eq!(
        model.metadata["winding"],
        "mesh `strip`: 1 of 3 triangles flipped; wound against their neighbours (counted \
         from 0): 1; shared edges that both their triangles traversed the same way: 2"
    );
    // The raw layer keeps the file's order.
    let scene = parse_obj(text.as_bytes(), "strip.obj", &[]).unwrap();
    assert_eq!(scene.meshes[0].triangles[1], [1, 2, 3]);
    // The fixture face is consistent: nothing to note.
    let face = obj::import(&fixture("face-small.obj"), "face-small.obj", &[]).unwrap();
    assert!(!face.metadata.contains_key("winding"));
}

#[test]
fn objects_become_meshes_named_after_them() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\n\
                o left_eye\nf 4 5 6\no skin\nf 1 2 3\ng skin\nf 3 2 1\n";
    let scene = parse_obj(text.as_bytes(), "two.obj", &[]).unwrap();
    let names: Vec<&str> = scene.meshes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["left_eye", "skin", "skin#2"]);
    assert_eq!(scene.obj_vertices[0], [3, 4, 5]);
    assert_eq!(scene.meshes[0].positions[0], Vec3::new(5.0, 0.0, 0.0));
    assert_eq!(scene.find_vertex(4), Some((0, 1)));
    // One mesh keeps the OBJ's own numbering.
    let (mesh, _) = parse_obj_mesh(text.as_bytes(), "two.obj", &[], "all").unwrap();
    assert_eq!(mesh.positions.len(), 6);
    assert_eq!(mesh.triangles, [[3, 4, 5], [0, 1, 2], [2, 1, 0]]);
}

#[test]
fn malformed_obj_and_fdp_name_file_line_and_column() {
    let e = obj::import(&fixture("bad-index.obj"), "bad-index.obj", &[]).unwrap_err();
    assert_eq!((e.line(), e.column()), (Some(6), Some(7)), "{e}");
    assert!(e.to_string().starts_with("bad-index.obj:6:7:"), "{e}");
    assert!(matches!(
        e.kind,
        ImportErrorKind::IndexOutOfRange {
            index: 4,
            count: 3,
            ..
        }
    ));

    let (o, f) = (fixture("face-small.obj"), fixture("bad-binding.fdp"));
    let e =
        visage_fdp::import_obj(&[("face-small.obj", &o)], &[], &f, "bad-binding.fdp").unwrap_err();
    assert_eq!(e.line(), Some(3), "{e}");
    assert!(
        e.to_string()
            .contains("2.2 is bound to 0.16, but mesh 0 has 16 vertices"),
        "{e}"
    );

    let e = visage_fdp::import_obj(
        &[("face-small.obj", &o)],
        &[],
        &f.replace_first(b"0.16", b"1.1"),
        "b.fdp",
    )
    .unwrap_err();
    assert!(e.to_string().contains("there are 1 meshes"), "{e}");

    // A material library that is passed but broken is an error of the OBJ.
    let e = obj::import(
        &o,
        "face-small.obj",
        &[("face-small.mtl", b"newmtl skin\nKd 0.9 x 0.6\n")],
    )
    .unwrap_err();
    assert!(e.to_string().contains("material"), "{e}");
}

trait ReplaceFirst {
    fn replace_first(&self, from: &[u8], to: &[u8]) -> Vec<u8>;
}

impl ReplaceFirst for Vec<u8> {
    fn replace_first(&self, from: &[u8], to: &[u8]) -> Vec<u8> {
        let at = self
            .windows(from.len())
            .position(|w| w == from)
            .expect("present");
        [&self[..at], to, &self[at + from.len()..]].concat()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any prefix of the OBJ or the FDP fails cleanly or imports; never a panic.
    #[test]
    fn truncated_obj_and_fdp_fail_cleanly(cut_obj in 0usize..2000, cut_fdp in 0usize..1000) {
        let (o, m, f) = (fixture("face-small.obj"), mtl(), fixture("face-small.fdp"));
        let o = &o[..cut_obj % (o.len() + 1)];
        let f = &f[..cut_fdp % (f.len() + 1)];
        let lines = |b: &[u8]| b.iter().filter(|&&c| c == b'\n').count() + 1;
        match parse_obj(o, "cut.obj", &[("face-small.mtl", &m)]) {
            Ok(s) => prop_assert!(s.meshes.iter().all(|m| !m.triangles.is_empty())),
            Err(e) => prop_assert!(e.line().is_none_or(|l| l <= lines(o)), "{}", e),
        }
        if let Err(e) = parse_visage_fdp(f, "cut.fdp") {
            prop_assert!(e.line().is_some_and(|l| l <= lines(f)), "{}", e);
        }
        let _ = visage_fdp::import_obj(&[("cut.obj", o)], &[], f, "cut.fdp");
    }

    /// Junk spliced into the OBJ never panics the importer.
    #[test]
    fn corrupted_obj_never_panics(at in 0usize..2000, junk in proptest::collection::vec(any::<u8>(), 1..8)) {
        let mut o = fixture("face-small.obj");
        let at = at % o.len();
        o.splice(at..at, junk);
        let _ = obj::import(&o, "junk.obj", &[]);
    }
}
