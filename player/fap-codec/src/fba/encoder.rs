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
    /// Code FAP 1 and FAP 2 in whichever of their equivalent forms changes
    /// least from the frame before: `viseme_select1, viseme_select2,
    /// viseme_blend` shows the same face as the selects swapped with the
    /// blend `63 − blend` (where that blend is on the `fap_quant` grid), a
    /// select whose weight is 0 may be anything, and a blend between a
    /// viseme and itself may be anything; the two expressions swap with
    /// their intensities, and a select of intensity 0 may be anything.
    /// What the frame shows is unchanged (the decoded values may name the
    /// visemes in the other order); a lip-sync track that reorders its two
    /// strongest visemes every few frames then codes its selects as
    /// differences of 0. Not with `fap_quant` 0, which keeps every value
    /// as given.
    pub stable_selects: bool,
    /// Skip frames (`number_of_frames_to_skip` of the frame sent after
    /// them) that a player interpolating linearly between the frames sent
    /// around them, as facekit's timeline does, shows within this many
    /// quantiser steps of what sending them would show: steps of the blend
    /// and intensities (`fap_quant` of 63) for the viseme weights and
    /// expression intensities, QP × `fap_quant` FAPU for each low-level FAP.
    /// `Some(0)` skips only frames shown exactly: the inside of a run of
    /// equal frames (held), or of an exact ramp. `None` sends every frame.
    /// The decoder gets the frames sent, exactly the reconstruction; the
    /// last frame of each group of frames is always sent.
    pub skip_within: Option<u8>,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            fap_quant: 1,
            fps: 25.0,
            intra_period: 256,
            time_codes: true,
            fit_ranges: true,
            stable_selects: false,
            skip_within: None,
        }
    }
}

impl EncoderConfig {
    /// The settings for a stream on the wire at a low rate: the defaults
    /// with [`stable_selects`](Self::stable_selects) and
    /// [`skip_within`](Self::skip_within) one step, at `fps` with an intra
    /// frame every `intra_period` frames.
    pub fn low_rate(fps: f64, intra_period: u32) -> EncoderConfig {
        EncoderConfig {
            fps,
            intra_period,
            stable_selects: true,
            skip_within: Some(1),
            ..EncoderConfig::default()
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
    /// The viseme and expression values of the last frame sent (what
    /// [`EncoderConfig::stable_selects`] keeps close to).
    ve: [i64; VE_COUNT],
    /// Frames not coded yet; `pending[0]` starts the next group.
    pending: Vec<FapFrame>,
    /// The input index of `pending[0]`.
    base: usize,
    last_time_us: Option<i64>,
    intra: usize,
    predicted: usize,
    skipped: usize,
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
    /// Frames not sent ([`EncoderConfig::skip_within`]): counted in the skip
    /// of the frame after them.
    pub skipped_frames: usize,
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
            skipped_frames: self.skipped,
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
                .best_gop(&self.w, self.clock, self.ve, &self.pending, planned)
                .map_err(|e| e.shifted(base))?;
            self.w.join(gop.writer);
            self.clock = gop.clock;
            self.ve = gop.ve;
            self.intra += 1;
            self.predicted += gop.frames.len() - 1;
            self.skipped += gop.end - gop.frames.len();
            // A skipped frame is compared with what a player shows at its
            // time: the frames sent around it, interpolated.
            for (original, shown) in self.pending.iter().zip(&gop.shown) {
                self.tally.add(original, shown);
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
    /// The frames a decoder gets from `bytes`: one per input frame, but
    /// for those [`EncoderConfig::skip_within`] skipped.
    pub reconstruction: Vec<FapFrame>,
    /// Frames coded on their own (intra), starting a group.
    pub intra_frames: usize,
    /// Frames coded as the difference from the frame before (predicted).
    pub predicted_frames: usize,
    /// Frames not sent ([`EncoderConfig::skip_within`]); `reconstruction`
    /// holds one frame per frame sent.
    pub skipped_frames: usize,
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
    /// The viseme and expression values of the last frame sent.
    ve: [i64; VE_COUNT],
    /// The frames sent.
    frames: Vec<FapFrame>,
    /// For each input frame of the group, what a player shows at its time:
    /// itself as decoded, or for a skipped frame the low-level FAPs of the
    /// frames sent around it interpolated linearly.
    shown: Vec<FapFrame>,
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
            skipped_frames: done.skipped_frames,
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
            ve: [0; VE_COUNT],
            pending: Vec::new(),
            base: 0,
            last_time_us: None,
            intra: 0,
            predicted: 0,
            skipped: 0,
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
        ve: [i64; VE_COUNT],
        frames: &[FapFrame],
        planned_end: usize,
    ) -> Result<Gop, EncodeError> {
        let mut best: Option<Gop> = None;
        for fit in [false, true] {
            if fit && !self.config.fit_ranges {
                continue;
            }
            let gop = self.encode_gop(w, clock, ve, frames, 0, planned_end, fit)?;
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

    #[allow(clippy::too_many_arguments)]
    fn encode_gop(
        &self,
        w: &BitWriter,
        clock: Clock,
        ve: [i64; VE_COUNT],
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
        // The intra frame's selects are coded as they are; what they stay
        // close to is the frame before the group.
        state.ve = ve;
        let mut out = Vec::with_capacity(planned_end - start);
        let mut shown = Vec::with_capacity(planned_end - start);
        match self.encode_intra(&mut fork, &mut clock, &mut state, first, start, flags) {
            Ok(f) => out.push(f),
            Err(FrameFail::Error(e)) => return Err(e),
            Err(FrameFail::Overflow) => unreachable!("intra frames clamp instead"),
        }
        shown.push(out[0]);
        let mut end = start + 1;
        while end < planned_end {
            let next = match self.config.skip_within {
                Some(steps) => self.next_to_send(&state, frames, end - 1, planned_end, steps),
                None => end,
            };
            // An overflow is found before anything is written or counted.
            match self.encode_predicted(&mut fork, &mut clock, &mut state, &frames[next], next) {
                Ok(f) => {
                    let before = out[out.len() - 1];
                    for k in end..next {
                        let t = (k + 1 - end) as f32 / (next + 1 - end) as f32;
                        shown.push(lerp_low_level(&before, &f, t));
                    }
                    out.push(f);
                    shown.push(f);
                    end = next + 1;
                }
                Err(FrameFail::Overflow) => break,
                Err(FrameFail::Error(e)) => return Err(e),
            }
        }
        Ok(Gop {
            writer: fork,
            clock,
            ve: state.ve,
            frames: out,
            shown,
            end,
        })
    }

    /// The next frame to send after frame `last` (sent; `state` is what it
    /// decodes to), skipping those that linear interpolation between the
    /// two shows within `steps` quantiser steps of what sending them would
    /// show (see [`EncoderConfig::skip_within`]); `last + 1` when none can
    /// be skipped. The frame is before `end` (the group's end, whose last
    /// frame is sent), fits the predicted ranges, is at most
    /// [`MAX_SKIP_RUN`] frames on, and within the longest gap a decoder
    /// takes.
    ///
    /// Every frame `k` between `last` and a candidate `j` bounds the slope
    /// of each value's line from `last`: `(x_k ± tolerance − x_last) /
    /// (k − last)`. The intersection of those intervals is kept as `k`
    /// grows, so a candidate is checked in one step (its slope inside every
    /// interval), and once an interval is empty no later frame can do.
    fn next_to_send(
        &self,
        state: &StreamState,
        frames: &[FapFrame],
        last: usize,
        end: usize,
        steps: u8,
    ) -> usize {
        let base = shown_values(state, None);
        let tolerance: Vec<f64> = value_steps(state)
            .into_iter()
            .map(|s| f64::from(steps) * s + 1e-9)
            .collect();
        let mut lo = vec![f64::NEG_INFINITY; base.len()];
        let mut hi = vec![f64::INFINITY; base.len()];
        let flags = |f: &FapFrame| (f.viseme.def, f.expression.init_face, f.expression.def);
        // Frame times move to the grid by up to half a period.
        let period_us = (1e6 / self.rate.fps()).ceil() as i64;
        let mut best = last + 1;
        for j in last + 1..end.min(last + 1 + MAX_SKIP_RUN) {
            let f = &frames[j];
            let Some(x) = self.coded_from(state, f) else {
                break; // a change too large: an intra frame will follow
            };
            if flags(f) != flags(&frames[last])
                || f.time_us - frames[last].time_us > crate::MAX_FRAME_GAP_US - 2 * period_us
            {
                break;
            }
            let t = (j - last) as f64;
            if j > last + 1
                && (0..x.len()).all(|d| {
                    let slope = (x[d] - base[d]) / t;
                    lo[d] <= slope && slope <= hi[d]
                })
            {
                best = j;
            }
            let mut open = true;
            for d in 0..x.len() {
                lo[d] = lo[d].max((x[d] - tolerance[d] - base[d]) / t);
                hi[d] = hi[d].min((x[d] + tolerance[d] - base[d]) / t);
                open &= lo[d] <= hi[d];
            }
            if !open {
                break;
            }
        }
        best
    }

    /// What sending `f` after `state` would show ([`shown_values`]), or
    /// `None` when a change does not fit the predicted ranges.
    fn coded_from(&self, state: &StreamState, f: &FapFrame) -> Option<Vec<f64>> {
        let mut ll = state.ll;
        for &fap in state.low_level() {
            let fap = usize::from(fap);
            let s = state.step(fap);
            let qd = quant(f64::from(f.values[fap - 1]) - ll[fap - 1] as f64, s);
            let (lo, hi) = state.p_range(fap);
            if qd < lo || qd > hi {
                return None;
            }
            ll[fap - 1] += qd * s;
        }
        Some(shown_values(state, Some((&ll, &self.ve_of(f, state)))))
    }

    /// The quantised viseme and expression values `f` codes after `state`:
    /// as given, or with [`EncoderConfig::stable_selects`] the equivalent
    /// form nearest to the previous frame's.
    fn ve_of(&self, f: &FapFrame, state: &StreamState) -> [i64; VE_COUNT] {
        let q = state.fap_quant;
        let ve = ve_values(f, q);
        if self.config.stable_selects && q > 0 {
            stable_ve(ve, &state.ve, q)
        } else {
            ve
        }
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
        let ve = self.ve_of(f, state);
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

/// The most frames skipped in a row (what bounds the work of looking for
/// frames to skip: 64 candidates, each one step per value).
const MAX_SKIP_RUN: usize = 64;

/// What a player shows of a frame, as the values it interpolates linearly
/// between frames: each masked low-level FAP (FAPU), and with FAP 1 the
/// weight of each of the 15 visemes, with FAP 2 the intensity of each of
/// the 7 expressions (in 63rds). `coded`: a frame's low-level
/// reconstruction and quantised viseme and expression values; `None`:
/// those of `state`.
fn shown_values(
    state: &StreamState,
    coded: Option<(&[i64; FAP_COUNT], &[i64; VE_COUNT])>,
) -> Vec<f64> {
    let (ll, ve) = coded.unwrap_or((&state.ll, &state.ve));
    let w = |v: i64| f64::from(weight(v, state.fap_quant));
    let mut out: Vec<f64> = state
        .low_level()
        .iter()
        .map(|&fap| ll[usize::from(fap) - 1] as f64)
        .collect();
    if state.mask.contains(1) {
        let mut visemes = [0.0; 15];
        visemes[ve[0] as usize] += w(ve[2]);
        visemes[ve[1] as usize] += 63.0 - w(ve[2]);
        out.extend(visemes);
    }
    if state.mask.contains(2) {
        let mut expressions = [0.0; 7];
        expressions[ve[3] as usize] += w(ve[4]);
        expressions[ve[5] as usize] += w(ve[6]);
        out.extend(expressions);
    }
    out
}

/// The quantiser step of each of [`shown_values`]'s values.
fn value_steps(state: &StreamState) -> Vec<f64> {
    let ve = ve_step(state.fap_quant) as f64;
    let mut out: Vec<f64> = state
        .low_level()
        .iter()
        .map(|&fap| state.step(usize::from(fap)) as f64)
        .collect();
    if state.mask.contains(1) {
        out.extend([ve; 15]);
    }
    if state.mask.contains(2) {
        out.extend([ve; 7]);
    }
    out
}

/// `a` with its low-level FAPs interpolated towards `b`'s at `t` (what a
/// player shows of a skipped frame, for the codec's error figures).
fn lerp_low_level(a: &FapFrame, b: &FapFrame, t: f32) -> FapFrame {
    let mut out = *a;
    for fap in a.mask.iter().filter(|&k| k >= 3) {
        out.values[fap - 1] = a.values[fap - 1] * (1.0 - t) + b.values[fap - 1] * t;
    }
    out
}

/// `ve` (quantised viseme and expression values) in the equivalent form
/// that changes least from `prev` (see [`EncoderConfig::stable_selects`]):
/// fewest selects changed, then the smallest change of blend; on a tie the
/// form given.
fn stable_ve(ve: [i64; VE_COUNT], prev: &[i64; VE_COUNT], q: u8) -> [i64; VE_COUNT] {
    let mut out = ve;
    out[..3].copy_from_slice(&stable_viseme([ve[0], ve[1], ve[2]], &prev[..3], q));
    out[3..].copy_from_slice(&stable_expression([ve[3], ve[4], ve[5], ve[6]], &prev[3..]));
    out
}

/// `[select1, select2, blend]` (blend quantised), in the form nearest `prev`
/// among those showing the same weights: `blend / 63` on select1 and
/// `1 − blend / 63` on select2.
fn stable_viseme(v: [i64; 3], prev: &[i64], q: u8) -> [i64; 3] {
    let w = |b: i64| i64::from(weight(b, q));
    let top = ve_max(2, q);
    let mut forms = vec![v];
    // Swapped: the blend must weigh 63 − w exactly on the fap_quant grid.
    if let Some(b) = (0..=top).find(|&b| w(b) == 63 - w(v[2])) {
        forms.push([v[1], v[0], b]);
    }
    let mut best = v;
    let mut best_cost = (usize::MAX, i64::MAX);
    for [mut s1, mut s2, mut b] in forms {
        // A select of weight 0 is free; so is the blend of a viseme with
        // itself (the weights add up to 1).
        if w(b) == 63 {
            s2 = prev[1];
        }
        if w(b) == 0 {
            s1 = prev[0];
        }
        if s1 == s2 {
            b = prev[2];
        }
        let cost = (
            usize::from(s1 != prev[0]) + usize::from(s2 != prev[1]),
            (b - prev[2]).abs(),
        );
        if cost < best_cost {
            best = [s1, s2, b];
            best_cost = cost;
        }
    }
    best
}

/// `[select1, intensity1, select2, intensity2]` in the form nearest `prev`:
/// the two expressions swapped with their intensities, a select of
/// intensity 0 free.
fn stable_expression(e: [i64; 4], prev: &[i64]) -> [i64; 4] {
    let mut best = e;
    let mut best_cost = (usize::MAX, i64::MAX);
    for [mut s1, i1, mut s2, i2] in [e, [e[2], e[3], e[0], e[1]]] {
        if i1 == 0 {
            s1 = prev[0];
        }
        if i2 == 0 {
            s2 = prev[2];
        }
        let cost = (
            usize::from(s1 != prev[0]) + usize::from(s2 != prev[2]),
            (i1 - prev[1]).abs() + (i2 - prev[3]).abs(),
        );
        if cost < best_cost {
            best = [s1, i1, s2, i2];
            best_cost = cost;
        }
    }
    best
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
