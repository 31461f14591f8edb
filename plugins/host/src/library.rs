//! Opening plugin libraries and checking their tables.

use std::collections::HashMap;
use std::ffi::{CStr, c_char};
use std::mem::{MaybeUninit, size_of};
use std::path::{Path, PathBuf};
use std::ptr;
use std::sync::{Mutex, OnceLock};

use fap_plugin_abi::{
    FAP_ABI_MAJOR, FAP_ABI_MINOR, FAP_ENTRY_SYMBOL, FAP_PLUGIN_VTABLE_SIZE_V1_0, FapEntryFn,
    FapPluginVTable,
};

use crate::error::{HostError, PluginRef, chain};
use crate::source::PluginSource;

/// What a plugin says about itself (from its table), and where it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PluginInfo {
    /// The plugin's unique id, e.g. `org.facekit.fap-file`.
    pub id: String,
    /// Its human-readable name.
    pub name: String,
    /// Its own version.
    pub version: String,
    /// One line on what it produces, if it says.
    pub description: Option<String>,
    /// The JSON Schema of its configuration, if it publishes one.
    pub config_schema: Option<String>,
    /// The library file, canonical.
    pub path: PathBuf,
    /// The ABI major version its table follows.
    pub abi_major: u16,
    /// The ABI minor version its table follows.
    pub abi_minor: u16,
    /// Whether its table has a `seek` slot (an instance may still answer
    /// that it cannot seek).
    pub has_seek: bool,
    /// Whether its table has an `audio` slot.
    pub has_audio: bool,
}

impl PluginInfo {
    /// The plugin, for error messages.
    pub fn plugin_ref(&self) -> PluginRef {
        PluginRef::with_id(&self.path, &self.id)
    }
}

/// A loaded plugin library: its checked table and what it says about
/// itself. Cheap to copy; lives for the whole process, since libraries are
/// never unloaded (ABI.md §6).
#[derive(Clone, Copy)]
pub struct Plugin {
    pub(crate) loaded: &'static Loaded,
}

pub(crate) struct Loaded {
    pub(crate) info: PluginInfo,
    /// The plugin's table as this host knows it: the first
    /// `min(struct_size, size_of)` bytes of the plugin's, the rest zero
    /// (null slots) (ABI.md §3). The required slots are known non-null.
    pub(crate) table: FapPluginVTable,
    // Kept (and never dropped: `Loaded` is leaked) so the library stays
    // mapped for as long as the process runs (ABI.md §6).
    _library: libloading::Library,
}

impl Plugin {
    /// What the plugin says about itself.
    pub fn info(&self) -> &PluginInfo {
        &self.loaded.info
    }

    /// Starts an instance with a configuration (UTF-8 JSON; empty or all
    /// whitespace means `{}`) (ABI.md §5).
    pub fn create(&self, config_json: &str) -> Result<PluginSource, HostError> {
        PluginSource::create(self.loaded, config_json)
    }

    /// Opens the plugin library at `path` (loading it on first use) and
    /// checks its table.
    pub fn open(path: &Path) -> Result<Plugin, HostError> {
        let path = path.canonicalize().map_err(|source| HostError::NoFile {
            path: path.to_owned(),
            source,
        })?;
        // One lock for every load: each file is opened once per process, and
        // dlopen/dlerror are not called concurrently (dlerror is not
        // thread-safe on some Unixes).
        static LOADED: OnceLock<Mutex<HashMap<PathBuf, &'static Loaded>>> = OnceLock::new();
        let mut loaded = LOADED
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|poison| poison.into_inner());
        if let Some(&plugin) = loaded.get(&path) {
            return Ok(Plugin { loaded: plugin });
        }
        let plugin: &'static Loaded = Box::leak(Box::new(open_library(&path)?));
        loaded.insert(path, plugin);
        Ok(Plugin { loaded: plugin })
    }
}

impl std::fmt::Debug for Plugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Plugin").field(&self.loaded.info).finish()
    }
}

fn open_library(path: &Path) -> Result<Loaded, HostError> {
    let plugin = PluginRef::path(path);
    let library = dlopen(path).map_err(|e| HostError::Load {
        plugin: plugin.clone(),
        message: chain(&e),
    })?;
    // If a check below fails the library stays loaded: unloading is never
    // safe (ABI.md §6), and it is one file.
    // SAFETY: the ABI (ABI.md §3) fixes the type of the entry symbol; a
    // library that exports the name with another type breaks the ABI.
    let entry = unsafe { library.get::<FapEntryFn>(FAP_ENTRY_SYMBOL) }.map_err(|e| {
        HostError::MissingEntry {
            plugin: plugin.clone(),
            detail: chain(&e),
        }
    })?;
    let entry: FapEntryFn = *entry;
    // SAFETY: the entry function takes two integers and may be called any
    // time from any thread (ABI.md §2).
    let raw = unsafe { entry(FAP_ABI_MAJOR, FAP_ABI_MINOR) };
    if raw.is_null() {
        return Err(HostError::Refused { plugin });
    }
    // SAFETY: a non-null table pointer points to a static table, whose
    // first 16 bytes (version, size, id) keep their place in every ABI
    // major (ABI.md §3); the rest is only read once the major is ours.
    let (major, minor, size, id_ptr) = unsafe {
        let head = raw.cast::<u16>();
        (
            *head,
            *head.add(1),
            *raw.cast::<u8>().add(4).cast::<u32>(),
            *raw.cast::<u8>().add(8).cast::<*const c_char>(),
        )
    };
    // SAFETY: `id` is null or a static NUL-terminated string (ABI.md §1).
    let id = unsafe { read_str(id_ptr) };
    let plugin = match &id {
        Some(Ok(id)) if !id.is_empty() => PluginRef::with_id(path, id),
        _ => plugin,
    };
    if major != FAP_ABI_MAJOR {
        return Err(HostError::AbiMismatch {
            plugin,
            major,
            minor,
        });
    }
    let size = size as usize;
    if size < FAP_PLUGIN_VTABLE_SIZE_V1_0 {
        return Err(HostError::BadTable {
            plugin,
            problem: format!(
                "struct_size is {size}, smaller than the {FAP_PLUGIN_VTABLE_SIZE_V1_0} bytes of an ABI 1.0 table"
            ),
        });
    }
    let mut table = MaybeUninit::<FapPluginVTable>::zeroed();
    // SAFETY: the plugin's table has `size` readable bytes (ABI.md §3); we
    // copy no more than that, nor more than our table holds. All-zero bytes
    // are a valid FapPluginVTable (null pointers, `None` slots), and so are
    // the plugin's bytes for the fields both sides know.
    let table = unsafe {
        ptr::copy_nonoverlapping(
            raw.cast::<u8>(),
            table.as_mut_ptr().cast::<u8>(),
            size.min(size_of::<FapPluginVTable>()),
        );
        table.assume_init()
    };
    let bad = |problem: String| HostError::BadTable {
        plugin: plugin.clone(),
        problem,
    };
    for (slot, present) in [
        ("create", table.create.is_some()),
        ("destroy", table.destroy.is_some()),
        ("stream_info", table.stream_info.is_some()),
        ("next_frame", table.next_frame.is_some()),
    ] {
        if !present {
            return Err(bad(format!("the required slot `{slot}` is null")));
        }
    }
    let required = |field: &str, p: *const c_char| -> Result<String, HostError> {
        // SAFETY: table strings are null or static NUL-terminated (ABI.md §1).
        match unsafe { read_str(p) } {
            None => Err(bad(format!("`{field}` is null"))),
            Some(Err(())) => Err(bad(format!("`{field}` is not UTF-8"))),
            Some(Ok(s)) => Ok(s),
        }
    };
    let optional = |field: &str, p: *const c_char| -> Result<Option<String>, HostError> {
        // SAFETY: table strings are null or static NUL-terminated (ABI.md §1).
        match unsafe { read_str(p) } {
            None => Ok(None),
            Some(Err(())) => Err(bad(format!("`{field}` is not UTF-8"))),
            Some(Ok(s)) => Ok(Some(s)),
        }
    };
    let id = required("id", table.id)?;
    if id.is_empty() {
        return Err(bad("`id` is empty".to_owned()));
    }
    let info = PluginInfo {
        name: required("name", table.name)?,
        version: required("version", table.version)?,
        description: optional("description", table.description)?,
        config_schema: optional("config_schema", table.config_schema)?,
        path: path.to_owned(),
        abi_major: major,
        abi_minor: minor,
        has_seek: table.seek.is_some(),
        has_audio: table.audio.is_some(),
        id,
    };
    Ok(Loaded {
        info,
        table,
        _library: library,
    })
}

/// `None` for null, `Some(Err)` for a string that is not UTF-8.
///
/// # Safety
/// `p` is null or points to a NUL-terminated string that outlives the call.
unsafe fn read_str(p: *const c_char) -> Option<Result<String, ()>> {
    if p.is_null() {
        return None;
    }
    // SAFETY: by the caller's guarantee.
    let s = unsafe { CStr::from_ptr(p) };
    Some(s.to_str().map(str::to_owned).map_err(|_| ()))
}

#[cfg(unix)]
fn dlopen(path: &Path) -> Result<libloading::Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: loading runs the library's initialisers; that a plugin's are
    // sound is the trust a user places in a plugin directory (ABI.md §7).
    // RTLD_NOW makes undefined symbols fail here rather than mid-stream.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
}

#[cfg(not(unix))]
fn dlopen(path: &Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: as above; Windows resolves imports at load time.
    unsafe { libloading::Library::new(path) }
}
