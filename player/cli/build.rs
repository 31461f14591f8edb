//! The facekit binary links fap-tracking and fap-livelink as libraries
//! (convert-stream's ARKit mapping and Live Link writers). Both are plugin
//! crates whose library still defines the plugin entry point
//! (`fap_plugin_entry_v1`) when their default `plugin` feature is on, and a
//! workspace build turns it on for every user (cargo unifies the features of
//! the packages it builds together). The binary is never loaded as a plugin,
//! so the linker may keep the first definition. The lasting fix is a plugin
//! crate of its own for each entry point, as fap-idle and
//! fap-speech-sync-plugin are (ARCHITECTURE.md, "Plugin entry points").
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
