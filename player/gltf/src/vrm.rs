//! VRM 1.0 (`VRMC_vrm`) from a facekit GLB: the face's named morph targets
//! bound to VRM expressions, and the minimal humanoid skeleton VRM requires.
//!
//! VRM is a glTF 2.0 extension for avatars; a VRM file is a GLB whose JSON
//! carries `extensions.VRMC_vrm` (meta, humanoid, expressions, lookAt).
//! [`to_vrm`] takes a GLB written by [`crate::write_glb_with_options`] with
//! named targets (the Oculus visemes, ARKit's 52 blendshapes and MPEG-4's
//! six expressions, as `fat_compose::morph_sets` bakes them) and adds:
//! - **expressions** found by target name on every mesh that has the
//!   target: the five vowel presets `aa ih ou ee oh` from the Oculus visemes
//!   (`viseme_aa viseme_I viseme_U viseme_E viseme_O`), `blink` /
//!   `blinkLeft` / `blinkRight` from ARKit's `eyeBlinkLeft/Right`,
//!   `lookUp/Down/Left/Right` from ARKit's `eyeLook*` (both eyes), the
//!   emotions `happy angry sad surprised` from MPEG-4's `joy anger sadness
//!   surprise` (with `overrideMouth` and `overrideBlink` set to `blend`, so
//!   that joy plus `aa` does not over-open the mouth); every other named
//!   target (the other nine visemes, `fear`, `disgust`, the rest of ARKit's
//!   shapes) becomes a custom expression of its own name. `relaxed` and
//!   `neutral` have no MPEG-4 counterpart and are left out.
//! - **lookAt** of type `expression` (the eyes as morphs: the ARKit
//!   `eyeLook*` shapes are the eyeball rotations baked into vertex motion),
//!   with the range maps at the shapes' own angles.
//! - **a humanoid skeleton**: VRM requires hips, spine, head, and both arms
//!   and legs. A face has none of them, so joints are made in T-pose
//!   proportions to the face's height below the head, with nothing skinned
//!   to them; the face hangs rigidly from the `head` bone, whose origin is
//!   the face's head pivot (feature point 7.1), so that turning the head bone
//!   turns the face about the neck as FAPs 48-50 do.
//!
//! What VRM cannot hold: the FATs themselves (VRM binds fixed morph
//! targets with weights in 0..=1, not piecewise-linear tables over a FAP's
//! range, so a FAP beyond the baked shape's value is clamped), the
//! animation (VRM stores none), and the eyes, jaw and teeth as separately
//! turning parts (they move as baked morphs).

use std::borrow::Cow;
use std::collections::BTreeMap;

use glam::Vec3;
use serde_json::{Value, json};

use crate::{Glb, GltfError};

/// What [`to_vrm`] needs to know about the face besides the GLB.
#[derive(Clone, Debug, PartialEq)]
pub struct VrmOptions {
    /// `meta.name`: the avatar's name.
    pub name: String,
    /// `meta.authors` (VRM requires at least one).
    pub authors: Vec<String>,
    /// The centre of head rotation (feature point 7.1), in the GLB's world
    /// coordinates: the `head` bone's origin.
    pub head_pivot: Vec3,
    /// The face's height, which scales the synthesised body.
    pub face_height: f32,
    /// The point between the eyes, in world coordinates
    /// (`lookAt.offsetFromHeadBone` is taken from it).
    pub eyes: Vec3,
    /// The eyeball rotation, in degrees, that the `eyeLook*` targets show
    /// at weight 1: horizontal (in, out) and vertical (up, down).
    pub look_degrees: LookDegrees,
}

impl VrmOptions {
    /// The options for `model` (played by `engine`): its name, the head
    /// pivot, its height and the point between its eyes (the eyeball
    /// transforms' centres, or two thirds up the face when it has none),
    /// with the given look angles.
    pub fn for_face(
        model: &fat::FaceModel,
        engine: &player::Engine,
        look_degrees: LookDegrees,
    ) -> VrmOptions {
        let mut rest = engine.new_output();
        engine.evaluate(&player::FapState::default(), &mut rest);
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for m in 0..model.meshes.len() {
            for p in rest.world_positions(m) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let (lo, hi) = if lo.x <= hi.x {
            (lo, hi)
        } else {
            (Vec3::ZERO, Vec3::ONE)
        };
        let pivot = engine.head_pivot();
        let eye_centres: Vec<Vec3> = model
            .transforms
            .iter()
            .enumerate()
            .filter(|(_, t)| {
                matches!(
                    t.role,
                    fat::model::TransformRole::LeftEye | fat::model::TransformRole::RightEye
                )
            })
            .map(|(i, t)| rest.transforms[i].transform_point3(t.center))
            .collect();
        let eyes = if eye_centres.is_empty() {
            Vec3::new((lo.x + hi.x) / 2.0, lo.y + (hi.y - lo.y) * 2.0 / 3.0, hi.z)
        } else {
            eye_centres.iter().sum::<Vec3>() / eye_centres.len() as f32
        };
        VrmOptions {
            name: model.name.clone(),
            authors: vec!["facekit".to_owned()],
            head_pivot: pivot,
            face_height: hi.y - lo.y,
            eyes,
            look_degrees,
        }
    }
}

/// The angles the `eyeLook*` targets show at weight 1, in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookDegrees {
    /// `eyeLookIn*`: toward the nose.
    pub inner: f32,
    /// `eyeLookOut*`: away from the nose.
    pub outer: f32,
    /// `eyeLookUp*`.
    pub up: f32,
    /// `eyeLookDown*`.
    pub down: f32,
}

/// The VRM 1.0 preset expressions facekit fills, each with the named
/// targets it binds (all at weight 1).
pub const PRESETS: [(&str, &[&str]); 16] = [
    ("aa", &["viseme_aa"]),
    ("ih", &["viseme_I"]),
    ("ou", &["viseme_U"]),
    ("ee", &["viseme_E"]),
    ("oh", &["viseme_O"]),
    ("happy", &["joy"]),
    ("angry", &["anger"]),
    ("sad", &["sadness"]),
    ("surprised", &["surprise"]),
    ("blink", &["eyeBlinkLeft", "eyeBlinkRight"]),
    ("blinkLeft", &["eyeBlinkLeft"]),
    ("blinkRight", &["eyeBlinkRight"]),
    ("lookUp", &["eyeLookUpLeft", "eyeLookUpRight"]),
    ("lookDown", &["eyeLookDownLeft", "eyeLookDownRight"]),
    // VRM's left is the avatar's own left, as MPEG-4's and ARKit's: looking
    // left turns the left eye outward and the right eye inward.
    ("lookLeft", &["eyeLookOutLeft", "eyeLookInRight"]),
    ("lookRight", &["eyeLookInLeft", "eyeLookOutRight"]),
];

/// Preset names VRM defines (a custom expression may not take one).
const PRESET_NAMES: [&str; 18] = [
    "happy",
    "angry",
    "sad",
    "relaxed",
    "surprised",
    "aa",
    "ih",
    "ou",
    "ee",
    "oh",
    "blink",
    "blinkLeft",
    "blinkRight",
    "lookUp",
    "lookDown",
    "lookLeft",
    "lookRight",
    "neutral",
];

/// The emotion presets: they blend with, rather than add to, the mouth and
/// the eyelids.
const EMOTIONS: [&str; 4] = ["happy", "angry", "sad", "surprised"];

/// The humanoid: each bone's parent and its offset from the parent in
/// units of the face's height (VRM's T-pose: +y up, the avatar facing +z,
/// its left toward +x). `head` is placed at the head pivot; the rest hangs
/// below it.
const BONES: [(&str, Option<&str>, [f32; 3]); 17] = [
    ("hips", None, [0.0, 0.0, 0.0]),
    ("spine", Some("hips"), [0.0, 0.45, 0.0]),
    ("chest", Some("spine"), [0.0, 0.45, 0.0]),
    ("neck", Some("chest"), [0.0, 0.55, 0.0]),
    ("head", Some("neck"), [0.0, 0.25, 0.0]),
    ("leftUpperArm", Some("chest"), [0.7, 0.4, 0.0]),
    ("leftLowerArm", Some("leftUpperArm"), [1.2, 0.0, 0.0]),
    ("leftHand", Some("leftLowerArm"), [1.1, 0.0, 0.0]),
    ("rightUpperArm", Some("chest"), [-0.7, 0.4, 0.0]),
    ("rightLowerArm", Some("rightUpperArm"), [-1.2, 0.0, 0.0]),
    ("rightHand", Some("rightLowerArm"), [-1.1, 0.0, 0.0]),
    ("leftUpperLeg", Some("hips"), [0.4, -0.2, 0.0]),
    ("leftLowerLeg", Some("leftUpperLeg"), [0.0, -1.8, 0.0]),
    ("leftFoot", Some("leftLowerLeg"), [0.0, -1.7, 0.0]),
    ("rightUpperLeg", Some("hips"), [-0.4, -0.2, 0.0]),
    ("rightLowerLeg", Some("rightUpperLeg"), [0.0, -1.8, 0.0]),
    ("rightFoot", Some("rightLowerLeg"), [0.0, -1.7, 0.0]),
];

/// What a VRM written by [`to_vrm`] holds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct VrmSummary {
    /// The preset expressions filled (a preset whose targets the face
    /// lacks is left out).
    pub presets: Vec<String>,
    /// The custom expressions, by name.
    pub custom: Vec<String>,
    /// Humanoid bones made.
    pub bones: usize,
}

/// A VRM file in memory.
#[derive(Clone, Debug)]
pub struct Vrm {
    /// The whole file (a GLB).
    pub bytes: Vec<u8>,
    /// What it holds.
    pub summary: VrmSummary,
}

/// Why a GLB could not become a VRM.
#[derive(Debug, thiserror::Error)]
pub enum VrmError {
    /// The GLB could not be read back.
    #[error("the GLB could not be read: {0}")]
    Glb(#[from] gltf::Error),
    /// Its JSON is not what facekit writes.
    #[error("the GLB's JSON is not facekit's: {0}")]
    Layout(String),
    /// The face has none of the targets the vowel presets need.
    #[error(
        "the face has no viseme morph targets (viseme_aa ...): write the GLB with the Oculus set"
    )]
    NoVisemes,
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] GltfError),
}

impl From<serde_json::Error> for VrmError {
    fn from(e: serde_json::Error) -> Self {
        VrmError::Write(GltfError::Json(e))
    }
}

/// A morph target of a mesh node: its name and whether it moves the mesh
/// at all (every mesh carries the whole named set, zero where a shape
/// does not reach it; VRM binds only the ones that move).
struct NodeTarget {
    name: String,
    moves: bool,
}

/// The morph targets of each mesh node: node index -> targets in target
/// order (names from `mesh.extras.targetNames`, motion from the POSITION
/// accessors' bounds).
fn mesh_node_targets(root: &Value) -> Result<BTreeMap<usize, Vec<NodeTarget>>, VrmError> {
    let nodes = root["nodes"]
        .as_array()
        .ok_or_else(|| VrmError::Layout("no nodes".into()))?;
    let meshes = root["meshes"].as_array().cloned().unwrap_or_default();
    let mut out = BTreeMap::new();
    for (i, node) in nodes.iter().enumerate() {
        let Some(m) = node["mesh"].as_u64() else {
            continue;
        };
        let mesh = meshes.get(m as usize).ok_or_else(|| {
            VrmError::Layout(format!("node {i} names mesh {m}, which is missing"))
        })?;
        let names = mesh["extras"]["targetNames"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let morphs = mesh["primitives"][0]["targets"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let moves = |k: usize| -> bool {
            let Some(a) = morphs.get(k).and_then(|t| t["POSITION"].as_u64()) else {
                return false;
            };
            let accessor = &root["accessors"][a as usize];
            ["min", "max"].iter().any(|b| {
                accessor[*b]
                    .as_array()
                    .is_some_and(|v| v.iter().any(|x| x.as_f64().unwrap_or(0.0) != 0.0))
            })
        };
        let targets = names
            .iter()
            .enumerate()
            .map(|(k, n)| NodeTarget {
                name: n.as_str().unwrap_or_default().to_owned(),
                moves: moves(k),
            })
            .collect();
        out.insert(i, targets);
    }
    Ok(out)
}

/// Turns `glb` (written by [`crate::write_glb_with_options`] with named
/// targets) into a VRM 1.0 file: see the module documentation.
pub fn to_vrm(glb: &Glb, options: &VrmOptions) -> Result<Vrm, VrmError> {
    let parsed = gltf::binary::Glb::from_slice(&glb.bytes)?;
    let mut root: Value = serde_json::from_slice(&parsed.json)?;
    let targets = mesh_node_targets(&root)?;

    // Expressions, by target name.
    let binds = |names: &[&str]| -> Vec<Value> {
        let mut out = Vec::new();
        for (node, list) in &targets {
            for name in names {
                if let Some(index) = list.iter().position(|t| t.moves && t.name == *name) {
                    out.push(json!({"node": node, "index": index, "weight": 1.0}));
                }
            }
        }
        out
    };
    let mut preset = serde_json::Map::new();
    let mut summary = VrmSummary::default();
    let mut bound: Vec<&str> = Vec::new();
    for (name, names) in PRESETS {
        let b = binds(names);
        if b.is_empty() {
            continue;
        }
        bound.extend(names);
        let mut e = json!({
            "morphTargetBinds": b,
            "isBinary": false,
            "overrideBlink": "none",
            "overrideLookAt": "none",
            "overrideMouth": "none",
        });
        if EMOTIONS.contains(&name) {
            e["overrideBlink"] = json!("blend");
            e["overrideMouth"] = json!("blend");
        }
        if name.starts_with("blink") {
            // Blinking overrides looking: closed lids do not look around.
            e["overrideLookAt"] = json!("block");
        }
        preset.insert(name.to_owned(), e);
        summary.presets.push(name.to_owned());
    }
    if !summary.presets.iter().any(|p| p == "aa") {
        return Err(VrmError::NoVisemes);
    }
    let mut custom = serde_json::Map::new();
    let mut seen: Vec<&String> = Vec::new();
    for list in targets.values() {
        for NodeTarget { name, moves } in list {
            // A target that moves nothing (`viseme_sil`, the neutral face,
            // or a shape the face cannot show) binds nothing.
            if !moves || bound.contains(&name.as_str()) || seen.contains(&name) {
                continue;
            }
            seen.push(name);
            let custom_name = if PRESET_NAMES.contains(&name.as_str()) {
                format!("facekit_{name}")
            } else {
                name.clone()
            };
            custom.insert(
                custom_name.clone(),
                json!({
                    "morphTargetBinds": binds(&[name.as_str()]),
                    "isBinary": false,
                    "overrideBlink": "none",
                    "overrideLookAt": "none",
                    "overrideMouth": "none",
                }),
            );
            summary.custom.push(custom_name);
        }
    }

    // The skeleton: bones appended to the nodes; the old scene roots hang
    // from a `face` node under the head, offset so that nothing moves.
    let nodes = root["nodes"]
        .as_array_mut()
        .ok_or_else(|| VrmError::Layout("no nodes".into()))?;
    let first = nodes.len();
    let h = options.face_height.max(f32::MIN_POSITIVE);
    // World positions: the head at the pivot, the rest from the offsets.
    let mut world: BTreeMap<&str, Vec3> = BTreeMap::new();
    let head_from_hips: Vec3 = ["spine", "chest", "neck", "head"]
        .iter()
        .map(|b| Vec3::from(BONES.iter().find(|x| x.0 == *b).expect("bone").2) * h)
        .sum();
    for (name, parent, offset) in BONES {
        let p = match parent {
            None => options.head_pivot - head_from_hips,
            Some(parent) => world[parent] + Vec3::from(offset) * h,
        };
        world.insert(name, p);
    }
    let index_of = |name: &str| first + BONES.iter().position(|b| b.0 == name).expect("bone");
    let face_node = first + BONES.len();
    for (name, parent, _) in BONES {
        let local = world[name] - parent.map_or(Vec3::ZERO, |p| world[p]);
        let mut children: Vec<usize> = BONES
            .iter()
            .filter(|b| b.1 == Some(name))
            .map(|b| index_of(b.0))
            .collect();
        if name == "head" {
            children.push(face_node);
        }
        let mut node = json!({"name": name, "translation": local.to_array()});
        if !children.is_empty() {
            node["children"] = json!(children);
        }
        nodes.push(node);
    }
    let scene = root["scene"].as_u64().unwrap_or(0) as usize;
    let old_roots: Vec<Value> = root["scenes"][scene]["nodes"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let nodes = root["nodes"].as_array_mut().expect("checked above");
    nodes.push(json!({
        "name": "face",
        "translation": (-options.head_pivot).to_array(),
        "children": old_roots,
    }));
    if root["scenes"].as_array().is_none_or(|s| s.is_empty()) {
        root["scenes"] = json!([{}]);
    }
    root["scenes"][scene]["nodes"] = json!([index_of("hips")]);
    root["scene"] = json!(scene);
    let human_bones: serde_json::Map<String, Value> = BONES
        .iter()
        .map(|b| (b.0.to_owned(), json!({"node": index_of(b.0)})))
        .collect();
    summary.bones = BONES.len();

    let look = options.look_degrees;
    let range = |deg: f32| json!({"inputMaxValue": deg.max(1.0), "outputScale": 1.0});
    let vrm = json!({
        "specVersion": "1.0",
        "meta": {
            "name": options.name,
            "version": env!("CARGO_PKG_VERSION"),
            "authors": options.authors,
            "licenseUrl": "https://vrm.dev/licenses/1.0/",
            "avatarPermission": "onlyAuthor",
            "commercialUsage": "personalNonProfit",
            "allowExcessivelyViolentUsage": false,
            "allowExcessivelySexualUsage": false,
            "allowPoliticalOrReligiousUsage": false,
            "allowAntisocialOrHateUsage": false,
            "creditNotation": "required",
            "allowRedistribution": false,
            "modification": "prohibited",
        },
        "humanoid": {"humanBones": human_bones},
        "expressions": {"preset": preset, "custom": custom},
        "lookAt": {
            "type": "expression",
            "offsetFromHeadBone": (options.eyes - options.head_pivot).to_array(),
            "rangeMapHorizontalInner": range(look.inner),
            "rangeMapHorizontalOuter": range(look.outer),
            "rangeMapVerticalDown": range(look.down),
            "rangeMapVerticalUp": range(look.up),
        },
    });
    root["extensions"]["VRMC_vrm"] = vrm;
    let used = root["extensionsUsed"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    if !used.iter().any(|u| u == "VRMC_vrm") {
        let mut used = used;
        used.push(json!("VRMC_vrm"));
        root["extensionsUsed"] = json!(used);
    }

    let json_bytes = serde_json::to_vec(&root)?;
    let out = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: Cow::Owned(json_bytes),
        bin: parsed.bin.map(|b| Cow::Owned(b.into_owned())),
    };
    let bytes = out.to_vec().map_err(GltfError::from)?;
    if bytes.len() as u64 > u64::from(u32::MAX) {
        return Err(GltfError::TooLarge(bytes.len() as u64).into());
    }
    Ok(Vrm { bytes, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look() -> LookDegrees {
        LookDegrees {
            inner: 30.0,
            outer: 30.0,
            up: 20.0,
            down: 20.0,
        }
    }

    #[test]
    fn a_face_without_viseme_targets_is_refused_by_name() {
        let face = facekit_demo::face();
        let engine = player::Engine::new(&face).unwrap();
        let glb = crate::write_glb(&face, &engine, None).unwrap();
        let options = VrmOptions::for_face(&face, &engine, look());
        let e = to_vrm(&glb, &options).unwrap_err();
        assert!(matches!(e, VrmError::NoVisemes), "{e}");
        assert!(e.to_string().contains("viseme_aa"), "{e}");
    }

    #[test]
    fn options_put_the_eyes_above_the_head_pivot() {
        let face = facekit_demo::face();
        let engine = player::Engine::new(&face).unwrap();
        let o = VrmOptions::for_face(&face, &engine, look());
        assert!(o.face_height > 0.0);
        assert!(o.eyes.y > o.head_pivot.y, "{o:?}");
        assert_eq!(o.name, face.name);
    }

    #[test]
    fn not_a_glb_is_an_error() {
        let glb = Glb {
            bytes: b"not a glb".to_vec(),
            summary: Default::default(),
        };
        let options = VrmOptions::for_face(
            &facekit_demo::face(),
            &player::Engine::new(&facekit_demo::face()).unwrap(),
            look(),
        );
        assert!(matches!(to_vrm(&glb, &options), Err(VrmError::Glb(_))));
    }
}
