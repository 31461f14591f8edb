//! What can go wrong when finding, loading or starting a plugin.

use std::fmt;
use std::path::{Path, PathBuf};

use fap_plugin_abi::{FAP_ABI_MAJOR, FAP_ABI_MINOR};

/// Which plugin an error is about: its library file and, once its table has
/// been read, its id. Displays as ``plugin `org.x.y` (/path/libx.so)`` or
/// `plugin library /path/libx.so`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PluginRef {
    /// The plugin's library file.
    pub path: PathBuf,
    /// The id from the plugin's table; `None` until the table is read.
    pub id: Option<String>,
}

impl PluginRef {
    pub(crate) fn path(path: &Path) -> PluginRef {
        PluginRef {
            path: path.to_owned(),
            id: None,
        }
    }

    pub(crate) fn with_id(path: &Path, id: &str) -> PluginRef {
        PluginRef {
            path: path.to_owned(),
            id: Some(id.to_owned()),
        }
    }
}

impl fmt::Display for PluginRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.id {
            Some(id) => write!(f, "plugin `{id}` ({})", self.path.display()),
            None => write!(f, "plugin library {}", self.path.display()),
        }
    }
}

/// Why a plugin could not be found, loaded or started. Every variant names
/// the plugin: the name asked for, or its library path and (once known) id.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// No library of that name on the search path (ABI.md §7).
    #[error("no plugin named `{name}`: looked for {file_name} in {}", list_dirs(.searched))]
    NotFound {
        /// The plugin name asked for.
        name: String,
        /// The library file name the name maps to on this platform.
        file_name: String,
        /// The directories looked in, in order.
        searched: Vec<PathBuf>,
    },
    /// A path was given, but there is no file there (or it cannot be read).
    #[error("plugin library {}: {source}", .path.display())]
    NoFile {
        /// The path given.
        path: PathBuf,
        /// Why the file cannot be read.
        source: std::io::Error,
    },
    /// The dynamic loader refused the file: not a shared library, the wrong
    /// architecture, a missing dependency or undefined symbol.
    #[error("{plugin}: cannot load the library: {message}")]
    Load {
        /// The plugin.
        plugin: PluginRef,
        /// The loader's message, with its causes.
        message: String,
    },
    /// The library loads but does not export `fap_plugin_entry_v1`: it is
    /// not a facekit plugin (or one of another ABI major, whose symbol has
    /// another suffix).
    #[error("{plugin}: not a facekit plugin: it does not export `fap_plugin_entry_v1` ({detail})")]
    MissingEntry {
        /// The plugin.
        plugin: PluginRef,
        /// The loader's message for the failed symbol lookup.
        detail: String,
    },
    /// The entry function returned null: the plugin refuses this host.
    #[error(
        "{plugin}: the plugin refused this host (ABI {FAP_ABI_MAJOR}.{FAP_ABI_MINOR}): its entry function returned no table"
    )]
    Refused {
        /// The plugin.
        plugin: PluginRef,
    },
    /// The plugin's table is of another ABI major version (ABI.md §3).
    #[error(
        "{plugin} uses ABI {major}.{minor}, but this host supports ABI {FAP_ABI_MAJOR}.x (up to {FAP_ABI_MAJOR}.{FAP_ABI_MINOR}); rebuild the plugin against fap-plugin-abi {FAP_ABI_MAJOR}.x"
    )]
    AbiMismatch {
        /// The plugin.
        plugin: PluginRef,
        /// The ABI major version in the plugin's table.
        major: u16,
        /// The ABI minor version in the plugin's table.
        minor: u16,
    },
    /// The table breaks the ABI: too small, a required slot null, a string
    /// that is not UTF-8 (ABI.md §3).
    #[error("{plugin}: malformed plugin table: {problem}")]
    BadTable {
        /// The plugin.
        plugin: PluginRef,
        /// What is wrong with the table.
        problem: String,
    },
    /// The configuration is not well-formed JSON (ABI.md §5).
    #[error(
        "{plugin}: the configuration is not valid JSON: {message} (line {line}, column {column})"
    )]
    ConfigSyntax {
        /// The plugin the configuration was for.
        plugin: PluginRef,
        /// Line of the error in the configuration text, from 1.
        line: usize,
        /// Column of the error, from 1.
        column: usize,
        /// The JSON parser's message.
        message: String,
    },
    /// The plugin rejected its configuration (ABI.md §5).
    #[error("{plugin}: invalid configuration: {message}")]
    InvalidConfig {
        /// The plugin.
        plugin: PluginRef,
        /// The plugin's reason.
        message: String,
    },
    /// The plugin panicked while starting (ABI.md §4).
    #[error("{plugin} panicked in {operation}: {message}")]
    Panicked {
        /// The plugin.
        plugin: PluginRef,
        /// The ABI function that panicked (`create`, `stream_info`).
        operation: &'static str,
        /// The panic message the plugin reported.
        message: String,
    },
    /// The plugin failed while starting, or reported something the ABI does
    /// not allow.
    #[error("{plugin}: {operation} failed ({status}): {message}")]
    Failed {
        /// The plugin.
        plugin: PluginRef,
        /// The ABI function that failed (`create`, `stream_info`).
        operation: &'static str,
        /// The status it returned, named as in the C header (`FAILED`, `IO`,
        /// ...) or `unknown`; `OK` when the call succeeded but its answer
        /// breaks the ABI.
        status: &'static str,
        /// The plugin's error message, or what the host found wrong.
        message: String,
    },
}

impl HostError {
    /// The plugin the error is about, when it got as far as a file.
    pub fn plugin(&self) -> Option<&PluginRef> {
        match self {
            HostError::NotFound { .. } | HostError::NoFile { .. } => None,
            HostError::Load { plugin, .. }
            | HostError::MissingEntry { plugin, .. }
            | HostError::Refused { plugin }
            | HostError::AbiMismatch { plugin, .. }
            | HostError::BadTable { plugin, .. }
            | HostError::ConfigSyntax { plugin, .. }
            | HostError::InvalidConfig { plugin, .. }
            | HostError::Panicked { plugin, .. }
            | HostError::Failed { plugin, .. } => Some(plugin),
        }
    }
}

fn list_dirs(dirs: &[PathBuf]) -> String {
    if dirs.is_empty() {
        return "no directories (set FACEKIT_PLUGIN_PATH)".to_owned();
    }
    let dirs: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    dirs.join(", ")
}

/// An error's message followed by its sources' (libloading puts the
/// loader's own words, e.g. `dlerror()`, in the source).
pub(crate) fn chain(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(e) = source {
        message.push_str(": ");
        message.push_str(&e.to_string());
        source = e.source();
    }
    message
}
