//! The part of espeak-ng's C API (`/usr/include/espeak-ng/speak_lib.h`,
//! libespeak-ng 1.51, API revision 12) this crate uses, declared by hand.
//!
//! Only [`crate::espeak`] calls these, always holding its process-wide lock:
//! espeak-ng keeps its voice, parameters and output buffers in global
//! variables and is not thread-safe.

use std::ffi::{c_char, c_int, c_short, c_uint, c_void};

/// `espeak_AUDIO_OUTPUT::AUDIO_OUTPUT_SYNCHRONOUS`: `espeak_Synth` runs the
/// synthesis on the calling thread and hands every buffer to the callback
/// before it returns.
pub const AUDIO_OUTPUT_SYNCHRONOUS: c_int = 2;

/// `espeakINITIALIZE_PHONEME_EVENTS`: an event at the start of each phoneme.
pub const INITIALIZE_PHONEME_EVENTS: c_int = 0x0001;
/// `espeakINITIALIZE_PHONEME_IPA`: phoneme events name IPA, not mnemonics.
pub const INITIALIZE_PHONEME_IPA: c_int = 0x0002;
/// `espeakINITIALIZE_DONT_EXIT`: return an error instead of calling
/// `exit(1)` when the data folder is missing.
pub const INITIALIZE_DONT_EXIT: c_int = 0x8000;

/// `espeakCHARS_UTF8`.
pub const CHARS_UTF8: c_uint = 1;
/// `espeakSSML`: elements in `< >` are SSML.
pub const SSML: c_uint = 0x10;

/// `espeak_POSITION_TYPE::POS_CHARACTER`.
pub const POS_CHARACTER: c_int = 1;

/// `espeak_PARAMETER::espeakRATE` (words a minute, 80..=450).
pub const PARAM_RATE: c_int = 1;
/// `espeak_PARAMETER::espeakPITCH` (0..=100, 50 normal).
pub const PARAM_PITCH: c_int = 3;

/// `espeakPHONEMES_IPA` for `espeak_TextToPhonemes`.
pub const PHONEMES_IPA: c_int = 0x02;

/// `espeak_ERROR::EE_OK`.
pub const EE_OK: c_int = 0;

/// `espeak_EVENT_TYPE` values.
pub const EVENT_LIST_TERMINATED: c_int = 0;
/// Start of a word.
pub const EVENT_WORD: c_int = 1;
/// Start of a sentence.
pub const EVENT_SENTENCE: c_int = 2;
/// An SSML `<mark>`.
pub const EVENT_MARK: c_int = 3;
/// End of a sentence or clause.
pub const EVENT_END: c_int = 5;
/// Start of a phoneme.
pub const EVENT_PHONEME: c_int = 7;

/// `espeak_EVENT`'s `id` union.
#[repr(C)]
#[derive(Clone, Copy)]
pub union EventId {
    /// WORD and SENTENCE events.
    pub number: c_int,
    /// MARK and PLAY events: a NUL-terminated UTF-8 string.
    pub name: *const c_char,
    /// PHONEME events: NUL-terminated unless all 8 bytes are used.
    pub string: [c_char; 8],
}

/// `espeak_EVENT`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Event {
    /// `espeak_EVENT_TYPE` (a C enum: `int`-sized).
    pub kind: c_int,
    /// The message identifier `espeak_Synth` gave.
    pub unique_identifier: c_uint,
    /// Characters from the start of the text (1-based).
    pub text_position: c_int,
    /// Word length in characters (WORD events).
    pub length: c_int,
    /// Milliseconds within the generated audio.
    pub audio_position: c_int,
    /// Internal.
    pub sample: c_int,
    /// The pointer given to `espeak_Synth`.
    pub user_data: *mut c_void,
    /// What the event names.
    pub id: EventId,
}

/// `espeak_VOICE`.
#[repr(C)]
pub struct Voice {
    /// A given name (UTF-8).
    pub name: *const c_char,
    /// Pairs of (priority byte, NUL-terminated language), ended by a 0 byte.
    pub languages: *const c_char,
    /// The voice file under espeak-ng-data/voices.
    pub identifier: *const c_char,
    /// 0 none, 1 male, 2 female.
    pub gender: u8,
    /// Age in years or 0.
    pub age: u8,
    /// Variant.
    pub variant: u8,
    /// Internal.
    pub xx1: u8,
    /// Internal.
    pub score: c_int,
    /// Internal.
    pub spare: *mut c_void,
}

/// `t_espeak_callback`: return 0 to continue synthesis, 1 to abort it.
pub type SynthCallback =
    unsafe extern "C" fn(wav: *mut c_short, numsamples: c_int, events: *mut Event) -> c_int;

unsafe extern "C" {
    pub fn espeak_Initialize(
        output: c_int,
        buflength: c_int,
        path: *const c_char,
        options: c_int,
    ) -> c_int;
    pub fn espeak_SetSynthCallback(callback: Option<SynthCallback>);
    pub fn espeak_SetVoiceByName(name: *const c_char) -> c_int;
    pub fn espeak_SetParameter(parameter: c_int, value: c_int, relative: c_int) -> c_int;
    pub fn espeak_Synth(
        text: *const c_void,
        size: usize,
        position: c_uint,
        position_type: c_int,
        end_position: c_uint,
        flags: c_uint,
        unique_identifier: *mut c_uint,
        user_data: *mut c_void,
    ) -> c_int;
    pub fn espeak_ListVoices(voice_spec: *const Voice) -> *const *const Voice;
    pub fn espeak_TextToPhonemes(
        textptr: *mut *const c_void,
        textmode: c_int,
        phonememode: c_int,
    ) -> *const c_char;
    pub fn espeak_Info(path_data: *mut *const c_char) -> *const c_char;
}

// libc's generator, which libespeak-ng 1.51 draws from (`rand()` in its
// wave generator and intonation): seeding it before each synthesis makes
// the output the same on every run.
unsafe extern "C" {
    pub fn srand(seed: c_uint);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The layout speak_lib.h gives on LP64 (x86_64, aarch64 Linux).
    #[test]
    #[cfg(target_pointer_width = "64")]
    fn event_layout_matches_the_header() {
        assert_eq!(std::mem::size_of::<Event>(), 40);
        assert_eq!(std::mem::offset_of!(Event, audio_position), 16);
        assert_eq!(std::mem::offset_of!(Event, user_data), 24);
        assert_eq!(std::mem::offset_of!(Event, id), 32);
        assert_eq!(std::mem::size_of::<Voice>(), 40);
    }
}
