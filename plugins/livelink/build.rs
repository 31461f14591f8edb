//! fap-tracking (whose ARKit mapping this crate uses) exports its own
//! `fap_plugin_entry_v1` under its default feature `plugin`. This crate
//! turns that off, but a build that also selects a package wanting
//! fap-tracking's defaults (the `facekit` command: any `--workspace` build)
//! unifies the features, and this crate's own entry (feature `plugin`) is
//! then a second definition of the symbol. With GNU ld and lld the first
//! definition wins, and the first is this crate's own (its objects come
//! before its dependencies' archives): the plugin test checks that the
//! library loads as org.facekit.fap-livelink.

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
