//! A safe owner of one `ps_decoder_t`, every call into the library under
//! one process-wide lock.
//!
//! A decoder is never shared between threads, but SphinxBase keeps global
//! state (its log sink, which `ps_init` and every `E_INFO` touch), so two
//! decoders on two threads could race on it: every call this crate makes
//! into the library holds [`LOCK`].

use std::ffi::{CStr, CString, c_char, c_int};
use std::ptr::NonNull;
use std::sync::{Mutex, MutexGuard, Once};

use crate::RecogniserError;
use crate::ffi;

/// Held for every call into libpocketsphinx / libsphinxbase.
static LOCK: Mutex<()> = Mutex::new(());

/// Silences SphinxBase's log once, before the first decoder is made.
static QUIET: Once = Once::new();

/// The lock, and the log silenced. A panic while holding it leaves no
/// half-done library state that the next caller could trip on (every
/// utterance starts with `ps_start_utt`), so a poisoned lock is taken over.
fn lock() -> MutexGuard<'static, ()> {
    let guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    QUIET.call_once(|| {
        // SAFETY: we hold the lock; NULL is the documented "disable logging"
        // value and the library keeps no pointer to it.
        unsafe { ffi::err_set_logfp(std::ptr::null_mut()) }
    });
    guard
}

/// One segment of the best hypothesis: the word (a phone, a phone spelt as
/// a word, or a filler) and its frames, inclusive, at 100 frames a second.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Segment {
    pub word: String,
    pub first_frame: i32,
    pub last_frame: i32,
}

/// An initialised decoder.
pub(crate) struct Decoder {
    ps: NonNull<ffi::Decoder>,
    /// `cmd_ln_parse_r` keeps pointers into its `argv`: the strings live as
    /// long as the decoder that holds the configuration.
    _argv: Vec<CString>,
    /// Live CMN's cepstral mean just after `ps_init` (`-cmninit`), restored
    /// before every utterance so that an utterance's result does not depend
    /// on the ones decoded before it.
    cmn_start: Vec<f32>,
}

// SAFETY: a `ps_decoder_t` has no thread affinity (no thread-local state);
// `Decoder` is not `Sync` and every call into the library through it holds
// `LOCK`, so it is used from one thread at a time.
unsafe impl Send for Decoder {}

fn c_string(what: &'static str, s: &str) -> Result<CString, RecogniserError> {
    CString::new(s).map_err(|_| RecogniserError::Engine {
        call: what,
        detail: format!("the argument {s:?} contains a NUL byte"),
    })
}

impl Decoder {
    /// `ps_init` over the configuration `args` (`-name value` pairs of
    /// `ps_args()`).
    pub fn new(args: &[(&str, String)]) -> Result<Decoder, RecogniserError> {
        let mut argv = Vec::with_capacity(args.len() * 2);
        for (name, value) in args {
            argv.push(c_string("cmd_ln_parse_r", name)?);
            argv.push(c_string("cmd_ln_parse_r", value)?);
        }
        let mut ptrs: Vec<*mut c_char> = argv.iter().map(|s| s.as_ptr() as *mut c_char).collect();
        let _guard = lock();
        // SAFETY: we hold the lock; `ptrs` holds `argv.len()` pointers to
        // NUL-terminated strings that `argv` keeps alive as long as the
        // decoder (the library only reads them); `ps_args()` is a static.
        let config = unsafe {
            ffi::cmd_ln_parse_r(
                std::ptr::null_mut(),
                ffi::ps_args(),
                ptrs.len() as i32,
                ptrs.as_mut_ptr(),
                1,
            )
        };
        if config.is_null() {
            return Err(RecogniserError::Engine {
                call: "cmd_ln_parse_r",
                detail: format!("the configuration {args:?} was refused"),
            });
        }
        // SAFETY: `config` is a valid configuration; `ps_init` takes its own
        // reference, so ours is released right after whatever it returns.
        let ps = unsafe {
            let ps = ffi::ps_init(config);
            ffi::cmd_ln_free_r(config);
            ps
        };
        let ps = NonNull::new(ps).ok_or_else(|| RecogniserError::Engine {
            call: "ps_init",
            detail: "the acoustic model did not load (a damaged or foreign model folder?)".into(),
        })?;
        // SAFETY: we hold the lock; `ps` is live, its `feat_t` starts with
        // the fields of `FeatHead` (layout checked in ffi's tests) and lives
        // as long as the decoder; `cmn_start` has room for `cepsize` floats.
        let cmn_start = unsafe {
            let feat = ffi::ps_get_feat(ps.as_ptr());
            let cepsize = if feat.is_null() {
                0
            } else {
                (*feat).cepsize.clamp(0, 64) as usize
            };
            let mut v = vec![0f32; cepsize];
            if cepsize > 0 && !(*feat).cmn_struct.is_null() {
                ffi::cmn_live_get((*feat).cmn_struct, v.as_mut_ptr());
            } else {
                v.clear();
            }
            v
        };
        Ok(Decoder {
            ps,
            _argv: argv,
            cmn_start,
        })
    }

    /// Adds `word` with the pronunciation `phones` (space-separated phones
    /// of the acoustic model) to the dictionary.
    pub fn add_word(
        &mut self,
        word: &str,
        phones: &str,
        update: bool,
    ) -> Result<(), RecogniserError> {
        let (w, p) = (
            c_string("ps_add_word", word)?,
            c_string("ps_add_word", phones)?,
        );
        let _guard = lock();
        // SAFETY: we hold the lock; `self.ps` is a live decoder; both strings
        // are NUL-terminated and copied by the library.
        let id = unsafe {
            ffi::ps_add_word(
                self.ps.as_ptr(),
                w.as_ptr(),
                p.as_ptr(),
                c_int::from(update),
            )
        };
        if id < 0 {
            return Err(RecogniserError::Engine {
                call: "ps_add_word",
                detail: format!("the word {word:?} ({phones}) was refused"),
            });
        }
        Ok(())
    }

    /// Makes the JSGF grammar `jsgf` the search `name` and selects it.
    pub fn set_jsgf(&mut self, name: &str, jsgf: &str) -> Result<(), RecogniserError> {
        let (n, g) = (
            c_string("ps_set_jsgf_string", name)?,
            c_string("ps_set_jsgf_string", jsgf)?,
        );
        let _guard = lock();
        // SAFETY: we hold the lock; `self.ps` is live; both strings are
        // NUL-terminated and only read during the call.
        let rc = unsafe { ffi::ps_set_jsgf_string(self.ps.as_ptr(), n.as_ptr(), g.as_ptr()) };
        if rc != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_set_jsgf_string",
                detail: "the phone grammar was refused".into(),
            });
        }
        // SAFETY: as above; the search `name` exists now.
        if unsafe { ffi::ps_set_search(self.ps.as_ptr(), n.as_ptr()) } != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_set_search",
                detail: name.into(),
            });
        }
        Ok(())
    }

    /// Makes phone recognition with the phonetic language model at `path`
    /// the search `name` and selects it.
    pub fn set_allphone(&mut self, name: &str, path: &str) -> Result<(), RecogniserError> {
        let (n, p) = (
            c_string("ps_set_allphone_file", name)?,
            c_string("ps_set_allphone_file", path)?,
        );
        let _guard = lock();
        // SAFETY: we hold the lock; `self.ps` is live; both strings are
        // NUL-terminated and only read during the call.
        let rc = unsafe { ffi::ps_set_allphone_file(self.ps.as_ptr(), n.as_ptr(), p.as_ptr()) };
        if rc != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_set_allphone_file",
                detail: format!("the phonetic language model {path} did not load"),
            });
        }
        // SAFETY: as above; the search `name` exists now.
        if unsafe { ffi::ps_set_search(self.ps.as_ptr(), n.as_ptr()) } != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_set_search",
                detail: name.into(),
            });
        }
        Ok(())
    }

    /// Decodes `pcm` (16 kHz mono) as one utterance with the selected search
    /// and returns the best hypothesis' segments (empty when there is
    /// none). The audio goes in blocks of 2048 samples, as
    /// `pocketsphinx_continuous -infile` feeds it, so the results are that
    /// program's.
    pub fn decode(&mut self, pcm: &[i16]) -> Result<Vec<Segment>, RecogniserError> {
        let _guard = lock();
        let ps = self.ps.as_ptr();
        // SAFETY (every call below): we hold the lock; `ps` is a live decoder
        // with a search selected; `block` points at `block.len()` samples
        // that stay borrowed for the call.
        // A new stream per utterance: frame numbers (and so times) count
        // from its start, not from the decoder's first utterance.
        if unsafe { ffi::ps_start_stream(ps) } != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_start_stream",
                detail: String::new(),
            });
        }
        // SAFETY: see above, and `new`'s: `cmn_start` holds `cepsize` floats.
        unsafe {
            let feat = ffi::ps_get_feat(ps);
            if !self.cmn_start.is_empty() && !feat.is_null() && !(*feat).cmn_struct.is_null() {
                ffi::cmn_live_set((*feat).cmn_struct, self.cmn_start.as_ptr());
            }
        }
        // SAFETY: see above.
        if unsafe { ffi::ps_start_utt(ps) } != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_start_utt",
                detail: String::new(),
            });
        }
        for block in pcm.chunks(2048) {
            // SAFETY: see above.
            let rc = unsafe { ffi::ps_process_raw(ps, block.as_ptr(), block.len(), 0, 0) };
            if rc < 0 {
                // SAFETY: see above; ends the utterance so the next can start.
                unsafe { ffi::ps_end_utt(ps) };
                return Err(RecogniserError::Engine {
                    call: "ps_process_raw",
                    detail: String::new(),
                });
            }
        }
        // SAFETY: see above.
        if unsafe { ffi::ps_end_utt(ps) } != 0 {
            return Err(RecogniserError::Engine {
                call: "ps_end_utt",
                detail: String::new(),
            });
        }
        let mut score = 0i32;
        // SAFETY: see above; `score` is a valid out-pointer.
        if unsafe { ffi::ps_get_hyp(ps, &mut score) }.is_null() {
            return Ok(Vec::new());
        }
        let mut segments = Vec::new();
        // SAFETY: see above; the iterator is walked to its end (which frees
        // it) and nothing else touches the decoder meanwhile.
        let mut seg = unsafe { ffi::ps_seg_iter(ps) };
        while !seg.is_null() {
            let (mut sf, mut ef) = (0 as c_int, 0 as c_int);
            // SAFETY: `seg` is a live segment iterator; the word string is
            // owned by the decoder and copied before the next call.
            let word = unsafe {
                ffi::ps_seg_frames(seg, &mut sf, &mut ef);
                let w = ffi::ps_seg_word(seg);
                if w.is_null() {
                    String::new()
                } else {
                    CStr::from_ptr(w).to_string_lossy().into_owned()
                }
            };
            segments.push(Segment {
                word,
                first_frame: sf,
                last_frame: ef,
            });
            // SAFETY: `seg` is live; at the end the library frees it and
            // returns NULL.
            seg = unsafe { ffi::ps_seg_next(seg) };
        }
        Ok(segments)
    }
}

impl Drop for Decoder {
    fn drop(&mut self) {
        let _guard = lock();
        // SAFETY: we hold the lock; this is our one reference to a live
        // decoder, never used again.
        unsafe { ffi::ps_free(self.ps.as_ptr()) };
    }
}
