//! The C ABI of facekit content-source plugins.
//!
//! A plugin is a shared library (`.so`, `.dll`, `.dylib`) that exports one
//! function, [`FAP_ENTRY_SYMBOL`] (`fap_plugin_entry_v1`, of type
//! [`FapEntryFn`]). It returns a pointer to a static [`FapPluginVTable`]: the
//! plugin's id, name, version, optional JSON Schema of its configuration, and
//! the functions that create an instance ([`FapInstance`]) from a UTF-8 JSON
//! configuration and pull [`FapFrame`]s from it. The host gives each
//! instance a [`FapHost`] with its services (logging, error reporting).
//!
//! This crate holds only those `#[repr(C)]` types and constants, with no
//! dependencies and no `std`, so that every side (the host, the Rust SDK
//! `fap-plugin`, C plugins through `include/fap_plugin.h`) agrees on one
//! layout. The rules that go with the types (ownership, threading,
//! versioning, panics, configuration, unloading) are stated once, in
//! `plugins/ABI.md`; the section numbers cited below (§n) are that
//! document's. The layout is checked at compile time here with `const`
//! assertions and in C with the mirroring `_Static_assert`s of the header.
//!
//! Rust plugin authors do not use this crate directly: the SDK
//! (`fap_plugin::export_fap_source!`) builds the table.
//!
//! ```
//! use fap_plugin_abi::{FapFrame, FapStatus, FAP_ABI_MAJOR};
//!
//! // A frame carrying FAP 3 (open_jaw) at 0.2 s. Bit n-1 stands for FAP n.
//! let mut frame = FapFrame::ZERO;
//! frame.time_us = 200_000;
//! frame.values[3 - 1] = 120.0;
//! frame.mask[0] |= 1 << (3 - 1);
//! assert_eq!(core::mem::size_of::<FapFrame>(), 312);
//! assert!(FapStatus::OK.is_ok() && !FapStatus::PANICKED.is_ok());
//! assert_eq!(FAP_ABI_MAJOR, 1);
//! ```

#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

use core::ffi::{CStr, c_char, c_void};
use core::mem::{offset_of, size_of};

/// The ABI major version. A change that breaks old plugins or old hosts
/// bumps it, and with it the entry symbol's `_vN` suffix (ABI.md §3).
pub const FAP_ABI_MAJOR: u16 = 1;
/// The ABI minor version: bumped when optional slots are appended to a
/// table (ABI.md §3).
pub const FAP_ABI_MINOR: u16 = 1;
/// The one symbol a plugin exports, a [`FapEntryFn`].
pub const FAP_ENTRY_SYMBOL: &CStr = c"fap_plugin_entry_v1";
/// FAP 1 (viseme), FAP 2 (expression) and the 66 low-level FAPs 3..=68.
pub const FAP_COUNT: usize = 68;

/// The plugin's entry point: `fap_plugin_entry_v1`.
///
/// Called by the host with its own ABI version; returns the plugin's static
/// table, or null to refuse a host it cannot serve. It may be called more
/// than once, from any thread, and must return the same table each time.
pub type FapEntryFn =
    unsafe extern "C" fn(host_abi_major: u16, host_abi_minor: u16) -> *const FapPluginVTable;

/// The result of every plugin call (ABI.md §4). Non-negative values are
/// successes, negative values failures; on a failure the plugin has
/// reported a message through [`FapHost::set_error`] during the call.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FapStatus(pub i32);

impl FapStatus {
    /// Done; for `next_frame`, a frame was written.
    pub const OK: FapStatus = FapStatus(0);
    /// `next_frame`: the stream is over; no frame was written.
    pub const END: FapStatus = FapStatus(1);
    /// `next_frame`: no frame yet (a live source); ask again later.
    pub const PENDING: FapStatus = FapStatus(2);
    /// `create`: the configuration is wrong.
    pub const INVALID_CONFIG: FapStatus = FapStatus(-1);
    /// Reading the plugin's input (a file, a device) failed.
    pub const IO: FapStatus = FapStatus(-2);
    /// Any other failure (an internal error, a lost connection).
    pub const FAILED: FapStatus = FapStatus(-3);
    /// The plugin panicked (or otherwise broke an invariant); the instance is
    /// poisoned and every later call on it fails the same way.
    pub const PANICKED: FapStatus = FapStatus(-4);
    /// The instance cannot do this (seeking a live stream, audio).
    pub const UNSUPPORTED: FapStatus = FapStatus(-5);
    /// The plugin's input (a file, a stream) is malformed; the message says
    /// where (file:line:column or a byte offset). Since ABI 1.1: a 1.0 host
    /// reports it as an unknown failure.
    pub const MALFORMED: FapStatus = FapStatus(-6);

    /// Whether the status is a success (`OK`, `END`, `PENDING`).
    pub const fn is_ok(self) -> bool {
        self.0 >= 0
    }

    /// The name of the status as in the C header (`FAP_STATUS_*`), or
    /// `"unknown"`.
    pub const fn name(self) -> &'static str {
        match self.0 {
            0 => "OK",
            1 => "END",
            2 => "PENDING",
            -1 => "INVALID_CONFIG",
            -2 => "IO",
            -3 => "FAILED",
            -4 => "PANICKED",
            -5 => "UNSUPPORTED",
            -6 => "MALFORMED",
            _ => "unknown",
        }
    }
}

/// A borrowed UTF-8 string, not NUL-terminated: `len` bytes at `ptr`.
/// `ptr` may be null when `len` is 0. Who owns it and how long it lives is
/// stated where it is passed (ABI.md §1).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct FapStr {
    /// The first byte; null only when `len` is 0.
    pub ptr: *const u8,
    /// Length in bytes.
    pub len: usize,
}

impl FapStr {
    /// The empty string.
    pub const EMPTY: FapStr = FapStr {
        ptr: core::ptr::null(),
        len: 0,
    };

    /// Borrows `s`; the result lives as long as `s` does.
    pub const fn from_str(s: &str) -> FapStr {
        FapStr {
            ptr: s.as_ptr(),
            len: s.len(),
        }
    }

    /// The bytes, or `None` when `ptr` is null and `len` is not 0.
    ///
    /// # Safety
    /// Unless null, `ptr` must point to `len` initialised bytes that stay
    /// valid and unchanged for `'a`.
    pub unsafe fn as_bytes<'a>(self) -> Option<&'a [u8]> {
        if self.ptr.is_null() {
            return (self.len == 0).then_some(&[][..]);
        }
        // SAFETY: the caller guarantees `len` readable bytes at `ptr` for 'a.
        Some(unsafe { core::slice::from_raw_parts(self.ptr, self.len) })
    }
}

/// FAP 1: a blend of two visemes (ISO/IEC 14496-2): `select1 * blend/63 +
/// select2 * (1 - blend/63)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FapViseme {
    /// First viseme, 0 (neutral) ..= 14.
    pub select1: u8,
    /// Second viseme, 0 ..= 14.
    pub select2: u8,
    /// 0 ..= 63.
    pub blend: u8,
    /// The standard's `viseme_def` bit: 0 or 1.
    pub def: u8,
}

/// FAP 2: two expressions, each at `intensity / 63` (ISO/IEC 14496-2).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FapExpression {
    /// First expression, 0 (neutral) ..= 6.
    pub select1: u8,
    /// 0 ..= 63.
    pub intensity1: u8,
    /// Second expression, 0 ..= 6.
    pub select2: u8,
    /// 0 ..= 63.
    pub intensity2: u8,
    /// The standard's `init_face` bit: 0 or 1.
    pub init_face: u8,
    /// The standard's `expression_def` bit: 0 or 1.
    pub def: u8,
    /// Zero.
    pub _reserved: [u8; 2],
}

/// One frame of FAPs, written by the plugin into host memory (ABI.md §1).
/// Mirrors `mpeg4_fap::FapFrame`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FapFrame {
    /// Presentation time in microseconds from the start of the stream;
    /// never decreasing between seeks.
    pub time_us: i64,
    /// Which FAPs this frame carries: bit `n - 1` (counting from bit 0 of
    /// `mask[0]`, then `mask[1]`) stands for FAP `n`. Bits 68..128 are zero.
    /// Two `u64` rather than a `u128`, whose C ABI is not portable.
    pub mask: [u64; 2],
    /// `values[n - 1]` is low-level FAP `n` (3..=68) in its FAPU; finite
    /// where the mask has the FAP. Entries 0 and 1 are unused (see
    /// `viseme`, `expression`).
    pub values: [f32; FAP_COUNT],
    /// FAP 1, meaningful when bit 0 of the mask is set.
    pub viseme: FapViseme,
    /// FAP 2, meaningful when bit 1 of the mask is set.
    pub expression: FapExpression,
    /// Zero. Makes the tail padding explicit, so C and Rust agree on 312.
    pub _reserved: u32,
}

impl FapFrame {
    /// The frame with nothing in it, at time 0.
    pub const ZERO: FapFrame = FapFrame {
        time_us: 0,
        mask: [0; 2],
        values: [0.0; FAP_COUNT],
        viseme: FapViseme {
            select1: 0,
            select2: 0,
            blend: 0,
            def: 0,
        },
        expression: FapExpression {
            select1: 0,
            intensity1: 0,
            select2: 0,
            intensity2: 0,
            init_face: 0,
            def: 0,
            _reserved: [0; 2],
        },
        _reserved: 0,
    };
}

impl Default for FapFrame {
    fn default() -> Self {
        FapFrame::ZERO
    }
}

/// What a stream is: written by the plugin into host memory.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FapStreamInfo {
    /// Frame rate as a rational, `fps_num / fps_den` frames per second;
    /// both non-zero.
    pub fps_num: u32,
    /// The seconds that `fps_num` frames take; non-zero.
    pub fps_den: u32,
    /// Length of the stream in microseconds, or -1 when unknown.
    pub duration_us: i64,
}

/// [`FapAudio::kind`]: the instance has no sound.
pub const FAP_AUDIO_NONE: u32 = 0;
/// [`FapAudio::kind`]: a WAV file, `wav_path`.
pub const FAP_AUDIO_WAV_PATH: u32 = 1;
/// [`FapAudio::kind`]: interleaved signed 16-bit PCM, `pcm`.
pub const FAP_AUDIO_PCM_S16: u32 = 2;

/// The sound that goes with an instance's animation, written by the plugin
/// into host memory by the optional `audio` slot. The memory `wav_path` and
/// `pcm` point to is the plugin's; it stays valid until the next call on
/// the same instance (or its destruction), and the host copies what it keeps
/// (ABI.md §1).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct FapAudio {
    /// One of `FAP_AUDIO_NONE`, `FAP_AUDIO_WAV_PATH`, `FAP_AUDIO_PCM_S16`.
    pub kind: u32,
    /// PCM: samples per second per channel; otherwise 0.
    pub sample_rate: u32,
    /// PCM: number of interleaved channels (1 or more); otherwise 0.
    pub channels: u16,
    /// Zero.
    pub _reserved0: u16,
    /// Zero.
    pub _reserved1: u32,
    /// WAV_PATH: the file's path, UTF-8, absolute or relative to the
    /// process's working directory.
    pub wav_path: FapStr,
    /// PCM: `pcm_len` samples (all channels counted), interleaved.
    pub pcm: *const i16,
    /// PCM: the number of samples at `pcm`, a multiple of `channels`;
    /// otherwise 0.
    pub pcm_len: usize,
}

impl FapAudio {
    /// No sound.
    pub const NONE: FapAudio = FapAudio {
        kind: FAP_AUDIO_NONE,
        sample_rate: 0,
        channels: 0,
        _reserved0: 0,
        _reserved1: 0,
        wav_path: FapStr::EMPTY,
        pcm: core::ptr::null(),
        pcm_len: 0,
    };
}

/// An instance of a plugin's source: opaque to the host, owned by the
/// plugin from `create` to `destroy`.
#[repr(C)]
pub struct FapInstance {
    _private: [u8; 0],
}

/// [`FapHost::log`] level: something failed.
pub const FAP_LOG_ERROR: u32 = 1;
/// [`FapHost::log`] level: something looks wrong but the work goes on.
pub const FAP_LOG_WARN: u32 = 2;
/// [`FapHost::log`] level: progress a user may want to see.
pub const FAP_LOG_INFO: u32 = 3;
/// [`FapHost::log`] level: detail for plugin developers.
pub const FAP_LOG_DEBUG: u32 = 4;

/// The host's services for one instance: host-owned, valid from the start of
/// `create` until `destroy` of that instance returns (ABI.md §1). Both
/// function slots are always filled by hosts of ABI 1.x.
#[repr(C)]
pub struct FapHost {
    /// Major version of the ABI the host follows ([`FAP_ABI_MAJOR`]).
    pub abi_major: u16,
    /// Minor version of the ABI the host follows.
    pub abi_minor: u16,
    /// `size_of::<FapHost>()` as the host knows it; a plugin reads no field
    /// that lies beyond it.
    pub struct_size: u32,
    /// The host's context, passed back to the functions below.
    pub host_data: *mut c_void,
    /// Writes a log message (UTF-8, borrowed for the call). Thread-safe: may
    /// be called from any thread, also outside calls into the plugin, while
    /// the `FapHost` is valid.
    pub log: Option<unsafe extern "C" fn(host_data: *mut c_void, level: u32, message: FapStr)>,
    /// Sets the message of the failure that the plugin is about to return
    /// from the call in progress (UTF-8, copied by the host before it
    /// returns). Call it only on the thread of a call in progress on this
    /// instance (or of `create`); the last message set wins.
    pub set_error: Option<unsafe extern "C" fn(host_data: *mut c_void, message: FapStr)>,
}

/// The plugin's table: static, immutable, returned by the entry function.
///
/// Every pointer here is `'static`. Function slots are `Option`s because a
/// C plugin may leave them NULL: the host checks the required ones
/// (`create`, `destroy`, `stream_info`, `next_frame`) before it uses the
/// table; `seek` and `audio` are optional. Slots added in later minors are
/// appended after `audio`, and the host reads only `struct_size` bytes
/// (ABI.md §3).
///
/// Each function's thread rule (ABI.md §2): the `FapInstance` functions are
/// called one at a time per instance, possibly from different threads;
/// `create` may run concurrently with anything.
#[repr(C)]
pub struct FapPluginVTable {
    /// Major version of the ABI the table follows: [`FAP_ABI_MAJOR`].
    pub abi_major: u16,
    /// Minor version of the ABI the plugin was built for.
    pub abi_minor: u16,
    /// `size_of::<FapPluginVTable>()` as the plugin knows it.
    pub struct_size: u32,
    /// A stable unique id, reverse-DNS style (`org.facekit.fap-file`):
    /// NUL-terminated UTF-8, not empty.
    pub id: *const c_char,
    /// A human-readable name, NUL-terminated UTF-8.
    pub name: *const c_char,
    /// The plugin's own version (semver), NUL-terminated UTF-8.
    pub version: *const c_char,
    /// One line on what the source produces, NUL-terminated UTF-8, or null.
    pub description: *const c_char,
    /// The JSON Schema of the configuration, NUL-terminated UTF-8, or null.
    pub config_schema: *const c_char,
    /// Makes an instance from a configuration: UTF-8 JSON text, borrowed
    /// for the call, already checked by the host to be well-formed JSON.
    /// On `OK` writes the instance to `*out`; on failure (`INVALID_CONFIG`,
    /// `IO`, `FAILED`, `PANICKED`) writes nothing there and calls
    /// `host->set_error`. `host` stays valid until `destroy` of the
    /// instance returns, so the plugin may keep it.
    pub create: Option<
        unsafe extern "C" fn(
            host: *const FapHost,
            config_json: FapStr,
            out: *mut *mut FapInstance,
        ) -> FapStatus,
    >,
    /// Frees the instance. Called exactly once per instance, also after a
    /// failure or a panic.
    pub destroy: Option<unsafe extern "C" fn(instance: *mut FapInstance)>,
    /// Writes the stream's frame rate and duration to `*out`. Called once,
    /// right after `create`; the host keeps the answer.
    pub stream_info: Option<
        unsafe extern "C" fn(instance: *mut FapInstance, out: *mut FapStreamInfo) -> FapStatus,
    >,
    /// Writes the next frame to `*out` and returns `OK`, or returns `END`
    /// (the stream is over) or `PENDING` (no frame yet) without writing.
    /// The host zeroes `*out` before each call.
    pub next_frame:
        Option<unsafe extern "C" fn(instance: *mut FapInstance, out: *mut FapFrame) -> FapStatus>,
    /// Optional. Moves so that the next frame is the first at or after
    /// `time_us`; may return `UNSUPPORTED`. Null means never supported.
    pub seek: Option<unsafe extern "C" fn(instance: *mut FapInstance, time_us: i64) -> FapStatus>,
    /// Optional. Writes the instance's sound to `*out` (see [`FapAudio`]);
    /// the host sets `*out` to `FapAudio::NONE` before the call. Null means
    /// the plugin never has sound.
    pub audio:
        Option<unsafe extern "C" fn(instance: *mut FapInstance, out: *mut FapAudio) -> FapStatus>,
}

// SAFETY: the table is immutable and its pointers point to 'static,
// immutable data (ABI.md §1), so sharing it between threads is sound; this
// lets plugins put it in a `static`.
unsafe impl Sync for FapPluginVTable {}

/// The size of a `FapPluginVTable` at ABI 1.0: the least `struct_size` a
/// host accepts, since it covers every required slot.
pub const FAP_PLUGIN_VTABLE_SIZE_V1_0: usize = 8 + 11 * size_of::<usize>();

// Layout assertions, mirrored by `_Static_assert`s in include/fap_plugin.h
// and compared field by field against a compiled C program in the host's
// tests. Pointer-sized fields are counted in `usize`s so the same formulas
// hold on 32- and 64-bit targets.
const P: usize = size_of::<usize>();
const _: () = assert!(size_of::<*const u8>() == P && size_of::<Option<FapEntryFn>>() == P);
const _: () = assert!(size_of::<FapStatus>() == 4);
const _: () = assert!(size_of::<FapStr>() == 2 * P);
const _: () = assert!(size_of::<FapViseme>() == 4);
const _: () = assert!(size_of::<FapExpression>() == 8);
const _: () = assert!(size_of::<FapFrame>() == 312);
const _: () = assert!(offset_of!(FapFrame, mask) == 8);
const _: () = assert!(offset_of!(FapFrame, values) == 24);
const _: () = assert!(offset_of!(FapFrame, viseme) == 296);
const _: () = assert!(offset_of!(FapFrame, expression) == 300);
const _: () = assert!(offset_of!(FapFrame, _reserved) == 308);
const _: () = assert!(size_of::<FapStreamInfo>() == 16);
const _: () = assert!(offset_of!(FapStreamInfo, duration_us) == 8);
const _: () = assert!(size_of::<FapAudio>() == 16 + 4 * P);
const _: () = assert!(offset_of!(FapAudio, wav_path) == 16);
const _: () = assert!(offset_of!(FapAudio, pcm) == 16 + 2 * P);
const _: () = assert!(offset_of!(FapAudio, pcm_len) == 16 + 3 * P);
const _: () = assert!(size_of::<FapHost>() == 8 + 3 * P);
const _: () = assert!(offset_of!(FapHost, set_error) == 8 + 2 * P);
const _: () = assert!(size_of::<FapPluginVTable>() == FAP_PLUGIN_VTABLE_SIZE_V1_0);
const _: () = assert!(offset_of!(FapPluginVTable, id) == 8);
const _: () = assert!(offset_of!(FapPluginVTable, create) == 8 + 5 * P);
const _: () = assert!(offset_of!(FapPluginVTable, audio) == 8 + 10 * P);

/// The layout of every ABI type as `(type, field, offset, size)`; the
/// field is `""` for the whole type's size. The host's tests compare it
/// with what a C compiler makes of `include/fap_plugin.h`.
pub const LAYOUT: &[(&str, &str, usize, usize)] = {
    macro_rules! field {
        ($t:ident, $f:ident) => {
            (
                stringify!($t),
                stringify!($f),
                offset_of!($t, $f),
                size_of_field(|v: &$t| &v.$f),
            )
        };
    }
    const fn size_of_field<T, F>(_: fn(&T) -> &F) -> usize {
        size_of::<F>()
    }
    &[
        ("FapStr", "", 0, size_of::<FapStr>()),
        field!(FapStr, ptr),
        field!(FapStr, len),
        ("FapViseme", "", 0, size_of::<FapViseme>()),
        field!(FapViseme, select1),
        field!(FapViseme, select2),
        field!(FapViseme, blend),
        field!(FapViseme, def),
        ("FapExpression", "", 0, size_of::<FapExpression>()),
        field!(FapExpression, select1),
        field!(FapExpression, intensity1),
        field!(FapExpression, select2),
        field!(FapExpression, intensity2),
        field!(FapExpression, init_face),
        field!(FapExpression, def),
        field!(FapExpression, _reserved),
        ("FapFrame", "", 0, size_of::<FapFrame>()),
        field!(FapFrame, time_us),
        field!(FapFrame, mask),
        field!(FapFrame, values),
        field!(FapFrame, viseme),
        field!(FapFrame, expression),
        field!(FapFrame, _reserved),
        ("FapStreamInfo", "", 0, size_of::<FapStreamInfo>()),
        field!(FapStreamInfo, fps_num),
        field!(FapStreamInfo, fps_den),
        field!(FapStreamInfo, duration_us),
        ("FapAudio", "", 0, size_of::<FapAudio>()),
        field!(FapAudio, kind),
        field!(FapAudio, sample_rate),
        field!(FapAudio, channels),
        field!(FapAudio, _reserved0),
        field!(FapAudio, _reserved1),
        field!(FapAudio, wav_path),
        field!(FapAudio, pcm),
        field!(FapAudio, pcm_len),
        ("FapHost", "", 0, size_of::<FapHost>()),
        field!(FapHost, abi_major),
        field!(FapHost, abi_minor),
        field!(FapHost, struct_size),
        field!(FapHost, host_data),
        field!(FapHost, log),
        field!(FapHost, set_error),
        ("FapPluginVTable", "", 0, size_of::<FapPluginVTable>()),
        field!(FapPluginVTable, abi_major),
        field!(FapPluginVTable, abi_minor),
        field!(FapPluginVTable, struct_size),
        field!(FapPluginVTable, id),
        field!(FapPluginVTable, name),
        field!(FapPluginVTable, version),
        field!(FapPluginVTable, description),
        field!(FapPluginVTable, config_schema),
        field!(FapPluginVTable, create),
        field!(FapPluginVTable, destroy),
        field!(FapPluginVTable, stream_info),
        field!(FapPluginVTable, next_frame),
        field!(FapPluginVTable, seek),
        field!(FapPluginVTable, audio),
    ]
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_names_match_the_header_and_signs_split_success_from_failure() {
        for (s, name, ok) in [
            (FapStatus::OK, "OK", true),
            (FapStatus::END, "END", true),
            (FapStatus::PENDING, "PENDING", true),
            (FapStatus::INVALID_CONFIG, "INVALID_CONFIG", false),
            (FapStatus::IO, "IO", false),
            (FapStatus::FAILED, "FAILED", false),
            (FapStatus::PANICKED, "PANICKED", false),
            (FapStatus::UNSUPPORTED, "UNSUPPORTED", false),
        ] {
            assert_eq!(s.name(), name);
            assert_eq!(s.is_ok(), ok, "{name}");
        }
        assert_eq!(FapStatus(-99).name(), "unknown");
    }

    #[test]
    fn fap_str_null_is_empty_only_with_zero_length() {
        // SAFETY: null pointers are never read.
        unsafe {
            assert_eq!(FapStr::EMPTY.as_bytes(), Some(&[][..]));
            let bad = FapStr {
                ptr: core::ptr::null(),
                len: 3,
            };
            assert_eq!(bad.as_bytes(), None);
            assert_eq!(FapStr::from_str("jaw").as_bytes(), Some(&b"jaw"[..]));
        }
    }

    #[test]
    fn layout_table_lists_whole_types_before_their_fields() {
        let mut current = "";
        for &(ty, field, offset, size) in LAYOUT {
            if field.is_empty() {
                current = ty;
            } else {
                assert_eq!(ty, current, "{ty}.{field} is out of order");
                let whole = LAYOUT.iter().find(|l| l.0 == ty && l.1.is_empty()).unwrap();
                assert!(offset + size <= whole.3, "{ty}.{field} overflows its type");
            }
        }
    }
}
