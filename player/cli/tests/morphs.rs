//! `facekit convert demo out.glb --morphs ...`: the ARKit and Oculus morph
//! target sets in the GLB, checked in the file itself, by the Khronos
//! glTF-Validator and by three.js GLTFLoader (the Node scripts of
//! `player/gltf/tests/js`).

use std::path::{Path, PathBuf};
use std::process::Command;

use facekit_test_support::node::GltfChecks;
use glam::Vec3;
use serde_json::Value;

/// Apple's `ARFaceAnchor.BlendShapeLocation` names, in ARKit's order.
const ARKIT: [&str; 52] = [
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

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("facekit-morphs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(name)
}

fn convert(out: &Path, morphs: &str) {
    let run = Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(["convert", "demo"])
        .arg(out)
        .args(["--morphs", morphs])
        .output()
        .expect("run facekit");
    assert!(
        run.status.success(),
        "convert --morphs {morphs}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// The JSON chunk and BIN chunk of a GLB.
fn chunks(bytes: &[u8]) -> (Value, &[u8]) {
    let u32_at =
        |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes")) as usize;
    assert_eq!(&bytes[0..4], b"glTF");
    let json_len = u32_at(12);
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).expect("glTF JSON");
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at);
    (json, &bytes[bin_at + 8..bin_at + 8 + bin_len])
}

/// The (index, value) pairs of a sparse VEC3 float accessor.
fn sparse(json: &Value, bin: &[u8], accessor: usize) -> Vec<(u32, Vec3)> {
    let a = &json["accessors"][accessor];
    assert!(a.get("bufferView").is_none(), "a morph target is sparse");
    let s = &a["sparse"];
    let n = s["count"].as_u64().expect("count") as usize;
    let view = |v: &Value| {
        let bv = &json["bufferViews"][v["bufferView"].as_u64().expect("view") as usize];
        let off = bv["byteOffset"].as_u64().unwrap_or(0) as usize
            + v["byteOffset"].as_u64().unwrap_or(0) as usize;
        &bin[off..]
    };
    assert_eq!(s["indices"]["componentType"], 5125, "u32 indices");
    let (idx, val) = (view(&s["indices"]), view(&s["values"]));
    let f = |o: usize| f32::from_le_bytes(val[o..o + 4].try_into().expect("4 bytes"));
    (0..n)
        .map(|i| {
            let k = u32::from_le_bytes(idx[4 * i..4 * i + 4].try_into().expect("4 bytes"));
            (k, Vec3::new(f(12 * i), f(12 * i + 4), f(12 * i + 8)))
        })
        .collect()
}

/// A morph target's POSITION displacements: (glTF vertex, delta).
type Moves = Vec<(u32, Vec3)>;

/// Per mesh: its target names and, in the same order, their displacements.
fn targets(json: &Value, bin: &[u8]) -> Vec<(Vec<String>, Vec<Moves>)> {
    json["meshes"]
        .as_array()
        .expect("meshes")
        .iter()
        .map(|m| {
            let names: Vec<String> = m["extras"]["targetNames"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|n| n.as_str().expect("name").to_string())
                        .collect()
                })
                .unwrap_or_default();
            let prim = &m["primitives"][0];
            let moves: Vec<Moves> = prim["targets"]
                .as_array()
                .map(|ts| {
                    ts.iter()
                        .map(|t| {
                            sparse(
                                json,
                                bin,
                                t["POSITION"].as_u64().expect("POSITION") as usize,
                            )
                        })
                        .collect()
                })
                .unwrap_or_default();
            assert_eq!(names.len(), moves.len(), "one name per target");
            (names, moves)
        })
        .collect()
}

#[test]
fn arkit_morphs_are_the_52_blendshapes_in_order_and_jaw_open_drops_the_jaw() {
    let file = scratch("arkit.glb");
    convert(&file, "arkit");
    let bytes = std::fs::read(&file).expect("GLB");
    let (json, bin) = chunks(&bytes);
    assert!(
        json.get("animations").is_none(),
        "arkit weights are not FAP-driven"
    );
    let meshes = targets(&json, bin);
    let mut jaw_down = 0.0f32;
    let mut jaw_moved = 0;
    for (names, moves) in &meshes {
        // Every mesh carries the whole set, in ARKit's order, nothing else.
        assert_eq!(names, &ARKIT, "targetNames");
        let jaw = &moves[ARKIT.iter().position(|n| *n == "jawOpen").expect("jawOpen")];
        for (_, d) in jaw.iter().filter(|(_, d)| d.length() > 0.0) {
            jaw_moved += 1;
            jaw_down += d.y;
        }
    }
    assert!(jaw_moved > 0, "jawOpen moves vertices");
    assert!(
        jaw_down < 0.0,
        "jawOpen moves the jaw down (-y): sum of dy {jaw_down}"
    );
    // The lowest-moving vertex of jawOpen goes down more than any goes up.
    let (lo, hi) = meshes
        .iter()
        .flat_map(|(_, m)| m[17].iter().map(|(_, d)| d.y))
        .fold((0.0f32, 0.0f32), |(lo, hi), y| (lo.min(y), hi.max(y)));
    assert!(-lo > hi, "jawOpen: down {lo}, up {hi}");

    if let Some(checks) = GltfChecks::find("arkit_morphs_are_the_52_blendshapes_in_order") {
        let (_, three) = checks.assert_valid_glb(&file);
        assert_eq!(three["morphTargets"], 52 * meshes.len(), "{three}");
        for names in three["meshMorphNames"].as_array().expect("names") {
            assert_eq!(
                names,
                &serde_json::json!(ARKIT.as_slice()),
                "three.js morphTargetDictionary"
            );
        }
    }
}

#[test]
fn oculus_visemes_follow_the_mpeg4_targets_and_viseme_sil_is_zero() {
    let file = scratch("all.glb");
    convert(&file, "all");
    let bytes = std::fs::read(&file).expect("GLB");
    let (json, bin) = chunks(&bytes);
    let meshes = targets(&json, bin);
    let mut aa_moves = false;
    for (names, moves) in &meshes {
        let sil = names
            .iter()
            .position(|n| n == "viseme_sil")
            .expect("viseme_sil");
        // MPEG-4 interval targets first, then the 52 ARKit, then the 15 visemes.
        assert_eq!(names.len(), sil + 15);
        assert_eq!(names[sil - 52..sil], ARKIT);
        assert_eq!(names.last().map(String::as_str), Some("viseme_U"));
        assert!(
            moves[sil].iter().all(|(_, d)| *d == Vec3::ZERO),
            "viseme_sil is the neutral face"
        );
        aa_moves |= moves[sil + 10].iter().any(|(_, d)| d.length() > 0.0);
        assert_eq!(names[sil + 10], "viseme_aa");
    }
    assert!(aa_moves, "viseme_aa opens the mouth");
    let mpeg4_targets = meshes.iter().map(|(n, _)| n.len() - 67).sum::<usize>();
    assert!(
        mpeg4_targets > 66,
        "all keeps the FAT targets: {mpeg4_targets}"
    );
    if let Some(checks) = GltfChecks::find("oculus_visemes_follow_the_mpeg4_targets") {
        checks.assert_valid_glb(&file);
    }
}
