//! MPEG-4 FAP text files (`.fap`) and the FBA bitstream (`.fba`): reading,
//! writing, encoding and decoding streams of [`mpeg4_fap::FapFrame`]s.
//!
//! This crate needs only the MPEG-4 vocabulary (`mpeg4-fap`) and the
//! `FapSource` trait; the `fap-file` plugin and the `facekit encode` /
//! `facekit decode` commands are built on it.
//!
//! Principal items:
//! - [`text::FapFileReader`]: a streaming reader (any `BufRead`, one line
//!   held at a time) that yields `Result<FapFrame, TextError>`; errors carry
//!   file, line, column and what was expected ([`text::TextError`]).
//! - [`text::read_header`], [`text::read_fap_file`], [`text::write_fap_file`]
//!   and the streaming [`text::FapFileWriter`].
//! - [`fba::Encoder`] (configured by [`fba::EncoderConfig`]: `fap_quant`,
//!   frame rate, intra period, time codes): frames to an FBA bitstream;
//!   [`fba::Encoder::encode_full`] also returns the reconstruction, which is
//!   exactly what a decoder gets back.
//! - [`fba::Decoder`]: decodes frame by frame from bytes (`&[u8]`, `Vec<u8>`,
//!   or [`fba::Decoder::from_reader`]); errors are [`fba::FbaError`] with the
//!   bit offset and frame. [`fba::decode`] decodes a whole stream.
//! - [`fba::CodecSummary`]: frames, bitrate (kbit/s) and RMS / maximum error
//!   in FAPU of a decoded stream against its original.
//! - [`source::FapFileSource`]: a `FapSource` playing one .fap or .fba file
//!   (what the `fap-file` plugin exports), for in-process use.
//!
//! Bit rates (Pandzic 2002, Table 1: about 0.3 kbit/s for a viseme-only
//! stream, 2-6 kbit/s for low-level FAPs): a predicted frame costs 7 bits
//! whatever it carries (`is_intra`, `fba_object_mask`, `skip_frames`, a
//! segment's 2 flush bits, `viseme_def`) and an intra frame about 128 bits
//! (byte-aligned start code, frame rate, time code, ten group masks, its
//! values coded uniformly), so a viseme stream at 25 fps with an intra frame
//! a second spends half its bits on syntax. For streams on the wire,
//! [`fba::EncoderConfig::stable_selects`] codes FAP 1 and FAP 2 in their
//! equivalent form nearest the frame before (a lip-sync track's selects
//! swap every few frames), and [`fba::EncoderConfig::skip_within`] skips
//! frames a player interpolating linearly shows exactly (or within a
//! stated number of steps). The corpus espeak-ng sentence (FAP 1 alone,
//! 25 fps, 2.4 s, one intra frame) comes to 0.576 kbit/s coded as given and
//! 0.495 with both
//! (the face shown is the same); said ten times in a row, 0.63 kbit/s with
//! an intra frame every 25 frames (0.68 coded as given) and 0.43 with one
//! every 250, the 5-byte record heads of `facekit serve` included
//! (`cargo run -p fap-codec --example viseme_rate -- EVENTS.tsv 25 10`). At
//! 12.5 fps, interpolated by the player: 0.34 and 0.25 kbit/s.
//!
//! The choices this codec makes where the standard's description is open
//! (`fap_quant` = 0 is lossless, ranges, segment ends, the clock) are listed
//! in [`fba`].
//!
//! ```
//! use fap_codec::text::{FapFileReader, FapHeader, write_fap_file};
//!
//! let mask: Vec<&str> = (1..=68).map(|f| if f == 3 { "1" } else { "0" }).collect();
//! let text = format!("2.1 example 25 2\n{m}\n0 120\n{m}\n1 300\n", m = mask.join(" "));
//! let mut reader = FapFileReader::new(text.as_bytes())?;
//! let frames: Vec<_> = reader.by_ref().collect::<Result<_, _>>()?;
//! assert_eq!(frames[1].get(3), Some(300.0)); // open_jaw, in MNS
//! assert_eq!(frames[1].time_us, 40_000);
//!
//! let written = write_fap_file(Vec::new(), reader.header(), &frames)?;
//! let again: Vec<_> = FapFileReader::new(&written[..])?.collect::<Result<_, _>>()?;
//! assert_eq!(again, frames);
//!
//! use fap_codec::fba::{CodecSummary, Encoder, EncoderConfig, decode};
//! let encoder = Encoder::new(EncoderConfig { fap_quant: 0, fps: 25.0, ..EncoderConfig::default() })?;
//! let bytes = encoder.encode(&frames)?;
//! assert_eq!(decode(&bytes)?, frames); // fap_quant 0 is lossless
//! let summary = CodecSummary::compare(&frames, &decode(&bytes)?, bytes.len(), 25.0);
//! assert_eq!((summary.frames, summary.max_error), (2, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod fba;
pub mod source;
pub mod text;

/// The longest pause a FAP stream may hold between two frames, in
/// microseconds: one hour. The first frame may be at most this long after
/// time 0.
///
/// One rule for every reader, so the same input gets the same verdict in
/// every command: the .fap reader ([`text::TextErrorKind::FrameGap`], at
/// the frame number's line and column), the FBA decoder
/// ([`fba::FbaErrorKind::FrameGap`], for skip counts and time codes) and the
/// FBA encoder ([`fba::EncodeError::BadFrame`]). Without it a frame number
/// that jumps to 1,000,000,000 plays as 463 days of held face and encodes
/// as 33 MB of skip codes; with it the work a frame costs every consumer
/// (output frames held, skip codes written) is bounded.
pub const MAX_FRAME_GAP_US: i64 = 3_600_000_000;

/// Whether a frame at `time_us` may follow one at `previous_us` (`None`: it
/// is the first frame, which follows time 0) under [`MAX_FRAME_GAP_US`].
pub fn frame_gap_ok(previous_us: Option<i64>, time_us: i64) -> bool {
    let from = previous_us.unwrap_or(0);
    time_us.saturating_sub(from) <= MAX_FRAME_GAP_US
}

/// `text` as a message may quote it: at most [`QUOTE_CHARS`] characters
/// (longer text is cut and ends in `…`), control characters escaped (`\0`,
/// `\t`, `\n`, `\r`, `\x1b`, `\u{85}`), so a hostile file can neither flood
/// the terminal nor drive it.
pub fn quote(text: &str) -> String {
    mpeg4_fap::quote::quote(text)
}

/// [`quote`] for bytes: invalid UTF-8 is shown as `\xNN`.
pub fn quote_bytes(bytes: &[u8]) -> String {
    mpeg4_fap::quote::quote_bytes(bytes)
}

pub use mpeg4_fap::quote::QUOTE_CHARS;
