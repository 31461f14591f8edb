//! fap-tracking (whose ARKit mapping this crate uses) calls
//! `export_fap_source!` unconditionally, so every artifact linking it holds
//! its `fap_plugin_entry_v1`, and this crate's own entry (feature
//! `plugin`) is a second definition of the same symbol (plugins/ABI.md §9
//! asks such a crate to put the macro behind a feature; until fap-tracking
//! does, `default-features = false` on it changes nothing). With GNU ld and
//! lld the first definition wins, and the first is this crate's own (its
//! objects come before its dependencies' archives): the plugin test checks
//! that the library loads as org.facekit.fap-livelink.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let plugin = std::env::var_os("CARGO_FEATURE_PLUGIN").is_some();
    if plugin
        && matches!(
            os.as_str(),
            "linux" | "android" | "freebsd" | "netbsd" | "openbsd"
        )
    {
        println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
    }
}
