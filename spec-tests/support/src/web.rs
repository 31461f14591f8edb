//! The web player's package and the browser its tests drive: one place for
//! the skip-or-fail rule of headless Chromium and for building
//! `player/web/pkg`.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// `player/web`.
pub fn web_dir() -> PathBuf {
    crate::workspace_root().join("player/web")
}

/// `player/web/tests/browser`: the Node scripts that drive Chromium.
pub fn scripts_dir() -> PathBuf {
    web_dir().join("tests/browser")
}

/// Debian's Chromium (`CHROMIUM` or `/usr/bin/chromium`), once
/// `playwright-core` is installed beside the scripts; `None` after the
/// skip-or-fail rule (a missing browser fails the test in CI).
pub fn browser(test: &str) -> Option<PathBuf> {
    crate::node::require(test, &scripts_dir(), &["playwright-core"])?;
    let chromium =
        PathBuf::from(std::env::var_os("CHROMIUM").unwrap_or_else(|| "/usr/bin/chromium".into()));
    if !chromium.is_file() {
        crate::skip_or_fail(
            test,
            "no /usr/bin/chromium (run scripts/install-test-deps)",
            crate::in_ci(),
        );
        return None;
    }
    Some(chromium)
}

/// Builds the page's package (`player/web/pkg`) with its `build.sh`, the
/// wasm in a target folder of its own beside this test binary's
/// (`target/facekit-web-wasm`), once per test process; returns the line
/// build.sh prints (the payload sizes).
pub fn build_package() -> String {
    static BUILT: Mutex<Option<String>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    built
        .get_or_insert_with(|| {
            let target = crate::build::profile_dir()
                .parent()
                .expect("the target folder")
                .join("facekit-web-wasm");
            let out = Command::new("bash")
                .arg(web_dir().join("build.sh"))
                .env("FACEKIT_WEB_TARGET_DIR", &target)
                .output()
                .expect("run build.sh");
            assert!(
                out.status.success(),
                "build.sh failed:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
            String::from_utf8_lossy(&out.stdout).trim().to_string()
        })
        .clone()
}

/// Runs `node <scripts_dir()>/script args...` with `CHROMIUM` set to
/// `chromium` and without `FACEKIT_PLUGIN_PATH` (a `facekit serve` the
/// script starts finds the plugins of this build by itself), and parses the
/// one JSON object the script prints; none fails the test with the
/// script's stdout and stderr.
pub fn run_script<A: AsRef<OsStr>>(script: &str, chromium: &Path, args: &[A]) -> serde_json::Value {
    let out = Command::new("node")
        .arg(scripts_dir().join(script))
        .args(args)
        .env("CHROMIUM", chromium)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .unwrap_or_else(|e| panic!("cannot run node {script}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.trim()).unwrap_or_else(|e| {
        panic!(
            "{script} printed no JSON ({e}):\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}
