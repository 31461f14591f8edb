//! The lip-sync core every speech source of facekit shares: phoneme names
//! to MPEG-4 visemes, coarticulation, and a streaming
//! [`FapSource`](fap_source::FapSource) of the result.
//!
//! - [`tables`]: one table per [`Alphabet`] (espeak-ng's IPA and ASCII
//!   names, ARPAbet, SAMPA, Rhubarb's shapes, Azure's viseme IDs) from a
//!   phoneme name to an [`Articulation`] (one viseme, a diphthong's two, or
//!   transparent), as data with their sources stated; [`viseme_of`] and
//!   [`articulation_of`] look names up, and a name in no table is an
//!   [`UnknownPhoneme`].
//! - [`coart`]: Cohen & Massaro's dominance model (parameters per viseme
//!   class in [`coart::DEFAULT_DOMINANCE`]), plain keyframe blending to
//!   compare, the projection of a viseme mixture onto FAP 1
//!   ([`coart::fap1_of`]) and the jaw/lip FAP targets.
//! - [`PhonemeTrackSource`]: timed phonemes in (all at once, or pushed as
//!   they come: `Pending` until the lookahead is covered), FAP frames out
//!   (FAP 1 and, optionally, low-level jaw and lip FAPs); `stop()` returns
//!   the mouth to neutral within [`LipSyncOptions::release_us`]; the lips
//!   close at every p, b, m ([`LipSyncOptions::bilabial_closure`]); a track
//!   built whole seeks anywhere. Pushed one phoneme at a time it gives
//!   exactly the frames of the whole track.
//! - [`readers`]: timed phonemes from MBROLA and Xface `.pho`, PocketSphinx
//!   `-time` output, Rhubarb TSV/XML/JSON, espeak-ng event dumps, Azure
//!   viseme events, and word- or character-level alignment JSON through a
//!   [`Phonemiser`](readers::Phonemiser), and
//!   [`PhonemeStreamSource`](readers::PhonemeStreamSource) playing any of
//!   them. Readers take `BufRead`/`&str`: this crate opens no files (it
//!   builds for `wasm32-unknown-unknown`); the `fap-phonemes` plugin does.
//!
//! ```
//! use fap_lipsync::{Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme, VisemeClass};
//! use fap_source::{FapSource, Pull};
//!
//! // "map" in ARPAbet, 25 fps, dominance coarticulation.
//! let phonemes = [
//!     TimedPhoneme::new(100_000, 180_000, "M"),
//!     TimedPhoneme::new(180_000, 420_000, "AE1"),
//!     TimedPhoneme::new(420_000, 500_000, "P"),
//! ];
//! let mut track =
//!     PhonemeTrackSource::from_phonemes(Alphabet::Arpabet, LipSyncOptions::at_fps(25.0), phonemes)?;
//! let mut frames = Vec::new();
//! while let Pull::Frame(f) = track.pull()? {
//!     frames.push(f);
//! }
//! // The vowel's middle (300 ms, frame 7) shows "aa"; the track ends neutral.
//! assert_eq!(frames[7].viseme.select1, VisemeClass::Aa.number());
//! assert_eq!(frames.last().unwrap().viseme.select1, 0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod coart;
pub mod readers;
pub mod tables;
mod track;
mod viseme;

pub use coart::{Dominance, DominanceModel, VisemeWeights};
pub use tables::{Alphabet, UnknownPhoneme, articulation_of, viseme_of};
pub use track::{
    Coarticulation, LipSyncError, LipSyncOptions, OnUnknown, PhonemeTrackSource, TimedPhoneme,
};
pub use viseme::{Articulation, DIPHTHONG_SPLIT, VisemeClass};
