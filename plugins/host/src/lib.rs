//! Loads facekit content-source plugins (libloading) as `FapSource` values.
//!
//! A plugin is a shared library following the C ABI of `fap-plugin-abi`,
//! whose rules are in `plugins/ABI.md` (cited below as §n). This crate finds
//! plugins by name on a [`SearchPath`] (`FACEKIT_PLUGIN_PATH` and the build's
//! own folders, §7) or by file path, opens them once per process and never
//! unloads them (§6), checks their table (ABI version, size, required slots,
//! strings, §3), and starts instances from a JSON configuration.
//!
//! Principal types:
//! - [`PluginSource`]: a running instance; implements
//!   [`fap_source::FapSource`], so the player pulls frames from it like from
//!   any in-process source. What the plugin sends is checked (§4); a panic
//!   in the plugin is reported and poisons the instance.
//! - [`Plugin`] and [`PluginInfo`]: a loaded library and what it says about
//!   itself (id, name, version, JSON Schema of its configuration).
//! - [`HostError`]: why a plugin could not be found, loaded or started;
//!   every variant names the plugin (path and, once known, id).
//!
//! [`load`] and [`discover`] use [`SearchPath::from_env`].
//!
//! ```no_run
//! use fap_source::{FapSource, Pull};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Every plugin on the search path, for `facekit plugins list`.
//! for plugin in fap_plugin_host::discover() {
//!     println!("{} {} ({})", plugin.id, plugin.version, plugin.path.display());
//! }
//! // By name (libexample_rust_plugin.so on the search path) or by path.
//! let mut source = fap_plugin_host::load("example-rust-plugin", r#"{"duration_s": 1.0}"#)?;
//! println!("{} fps", source.info().fps());
//! while let Pull::Frame(frame) = source.pull()? {
//!     println!("{} us: open_jaw {:?}", frame.time_us, frame.get(3));
//! }
//! # Ok(())
//! # }
//! ```

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod error;
mod library;
mod search;
mod source;

pub use error::{HostError, PluginRef};
pub use library::{Plugin, PluginInfo};
pub use search::{
    Discovery, PATH_SEPARATOR, PLUGIN_PATH_VAR, SearchPath, is_path, library_file_name,
};
pub use source::{LogLevel, Logger, PluginFailure, PluginSource, set_logger};

/// Opens the plugin `name_or_path` from [`SearchPath::from_env`] and starts
/// an instance with `config_json` (UTF-8 JSON; empty means `{}`).
pub fn load(name_or_path: &str, config_json: &str) -> Result<PluginSource, HostError> {
    SearchPath::from_env().load(name_or_path, config_json)
}

/// Opens the plugin `name_or_path` from [`SearchPath::from_env`] without
/// starting it, e.g. to show its configuration's JSON Schema.
pub fn open(name_or_path: &str) -> Result<Plugin, HostError> {
    SearchPath::from_env().open(name_or_path)
}

/// The plugins on [`SearchPath::from_env`]. Libraries there that fail to
/// load or are not usable are left out; [`SearchPath::discover`] lists them.
pub fn discover() -> Vec<PluginInfo> {
    SearchPath::from_env().discover().plugins
}
