//! A safe face over the hand-written FFI (`ffi.rs`): synthesis with its events, voices,
//! text to phonemes.
//!
//! espeak-ng keeps its voice, its parameters, its output buffer and its
//! callback in global variables and is not thread-safe. Every call here
//! takes one process-wide lock (`ENGINE`) for its whole length, so two
//! sources speaking at the same time take turns (each synthesis is fast,
//! about a hundred times real time) rather than corrupting each other. The
//! lock also covers the callback: in `AUDIO_OUTPUT_SYNCHRONOUS` mode
//! `espeak_Synth` calls it on the calling thread before it returns.

use std::cell::Cell;
use std::ffi::{CStr, CString, c_char, c_int, c_short, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Mutex;

use crate::ffi;

/// How phoneme events name phonemes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PhonemeNames {
    /// IPA in UTF-8 (`iː`, `ʌ`), the same symbols in every language;
    /// espeak-ng gives pauses an empty name.
    #[default]
    Ipa,
    /// espeak-ng's ASCII mnemonics (`i:`, `V`, `_:`), whose meaning depends on
    /// the language's phoneme table.
    Mnemonic,
}

/// What one synthesis is asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// An installed voice (`en-us`, `it`, `gmw/en-US`, ...).
    pub voice: String,
    /// Words a minute, 80..=450 (espeak-ng's default is 175).
    pub rate: u32,
    /// Base pitch, 0..=100 (50 is normal).
    pub pitch: u32,
    /// The text is SSML (`<speak>`, `<mark name="..."/>`, `<prosody>`).
    pub ssml: bool,
    /// How phoneme events name phonemes.
    pub names: PhonemeNames,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            voice: "en-us".into(),
            rate: DEFAULT_RATE,
            pitch: DEFAULT_PITCH,
            ssml: false,
            names: PhonemeNames::Ipa,
        }
    }
}

/// espeak-ng's normal rate, words a minute (`espeakRATE_NORMAL`).
pub const DEFAULT_RATE: u32 = 175;
/// The normal base pitch.
pub const DEFAULT_PITCH: u32 = 50;
/// The rates espeak-ng accepts (`espeakRATE_MINIMUM..=espeakRATE_MAXIMUM`).
pub const RATES: std::ops::RangeInclusive<u32> = 80..=450;
/// The pitches espeak-ng accepts.
pub const PITCHES: std::ops::RangeInclusive<u32> = 0..=100;

/// What an event says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// A sentence starts.
    Sentence,
    /// A word of `length` characters starts.
    Word {
        /// Its length in characters.
        length: u32,
    },
    /// A phoneme starts (its name as [`SynthOptions::names`] asked).
    Phoneme(String),
    /// An SSML `<mark name="..."/>` is reached.
    Mark(String),
    /// A sentence or clause ends.
    End,
}

/// One espeak-ng event.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Event {
    /// Milliseconds from the start of the audio.
    pub audio_ms: u32,
    /// Characters from the start of the text, 1-based.
    pub text_position: u32,
    /// What happens.
    pub kind: EventKind,
}

/// Whether synthesis goes on after a chunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop synthesis now (the rest of the text is not spoken).
    Stop,
}

/// What a synthesis gave, besides what went to the sink.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Synthesis {
    /// Samples a second (22,050 for espeak-ng's voices).
    pub sample_rate: u32,
    /// Whether the sink stopped it before the end.
    pub stopped: bool,
}

/// An installed voice.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoiceInfo {
    /// Its given name (`English_(America)`).
    pub name: String,
    /// Its file under espeak-ng-data/voices (`gmw/en-US`).
    pub identifier: String,
    /// The languages it speaks, most preferred first (`en-us`, `en`).
    pub languages: Vec<String>,
}

impl VoiceInfo {
    /// Whether `wanted` names this voice: its first language, its identifier
    /// or its name, in any case.
    pub fn answers_to(&self, wanted: &str) -> bool {
        let same = |s: &str| s.eq_ignore_ascii_case(wanted);
        self.languages.iter().any(|l| same(l)) || same(&self.identifier) || same(&self.name)
    }
}

/// Why espeak-ng failed.
#[derive(Debug, thiserror::Error)]
pub enum EspeakError {
    /// `espeak_Initialize` failed (its data folder is missing?).
    #[error(
        "espeak-ng did not start (espeak_Initialize returned {0}); is espeak-ng-data installed?"
    )]
    Initialize(i32),
    /// The voice is not installed.
    #[error("no espeak-ng voice `{voice}` is installed; installed: {installed}")]
    UnknownVoice {
        /// What was asked.
        voice: String,
        /// The installed voices' language names, comma-separated.
        installed: String,
    },
    /// A parameter is out of espeak-ng's range.
    #[error("{name} {value} is out of range {min}..={max}")]
    Parameter {
        /// `rate` or `pitch`.
        name: &'static str,
        /// What was asked.
        value: u32,
        /// The smallest value.
        min: u32,
        /// The largest value.
        max: u32,
    },
    /// The text holds a NUL byte, which C strings cannot carry.
    #[error("the text holds a NUL character at byte {0}")]
    Nul(usize),
    /// An espeak-ng call returned an error code.
    #[error("{call} failed with espeak-ng error {code}")]
    Call {
        /// The function.
        call: &'static str,
        /// Its `espeak_ERROR`.
        code: i32,
    },
}

/// The process-wide lock over espeak-ng's global state, holding how it was
/// initialised (`None` before the first use).
static ENGINE: Mutex<Option<Initialised>> = Mutex::new(None);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Initialised {
    names: PhonemeNames,
    sample_rate: u32,
}

/// The lock, initialised for `names`. espeak-ng fixes the phoneme naming at
/// `espeak_Initialize`, so a change of naming initialises it again (it keeps
/// its data loaded; the buffers are reallocated).
fn engine(
    names: PhonemeNames,
) -> Result<std::sync::MutexGuard<'static, Option<Initialised>>, EspeakError> {
    // A panic while the lock was held (in a sink, resumed after espeak-ng
    // returned) leaves espeak-ng's state consistent: take the lock anyway.
    let mut guard = ENGINE.lock().unwrap_or_else(|p| p.into_inner());
    if guard.is_none_or(|g| g.names != names) {
        let mut options = ffi::INITIALIZE_PHONEME_EVENTS | ffi::INITIALIZE_DONT_EXIT;
        if names == PhonemeNames::Ipa {
            options |= ffi::INITIALIZE_PHONEME_IPA;
        }
        // SAFETY: we hold the lock; a null path means the default data
        // folder; buflength 0 is the default (60 ms). DONT_EXIT makes a
        // missing data folder an error return instead of exit(1).
        let rate = unsafe {
            ffi::espeak_Initialize(ffi::AUDIO_OUTPUT_SYNCHRONOUS, 0, std::ptr::null(), options)
        };
        if rate <= 0 {
            *guard = None;
            return Err(EspeakError::Initialize(rate));
        }
        // SAFETY: we hold the lock; the callback is a plain function that
        // lives as long as the program.
        unsafe { ffi::espeak_SetSynthCallback(Some(synth_callback)) };
        *guard = Some(Initialised {
            names,
            sample_rate: rate as u32,
        });
        *SELECTED.lock().unwrap_or_else(|p| p.into_inner()) = None;
    }
    Ok(guard)
}

/// The installed voices, as `espeak_ListVoices(NULL)` gives them (MBROLA
/// voices and variants left out).
pub fn voices() -> Result<Vec<VoiceInfo>, EspeakError> {
    let _guard = engine(PhonemeNames::Ipa)?;
    // The naming does not matter for listing; initialise with the default
    // one when nothing is initialised yet.
    voices_locked()
}

/// The installed voices, listed once per process (`espeak_ListVoices`
/// reads every voice file; the list does not change while we run).
static VOICES: std::sync::OnceLock<Vec<VoiceInfo>> = std::sync::OnceLock::new();

/// The voice `espeak_SetVoiceByName` last selected (since the last
/// initialisation), so that speaking again in it loads nothing again.
static SELECTED: Mutex<Option<String>> = Mutex::new(None);

fn voices_locked() -> Result<Vec<VoiceInfo>, EspeakError> {
    if let Some(v) = VOICES.get() {
        return Ok(v.clone());
    }
    let v = list_voices()?;
    Ok(VOICES.get_or_init(|| v).clone())
}

fn list_voices() -> Result<Vec<VoiceInfo>, EspeakError> {
    // SAFETY: we hold the lock; a null spec lists every voice. The array
    // and the voices are espeak-ng's, valid until the next ListVoices call,
    // which cannot happen while we hold the lock; everything is copied out.
    let list = unsafe { ffi::espeak_ListVoices(std::ptr::null()) };
    let mut out = Vec::new();
    if list.is_null() {
        return Ok(out);
    }
    for i in 0.. {
        // SAFETY: the array is NULL-terminated; we stop at the NULL.
        let voice = unsafe { *list.add(i) };
        if voice.is_null() {
            break;
        }
        // SAFETY: a non-null entry points to a valid espeak_VOICE.
        let voice = unsafe { &*voice };
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: espeak-ng's strings are NUL-terminated.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        let mut languages = Vec::new();
        if !voice.languages.is_null() {
            // `languages` is (priority byte, NUL-terminated name)* ended by a
            // priority byte of 0.
            let mut p = voice.languages;
            // SAFETY: the list ends with a 0 priority byte; each name is
            // NUL-terminated, so every read stays inside it.
            unsafe {
                while *p != 0 {
                    let name = CStr::from_ptr(p.add(1));
                    languages.push(name.to_string_lossy().into_owned());
                    p = p.add(1 + name.to_bytes_with_nul().len());
                }
            }
        }
        out.push(VoiceInfo {
            name: text(voice.name),
            identifier: text(voice.identifier),
            languages,
        });
    }
    Ok(out)
}

/// Selects `voice` (after checking that it is installed: espeak-ng itself
/// falls back to a near language silently) and the rate and pitch.
fn select(options: &SynthOptions) -> Result<(), EspeakError> {
    for (name, value, range) in [
        ("rate", options.rate, RATES),
        ("pitch", options.pitch, PITCHES),
    ] {
        if !range.contains(&value) {
            return Err(EspeakError::Parameter {
                name,
                value,
                min: *range.start(),
                max: *range.end(),
            });
        }
    }
    let voices = voices_locked()?;
    let unknown = || EspeakError::UnknownVoice {
        voice: options.voice.clone(),
        installed: installed_names(&voices),
    };
    if !voices.iter().any(|v| v.answers_to(&options.voice)) {
        return Err(unknown());
    }
    let mut selected = SELECTED.lock().unwrap_or_else(|p| p.into_inner());
    if selected.as_deref() != Some(options.voice.as_str()) {
        let name = CString::new(options.voice.as_str()).map_err(|_| unknown())?;
        // SAFETY: we hold the lock; `name` is NUL-terminated and outlives
        // the call.
        let code = unsafe { ffi::espeak_SetVoiceByName(name.as_ptr()) };
        if code != ffi::EE_OK {
            *selected = None;
            return Err(unknown());
        }
        *selected = Some(options.voice.clone());
    }
    for (parameter, value, call) in [
        (
            ffi::PARAM_RATE,
            options.rate,
            "espeak_SetParameter(espeakRATE)",
        ),
        (
            ffi::PARAM_PITCH,
            options.pitch,
            "espeak_SetParameter(espeakPITCH)",
        ),
    ] {
        // SAFETY: we hold the lock; plain integers.
        let code = unsafe { ffi::espeak_SetParameter(parameter, value as c_int, 0) };
        if code != ffi::EE_OK {
            return Err(EspeakError::Call { call, code });
        }
    }
    Ok(())
}

/// The installed voices' first language names, sorted, comma-separated.
pub fn installed_names(voices: &[VoiceInfo]) -> String {
    let mut names: Vec<&str> = voices
        .iter()
        .filter_map(|v| v.languages.first().map(String::as_str))
        .collect();
    names.sort_unstable();
    names.dedup();
    names.join(", ")
}

/// What the callback hands each chunk to: the samples of the chunk and the
/// events espeak-ng reported with it.
type Sink<'a> = dyn FnMut(&[i16], &[Event]) -> Flow + 'a;

thread_local! {
    /// The sink of the synthesis running on this thread (set only while
    /// `espeak_Synth` runs, under the lock), as a pointer to a `&mut Sink`.
    static SINK: Cell<*mut c_void> = const { Cell::new(std::ptr::null_mut()) };
    /// A panic caught in the sink, resumed once espeak-ng has returned.
    static PANIC: Cell<Option<Box<dyn std::any::Any + Send>>> = const { Cell::new(None) };
}

/// Synthesises `text` with `options`, handing each chunk of samples and its
/// events to `sink` as espeak-ng produces them (on this thread, before this
/// returns). The events' times are exact in samples: the audio has
/// `audio_ms * sample_rate / 1000` samples before each event.
pub fn synthesize(
    text: &str,
    options: &SynthOptions,
    sink: &mut Sink<'_>,
) -> Result<Synthesis, EspeakError> {
    let text = CString::new(text).map_err(|e| EspeakError::Nul(e.nul_position()))?;
    let guard = engine(options.names)?;
    let sample_rate = guard.map_or(22_050, |g| g.sample_rate);
    select(options)?;
    let mut stopped = false;
    let mut wrapped = |samples: &[i16], events: &[Event]| {
        let flow = sink(samples, events);
        stopped |= flow == Flow::Stop;
        flow
    };
    let mut sink_ref: &mut Sink<'_> = &mut wrapped;
    let sink_ptr: *mut &mut Sink<'_> = &mut sink_ref;
    SINK.with(|s| s.set(sink_ptr.cast()));
    // Clears the thread-local even if something below unwinds.
    struct Clear;
    impl Drop for Clear {
        fn drop(&mut self) {
            SINK.with(|s| s.set(std::ptr::null_mut()));
        }
    }
    let _clear = Clear;
    let mut flags = ffi::CHARS_UTF8;
    if options.ssml {
        flags |= ffi::SSML;
    }
    let bytes = text.as_bytes_with_nul();
    // SAFETY: plain libc call; espeak-ng is its only user we know of, and
    // we hold espeak-ng's lock.
    unsafe { ffi::srand(1) };
    // SAFETY: we hold the lock; `text` is NUL-terminated UTF-8 of `size`
    // bytes and outlives the call; the sink pointer in SINK points to
    // `sink_ref` on this stack frame, which outlives the call; in
    // synchronous mode every callback runs before espeak_Synth returns.
    let code = unsafe {
        ffi::espeak_Synth(
            bytes.as_ptr().cast(),
            bytes.len(),
            0,
            ffi::POS_CHARACTER,
            0,
            flags,
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        )
    };
    drop(_clear);
    if let Some(panic) = PANIC.with(Cell::take) {
        resume_unwind(panic);
    }
    if stopped {
        drain_stopped_clause();
    }
    if code != ffi::EE_OK {
        return Err(EspeakError::Call {
            call: "espeak_Synth",
            code,
        });
    }
    drop(guard);
    Ok(Synthesis {
        sample_rate,
        stopped,
    })
}

/// espeak-ng's synthesis callback: converts the chunk and hands it to the
/// thread's sink. Returns 1 (abort) when the sink says stop or panics.
unsafe extern "C" fn synth_callback(
    wav: *mut c_short,
    numsamples: c_int,
    events: *mut ffi::Event,
) -> c_int {
    let sink = SINK.with(Cell::get).cast::<&mut Sink<'_>>();
    if sink.is_null() {
        return 1; // no synthesis of ours is running: stop whatever this is
    }
    let samples: &[i16] = if wav.is_null() || numsamples <= 0 {
        &[]
    } else {
        // SAFETY: espeak-ng hands `numsamples` samples at `wav`, valid for
        // the call.
        unsafe { std::slice::from_raw_parts(wav, numsamples as usize) }
    };
    let mut list = Vec::new();
    if !events.is_null() {
        for i in 0.. {
            // SAFETY: the event list ends with an event of type
            // LIST_TERMINATED; we stop at it.
            let e = unsafe { *events.add(i) };
            if e.kind == ffi::EVENT_LIST_TERMINATED {
                break;
            }
            // SAFETY: `e` is a valid event of the type it says.
            if let Some(event) = unsafe { convert(&e) } {
                list.push(event);
            }
        }
    }
    // SAFETY: SINK points to a live `&mut Sink` on the stack of
    // `synthesize`, which is inside espeak_Synth on this very thread.
    let sink = unsafe { &mut **sink };
    match catch_unwind(AssertUnwindSafe(|| sink(samples, &list))) {
        Ok(Flow::Continue) => 0,
        Ok(Flow::Stop) => 1,
        Err(panic) => {
            PANIC.with(|p| p.set(Some(panic)));
            1
        }
    }
}

/// One raw event as an [`Event`] (`None` for the kinds we do not use).
///
/// # Safety
/// `e` must be an event espeak-ng delivered in the current callback.
unsafe fn convert(e: &ffi::Event) -> Option<Event> {
    let kind = match e.kind {
        ffi::EVENT_SENTENCE => EventKind::Sentence,
        ffi::EVENT_WORD => EventKind::Word {
            // SAFETY: WORD events carry the word's number in `id.number`,
            // its length in `length`.
            length: e.length.max(0) as u32,
        },
        ffi::EVENT_PHONEME => {
            // SAFETY: PHONEME events carry the name in `id.string`, 8
            // bytes, NUL-terminated unless all 8 are used.
            let bytes = unsafe { e.id.string };
            let bytes: Vec<u8> = bytes
                .iter()
                .map(|&b| b as u8)
                .take_while(|&b| b != 0)
                .collect();
            EventKind::Phoneme(String::from_utf8_lossy(&bytes).into_owned())
        }
        ffi::EVENT_MARK => {
            // SAFETY: MARK events carry a NUL-terminated UTF-8 name in
            // `id.name`, valid during the callback.
            let name = unsafe { e.id.name };
            if name.is_null() {
                EventKind::Mark(String::new())
            } else {
                // SAFETY: as above.
                EventKind::Mark(
                    unsafe { CStr::from_ptr(name) }
                        .to_string_lossy()
                        .into_owned(),
                )
            }
        }
        ffi::EVENT_END => EventKind::End,
        _ => return None,
    };
    Some(Event {
        audio_ms: e.audio_position.max(0) as u32,
        text_position: e.text_position.max(0) as u32,
        kind,
    })
}

/// The phonemes of `text` spoken by `voice`, word by word, as IPA (stress
/// marks left out), through `espeak_TextToPhonemes`: what espeak-ng would
/// say, without synthesis or timing.
pub fn text_to_phonemes(text: &str, voice: &str) -> Result<Vec<Vec<String>>, EspeakError> {
    let text = CString::new(text).map_err(|e| EspeakError::Nul(e.nul_position()))?;
    let _guard = engine(PhonemeNames::Ipa)?;
    select(&SynthOptions {
        voice: voice.to_owned(),
        ..SynthOptions::default()
    })?;
    // Phoneme names separated by '_' (bits 8..23 of phonememode), so that a
    // multi-letter phoneme (`oʊ`, `dʒ`) stays one name.
    let mode = ffi::PHONEMES_IPA | ((b'_' as c_int) << 8);
    let mut ptr: *const c_void = text.as_ptr().cast();
    let mut words = Vec::new();
    while !ptr.is_null() {
        // SAFETY: we hold the lock; `ptr` points into `text` (NUL-terminated
        // UTF-8, alive here) or was set by espeak-ng to the rest of it; the
        // returned string is espeak-ng's buffer, copied before the next call.
        let out = unsafe { ffi::espeak_TextToPhonemes(&mut ptr, ffi::CHARS_UTF8 as c_int, mode) };
        if out.is_null() {
            break;
        }
        // SAFETY: a NUL-terminated string in espeak-ng's buffer.
        let clause = unsafe { CStr::from_ptr(out) }
            .to_string_lossy()
            .into_owned();
        for word in clause.split_whitespace() {
            let phonemes: Vec<String> = word
                .split('_')
                .map(|p| p.replace(['ˈ', 'ˌ'], ""))
                .filter(|p| !p.is_empty())
                .collect();
            if !phonemes.is_empty() {
                words.push(phonemes);
            }
        }
    }
    Ok(words)
}

/// A synthesis stopped mid-clause leaves the rest of its translated clause
/// in espeak-ng's translator (`espeak_Cancel` does not clear it), and the
/// next `espeak_TextToPhonemes` would return it in front of its own first
/// word ("disposed" came back as `ɪ d ɪ s p oʊ z d`). One throwaway call
/// takes it out. Called with the lock held.
fn drain_stopped_clause() {
    let text = c"a";
    let mut ptr: *const c_void = text.as_ptr().cast();
    let mode = ffi::PHONEMES_IPA | ((b'_' as c_int) << 8);
    while !ptr.is_null() {
        // SAFETY: the caller holds the lock; `ptr` points into a static
        // NUL-terminated string or was set by espeak-ng to the rest of it.
        let out = unsafe { ffi::espeak_TextToPhonemes(&mut ptr, ffi::CHARS_UTF8 as c_int, mode) };
        if out.is_null() {
            break;
        }
    }
}

/// espeak-ng's version and data folder (`espeak_Info`).
pub fn version() -> Result<(String, String), EspeakError> {
    let _guard = engine(PhonemeNames::Ipa)?;
    let mut path: *const c_char = std::ptr::null();
    // SAFETY: we hold the lock; both strings are espeak-ng's statics.
    let version = unsafe { ffi::espeak_Info(&mut path) };
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: NUL-terminated statics.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    Ok((text(version), text(path)))
}
