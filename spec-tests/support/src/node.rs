//! Node checks: the Khronos glTF-Validator and three.js GLTFLoader scripts
//! (`validate.mjs`, `three-load.mjs`, npm packages installed by
//! `scripts/install-test-deps`), and finding Node with a folder's npm
//! packages for other scripts.
//!
//! A missing `node` or package fails the test when `CI` is set; otherwise
//! the test notes it skipped.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Where the glTF check scripts and their `node_modules` live.
pub fn gltf_scripts_dir() -> PathBuf {
    crate::workspace_root().join("player/gltf/tests/js")
}

/// `Ok` when `node` runs and `dir/node_modules` holds every package of
/// `packages`; otherwise what is missing.
pub fn available(dir: &Path, packages: &[&str]) -> Result<(), String> {
    let node_ok = Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !node_ok {
        return Err("`node` is not on PATH".into());
    }
    let missing: Vec<&str> = packages
        .iter()
        .copied()
        .filter(|m| !dir.join("node_modules").join(m).is_dir())
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "npm packages {} are not installed in {}",
            missing.join(", "),
            dir.display()
        ))
    }
}

/// `Some(())` when Node and `packages` are there; `None` after a note, or a
/// panic under `CI`, when not.
pub fn require(test: &str, dir: &Path, packages: &[&str]) -> Option<()> {
    match available(dir, packages) {
        Ok(()) => Some(()),
        Err(why) => {
            crate::skip_or_fail(
                test,
                &format!("{why} (run scripts/install-test-deps)"),
                crate::in_ci(),
            );
            None
        }
    }
}

/// The glTF checks, once found.
#[derive(Clone, Debug)]
pub struct GltfChecks {
    dir: PathBuf,
}

impl GltfChecks {
    /// The checks, or `None` (skip, or a failure under `CI`) when Node or
    /// the packages `gltf-validator` and `three` are missing.
    pub fn find(test: &str) -> Option<GltfChecks> {
        let dir = gltf_scripts_dir();
        require(test, &dir, &["gltf-validator", "three"])?;
        Some(GltfChecks { dir })
    }

    /// Runs `script` (a file in the scripts' folder) on `file` and parses
    /// the one JSON line it prints; a failing script or no JSON fails the test.
    pub fn run(&self, script: &str, file: &Path) -> serde_json::Value {
        run_json(&self.dir.join(script), file)
    }

    /// The Khronos glTF-Validator's report on `file`: `errors`, `warnings`,
    /// `infos`, `hints`, `messages` (the first ten) and `info` (the
    /// validator's own counts, e.g. `totalVertexCount`, `drawCallCount`).
    pub fn validate(&self, file: &Path) -> serde_json::Value {
        self.run("validate.mjs", file)
    }

    /// What three.js GLTFLoader makes of `file`: `meshes`, `vertices`,
    /// `morphTargets`, `namedMorphTargets`, `textures`, `animations`
    /// (`name`, `duration`, `tracks`).
    pub fn three_load(&self, file: &Path) -> serde_json::Value {
        self.run("three-load.mjs", file)
    }

    /// The validator finds no error and no warning in `file`, and three.js
    /// loads the vertex and draw-call counts the validator reports, with
    /// every morph target named. Returns both reports for more checks.
    pub fn assert_valid_glb(&self, file: &Path) -> (serde_json::Value, serde_json::Value) {
        let report = self.validate(file);
        assert_eq!(
            report["errors"],
            0,
            "{}: the validator found errors: {report}",
            file.display()
        );
        assert_eq!(
            report["warnings"],
            0,
            "{}: the validator warns: {report}",
            file.display()
        );
        let three = self.three_load(file);
        assert_eq!(
            three["vertices"],
            report["info"]["totalVertexCount"],
            "{}: three.js {three} vs the validator {report}",
            file.display()
        );
        assert_eq!(
            three["meshes"],
            report["info"]["drawCallCount"],
            "{}: three.js {three} vs the validator {report}",
            file.display()
        );
        assert_eq!(
            three["morphTargets"],
            three["namedMorphTargets"],
            "{}: unnamed morph targets: {three}",
            file.display()
        );
        (report, three)
    }
}

/// `node script file`, its stdout parsed as JSON.
fn run_json(script: &Path, file: &Path) -> serde_json::Value {
    let out = Command::new("node")
        .arg(script)
        .arg(file)
        .output()
        .unwrap_or_else(|e| panic!("cannot run node {}: {e}", script.display()));
    assert!(
        out.status.success(),
        "node {} {} failed: {}",
        script.display(),
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{} printed no JSON ({e}): {}",
            script.display(),
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_gltf_scripts_are_where_the_checks_look() {
        let dir = super::gltf_scripts_dir();
        for f in [
            "validate.mjs",
            "three-load.mjs",
            "package.json",
            "package-lock.json",
        ] {
            assert!(dir.join(f).is_file(), "no {f} in {}", dir.display());
        }
    }
}
