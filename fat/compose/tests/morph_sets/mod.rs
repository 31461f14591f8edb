//! The ARKit and Oculus sets baked from the demo face's FATs.

use std::sync::OnceLock;

use fat::{FaceModel, TransformRole};
use fat_compose::morph_sets::{self, MorphSet, MorphTarget};
use glam::Vec3;
use player::FapState;

use crate::support::{Player, size};

/// ARKit's 52 blendshapes in the order of its `ARFaceAnchor.BlendShapeLocation` list.
const ARKIT_NAMES: [&str; 52] = [
    "eyeBlinkLeft",
    "eyeLookDownLeft",
    "eyeLookInLeft",
    "eyeLookOutLeft",
    "eyeLookUpLeft",
    "eyeSquintLeft",
    "eyeWideLeft",
    "eyeBlinkRight",
    "eyeLookDownRight",
    "eyeLookInRight",
    "eyeLookOutRight",
    "eyeLookUpRight",
    "eyeSquintRight",
    "eyeWideRight",
    "jawForward",
    "jawLeft",
    "jawRight",
    "jawOpen",
    "mouthClose",
    "mouthFunnel",
    "mouthPucker",
    "mouthLeft",
    "mouthRight",
    "mouthSmileLeft",
    "mouthSmileRight",
    "mouthFrownLeft",
    "mouthFrownRight",
    "mouthDimpleLeft",
    "mouthDimpleRight",
    "mouthStretchLeft",
    "mouthStretchRight",
    "mouthRollLower",
    "mouthRollUpper",
    "mouthShrugLower",
    "mouthShrugUpper",
    "mouthPressLeft",
    "mouthPressRight",
    "mouthLowerDownLeft",
    "mouthLowerDownRight",
    "mouthUpperUpLeft",
    "mouthUpperUpRight",
    "browDownLeft",
    "browDownRight",
    "browInnerUp",
    "browOuterUpLeft",
    "browOuterUpRight",
    "cheekPuff",
    "cheekSquintLeft",
    "cheekSquintRight",
    "noseSneerLeft",
    "noseSneerRight",
    "tongueOut",
];

struct Baked {
    face: FaceModel,
    arkit: MorphSet,
    oculus: MorphSet,
}

fn baked() -> &'static Baked {
    static BAKED: OnceLock<Baked> = OnceLock::new();
    BAKED.get_or_init(|| {
        let face = facekit_demo::face();
        let arkit = morph_sets::arkit(&face).unwrap();
        let oculus = morph_sets::oculus(&face).unwrap();
        Baked {
            face,
            arkit,
            oculus,
        }
    })
}

/// The world-space displacements of a shape's vertices of mesh `mesh`
/// (the demo face's meshes sit under transforms).
fn world(face: &FaceModel, t: &MorphTarget, mesh: usize) -> Vec<(u32, Vec3)> {
    let rest = Player::new(face).at(&FapState::default());
    let w = rest.mesh_world[mesh];
    t.meshes
        .iter()
        .filter(|m| m.mesh == mesh)
        .flat_map(|m| {
            m.vertices
                .iter()
                .copied()
                .zip(m.displacements.iter().map(|d| w.transform_vector3(*d)))
        })
        .collect()
}

#[test]
fn the_arkit_set_has_its_52_names_in_order_and_the_oculus_set_its_15() {
    let b = baked();
    let names: Vec<&str> = b.arkit.targets.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ARKIT_NAMES);
    let names: Vec<&str> = b.oculus.targets.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "viseme_sil",
            "viseme_PP",
            "viseme_FF",
            "viseme_TH",
            "viseme_DD",
            "viseme_kk",
            "viseme_CH",
            "viseme_SS",
            "viseme_nn",
            "viseme_RR",
            "viseme_aa",
            "viseme_E",
            "viseme_I",
            "viseme_O",
            "viseme_U"
        ]
    );
    // The demo face has a table for every FAP the ARKit rows use: every
    // shape moves something, and only sil moves nothing.
    for t in &b.arkit.targets {
        assert!(!t.meshes.is_empty(), "{} moves nothing", t.name);
    }
    assert!(
        b.oculus.targets[0].meshes.is_empty(),
        "sil is the neutral face"
    );
    for t in &b.oculus.targets[1..] {
        assert!(!t.meshes.is_empty(), "{} moves nothing", t.name);
    }
}

#[test]
fn jaw_open_moves_the_jaw_down() {
    let b = baked();
    let jaw = b.arkit.get("jawOpen").unwrap();
    let under_jaw: Vec<usize> = b
        .face
        .meshes
        .iter()
        .enumerate()
        .filter(|(_, m)| {
            m.parent.is_some_and(|p| {
                b.face.transforms[p].role == TransformRole::Jaw
                    || b.face.transforms[p]
                        .parent
                        .is_some_and(|q| b.face.transforms[q].role == TransformRole::Jaw)
            })
        })
        .map(|(i, _)| i)
        .collect();
    assert!(
        !under_jaw.is_empty(),
        "the demo face has meshes under its jaw"
    );
    let mut n = 0;
    let mut dy = 0.0;
    for &m in &under_jaw {
        for (_, d) in world(&b.face, jaw, m) {
            dy += d.y;
            n += 1;
        }
    }
    assert!(n > 0, "jawOpen moves the meshes under the jaw");
    assert!(
        dy / n as f32 <= -1e-3 * size(&b.face),
        "mean drop {}",
        dy / n as f32
    );
    // jawLeft moves the jaw to the face's left (+x), jawRight to its right.
    let mean_x = |name: &str| {
        let t = b.arkit.get(name).unwrap();
        let d: Vec<Vec3> = under_jaw
            .iter()
            .flat_map(|&m| world(&b.face, t, m))
            .map(|(_, d)| d)
            .collect();
        d.iter().map(|d| d.x).sum::<f32>() / d.len().max(1) as f32
    };
    assert!(mean_x("jawLeft") > 0.0 && mean_x("jawRight") < 0.0);
}

#[test]
fn a_left_blink_closes_the_left_eyelid_only() {
    let b = baked();
    let skin_or_lids = |t: &MorphTarget| -> Vec<(usize, u32, Vec3)> {
        t.meshes
            .iter()
            .flat_map(|m| {
                world(&b.face, t, m.mesh)
                    .into_iter()
                    .map(move |(v, d)| (m.mesh, v, d))
            })
            .collect()
    };
    let rest = Player::new(&b.face).at(&FapState::default());
    for (name, side) in [("eyeBlinkLeft", 1.0f32), ("eyeBlinkRight", -1.0)] {
        let moved = skin_or_lids(b.arkit.get(name).unwrap());
        assert!(!moved.is_empty());
        let mut down = 0.0;
        for &(m, v, d) in &moved {
            let p = rest.world_positions(m)[v as usize];
            assert!(
                p.x * side > 0.0,
                "{name} moves vertex {v} of mesh {m} at x = {}",
                p.x
            );
            down += d.y;
        }
        assert!(down < 0.0, "{name}: the lid comes down");
    }
}

#[test]
fn baked_shapes_applied_to_the_neutral_face_give_the_played_face() {
    let b = baked();
    let player = Player::new(&b.face);
    let rest = player.at(&FapState::default());
    let tol = 1e-5 * size(&b.face);
    let mut aa = FapState::default();
    aa.visemes[10] = 1.0;
    let mut blink = FapState::default();
    blink.set_fap(19, 940.0).unwrap();
    blink.set_fap(21, 200.0).unwrap();
    let mut look = FapState::default();
    look.set_fap(23, 60000.0).unwrap();
    for (t, state) in [
        (b.oculus.get("viseme_aa").unwrap(), aa),
        (b.arkit.get("eyeBlinkLeft").unwrap(), blink),
        (b.arkit.get("eyeLookOutLeft").unwrap(), look),
    ] {
        let played = player.at(&state);
        let mut worst = 0.0f32;
        for m in 0..b.face.meshes.len() {
            let mut local = b.face.meshes[m].positions.clone();
            for mm in t.meshes.iter().filter(|mm| mm.mesh == m) {
                for (&v, &d) in mm.vertices.iter().zip(&mm.displacements) {
                    local[v as usize] += d;
                }
            }
            let w = rest.mesh_world[m];
            for (p, q) in local.iter().zip(played.world_positions(m)) {
                worst = worst.max((w.transform_point3(*p) - q).length());
            }
        }
        assert!(worst <= tol, "{}: {worst}", t.name);
    }
    // The eyeball's own rotation (no FAT: the standard motion) is baked
    // into the eye's vertices.
    let eye = b.face.meshes.iter().position(|m| {
        m.parent
            .is_some_and(|p| b.face.transforms[p].role == TransformRole::LeftEye)
    });
    let eye = eye.expect("the demo's left eye");
    assert!(
        b.arkit
            .get("eyeLookOutLeft")
            .unwrap()
            .meshes
            .iter()
            .any(|m| m.mesh == eye)
    );
}
