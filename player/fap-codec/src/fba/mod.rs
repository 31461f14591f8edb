//! The ISO/IEC 14496-2 FBA object bitstream (`.fba`): FAPs in predictive
//! mode with adaptive arithmetic coding, written from the description in
//! `reference/mpeg4-fba.md` §5 (no code taken from anywhere).
//!
//! # The stream
//! ```text
//! 00 00 01 BA                                  fba_object_start_code
//! { [next_start_code] 00 00 01 BB  intra plane  |  predicted plane }*
//! next_start_code 00 00 01 B1                  visual_object_sequence_end_code
//! ```
//! A plane (one frame): `is_intra(1)`, `fba_object_mask(2)` = 01 (FAPs);
//! intra planes then carry `is_frame_rate(1)` [`frame_rate(8)`
//! `seconds(4)` (sixteenths) `frequency_offset(1)`] and `is_time_code(1)`
//! [`hours(5) minutes(6) marker(1) seconds(6)`]; every plane carries
//! `skip_frames(1)` [4-bit counts, a 15 continues]. An intra plane goes on
//! with `fap_quant(5)`, for each of the 10 groups `marker(1)
//! fap_mask_type(2)` [group mask], `fba_suggested_gender(1)`,
//! `fba_object_coding_type(1)` = 0, the four `is_{i,p}_new_{max,min}` flags
//! and the new ranges (5-bit values × 60, one per masked FAP 3..=68, a
//! marker before positions 0, 4, 8 … of every group). Then the data, in
//! three arithmetic-coded segments, each flushed: the viseme (select1,
//! select2, blend; then `viseme_def` as a plain bit), the expression
//! (select1, intensity1, select2, intensity2; then `init_face` and
//! `expression_def`), and the low-level FAPs in ascending order. Intra
//! values are coded absolutely (`q − min`), predicted ones as the quantised
//! difference from the previous *reconstructed* value.
//!
//! # Choices where the description leaves a detail open
//! - **`fap_quant` = 0 is lossless**: the step is one FAPU for every FAP
//!   (QP is not applied) and a range value `v` means `v × 60 × QP` FAPU, the
//!   same span as at `fap_quant` = 1. Values are whole FAPU counts (a
//!   fractional input is rounded to the nearest count), so every .fap file
//!   survives exactly. Such alphabets can exceed what one 16-bit model
//!   codes; an alphabet over 4096 symbols is coded as a high and a low part,
//!   each with its own adaptive model (this never happens at `fap_quant` ≥ 1,
//!   whose largest alphabet is 3721).
//! - The blend and intensities are quantised by `fap_quant` (by 1 when it is
//!   0) to `0..=(63 + fap_quant/2)/fap_quant` and reconstructed as
//!   `min(63, q × fap_quant)`; predicted frames send the difference of the
//!   quantised values, so they never drift.
//! - **Ranges do not persist**: every intra frame starts from the default
//!   ranges (the §1 table rounded up to multiples of 60; the intra minimum of
//!   a unidirectional FAP is 0; predicted ranges are symmetric for every FAP,
//!   since a unidirectional FAP also moves back) and replaces those its flags
//!   send. With the fresh models, an intra frame decodes on its own.
//! - The models start uniform at every intra frame; an intra value is coded
//!   once per fresh model, so it is coded uniformly. A model's frequencies
//!   are halved (`(f + 1) / 2`) when its total reaches 16383.
//! - **Segment ends**: the decoder reads 16 bits when a segment starts and
//!   one per renormalisation; the encoder writes one per renormalisation and
//!   two at the flush. So after a segment the decoder steps back exactly 14
//!   bits, to the bit after the flush (this is the "bit adjustment").
//! - **Emulation prevention** covers every payload bit, not only the
//!   arithmetic coder's: after 22 zeros in a row a 1 is stuffed (and
//!   removed by the decoder). The run is counted over every bit written.
//! - Intra planes are preceded by a plane start code (byte-aligned, after
//!   `next_start_code()` stuffing `0 1…1` when not aligned); predicted
//!   planes follow the previous plane directly.
//! - The clock: a frame's time is `origin + index / frame_rate`. The first
//!   frame, and a frame with a time code (which sets the origin to its whole
//!   seconds), is at `index = skip`; every other frame at the previous index
//!   `+ skip + 1`. A new frame rate counts on from the previous frame. A
//!   stream whose first intra frame has no frame rate plays at 25 fps.
//! - `fap_mask_type` 2 ("may be interpolated") decodes like 1; the encoder
//!   writes 0, 1 or 3. BAPs, the DCT mode and the pre-standard start codes
//!   are reported as unsupported.
//! - The encoder starts an intra frame at the first frame, at a mask change,
//!   every `intra_period` frames, and when a change does not fit the
//!   predicted ranges. It sends new intra ranges only when a value needs
//!   them, and tries each group of frames with the default predicted ranges
//!   and with ranges fitted to it, keeping the smaller.
//!
//! The decoder takes bytes in memory and decodes one frame per call; every
//! loop consumes input, so a truncated or corrupt stream ends in an
//! [`FbaError`] (with bit offset and frame), never a panic or a hang.

mod arith;
mod bits;
mod decoder;
mod encoder;
mod syntax;

pub use decoder::{
    DEFAULT_FPS, Decoder, FbaError, FbaErrorKind, MAX_STREAM_BYTES, StreamParams, decode,
};
pub use encoder::{
    EncodeError, EncodeStreamError, Encoded, Encoder, EncoderConfig, MAX_GOP_FRAMES, StreamEncoded,
    StreamEncoder,
};

use mpeg4_fap::FapFrame;

/// How well a stream was coded: size, rate and the error of the decoded
/// frames against the originals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CodecSummary {
    /// Decoded frames.
    pub frames: usize,
    /// The time the frames span, in seconds (last − first + one period).
    pub duration_s: f64,
    /// Size of the coded stream.
    pub bytes: usize,
    /// Bits per second / 1000 over `duration_s`.
    pub bitrate_kbps: f64,
    /// Root mean square of the error over every masked low-level FAP value,
    /// in FAPU.
    pub rms_error: f64,
    /// The largest absolute error, in FAPU.
    pub max_error: f64,
    /// Low-level FAP values compared.
    pub values: usize,
}

impl CodecSummary {
    /// Compares `decoded` with `original` (frame by frame, the FAPs
    /// `original` carries) for a stream of `bytes` bytes at `fps`.
    pub fn compare(
        original: &[FapFrame],
        decoded: &[FapFrame],
        bytes: usize,
        fps: f64,
    ) -> CodecSummary {
        let mut tally = SummaryTally::default();
        for (a, b) in original.iter().zip(decoded) {
            tally.add(a, b);
        }
        // As before: every decoded frame counts, the span is the originals'.
        tally.frames = decoded.len();
        tally.first_us = original.first().map(|f| f.time_us);
        tally.last_us = original.last().map_or(0, |f| f.time_us);
        tally.summary(bytes, fps)
    }
}

/// A [`CodecSummary`] gathered a frame at a time, for streams too long to
/// hold (what [`StreamEncoder`] and `facekit decode` keep).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SummaryTally {
    frames: usize,
    first_us: Option<i64>,
    last_us: i64,
    sum: f64,
    max: f64,
    values: usize,
}

impl SummaryTally {
    /// Adds one frame and what it decodes to.
    pub fn add(&mut self, original: &FapFrame, decoded: &FapFrame) {
        for fap in original.mask.iter().filter(|&k| k >= 3) {
            let e = f64::from(original.values[fap - 1]) - f64::from(decoded.values[fap - 1]);
            self.sum += e * e;
            self.max = self.max.max(e.abs());
            self.values += 1;
        }
        self.first_us.get_or_insert(original.time_us);
        self.last_us = original.time_us;
        self.frames += 1;
    }

    /// The summary for a stream of `bytes` bytes at `fps`.
    pub fn summary(&self, bytes: usize, fps: f64) -> CodecSummary {
        let (sum, max, n) = (self.sum, self.max, self.values);
        let duration_s = match self.first_us {
            Some(f) => (self.last_us - f) as f64 / 1e6 + 1.0 / fps,
            None => 0.0,
        };
        CodecSummary {
            frames: self.frames,
            duration_s,
            bytes,
            bitrate_kbps: if duration_s > 0.0 {
                bytes as f64 * 8.0 / duration_s / 1000.0
            } else {
                0.0
            },
            rms_error: if n > 0 { (sum / n as f64).sqrt() } else { 0.0 },
            max_error: max,
            values: n,
        }
    }
}
