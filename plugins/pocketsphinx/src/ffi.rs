//! The part of PocketSphinx's and SphinxBase's C API this crate uses,
//! declared by hand from Debian's 5prealpha headers
//! (`/usr/include/pocketsphinx/{pocketsphinx.h,ps_search.h}`,
//! `/usr/include/x86_64-linux-gnu/sphinxbase/{cmd_ln.h,err.h}`).
//!
//! The 0.8-era signatures (`ps_start_utt(ps, uttid)`, `ps_seg_iter(ps,
//! &score)`, as the `pocketsphinx-sys` crate declares them) are *not* the
//! ones of this library: 5prealpha dropped the utterance id and the score
//! argument. Only [`crate::decoder`] calls these, always holding the
//! process-wide lock: SphinxBase keeps its log sink in global variables.

use std::ffi::{c_char, c_int, c_void};

/// `cmd_ln_t`: a parsed configuration (reference counted).
#[repr(C)]
pub struct CmdLn {
    _opaque: [u8; 0],
}

/// `arg_t`: one argument definition of a configuration.
#[repr(C)]
pub struct Arg {
    _opaque: [u8; 0],
}

/// `ps_decoder_t`: a decoder (acoustic model, dictionary, searches).
#[repr(C)]
pub struct Decoder {
    _opaque: [u8; 0],
}

/// `ps_seg_t`: an iterator over the best hypothesis' segments.
#[repr(C)]
pub struct Seg {
    _opaque: [u8; 0],
}

/// The head of SphinxBase's `feat_t` (`sphinxbase/feat.h`), as far as its
/// `cmn_struct`: the header has no accessor for it, and the cepstral mean
/// that live CMN carries from one utterance to the next lives there. Only
/// read, never written; its layout is checked against the C compiler's
/// `offsetof` in the tests below.
#[repr(C)]
pub struct FeatHead {
    pub refcount: c_int,
    pub name: *mut c_char,
    pub cepsize: i32,
    pub n_stream: i32,
    pub stream_len: *mut u32,
    pub window_size: i32,
    pub n_sv: i32,
    pub sv_len: *mut u32,
    pub subvecs: *mut *mut i32,
    pub sv_buf: *mut f32,
    pub sv_dim: i32,
    pub cmn: c_int,
    pub varnorm: i32,
    pub agc: c_int,
    pub compute_feat: Option<unsafe extern "C" fn(*mut c_void, *mut *mut f32, *mut *mut f32)>,
    /// `cmn_t *`: opaque here, handed to `cmn_live_get`/`cmn_live_set`.
    pub cmn_struct: *mut c_void,
}

unsafe extern "C" {
    /// `arg_t const *ps_args(void)`: the decoder's argument definitions
    /// (a static table).
    pub fn ps_args() -> *const Arg;

    /// `cmd_ln_t *cmd_ln_parse_r(cmd_ln_t *inout, arg_t const *defn,
    /// int32 argc, char *argv[], int32 strict)`: NULL on failure. The
    /// strings of `argv` must outlive the result.
    pub fn cmd_ln_parse_r(
        inout: *mut CmdLn,
        defn: *const Arg,
        argc: i32,
        argv: *mut *mut c_char,
        strict: i32,
    ) -> *mut CmdLn;

    /// `int cmd_ln_free_r(cmd_ln_t *)`: releases one reference.
    pub fn cmd_ln_free_r(cmdln: *mut CmdLn) -> c_int;

    /// `ps_decoder_t *ps_init(cmd_ln_t *config)`: NULL on failure; takes
    /// its own reference to `config`.
    pub fn ps_init(config: *mut CmdLn) -> *mut Decoder;

    /// `int ps_free(ps_decoder_t *)`: releases one reference.
    pub fn ps_free(ps: *mut Decoder) -> c_int;

    /// `int ps_add_word(ps_decoder_t *, char const *word, char const
    /// *phones, int update)`: the word's id, < 0 on failure.
    pub fn ps_add_word(
        ps: *mut Decoder,
        word: *const c_char,
        phones: *const c_char,
        update: c_int,
    ) -> c_int;

    /// `int ps_set_jsgf_string(ps_decoder_t *, const char *name, const char
    /// *jsgf_string)`: 0 on success.
    pub fn ps_set_jsgf_string(ps: *mut Decoder, name: *const c_char, jsgf: *const c_char) -> c_int;

    /// `int ps_set_allphone_file(ps_decoder_t *, const char *name, const
    /// char *path)`: 0 on success.
    pub fn ps_set_allphone_file(
        ps: *mut Decoder,
        name: *const c_char,
        path: *const c_char,
    ) -> c_int;

    /// `int ps_set_search(ps_decoder_t *, const char *name)`: 0 on success.
    pub fn ps_set_search(ps: *mut Decoder, name: *const c_char) -> c_int;

    /// `int ps_start_stream(ps_decoder_t *)`: frame numbers restart at 0.
    pub fn ps_start_stream(ps: *mut Decoder) -> c_int;

    /// `int ps_start_utt(ps_decoder_t *)`: 0 on success.
    pub fn ps_start_utt(ps: *mut Decoder) -> c_int;

    /// `int ps_process_raw(ps_decoder_t *, int16 const *data, size_t
    /// n_samples, int no_search, int full_utt)`: frames searched, < 0 on
    /// error.
    pub fn ps_process_raw(
        ps: *mut Decoder,
        data: *const i16,
        n_samples: usize,
        no_search: c_int,
        full_utt: c_int,
    ) -> c_int;

    /// `int ps_end_utt(ps_decoder_t *)`: 0 on success.
    pub fn ps_end_utt(ps: *mut Decoder) -> c_int;

    /// `char const *ps_get_hyp(ps_decoder_t *, int32 *out_best_score)`:
    /// NULL when there is no hypothesis; owned by the decoder.
    pub fn ps_get_hyp(ps: *mut Decoder, out_best_score: *mut i32) -> *const c_char;

    /// `ps_seg_t *ps_seg_iter(ps_decoder_t *)`: NULL when there is no
    /// hypothesis.
    pub fn ps_seg_iter(ps: *mut Decoder) -> *mut Seg;

    /// `ps_seg_t *ps_seg_next(ps_seg_t *)`: NULL (and `seg` freed) at the
    /// end.
    pub fn ps_seg_next(seg: *mut Seg) -> *mut Seg;

    /// `char const *ps_seg_word(ps_seg_t *)`: owned by the decoder.
    pub fn ps_seg_word(seg: *mut Seg) -> *const c_char;

    /// `void ps_seg_frames(ps_seg_t *, int *out_sf, int *out_ef)`: first
    /// and last frame, inclusive, at `-frate` (100) frames a second.
    pub fn ps_seg_frames(seg: *mut Seg, out_sf: *mut c_int, out_ef: *mut c_int);

    /// `feat_t *ps_get_feat(ps_decoder_t *)`: the decoder's feature
    /// computation (owned by the decoder).
    pub fn ps_get_feat(ps: *mut Decoder) -> *mut FeatHead;

    /// `void cmn_live_get(cmn_t *, mfcc_t *vec)`: copies the current
    /// cepstral mean (`cepsize` floats: SphinxBase is built without
    /// FIXED_POINT, so `mfcc_t` is `float`).
    pub fn cmn_live_get(cmn: *mut c_void, vec: *mut f32);

    /// `void cmn_live_set(cmn_t *, mfcc_t const *vec)`: restarts live CMN
    /// from `vec` (what `-cmninit` does at start-up).
    pub fn cmn_live_set(cmn: *mut c_void, vec: *const f32);

    /// `void err_set_logfp(FILE *stream)`: NULL disables SphinxBase's log
    /// (process-wide).
    pub fn err_set_logfp(stream: *mut c_void);
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    /// `offsetof(feat_t, cmn_struct)` and `offsetof(feat_t, cepsize)` as gcc
    /// gives them for Debian's libsphinxbase-dev 0.8+5prealpha+1-16 on
    /// x86_64.
    #[test]
    fn the_feat_head_matches_the_c_layout() {
        assert_eq!(std::mem::offset_of!(super::FeatHead, cmn_struct), 88);
        assert_eq!(std::mem::offset_of!(super::FeatHead, cepsize), 16);
    }
}
