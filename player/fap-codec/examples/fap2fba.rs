//! Encodes a .fap file as an FBA stream and prints the summary:
//!
//! ```text
//! cargo run -p fap-codec --example fap2fba -- IN.fap OUT.fba [fap_quant]
//! ```

use fap_codec::fba::{CodecSummary, Encoder, EncoderConfig, decode};
use fap_codec::text::read_fap_file;
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, output, rest @ ..] = &args[..] else {
        return Err("usage: fap2fba IN.fap OUT.fba [fap_quant]".into());
    };
    let fap_quant = rest.first().map_or(Ok(1), |q| q.parse())?;
    let (header, frames) = read_fap_file(input)?;
    let encoder = Encoder::new(EncoderConfig {
        fap_quant,
        fps: header.fps,
        ..EncoderConfig::default()
    })?;
    let encoded = encoder.encode_full(&frames)?;
    // Whole or not at all: a temporary file beside the output, renamed over it.
    let output = std::path::Path::new(output);
    let dir = output.parent().filter(|d| !d.as_os_str().is_empty());
    let mut tmp = tempfile::NamedTempFile::new_in(dir.unwrap_or(".".as_ref()))?;
    tmp.write_all(&encoded.bytes)?;
    tmp.persist(output)?;
    let s = CodecSummary::compare(
        &frames,
        &decode(&encoded.bytes)?,
        encoded.bytes.len(),
        header.fps,
    );
    println!(
        "{} frames ({} intra), {} bytes, {:.2} kbit/s, error RMS {:.2} / max {:.1} FAPU",
        s.frames, encoded.intra_frames, s.bytes, s.bitrate_kbps, s.rms_error, s.max_error
    );
    Ok(())
}
