//! Normals follow the deformation; transforms turn about their pivots.

use fat::{
    FaceAnimationTable, FatTarget, FeaturePoint, FeaturePointBinding, Mesh, Transform,
    TransformRole, TransformTable,
};
use glam::{Mat4, Vec3};
use player::{AU, Engine, FapState};

use crate::common::{assert_close, eval, grid, linear, model};

#[test]
fn flat_patch_normals_face_forward() {
    let e = Engine::new(&model(grid(5, 4), vec![])).unwrap();
    let out = eval(&e, &FapState::default());
    for n in &out.meshes[0].normals {
        assert_close(*n, Vec3::Z, 1e-6);
    }
}

#[test]
fn normals_of_a_tilted_patch_follow_the_tilt() {
    // FAP 39 at 100 lifts each vertex in z by 0.5 x: the patch becomes the
    // plane z = 0.5 x, whose normal is (-0.5, 0, 1) normalised.
    let mesh = grid(5, 4);
    let verts: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    let lift = mesh
        .positions
        .iter()
        .map(|p| Vec3::new(0.0, 0.0, 0.5 * p.x))
        .collect();
    let e = Engine::new(&model(
        mesh,
        vec![linear(FatTarget::LowLevel(39), verts, 100.0, lift)],
    ))
    .unwrap();
    let mut s = FapState::default();
    s.set_fap(39, 100.0).unwrap();
    let out = eval(&e, &s);
    let want = Vec3::new(-0.5, 0.0, 1.0).normalize();
    for n in &out.meshes[0].normals {
        assert_close(*n, want, 1e-6);
    }
    // Half way, half the tilt.
    s.set_fap(39, 50.0).unwrap();
    let half = Vec3::new(-0.25, 0.0, 1.0).normalize();
    for n in &eval(&e, &s).meshes[0].normals {
        assert_close(*n, half, 1e-6);
    }
}

#[test]
fn normals_are_area_weighted() {
    // A vertex shared by a big triangle facing +z and a small one facing +x:
    // the normal leans toward the big one in proportion to the areas.
    let mesh = Mesh {
        positions: vec![
            Vec3::ZERO,
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
        ],
        triangles: vec![[0, 1, 2], [0, 3, 4]],
        ..Default::default()
    };
    let e = Engine::new(&model(mesh, vec![])).unwrap();
    let n = eval(&e, &FapState::default()).meshes[0].normals[0];
    // Areas 8 (normal +z) and 0.5 (normal -x).
    assert_close(n, Vec3::new(-0.5, 0.0, 8.0).normalize(), 1e-6);
}

/// A head with a left eye under it, the eye's pivot at (3, 4, 1).
fn eye_model(with_fat: bool) -> fat::FaceModel {
    let mut m = model(grid(2, 2), vec![]);
    let eye_pivot = Vec3::new(3.0, 4.0, 1.0);
    m.transforms = vec![
        Transform {
            name: "head".into(),
            role: TransformRole::Head,
            ..Default::default()
        },
        Transform {
            name: "l_eye".into(),
            role: TransformRole::LeftEye,
            parent: Some(0),
            translation: Vec3::new(0.5, 0.0, 0.0),
            center: eye_pivot - Vec3::new(0.5, 0.0, 0.0),
            ..Default::default()
        },
    ];
    m.meshes.push(Mesh {
        name: "eyeball".into(),
        parent: Some(1),
        ..grid(2, 2)
    });
    m.fdp.points.insert(
        FeaturePoint::new(7, 1),
        FeaturePointBinding::Position(Vec3::new(0.0, -5.0, -2.0)),
    );
    if with_fat {
        m.fats.push(FaceAnimationTable {
            target: FatTarget::LowLevel(23),
            meshes: vec![],
            transforms: vec![TransformTable {
                transform: 1,
                borders: vec![0.0, 100_000.0],
                rotations: vec![[0.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.5]],
                translations: vec![],
                scales: vec![],
            }],
        });
    }
    m
}

#[test]
fn eyeball_rotation_keeps_its_pivot_fixed() {
    for with_fat in [false, true] {
        let e = Engine::new(&eye_model(with_fat)).unwrap();
        let mut s = FapState::default();
        s.set_fap(23, 50_000.0).unwrap(); // 0.5 rad with the standard AU, 0.25 rad by the FAT
        let out = eval(&e, &s);
        let pivot = Vec3::new(3.0, 4.0, 1.0);
        let world = out.transforms[1];
        assert_close(
            world.transform_point3(pivot - Vec3::new(0.5, 0.0, 0.0)),
            pivot,
            1e-5,
        );
        // The eye's forward direction turns toward the face's left (+x).
        let ahead = world.transform_vector3(Vec3::Z);
        let angle = if with_fat { 0.25 } else { 50_000.0 * AU };
        assert_close(ahead, Vec3::new(angle.sin(), 0.0, angle.cos()), 1e-5);
        assert_eq!(
            out.mesh_world[1], world,
            "the mesh under the eye follows it"
        );
        assert_eq!(
            out.mesh_world[0],
            Mat4::IDENTITY,
            "the skin has no parent and the model has a head"
        );
    }
}

#[test]
fn eyeball_pitch_and_thrust_use_the_standard_units() {
    let mut m = eye_model(false);
    m.fapu_override = Some(fat::Fapu {
        irisd0: 1.0,
        es0: 1024.0,
        ens0: 1.0,
        mns0: 1.0,
        mw0: 1.0,
    });
    let e = Engine::new(&m).unwrap();
    let mut s = FapState::default();
    s.set_fap(25, 10_000.0).unwrap(); // pitch down 0.1 rad
    s.set_fap(27, 2.0).unwrap(); // 2 ES forward, ES = 1
    let world = eval(&e, &s).transforms[1];
    let pivot = Vec3::new(3.0, 4.0, 1.0);
    assert_close(
        world.transform_point3(pivot - Vec3::new(0.5, 0.0, 0.0)),
        pivot + Vec3::new(0.0, 0.0, 2.0),
        1e-5,
    );
    let ahead = world.transform_vector3(Vec3::Z);
    assert_close(ahead, Vec3::new(0.0, -(0.1f32).sin(), (0.1f32).cos()), 1e-5);
}

#[test]
fn head_turns_about_feature_point_7_1() {
    let e = Engine::new(&eye_model(false)).unwrap();
    let mut s = FapState::default();
    s.set_fap(48, 20_000.0).unwrap(); // pitch down 0.2 rad
    s.set_fap(49, -10_000.0).unwrap(); // yaw right
    s.set_fap(50, 5_000.0).unwrap();
    let out = eval(&e, &s);
    let p71 = Vec3::new(0.0, -5.0, -2.0);
    assert_close(out.transforms[0].transform_point3(p71), p71, 1e-5);
    // The eye sits 0.5 along x in the head: its children turn about 7.1 too.
    assert_close(
        out.transforms[1].transform_point3(p71 - Vec3::new(0.5, 0.0, 0.0)),
        p71,
        1e-5,
    );
    // Pitch alone sends the face's forward direction down.
    let mut s = FapState::default();
    s.set_fap(48, 20_000.0).unwrap();
    let ahead = eval(&e, &s).transforms[0].transform_vector3(Vec3::Z);
    assert_close(ahead, Vec3::new(0.0, -(0.2f32).sin(), (0.2f32).cos()), 1e-6);
}

#[test]
fn without_a_head_transform_the_head_rotation_moves_root_meshes() {
    let mut m = model(grid(3, 3), vec![]);
    m.fdp.points.insert(
        FeaturePoint::new(7, 1),
        FeaturePointBinding::Position(Vec3::new(1.0, -3.0, 0.0)),
    );
    let e = Engine::new(&m).unwrap();
    let mut s = FapState::default();
    s.set_fap(49, 157_079.63).unwrap(); // yaw a quarter turn to the left
    let out = eval(&e, &s);
    let world = out.world_positions(0);
    // (1, 0, 0) is on the yaw axis through 7.1 and stays; (0, 0, 0), on the
    // face's right of the axis, swings forward (+z) as the head turns left.
    assert_close(world[1], Vec3::new(1.0, 0.0, 0.0), 1e-5);
    assert_close(world[0], Vec3::new(1.0, 0.0, 1.0), 1e-5);
    assert_eq!(out.mesh_world[0], out.head);
}

#[test]
fn a_model_fat_replaces_the_standard_head_rotation() {
    let mut m = model(
        grid(2, 2),
        vec![linear(
            FatTarget::LowLevel(48),
            vec![0],
            1000.0,
            vec![Vec3::Y],
        )],
    );
    m.fdp.points.insert(
        FeaturePoint::new(7, 1),
        FeaturePointBinding::Position(Vec3::new(0.0, -3.0, 0.0)),
    );
    let e = Engine::new(&m).unwrap();
    let mut s = FapState::default();
    s.set_fap(48, 500.0).unwrap();
    let out = eval(&e, &s);
    assert_eq!(out.head, Mat4::IDENTITY);
    assert_eq!(out.meshes[0].positions[0], Vec3::new(0.0, 0.5, 0.0));
}

#[test]
fn jaw_and_tongue_follow_their_tables() {
    let mut m = model(grid(2, 2), vec![]);
    let hinge = Vec3::new(0.0, 1.0, -2.0);
    m.transforms = vec![
        Transform {
            name: "jaw".into(),
            role: TransformRole::Jaw,
            center: hinge,
            ..Default::default()
        },
        Transform {
            name: "tongue".into(),
            role: TransformRole::Tongue,
            parent: Some(0),
            ..Default::default()
        },
    ];
    let table = |transform, rotations: Vec<[f32; 4]>, translations: Vec<Vec3>| TransformTable {
        transform,
        borders: vec![0.0, 1000.0],
        rotations,
        translations,
        scales: vec![],
    };
    m.fats.push(FaceAnimationTable {
        target: FatTarget::LowLevel(3),
        meshes: vec![],
        transforms: vec![table(
            0,
            vec![[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.3]],
            vec![],
        )],
    });
    m.fats.push(FaceAnimationTable {
        target: FatTarget::Expression(1),
        meshes: vec![],
        transforms: vec![table(
            1,
            vec![],
            vec![Vec3::ZERO, Vec3::new(0.0, 0.0, 0.63)],
        )],
    });
    m.fats.push(FaceAnimationTable {
        target: FatTarget::Viseme(4),
        meshes: vec![],
        transforms: vec![table(
            1,
            vec![],
            vec![Vec3::ZERO, Vec3::new(0.0, 0.63, 0.0)],
        )],
    });
    let e = Engine::new(&m).unwrap();
    let mut s = FapState::default();
    s.set_fap(3, 500.0).unwrap();
    s.expressions[1] = 10.0 / 63.0; // variable 10: 1% of the table's top
    let out = eval(&e, &s);
    // The jaw opens 0.15 rad about its hinge; the hinge stays.
    assert_close(out.transforms[0].transform_point3(hinge), hinge, 1e-6);
    let chin = out.transforms[0].transform_vector3(Vec3::Z);
    assert_close(
        chin,
        Vec3::new(0.0, -(0.15f32).sin(), (0.15f32).cos()),
        1e-6,
    );
    // The tongue rides on the jaw and moves forward by its own table.
    let tip = out.transforms[1].transform_point3(Vec3::ZERO);
    let want = out.transforms[0].transform_point3(Vec3::new(0.0, 0.0, 0.0063));
    assert_close(tip, want, 1e-6);
    // With a viseme active too, each high-level movement is halved.
    s.visemes[4] = 10.0 / 63.0;
    let out = eval(&e, &s);
    let tip = out.transforms[1].transform_point3(Vec3::ZERO);
    let want = out.transforms[0].transform_point3(Vec3::new(0.0, 0.00315, 0.00315));
    assert_close(tip, want, 1e-6);
}
