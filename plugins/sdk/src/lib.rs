//! SDK for writing facekit content-source plugins in Rust.
//!
//! A plugin is a `cdylib` crate with a type that implements
//! [`fap_source::FapSource`] (the same trait in-tree sources implement: give
//! [`StreamInfo`], [`Pull`] frames, optionally seek and audio) and
//! [`Plugin`] (its id, name, version, optional JSON Schema, and a constructor
//! from the UTF-8 JSON configuration). [`export_fap_source!`] then exports the
//! C entry point `fap_plugin_entry_v1` with a static table of shims over the
//! type. Each shim catches panics: a panic is reported to the host as
//! `PANICKED` with its message, and the instance is poisoned, so every later
//! call on it fails the same way (plugins/ABI.md §4). The shims also convert
//! `mpeg4_fap::FapFrame` to the ABI frame ([`frame_to_abi`]), copy error messages to
//! the host, and keep audio buffers alive as the ABI requires.
//!
//! [`parse_config`] reads a configuration with serde, reporting errors
//! (unknown fields with `#[serde(deny_unknown_fields)]`, wrong types) as
//! [`SourceError::InvalidConfig`] with line and column. [`log`] writes to the
//! host's log during a call.
//!
//! ```
//! use fap_plugin::{FapFrame, FapSource, Plugin, Pull, SourceError, StreamInfo};
//! use std::ffi::CStr;
//!
//! #[derive(serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct Config {
//!     frames: u32,
//! }
//!
//! /// Opens the jaw a little more each frame.
//! struct JawRamp {
//!     frames: u32,
//!     n: u32,
//! }
//!
//! impl Plugin for JawRamp {
//!     const ID: &'static CStr = c"org.example.jaw-ramp";
//!     const NAME: &'static CStr = c"Jaw ramp";
//!     const VERSION: &'static CStr = c"0.1.0";
//!
//!     fn new(config_json: &str) -> Result<Self, SourceError> {
//!         let config: Config = fap_plugin::parse_config(config_json)?;
//!         Ok(JawRamp { frames: config.frames, n: 0 })
//!     }
//! }
//!
//! impl FapSource for JawRamp {
//!     fn info(&self) -> StreamInfo {
//!         StreamInfo { fps_num: 25, fps_den: 1, duration_us: Some(i64::from(self.frames) * 40_000) }
//!     }
//!
//!     fn pull(&mut self) -> Result<Pull, SourceError> {
//!         if self.n == self.frames {
//!             return Ok(Pull::End);
//!         }
//!         let mut frame = FapFrame { time_us: i64::from(self.n) * 40_000, ..FapFrame::default() };
//!         frame.set(3, 10.0 * self.n as f32); // FAP 3, open_jaw, in MNS units
//!         self.n += 1;
//!         Ok(Pull::Frame(frame))
//!     }
//! }
//!
//! fap_plugin::export_fap_source!(JawRamp);
//!
//! // What the host sees: the exported table.
//! // SAFETY: the entry returns a pointer to a static table whose `id` is a
//! // static C string (ABI.md §1).
//! let (table, id) = unsafe {
//!     let table = &*fap_plugin_entry_v1(1, 0);
//!     (table, CStr::from_ptr(table.id))
//! };
//! assert_eq!(table.abi_major, fap_plugin::abi::FAP_ABI_MAJOR);
//! assert_eq!(id, c"org.example.jaw-ramp");
//! ```
//!
//! A crate that calls `export_fap_source!` defines the global symbol
//! `fap_plugin_entry_v1`, so at most one such crate may be linked into any
//! one binary (ABI.md §9).

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

// The Rust example in plugins/ABI.md §9 is compiled as a doctest, so the
// document stays true to the SDK.
#[cfg(doctest)]
#[doc = include_str!("../../ABI.md")]
mod abi_md {}

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::ffi::CStr;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

pub use fap_plugin_abi as abi;
pub use fap_source::{Audio, FapFrame, FapSource, Pull, SourceError, StreamInfo};
pub use mpeg4_fap::{Expression, FAP_COUNT, FapMask, Viseme};

use abi::{FapAudio, FapHost, FapInstance, FapPluginVTable, FapStatus, FapStr, FapStreamInfo};

/// What the host needs to know about a plugin's source beyond
/// [`FapSource`]: who it is and how to make it from a configuration.
///
/// The strings must be UTF-8 (checked at compile time by
/// [`export_fap_source!`]); `ID` must not be empty.
pub trait Plugin: FapSource + Sized + 'static {
    /// A stable unique id, reverse-DNS style: `org.facekit.fap-file`.
    const ID: &'static CStr;
    /// A human-readable name.
    const NAME: &'static CStr;
    /// The plugin's version (semver); `env!("CARGO_PKG_VERSION")` fits.
    const VERSION: &'static CStr;
    /// One line on what the source produces.
    const DESCRIPTION: Option<&'static CStr> = None;
    /// The JSON Schema of the configuration, shown by `facekit plugins`.
    const CONFIG_SCHEMA: Option<&'static CStr> = None;

    /// Makes a source from its configuration: UTF-8 JSON, well-formed
    /// (the host checks the syntax); `{}` when the user gave none.
    /// Return [`SourceError::InvalidConfig`] for a configuration that is
    /// wrong, [`SourceError::Io`] when the input it names cannot be read.
    fn new(config_json: &str) -> Result<Self, SourceError>;
}

/// Opens a file a plugin's configuration names, by the rule every facekit
/// plugin keeps: a regular file (never a device, a pipe or a folder, which
/// could be read without end) of at most `max_bytes`; the reader stops at
/// `max_bytes` even if the file grows after the check. Errors say what was
/// wrong with `what` the file is ("a phoneme file") but not the path: the
/// caller names it in its own error type.
///
/// ```
/// let dir = std::env::temp_dir();
/// let err = fap_plugin::open_config_file(&dir, 1 << 20, "a phoneme file").unwrap_err();
/// assert_eq!(err.to_string(), "not a regular file: a phoneme file was expected");
/// ```
pub fn open_config_file(
    path: &std::path::Path,
    max_bytes: u64,
    what: &str,
) -> std::io::Result<std::io::Take<std::fs::File>> {
    use std::io::{Error, ErrorKind, Read};
    let check = |meta: std::fs::Metadata| {
        if !meta.is_file() {
            return Err(Error::new(
                ErrorKind::InvalidInput,
                format!("not a regular file: {what} was expected"),
            ));
        }
        if meta.len() > max_bytes {
            return Err(Error::new(
                ErrorKind::InvalidData,
                format!(
                    "{} bytes, larger than the {max_bytes} bytes {what} may have",
                    meta.len()
                ),
            ));
        }
        Ok(())
    };
    // Checked before opening, because opening a pipe blocks until someone
    // writes to it; and again on the opened file, which may not be the
    // one checked if the path was swapped in between.
    check(std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    check(file.metadata()?)?;
    Ok(file.take(max_bytes))
}

/// Reads a configuration with serde. Errors (syntax, unknown fields with
/// `#[serde(deny_unknown_fields)]`, wrong types, missing fields) become
/// [`SourceError::InvalidConfig`] with serde's message, which names the line
/// and column.
pub fn parse_config<T: serde::de::DeserializeOwned>(config_json: &str) -> Result<T, SourceError> {
    serde_json::from_str(config_json).map_err(|e| SourceError::InvalidConfig(e.to_string()))
}

/// The ABI frame for a frame: the mask split into two `u64`s (bits beyond
/// FAP 68 cleared), flags as 0/1.
pub fn frame_to_abi(frame: &FapFrame) -> abi::FapFrame {
    let mask = frame.mask.0 & FapMask::ALL.0;
    abi::FapFrame {
        time_us: frame.time_us,
        mask: [mask as u64, (mask >> 64) as u64],
        values: frame.values,
        viseme: abi::FapViseme {
            select1: frame.viseme.select1,
            select2: frame.viseme.select2,
            blend: frame.viseme.blend,
            def: u8::from(frame.viseme.def),
        },
        expression: abi::FapExpression {
            select1: frame.expression.select1,
            intensity1: frame.expression.intensity1,
            select2: frame.expression.select2,
            intensity2: frame.expression.intensity2,
            init_face: u8::from(frame.expression.init_face),
            def: u8::from(frame.expression.def),
            _reserved: [0; 2],
        },
        _reserved: 0,
    }
}

/// The frame for an ABI frame, as is: every mask bit is kept, also those
/// beyond FAP 68, and non-zero flags read as `true`; values and ranges are not
/// checked. This is the one conversion both sides of the ABI use: whoever
/// receives a frame checks it with `FapFrame::validate`, which refuses bits
/// beyond FAP 68 instead of silently dropping what the sender meant.
pub fn frame_from_abi(frame: &abi::FapFrame) -> FapFrame {
    FapFrame {
        time_us: frame.time_us,
        mask: FapMask(u128::from(frame.mask[1]) << 64 | u128::from(frame.mask[0])),
        values: frame.values,
        viseme: Viseme {
            select1: frame.viseme.select1,
            select2: frame.viseme.select2,
            blend: frame.viseme.blend,
            def: frame.viseme.def != 0,
        },
        expression: Expression {
            select1: frame.expression.select1,
            intensity1: frame.expression.intensity1,
            select2: frame.expression.select2,
            intensity2: frame.expression.intensity2,
            init_face: frame.expression.init_face != 0,
            def: frame.expression.def != 0,
        },
    }
}

thread_local! {
    // The host of the call in progress on this thread; null outside calls.
    static CURRENT_HOST: Cell<*const FapHost> = const { Cell::new(ptr::null()) };
    // Where the last panic on this thread happened, `file:line:column`, set
    // by the panic hook the shims install, so the host's message says where.
    static LAST_PANIC_AT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs (once) a panic hook that records where a panic happened and
/// then runs the hook that was there before, so panics still print as usual.
/// In a plugin this is the plugin's own copy of std's hook (ABI.md §1).
fn record_panic_locations() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if let Some(at) = info.location() {
                let at = format!("{}:{}:{}", at.file(), at.line(), at.column());
                // try_: a hook must not panic, nor wait on a borrow.
                let _ = LAST_PANIC_AT.try_with(|l| l.try_borrow_mut().map(|mut l| *l = Some(at)));
            }
            previous(info);
        }));
    });
}

/// Writing to the host's log.
///
/// During a call from the host (on the thread of that call) the message goes
/// to the host's log for the instance; elsewhere (other threads, or the
/// source used in-process without a host) it goes to standard error.
pub mod log {
    use super::*;

    /// How much a message matters.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Level {
        /// Something failed.
        Error,
        /// Something looks wrong but the work goes on.
        Warn,
        /// Progress a user may want to see.
        Info,
        /// Detail for plugin developers.
        Debug,
    }

    impl Level {
        fn abi(self) -> u32 {
            match self {
                Level::Error => abi::FAP_LOG_ERROR,
                Level::Warn => abi::FAP_LOG_WARN,
                Level::Info => abi::FAP_LOG_INFO,
                Level::Debug => abi::FAP_LOG_DEBUG,
            }
        }
    }

    /// Logs `message` at `level`.
    pub fn log(level: Level, message: &str) {
        let host = CURRENT_HOST.with(Cell::get);
        if host.is_null() {
            eprintln!("fap plugin {level:?}: {message}");
            return;
        }
        // SAFETY: CURRENT_HOST is only non-null while a shim runs on this
        // thread, and the host keeps its FapHost valid for as long as a call
        // on the instance is in progress (ABI.md §1).
        let host = unsafe { &*host };
        if let Some(log) = host.log {
            // SAFETY: `log` is thread-safe and borrows the message only for
            // the call (ABI.md §2); host_data is the host's own pointer.
            unsafe { log(host.host_data, level.abi(), FapStr::from_str(message)) };
        }
    }

    /// Logs an error.
    pub fn error(message: &str) {
        log(Level::Error, message)
    }
    /// Logs a warning.
    pub fn warn(message: &str) {
        log(Level::Warn, message)
    }
    /// Logs progress a user may want to see.
    pub fn info(message: &str) {
        log(Level::Info, message)
    }
    /// Logs detail for plugin developers.
    pub fn debug(message: &str) {
        log(Level::Debug, message)
    }
}

/// Exports `$type` (a [`Plugin`]) as the plugin of this library: defines
/// `extern "C" fn fap_plugin_entry_v1` returning a static table of shims.
/// See the crate documentation for an example.
#[macro_export]
macro_rules! export_fap_source {
    ($type:ty) => {
        const _: () = $crate::__private::check_strings::<$type>();

        static FAP_PLUGIN_VTABLE: $crate::abi::FapPluginVTable =
            $crate::__private::vtable::<$type>();

        /// The entry point of this facekit plugin (plugins/ABI.md §3).
        #[unsafe(no_mangle)]
        pub extern "C" fn fap_plugin_entry_v1(
            _host_abi_major: u16,
            _host_abi_minor: u16,
        ) -> *const $crate::abi::FapPluginVTable {
            &FAP_PLUGIN_VTABLE
        }
    };
}

/// The macro's machinery; not a stable API.
#[doc(hidden)]
pub mod __private {
    use super::*;

    /// Fails compilation (as a const panic) if the plugin's strings break the
    /// ABI's rules.
    pub const fn check_strings<T: Plugin>() {
        assert!(!T::ID.is_empty(), "Plugin::ID must not be empty");
        assert!(utf8(T::ID), "Plugin::ID must be UTF-8");
        assert!(utf8(T::NAME), "Plugin::NAME must be UTF-8");
        assert!(utf8(T::VERSION), "Plugin::VERSION must be UTF-8");
        if let Some(s) = T::DESCRIPTION {
            assert!(utf8(s), "Plugin::DESCRIPTION must be UTF-8");
        }
        if let Some(s) = T::CONFIG_SCHEMA {
            assert!(utf8(s), "Plugin::CONFIG_SCHEMA must be UTF-8");
        }
    }

    const fn utf8(s: &CStr) -> bool {
        std::str::from_utf8(s.to_bytes()).is_ok()
    }

    const fn opt_ptr(s: Option<&'static CStr>) -> *const std::ffi::c_char {
        match s {
            Some(s) => s.as_ptr(),
            None => ptr::null(),
        }
    }

    /// The table of shims over `T`.
    pub const fn vtable<T: Plugin>() -> FapPluginVTable {
        FapPluginVTable {
            abi_major: abi::FAP_ABI_MAJOR,
            abi_minor: abi::FAP_ABI_MINOR,
            struct_size: size_of::<FapPluginVTable>() as u32,
            id: T::ID.as_ptr(),
            name: T::NAME.as_ptr(),
            version: T::VERSION.as_ptr(),
            description: opt_ptr(T::DESCRIPTION),
            config_schema: opt_ptr(T::CONFIG_SCHEMA),
            create: Some(shims::create::<T>),
            destroy: Some(shims::destroy::<T>),
            stream_info: Some(shims::stream_info::<T>),
            next_frame: Some(shims::next_frame::<T>),
            seek: Some(shims::seek::<T>),
            audio: Some(shims::audio::<T>),
        }
    }
}

/// The `extern "C"` functions of the table. `extern "C"`, not
/// `"C-unwind"`: every body runs inside `catch_unwind`, and should a panic
/// escape anyway the process aborts cleanly instead of unwinding into C
/// (ABI.md §4).
mod shims {
    use super::*;

    /// What the plugin keeps per instance behind the opaque pointer.
    pub(super) struct Instance<T> {
        host: *const FapHost,
        state: State<T>,
        // Audio handed out by the last `audio` call; the ABI keeps it valid
        // until the next call on the instance (ABI.md §1).
        audio: Option<AudioBuffer>,
    }

    enum State<T> {
        Live(T),
        Poisoned(String),
    }

    #[cfg(test)]
    impl<T> Instance<T> {
        pub(super) fn with_live(&mut self, f: impl FnOnce(&mut T)) {
            if let State::Live(source) = &mut self.state {
                f(source)
            }
        }
    }

    enum AudioBuffer {
        Path(String),
        Pcm {
            sample_rate: u32,
            channels: u16,
            samples: Vec<i16>,
        },
    }

    /// Makes `host` the current host of this thread until dropped.
    struct HostGuard(*const FapHost);

    impl HostGuard {
        fn enter(host: *const FapHost) -> HostGuard {
            HostGuard(CURRENT_HOST.with(|c| c.replace(host)))
        }
    }

    impl Drop for HostGuard {
        fn drop(&mut self) {
            CURRENT_HOST.with(|c| c.set(self.0));
        }
    }

    /// The panic's message and, when the hook caught it, where it was.
    fn panic_message(payload: &(dyn Any + Send)) -> String {
        let mut message = if let Some(s) = payload.downcast_ref::<&str>() {
            (*s).to_owned()
        } else if let Some(s) = payload.downcast_ref::<String>() {
            s.clone()
        } else {
            "a panic with a non-string payload".to_owned()
        };
        let at = LAST_PANIC_AT
            .try_with(|l| l.try_borrow_mut().ok().and_then(|mut l| l.take()))
            .ok()
            .flatten();
        if let Some(at) = at {
            message.push_str(" (at ");
            message.push_str(&at);
            message.push(')');
        }
        message
    }

    /// Drops a value whose drop may panic, swallowing (and leaking) a panic.
    fn drop_quietly<V>(value: V) {
        if let Err(payload) = catch_unwind(AssertUnwindSafe(move || drop(value))) {
            // Dropping the payload could panic once more; leak it instead.
            std::mem::forget(payload);
        }
    }

    /// Reports `message` as the error of the call in progress.
    fn set_error(host: *const FapHost, message: &str) {
        if host.is_null() {
            return;
        }
        // SAFETY: the host keeps its FapHost valid from create until destroy
        // returns (ABI.md §1); we are inside a call on its instance.
        let host = unsafe { &*host };
        if let Some(set_error) = host.set_error {
            // SAFETY: called on the thread of the call in progress, with a
            // message borrowed for the call (ABI.md §1, §2).
            unsafe { set_error(host.host_data, FapStr::from_str(message)) };
        }
    }

    fn report(host: *const FapHost, error: &SourceError) -> FapStatus {
        let (status, message) = match error {
            SourceError::Unsupported(what) => (
                FapStatus::UNSUPPORTED,
                format!("{what} is not supported by this source"),
            ),
            SourceError::InvalidConfig(m) => (FapStatus::INVALID_CONFIG, m.clone()),
            SourceError::Io(e) => (FapStatus::IO, e.to_string()),
            SourceError::Malformed(e) => (FapStatus::MALFORMED, e.to_string()),
            SourceError::Failed(e) => (FapStatus::FAILED, e.to_string()),
        };
        set_error(host, &message);
        status
    }

    /// Runs `body` on the live source of `instance`, catching panics and
    /// poisoning the instance when one happens.
    ///
    /// # Safety
    /// `instance` is null or was made by `create::<T>` and not destroyed,
    /// and no other call on it is in progress (ABI.md §2).
    unsafe fn call<T: Plugin>(
        instance: *mut FapInstance,
        what: &str,
        body: impl FnOnce(&mut T, &mut Option<AudioBuffer>, *const FapHost) -> FapStatus,
    ) -> FapStatus {
        if instance.is_null() {
            return FapStatus::FAILED;
        }
        // SAFETY: by the caller's guarantee the pointer is a live
        // Box<Instance<T>> that nobody else is using right now.
        let instance = unsafe { &mut *instance.cast::<Instance<T>>() };
        let host = instance.host;
        let _guard = HostGuard::enter(host);
        let source = match &mut instance.state {
            State::Live(source) => source,
            State::Poisoned(message) => {
                set_error(
                    host,
                    &format!("the instance is poisoned: it panicked earlier ({message})"),
                );
                return FapStatus::PANICKED;
            }
        };
        let audio = &mut instance.audio;
        match catch_unwind(AssertUnwindSafe(|| body(source, audio, host))) {
            Ok(status) => status,
            Err(payload) => {
                let message = panic_message(&*payload);
                drop_quietly(payload);
                let old = std::mem::replace(&mut instance.state, State::Poisoned(message.clone()));
                drop_quietly(old);
                set_error(host, &format!("panicked in {what}: {message}"));
                FapStatus::PANICKED
            }
        }
    }

    pub(super) unsafe extern "C" fn create<T: Plugin>(
        host: *const FapHost,
        config_json: FapStr,
        out: *mut *mut FapInstance,
    ) -> FapStatus {
        let _guard = HostGuard::enter(host);
        record_panic_locations();
        if out.is_null() {
            set_error(host, "create was given a null out pointer");
            return FapStatus::FAILED;
        }
        // SAFETY: the host lends `len` bytes of config for the call (ABI.md §1).
        let Some(bytes) = (unsafe { config_json.as_bytes() }) else {
            set_error(host, "create was given a null configuration");
            return FapStatus::INVALID_CONFIG;
        };
        let Ok(config) = std::str::from_utf8(bytes) else {
            set_error(host, "the configuration is not UTF-8");
            return FapStatus::INVALID_CONFIG;
        };
        match catch_unwind(|| T::new(config)) {
            Ok(Ok(source)) => {
                let instance = Box::new(Instance {
                    host,
                    state: State::Live(source),
                    audio: None,
                });
                // SAFETY: `out` is non-null and points to host memory for
                // one pointer (ABI.md §1).
                unsafe { *out = Box::into_raw(instance).cast::<FapInstance>() };
                FapStatus::OK
            }
            Ok(Err(error)) => report(host, &error),
            Err(payload) => {
                let message = panic_message(&*payload);
                drop_quietly(payload);
                set_error(host, &format!("panicked in create: {message}"));
                FapStatus::PANICKED
            }
        }
    }

    pub(super) unsafe extern "C" fn destroy<T: Plugin>(instance: *mut FapInstance) {
        if instance.is_null() {
            return;
        }
        // SAFETY: destroy is called once per instance made by create::<T>
        // (ABI.md §1), so we own the box now.
        let instance = unsafe { Box::from_raw(instance.cast::<Instance<T>>()) };
        let host = instance.host;
        let _guard = HostGuard::enter(host);
        if let Err(payload) = catch_unwind(AssertUnwindSafe(move || drop(instance))) {
            let message = panic_message(&*payload);
            std::mem::forget(payload);
            log::error(&format!("panicked while being destroyed: {message}"));
        }
    }

    pub(super) unsafe extern "C" fn stream_info<T: Plugin>(
        instance: *mut FapInstance,
        out: *mut FapStreamInfo,
    ) -> FapStatus {
        // SAFETY: the host passes an instance of this plugin (ABI.md §2).
        unsafe {
            call::<T>(instance, "stream_info", |source, _, host| {
                if out.is_null() {
                    set_error(host, "stream_info was given a null out pointer");
                    return FapStatus::FAILED;
                }
                let info = source.info();
                // SAFETY: `out` points to a host FapStreamInfo (ABI.md §1).
                *out = FapStreamInfo {
                    fps_num: info.fps_num,
                    fps_den: info.fps_den,
                    duration_us: info.duration_us.unwrap_or(-1),
                };
                FapStatus::OK
            })
        }
    }

    pub(super) unsafe extern "C" fn next_frame<T: Plugin>(
        instance: *mut FapInstance,
        out: *mut abi::FapFrame,
    ) -> FapStatus {
        // SAFETY: the host passes an instance of this plugin (ABI.md §2).
        unsafe {
            call::<T>(instance, "next_frame", |source, _, host| {
                if out.is_null() {
                    set_error(host, "next_frame was given a null out pointer");
                    return FapStatus::FAILED;
                }
                match source.pull() {
                    Ok(Pull::Frame(frame)) => {
                        // SAFETY: `out` points to a host FapFrame (ABI.md §1).
                        *out = frame_to_abi(&frame);
                        FapStatus::OK
                    }
                    Ok(Pull::Pending) => FapStatus::PENDING,
                    Ok(Pull::End) => FapStatus::END,
                    Err(error) => report(host, &error),
                }
            })
        }
    }

    pub(super) unsafe extern "C" fn seek<T: Plugin>(
        instance: *mut FapInstance,
        time_us: i64,
    ) -> FapStatus {
        // SAFETY: the host passes an instance of this plugin (ABI.md §2).
        unsafe {
            call::<T>(instance, "seek", |source, _, host| {
                match source.seek(time_us) {
                    Ok(()) => FapStatus::OK,
                    Err(error) => report(host, &error),
                }
            })
        }
    }

    pub(super) unsafe extern "C" fn audio<T: Plugin>(
        instance: *mut FapInstance,
        out: *mut FapAudio,
    ) -> FapStatus {
        // SAFETY: the host passes an instance of this plugin (ABI.md §2).
        unsafe {
            call::<T>(instance, "audio", |source, buffer, host| {
                if out.is_null() {
                    set_error(host, "audio was given a null out pointer");
                    return FapStatus::FAILED;
                }
                let audio = match source.audio() {
                    Ok(audio) => audio,
                    Err(error) => return report(host, &error),
                };
                *buffer = match audio {
                    None => None,
                    Some(Audio::WavPath(path)) => match path.to_str() {
                        Some(path) => Some(AudioBuffer::Path(path.to_owned())),
                        None => {
                            set_error(host, &format!("the WAV path {path:?} is not UTF-8"));
                            return FapStatus::FAILED;
                        }
                    },
                    Some(Audio::Pcm {
                        sample_rate,
                        channels,
                        samples,
                    }) => Some(AudioBuffer::Pcm {
                        sample_rate,
                        channels,
                        samples,
                    }),
                };
                let written = match buffer {
                    None => FapAudio::NONE,
                    Some(AudioBuffer::Path(path)) => FapAudio {
                        kind: abi::FAP_AUDIO_WAV_PATH,
                        wav_path: FapStr::from_str(path),
                        ..FapAudio::NONE
                    },
                    Some(AudioBuffer::Pcm {
                        sample_rate,
                        channels,
                        samples,
                    }) => FapAudio {
                        kind: abi::FAP_AUDIO_PCM_S16,
                        sample_rate: *sample_rate,
                        channels: *channels,
                        pcm: samples.as_ptr(),
                        pcm_len: samples.len(),
                        ..FapAudio::NONE
                    },
                };
                // SAFETY: `out` points to a host FapAudio (ABI.md §1); the
                // buffers it points to live in the instance until the next call.
                *out = written;
                FapStatus::OK
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn config_files_are_regular_and_bounded() {
        use std::io::Read;
        let dir = std::env::temp_dir().join(format!("fap-plugin-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let small = dir.join("small.txt");
        std::fs::write(&small, "0123456789").unwrap();
        let mut text = String::new();
        open_config_file(&small, 10, "a note")
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        assert_eq!(text, "0123456789");
        let e = open_config_file(&small, 9, "a note").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert_eq!(
            e.to_string(),
            "10 bytes, larger than the 9 bytes a note may have"
        );
        // A folder and a device (which could be read without end) are refused
        // before anything is read; a missing file keeps its own error.
        for p in [dir.clone(), std::path::PathBuf::from("/dev/zero")] {
            if p.exists() {
                let e = open_config_file(&p, 1 << 20, "a note").unwrap_err();
                assert_eq!(
                    e.kind(),
                    std::io::ErrorKind::InvalidInput,
                    "{}",
                    p.display()
                );
            }
        }
        let e = open_config_file(&dir.join("missing"), 10, "a note").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::NotFound);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A host as the tests see it: remembers errors and log lines.
    #[derive(Default)]
    struct Recorder {
        errors: Mutex<Vec<String>>,
        logs: Mutex<Vec<(u32, String)>>,
    }

    fn text(message: FapStr) -> String {
        // SAFETY: the shims pass strings borrowed for the call.
        String::from_utf8(unsafe { message.as_bytes() }.unwrap().to_vec()).unwrap()
    }

    unsafe extern "C" fn record_log(data: *mut c_void, level: u32, message: FapStr) {
        // SAFETY: host_data is the test's Recorder, alive for the test.
        let recorder = unsafe { &*data.cast::<Recorder>() };
        recorder.logs.lock().unwrap().push((level, text(message)));
    }

    unsafe extern "C" fn record_error(data: *mut c_void, message: FapStr) {
        // SAFETY: host_data is the test's Recorder, alive for the test.
        let recorder = unsafe { &*data.cast::<Recorder>() };
        recorder.errors.lock().unwrap().push(text(message));
    }

    use std::ffi::c_void;

    struct Harness {
        recorder: Box<Recorder>,
        host: Box<FapHost>,
        table: FapPluginVTable,
    }

    impl Harness {
        fn new<T: Plugin>() -> Harness {
            let recorder = Box::<Recorder>::default();
            let host = Box::new(FapHost {
                abi_major: abi::FAP_ABI_MAJOR,
                abi_minor: abi::FAP_ABI_MINOR,
                struct_size: size_of::<FapHost>() as u32,
                host_data: (&*recorder as *const Recorder).cast_mut().cast(),
                log: Some(record_log),
                set_error: Some(record_error),
            });
            Harness {
                recorder,
                host,
                table: __private::vtable::<T>(),
            }
        }

        fn create(&self, config: &str) -> Result<*mut FapInstance, (FapStatus, String)> {
            let mut out = ptr::null_mut();
            // SAFETY: a valid host, a borrowed config and an out pointer.
            let status = unsafe {
                self.table.create.unwrap()(&*self.host, FapStr::from_str(config), &mut out)
            };
            if status == FapStatus::OK {
                assert!(!out.is_null());
                Ok(out)
            } else {
                assert!(out.is_null(), "a failed create wrote an instance");
                Err((status, self.last_error()))
            }
        }

        fn next(&self, instance: *mut FapInstance) -> (FapStatus, abi::FapFrame) {
            let mut frame = abi::FapFrame::ZERO;
            // SAFETY: a live instance of this table and a frame to write.
            let status = unsafe { self.table.next_frame.unwrap()(instance, &mut frame) };
            (status, frame)
        }

        fn last_error(&self) -> String {
            self.recorder
                .errors
                .lock()
                .unwrap()
                .last()
                .cloned()
                .unwrap_or_default()
        }

        fn destroy(&self, instance: *mut FapInstance) {
            // SAFETY: destroyed once.
            unsafe { self.table.destroy.unwrap()(instance) };
        }
    }

    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Config {
        frames: u32,
        #[serde(default)]
        panic_at: Option<u32>,
    }

    struct Counter {
        config: Config,
        n: u32,
        dropped: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    }

    impl Plugin for Counter {
        const ID: &'static CStr = c"org.facekit.test.counter";
        const NAME: &'static CStr = c"Counter";
        const VERSION: &'static CStr = c"1.2.3";
        const CONFIG_SCHEMA: Option<&'static CStr> = Some(c"{\"type\":\"object\"}");

        fn new(config_json: &str) -> Result<Self, SourceError> {
            let config: Config = parse_config(config_json)?;
            if config.frames > 1000 {
                panic!("too many frames: {}", config.frames);
            }
            log::info("counter created");
            Ok(Counter {
                config,
                n: 0,
                dropped: None,
            })
        }
    }

    impl FapSource for Counter {
        fn info(&self) -> StreamInfo {
            StreamInfo {
                fps_num: 30000,
                fps_den: 1001,
                duration_us: None,
            }
        }

        fn pull(&mut self) -> Result<Pull, SourceError> {
            if Some(self.n) == self.config.panic_at {
                panic!("boom at frame {}", self.n);
            }
            if self.n == self.config.frames {
                return Ok(Pull::End);
            }
            let mut frame = FapFrame {
                time_us: i64::from(self.n) * 33_367,
                ..FapFrame::default()
            };
            frame.set(68, self.n as f32).unwrap();
            frame.viseme = Viseme {
                select1: 3,
                select2: 14,
                blend: 63,
                def: true,
            };
            frame.mask.set(1, true);
            self.n += 1;
            Ok(Pull::Frame(frame))
        }

        fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
            if time_us < 0 {
                return Err(SourceError::failed(format!("cannot seek to {time_us} us")));
            }
            self.n = (time_us / 33_367) as u32;
            Ok(())
        }

        fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
            Ok(Some(Audio::Pcm {
                sample_rate: 16_000,
                channels: 1,
                samples: vec![1, -2, 3],
            }))
        }
    }

    impl Drop for Counter {
        fn drop(&mut self) {
            if let Some(flag) = &self.dropped {
                flag.store(true, std::sync::atomic::Ordering::SeqCst);
            }
        }
    }

    #[test]
    fn table_names_the_plugin_and_fills_every_slot() {
        let h = Harness::new::<Counter>();
        // SAFETY: the table's strings are 'static C strings.
        unsafe {
            assert_eq!(CStr::from_ptr(h.table.id), Counter::ID);
            assert_eq!(CStr::from_ptr(h.table.version), c"1.2.3");
            assert_eq!(
                CStr::from_ptr(h.table.config_schema),
                c"{\"type\":\"object\"}"
            );
        }
        assert!(h.table.description.is_null());
        assert_eq!(
            h.table.struct_size as usize,
            abi::FAP_PLUGIN_VTABLE_SIZE_V1_0
        );
        assert!(h.table.seek.is_some() && h.table.audio.is_some());
    }

    #[test]
    fn frames_cross_the_boundary_with_mask_values_and_viseme() {
        let h = Harness::new::<Counter>();
        let instance = h.create(r#"{"frames": 2}"#).unwrap();
        assert_eq!(
            h.recorder.logs.lock().unwrap()[0],
            (abi::FAP_LOG_INFO, "counter created".into())
        );
        let mut info = FapStreamInfo::default();
        // SAFETY: live instance, host memory.
        assert_eq!(
            unsafe { h.table.stream_info.unwrap()(instance, &mut info) },
            FapStatus::OK
        );
        assert_eq!(
            (info.fps_num, info.fps_den, info.duration_us),
            (30000, 1001, -1)
        );
        for n in 0..2u32 {
            let (status, frame) = h.next(instance);
            assert_eq!(status, FapStatus::OK);
            assert_eq!(frame.time_us, i64::from(n) * 33_367);
            assert_eq!(frame.mask, [1, 1 << 3]);
            assert_eq!(frame.values[67], n as f32);
            assert_eq!(
                (frame.viseme.select1, frame.viseme.select2, frame.viseme.def),
                (3, 14, 1)
            );
        }
        assert_eq!(h.next(instance).0, FapStatus::END);
        h.destroy(instance);
    }

    #[test]
    fn bad_config_is_invalid_config_with_serde_message() {
        let h = Harness::new::<Counter>();
        let (status, message) = h.create(r#"{"frames": 2, "fps": 3}"#).unwrap_err();
        assert_eq!(status, FapStatus::INVALID_CONFIG);
        assert!(message.contains("unknown field `fps`"), "{message}");
        let (status, message) = h.create(r#"{"frames": "two"}"#).unwrap_err();
        assert_eq!(status, FapStatus::INVALID_CONFIG);
        assert!(
            message.contains("invalid type") && message.contains("column"),
            "{message}"
        );
        let (status, _) = h.create("{}").unwrap_err();
        assert_eq!(status, FapStatus::INVALID_CONFIG);
    }

    #[test]
    fn panic_in_create_is_reported_without_an_instance() {
        let h = Harness::new::<Counter>();
        let (status, message) = h.create(r#"{"frames": 5000}"#).unwrap_err();
        assert_eq!(status, FapStatus::PANICKED);
        assert!(
            message.starts_with("panicked in create: too many frames: 5000 (at "),
            "{message}"
        );
        assert!(message.contains("plugins/sdk/src/lib.rs:"), "{message}");
    }

    #[test]
    fn panic_in_next_frame_poisons_the_instance_and_drops_the_source() {
        let h = Harness::new::<Counter>();
        let instance = h.create(r#"{"frames": 5, "panic_at": 1}"#).unwrap();
        let dropped = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        // SAFETY: the instance is ours and no call is in progress.
        unsafe {
            let inner = &mut *instance.cast::<shims::Instance<Counter>>();
            inner.with_live(|c| c.dropped = Some(dropped.clone()));
        }
        assert_eq!(h.next(instance).0, FapStatus::OK);
        assert_eq!(h.next(instance).0, FapStatus::PANICKED);
        let error = h.last_error();
        assert!(
            error.starts_with("panicked in next_frame: boom at frame 1 (at "),
            "{error}"
        );
        assert!(error.contains("plugins/sdk/src/lib.rs:"), "{error}");
        assert!(
            dropped.load(std::sync::atomic::Ordering::SeqCst),
            "poisoning drops the source"
        );
        for _ in 0..2 {
            assert_eq!(h.next(instance).0, FapStatus::PANICKED);
            let error = h.last_error();
            assert!(
                error.starts_with(
                    "the instance is poisoned: it panicked earlier (boom at frame 1 (at "
                ),
                "{error}"
            );
        }
        // SAFETY: live (poisoned) instance.
        assert_eq!(
            unsafe { h.table.seek.unwrap()(instance, 0) },
            FapStatus::PANICKED
        );
        h.destroy(instance);
    }

    #[test]
    fn seek_errors_and_audio_buffers_reach_the_host() {
        let h = Harness::new::<Counter>();
        let instance = h.create(r#"{"frames": 10}"#).unwrap();
        // SAFETY: live instance; FapAudio in host memory.
        unsafe {
            assert_eq!(h.table.seek.unwrap()(instance, -1), FapStatus::FAILED);
            assert_eq!(h.last_error(), "cannot seek to -1 us");
            assert_eq!(h.table.seek.unwrap()(instance, 3 * 33_367), FapStatus::OK);
            let mut audio = FapAudio::NONE;
            assert_eq!(h.table.audio.unwrap()(instance, &mut audio), FapStatus::OK);
            assert_eq!(
                (audio.kind, audio.sample_rate, audio.channels),
                (abi::FAP_AUDIO_PCM_S16, 16_000, 1)
            );
            assert_eq!(
                std::slice::from_raw_parts(audio.pcm, audio.pcm_len),
                &[1, -2, 3]
            );
        }
        assert_eq!(h.next(instance).1.values[67], 3.0);
        h.destroy(instance);
    }

    #[test]
    fn default_seek_and_audio_map_to_unsupported_and_none() {
        struct Still;
        impl Plugin for Still {
            const ID: &'static CStr = c"org.facekit.test.still";
            const NAME: &'static CStr = c"Still";
            const VERSION: &'static CStr = c"0.0.1";
            fn new(_: &str) -> Result<Self, SourceError> {
                Ok(Still)
            }
        }
        impl FapSource for Still {
            fn info(&self) -> StreamInfo {
                StreamInfo {
                    fps_num: 25,
                    fps_den: 1,
                    duration_us: Some(0),
                }
            }
            fn pull(&mut self) -> Result<Pull, SourceError> {
                Ok(Pull::Pending)
            }
        }
        let h = Harness::new::<Still>();
        let instance = h.create("{}").unwrap();
        assert_eq!(h.next(instance).0, FapStatus::PENDING);
        // SAFETY: live instance; FapAudio in host memory.
        unsafe {
            assert_eq!(h.table.seek.unwrap()(instance, 0), FapStatus::UNSUPPORTED);
            assert_eq!(h.last_error(), "seeking is not supported by this source");
            let mut audio = FapAudio::NONE;
            audio.kind = 99;
            assert_eq!(h.table.audio.unwrap()(instance, &mut audio), FapStatus::OK);
            assert_eq!(audio.kind, abi::FAP_AUDIO_NONE);
        }
        h.destroy(instance);
    }

    #[test]
    fn frame_conversion_round_trips_and_keeps_bits_beyond_fap_68() {
        let mut frame = FapFrame {
            time_us: -5,
            ..FapFrame::default()
        };
        frame.set(3, 1.5).unwrap();
        frame.set(68, -2.0).unwrap();
        frame.expression = Expression {
            select1: 6,
            intensity1: 63,
            select2: 1,
            intensity2: 7,
            init_face: true,
            def: false,
        };
        frame.mask.set(2, true);
        let abi = frame_to_abi(&frame);
        assert_eq!(abi.mask, [0b110, 1 << 3]);
        assert_eq!(abi.expression.init_face, 1);
        assert_eq!(frame_from_abi(&abi), frame);
        let mut wide = abi;
        wide.mask[1] = u64::MAX;
        // Bits beyond FAP 68 are kept, for the receiver's `validate` to refuse.
        let read = frame_from_abi(&wide);
        assert_eq!(read.mask.0, frame.mask.0 | u128::from(u64::MAX) << 64);
        assert!(read.validate().is_err());
    }
}
