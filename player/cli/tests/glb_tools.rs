//! The GLBs `facekit convert` writes, through the tools users pass them
//! through and over the wire:
//! - `gltf-transform optimize` (npm `@gltf-transform/cli`) and `gltfpack`
//!   (npm `gltfpack`) keep every morph target with its name, moving the same
//!   vertices by the same amounts (`player/gltf/tests/js/morphs.mjs survive`,
//!   three.js GLTFLoader reading both files);
//! - `convert --compact` (KHR_mesh_quantization + EXT_meshopt_compression)
//!   makes the demo face at most 1 MB gzipped, passes the Khronos
//!   glTF-Validator, loads in three.js with every target named, and in the
//!   web player's reader (`player/web/js/glb.js`, `tests/js/web-glb.mjs`).
//!
//! The npm packages are installed by `scripts/install-test-deps` into
//! `player/gltf/tests/js`; missing, the tests fail under `CI`.

use std::path::{Path, PathBuf};
use std::process::Command;

use facekit_test_support::node::{self, GltfChecks};
use serde_json::Value;

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("facekit-glb-tools-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn facekit(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("run facekit")
}

fn convert(model: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["convert", model, out.to_str().expect("UTF-8 path")];
    args.extend_from_slice(extra);
    let run = facekit(&args);
    assert!(
        run.status.success(),
        "facekit {args:?}: {}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
}

/// The tools and the check script, or `None` (a failure under `CI`).
fn tools(test: &str) -> Option<PathBuf> {
    let dir = node::gltf_scripts_dir();
    node::require(test, &dir, &["three", "@gltf-transform/cli", "gltfpack"])?;
    Some(dir)
}

/// Runs a tool from the scripts' `node_modules/.bin`.
fn run_tool(dir: &Path, tool: &str, args: &[&str]) {
    let out = Command::new(dir.join("node_modules/.bin").join(tool))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {tool}: {e}"));
    assert!(
        out.status.success(),
        "{tool} {args:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `node morphs.mjs ARGS`, its one JSON line.
fn morphs(dir: &Path, args: &[&str]) -> Value {
    let out = Command::new("node")
        .arg(dir.join("morphs.mjs"))
        .args(args)
        .output()
        .expect("run node");
    assert!(
        out.status.success(),
        "morphs.mjs {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "morphs.mjs printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

#[derive(Clone, Copy, PartialEq)]
enum Tool {
    /// `gltf-transform optimize` as users run it: its simplifier decimates
    /// the mesh, so removed vertices are allowed, nothing else.
    Optimize,
    /// `gltf-transform optimize --simplify false`: every vertex kept.
    OptimizeKeepingGeometry,
    Gltfpack,
}

/// Converts `model`, passes it through `tool` and checks that every morph
/// target survived; returns the report.
fn survives(test: &str, model: &str, extra: &[&str], tool: Tool, min_targets: u64) {
    let Some(dir) = tools(test) else { return };
    let work = scratch(test);
    let before = work.join("before.glb");
    let after = work.join("after.glb");
    convert(model, &before, extra);
    let (b, a) = (before.to_str().unwrap(), after.to_str().unwrap());
    match tool {
        Tool::Optimize => run_tool(&dir, "gltf-transform", &["optimize", b, a]),
        Tool::OptimizeKeepingGeometry => run_tool(
            &dir,
            "gltf-transform",
            &["optimize", b, a, "--simplify", "false"],
        ),
        Tool::Gltfpack => run_tool(&dir, "gltfpack", &["-i", b, "-o", a]),
    }
    let r = morphs(&dir, &["survive", b, a]);
    eprintln!(
        "{test}: {} targets by name ({} moving), {} vertices removed by the tool, {} moving otherwise, {} moving where they did not; {} -> {} bytes",
        r["targets"],
        r["moving"],
        r["absentVertices"],
        r["wrongVertices"],
        r["gainedVertices"],
        std::fs::metadata(&before).map_or(0, |m| m.len()),
        std::fs::metadata(&after).map_or(0, |m| m.len()),
    );
    assert!(
        r["targets"].as_u64().unwrap_or(0) >= min_targets,
        "{test}: only {} named targets before the tool: {r}",
        r["targets"]
    );
    assert!(
        r["moving"].as_u64().unwrap_or(0) * 10 >= r["targets"].as_u64().unwrap_or(0) * 9,
        "{test}: most targets move vertices: {r}"
    );
    assert_eq!(
        r["missing"],
        Value::Array(vec![]),
        "{test}: names lost: {r}"
    );
    assert_eq!(
        r["extra"],
        Value::Array(vec![]),
        "{test}: unnamed or new targets: {r}"
    );
    assert_eq!(r["targetsAfter"], r["targets"], "{test}: {r}");
    assert_eq!(r["wrongVertices"], 0, "{test}: deltas lost or moved: {r}");
    assert_eq!(
        r["gainedVertices"], 0,
        "{test}: motion the face did not have: {r}"
    );
    if tool != Tool::Optimize {
        assert_eq!(r["absentVertices"], 0, "{test}: vertices removed: {r}");
    }
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn the_demo_glb_survives_gltf_transform_optimize() {
    survives(
        "the_demo_glb_survives_gltf_transform_optimize",
        "demo",
        &[],
        Tool::Optimize,
        150,
    );
}

#[test]
fn the_demo_glb_survives_gltf_transform_optimize_without_simplification_exactly() {
    survives(
        "the_demo_glb_survives_gltf_transform_optimize_without_simplification_exactly",
        "demo",
        &[],
        Tool::OptimizeKeepingGeometry,
        150,
    );
}

#[test]
fn the_demo_glb_survives_gltfpack() {
    survives(
        "the_demo_glb_survives_gltfpack",
        "demo",
        &[],
        Tool::Gltfpack,
        150,
    );
}

#[test]
fn arkit_and_oculus_names_survive_gltfpack() {
    survives(
        "arkit_and_oculus_names_survive_gltfpack",
        "demo",
        &["--morphs", "all"],
        Tool::Gltfpack,
        150 + 52 + 15,
    );
}

fn candide3(test: &str) -> Option<String> {
    let root = facekit_test_support::corpus::root(test)?;
    Some(
        root.join("faces/candide3/candide3-v3.1.6.wfm")
            .display()
            .to_string(),
    )
}

#[test]
fn the_candide3_glb_survives_gltf_transform_optimize_and_gltfpack() {
    let test = "the_candide3_glb_survives_gltf_transform_optimize_and_gltfpack";
    let Some(model) = candide3(test) else { return };
    survives(test, &model, &[], Tool::Optimize, 100);
    survives(test, &model, &[], Tool::Gltfpack, 100);
}

fn gzip_size(dir: &Path, file: &Path) -> (u64, u64) {
    let r = morphs(dir, &["gzip", file.to_str().unwrap()]);
    (
        r["bytes"].as_u64().expect("bytes"),
        r["gzip"].as_u64().expect("gzip"),
    )
}

#[test]
fn convert_compact_makes_the_demo_face_at_most_a_megabyte_over_the_wire() {
    let test = "convert_compact_makes_the_demo_face_at_most_a_megabyte_over_the_wire";
    let Some(checks) = GltfChecks::find(test) else {
        return;
    };
    let Some(dir) = tools(test) else { return };
    let work = scratch(test);
    let plain = work.join("demo.glb");
    let quantized = work.join("demo-quantized.glb");
    let compact = work.join("demo-compact.glb");
    convert("demo", &plain, &[]);
    convert("demo", &quantized, &["--quantize"]);
    convert("demo", &compact, &["--compact"]);
    let sizes: Vec<(u64, u64)> = [&plain, &quantized, &compact]
        .iter()
        .map(|f| gzip_size(&dir, f))
        .collect();
    eprintln!(
        "demo face GLB: plain {} bytes ({} gzipped), --quantize {} ({}), --compact {} ({})",
        sizes[0].0, sizes[0].1, sizes[1].0, sizes[1].1, sizes[2].0, sizes[2].1
    );
    assert!(
        sizes[2].1 <= 1_000_000,
        "--compact: {} bytes gzipped",
        sizes[2].1
    );
    assert!(sizes[2].0 * 4 < sizes[0].0, "{sizes:?}");
    for file in [&plain, &quantized, &compact] {
        let (_, three) = checks.assert_valid_glb(file);
        assert_eq!(three["morphTargets"], 436, "{}: {three}", file.display());
        assert_eq!(three["vertices"], 18580, "{}: {three}", file.display());
    }
    // The compact face moves as the plain one: every target with its name,
    // the same vertices (matched by position), the same deltas.
    let r = morphs(
        &dir,
        &[
            "survive",
            plain.to_str().unwrap(),
            compact.to_str().unwrap(),
        ],
    );
    assert_eq!(r["missing"], Value::Array(vec![]), "{r}");
    assert_eq!(r["absentVertices"], 0, "{r}");
    assert_eq!(r["wrongVertices"], 0, "{r}");
    assert_eq!(r["gainedVertices"], 0, "{r}");
    // The web player reads it too: glb.js's meshopt decoders give every
    // view's bytes as meshoptimizer's own decoder does, and the face it hands
    // the engine is the quantised GLB's.
    let out = Command::new("node")
        .arg(dir.join("web-glb.mjs"))
        .arg(&compact)
        .arg(&quantized)
        .output()
        .expect("run node");
    assert!(
        out.status.success(),
        "web-glb.mjs: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let web: Value = serde_json::from_slice(&out.stdout).expect("one JSON line");
    assert!(web["views"].as_u64().unwrap_or(0) > 436, "{web}");
    assert_eq!(web["triangles"], 25, "one index view a mesh: {web}");
    assert_eq!(web["mismatched"], 0, "{web}");
    assert_eq!(web["faceBytes"], web["quantisedFaceBytes"], "{web}");
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn compaction_flags_refuse_what_is_not_one_glb() {
    let work = scratch("compaction_flags_refuse_what_is_not_one_glb");
    let wrl = work.join("demo.wrl");
    let run = facekit(&["convert", "demo", wrl.to_str().unwrap(), "--compact"]);
    assert_eq!(run.status.code(), Some(2), "a usage error");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("write a .glb"), "{err}");
    assert!(!wrl.exists(), "nothing written");
    let run = facekit(&[
        "convert",
        "--batch",
        work.to_str().unwrap(),
        work.join("out").to_str().unwrap(),
        "--meshopt",
    ]);
    assert_eq!(run.status.code(), Some(2), "a usage error");
    assert!(!work.join("out").exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&work);
}
