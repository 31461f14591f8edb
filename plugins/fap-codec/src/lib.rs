//! MPEG-4 FAP text files (`.fap`) and the FBA bitstream (`.fba`): reading,
//! writing, encoding and decoding streams of [`fat::FapFrame`]s.
//!
//! This crate needs only `fat`; the `fap-file` plugin and the `facekit
//! encode` / `facekit decode` commands are built on it.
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
//! - [`write_atomically`]: write an output file through a temporary file and
//!   a rename, so that a failure never leaves half a file behind.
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

pub mod fba;
pub mod text;

use std::io::{self, Write};
use std::path::Path;

/// Writes `path` whole or not at all: `write` fills a temporary file beside
/// it, which is renamed over `path` only when `write` succeeds.
pub fn write_atomically<E: From<io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<std::fs::File>) -> Result<(), E>,
) -> Result<(), E> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} names no file", path.display()),
        )
    })?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut out = io::BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut out)?;
        out.flush()?;
        out.get_ref().sync_all()?;
        drop(out);
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomically_leaves_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("fap-codec-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.fap");
        std::fs::write(&path, "old").unwrap();
        let r: Result<(), io::Error> = write_atomically(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("failed midway"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        write_atomically::<io::Error>(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
