//! Finding plugins by name on the search path (ABI.md §7).

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use crate::error::HostError;
use crate::library::{Plugin, PluginInfo};
use crate::source::PluginSource;

/// The environment variable listing plugin directories.
pub const PLUGIN_PATH_VAR: &str = "FACEKIT_PLUGIN_PATH";

/// The separator of [`PLUGIN_PATH_VAR`]'s entries.
pub const PATH_SEPARATOR: char = if cfg!(windows) { ';' } else { ':' };

/// The file name of the library of plugin `name`: `fap-file` is
/// `libfap_file.so`, `libfap_file.dylib` or `fap_file.dll`, the name Cargo
/// gives the `cdylib` of package `fap-file`.
pub fn library_file_name(name: &str) -> String {
    format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    )
}

/// Whether `name_or_path` names a file rather than a plugin: it has a path
/// separator or ends in the platform's library extension.
pub fn is_path(name_or_path: &str) -> bool {
    name_or_path.contains('/')
        || (cfg!(windows) && name_or_path.contains('\\'))
        || name_or_path.ends_with(std::env::consts::DLL_SUFFIX)
}

/// The directories plugins are looked for in, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SearchPath {
    dirs: Vec<PathBuf>,
}

/// What [`SearchPath::discover`] found.
#[derive(Debug, Default)]
pub struct Discovery {
    /// The plugins, in search-path order, then by file name.
    pub plugins: Vec<PluginInfo>,
    /// Libraries in plugin directories that export the entry symbol but
    /// cannot be used (another ABI, a malformed table), or that fail to
    /// load. Libraries without the entry symbol are not plugins and are not
    /// listed.
    pub problems: Vec<HostError>,
}

impl SearchPath {
    /// The given directories, in order.
    pub fn new(dirs: Vec<PathBuf>) -> SearchPath {
        SearchPath { dirs }
    }

    /// The directories of `FACEKIT_PLUGIN_PATH`, then the build's own
    /// plugin folders (see [`SearchPath::build_dirs`]).
    pub fn from_env() -> SearchPath {
        SearchPath::from_plugin_path(std::env::var_os(PLUGIN_PATH_VAR).as_deref())
    }

    /// As [`SearchPath::from_env`], with `plugin_path` standing for the
    /// value of `FACEKIT_PLUGIN_PATH`.
    pub fn from_plugin_path(plugin_path: Option<&OsStr>) -> SearchPath {
        let mut dirs = Vec::new();
        if let Some(var) = plugin_path {
            dirs.extend(split_path_var(var));
        }
        dirs.extend(Self::build_dirs());
        let mut unique = Vec::with_capacity(dirs.len());
        for dir in dirs {
            if !unique.contains(&dir) {
                unique.push(dir);
            }
        }
        SearchPath { dirs: unique }
    }

    /// The running executable's directory and its `plugins` subdirectory;
    /// when the executable is in a Cargo `deps/` directory (a test), the
    /// directory above (`target/<profile>/`, where Cargo puts `cdylib`s)
    /// instead.
    pub fn build_dirs() -> Vec<PathBuf> {
        let Some(exe_dir) = std::env::current_exe()
            .ok()
            .and_then(|exe| exe.canonicalize().ok())
            .and_then(|exe| exe.parent().map(Path::to_owned))
        else {
            return Vec::new();
        };
        // `deps/` itself holds hashed copies of every artifact, proc-macro
        // libraries among them: never a place to load plugins from.
        let dir = match exe_dir.parent() {
            Some(profile_dir) if exe_dir.file_name() == Some(OsStr::new("deps")) => {
                profile_dir.to_owned()
            }
            _ => exe_dir,
        };
        vec![dir.clone(), dir.join("plugins")]
    }

    /// The directories, in order.
    pub fn dirs(&self) -> &[PathBuf] {
        &self.dirs
    }

    /// The library file of `name_or_path`: the path itself when it is one
    /// ([`is_path`]), otherwise the first [`library_file_name`] found in
    /// the directories.
    pub fn find(&self, name_or_path: &str) -> Result<PathBuf, HostError> {
        if is_path(name_or_path) {
            return Ok(PathBuf::from(name_or_path));
        }
        let file_name = library_file_name(name_or_path);
        self.dirs
            .iter()
            .map(|dir| dir.join(&file_name))
            .find(|candidate| candidate.is_file())
            .ok_or_else(|| HostError::NotFound {
                name: name_or_path.to_owned(),
                file_name,
                searched: self.dirs.clone(),
            })
    }

    /// Opens the plugin `name_or_path` without starting it.
    pub fn open(&self, name_or_path: &str) -> Result<Plugin, HostError> {
        Plugin::open(&self.find(name_or_path)?)
    }

    /// Opens the plugin `name_or_path` and starts an instance with
    /// `config_json`.
    pub fn load(&self, name_or_path: &str, config_json: &str) -> Result<PluginSource, HostError> {
        self.open(name_or_path)?.create(config_json)
    }

    /// Every plugin in the directories. Loads each library file there (and
    /// keeps it loaded, ABI.md §6); missing directories are skipped.
    pub fn discover(&self) -> Discovery {
        let mut found = Discovery::default();
        let mut seen = Vec::new();
        for dir in &self.dirs {
            let Ok(entries) = std::fs::read_dir(dir) else {
                continue;
            };
            let mut files: Vec<PathBuf> = entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file() && looks_like_library(p))
                .collect();
            files.sort();
            for file in files {
                let canonical = file.canonicalize().unwrap_or_else(|_| file.clone());
                if seen.contains(&canonical) {
                    continue;
                }
                seen.push(canonical);
                match Plugin::open(&file) {
                    Ok(plugin) => found.plugins.push(plugin.info().clone()),
                    Err(HostError::MissingEntry { .. }) => {}
                    Err(e) => found.problems.push(e),
                }
            }
        }
        found
    }
}

fn split_path_var(var: &OsStr) -> Vec<PathBuf> {
    let var = var.to_string_lossy();
    var.split(PATH_SEPARATOR)
        .filter(|entry| !entry.is_empty())
        .map(|entry| {
            let dir = PathBuf::from(entry);
            dir.canonicalize().unwrap_or(dir)
        })
        .collect()
}

fn looks_like_library(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(OsStr::to_str) else {
        return false;
    };
    name.starts_with(std::env::consts::DLL_PREFIX)
        && name.ends_with(std::env::consts::DLL_SUFFIX)
        && name.len() > std::env::consts::DLL_PREFIX.len() + std::env::consts::DLL_SUFFIX.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_map_to_cargo_cdylib_file_names() {
        let expected = if cfg!(windows) {
            "fap_file.dll"
        } else if cfg!(target_os = "macos") {
            "libfap_file.dylib"
        } else {
            "libfap_file.so"
        };
        assert_eq!(library_file_name("fap-file"), expected);
        assert!(looks_like_library(Path::new(expected)));
        assert!(!looks_like_library(Path::new("fap_file.rlib")));
    }

    #[test]
    fn paths_and_names_are_told_apart() {
        assert!(is_path("./libx.so") || cfg!(windows));
        assert!(is_path("/opt/plugins/libx.so"));
        assert!(is_path(&library_file_name("x")));
        assert!(!is_path("fap-file"));
        assert!(!is_path("org.example.sine"));
    }

    #[test]
    fn path_var_skips_empty_entries() {
        let sep = PATH_SEPARATOR;
        let dirs = split_path_var(OsStr::new(&format!("{sep}/nonexistent/a{sep}{sep}/b{sep}")));
        assert_eq!(
            dirs,
            vec![PathBuf::from("/nonexistent/a"), PathBuf::from("/b")]
        );
    }

    #[test]
    fn unknown_name_lists_the_directories_searched() {
        let path = SearchPath::new(vec![PathBuf::from("/nonexistent/one")]);
        let err = path.find("no-such-plugin").unwrap_err();
        let message = err.to_string();
        assert!(
            message.contains("no plugin named `no-such-plugin`"),
            "{message}"
        );
        assert!(
            message.contains(&library_file_name("no-such-plugin")),
            "{message}"
        );
        assert!(message.contains("/nonexistent/one"), "{message}");
    }
}
