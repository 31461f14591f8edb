//! The bench binaries link several plugin crates as libraries (fap-espeak,
//! fap-tracking through fap-livelink, fap-speech-sync), and a plugin crate
//! built as a library still defines its plugin entry point
//! (`fap_plugin_entry_v1`; a workspace build turns their `plugin` features
//! back on). A benchmark never is a plugin, so the duplicate entry points
//! are harmless here: the linker keeps the first.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if matches!(
        os.as_str(),
        "linux" | "android" | "freebsd" | "netbsd" | "openbsd"
    ) {
        println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
    }
}
