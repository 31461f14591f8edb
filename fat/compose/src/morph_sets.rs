//! Morph-target sets that engines and avatar tools expect, baked from a
//! face's FATs: the 52 ARKit blendshapes ([`ARKIT`]) and the 15 Oculus
//! (OVR LipSync) visemes ([`oculus`]: MPEG-4's 14 and `viseme_sil`).
//!
//! A shape is a set of FAP values (the ARKit ones as
//! `reference/content-sources.md` §3.5 maps them: Greta's AU rows, and the
//! rows marked proposed there) or a viseme at full weight. Baking plays it
//! through [`player::Engine`], so blending, transforms (the jaw, the
//! eyeballs' standard rotation) and the head are exactly what the player
//! does, and stores, per mesh, the displacement of every vertex that moves
//! (farther than [`BAKE_EPSILON`] of the face's size) in the mesh's own
//! coordinates: added to the neutral mesh at weight 1 it gives the played
//! face; between 0 and 1 it is the blendshape's linear blend (a rotation
//! becomes its chord). A GLB writer turns each [`MorphTarget`] into one
//! morph target per mesh, named [`MorphTarget::name`].
//!
//! ```
//! let face = facekit_demo_face();
//! # fn facekit_demo_face() -> fat::FaceModel {
//! #     use fat::{FaceAnimationTable, FaceModel, FatTarget, Mesh, MeshTable};
//! #     use glam::Vec3;
//! #     FaceModel {
//! #         meshes: vec![Mesh { name: "skin".into(), positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
//! #             triangles: vec![[0, 1, 2]], ..Mesh::default() }],
//! #         fats: vec![FaceAnimationTable { target: FatTarget::LowLevel(3), meshes: vec![MeshTable {
//! #             mesh: 0, borders: vec![0.0, 1000.0], vertices: vec![2],
//! #             displacements: vec![Vec3::ZERO, Vec3::new(0.0, -0.5, 0.0)] }], transforms: vec![] }],
//! #         ..FaceModel::default()
//! #     }
//! # }
//! let arkit = fat_compose::morph_sets::arkit(&face).unwrap();
//! assert_eq!(arkit.targets.len(), 52);
//! let jaw = arkit.get("jawOpen").unwrap();
//! // open_jaw 800 MNS on a face whose table drops vertex 2 by 0.5 at 1000.
//! assert_eq!(jaw.meshes[0].vertices, [2]);
//! assert!((jaw.meshes[0].displacements[0].y + 0.4).abs() < 1e-6);
//! // A shape whose FAPs the face has no table for moves nothing.
//! assert!(arkit.get("browInnerUp").unwrap().meshes.is_empty());
//!
//! let oculus = fat_compose::morph_sets::oculus(&face).unwrap();
//! assert_eq!(oculus.targets[0].name, "viseme_sil");
//! assert!(oculus.targets[0].meshes.is_empty());
//! ```

use fat::FaceModel;
use glam::{Mat4, Vec3};
use player::{Engine, EngineError, FapState};
use thiserror::Error;

/// A vertex is part of a baked shape when it moves farther than this
/// fraction of the face's size (the diagonal of its neutral bounding box).
pub const BAKE_EPSILON: f32 = 1e-6;

/// One ARKit blendshape as MPEG-4 FAP values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArkitShape {
    /// ARKit's name (`jawOpen`, `eyeBlinkLeft` ...).
    pub name: &'static str,
    /// The FAP values (FAPU counts) at weight 1.
    pub faps: &'static [(usize, f32)],
    /// FAP values the shape is a correction on top of: the baked shape is
    /// the face at `on_top_of + faps` less the face at `on_top_of`
    /// (`mouthClose` closes the lips of an open jaw, as ARKit uses it).
    pub on_top_of: &'static [(usize, f32)],
}

const fn shape(name: &'static str, faps: &'static [(usize, f32)]) -> ArkitShape {
    ArkitShape {
        name,
        faps,
        on_top_of: &[],
    }
}

/// `jawOpen`: Greta's AU27 row (`content-sources.md` §3.5).
const JAW_OPEN: &[(usize, f32)] = &[
    (3, 800.0),
    (4, -175.0),
    (5, -1170.0),
    (10, -1290.0),
    (11, -1290.0),
    (18, 250.0),
    (41, 300.0),
    (42, 300.0),
    (52, -550.0),
    (57, -570.0),
    (58, -570.0),
];

/// The 52 ARKit blendshapes in ARKit's order, as FAP values at weight 1
/// (`reference/content-sources.md` §3.5; "+½ of" terms halved; `l` is the
/// face's left in both conventions; FAP 15 `shift_jaw` is positive to the
/// face's right, so `jawLeft` is negative; `mouthDimple`'s shared ½ terms
/// are given to both sides).
pub const ARKIT: [ArkitShape; 52] = [
    shape("eyeBlinkLeft", &[(19, 940.0), (21, 200.0)]),
    shape(
        "eyeLookDownLeft",
        &[(25, 40000.0), (19, 260.0), (21, -450.0)],
    ),
    shape("eyeLookInLeft", &[(23, -60000.0)]),
    shape("eyeLookOutLeft", &[(23, 60000.0)]),
    shape(
        "eyeLookUpLeft",
        &[(25, -40000.0), (19, -700.0), (21, 230.0)],
    ),
    shape("eyeSquintLeft", &[(19, 130.0), (21, 650.0)]),
    shape("eyeWideLeft", &[(19, -450.0)]),
    shape("eyeBlinkRight", &[(20, 940.0), (22, 200.0)]),
    shape(
        "eyeLookDownRight",
        &[(26, 40000.0), (20, 260.0), (22, -450.0)],
    ),
    shape("eyeLookInRight", &[(24, 60000.0)]),
    shape("eyeLookOutRight", &[(24, -60000.0)]),
    shape(
        "eyeLookUpRight",
        &[(26, -40000.0), (20, -700.0), (22, 230.0)],
    ),
    shape("eyeSquintRight", &[(20, 130.0), (22, 650.0)]),
    shape("eyeWideRight", &[(20, -450.0)]),
    shape("jawForward", &[(14, 180.0)]),
    shape("jawLeft", &[(15, -210.0)]),
    shape("jawRight", &[(15, 210.0)]),
    shape("jawOpen", JAW_OPEN),
    ArkitShape {
        name: "mouthClose",
        // MPEG-4's open_jaw "does not affect mouth opening": the lip FAPs
        // of jawOpen open the mouth, and undoing them seals the lips over
        // the open jaw.
        faps: &[
            (4, 175.0),
            (5, 1170.0),
            (10, 1290.0),
            (11, 1290.0),
            (52, 550.0),
            (57, 570.0),
            (58, 570.0),
        ],
        on_top_of: JAW_OPEN,
    },
    shape(
        "mouthFunnel",
        &[
            (4, -270.0),
            (5, -480.0),
            (6, -400.0),
            (7, -400.0),
            (8, -620.0),
            (9, -620.0),
            (10, -630.0),
            (11, -680.0),
            (16, 210.0),
            (17, 100.0),
            (52, -224.0),
            (53, -130.0),
            (54, -130.0),
            (57, 540.0),
            (58, 540.0),
        ],
    ),
    shape(
        "mouthPucker",
        &[
            (16, 400.0),
            (17, 240.0),
            (53, -100.0),
            (54, -150.0),
            (55, 40.0),
            (56, 40.0),
            (57, 340.0),
            (58, 340.0),
        ],
    ),
    shape("mouthLeft", &[(53, 200.0), (54, -200.0)]),
    shape("mouthRight", &[(53, -200.0), (54, 200.0)]),
    shape(
        "mouthSmileLeft",
        &[
            (6, 80.0),
            (12, 156.0),
            (8, -50.0),
            (10, 130.0),
            (39, 50.0),
            (53, 150.0),
            (59, 300.0),
            (57, 176.0),
        ],
    ),
    shape(
        "mouthSmileRight",
        &[
            (7, 101.0),
            (13, 130.0),
            (9, -46.0),
            (11, 138.0),
            (40, 50.0),
            (54, 150.0),
            (60, 300.0),
            (58, 189.0),
        ],
    ),
    shape(
        "mouthFrownLeft",
        &[
            (12, -220.0),
            (59, -350.0),
            (8, -50.0),
            (10, 100.0),
            (53, -20.0),
            (55, 150.0),
            (57, 75.0),
        ],
    ),
    shape(
        "mouthFrownRight",
        &[
            (13, -220.0),
            (60, -350.0),
            (9, -50.0),
            (11, 100.0),
            (54, 20.0),
            (56, 150.0),
            (58, 75.0),
        ],
    ),
    shape(
        "mouthDimpleLeft",
        &[
            (53, 50.0),
            (55, 30.0),
            (59, 210.0),
            (5, 175.0),
            (17, -210.0),
        ],
    ),
    shape(
        "mouthDimpleRight",
        &[
            (54, 50.0),
            (56, 60.0),
            (60, 210.0),
            (5, 175.0),
            (17, -210.0),
        ],
    ),
    shape(
        "mouthStretchLeft",
        &[(6, 130.0), (53, 130.0), (55, 80.0), (57, 700.0), (61, 26.0)],
    ),
    shape(
        "mouthStretchRight",
        &[(7, 130.0), (54, 130.0), (56, 80.0), (58, 700.0), (62, 26.0)],
    ),
    shape("mouthRollLower", &[(5, 150.0), (16, -300.0)]),
    shape("mouthRollUpper", &[(4, 150.0), (17, -300.0)]),
    shape(
        "mouthShrugLower",
        &[
            (5, 37.0),
            (10, 35.0),
            (11, 73.0),
            (16, 115.0),
            (18, 420.0),
            (52, 204.0),
            (57, 100.0),
            (58, 171.0),
        ],
    ),
    shape("mouthShrugUpper", &[(4, -100.0), (51, -80.0), (17, 100.0)]),
    shape(
        "mouthPressLeft",
        &[
            (8, -290.0),
            (10, 130.0),
            (55, 140.0),
            (57, 210.0),
            (5, -65.0),
            (51, 160.0),
            (52, 140.0),
        ],
    ),
    shape(
        "mouthPressRight",
        &[
            (9, -290.0),
            (11, 130.0),
            (56, 140.0),
            (58, 210.0),
            (5, -65.0),
            (51, 160.0),
            (52, 140.0),
        ],
    ),
    shape(
        "mouthLowerDownLeft",
        &[
            (10, -450.0),
            (57, -314.0),
            (5, -191.5),
            (52, -89.0),
            (16, 170.0),
        ],
    ),
    shape(
        "mouthLowerDownRight",
        &[
            (11, -441.0),
            (58, -314.0),
            (5, -191.5),
            (52, -89.0),
            (16, 170.0),
        ],
    ),
    shape(
        "mouthUpperUpLeft",
        &[
            (8, -600.0),
            (55, -130.0),
            (61, 60.0),
            (4, -97.5),
            (51, -69.0),
        ],
    ),
    shape(
        "mouthUpperUpRight",
        &[
            (9, -600.0),
            (56, -130.0),
            (62, 60.0),
            (4, -97.5),
            (51, -69.0),
        ],
    ),
    shape("browDownLeft", &[(31, -195.0), (33, -195.0), (37, 150.0)]),
    shape("browDownRight", &[(32, -195.0), (34, -195.0), (38, 150.0)]),
    shape(
        "browInnerUp",
        &[
            (31, 370.0),
            (32, 370.0),
            (33, 250.0),
            (34, 250.0),
            (35, 50.0),
            (36, 50.0),
        ],
    ),
    shape("browOuterUpLeft", &[(31, 90.0), (33, 310.0), (35, 360.0)]),
    shape("browOuterUpRight", &[(32, 90.0), (34, 270.0), (36, 360.0)]),
    shape("cheekPuff", &[(39, 200.0), (40, 200.0)]),
    shape("cheekSquintLeft", &[(21, 100.0), (39, -100.0), (41, 400.0)]),
    shape(
        "cheekSquintRight",
        &[(22, 100.0), (40, -100.0), (42, 400.0)],
    ),
    shape(
        "noseSneerLeft",
        &[(61, 150.0), (63, 100.0), (8, -150.0), (55, -120.0)],
    ),
    shape(
        "noseSneerRight",
        &[(62, 150.0), (63, 100.0), (9, -150.0), (56, -120.0)],
    ),
    shape("tongueOut", &[(45, 600.0), (44, 100.0)]),
];

/// One named shape: per mesh, the displacement of the vertices it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphTarget {
    /// The name engines know it by (`jawOpen`, `viseme_aa`).
    pub name: String,
    /// Only meshes with a moved vertex, in mesh order.
    pub meshes: Vec<MeshMorph>,
}

/// A shape's displacements on one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshMorph {
    /// Index into `FaceModel::meshes`.
    pub mesh: usize,
    /// The vertices it moves, ascending.
    pub vertices: Vec<u32>,
    /// One displacement per entry of `vertices`, in the mesh's own
    /// (neutral) coordinates, at weight 1.
    pub displacements: Vec<Vec3>,
}

/// A named set of shapes, in the set's own order.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphSet {
    /// The shapes.
    pub targets: Vec<MorphTarget>,
}

impl MorphSet {
    /// The shape named `name`.
    pub fn get(&self, name: &str) -> Option<&MorphTarget> {
        self.targets.iter().find(|t| t.name == name)
    }
}

/// Why a set could not be baked.
#[derive(Debug, Error)]
pub enum BakeError {
    /// The face cannot be played.
    #[error("the face cannot be played: {0}")]
    Engine(#[from] EngineError),
}

/// Bakes shapes given as FAP states: `(name, base, shape)`, the baked
/// displacement being the face at `shape` less the face at `base`.
pub fn bake(
    model: &FaceModel,
    shapes: &[(String, FapState, FapState)],
) -> Result<MorphSet, BakeError> {
    let engine = Engine::new(model)?;
    let mut rest = engine.new_output();
    engine.evaluate(&FapState::default(), &mut rest);
    // The mesh's neutral world matrix takes world positions back into the
    // coordinates its morph targets are in.
    let to_local: Vec<Mat4> = rest.mesh_world.iter().map(|w| w.inverse()).collect();
    let world_rest: Vec<Vec<Vec3>> = (0..model.meshes.len())
        .map(|m| rest.world_positions(m))
        .collect();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in world_rest.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let eps = if lo.x <= hi.x {
        BAKE_EPSILON * (hi - lo).length()
    } else {
        0.0
    };
    let mut out_base = engine.new_output();
    let mut out_shape = engine.new_output();
    let mut targets = Vec::with_capacity(shapes.len());
    for (name, base, shape) in shapes {
        engine.evaluate(base, &mut out_base);
        engine.evaluate(shape, &mut out_shape);
        let mut meshes = Vec::new();
        for (m, inv) in to_local.iter().enumerate() {
            let a = out_base.world_positions(m);
            let b = out_shape.world_positions(m);
            let mut vertices = Vec::new();
            let mut displacements = Vec::new();
            for (v, (pa, pb)) in a.iter().zip(&b).enumerate() {
                // In the neutral mesh's frame: a linear map, so the
                // difference of the two local positions.
                let d = inv.transform_point3(*pb) - inv.transform_point3(*pa);
                if (*pb - *pa).length() > eps {
                    vertices.push(v as u32);
                    displacements.push(d);
                }
            }
            if !vertices.is_empty() {
                meshes.push(MeshMorph {
                    mesh: m,
                    vertices,
                    displacements,
                });
            }
        }
        targets.push(MorphTarget {
            name: name.clone(),
            meshes,
        });
    }
    Ok(MorphSet { targets })
}

fn state_of(faps: &[(usize, f32)]) -> FapState {
    let mut s = FapState::default();
    for &(f, v) in faps {
        // The tables' numbers are low-level FAPs 3..=68.
        let _ = s.set_fap(f, s.fap(f) + v);
    }
    s
}

/// The 52 ARKit blendshapes of `model` ([`ARKIT`]), in ARKit's order.
pub fn arkit(model: &FaceModel) -> Result<MorphSet, BakeError> {
    let shapes: Vec<(String, FapState, FapState)> = ARKIT
        .iter()
        .map(|s| {
            let base = state_of(s.on_top_of);
            let both: Vec<(usize, f32)> = s.on_top_of.iter().chain(s.faps).copied().collect();
            (s.name.to_string(), base, state_of(&both))
        })
        .collect();
    bake(model, &shapes)
}

/// MPEG-4's six expressions of `model` at full intensity (FAP 2 at 63),
/// named as [`fat::expression::EXPRESSIONS`] names them (`joy`, `sadness`,
/// `anger`, `fear`, `disgust`, `surprise`): what VRM's emotion presets bind.
pub fn expressions(model: &FaceModel) -> Result<MorphSet, BakeError> {
    let shapes: Vec<(String, FapState, FapState)> = fat::expression::EXPRESSIONS
        .iter()
        .skip(1)
        .map(|e| {
            let mut s = FapState::default();
            s.expressions[usize::from(e.number)] = 1.0;
            (e.name.to_string(), FapState::default(), s)
        })
        .collect();
    bake(model, &shapes)
}

/// The 15 Oculus (OVR LipSync) visemes of `model`: `viseme_sil` (the
/// neutral face, no displacement) and MPEG-4's 14 at full weight, named as
/// [`fat::viseme::VISEMES`] names them (`viseme_PP` ... `viseme_U` is
/// MPEG-4's `viseme_ou`: OVR's `I`, `O`, `U` are MPEG-4's `ih`, `oh`, `ou`).
pub fn oculus(model: &FaceModel) -> Result<MorphSet, BakeError> {
    const OVR: [&str; 15] = [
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
        "viseme_U",
    ];
    let shapes: Vec<(String, FapState, FapState)> = OVR
        .iter()
        .enumerate()
        .map(|(v, name)| {
            let mut s = FapState::default();
            if v > 0 {
                s.visemes[v] = 1.0;
            }
            (name.to_string(), FapState::default(), s)
        })
        .collect();
    bake(model, &shapes)
}
