//! The helpers of vrml-gltf's tests: fixtures, scratch folders, the GLB's
//! chunks and accessors, and the Node checks (glTF-Validator, three.js).

use std::path::{Path, PathBuf};
use std::process::Command;

use facekit_test_support as support;
use serde_json::Value;
use vrml_gltf::{ExportOptions, NoTextures, export_glb};

/// A fixture of `tests/data`.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The GLB of a VRML or X3D file with the default options, or the error as
/// text.
pub fn export_file(path: &Path) -> Result<vrml_gltf::Export, String> {
    let doc = fat::import::vrml::parse(&std::fs::read(path).unwrap(), &path.display().to_string())
        .map_err(|e| e.to_string())?;
    let scene = doc.scene().map_err(|e| e.to_string())?;
    export_glb(&scene, &ExportOptions::default(), &mut NoTextures).map_err(|e| e.to_string())
}

/// An empty scratch folder for `test` in this process.
pub fn out_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vrml-gltf-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `tests/js/check.mjs` over (glb, wrl) pairs: one report per pair.
pub fn check(test: &str, pairs: &[(PathBuf, Option<PathBuf>)]) -> Option<Vec<Value>> {
    support::node::require(
        test,
        &support::node::gltf_scripts_dir(),
        &["gltf-validator", "three"],
    )?;
    let list = std::env::temp_dir().join(format!("vrml-gltf-{test}-{}.list", std::process::id()));
    let text: String = pairs
        .iter()
        .map(|(g, w)| match w {
            Some(w) => format!("{}\t{}\n", g.display(), w.display()),
            None => format!("{}\n", g.display()),
        })
        .collect();
    std::fs::write(&list, text).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/check.mjs");
    let out = Command::new("node")
        .arg(&script)
        .arg(&list)
        .output()
        .expect("node runs");
    assert!(
        out.status.success(),
        "check.mjs failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reports: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(reports.len(), pairs.len());
    Some(reports)
}

/// The JSON chunk of a GLB.
pub fn glb_json(bytes: &[u8]) -> Value {
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

/// The binary chunk of a GLB.
pub fn glb_bin(bytes: &[u8]) -> &[u8] {
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let at = 20 + len;
    let bin_len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    &bytes[at + 8..at + 8 + bin_len]
}

/// A float accessor's values (dense or sparse over zeros), `width` floats each.
pub fn read_floats(json: &Value, bin: &[u8], accessor: usize, width: usize) -> Vec<Vec<f32>> {
    let a = &json["accessors"][accessor];
    let count = a["count"].as_u64().unwrap() as usize;
    let view = |v: &Value| {
        let view = &json["bufferViews"][v.as_u64().unwrap() as usize];
        let off = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = view["byteLength"].as_u64().unwrap() as usize;
        &bin[off..off + len]
    };
    let floats = |b: &[u8]| -> Vec<f32> {
        b.chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    if let Some(sparse) = a.get("sparse") {
        let mut out = vec![vec![0.0; width]; count];
        let idx = view(&sparse["indices"]["bufferView"]);
        let vals = floats(view(&sparse["values"]["bufferView"]));
        for (k, i) in idx.chunks(4).enumerate() {
            let i = u32::from_le_bytes(i.try_into().unwrap()) as usize;
            out[i] = vals[k * width..(k + 1) * width].to_vec();
        }
        out
    } else {
        floats(view(&a["bufferView"]))
            .chunks(width)
            .take(count)
            .map(<[f32]>::to_vec)
            .collect()
    }
}

/// Writes `bytes` as `name` in a scratch folder of `test`'s and runs the
/// checks on that file alone: its report, or `None` where the checks are
/// skipped (Node or its packages missing outside CI).
pub fn validate_one(test: &str, name: &str, bytes: &[u8]) -> Option<Value> {
    let glb = out_dir(test).join(name);
    std::fs::write(&glb, bytes).unwrap();
    check(test, &[(glb, None)]).map(|mut reports| reports.remove(0))
}

/// [`validate_one`], and the validator found neither errors nor warnings.
pub fn assert_valid_without_warnings(test: &str, name: &str, bytes: &[u8]) {
    if let Some(r) = validate_one(test, name, bytes) {
        assert_eq!(
            (r["errors"].as_u64(), r["warnings"].as_u64()),
            (Some(0), Some(0)),
            "{r}"
        );
    }
}
