//! The FBA encoder.

use std::io::Write;

use mpeg4_fap::fap::GROUPS;
use mpeg4_fap::{Expression, FAP_COUNT, FapFrame, FapMask, Viseme};

use super::arith;
use super::bits::BitWriter;
use super::syntax::*;
use super::{CodecSummary, SummaryTally};
use crate::text::low_level_limit;

/// How to encode.
#[derive(Clone, Debug, PartialEq)]
pub struct EncoderConfig {
    /// `fap_quant`, 0..=31: the quantiser step is QP × fap_quant. 0 is
    /// lossless (a step of one FAPU).
    pub fap_quant: u8,
    /// The stream's frame rate; frame times are put on this grid.
    pub fps: f64,
    /// Start an intra frame at least every this many frames (0: only where
    /// needed: the first frame, a mask change, a change too large to
    /// predict).
    pub intra_period: u32,
    /// Send a time code (whole seconds) in intra frames, where it keeps the
    /// frame on the frame grid (always at whole frame rates). A decoder
    /// that resyncs after an error gets the right times back from the next
    /// intra frame with a time code.
    pub time_codes: bool,
    /// Let the encoder send new predicted-frame ranges fitted to the frames
    /// that follow an intra frame, when that is smaller.
    pub fit_ranges: bool,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            fap_quant: 1,
            fps: 25.0,
            intra_period: 256,
            time_codes: true,
            fit_ranges: true,
        }
    }
}

/// Why frames cannot be encoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EncodeError {
    /// The configured `fap_quant` does not fit its 5 bits.
    #[error("fap_quant {0} is not in 0..=31")]
    FapQuant(u8),
    /// The configured frame rate is outside what the FBA frame rate fields
    /// code.
    #[error("the frame rate {0} cannot be coded (it must be in 1/16..=255 frames per second)")]
    FrameRate(f64),
    /// A frame that cannot be coded: a negative time, a mask beyond FAP 68,
    /// a value outside its FAP's range.
    #[error("frame {index}: {reason}")]
    BadFrame {
        /// 0-based index of the frame in the input.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A frame not later, on the frame grid, than the one before it.
    #[error(
        "frame {index} at {time_us} µs falls on the same frame period as the frame before it (or earlier)"
    )]
    FrameOrder {
        /// 0-based index of the frame in the input.
        index: usize,
        /// Its time in microseconds.
        time_us: i64,
    },
}

impl EncodeError {
    /// The same error for a frame `base` places later in the input.
    fn shifted(self, base: usize) -> EncodeError {
        match self {
            EncodeError::BadFrame { index, reason } => EncodeError::BadFrame {
                index: index + base,
                reason,
            },
            EncodeError::FrameOrder { index, time_us } => EncodeError::FrameOrder {
                index: index + base,
                time_us,
            },
            e => e,
        }
    }
}

/// Why a [`StreamEncoder`] stopped: a frame that cannot be coded, or the
/// output failed.
#[derive(Debug, thiserror::Error)]
pub enum EncodeStreamError {
    /// A frame that cannot be coded.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// Writing the coded bytes failed.
    #[error("writing the stream failed: {0}")]
    Io(#[from] std::io::Error),
}

impl EncodeStreamError {
    fn into_encode(self) -> EncodeError {
        match self {
            EncodeStreamError::Encode(e) => e,
            // A Vec<u8> output never fails.
            EncodeStreamError::Io(e) => EncodeError::BadFrame {
                index: 0,
                reason: e.to_string(),
            },
        }
    }
}

/// The most frames a group of frames (an intra frame and the predicted ones
/// after it) holds, whatever the intra period: what bounds a
/// [`StreamEncoder`]'s memory (4,096 frames: under three minutes at 25 fps;
/// the cost is one intra frame more per group, a few bytes).
pub const MAX_GOP_FRAMES: usize = 4096;

/// The latest time a time code gives: 31:59:59.
const MAX_TIME_CODE_S: i64 = 31 * 3600 + 59 * 60 + 59;

/// Encodes a stream of any length frame by frame (see [`Encoder::stream`]).
///
/// Frames are held until the group they belong to is decided (a mask
/// change, the intra period, [`MAX_GOP_FRAMES`], or the end), then coded and
/// written; [`StreamEncoder::finish`] writes the end code. The bytes are
/// exactly those [`Encoder::encode_full`] makes of the same frames.
pub struct StreamEncoder<W: Write> {
    encoder: Encoder,
    out: W,
    w: BitWriter,
    clock: Clock,
    /// Frames not coded yet; `pending[0]` starts the next group.
    pending: Vec<FapFrame>,
    /// The input index of `pending[0]`.
    base: usize,
    last_time_us: Option<i64>,
    intra: usize,
    predicted: usize,
    bytes: u64,
    tally: SummaryTally,
    keep: Option<Vec<FapFrame>>,
}

/// What a finished [`StreamEncoder`] wrote.
#[derive(Debug)]
pub struct StreamEncoded<W> {
    /// The output, after the end code.
    pub out: W,
    /// Bytes written.
    pub bytes: u64,
    /// Frames coded on their own (intra).
    pub intra_frames: usize,
    /// Frames coded as a difference (predicted).
    pub predicted_frames: usize,
    /// Size, rate and error of the stream against its input.
    pub summary: CodecSummary,
    /// The decoded frames, when [`StreamEncoder::keep_reconstruction`]
    /// asked for them.
    pub reconstruction: Option<Vec<FapFrame>>,
}

impl<W: Write> StreamEncoder<W> {
    /// Keeps every reconstructed frame (memory grows with the stream: for
    /// tests and short streams).
    pub fn keep_reconstruction(&mut self) {
        self.keep = Some(Vec::new());
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.base + self.pending.len()
    }

    /// Adds the next frame; codes and writes a group of frames when one is
    /// complete.
    pub fn push(&mut self, frame: FapFrame) -> Result<(), EncodeStreamError> {
        let index = self.frames();
        validate(index, &frame, self.last_time_us)?;
        self.last_time_us = Some(frame.time_us);
        let decides = self.pending.first().is_some_and(|f| f.mask != frame.mask);
        self.pending.push(frame);
        if decides || self.pending.len() >= self.encoder.gop_limit() {
            self.drain(false)?;
        }
        Ok(())
    }

    /// Codes what is left, writes the end code and flushes the output.
    pub fn finish(mut self) -> Result<StreamEncoded<W>, EncodeStreamError> {
        self.drain(true)?;
        if !self.w.is_aligned() {
            self.w.next_start_code();
        }
        self.w.start_code(SEQUENCE_END);
        self.write_out()?;
        self.out.flush()?;
        let summary = self
            .tally
            .summary(self.bytes as usize, self.encoder.coded_fps());
        Ok(StreamEncoded {
            out: self.out,
            bytes: self.bytes,
            intra_frames: self.intra,
            predicted_frames: self.predicted,
            summary,
            reconstruction: self.keep,
        })
    }

    /// Codes every group that is decided (all of them at the end).
    fn drain(&mut self, at_end: bool) -> Result<(), EncodeStreamError> {
        let limit = self.encoder.gop_limit();
        while !self.pending.is_empty() {
            let planned = self.encoder.planned_gop_end(&self.pending, 0);
            if !(at_end || planned < self.pending.len() || planned >= limit) {
                break;
            }
            let base = self.base;
            let gop = self
                .encoder
                .best_gop(&self.w, self.clock, &self.pending, planned)
                .map_err(|e| e.shifted(base))?;
            self.w.join(gop.writer);
            self.clock = gop.clock;
            self.intra += 1;
            self.predicted += gop.frames.len() - 1;
            for (original, decoded) in self.pending.iter().zip(&gop.frames) {
                self.tally.add(original, decoded);
            }
            if let Some(keep) = &mut self.keep {
                keep.extend(gop.frames);
            }
            self.pending.drain(..gop.end);
            self.base += gop.end;
            self.write_out()?;
        }
        Ok(())
    }

    /// Writes the whole bytes coded so far (a partial byte stays).
    fn write_out(&mut self) -> Result<(), EncodeStreamError> {
        let bytes = self.w.take_bytes();
        self.out.write_all(&bytes)?;
        self.bytes += bytes.len() as u64;
        Ok(())
    }
}

/// What the encoder made: the bytes, and the frames a decoder gets back
/// from them (the input quantised; `decode(bytes) == reconstruction`).
#[derive(Clone, Debug, PartialEq)]
pub struct Encoded {
    /// The FBA stream, from `fba_object_start_code` to the end code.
    pub bytes: Vec<u8>,
    /// The frames a decoder gets from `bytes`, one per input frame.
    pub reconstruction: Vec<FapFrame>,
    /// Frames coded on their own (intra), starting a group.
    pub intra_frames: usize,
    /// Frames coded as the difference from the frame before (predicted).
    pub predicted_frames: usize,
}

/// Encodes FAP frames as an FBA object (predictive mode, arithmetic coding).
#[derive(Clone, Debug)]
pub struct Encoder {
    config: EncoderConfig,
    rate: FrameRate,
}

struct Gop {
    writer: BitWriter,
    clock: Clock,
    frames: Vec<FapFrame>,
    end: usize,
}

enum FrameFail {
    /// A change too large for the predicted ranges: start an intra frame.
    Overflow,
    Error(EncodeError),
}

impl Encoder {
    /// An encoder for `config`; fails when its `fap_quant` or frame rate
    /// cannot be coded.
    pub fn new(config: EncoderConfig) -> Result<Encoder, EncodeError> {
        if config.fap_quant > 31 {
            return Err(EncodeError::FapQuant(config.fap_quant));
        }
        let rate = FrameRate::nearest(config.fps).ok_or(EncodeError::FrameRate(config.fps))?;
        Ok(Encoder { config, rate })
    }

    /// The configuration the encoder was made with.
    pub fn config(&self) -> &EncoderConfig {
        &self.config
    }

    /// The frame rate the stream carries (the nearest codable to the
    /// configured one).
    pub fn coded_fps(&self) -> f64 {
        self.rate.fps()
    }

    /// The encoded bytes of `frames`.
    pub fn encode(&self, frames: &[FapFrame]) -> Result<Vec<u8>, EncodeError> {
        self.encode_full(frames).map(|e| e.bytes)
    }

    /// The encoded bytes with the reconstruction and frame-type counts.
    ///
    /// The same stream as [`Encoder::stream`] writes: use that to encode a
    /// stream of any length with memory independent of it.
    pub fn encode_full(&self, frames: &[FapFrame]) -> Result<Encoded, EncodeError> {
        let mut stream = self.stream(Vec::new());
        stream.keep_reconstruction();
        for f in frames {
            stream.push(*f).map_err(EncodeStreamError::into_encode)?;
        }
        let done = stream.finish().map_err(EncodeStreamError::into_encode)?;
        Ok(Encoded {
            bytes: done.out,
            reconstruction: done.reconstruction.unwrap_or_default(),
            intra_frames: done.intra_frames,
            predicted_frames: done.predicted_frames,
        })
    }

    /// A streaming encoder writing to `out`: frames go in one at a time
    /// ([`StreamEncoder::push`]) and coded bytes come out a group of frames
    /// at a time, so at most [`MAX_GOP_FRAMES`] frames (and their bytes)
    /// are held, whatever the stream's length.
    pub fn stream<W: Write>(&self, out: W) -> StreamEncoder<W> {
        let mut w = BitWriter::new();
        w.start_code(OBJECT_START);
        StreamEncoder {
            encoder: self.clone(),
            out,
            w,
            clock: Clock::default(),
            pending: Vec::new(),
            base: 0,
            last_time_us: None,
            intra: 0,
            predicted: 0,
            bytes: 0,
            tally: SummaryTally::default(),
            keep: None,
        }
    }

    /// The most frames one group (an intra frame and the predicted frames
    /// after it) holds: the intra period, capped at [`MAX_GOP_FRAMES`].
    fn gop_limit(&self) -> usize {
        match self.config.intra_period as usize {
            0 => MAX_GOP_FRAMES,
            p => p.min(MAX_GOP_FRAMES),
        }
    }

    /// Where the group of frames that starts with intra frame `i` must end:
    /// at a mask change or the group limit.
    fn planned_gop_end(&self, frames: &[FapFrame], i: usize) -> usize {
        let limit = self.gop_limit();
        let mut j = i + 1;
        while j < frames.len() && frames[j].mask == frames[i].mask && j - i < limit {
            j += 1;
        }
        j
    }

    /// The group that starts at `frames[0]`, coded with the default and
    /// with fitted predicted ranges, the one that covers more frames (then
    /// the shorter) kept.
    fn best_gop(
        &self,
        w: &BitWriter,
        clock: Clock,
        frames: &[FapFrame],
        planned_end: usize,
    ) -> Result<Gop, EncodeError> {
        let mut best: Option<Gop> = None;
        for fit in [false, true] {
            if fit && !self.config.fit_ranges {
                continue;
            }
            let gop = self.encode_gop(w, clock, frames, 0, planned_end, fit)?;
            let better = match &best {
                None => true,
                Some(b) => {
                    gop.end > b.end
                        || (gop.end == b.end && gop.writer.bit_len() < b.writer.bit_len())
                }
            };
            if better {
                best = Some(gop);
            }
        }
        Ok(best.expect("at least one candidate"))
    }

    fn encode_gop(
        &self,
        w: &BitWriter,
        clock: Clock,
        frames: &[FapFrame],
        start: usize,
        planned_end: usize,
        fit: bool,
    ) -> Result<Gop, EncodeError> {
        let q = self.config.fap_quant;
        let mut fork = w.fork();
        let mut clock = clock;
        let first = &frames[start];
        let mut values = all_defaults();
        // Intra ranges: new ones only when a value falls outside the default.
        let mut need = [false; 2];
        let mut tight = [[0u8; FAP_COUNT]; 2];
        for fap in first.mask.iter().filter(|&f| f >= 3) {
            let qv = quant(f64::from(first.values[fap - 1]), step(fap, q));
            let (lo, hi) = (
                -range_of(values[I_MIN][fap - 1], fap, q),
                range_of(values[I_MAX][fap - 1], fap, q),
            );
            need[0] |= qv > hi;
            need[1] |= qv < lo;
            tight[0][fap - 1] = value_covering(qv.max(0), fap, q);
            tight[1][fap - 1] = value_covering((-qv).max(0), fap, q);
        }
        for b in [I_MAX, I_MIN] {
            if need[b] {
                values[b] = tight[b];
            }
        }
        if fit {
            let fitted = fit_predicted(frames, start, planned_end, first.mask, &values, q);
            values[P_MAX] = fitted[0];
            values[P_MIN] = fitted[1];
        }
        let mut flags = [false; 4];
        let defaults = all_defaults();
        for (b, flag) in flags.iter_mut().enumerate() {
            *flag = first
                .mask
                .iter()
                .filter(|&f| f >= 3)
                .any(|f| values[b][f - 1] != defaults[b][f - 1]);
            if !*flag {
                values[b] = defaults[b];
            }
        }
        let mut state = StreamState::new(q, first.mask, values);
        let mut out = Vec::with_capacity(planned_end - start);
        match self.encode_intra(&mut fork, &mut clock, &mut state, first, start, flags) {
            Ok(f) => out.push(f),
            Err(FrameFail::Error(e)) => return Err(e),
            Err(FrameFail::Overflow) => unreachable!("intra frames clamp instead"),
        }
        let mut end = start + 1;
        while end < planned_end {
            // An overflow is found before anything is written or counted.
            match self.encode_predicted(&mut fork, &mut clock, &mut state, &frames[end], end) {
                Ok(f) => {
                    out.push(f);
                    end += 1;
                }
                Err(FrameFail::Overflow) => break,
                Err(FrameFail::Error(e)) => return Err(e),
            }
        }
        Ok(Gop {
            writer: fork,
            clock,
            frames: out,
            end,
        })
    }

    /// Puts `f` on the clock (a time code, when given, is the new origin)
    /// and returns the skip count to code.
    fn place(
        &self,
        clock: &mut Clock,
        f: &FapFrame,
        index: usize,
        time_code_us: Option<i64>,
    ) -> Result<u64, EncodeError> {
        let order = || EncodeError::FrameOrder {
            index,
            time_us: f.time_us,
        };
        let origin = time_code_us.unwrap_or(clock.origin_us);
        let idx = self.rate.index_of(origin, f.time_us);
        if !(0..=i128::from(u32::MAX)).contains(&idx) {
            return Err(order());
        }
        // The first frame and a frame with a time code are `skip` periods
        // after the origin; any other frame `skip + 1` after the previous.
        let skip = match (time_code_us, clock.last_index) {
            (None, Some(last)) => idx - i128::from(last) - 1,
            _ => idx,
        };
        if skip < 0 {
            return Err(order());
        }
        let idx = idx as u64;
        let t = self.rate.time_us(origin, idx).ok_or_else(order)?;
        if clock.last_time_us.is_some_and(|p| t <= p) {
            return Err(order());
        }
        clock.origin_us = origin;
        clock.last_index = Some(idx);
        clock.last_time_us = Some(t);
        clock.rate = Some(self.rate);
        Ok(skip as u64)
    }

    fn encode_intra(
        &self,
        w: &mut BitWriter,
        clock: &mut Clock,
        state: &mut StreamState,
        f: &FapFrame,
        index: usize,
        flags: [bool; 4],
    ) -> Result<FapFrame, FrameFail> {
        let q = state.fap_quant;
        // The time code, when asked for and possible: whole seconds.
        let mut time_code = None;
        if self.config.time_codes {
            let secs = f.time_us.div_euclid(1_000_000);
            // Past 31:59:59 (the latest time code) the intra frame carries
            // none: time codes are optional, and the decoder counts frames
            // on from the one before, as the encoder's clock does.
            // Only where it keeps the frame on the same time: a time code
            // restarts the frame grid at a whole second, which is off the
            // grid when `fps × seconds` is not whole (12.5 fps at 3 s).
            let (mut with, mut without) = (*clock, *clock);
            let ok = secs <= MAX_TIME_CODE_S
                && self
                    .place(&mut with, f, index, Some(secs * 1_000_000))
                    .is_ok()
                && self.place(&mut without, f, index, None).is_ok()
                && with.last_time_us == without.last_time_us;
            if ok {
                time_code = Some(secs);
            }
        }
        let skip = self
            .place(clock, f, index, time_code.map(|s| s * 1_000_000))
            .map_err(FrameFail::Error)?;

        if !w.is_aligned() {
            w.next_start_code();
        }
        w.start_code(PLANE_START);
        w.bit(true); // is_intra
        w.bits(0b01, 2); // fba_object_mask: FAPs
        w.bit(true); // is_frame_rate
        w.bits(u32::from(self.rate.rate), 8);
        w.bits(u32::from(self.rate.sixteenths), 4);
        w.bit(self.rate.offset);
        match time_code {
            Some(s) => {
                w.bit(true);
                w.bits((s / 3600) as u32, 5);
                w.bits((s / 60 % 60) as u32, 6);
                w.bit(true); // marker
                w.bits((s % 60) as u32, 6);
            }
            None => w.bit(false),
        }
        put_skip(w, skip);
        w.bits(u32::from(q), 5);
        for g in &GROUPS {
            w.bit(true); // marker
            let n = g.faps().filter(|&k| f.mask.contains(k)).count();
            if n == 0 {
                w.bits(0, 2);
            } else if n == g.mask_bits as usize {
                w.bits(3, 2);
            } else {
                w.bits(1, 2);
                for k in g.faps() {
                    w.bit(f.mask.contains(k));
                }
            }
        }
        w.bit(false); // fba_suggested_gender
        w.bit(false); // fba_object_coding_type: predictive
        for flag in flags {
            w.bit(flag);
        }
        for (b, flag) in flags.into_iter().enumerate() {
            if flag {
                for_range_positions(|fap, marker| {
                    if marker {
                        w.bit(true);
                    }
                    if f.mask.contains(fap) {
                        w.bits(u32::from(state.values[b][fap - 1]), 5);
                    }
                });
            }
        }
        let out = self
            .frame_data(w, state, f, true)
            .map_err(FrameFail::Error)?;
        Ok(FapFrame {
            time_us: clock.last_time_us.unwrap_or(0),
            ..out
        })
    }

    fn encode_predicted(
        &self,
        w: &mut BitWriter,
        clock: &mut Clock,
        state: &mut StreamState,
        f: &FapFrame,
        index: usize,
    ) -> Result<FapFrame, FrameFail> {
        // Check the change fits the predicted ranges before writing anything.
        for &fap in state.low_level() {
            let fap = usize::from(fap);
            let d = f64::from(f.values[fap - 1]) - state.ll[fap - 1] as f64;
            let qd = quant(d, state.step(fap));
            let (lo, hi) = state.p_range(fap);
            if qd < lo || qd > hi {
                return Err(FrameFail::Overflow);
            }
        }
        let skip = self
            .place(clock, f, index, None)
            .map_err(FrameFail::Error)?;
        w.bit(false); // is_intra
        w.bits(0b01, 2);
        put_skip(w, skip);
        let out = self
            .frame_data(w, state, f, false)
            .map_err(FrameFail::Error)?;
        Ok(FapFrame {
            time_us: clock.last_time_us.unwrap_or(0),
            ..out
        })
    }

    /// The viseme, expression and low-level segments; returns the
    /// reconstruction.
    fn frame_data(
        &self,
        w: &mut BitWriter,
        state: &mut StreamState,
        f: &FapFrame,
        intra: bool,
    ) -> Result<FapFrame, EncodeError> {
        let q = state.fap_quant;
        let mask = state.mask;
        let mut out = FapFrame {
            mask,
            ..FapFrame::default()
        };
        let ve = ve_values(f, q);
        for (seg, range) in [(0usize, 0..3usize), (1, 3..7)] {
            if !mask.contains(seg + 1) {
                continue;
            }
            let mut e = arith::Encoder::new();
            for k in range {
                let max = ve_max(k, q);
                if intra {
                    e.uniform(w, max as u64 + 1, ve[k] as u64);
                } else {
                    let d = ve[k] - state.ve[k];
                    e.coder(w, &mut state.ve_models[k], (d + max) as u64);
                }
                state.ve[k] = ve[k];
            }
            e.flush(w);
            if seg == 0 {
                w.bit(f.viseme.def);
            } else {
                w.bit(f.expression.init_face);
                w.bit(f.expression.def);
            }
        }
        if mask.contains(1) {
            out.viseme = Viseme {
                select1: state.ve[0] as u8,
                select2: state.ve[1] as u8,
                blend: weight(state.ve[2], q),
                def: f.viseme.def,
            };
        }
        if mask.contains(2) {
            out.expression = Expression {
                select1: state.ve[3] as u8,
                intensity1: weight(state.ve[4], q),
                select2: state.ve[5] as u8,
                intensity2: weight(state.ve[6], q),
                init_face: f.expression.init_face,
                def: f.expression.def,
            };
        }
        if !state.low_level().is_empty() {
            let mut e = arith::Encoder::new();
            for i in 0..state.low_level().len() {
                let fap = usize::from(state.low_level()[i]);
                let s = state.step(fap);
                let v = f64::from(f.values[fap - 1]);
                if intra {
                    let (lo, hi) = state.i_range(fap);
                    let qv = quant(v, s).clamp(lo, hi);
                    e.uniform(w, (hi - lo + 1) as u64, (qv - lo) as u64);
                    state.ll[fap - 1] = qv * s;
                } else {
                    let (lo, _) = state.p_range(fap);
                    let qd = quant(v - state.ll[fap - 1] as f64, s);
                    let model = state.p_model(fap);
                    e.coder(w, model, (qd - lo) as u64);
                    state.ll[fap - 1] += qd * s;
                }
                out.values[fap - 1] = state.ll[fap - 1] as f32;
            }
            e.flush(w);
        }
        Ok(out)
    }
}

/// The reconstructed blend or intensity of quantised value `v`.
pub(crate) fn weight(v: i64, q: u8) -> u8 {
    (v * ve_step(q)).clamp(0, 63) as u8
}

fn ve_values(f: &FapFrame, q: u8) -> [i64; VE_COUNT] {
    let s = ve_step(q);
    let w = |x: u8, k: usize| quant(f64::from(x), s).clamp(0, ve_max(k, q));
    [
        i64::from(f.viseme.select1),
        i64::from(f.viseme.select2),
        w(f.viseme.blend, 2),
        i64::from(f.expression.select1),
        w(f.expression.intensity1, 4),
        i64::from(f.expression.select2),
        w(f.expression.intensity2, 6),
    ]
}

/// `skip_frames` and the 4-bit counts (a count of 15 continues).
fn put_skip(w: &mut BitWriter, mut skip: u64) {
    if skip == 0 {
        w.bit(false);
        return;
    }
    w.bit(true);
    loop {
        let n = skip.min(15);
        w.bits(n as u32, 4);
        skip -= n;
        if n < 15 {
            break;
        }
    }
}

/// Predicted ranges that just cover the changes of frames `start+1..end`,
/// found by running the prediction loop unclamped from the intra frame's
/// reconstruction.
fn fit_predicted(
    frames: &[FapFrame],
    start: usize,
    end: usize,
    mask: FapMask,
    values: &[[u8; FAP_COUNT]; 4],
    q: u8,
) -> [[u8; FAP_COUNT]; 2] {
    let mut out = [[0u8; FAP_COUNT]; 2];
    for fap in mask.iter().filter(|&k| k >= 3) {
        let s = step(fap, q);
        let lo = -range_of(values[I_MIN][fap - 1], fap, q);
        let hi = range_of(values[I_MAX][fap - 1], fap, q);
        let mut rec = quant(f64::from(frames[start].values[fap - 1]), s).clamp(lo, hi) * s;
        let (mut dmin, mut dmax) = (0i64, 0i64);
        for f in &frames[start + 1..end] {
            let qd = quant(f64::from(f.values[fap - 1]) - rec as f64, s);
            dmin = dmin.min(qd);
            dmax = dmax.max(qd);
            rec += qd * s;
        }
        out[0][fap - 1] = value_covering(dmax, fap, q);
        out[1][fap - 1] = value_covering(-dmin, fap, q);
    }
    out
}

fn validate(index: usize, f: &FapFrame, previous_us: Option<i64>) -> Result<(), EncodeError> {
    let bad = |reason: String| Err(EncodeError::BadFrame { index, reason });
    if f.mask.0 & !FapMask::ALL.0 != 0 {
        return bad("its mask has bits beyond FAP 68".into());
    }
    if f.time_us < 0 {
        return bad(format!("its time {} µs is negative", f.time_us));
    }
    if !crate::frame_gap_ok(previous_us, f.time_us) {
        return bad(format!(
            "its time {} µs is {} s after the frame before it; frames may be at most {} s apart",
            f.time_us,
            (f.time_us - previous_us.unwrap_or(0)) / 1_000_000,
            crate::MAX_FRAME_GAP_US / 1_000_000
        ));
    }
    if f.mask.contains(1) {
        let v = f.viseme;
        if v.select1 > 14 || v.select2 > 14 || v.blend > 63 {
            return bad(format!(
                "viseme {v:?} is out of range (selects 0..=14, blend 0..=63)"
            ));
        }
    }
    if f.mask.contains(2) {
        let e = f.expression;
        if e.select1 > 6 || e.select2 > 6 || e.intensity1 > 63 || e.intensity2 > 63 {
            return bad(format!(
                "expression {e:?} is out of range (selects 0..=6, intensities 0..=63)"
            ));
        }
    }
    for fap in f.mask.iter().filter(|&k| k >= 3) {
        let v = f.values[fap - 1];
        let limit = low_level_limit(fap);
        if !v.is_finite() || f64::from(v).abs() > limit {
            return bad(format!("FAP {fap} is {v}, outside ±{limit}"));
        }
    }
    Ok(())
}
