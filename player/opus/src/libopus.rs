//! libopus, loaded at run time.
//!
//! Why not linked: `facekit serve` must start on a machine without libopus
//! (it then sends WAV, which every client plays), and a build must not need
//! the `-dev` package. Debian's `libopus0` (which ffmpeg and Chromium pull
//! in) provides `libopus.so.0`; the handful of calls used here are in
//! libopus's stable ABI since 1.0.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::OnceLock;

use crate::OpusError;

/// The names tried, in order: the runtime soname first (no `-dev` needed).
const NAMES: &[&str] = &["libopus.so.0", "libopus.so", "libopus.0.dylib", "opus.dll"];

pub(crate) const OPUS_OK: c_int = 0;
pub(crate) const OPUS_APPLICATION_VOIP: c_int = 2048;
pub(crate) const OPUS_SET_BITRATE_REQUEST: c_int = 4002;
pub(crate) const OPUS_SET_MAX_BANDWIDTH_REQUEST: c_int = 4004;
pub(crate) const OPUS_SET_VBR_REQUEST: c_int = 4006;
pub(crate) const OPUS_SET_COMPLEXITY_REQUEST: c_int = 4010;
pub(crate) const OPUS_SET_SIGNAL_REQUEST: c_int = 4024;
pub(crate) const OPUS_GET_LOOKAHEAD_REQUEST: c_int = 4027;
pub(crate) const OPUS_SIGNAL_VOICE: c_int = 3001;
pub(crate) const OPUS_BANDWIDTH_WIDEBAND: c_int = 1103;

type EncoderCreate = unsafe extern "C" fn(i32, c_int, c_int, *mut c_int) -> *mut c_void;
type EncoderCtl = unsafe extern "C" fn(*mut c_void, c_int, ...) -> c_int;
type Encode = unsafe extern "C" fn(*mut c_void, *const i16, c_int, *mut u8, i32) -> i32;
type Destroy = unsafe extern "C" fn(*mut c_void);
type DecoderCreate = unsafe extern "C" fn(i32, c_int, *mut c_int) -> *mut c_void;
type Decode = unsafe extern "C" fn(*mut c_void, *const u8, i32, *mut i16, c_int, c_int) -> c_int;
type StrError = unsafe extern "C" fn(c_int) -> *const c_char;
type VersionString = unsafe extern "C" fn() -> *const c_char;

/// The entry points of a loaded libopus.
pub(crate) struct Api {
    // Held so that the function pointers below stay valid.
    _library: libloading::Library,
    pub encoder_create: EncoderCreate,
    pub encoder_ctl: EncoderCtl,
    pub encode: Encode,
    pub encoder_destroy: Destroy,
    pub decoder_create: DecoderCreate,
    pub decode: Decode,
    pub decoder_destroy: Destroy,
    strerror: StrError,
    version: VersionString,
}

impl Api {
    /// libopus's words for an error code.
    pub fn message(&self, code: c_int) -> String {
        // SAFETY: opus_strerror returns a pointer to a static NUL-terminated
        // string for every code (unknown codes included).
        let p = unsafe { (self.strerror)(code) };
        if p.is_null() {
            return format!("error {code}");
        }
        // SAFETY: p is non-null and points to a static C string (above).
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    /// The library's version string (`libopus 1.3.1`).
    pub fn version(&self) -> String {
        // SAFETY: opus_get_version_string returns a static C string.
        let p = unsafe { (self.version)() };
        if p.is_null() {
            return "libopus".into();
        }
        // SAFETY: p is non-null and static (above).
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The process's libopus: loaded on first use, kept for the process.
pub(crate) fn api() -> Result<&'static Api, OpusError> {
    static API: OnceLock<Result<Api, String>> = OnceLock::new();
    API.get_or_init(load)
        .as_ref()
        .map_err(|reason| OpusError::Unavailable {
            reason: reason.clone(),
        })
}

fn load() -> Result<Api, String> {
    let mut tried = Vec::new();
    for name in NAMES {
        // SAFETY: loading libopus runs no initialisers with preconditions
        // (it has no constructors beyond the C runtime's).
        match unsafe { libloading::Library::new(*name) } {
            Ok(library) => return resolve(library).map_err(|e| format!("{name}: {e}")),
            Err(e) => tried.push(format!("{name}: {e}")),
        }
    }
    Err(format!(
        "libopus not found (install libopus0): {}",
        tried.join("; ")
    ))
}

fn resolve(library: libloading::Library) -> Result<Api, libloading::Error> {
    // SAFETY: each symbol is looked up with the signature of its declaration
    // in libopus's opus.h (1.0 and later), and the pointers are kept only
    // together with the library that holds them (`_library`).
    unsafe {
        let encoder_create = *library.get::<EncoderCreate>(b"opus_encoder_create\0")?;
        let encoder_ctl = *library.get::<EncoderCtl>(b"opus_encoder_ctl\0")?;
        let encode = *library.get::<Encode>(b"opus_encode\0")?;
        let encoder_destroy = *library.get::<Destroy>(b"opus_encoder_destroy\0")?;
        let decoder_create = *library.get::<DecoderCreate>(b"opus_decoder_create\0")?;
        let decode = *library.get::<Decode>(b"opus_decode\0")?;
        let decoder_destroy = *library.get::<Destroy>(b"opus_decoder_destroy\0")?;
        let strerror = *library.get::<StrError>(b"opus_strerror\0")?;
        let version = *library.get::<VersionString>(b"opus_get_version_string\0")?;
        Ok(Api {
            _library: library,
            encoder_create,
            encoder_ctl,
            encode,
            encoder_destroy,
            decoder_create,
            decode,
            decoder_destroy,
            strerror,
            version,
        })
    }
}
