//! Streams of FAP frames on the wire: a [`FapSource`] pulled frame by frame,
//! coded as an MPEG-4 FBA bitstream ([`fap_codec::fba::StreamEncoder`]) and
//! sent a group of frames at a time, with its audio (WAV, or Opus packets:
//! [`crate::audio`]) interleaved by time, so that a player starts moving
//! before the stream ends.
//!
//! # The record format (`application/x-facekit-stream`)
//! A stream is a sequence of records, each `tag` (one byte), `length`
//! (u32, little-endian) and `length` bytes of payload:
//!
//! | tag | payload |
//! |---|---|
//! | `M` | JSON: `{"fps", "audio": "wav", "opus" or null, "sample_rate", "channels"}` (Opus: also `packet_us`, `pre_skip`, `packets`, `samples`, `bitrate`), first |
//! | `A` | the next bytes of the WAV file (the first record holds its header) |
//! | `O` | Opus packets: `u32` LE the first one's number, then each as a length byte and its bytes ([`crate::audio`]) |
//! | `F` | the next bytes of the FBA bitstream |
//! | `E` | JSON: frames, bytes of each kind, duration; last |
//! | `X` | JSON `{"error": "..."}`: the stream failed after it started; last |
//!
//! The FBA bytes concatenated are one valid FBA bitstream (object start,
//! frames, end code). Every group of frames starts with a byte-aligned
//! plane start code `00 00 01 BB`, so the bytes up to the last one seen,
//! followed by the end code `00 00 01 B1`, decode to every complete group so
//! far: how a page plays a stream before it ends (the group in progress
//! lags by one group, [`StreamOptions::intra_period`] frames).

use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;
use std::time::{Duration, Instant};

use fap_codec::fba::{Encoder, EncoderConfig};
use fap_source::{FapSource, Pull};

pub use crate::audio::AudioCoding;
use crate::audio::{AudioError, AudioOut};

/// The first record: what the stream holds.
pub const TAG_META: u8 = b'M';
/// A piece of the WAV file.
pub const TAG_AUDIO: u8 = b'A';
/// Opus packets.
pub const TAG_OPUS: u8 = b'O';
/// A piece of the FBA bitstream.
pub const TAG_FBA: u8 = b'F';
/// The last record of a stream that ended well.
pub const TAG_END: u8 = b'E';
/// The last record of a stream that failed after it started.
pub const TAG_ERROR: u8 = b'X';

/// Audio is sent this far ahead of the frames, so that a player has the
/// sound of a frame before it shows it.
const AUDIO_LEAD_US: i64 = 500_000;

/// One record: `tag`, `payload.len()` as u32 little-endian, `payload`.
pub fn record(tag: u8, payload: &[u8]) -> Vec<u8> {
    let mut r = Vec::with_capacity(5 + payload.len());
    r.push(tag);
    r.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    r.extend_from_slice(payload);
    r
}

/// Splits records off the front of `bytes`: the complete records and the
/// bytes left over (the start of a record still arriving).
pub fn split_records(bytes: &[u8]) -> (Vec<(u8, &[u8])>, &[u8]) {
    let mut out = Vec::new();
    let mut at = 0;
    while bytes.len() - at >= 5 {
        let len = u32::from_le_bytes(bytes[at + 1..at + 5].try_into().expect("4 bytes")) as usize;
        if bytes.len() - at - 5 < len {
            break;
        }
        out.push((bytes[at], &bytes[at + 5..at + 5 + len]));
        at += 5 + len;
    }
    (out, &bytes[at..])
}

/// What goes on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Records: metadata, audio and FBA interleaved (the default).
    Records,
    /// The FBA bitstream alone (`video/x-fba`... there is no registered
    /// type: `application/octet-stream`).
    Fba,
    /// The audio alone, a WAV file.
    Wav,
}

impl Format {
    /// `records` (or `mux`), `fba`, `wav`.
    pub fn parse(name: &str) -> Option<Format> {
        match name {
            "records" | "mux" => Some(Format::Records),
            "fba" => Some(Format::Fba),
            "wav" => Some(Format::Wav),
            _ => None,
        }
    }

    /// The Content-Type of a stream in this format.
    pub fn content_type(self) -> &'static str {
        match self {
            Format::Records => "application/x-facekit-stream",
            Format::Fba => "application/octet-stream",
            Format::Wav => "audio/wav",
        }
    }
}

/// How a stream is coded and bounded.
#[derive(Clone, Debug)]
pub struct StreamOptions {
    /// An intra frame (a new group of frames) at least every this many
    /// frames: what a group lags behind the source on the wire.
    pub intra_period: u32,
    /// `fap_quant` of the FBA coding (1: the standard's step).
    pub fap_quant: u8,
    /// Frames in real time (a live feed) instead of as fast as produced.
    pub paced: bool,
    /// The most frames a stream sends.
    pub max_frames: u64,
    /// How long a source may answer `Pending` in a row.
    pub pending_timeout: Duration,
    /// How the sound goes out in the records format (`format=wav` sends
    /// the WAV file whatever this says).
    pub audio: AudioCoding,
    /// [`EncoderConfig::stable_selects`]: FAP 1 and 2 in the equivalent
    /// form nearest the frame before (the face shown is the same; the
    /// decoded selects may name its two visemes the other way round).
    pub stable_selects: bool,
    /// [`EncoderConfig::skip_within`]: frames a player interpolating
    /// linearly shows within this many quantiser steps are not sent
    /// (`Some(0)`: only those it shows exactly). The bitstream then holds
    /// fewer frames than the stream: the `E` record counts both.
    pub skip_within: Option<u8>,
}

impl Default for StreamOptions {
    fn default() -> Self {
        StreamOptions {
            intra_period: 25,
            fap_quant: 1,
            paced: false,
            max_frames: 25 * 600,
            pending_timeout: Duration::from_secs(10),
            audio: AudioCoding::Wav,
            stable_selects: true,
            skip_within: Some(0),
        }
    }
}

/// What a stream sent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Frames of the stream (pulled from the source).
    pub frames: u64,
    /// Frames in the FBA bitstream, what a decoder gets: `frames` but for
    /// those [`StreamOptions::skip_within`] left out.
    pub frames_sent: u64,
    /// FBA bytes sent.
    pub fba_bytes: u64,
    /// Audio bytes sent: the payloads of the audio records (the whole WAV
    /// file, header included; or the Opus records).
    pub audio_bytes: u64,
    /// The stream's length: the last frame's time plus one frame period.
    pub duration_s: f64,
}

/// Why a stream stopped early.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// The source failed.
    #[error("the source failed: {0}")]
    Source(#[from] fap_source::SourceError),
    /// The source's frames cannot be coded (a frame rate FBA cannot code,
    /// frames out of order).
    #[error("cannot code the frames as FBA: {0}")]
    Encode(String),
    /// The source kept answering `Pending`.
    #[error("the source sent nothing for {} s", .0.as_secs_f64())]
    Stalled(Duration),
    /// The sound could not be coded.
    #[error("cannot code the sound: {0}")]
    Audio(String),
    /// The stream is longer than the limit.
    #[error("the stream is over the limit of {0} frames")]
    TooLong(u64),
    /// The client went away, or writing to it timed out.
    #[error("sending failed: {0}")]
    Send(#[from] std::io::Error),
}

/// The bytes a [`fap_codec::fba::StreamEncoder`] writes, taken out after
/// each frame.
#[derive(Clone, Default)]
struct Taken(Rc<RefCell<Vec<u8>>>);

impl Write for Taken {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Taken {
    fn take(&self) -> Vec<u8> {
        std::mem::take(&mut *self.0.borrow_mut())
    }
}

impl From<AudioError> for StreamError {
    fn from(e: AudioError) -> Self {
        match e {
            AudioError::Send(e) => StreamError::Send(e),
            AudioError::Opus(e) => StreamError::Audio(e.to_string()),
        }
    }
}

/// Plays `source` into `send` (one call per record, or per piece of the
/// chosen format's bytes), with `wav` alongside. On a failure after the
/// start, the records format ends with an `X` record; the others just end.
pub fn pump(
    source: &mut dyn FapSource,
    wav: Option<Vec<u8>>,
    format: Format,
    options: &StreamOptions,
    send: &mut dyn FnMut(u8, &[u8]) -> std::io::Result<()>,
) -> Result<Tally, StreamError> {
    let mut tally = Tally::default();
    if format == Format::Wav {
        if let Some(wav) = wav {
            tally.audio_bytes = AudioOut::new(wav, AudioCoding::Wav).send_until(None, send)?;
        }
        return Ok(tally);
    }
    let info = source.info();
    let fps = info.fps();
    let mut audio = match format {
        Format::Records => wav.map(|w| AudioOut::new(w, options.audio)),
        _ => None,
    };
    let mut meta = serde_json::Map::new();
    meta.insert("fps".into(), fps.into());
    meta.insert("audio".into(), serde_json::Value::Null);
    meta.insert("intra_period".into(), options.intra_period.into());
    if let Some(a) = &audio {
        a.meta(&mut meta);
    }
    if format == Format::Records {
        send(
            TAG_META,
            serde_json::Value::Object(meta).to_string().as_bytes(),
        )?;
    }
    let result = frames(source, fps, options, &mut audio, &mut tally, send);
    if let Err(e) = &result {
        if format == Format::Records && !matches!(e, StreamError::Send(_)) {
            let x = serde_json::json!({ "error": e.to_string() }).to_string();
            send(TAG_ERROR, x.as_bytes())?;
        }
        return Err(result.unwrap_err());
    }
    if let Some(a) = &mut audio {
        tally.audio_bytes += a.send_until(None, send)?;
    }
    if format == Format::Records {
        let end = serde_json::json!({
            "frames": tally.frames, "frames_sent": tally.frames_sent, "fba_bytes": tally.fba_bytes,
            "audio_bytes": tally.audio_bytes, "duration_s": tally.duration_s,
        });
        send(TAG_END, end.to_string().as_bytes())?;
    }
    Ok(tally)
}

fn frames(
    source: &mut dyn FapSource,
    fps: f64,
    options: &StreamOptions,
    audio: &mut Option<AudioOut>,
    tally: &mut Tally,
    send: &mut dyn FnMut(u8, &[u8]) -> std::io::Result<()>,
) -> Result<(), StreamError> {
    let encoder = Encoder::new(EncoderConfig {
        fap_quant: options.fap_quant,
        fps,
        intra_period: options.intra_period,
        stable_selects: options.stable_selects,
        skip_within: options.skip_within,
        ..EncoderConfig::default()
    })
    .map_err(|e| StreamError::Encode(e.to_string()))?;
    let out = Taken::default();
    let mut fba = encoder.stream(out.clone());
    let started = Instant::now();
    let mut waiting_since: Option<Instant> = None;
    let mut last_time_us = 0;
    loop {
        match source.pull()? {
            Pull::Frame(frame) => {
                waiting_since = None;
                tally.frames += 1;
                if tally.frames > options.max_frames {
                    return Err(StreamError::TooLong(options.max_frames));
                }
                last_time_us = frame.time_us;
                if options.paced {
                    let due = started + Duration::from_micros(frame.time_us.max(0) as u64);
                    if let Some(wait) = due.checked_duration_since(Instant::now()) {
                        std::thread::sleep(wait);
                    }
                }
                fba.push(frame)
                    .map_err(|e| StreamError::Encode(e.to_string()))?;
                let bytes = out.take();
                if !bytes.is_empty() {
                    if let Some(a) = audio.as_mut() {
                        tally.audio_bytes +=
                            a.send_until(Some(last_time_us + AUDIO_LEAD_US), send)?;
                    }
                    send(TAG_FBA, &bytes)?;
                    tally.fba_bytes += bytes.len() as u64;
                }
            }
            Pull::Pending => {
                let since = *waiting_since.get_or_insert_with(Instant::now);
                if since.elapsed() > options.pending_timeout {
                    return Err(StreamError::Stalled(options.pending_timeout));
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            Pull::End => break,
        }
    }
    let coded = fba
        .finish()
        .map_err(|e| StreamError::Encode(e.to_string()))?;
    tally.frames_sent = tally.frames - coded.skipped_frames as u64;
    let bytes = out.take();
    if let Some(a) = audio.as_mut() {
        tally.audio_bytes += a.send_until(None, send)?;
    }
    send(TAG_FBA, &bytes)?;
    tally.fba_bytes += bytes.len() as u64;
    tally.duration_s = if tally.frames == 0 {
        0.0
    } else {
        last_time_us as f64 / 1e6 + 1.0 / fps
    };
    Ok(())
}

/// The bytes of an FBA stream still arriving that decode now: up to the
/// last plane start code that opens a group of frames (not the first one),
/// with the end code after them. `None` until a second group has begun.
pub fn decodable_prefix(fba: &[u8]) -> Option<Vec<u8>> {
    let mut last = None;
    let mut groups = 0;
    for i in 0..fba.len().saturating_sub(3) {
        if fba[i] == 0 && fba[i + 1] == 0 && fba[i + 2] == 1 && fba[i + 3] == 0xBB {
            groups += 1;
            // Each group opens with an intra frame; predicted frames carry
            // no start code, so every plane start code opens a group.
            if groups >= 2 {
                last = Some(i);
            }
        }
    }
    let at = last?;
    let mut out = fba[..at].to_vec();
    out.extend_from_slice(&[0, 0, 1, 0xB1]);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_split_where_they_end() {
        let mut bytes = record(b'M', b"{}");
        bytes.extend(record(b'F', &[1, 2, 3]));
        bytes.extend(&record(b'A', &[9; 10])[..7]);
        let (records, rest) = split_records(&bytes);
        assert_eq!(records, vec![(b'M', &b"{}"[..]), (b'F', &[1u8, 2, 3][..])]);
        assert_eq!(rest.len(), 7);
    }
}
