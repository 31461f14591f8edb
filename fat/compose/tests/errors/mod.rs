//! Every error names the file it is about.

use fat::{FaceModel, Mesh};
use fat_compose::{ComposeError, Options, Target, compose, manifest, names, read_shape};
use glam::Vec3;

fn quad() -> FaceModel {
    FaceModel {
        meshes: vec![Mesh {
            name: "skin".into(),
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            ..Mesh::default()
        }],
        ..FaceModel::default()
    }
}

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

fn attempt(file: &str, obj: &str) -> ComposeError {
    let spec = match names::target_from_file_name(file) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let shape = match read_shape(obj.as_bytes(), file) {
        Ok(s) => s,
        Err(e) => return e,
    };
    compose(&quad(), &[Target { spec, shape }], &Options::default())
        .expect_err("the compositor should refuse this")
}

fn assert_names(err: &ComposeError, file: &str, says: &str) {
    let text = err.to_string();
    assert!(text.starts_with(&format!("{file}: ")), "{text}");
    assert!(text.contains(says), "{text}");
}

#[test]
fn a_target_with_other_faces_is_a_topology_mismatch_naming_the_file() {
    let e = attempt("open_jaw.obj", &format!("{QUAD}f 1 2 3\nf 1 2 4\n"));
    assert!(matches!(e, ComposeError::TopologyMismatch { .. }), "{e:?}");
    assert_names(
        &e,
        "open_jaw.obj",
        "triangle 1 joins vertices [0, 1, 3], the neutral face's joins [0, 2, 3]",
    );
    let e = attempt("open_jaw.obj", &format!("{QUAD}f 1 2 3 4\nf 1 2 3\n"));
    assert_names(&e, "open_jaw.obj", "3 triangles, the neutral face's has 2");
}

#[test]
fn a_target_with_another_vertex_count_says_both_counts() {
    let e = attempt("joy.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
    assert!(
        matches!(e, ComposeError::VertexCountMismatch { .. }),
        "{e:?}"
    );
    assert_names(
        &e,
        "joy.obj",
        "mesh 0 (`skin`) has 3 vertices, the neutral face's has 4",
    );
    let e = attempt(
        "joy.obj",
        &format!("{QUAD}f 1 2 3\nf 1 3 4\no more\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf 5 6 7\n"),
    );
    assert!(matches!(e, ComposeError::MeshCountMismatch { .. }), "{e:?}");
    assert_names(&e, "joy.obj", "2 meshes, the neutral face has 1");
}

#[test]
fn a_target_that_moves_nothing_is_refused() {
    let e = attempt("viseme_aa.obj", &format!("{QUAD}f 1 2 3\nf 1 3 4\n"));
    assert!(matches!(e, ComposeError::MovesNothing { .. }), "{e:?}");
    assert_names(&e, "viseme_aa.obj", "the target moves nothing");
    // Below epsilon (1e-4 of the face's size 1.414) is nothing too.
    let e = attempt(
        "viseme_aa.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0.0001\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
    );
    assert!(matches!(e, ComposeError::MovesNothing { .. }), "{e:?}");
}

#[test]
fn an_unknown_target_name_suggests_the_nearest_names() {
    let e = attempt("open_jow@512.obj", "");
    assert!(matches!(e, ComposeError::UnknownTarget { .. }), "{e:?}");
    assert_names(
        &e,
        "open_jow@512.obj",
        "`open_jow` is not a target: did you mean open_jaw?",
    );
    let e = attempt("viseme_ahh.obj", "");
    assert!(
        e.to_string().contains("did you mean") && e.to_string().contains("viseme_aa"),
        "{e}"
    );
    let e = attempt("happy.obj", "");
    assert_names(&e, "happy.obj", "expected a low-level FAP name");
    let e = attempt("raise_l_cornerlip_x.obj", "");
    assert_names(
        &e,
        "raise_l_cornerlip_x.obj",
        "did you mean raise_l_cornerlip",
    );
    let e = attempt("viseme.obj", "");
    assert_names(&e, "viseme.obj", "FAP 1 (viseme) is not one target");
    let e = attempt("viseme_sil.obj", "");
    assert_names(&e, "viseme_sil.obj", "viseme_sil is the neutral face");
}

#[test]
fn a_value_of_zero_or_of_the_wrong_sign_is_refused() {
    let e = attempt("open_jaw@0.obj", "");
    assert!(matches!(e, ComposeError::BadTargetValue { .. }), "{e:?}");
    assert_names(&e, "open_jaw@0.obj", "open_jaw at 0: 0 is the neutral face");
    let e = attempt("open_jaw@-100.obj", "");
    assert_names(
        &e,
        "open_jaw@-100.obj",
        "open_jaw at -100: the FAP is unidirectional",
    );
    let e = attempt("open_jaw@0.0001.obj", "");
    assert_names(&e, "open_jaw@0.0001.obj", "too close to 0");
    let e = attempt("joy@70.obj", "");
    assert_names(&e, "joy@70.obj", "in 0 ..= 63");
    let e = attempt("open_jaw@wide.obj", "");
    assert!(matches!(e, ComposeError::BadValue { .. }), "{e:?}");
    assert_names(&e, "open_jaw@wide.obj", "`wide` is not a FAP value");
    // A bidirectional FAP takes negative values.
    assert!(names::target_from_file_name("raise_l_cornerlip@-200.obj").is_ok());
}

#[test]
fn two_files_showing_the_same_value_are_refused() {
    let moved = "v 0 0 0\nv 1 0 0\nv 1 1 0.5\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    let t = |file: &str| Target {
        spec: names::target_from_file_name(file).unwrap(),
        shape: read_shape(moved.as_bytes(), file).unwrap(),
    };
    let mut second = t("b/open_jaw@512.obj");
    second.spec = names::target_from_file_name("open_jaw@512").unwrap();
    let e = compose(
        &quad(),
        &[t("a/open_jaw@512.obj"), second],
        &Options::default(),
    )
    .unwrap_err();
    assert!(matches!(e, ComposeError::DuplicateValue { .. }), "{e:?}");
    assert_names(
        &e,
        "b/open_jaw@512.obj",
        "as a/open_jaw@512.obj does already",
    );
}

#[test]
fn a_malformed_target_file_keeps_the_importers_file_line_and_column() {
    let e = attempt("open_jaw.obj", "v 0 0\n");
    assert!(matches!(e, ComposeError::Import(_)), "{e:?}");
    assert!(e.to_string().starts_with("open_jaw.obj:1:"), "{e}");
    let e = attempt(
        "open_jaw.wrl",
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0] } coordIndex [0 1 2] } }\n",
    );
    assert!(e.to_string().starts_with("open_jaw.wrl:2:"), "{e}");
    let e = read_shape(b"ply", "open_jaw.ply").unwrap_err();
    assert!(matches!(e, ComposeError::UnknownFormat { .. }), "{e:?}");
    assert_names(&e, "open_jaw.ply", "a .obj or a .wrl");
}

#[test]
fn manifest_errors_name_the_manifest_and_the_entry() {
    let e = manifest::parse("[targets]\n\"a.obj\" = \"open_jow\"\n", "face.toml").unwrap_err();
    assert_names(&e, "face.toml: entry \"a.obj\"", "did you mean open_jaw?");
    let e = manifest::parse(
        "[targets]\n\"a.obj\" = { target = \"open_jaw\", value = -5 }\n",
        "face.toml",
    )
    .unwrap_err();
    assert_names(&e, "face.toml: entry \"a.obj\"", "unidirectional");
    let e = manifest::parse(
        "[targets]\n\"a.obj\" = { target = \"joy\", weight = 5 }\n",
        "face.toml",
    )
    .unwrap_err();
    assert!(matches!(e, ComposeError::Manifest { .. }), "{e:?}");
    assert_names(&e, "face.toml", "");
    let e = manifest::parse("[targets\n", "face.toml").unwrap_err();
    assert!(e.to_string().starts_with("face.toml: "), "{e}");
    assert!(e.to_string().contains("line 1"), "{e}");
    let m = manifest::parse(
        "[targets]\n\"x/jaw.obj\" = \"open_jaw@300\"\n\"smile.obj\" = { target = \"joy\" }\n",
        "face.toml",
    )
    .unwrap();
    assert_eq!(m.get("x/jaw.obj").unwrap().spec.value, 300.0);
    assert_eq!(m.get("smile.obj").unwrap().spec.value, 63.0);
}

#[test]
fn corrupted_target_files_never_panic() {
    // A valid target, then bytes overwritten, inserted and cut at random:
    // every outcome is a face or a typed error.
    let good_obj = "v 0 0 0\nv 1 0 0\nv 1 1 0.5\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    let good_wrl = "#VRML V2.0 utf8\nDEF skin Transform { rotation 0 1 0 0.1 children [ Shape { geometry IndexedFaceSet {\n  coord Coordinate { point [0 0 0, 1 0 0, 1 1 0.5, 0 1 0] } coordIndex [0 1 2 -1 0 2 3 -1] } } ] }\n";
    let mut rng = facekit_test_support::Lcg(0x5eed_c0de);
    let alphabet = b"0123456789 -.e/\nfvo#[]{},DEFUSE";
    let (mut ok, mut refused) = (0, 0);
    for round in 0..600 {
        let (file, text) = if round % 2 == 0 {
            ("open_jaw@300.obj", good_obj)
        } else {
            ("raise_l_cornerlip@-50.wrl", good_wrl)
        };
        let mut bytes = text.as_bytes().to_vec();
        for _ in 0..1 + rng.next_u31() % 4 {
            let at = rng.next_u31() as usize % bytes.len().max(1);
            let c = alphabet[rng.next_u31() as usize % alphabet.len()];
            match rng.next_u31() % 3 {
                0 => bytes[at] = c,
                1 => bytes.insert(at, c),
                _ => {
                    bytes.remove(at);
                }
            }
        }
        let spec = names::target_from_file_name(file).unwrap();
        let outcome = read_shape(&bytes, file)
            .and_then(|shape| compose(&quad(), &[Target { spec, shape }], &Options::default()));
        match outcome {
            Ok(c) => {
                c.model.validate().unwrap();
                ok += 1;
            }
            Err(e) => {
                assert!(e.to_string().starts_with(file), "{e}");
                refused += 1;
            }
        }
    }
    assert!(ok > 0 && refused > 0, "{ok} composed, {refused} refused");
}
