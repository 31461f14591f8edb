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
