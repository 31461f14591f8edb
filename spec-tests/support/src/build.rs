//! Building workspace libraries (plugin `cdylib`s) from a test, with the
//! cargo that runs the tests, into the same target directory and profile.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// `target/<profile>/`: where cargo put this test binary's `deps/` folder
/// and puts the workspace's `cdylib`s.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe()
        .and_then(|e| e.canonicalize())
        .expect("the test binary's path");
    let deps = exe.parent().expect("the test binary's folder");
    assert_eq!(
        deps.file_name().and_then(|n| n.to_str()),
        Some("deps"),
        "test binary {} is not in target/<profile>/deps",
        exe.display()
    );
    deps.parent().expect("target/<profile>").to_owned()
}

/// The file name of the shared library named `package` on this platform
/// (`libfap_file.so` for the plugin `fap-file`, which the package
/// `fap-file-plugin` builds, on Linux): a `cdylib` whose `[lib] name` is
/// `package` with `-` as `_`.
pub fn library_file_name(package: &str) -> String {
    format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        package.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    )
}

/// Runs `cargo build --quiet -p <package> <extra>` (the cargo that built
/// this crate, `CARGO_TARGET_DIR` = the parent of `profile_dir`, the
/// profile of `profile_dir`, in `manifest_dir`) and returns
/// `profile_dir/<library_file_name(package)>`, which must then exist.
/// Callers keep the result in a `OnceLock` to build once per process.
pub fn cargo_build_library(
    package: &str,
    extra: &[&str],
    profile_dir: &Path,
    manifest_dir: &Path,
) -> PathBuf {
    cargo_build_plugin(package, package, extra, profile_dir, manifest_dir)
}

/// [`cargo_build_library`] for a plugin whose library is built by a package
/// of another name (`fap-espeak-plugin` builds `libfap_espeak.so`): runs
/// `cargo build --quiet -p <package> <extra>` and returns
/// `profile_dir/<library_file_name(library)>`, which must then exist.
pub fn cargo_build_plugin(
    package: &str,
    library: &str,
    extra: &[&str],
    profile_dir: &Path,
    manifest_dir: &Path,
) -> PathBuf {
    let mut args = vec!["-p", package];
    args.extend_from_slice(extra);
    cargo_build(&args, profile_dir, manifest_dir);
    let lib = profile_dir.join(library_file_name(library));
    assert!(lib.is_file(), "{} was not built", lib.display());
    lib
}

/// Runs `cargo build --quiet <args>` with the cargo that built this crate,
/// into `profile_dir`'s target folder and profile, in `manifest_dir`.
pub fn cargo_build(args: &[&str], profile_dir: &Path, manifest_dir: &Path) {
    let mut cmd = Command::new(env!("CARGO"));
    cmd.arg("build")
        .arg("--quiet")
        .args(args)
        .env(
            "CARGO_TARGET_DIR",
            profile_dir.parent().expect("target dir"),
        )
        .current_dir(manifest_dir);
    let profile = profile_dir
        .file_name()
        .and_then(|p| p.to_str())
        .expect("profile folder name");
    if profile != "debug" {
        cmd.args(["--profile", profile]);
    }
    let status = cmd.status().expect("cannot run cargo");
    assert!(status.success(), "cargo build {args:?} failed: {status}");
}

/// Plugin `library` (its name on the plugin search path) built by
/// `package` into this test binary's target folder, once per test process
/// whatever the number of threads asking: the facekit command finds it
/// there, next to its own binary.
pub fn plugin(package: &str, library: &str) -> PathBuf {
    static BUILT: Mutex<BTreeMap<String, PathBuf>> = Mutex::new(BTreeMap::new());
    // Held while building, so that two tests never run cargo for the same
    // library at once (they would wait on cargo's lock anyway).
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    built
        .entry(library.to_string())
        .or_insert_with(|| {
            // From the asking test's package folder (cargo sets
            // CARGO_MANIFEST_DIR for the tests it runs), as its own cargo
            // command would run.
            let here = std::env::var_os("CARGO_MANIFEST_DIR")
                .map(PathBuf::from)
                .unwrap_or_else(crate::workspace_root);
            cargo_build_plugin(package, library, &["--lib"], &profile_dir(), &here)
        })
        .clone()
}

/// The `facekit` command built into this test binary's target folder, once
/// per test process (for tests of crates that cannot name it with
/// `CARGO_BIN_EXE_facekit`, which only its own package's tests have).
pub fn facekit_binary() -> PathBuf {
    static BUILT: Mutex<Option<PathBuf>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    built
        .get_or_insert_with(|| {
            let profile_dir = profile_dir();
            cargo_build(
                &["-p", "facekit", "--bin", "facekit"],
                &profile_dir,
                &crate::workspace_root(),
            );
            let exe = profile_dir.join(format!("facekit{}", std::env::consts::EXE_SUFFIX));
            assert!(exe.is_file(), "{} was not built", exe.display());
            exe
        })
        .clone()
}

#[cfg(test)]
mod tests {
    #[test]
    fn library_names_follow_cargo() {
        if cfg!(target_os = "linux") {
            assert_eq!(super::library_file_name("fap-file"), "libfap_file.so");
        }
        assert!(super::library_file_name("a-b").contains("a_b"));
    }
}
