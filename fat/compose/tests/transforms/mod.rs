//! Transforms (eyes, jaw) from the targets' Transform nodes.

use fat::{FaceModel, FatTarget, Mesh, Transform, TransformRole};
use fat_compose::{Options, compose};
use glam::{Quat, Vec3};

use crate::support::{
    Player, deformed, max_difference, obj_at, size, state_at, target, without_fats,
};

fn turned(model: &FaceModel, name: &str, by: Quat) -> FaceModel {
    let mut m = model.clone();
    let t = m.transforms.iter_mut().find(|t| t.name == name).unwrap();
    let r0 = Quat::from_scaled_axis(fat::eval::rotation_vector(t.rotation));
    t.rotation = fat::eval::axis_angle((by * r0).to_scaled_axis());
    m
}

#[test]
fn a_face_model_file_target_with_a_turned_eye_gives_the_eye_a_rotation_table() {
    let demo = facekit_demo::face();
    let neutral = without_fats(&demo);
    let yaw = 0.2f32;
    let shown = turned(&neutral, "LeftEye", Quat::from_rotation_y(yaw));
    let file = "yaw_l_eyeball@20000.wrl";
    let text = fat::format::write(&shown).unwrap();
    let composed = compose(&neutral, &[target(file, &text)], &Options::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let fat = &composed.model.fats[0];
    assert_eq!(fat.target, FatTarget::LowLevel(23));
    assert!(
        fat.meshes.is_empty(),
        "the eye turns as a whole: no vertex stored"
    );
    assert_eq!(composed.report[0].transforms, ["LeftEye"]);
    let table = &fat.transforms[0];
    assert_eq!(table.borders, [0.0, 20000.0]);
    let r = fat::eval::rotation_vector(table.rotations[1]);
    assert!((r - Vec3::new(0.0, yaw, 0.0)).length() < 1e-5, "{r}");

    // Played at the shown value the face is the file's; at half the value
    // the eye has turned half as far (a rotation, not a chord).
    let tol = 1e-5 * size(&neutral);
    let s = state_at(FatTarget::LowLevel(23), 20000.0);
    let zero = player::FapState::default();
    let played = Player::new(&composed.model);
    assert!(max_difference(&played, &s, &Player::new(&shown), &zero) <= tol);
    let half = turned(&neutral, "LeftEye", Quat::from_rotation_y(yaw / 2.0));
    let s = state_at(FatTarget::LowLevel(23), 10000.0);
    let d = max_difference(&played, &s, &Player::new(&half), &zero);
    assert!(d <= tol, "half way: {d}");
}

#[test]
fn an_obj_target_with_a_turned_eye_moves_the_eyes_vertices_exactly_at_the_shown_value() {
    let demo = facekit_demo::face();
    let neutral = without_fats(&demo);
    // The demo's own eyeball motion (no FAT: the standard rotation).
    let s = state_at(FatTarget::LowLevel(23), 20000.0);
    let original = Player::new(&neutral);
    let obj = obj_at(&original, &s);
    let composed = compose(
        &neutral,
        &[target("yaw_l_eyeball@20000.obj", &obj)],
        &Options::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let fat = &composed.model.fats[0];
    assert!(fat.transforms.is_empty(), "an OBJ has no transforms");
    let eye = neutral
        .meshes
        .iter()
        .position(|m| {
            m.parent
                .is_some_and(|p| neutral.transforms[p].role == TransformRole::LeftEye)
        })
        .expect("the demo's left eye mesh");
    assert!(fat.meshes.iter().any(|t| t.mesh == eye));
    let tol = 3.0 * fat_compose::DEFAULT_EPSILON * size(&neutral);
    let d = max_difference(&Player::new(&composed.model), &s, &original, &s);
    assert!(d <= tol, "{d}");
}

/// A neutral face with a jaw: a skin triangle and a chin triangle under
/// the `Jaw` transform, hinged at (0, 1, 0).
fn jawed_face() -> FaceModel {
    let tri = |name: &str, parent, y: f32| Mesh {
        name: name.into(),
        positions: vec![
            Vec3::new(0.0, y, 0.0),
            Vec3::new(1.0, y, 0.0),
            Vec3::new(0.0, y + 1.0, 0.5),
        ],
        triangles: vec![[0, 1, 2]],
        parent,
        ..Mesh::default()
    };
    FaceModel {
        name: "jawed".into(),
        meshes: vec![tri("skin", None, 2.0), tri("chin", Some(0), -1.0)],
        transforms: vec![Transform {
            name: "Jaw".into(),
            role: TransformRole::Jaw,
            center: Vec3::new(0.0, 1.0, 0.0),
            ..Transform::default()
        }],
        ..FaceModel::default()
    }
}

#[test]
fn a_plain_vrml_scenes_defd_transform_drives_the_neutrals_transform_of_that_name() {
    let neutral = jawed_face();
    let scene = "#VRML V2.0 utf8
DEF skin Shape { geometry IndexedFaceSet {
  coord Coordinate { point [0 2 0, 1 2 0, 0 3 0.5] } coordIndex [0 1 2 -1] } }
DEF Jaw Transform { center 0 1 0 rotation 1 0 0 0.3 children [
  DEF chin Shape { geometry IndexedFaceSet {
    coord Coordinate { point [0 -1 0, 1 -1 0, 0 0 0.5] } coordIndex [0 1 2 -1] } } ] }
";
    let t = target("open_jaw@800.wrl", scene);
    assert_eq!(t.shape.scene_transforms.len(), 1);
    let composed = compose(&neutral, &[t], &Options::default()).unwrap_or_else(|e| panic!("{e}"));
    let fat = &composed.model.fats[0];
    assert!(
        fat.meshes.is_empty(),
        "the chin only turns with the jaw: {:?}",
        fat.meshes
    );
    assert_eq!(fat.transforms.len(), 1);
    let r = fat::eval::rotation_vector(fat.transforms[0].rotations[1]);
    assert!((r - Vec3::new(0.3, 0.0, 0.0)).length() < 1e-5, "{r}");
    assert!(fat.transforms[0].translations.is_empty());
    assert!(fat.transforms[0].scales.is_empty());

    // Played at 800 the chin is where the scene put it.
    let face = deformed(&composed.model, &state_at(FatTarget::LowLevel(3), 800.0));
    let chin = face.world_positions(1);
    let want = Quat::from_rotation_x(0.3) * (Vec3::new(0.0, 0.0, 0.5) - Vec3::Y) + Vec3::Y;
    assert!((chin[2] - want).length() < 1e-5, "{} vs {want}", chin[2]);
}

#[test]
fn a_flattened_target_whose_transform_moves_and_whose_mesh_deforms_gives_both_tables() {
    let neutral = jawed_face();
    // The jaw drops by 0.2 and one chin vertex moves on top of it.
    let scene = "#VRML V2.0 utf8
DEF skin Shape { geometry IndexedFaceSet {
  coord Coordinate { point [0 2 0, 1 2 0, 0 3 0.5] } coordIndex [0 1 2 -1] } }
DEF Jaw Transform { center 0 1 0 translation 0 -0.2 0 children [
  DEF chin Shape { geometry IndexedFaceSet {
    coord Coordinate { point [0 -1 0, 1 -1 0.3, 0 0 0.5] } coordIndex [0 1 2 -1] } } ] }
";
    let composed = compose(
        &neutral,
        &[target("open_jaw@500.wrl", scene)],
        &Options::default(),
    )
    .unwrap();
    let fat = &composed.model.fats[0];
    assert_eq!(fat.transforms[0].translations[1], Vec3::new(0.0, -0.2, 0.0));
    assert_eq!(fat.meshes.len(), 1);
    assert_eq!(
        (fat.meshes[0].mesh, fat.meshes[0].vertices.as_slice()),
        (1, &[1u32][..])
    );
    assert!((fat.meshes[0].displacements[1] - Vec3::new(0.0, 0.0, 0.3)).length() < 1e-6);
}

/// A neutral face from a modelling tool: skin and a left eye under a
/// `DEF LeftEye Transform`, as a plain VRML97 scene.
const PLAIN_NEUTRAL: &str = "#VRML V2.0 utf8
DEF Skin Shape { geometry IndexedFaceSet {
  coord Coordinate { point [-1 0 0, 1 0 0, 1 2 0, -1 2 0] } coordIndex [0 1 2 3 -1] } }
DEF Face Transform { translation 0 0 0.5 children [
  DEF LeftEye Transform { translation 0.4 1.5 0 children [
    DEF LeftEyeball Shape { geometry IndexedFaceSet {
      coord Coordinate { point [-0.1 0 0, 0.1 0 0, 0 0.1 0.1] } coordIndex [0 1 2 -1] } } ] } ] }
";

#[test]
fn a_plain_vrml_neutral_gets_its_transforms_back_and_a_turned_eye_becomes_a_rotation() {
    let file = "neutral.wrl";
    let mut neutral = fat::import::vrml::import(PLAIN_NEUTRAL.as_bytes(), file).unwrap();
    assert!(neutral.transforms.is_empty(), "the importer flattens");
    let flat = Player::new(&neutral).at(&player::FapState::default());
    let flat_eye = flat.world_positions(1);
    let n = fat_compose::restore_transforms(&mut neutral, PLAIN_NEUTRAL.as_bytes(), file).unwrap();
    assert_eq!(n, 2);
    let names: Vec<&str> = neutral.transforms.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["Face", "LeftEye"]);
    assert_eq!(neutral.transforms[1].role, TransformRole::LeftEye);
    assert_eq!(neutral.transforms[1].parent, Some(0));
    assert_eq!(neutral.meshes[1].parent, Some(1));
    assert_eq!(neutral.meshes[0].parent, None);
    assert!((neutral.meshes[1].positions[2] - Vec3::new(0.0, 0.1, 0.1)).length() < 1e-6);
    // The face is where it was.
    let rest = Player::new(&neutral).at(&player::FapState::default());
    for (p, q) in rest.world_positions(1).iter().zip(&flat_eye) {
        assert!((*p - *q).length() < 1e-6, "{p} vs {q}");
    }

    // The modelling tool's target: the same scene with the eye turned.
    let target_text = PLAIN_NEUTRAL.replace(
        "DEF LeftEye Transform { translation 0.4 1.5 0",
        "DEF LeftEye Transform { translation 0.4 1.5 0 rotation 0 1 0 0.3",
    );
    let t = target("yaw_l_eyeball@30000.wrl", &target_text);
    let composed = compose(&neutral, &[t], &Options::default()).unwrap_or_else(|e| panic!("{e}"));
    let fat = &composed.model.fats[0];
    assert!(
        fat.meshes.is_empty(),
        "the eye turns as a whole: {:?}",
        fat.meshes
    );
    assert_eq!(composed.report[0].transforms, ["LeftEye"]);
    // At half the value the eye has turned by half the angle.
    let half = Player::new(&composed.model).at(&state_at(FatTarget::LowLevel(23), 15000.0));
    let tip = half.world_positions(1)[2];
    let want = Vec3::new(0.4, 1.5, 0.5) + Quat::from_rotation_y(0.15) * Vec3::new(0.0, 0.1, 0.1);
    assert!((tip - want).length() < 1e-5, "{tip} vs {want}");
}

#[test]
fn a_scene_that_uses_a_transform_twice_stays_flattened() {
    let text = "#VRML V2.0 utf8
DEF Skin Shape { geometry IndexedFaceSet {
  coord Coordinate { point [-1 0 0, 1 0 0, 1 2 0] } coordIndex [0 1 2 -1] } }
DEF Eye Transform { translation 0.4 1.5 0 children [
  Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 0.1 0 0, 0 0.1 0] } coordIndex [0 1 2 -1] } } ] }
Transform { translation -0.8 0 0 children [ USE Eye ] }
";
    let mut model = fat::import::vrml::import(text.as_bytes(), "two.wrl").unwrap();
    let before = model.clone();
    assert_eq!(
        fat_compose::restore_transforms(&mut model, text.as_bytes(), "two.wrl").unwrap(),
        0
    );
    assert_eq!(model, before);
}

#[test]
fn a_face_model_target_over_a_flat_neutral_is_compared_in_world_coordinates() {
    // The neutral is flat (an OBJ's meshes); the target a face model file
    // whose chin hangs under a turned `Jaw`.
    let mut flat = jawed_face();
    flat.transforms.clear();
    flat.meshes[1].parent = None;
    let mut shown = jawed_face();
    shown.transforms[0].rotation = [1.0, 0.0, 0.0, 0.3];
    let text = fat::format::write(&shown).unwrap();
    let composed = compose(
        &flat,
        &[target("open_jaw@800.wrl", &text)],
        &Options::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let played = deformed(&composed.model, &state_at(FatTarget::LowLevel(3), 800.0));
    let want = deformed(&shown, &player::FapState::default());
    for m in 0..2 {
        for (p, q) in played
            .world_positions(m)
            .iter()
            .zip(want.world_positions(m))
        {
            assert!((*p - q).length() < 1e-5, "mesh {m}: {p} vs {q}");
        }
    }
}
