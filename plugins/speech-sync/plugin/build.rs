//! The plugin links fap-espeak's rlib (through fap-speech-sync), which
//! exports the espeak-ng plugin's entry point (`fap_plugin_entry_v1`) too.
//! This crate's own object files come first on the link line, so allowing
//! the second definition keeps this plugin's entry; the test
//! `plugin_is_speech_sync` of fap-speech-sync loads the library and checks
//! its ID.
///
/// Every target gets the flag, not only the cdylib: `cargo test
/// --all-targets` links a test harness of this crate too.
fn main() {
    println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
}
