//! fat-cloning's integration tests: identity and linearity (proptest), the
//! accuracy on a remeshed, stretched copy, errors, the corpus faces, and
//! suggested feature points.

use fat::{FaceAnimationTable, FaceModel, FatTarget, FeaturePoint, MeshTable};
use fat_cloning::{CloneError, clone_face, measure};
use glam::Vec3;
use proptest::prelude::*;

fn demo() -> FaceModel {
    facekit_demo::face()
}

/// The demo face with one random low-level table on the skin and lips.
fn with_table(base: &FaceModel, moves: &[(usize, u32, Vec3)]) -> FaceModel {
    let mut face = base.clone();
    face.fats.clear();
    let mut per_mesh: std::collections::BTreeMap<usize, Vec<(u32, Vec3)>> = Default::default();
    for &(m, v, d) in moves {
        let n = face.meshes[m].positions.len() as u32;
        per_mesh.entry(m).or_default().push((v % n, d));
    }
    let mut meshes = Vec::new();
    for (mesh, mut list) in per_mesh {
        list.sort_by_key(|x| x.0);
        list.dedup_by_key(|x| x.0);
        let vertices: Vec<u32> = list.iter().map(|x| x.0).collect();
        let mut displacements = vec![Vec3::ZERO; vertices.len()];
        displacements.extend(list.iter().map(|x| x.1));
        meshes.push(MeshTable {
            mesh,
            borders: vec![0.0, 1000.0],
            vertices,
            displacements,
        });
    }
    face.fats.push(FaceAnimationTable {
        target: FatTarget::LowLevel(3),
        meshes,
        transforms: vec![],
    });
    face.validate().unwrap();
    face
}

fn table_at(model: &FaceModel, value: f32) -> Vec<Vec<Vec3>> {
    let mut out: Vec<Vec<Vec3>> = model
        .meshes
        .iter()
        .map(|m| vec![Vec3::ZERO; m.positions.len()])
        .collect();
    for fat in &model.fats {
        for t in &fat.meshes {
            t.accumulate(value, 1.0, &mut out[t.mesh]);
        }
    }
    out
}

fn skin_meshes(face: &FaceModel) -> Vec<usize> {
    ["Skin", "Lips"]
        .iter()
        .map(|n| face.meshes.iter().position(|m| m.name == *n).unwrap())
        .collect()
}

fn moves() -> impl Strategy<Value = Vec<(usize, u32, Vec3)>> {
    prop::collection::vec(
        (
            0usize..2,
            any::<u32>(),
            (-0.05f32..0.05, -0.05f32..0.05, -0.05f32..0.05)
                .prop_map(|(x, y, z)| Vec3::new(x, y, z)),
        ),
        1..40,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// A face cloned onto itself gets its own tables back: every vertex
    /// within 1% of the largest displacement (0.05; the lip line's own
    /// points, between the lips, lend a neighbour's motion to a few
    /// vertices next to them).
    #[test]
    fn cloning_a_face_onto_itself_is_the_identity(mv in moves()) {
        let base = demo();
        let skin = skin_meshes(&base);
        let mv: Vec<_> = mv.into_iter().map(|(k, v, d)| (skin[k], v, d)).collect();
        let face = with_table(&base, &mv);
        let cloned = clone_face(&face, &face).unwrap().model;
        let (want, got) = (table_at(&face, 700.0), table_at(&cloned, 700.0));
        for (m, (w, g)) in want.iter().zip(&got).enumerate() {
            for (v, (a, b)) in w.iter().zip(g).enumerate() {
                prop_assert!((*a - *b).length() < 5e-4, "mesh {m} vertex {v}: {a} -> {b}");
            }
        }
    }

    /// The cloned motion is linear in the source's displacement:
    /// clone(a·D1 + b·D2) = a·clone(D1) + b·clone(D2), on a stretched target.
    #[test]
    fn motion_is_linear_in_the_source_displacement(
        m1 in moves(), m2 in moves(), a in -2.0f32..2.0, b in -2.0f32..2.0
    ) {
        let base = demo();
        let skin = skin_meshes(&base);
        let fix = |mv: Vec<(usize, u32, Vec3)>| -> Vec<_> {
            mv.into_iter().map(|(k, v, d)| (skin[k], v, d)).collect()
        };
        let (m1, m2) = (fix(m1), fix(m2));
        // Both fields over the same vertices (zeros where one does not move).
        let mut all: Vec<(usize, u32, Vec3, Vec3)> = Vec::new();
        for &(m, v, d) in &m1 {
            all.push((m, v, d, Vec3::ZERO));
        }
        for &(m, v, d) in &m2 {
            all.push((m, v, Vec3::ZERO, d));
        }
        let f1 = with_table(&base, &all.iter().map(|x| (x.0, x.1, x.2)).collect::<Vec<_>>());
        let f2 = with_table(&base, &all.iter().map(|x| (x.0, x.1, x.3)).collect::<Vec<_>>());
        let mix = with_table(
            &base,
            &all.iter().map(|x| (x.0, x.1, x.2 * a + x.3 * b)).collect::<Vec<_>>(),
        );
        let mut target = base.clone();
        target.fats.clear();
        measure::stretch(&mut target, Vec3::new(1.2, 0.9, 1.1));
        let c = |f: &FaceModel| table_at(&clone_face(f, &target).unwrap().model, 1000.0);
        let (c1, c2, cm) = (c(&f1), c(&f2), c(&mix));
        for m in 0..cm.len() {
            for v in 0..cm[m].len() {
                let want = c1[m][v] * a + c2[m][v] * b;
                prop_assert!(
                    (cm[m][v] - want).length() < 1e-4,
                    "mesh {m} vertex {v}: {} vs {want}", cm[m][v]
                );
            }
        }
    }
}

/// The demo face onto a subdivided, rescaled and non-uniformly stretched
/// copy of itself reproduces its own tables: for every FAT, the mean error
/// and the worst vertex within 2% of the local FAPU (the bound;
/// measured: under 0.01%, `cargo run --release -p fat-cloning --example
/// accuracy` prints the table).
#[test]
fn a_remeshed_stretched_copy_gets_its_own_targets_back() {
    let source = demo();
    let factor = Vec3::new(1.3, 0.8, 1.1) * 2.5;
    let (target, origins) = measure::remeshed_copy(&source, factor);
    let cloned = clone_face(&source, &target).unwrap();
    let rows = measure::accuracy(&source, &cloned.model, &origins, factor).unwrap();
    assert!(rows.len() >= 80, "{} FATs compared", rows.len());
    for r in &rows {
        assert!(
            r.mean < 0.02 && r.worst < 0.02,
            "{:?}: mean error {:.4}, worst {:.4} (at mesh {} vertex {}) of the local FAPU",
            r.target,
            r.mean,
            r.worst,
            r.worst_at.0,
            r.worst_at.1
        );
    }
}

/// The same bound on a copy remeshed twice (every triangle split into 16)
/// and stretched the other way, of a face with one table that moves the
/// lips apart across their contact line, the lids and the chin: the places
/// where the cylindrical projection folds.
#[test]
fn a_twice_remeshed_copy_keeps_every_vertex_within_two_percent() {
    let base = demo();
    let moved: Vec<(usize, u32, Vec3)> = skin_meshes(&base)
        .into_iter()
        .flat_map(|m| {
            let mesh = &base.meshes[m];
            (0..mesh.positions.len() as u32).filter_map(move |v| {
                let p = mesh.positions[v as usize];
                // A smooth field that opens the mouth: up above the lip
                // line, down below it, fading with the distance.
                let lip = -0.48f32;
                let fall = (-(p.x * p.x + (p.y - lip) * (p.y - lip)) / 0.05).exp();
                (fall > 1e-3).then(|| {
                    let dir = if p.y >= lip { 1.0 } else { -1.0 };
                    (m, v, Vec3::new(0.02 * p.x, 0.05 * dir, 0.01) * fall)
                })
            })
        })
        .collect();
    let face = with_table(&base, &moved);
    let (once, o1) = measure::subdivide(&face);
    let mut with_fats = once.clone();
    with_fats.fats.clear();
    let (twice, o2) = measure::subdivide(&with_fats);
    // The origins of the second copy in the original's vertices (a kept
    // vertex counted twice, so that every inner origin weighs a half):
    // points inside the original's triangles, not only on their edges.
    let origins: Vec<Vec<measure::Origin>> = o2
        .iter()
        .zip(&o1)
        .map(|(outer, inner)| {
            outer
                .iter()
                .map(|o| {
                    o.iter()
                        .flat_map(|&i| {
                            let first = &inner[i as usize];
                            [first[0], *first.last().unwrap()]
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let factor = Vec3::new(0.7, 1.6, 0.9);
    let mut target = twice;
    measure::stretch(&mut target, factor);
    let cloned = clone_face(&face, &target).unwrap();
    let rows = measure::accuracy(&face, &cloned.model, &origins, factor).unwrap();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert!(r.vertices > 1000, "{} vertices compared", r.vertices);
    assert!(
        r.largest_motion > 0.05,
        "the table moves {}",
        r.largest_motion
    );
    assert!(
        r.mean < 0.02 && r.worst < 0.02,
        "mean {:.4}, worst {:.4} at mesh {} vertex {}",
        r.mean,
        r.worst,
        r.worst_at.0,
        r.worst_at.1
    );
}

#[test]
fn a_target_without_feature_points_is_told_which_it_lacks() {
    let source = demo();
    let mut target = demo();
    target
        .fdp
        .points
        .retain(|p, _| p.group != 9 && *p != FeaturePoint::new(8, 3));
    match clone_face(&source, &target).unwrap_err() {
        CloneError::MissingFeaturePoints { which, missing, .. } => {
            assert_eq!(which, fat_cloning::Which::Target);
            assert_eq!(
                missing,
                [
                    FeaturePoint::new(8, 3),
                    FeaturePoint::new(9, 3),
                    FeaturePoint::new(9, 15)
                ]
            );
        }
        e => panic!("{e}"),
    }
    let mut bare = demo();
    bare.fdp.points.clear();
    let e = clone_face(&source, &bare).unwrap_err();
    assert!(
        e.to_string()
            .contains("3.1, 3.3, 3.5, 3.6, 8.3, 8.4, 9.3, 9.15"),
        "{e}"
    );
}

#[test]
fn the_result_keeps_the_target_geometry_and_carries_the_eye_and_jaw_transforms() {
    let source = demo();
    let mut target = demo();
    target.fats.clear();
    measure::stretch(&mut target, Vec3::splat(0.5));
    let cloned = clone_face(&source, &target).unwrap();
    assert_eq!(cloned.model.meshes, target.meshes);
    assert_eq!(cloned.model.fdp, target.fdp);
    assert!(cloned.report.transform_tables > 0, "{:?}", cloned.report);
    // Transform tables of the source's FATs land on the same roles.
    for (s, t) in source.fats.iter().zip(&cloned.model.fats) {
        assert_eq!(s.target, t.target);
        for (a, b) in s.transforms.iter().zip(&t.transforms) {
            assert_eq!(
                source.transforms[a.transform].role,
                target.transforms[b.transform].role
            );
            assert_eq!(a.rotations, b.rotations);
        }
    }
}

/// CANDIDE-3 (the corpus) and the demo face cloned onto each other: every
/// table of the source arrives and validates, and open_jaw opens the
/// target's mouth (the chin goes down, the upper lip stays less).
#[test]
fn candide3_and_the_demo_face_clone_onto_each_other() {
    use facekit_test_support::corpus;
    let Some(root) = corpus::root("candide3_and_the_demo_face_clone_onto_each_other") else {
        return;
    };
    let bytes = corpus::read(&root, "faces/candide3/candide3-v3.1.6.wfm");
    let candide = fat::import::candide3::import(&bytes, "candide3-v3.1.6.wfm").unwrap();
    let demo = demo();
    for (s, t) in [(&candide, &demo), (&demo, &candide)] {
        let cloned = clone_face(s, t).unwrap();
        cloned.model.validate().unwrap();
        let opens = |m: &FaceModel| {
            let d = table_at(m, 512.0);
            let at = |g, i| match m.fdp.points[&FeaturePoint::new(g, i)] {
                fat::FeaturePointBinding::Vertex { mesh, vertex } => d[mesh][vertex as usize],
                fat::FeaturePointBinding::Position(_) => Vec3::ZERO,
            };
            // The chin (2.1) or the lower lip (2.3): CANDIDE-3's open_jaw
            // moves its chin, the demo's the whole lower face.
            (at(2, 3).y.min(at(2, 1).y), at(2, 2).y)
        };
        let mut only_jaw = cloned.model.clone();
        only_jaw.fats.retain(|f| f.target == FatTarget::LowLevel(3));
        let (lower, upper) = opens(&only_jaw);
        let mns = t.fapu().unwrap().mns0;
        assert!(
            lower < -0.1 * mns,
            "{} -> {}: the lower lip moves {lower}",
            s.name,
            t.name
        );
        assert!(
            upper.abs() < 0.5 * lower.abs(),
            "{} -> {}: the upper lip moves {upper}",
            s.name,
            t.name
        );
    }
}

/// On the demo face, the suggested points land near the ones the face was
/// built with.
#[test]
fn suggested_points_land_near_the_demo_faces_own() {
    let face = demo();
    let s = fat_cloning::suggest_fdp(&face).unwrap();
    let es = face.fapu().unwrap().es0;
    let mut suggested = face.clone();
    suggested.fdp = s.fdp.clone();
    for fp in ["9.3", "8.3", "8.4", "3.5", "3.6", "2.2", "9.15"] {
        let fp: FeaturePoint = fp.parse().unwrap();
        let want = face.feature_point_position(fp).unwrap().unwrap();
        let got = suggested.feature_point_position(fp).unwrap().unwrap();
        assert!(
            (want - got).length() < 0.25 * es,
            "{fp}: suggested {got}, built {want} ({})",
            s.how[&fp]
        );
    }
    // And they are enough to clone onto.
    let mut target = face.clone();
    target.fdp = s.fdp;
    clone_face(&face, &target).unwrap();
}

/// The grid's poses (`facekit clone --grid`): joy, surprise, anger, aa, O,
/// FF, each with the demo's low-level recipe for a face without its table.
fn grid_poses() -> Vec<(FatTarget, &'static [(usize, f32)])> {
    [
        FatTarget::Expression(1),
        FatTarget::Expression(6),
        FatTarget::Expression(3),
        FatTarget::Viseme(10),
        FatTarget::Viseme(13),
        FatTarget::Viseme(2),
    ]
    .into_iter()
    .map(|p| {
        let recipe = match p {
            FatTarget::Expression(n) => facekit_demo::EXPRESSION_FAPS[usize::from(n) - 1],
            FatTarget::Viseme(n) => facekit_demo::VISEME_FAPS[usize::from(n) - 1],
            FatTarget::LowLevel(_) => &[],
        };
        (p, recipe)
    })
    .collect()
}

/// CANDIDE-3 and MorphFaces (its suggested feature points) cloned onto the
/// demo face do not tear it: for each pose of the cloning grid, 99.9% of
/// the skin's edges have a displacement gradient (`measure::discontinuity`)
/// under 3 and none over 16 (measured: 1.97 and 4.61 at worst; 2.66 and 12.8
/// before the smoothing of a coarse source). Before the projection's axis went behind the
/// chin and the neck and the sheets seen edge-on were left out of the
/// source's triangulation, CANDIDE-3's aa had an edge at 92 and
/// MorphFaces's joy one at 132 and 99.9% under 4.9 (docs/cloning.md).
#[test]
fn corpus_faces_cloned_onto_the_demo_face_do_not_tear() {
    use facekit_test_support::corpus;
    let Some(root) = corpus::root("corpus_faces_cloned_onto_the_demo_face_do_not_tear") else {
        return;
    };
    let bytes = corpus::read(&root, "faces/candide3/candide3-v3.1.6.wfm");
    let candide = fat::import::candide3::import(&bytes, "candide3-v3.1.6.wfm").unwrap();
    let files = corpus::named_files(&root, "faces/wildmagic-morphfaces", ".txt");
    let refs: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (n.as_str(), &b[..])).collect();
    let mut morph = fat::import::morphfaces::import(&refs).unwrap().model;
    morph.fdp = fat_cloning::suggest_fdp(&morph).unwrap().fdp;
    let demo = demo();
    for source in [&candide, &morph] {
        let cloned = clone_face(source, &demo).unwrap().model;
        let layers = fat_cloning::mesh_layers(&cloned);
        let skin = |m: usize| layers[m] == fat_cloning::Layer::Skin;
        let mut moved = 0;
        for (pose, recipe) in grid_poses() {
            let d = measure::pose_displacements(&cloned, pose, recipe);
            let r = measure::discontinuity(&cloned, &d, &skin);
            if r.worst > 0.0 {
                moved += 1;
            }
            let e = r.top.first().map(|e| (&cloned.meshes[e.mesh].name, e.edge));
            assert!(
                r.p999 < 3.0 && r.worst < 16.0,
                "{} -> demo, {pose:?}: 99.9% of {} edges under {:.3}, worst {:.3} at {e:?}",
                source.name,
                r.edges,
                r.p999,
                r.worst
            );
        }
        assert!(
            moved >= 4,
            "{}: {moved} poses move the demo face",
            source.name
        );
    }
}

/// CANDIDE-3 (113 vertices) cloned onto the demo face (18,580): the motion,
/// linear inside each of the mask's large triangles, used to bend along
/// their edges, and the demo's fine surface showed the bends as straight
/// creases (from the mouth corners down to the chin for aa and O, across
/// the forehead for surprise and anger). Smoothed over the demo's mesh, the
/// change of the displacement gradient across an edge
/// (`measure::creases`) that 99% of the skin's edges stay under is below
/// 0.42 for aa and 0.7 for every grid pose (measured: aa 0.36, all
/// 0.11-0.62, surprise the highest; without the smoothing aa 0.55, all
/// 0.16-1.20, surprise 1.20; the demo's own tables 0.07-0.45), while the
/// feature points keep their motion exactly and the lips, whose copies
/// share the mouth line, open exactly as without the smoothing: it never
/// crosses the opening.
#[test]
fn a_coarse_source_cloned_onto_a_dense_face_does_not_crease_it() {
    use facekit_test_support::corpus;
    let Some(root) = corpus::root("a_coarse_source_cloned_onto_a_dense_face_does_not_crease_it")
    else {
        return;
    };
    let bytes = corpus::read(&root, "faces/candide3/candide3-v3.1.6.wfm");
    let candide = fat::import::candide3::import(&bytes, "candide3-v3.1.6.wfm").unwrap();
    let demo = demo();
    let smoothed = clone_face(&candide, &demo).unwrap().model;
    let options = fat_cloning::CloneOptions {
        smooth_coarse_source: false,
        ..Default::default()
    };
    let raw = fat_cloning::clone_face_with(&candide, &demo, &options)
        .unwrap()
        .model;
    let layers = fat_cloning::mesh_layers(&smoothed);
    let skin = |m: usize| layers[m] == fat_cloning::Layer::Skin;
    // The demo's mouth line: Lips vertices at one position, an upper and a
    // lower copy.
    let lips = demo.meshes.iter().position(|m| m.name == "Lips").unwrap();
    let mut at: std::collections::HashMap<[u32; 3], Vec<usize>> = Default::default();
    for (v, p) in demo.meshes[lips].positions.iter().enumerate() {
        at.entry(p.to_array().map(f32::to_bits))
            .or_default()
            .push(v);
    }
    let pairs: Vec<(usize, usize)> = at
        .values()
        .filter(|v| v.len() == 2)
        .map(|v| (v[0], v[1]))
        .collect();
    assert!(
        pairs.len() > 10,
        "{} doubled mouth-line vertices",
        pairs.len()
    );
    // The demo's own mesh is open there: the two copies are never
    // neighbours.
    for t in &demo.meshes[lips].triangles {
        for &(a, b) in &pairs {
            assert!(
                !(t.contains(&(a as u32)) && t.contains(&(b as u32))),
                "triangle {t:?} joins the lips' copies {a} and {b}"
            );
        }
    }
    let mut creased = 0;
    for (pose, recipe) in grid_poses() {
        let d = measure::pose_displacements(&smoothed, pose, recipe);
        let r = measure::pose_displacements(&raw, pose, recipe);
        let c = measure::creases(&smoothed, &d, &skin);
        let before = measure::creases(&raw, &r, &skin);
        let bound = if pose == FatTarget::Viseme(10) {
            0.42
        } else {
            0.7
        };
        assert!(
            c.p99 < bound,
            "CANDIDE-3 -> demo, {pose:?}: 99% of {} edges under a crease of {:.3} (unsmoothed {:.3})",
            c.edges,
            c.p99,
            before.p99
        );
        if before.p99 >= bound {
            creased += 1;
        }
        for (fp, b) in &demo.fdp.points {
            if let fat::FeaturePointBinding::Vertex { mesh, vertex } = b {
                let (x, y) = (d[*mesh][*vertex as usize], r[*mesh][*vertex as usize]);
                assert!(
                    (x - y).length() <= 1e-6,
                    "{pose:?}: feature point {fp} moves {x} smoothed, {y} not"
                );
            }
        }
        for &(a, b) in &pairs {
            let opening = |d: &[Vec<Vec3>]| d[lips][a] - d[lips][b];
            assert!(
                (opening(&d) - opening(&r)).length() <= 1e-6,
                "{pose:?}: the lips' copies {a} and {b} open by {} smoothed, {} not",
                opening(&d),
                opening(&r)
            );
        }
    }
    // The unsmoothed motion creased at least aa and surprise.
    assert!(
        creased >= 2,
        "{creased} poses creased without the smoothing"
    );
}
