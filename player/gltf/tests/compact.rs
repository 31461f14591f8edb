//! `facekit_gltf::compact`: quantised (KHR_mesh_quantization) and
//! meshopt-compressed (EXT_meshopt_compression) GLBs pass the Khronos
//! glTF-Validator, load in three.js (GLTFLoader with MeshoptDecoder), and
//! play the same face: at sampled times of the demo animation every vertex
//! is where the uncompressed GLB puts it, within the quantisation step
//! (`tests/js/morphs.mjs frame`).

use facekit_demo as demo;
use facekit_gltf::compact::{CompactError, Compaction, compact};
use facekit_gltf::{write_glb, write_glb_with_images};
use facekit_test_support::node::GltfChecks;
use player::Engine;
use serde_json::Value;

mod common;
use common::demo_animation;

fn json_of(bytes: &[u8]) -> Value {
    let glb = gltf::binary::Glb::from_slice(bytes).expect("a GLB");
    serde_json::from_slice(&glb.json).expect("glTF JSON")
}

fn frame(checks_dir: &std::path::Path, a: &std::path::Path, b: &std::path::Path, t: f32) -> Value {
    let out = std::process::Command::new("node")
        .arg(checks_dir.join("morphs.mjs"))
        .arg("frame")
        .arg(a)
        .arg(b)
        .arg(t.to_string())
        .output()
        .expect("run node");
    assert!(
        out.status.success(),
        "morphs.mjs frame failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON line")
}

#[test]
fn compact_demo_glbs_are_valid_and_play_the_same_face_in_three_js() {
    let test = "compact_demo_glbs_are_valid_and_play_the_same_face_in_three_js";
    let Some(checks) = GltfChecks::find(test) else {
        return;
    };
    let dir = facekit_test_support::node::gltf_scripts_dir();
    let scratch = std::env::temp_dir().join(format!("facekit-gltf-compact-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch dir");
    let face = demo::face();
    let engine = Engine::new(&face).expect("engine");
    let anim = demo_animation();
    let glb = write_glb(&face, &engine, Some(&anim)).expect("GLB");
    let plain = scratch.join("animated.glb");
    std::fs::write(&plain, &glb.bytes).expect("write");
    let duration = anim.recording.times().last().expect("samples");
    for (name, how) in [
        (
            "quantized",
            Compaction {
                quantize: true,
                meshopt: false,
            },
        ),
        (
            "meshopt",
            Compaction {
                quantize: false,
                meshopt: true,
            },
        ),
        ("compact", Compaction::ALL),
    ] {
        let done = compact(&glb.bytes, how).expect("compacts");
        let json = json_of(&done.bytes);
        let used = json["extensionsRequired"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert_eq!(
            used.iter().any(|e| e == "KHR_mesh_quantization"),
            how.quantize,
            "{name}: {used:?}"
        );
        assert_eq!(
            used.iter().any(|e| e == "EXT_meshopt_compression"),
            how.meshopt,
            "{name}: {used:?}"
        );
        if how.quantize {
            assert_eq!(done.summary.quantized_meshes, glb.summary.meshes, "{name}");
        }
        let file = scratch.join(format!("{name}.glb"));
        std::fs::write(&file, &done.bytes).expect("write");
        let (_, three) = checks.assert_valid_glb(&file);
        assert_eq!(
            three["morphTargets"], glb.summary.morph_targets,
            "{name}: {three}"
        );
        assert_eq!(
            three["animations"][0]["tracks"], glb.summary.animation_channels,
            "{name}: {three}"
        );
        // Frames across the sequence (its visemes, expressions, the jaw and
        // the head moving), not on sample times only.
        for k in 0..5 {
            let t = duration * (0.1 + 0.2 * k as f32) + 0.013;
            let r = frame(&dir, &plain, &file, t);
            eprintln!(
                "{name} at {t:.3} s: {} vertices, {} moved, {} active targets; largest distance {:e} of the face's size, {:.3} of the quantisation bound",
                r["vertices"],
                r["moved"],
                r["influences"],
                r["worst"].as_f64().unwrap_or(f64::NAN) / r["size"].as_f64().unwrap_or(1.0),
                r["worstOverBound"]
            );
            assert_eq!(r["vertices"], glb.summary.vertices, "{name}: {r}");
            assert!(
                r["moved"].as_u64().unwrap_or(0) > 100,
                "{name} at {t}: the face moves: {r}"
            );
            assert!(r["influences"].as_u64().unwrap_or(0) > 0, "{name}: {r}");
            let over = r["worstOverBound"].as_f64().expect("a number");
            assert!(over <= 1.0, "{name} at {t}: {r}");
            if !how.quantize {
                // Meshopt alone is lossless.
                assert!(
                    r["worst"].as_f64().expect("a number")
                        <= 1e-6 * r["size"].as_f64().unwrap_or(0.0),
                    "{name}: {r}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

#[test]
fn textures_and_unanimated_faces_compact_too() {
    let test = "textures_and_unanimated_faces_compact_too";
    let Some(checks) = GltfChecks::find(test) else {
        return;
    };
    let scratch =
        std::env::temp_dir().join(format!("facekit-gltf-compact-tex-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch dir");
    let mut face = demo::face();
    // The demo face has no texture coordinates: give its first mesh planar
    // ones (within [0, 1], so they quantise to 16 bits) and a texture.
    let mesh = &mut face.meshes[0];
    let (lo, hi) = mesh.positions.iter().fold(
        (
            glam::Vec3::splat(f32::INFINITY),
            glam::Vec3::splat(f32::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let span = (hi - lo).max(glam::Vec3::splat(1e-6));
    mesh.tex_coords = mesh
        .positions
        .iter()
        .map(|p| glam::Vec2::new((p.x - lo.x) / span.x, (p.y - lo.y) / span.y))
        .collect();
    mesh.material.texture = Some("skin.png".into());
    let mut images = facekit_gltf::Images::new();
    images.insert(
        "skin.png".into(),
        facekit_render::Image::filled(8, 8, [200, 120, 90])
            .to_png()
            .expect("PNG"),
    );
    let engine = Engine::new(&face).expect("engine");
    let glb = write_glb_with_images(&face, &engine, None, &images).expect("GLB");
    let before = json_of(&glb.bytes);
    let done = compact(&glb.bytes, Compaction::ALL).expect("compacts");
    let after = json_of(&done.bytes);
    assert_eq!(before["images"].as_array().map_or(0, Vec::len), 1);
    assert_eq!(after["images"].as_array().map_or(0, Vec::len), 1);
    let uv = after["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"]
        .as_u64()
        .expect("texture coordinates") as usize;
    assert_eq!(after["accessors"][uv]["componentType"], 5123, "16-bit");
    assert_eq!(after["accessors"][uv]["normalized"], true);
    assert!(after.get("animations").is_none(), "no animation made up");
    let file = scratch.join("static.glb");
    std::fs::write(&file, &done.bytes).expect("write");
    let (_, three) = checks.assert_valid_glb(&file);
    assert_eq!(
        three["textures"],
        before["textures"].as_array().map_or(0, Vec::len),
        "{three}"
    );
    let _ = std::fs::remove_dir_all(&scratch);
}

#[test]
fn what_cannot_be_compacted_is_an_error() {
    assert!(matches!(
        compact(b"not a GLB at all", Compaction::ALL),
        Err(CompactError::NotGlb(_))
    ));
    let face = demo::face();
    let engine = Engine::new(&face).expect("engine");
    let glb = write_glb(&face, &engine, None).expect("GLB");
    let once = compact(&glb.bytes, Compaction::ALL).expect("compacts");
    match compact(&once.bytes, Compaction::ALL) {
        Err(CompactError::Unsupported(why)) => assert!(why.contains("already"), "{why}"),
        other => panic!("compacting twice: {:?}", other.map(|c| c.summary)),
    }
    let truncated = &glb.bytes[..glb.bytes.len() / 2];
    assert!(compact(truncated, Compaction::ALL).is_err());
    // Counts and offsets past the BIN chunk, however large, are errors
    // before anything is allocated for them.
    for (field, value) in [
        ("count", serde_json::json!(1u64 << 40)),
        ("byteOffset", serde_json::json!(u64::MAX - 3)),
    ] {
        let mut json = json_of(&glb.bytes);
        json["accessors"][0][field] = value;
        let bad = glb_with_json(&glb.bytes, &json);
        match compact(&bad, Compaction::ALL) {
            Err(CompactError::Unsupported(why)) => assert!(why.contains("shorter"), "{why}"),
            other => panic!("{field}: {:?}", other.map(|c| c.summary)),
        }
    }
}

/// `glb` with its JSON chunk replaced by `json`.
fn glb_with_json(glb: &[u8], json: &Value) -> Vec<u8> {
    let parsed = gltf::binary::Glb::from_slice(glb).expect("a GLB");
    let mut text = serde_json::to_vec(json).expect("JSON");
    text.resize(text.len().div_ceil(4) * 4, b' ');
    gltf::binary::Glb {
        header: parsed.header,
        json: std::borrow::Cow::Owned(text),
        bin: parsed.bin,
    }
    .to_vec()
    .expect("GLB")
}

#[test]
fn compaction_without_options_keeps_the_data() {
    let face = demo::face();
    let engine = Engine::new(&face).expect("engine");
    let glb = write_glb(&face, &engine, None).expect("GLB");
    let same = compact(&glb.bytes, Compaction::default()).expect("rewrites");
    assert_eq!(same.summary.quantized_accessors, 0);
    assert_eq!(same.summary.meshopt_views, 0);
    let (a, b) = (json_of(&glb.bytes), json_of(&same.bytes));
    assert_eq!(
        a["accessors"].as_array().map(Vec::len),
        b["accessors"].as_array().map(Vec::len)
    );
    assert!(b.get("extensionsUsed").is_none());
}
