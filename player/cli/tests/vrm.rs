//! `facekit convert demo out.vrm`: a VRM 1.0 avatar, checked in the file
//! (the `VRMC_vrm` extension as the VRM 1.0 specification requires it), by
//! the Khronos glTF-Validator, and by loading it with `@pixiv/three-vrm`
//! under Node (`player/gltf/tests/js/vrm-load.mjs`), where setting each
//! expression must move the face.

use std::path::{Path, PathBuf};
use std::process::Command;

use facekit_test_support::node::{self, GltfChecks};
use serde_json::Value;

/// VRM 1.0's required humanoid bones (VRMC_vrm-1.0/humanoid.md).
const REQUIRED_BONES: [&str; 15] = [
    "hips",
    "spine",
    "head",
    "leftUpperLeg",
    "leftLowerLeg",
    "leftFoot",
    "rightUpperLeg",
    "rightLowerLeg",
    "rightFoot",
    "leftUpperArm",
    "leftLowerArm",
    "leftHand",
    "rightUpperArm",
    "rightLowerArm",
    "rightHand",
];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("facekit-vrm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(name)
}

fn facekit(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .arg(out)
        .output()
        .expect("run facekit")
}

/// The JSON chunk of a GLB.
fn json_of(bytes: &[u8]) -> Value {
    assert_eq!(&bytes[0..4], b"glTF");
    let len = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).expect("glTF JSON")
}

/// The demo face as a VRM, written once for the tests of this file.
fn demo_vrm() -> &'static (PathBuf, Value) {
    static VRM: std::sync::OnceLock<(PathBuf, Value)> = std::sync::OnceLock::new();
    VRM.get_or_init(|| {
        let out = scratch("demo.vrm");
        let run = facekit(&["convert", "demo"], &out);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let json = json_of(&std::fs::read(&out).expect("the VRM"));
        (out, json)
    })
}

#[test]
fn the_vrm_extension_has_what_vrm_1_0_requires() {
    let (_, json) = demo_vrm();
    assert!(
        json["extensionsUsed"]
            .as_array()
            .is_some_and(|u| u.iter().any(|e| e == "VRMC_vrm"))
    );
    let vrm = &json["extensions"]["VRMC_vrm"];
    assert_eq!(vrm["specVersion"], "1.0");
    assert_eq!(vrm["meta"]["name"], "facekit demo head");
    assert_eq!(vrm["meta"]["licenseUrl"], "https://vrm.dev/licenses/1.0/");
    assert!(
        !vrm["meta"]["authors"]
            .as_array()
            .expect("authors")
            .is_empty()
    );
    let nodes = json["nodes"].as_array().expect("nodes");
    let bones = &vrm["humanoid"]["humanBones"];
    for bone in REQUIRED_BONES {
        let node = bones[bone]["node"]
            .as_u64()
            .unwrap_or_else(|| panic!("no {bone}"));
        let n = &nodes[node as usize];
        // Every humanoid bone needs a positive scale (none given is 1).
        assert!(
            n.get("scale").is_none_or(|s| s
                .as_array()
                .expect("scale")
                .iter()
                .all(|v| v.as_f64().expect("number") > 0.0)),
            "{bone}: {n}"
        );
    }
    // The five vowels bind the Oculus visemes, the emotions MPEG-4's
    // expressions, blink both eyelids; every bind names an existing target.
    let preset = &vrm["expressions"]["preset"];
    for (expression, target) in [
        ("aa", "viseme_aa"),
        ("ih", "viseme_I"),
        ("ou", "viseme_U"),
        ("ee", "viseme_E"),
        ("oh", "viseme_O"),
        ("happy", "joy"),
        ("angry", "anger"),
        ("sad", "sadness"),
        ("surprised", "surprise"),
        ("blink", "eyeBlinkLeft"),
    ] {
        let binds = preset[expression]["morphTargetBinds"]
            .as_array()
            .unwrap_or_else(|| panic!("no {expression}"));
        assert!(!binds.is_empty(), "{expression}");
        let names: Vec<&str> = binds
            .iter()
            .map(|b| {
                let node = &nodes[b["node"].as_u64().expect("node") as usize];
                let mesh = &json["meshes"][node["mesh"].as_u64().expect("a mesh node") as usize];
                mesh["extras"]["targetNames"][b["index"].as_u64().expect("index") as usize]
                    .as_str()
                    .expect("a named target")
            })
            .collect();
        assert!(names.contains(&target), "{expression}: {names:?}");
    }
    assert_eq!(preset["happy"]["overrideMouth"], "blend");
    // The rest are custom, never under a preset's name.
    let custom = vrm["expressions"]["custom"].as_object().expect("custom");
    for name in ["viseme_PP", "fear", "disgust", "jawOpen", "mouthSmileLeft"] {
        assert!(custom.contains_key(name), "custom {name}");
    }
    assert!(
        !custom.contains_key("viseme_sil"),
        "the neutral face binds nothing"
    );
    assert_eq!(vrm["lookAt"]["type"], "expression");
}

#[test]
fn the_face_stays_where_it_was_under_the_head_bone() {
    // hips -> spine -> chest -> neck -> head -> face: the translations add
    // up to zero, so the old scene roots keep their world placement.
    let (_, json) = demo_vrm();
    let nodes = json["nodes"].as_array().expect("nodes");
    let scene = &json["scenes"][json["scene"].as_u64().unwrap_or(0) as usize];
    let roots = scene["nodes"].as_array().expect("roots");
    assert_eq!(roots.len(), 1, "one root, the hips");
    let mut node = roots[0].as_u64().expect("index") as usize;
    let mut sum = [0.0f64; 3];
    let mut path = Vec::new();
    for next in ["spine", "chest", "neck", "head", "face"] {
        let n = &nodes[node];
        path.push(n["name"].as_str().unwrap_or("?").to_owned());
        for (s, t) in sum.iter_mut().zip(n["translation"].as_array().expect("t")) {
            *s += t.as_f64().expect("number");
        }
        node = n["children"]
            .as_array()
            .expect("children")
            .iter()
            .map(|c| c.as_u64().expect("index") as usize)
            .find(|&c| nodes[c]["name"] == next)
            .unwrap_or_else(|| panic!("{next} under {path:?}"));
    }
    let face = &nodes[node];
    for (s, t) in sum
        .iter_mut()
        .zip(face["translation"].as_array().expect("t"))
    {
        *s += t.as_f64().expect("number");
    }
    assert!(sum.iter().all(|s| s.abs() < 1e-4), "{sum:?}");
    assert!(
        !face["children"]
            .as_array()
            .expect("the old roots")
            .is_empty(),
        "the face's nodes hang from the face node"
    );
}

#[test]
fn the_khronos_validator_finds_no_error_or_warning() {
    let Some(checks) = GltfChecks::find("the_khronos_validator_finds_no_error_or_warning") else {
        return;
    };
    let (path, _) = demo_vrm();
    let report = checks.validate(path);
    assert_eq!(report["errors"], 0, "{report}");
    assert_eq!(report["warnings"], 0, "{report}");
}

#[test]
fn three_vrm_loads_it_and_every_expression_moves_the_face() {
    let test = "three_vrm_loads_it_and_every_expression_moves_the_face";
    let Some(checks) = GltfChecks::find(test) else {
        return;
    };
    if node::require(test, &node::gltf_scripts_dir(), &["@pixiv/three-vrm"]).is_none() {
        return;
    }
    let (path, _) = demo_vrm();
    let loaded = checks.run("vrm-load.mjs", path);
    assert_eq!(loaded["vrm"], true, "{loaded}");
    assert_eq!(loaded["metaVersion"], "1", "{loaded}");
    let expressions: Vec<&str> = loaded["expressions"]
        .as_array()
        .expect("expressions")
        .iter()
        .map(|e| e.as_str().expect("name"))
        .collect();
    for name in [
        "aa",
        "ih",
        "ou",
        "ee",
        "oh",
        "happy",
        "sad",
        "angry",
        "surprised",
        "blink",
        "lookLeft",
        "jawOpen",
    ] {
        assert!(expressions.contains(&name), "{name}: {expressions:?}");
    }
    for (name, moved) in loaded["moved"].as_object().expect("moved") {
        assert!(
            moved.as_f64().expect("number") > 0.0,
            "{name} moves no morph target: {loaded}"
        );
    }
    assert_eq!(
        loaded["bones"].as_array().expect("bones").len(),
        7,
        "{loaded}"
    );
    assert!(
        loaded["meshesUnderHead"].as_u64().expect("count") > 0,
        "the face turns with the head bone: {loaded}"
    );
    assert_eq!(loaded["lookAt"], "VRMLookAtExpressionApplier");
}

#[test]
fn morphs_do_not_apply_to_a_vrm_and_say_so() {
    let out = scratch("refused.vrm");
    let run = facekit(&["convert", "demo", "--morphs", "arkit"], &out);
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("a .vrm carries its own set"), "{stderr}");
    assert!(!out.exists(), "nothing written");
}
