//! The FBA decoder: frame by frame, every loop bounded by the input.

use std::io::Read;

use mpeg4_fap::fap::GROUPS;
use mpeg4_fap::{Expression, FapFrame, FapMask, Viseme};

use super::arith::{self, ArFail};
use super::bits::{BitReader, ReadFail};
use super::encoder::weight;
use super::syntax::*;

/// The most bytes [`Decoder::from_reader`] takes (FBA streams are small: an
/// hour at 6 kbit/s is 2.7 MB).
pub const MAX_STREAM_BYTES: u64 = 256 << 20;

/// The frame rate assumed when the first intra frame sends none.
pub const DEFAULT_FPS: f64 = 25.0;

const DEFAULT_RATE: FrameRate = FrameRate {
    rate: DEFAULT_FPS as u8,
    sixteenths: 0,
    offset: false,
};

fn gcd(a: i128, b: i128) -> i128 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The largest skip count accepted (more is taken as a corrupt stream).
const MAX_SKIP: u64 = 1 << 32;

/// A stream that cannot be decoded: where (bit offset and frame) and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("FBA stream, frame {frame}, bit {bit} (byte {}): {kind}", bit / 8)]
pub struct FbaError {
    /// Bit offset in the stream where the problem was found.
    pub bit: u64,
    /// 0-based number of the frame being decoded.
    pub frame: u64,
    /// What is wrong.
    pub kind: FbaErrorKind,
}

/// Why an FBA stream cannot be decoded, in the terms of the FBA syntax
/// (ISO/IEC 14496-2 face and body animation).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FbaErrorKind {
    /// Reading the stream failed; the I/O error's message.
    #[error("reading failed: {0}")]
    Io(String),
    /// The stream is larger than the decoder takes in memory.
    #[error("the stream is longer than {MAX_STREAM_BYTES} bytes")]
    TooLong,
    /// The stream does not begin with an FBA object.
    #[error("no fba_object_start_code (00 00 01 BA) at the start")]
    NoObjectStart,
    /// The stream ends inside the named syntax element.
    #[error("truncated: the stream ends in the middle of {0}")]
    Truncated(&'static str),
    /// The stream has no end code.
    #[error("the stream ends without visual_object_sequence_end_code (00 00 01 B1)")]
    NoEndCode,
    /// A start code prefix inside the named syntax element.
    #[error("a start code where {0} was expected (a cut or a bit error)")]
    StartCodeInPayload(&'static str),
    /// A start code (its last byte) that has no place here.
    #[error("unexpected start code 00 00 01 {0:02X}")]
    UnexpectedStartCode(u8),
    /// The marker bit of the named element is 0 where the syntax fixes 1.
    #[error("marker bit of {0} is 0")]
    Marker(&'static str),
    /// A valid feature of the standard this decoder does not implement
    /// (BAPs, DCT coding).
    #[error("this decoder does not support {0}")]
    Unsupported(&'static str),
    /// A predicted frame came with no intra frame before it to predict from.
    #[error("a predicted frame before any intra frame")]
    PredictedBeforeIntra,
    /// An intra frame gives a frame rate of 0.
    #[error("the frame rate is 0")]
    ZeroFrameRate,
    /// A time code (hours, minutes, seconds) with minutes or seconds past 59.
    #[error("time code {0}:{1}:{2} is not a time of day")]
    TimeCode(u8, u8, u8),
    /// A skip of more frames than the decoder accepts.
    #[error("the skip count is beyond {MAX_SKIP} frames")]
    SkipTooLong,
    /// A frame more than [`crate::MAX_FRAME_GAP_US`] (one hour) after the
    /// frame before it (the first frame: after time 0), by its skip count or
    /// its time code.
    #[error(
        "the frame at {time_us} µs is {} s after the one before it; frames may be at most {} s apart",
        (time_us - previous_us) / 1_000_000,
        crate::MAX_FRAME_GAP_US / 1_000_000
    )]
    FrameGap {
        /// The previous frame's time (0 for the first frame), µs.
        previous_us: i64,
        /// The frame's time, µs.
        time_us: i64,
    },
    /// The frame time no longer fits in microseconds.
    #[error("the presentation time overflows")]
    TimeOverflow,
    /// The arithmetic-coded data of the named element cannot be decoded.
    #[error("the arithmetic code of {0} is corrupt")]
    Corrupt(&'static str),
    /// A decoded value outside the range the syntax allows.
    #[error("{what} decodes to {value}, outside {min}..={max}")]
    OutOfRange {
        /// The syntax element or FAP.
        what: &'static str,
        /// Its decoded value.
        value: i64,
        /// The smallest value allowed.
        min: i64,
        /// The largest value allowed.
        max: i64,
    },
}

/// What the decoder knows of the stream so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamParams {
    /// Frames per second (the last intra frame's, or [`DEFAULT_FPS`]).
    pub fps: f64,
    /// The same as the exact fraction `fps_num / fps_den` (lowest terms).
    pub fps_num: u32,
    /// The seconds that `fps_num` frames take.
    pub fps_den: u32,
    /// The last intra frame's `fap_quant`, 0..=31: the quantiser step is
    /// QP × fap_quant (0 is lossless).
    pub fap_quant: u8,
    /// The FAPs the last intra frame's `fap_mask` says the frames carry.
    pub mask: FapMask,
}

/// Decodes an FBA stream frame by frame from bytes in memory (`&[u8]`,
/// `Vec<u8>`, …). As an [`Iterator`] it yields `Result<FapFrame, FbaError>`
/// and ends after the first error; [`resync`](Self::resync) goes on at the
/// next intra frame.
pub struct Decoder<B> {
    r: BitReader<B>,
    state: Option<StreamState>,
    clock: Clock,
    frame: u64,
    done: bool,
}

impl Decoder<Vec<u8>> {
    /// Reads all of `input` (up to [`MAX_STREAM_BYTES`]) and decodes from it.
    pub fn from_reader(input: impl Read) -> Result<Self, FbaError> {
        let mut bytes = Vec::new();
        let err = |kind| FbaError {
            bit: 0,
            frame: 0,
            kind,
        };
        input
            .take(MAX_STREAM_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| err(FbaErrorKind::Io(e.to_string())))?;
        if bytes.len() as u64 > MAX_STREAM_BYTES {
            return Err(err(FbaErrorKind::TooLong));
        }
        Decoder::new(bytes)
    }
}

impl Decoder<Vec<u8>> {
    /// Appends bytes of the same stream that arrived after those given so
    /// far: a stream decoded as it arrives, each frame once, keeping the
    /// prediction state and the clock. Frames before the last plane start
    /// code given (`00 00 01 BB`, which opens a group of frames) decode as
    /// in the whole stream; decode a frame after it only once the bytes
    /// that follow it are there. The whole stays within
    /// [`MAX_STREAM_BYTES`].
    pub fn append(&mut self, more: &[u8]) -> Result<(), FbaError> {
        if (self.r.len_bits() / 8).saturating_add(more.len() as u64) > MAX_STREAM_BYTES {
            return Err(self.fail(FbaErrorKind::TooLong));
        }
        self.r.extend(more);
        Ok(())
    }
}

impl<B: AsRef<[u8]>> Decoder<B> {
    /// Checks the object start code.
    pub fn new(bytes: B) -> Result<Self, FbaError> {
        let mut r = BitReader::new(bytes);
        if r.take_start_code() != Some(OBJECT_START) {
            return Err(FbaError {
                bit: 0,
                frame: 0,
                kind: FbaErrorKind::NoObjectStart,
            });
        }
        Ok(Decoder {
            r,
            state: None,
            clock: Clock::default(),
            frame: 0,
            done: false,
        })
    }

    /// The stream's parameters once an intra frame has been decoded.
    pub fn params(&self) -> Option<StreamParams> {
        let rate = self.clock.rate.unwrap_or(DEFAULT_RATE);
        let (n, d) = rate.ratio();
        let g = gcd(n, d).max(1);
        self.state.as_ref().map(|s| StreamParams {
            fps: rate.fps(),
            fps_num: (n / g) as u32,
            fps_den: (d / g) as u32,
            fap_quant: s.fap_quant,
            mask: s.mask,
        })
    }

    /// Bits consumed so far.
    pub fn bit_position(&self) -> u64 {
        self.r.position()
    }

    /// After an error: skips to the next intra frame's start code and clears
    /// the prediction state, so that decoding can go on from there. Returns
    /// whether there is one.
    pub fn resync(&mut self) -> bool {
        self.state = None;
        self.done = false;
        while self.r.seek_start_code() {
            let cp = self.r.checkpoint();
            match self.r.take_start_code() {
                Some(PLANE_START) => {
                    self.r.restore(cp);
                    return true;
                }
                Some(SEQUENCE_END) => {
                    self.r.restore(cp);
                    return true;
                }
                Some(_) => continue,
                None => {
                    // Not a start code after all; step past it.
                    let _ = self.r.bits(8);
                }
            }
        }
        self.done = true;
        false
    }

    fn fail(&mut self, kind: FbaErrorKind) -> FbaError {
        self.done = true;
        FbaError {
            bit: self.r.position(),
            frame: self.frame,
            kind,
        }
    }

    /// The next frame, `None` after the end code.
    pub fn next_frame(&mut self) -> Result<Option<FapFrame>, FbaError> {
        if self.done {
            return Ok(None);
        }
        match self.frame_inner() {
            Ok(Some(f)) => {
                self.frame += 1;
                Ok(Some(f))
            }
            Ok(None) => {
                self.done = true;
                Ok(None)
            }
            Err(kind) => Err(self.fail(kind)),
        }
    }

    fn read(&mut self, n: u32, what: &'static str) -> Result<u32, FbaErrorKind> {
        self.r.bits(n).map_err(|e| match e {
            ReadFail::End => FbaErrorKind::Truncated(what),
            ReadFail::StartCode => FbaErrorKind::StartCodeInPayload(what),
        })
    }

    fn flag(&mut self, what: &'static str) -> Result<bool, FbaErrorKind> {
        self.read(1, what).map(|b| b == 1)
    }

    fn frame_inner(&mut self) -> Result<Option<FapFrame>, FbaErrorKind> {
        // Start codes between planes. Each one read consumes 32 bits.
        loop {
            match self.r.take_start_code() {
                Some(PLANE_START) => break,
                Some(SEQUENCE_END) => return Ok(None),
                Some(OBJECT_START) => {
                    // A new object: nothing carries over.
                    self.state = None;
                    self.clock = Clock::default();
                }
                Some(c) => return Err(FbaErrorKind::UnexpectedStartCode(c)),
                None if self.r.at_end() => return Err(FbaErrorKind::NoEndCode),
                // Cut inside the next start code: truncated, not a plane.
                None if self.r.ends_inside_a_start_code() => {
                    return Err(FbaErrorKind::Truncated("a start code"));
                }
                None => break,
            }
        }
        let intra = self.flag("is_intra")?;
        let object_mask = self.read(2, "fba_object_mask")?;
        if object_mask & 0b10 != 0 {
            return Err(FbaErrorKind::Unsupported("BAPs (body animation)"));
        }
        if object_mask & 0b01 == 0 {
            return Err(FbaErrorKind::Unsupported("planes without FAPs"));
        }
        let mut time_code = None;
        let mut rate = None;
        if intra {
            if self.flag("is_frame_rate")? {
                let fr = FrameRate {
                    rate: self.read(8, "frame_rate")? as u8,
                    sixteenths: self.read(4, "frame rate seconds")? as u8,
                    offset: self.flag("frequency_offset")?,
                };
                if fr.rate == 0 && fr.sixteenths == 0 {
                    return Err(FbaErrorKind::ZeroFrameRate);
                }
                rate = Some(fr);
            }
            if self.flag("is_time_code")? {
                let h = self.read(5, "time code hours")? as u8;
                let m = self.read(6, "time code minutes")? as u8;
                if !self.flag("time code")? {
                    return Err(FbaErrorKind::Marker("the time code"));
                }
                let s = self.read(6, "time code seconds")? as u8;
                if m > 59 || s > 59 {
                    return Err(FbaErrorKind::TimeCode(h, m, s));
                }
                time_code =
                    Some((i64::from(h) * 3600 + i64::from(m) * 60 + i64::from(s)) * 1_000_000);
            }
        } else if self.state.is_none() {
            return Err(FbaErrorKind::PredictedBeforeIntra);
        }
        let mut skip = 0u64;
        if self.flag("skip_frames")? {
            loop {
                let n = u64::from(self.read(4, "number_of_frames_to_skip")?);
                skip += n;
                if skip > MAX_SKIP {
                    return Err(FbaErrorKind::SkipTooLong);
                }
                if n < 15 {
                    break;
                }
            }
        }
        if intra {
            self.intra_header()?;
        }
        // The clock.
        let new_rate = rate.or(self.clock.rate).unwrap_or(DEFAULT_RATE);
        if let (Some(old), Some(last_t)) = (self.clock.rate, self.clock.last_time_us)
            && old != new_rate
            && time_code.is_none()
        {
            // A new frame rate counts on from the previous frame.
            self.clock.origin_us = last_t;
            self.clock.last_index = Some(0);
        }
        self.clock.rate = Some(new_rate);
        let index = match (time_code, self.clock.last_index) {
            (Some(origin), _) => {
                self.clock.origin_us = origin;
                skip
            }
            (None, None) => skip,
            (None, Some(last)) => last
                .checked_add(skip + 1)
                .ok_or(FbaErrorKind::TimeOverflow)?,
        };
        let time_us = new_rate
            .time_us(self.clock.origin_us, index)
            .ok_or(FbaErrorKind::TimeOverflow)?;
        if !crate::frame_gap_ok(self.clock.last_time_us, time_us) {
            return Err(FbaErrorKind::FrameGap {
                previous_us: self.clock.last_time_us.unwrap_or(0),
                time_us,
            });
        }
        self.clock.last_index = Some(index);
        self.clock.last_time_us = Some(time_us);

        let mut frame = self.frame_data(intra)?;
        frame.time_us = time_us;
        Ok(Some(frame))
    }

    fn intra_header(&mut self) -> Result<(), FbaErrorKind> {
        let fap_quant = self.read(5, "fap_quant")? as u8;
        let mut mask = FapMask::default();
        for g in &GROUPS {
            if !self.flag("a group's marker")? {
                return Err(FbaErrorKind::Marker("a FAP group"));
            }
            match self.read(2, "fap_mask_type")? {
                0 => {}
                3 => {
                    for k in g.faps() {
                        mask.set(k, true);
                    }
                }
                // 1 and 2 (the decoder may interpolate) read the same.
                _ => {
                    for k in g.faps() {
                        let on = self.flag("fap_group_mask")?;
                        mask.set(k, on);
                    }
                }
            }
        }
        let _gender = self.flag("fba_suggested_gender")?;
        if self.flag("fba_object_coding_type")? {
            return Err(FbaErrorKind::Unsupported("the DCT coding mode"));
        }
        let mut flags = [false; 4];
        for f in &mut flags {
            *f = self.flag("is_new_max/min")?;
        }
        let mut values = all_defaults();
        for (b, flag) in flags.into_iter().enumerate() {
            if !flag {
                continue;
            }
            let mut result = Ok(());
            for_range_positions(|fap, marker| {
                if result.is_err() {
                    return;
                }
                if marker {
                    result = match self.flag("a range marker") {
                        Ok(true) => Ok(()),
                        Ok(false) => Err(FbaErrorKind::Marker("new min/max")),
                        Err(e) => Err(e),
                    };
                    if result.is_err() {
                        return;
                    }
                }
                if mask.contains(fap) {
                    match self.read(5, "new min/max") {
                        Ok(v) => values[b][fap - 1] = v as u8,
                        Err(e) => result = Err(e),
                    }
                }
            });
            result?;
        }
        // Nothing carries over an intra frame: it can be decoded alone.
        self.state = Some(StreamState::new(fap_quant, mask, values));
        Ok(())
    }

    fn frame_data(&mut self, intra: bool) -> Result<FapFrame, FbaErrorKind> {
        // Borrowed, not moved: the state is a few kilobytes.
        let state = self.state.as_mut().expect("an intra frame came first");
        Self::frame_data_with(&mut self.r, state, intra)
    }

    fn frame_data_with(
        r: &mut BitReader<B>,
        state: &mut StreamState,
        intra: bool,
    ) -> Result<FapFrame, FbaErrorKind> {
        let flag = |r: &mut BitReader<B>, what: &'static str| {
            r.bit().map_err(|e| match e {
                ReadFail::End => FbaErrorKind::Truncated(what),
                ReadFail::StartCode => FbaErrorKind::StartCodeInPayload(what),
            })
        };
        let q = state.fap_quant;
        let mask = state.mask;
        let mut out = FapFrame {
            mask,
            ..FapFrame::default()
        };
        let ar = |e: ArFail, what: &'static str| match e {
            ArFail::Truncated(ReadFail::End) => FbaErrorKind::Truncated(what),
            ArFail::Truncated(ReadFail::StartCode) => FbaErrorKind::StartCodeInPayload(what),
            ArFail::Corrupt => FbaErrorKind::Corrupt(what),
        };
        const NAMES: [&str; VE_COUNT] = [
            "viseme_select1",
            "viseme_select2",
            "viseme_blend",
            "expression_select1",
            "expression_intensity1",
            "expression_select2",
            "expression_intensity2",
        ];
        let mut def_bits = [false; 3];
        for (seg, range) in [(0usize, 0..3usize), (1, 3..7)] {
            if !mask.contains(seg + 1) {
                continue;
            }
            let what = if seg == 0 {
                "the viseme segment"
            } else {
                "the expression segment"
            };
            let mut d = arith::Decoder::start(r);
            for k in range {
                let max = ve_max(k, q);
                let v = if intra {
                    d.uniform(r, max as u64 + 1).map_err(|e| ar(e, what))? as i64
                } else {
                    let sym = d
                        .coder(r, &mut state.ve_models[k])
                        .map_err(|e| ar(e, what))? as i64;
                    state.ve[k] + sym - max
                };
                if !(0..=max).contains(&v) {
                    return Err(FbaErrorKind::OutOfRange {
                        what: NAMES[k],
                        value: v,
                        min: 0,
                        max,
                    });
                }
                state.ve[k] = v;
            }
            d.finish(r).map_err(|e| ar(e, what))?;
            if seg == 0 {
                def_bits[0] = flag(r, "viseme_def")?;
            } else {
                def_bits[1] = flag(r, "init_face")?;
                def_bits[2] = flag(r, "expression_def")?;
            }
        }
        if mask.contains(1) {
            out.viseme = Viseme {
                select1: state.ve[0] as u8,
                select2: state.ve[1] as u8,
                blend: weight(state.ve[2], q),
                def: def_bits[0],
            };
        }
        if mask.contains(2) {
            out.expression = Expression {
                select1: state.ve[3] as u8,
                intensity1: weight(state.ve[4], q),
                select2: state.ve[5] as u8,
                intensity2: weight(state.ve[6], q),
                init_face: def_bits[1],
                def: def_bits[2],
            };
        }
        if !state.low_level().is_empty() {
            const WHAT: &str = "the low-level FAP segment";
            let mut d = arith::Decoder::start(r);
            for i in 0..state.low_level().len() {
                let fap = usize::from(state.low_level()[i]);
                let s = state.step(fap);
                if intra {
                    let (lo, hi) = state.i_range(fap);
                    let sym = d
                        .uniform(r, (hi - lo + 1) as u64)
                        .map_err(|e| ar(e, WHAT))? as i64;
                    state.ll[fap - 1] = (lo + sym) * s;
                } else {
                    let (lo, hi) = state.p_range(fap);
                    let model = state.p_model(fap);
                    let sym = d.coder(r, model).map_err(|e| ar(e, WHAT))? as i64;
                    let qd = lo + sym;
                    if qd > hi {
                        return Err(FbaErrorKind::Corrupt(WHAT));
                    }
                    state.ll[fap - 1] = state.ll[fap - 1].saturating_add(qd * s);
                }
                out.values[fap - 1] = state.ll[fap - 1] as f32;
            }
            d.finish(r).map_err(|e| ar(e, WHAT))?;
        }
        Ok(out)
    }
}

impl<B: AsRef<[u8]>> Iterator for Decoder<B> {
    type Item = Result<FapFrame, FbaError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_frame().transpose()
    }
}

/// Decodes a whole stream into memory.
pub fn decode(bytes: &[u8]) -> Result<Vec<FapFrame>, FbaError> {
    Decoder::new(bytes)?.collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fba::{Encoder, EncoderConfig};

    /// A stream cut anywhere is reported as cut (truncated, or ending
    /// without its end code), never as a feature it does not have.
    #[test]
    fn every_truncation_says_the_stream_ends() {
        let mut frames = Vec::new();
        for k in 0..30 {
            let mut f = FapFrame {
                time_us: k * 40_000,
                ..FapFrame::default()
            };
            f.set(3, (k * 17 % 300) as f32).unwrap();
            f.set(19, (k * 29 % 200) as f32).unwrap();
            if k % 7 == 0 {
                f.mask.set(1, true);
                f.viseme = Viseme {
                    select1: (k % 14 + 1) as u8,
                    select2: 0,
                    blend: 63,
                    def: false,
                };
            }
            frames.push(f);
        }
        let bytes = Encoder::new(EncoderConfig::default())
            .unwrap()
            .encode(&frames)
            .unwrap();
        for cut in 1..bytes.len() {
            let Ok(mut d) = Decoder::new(&bytes[..cut]) else {
                assert!(
                    cut < 4,
                    "a cut after the object start code still opens ({cut})"
                );
                continue;
            };
            let err = loop {
                match d.next_frame() {
                    Ok(Some(_)) => continue,
                    Ok(None) => panic!("a stream cut at byte {cut} decoded to its end"),
                    Err(e) => break e,
                }
            };
            assert!(
                matches!(
                    err.kind,
                    FbaErrorKind::Truncated(_) | FbaErrorKind::NoEndCode
                ),
                "cut at byte {cut} of {}: {err}",
                bytes.len()
            );
        }
    }

    /// A stream given in pieces (every cut in two, 7 bytes at a time)
    /// decodes, frame by frame up to each last group start given, to the
    /// whole stream's frames, each once: groups of frames (an intra frame
    /// every 10), a mask change, no time codes at 12.5 fps (the clock runs
    /// on across groups) and a skipped frame are crossed.
    #[test]
    fn a_stream_given_in_pieces_decodes_to_the_whole_streams_frames() {
        let mut frames = Vec::new();
        for k in 0..60i64 {
            if k == 33 {
                continue; // a skip
            }
            let mut f = FapFrame {
                time_us: k * 80_000,
                ..FapFrame::default()
            };
            f.set(3, (k * 17 % 300) as f32).unwrap();
            if k >= 25 {
                f.set(48, (k * 131 % 2000) as f32 - 1000.0).unwrap();
            }
            frames.push(f);
        }
        let config = EncoderConfig {
            fps: 12.5,
            intra_period: 10,
            time_codes: false,
            ..EncoderConfig::default()
        };
        let bytes = Encoder::new(config).unwrap().encode(&frames).unwrap();
        let whole = decode(&bytes).unwrap();
        assert_eq!(whole.len(), frames.len());
        let starts: Vec<usize> = (1..bytes.len() - 3)
            .filter(|&i| bytes[i..i + 4] == [0, 0, 1, PLANE_START])
            .collect();
        assert!(starts.len() >= 6, "groups: {starts:?}");
        let feed = |cuts: &[usize]| {
            let mut d = Decoder::new(bytes[..4].to_vec()).unwrap();
            let mut out = Vec::new();
            let mut from = 4;
            for &to in cuts.iter().chain([bytes.len()].iter()) {
                d.append(&bytes[from..to.max(from)]).unwrap();
                from = from.max(to);
                let last = starts.iter().rev().find(|&&s| s + 4 <= from).copied();
                let before = |d: &Decoder<Vec<u8>>| {
                    last.is_some_and(|s| (d.bit_position().div_ceil(8) as usize) < s)
                };
                if from == bytes.len() {
                    while let Some(f) = d.next_frame().unwrap() {
                        out.push(f);
                    }
                } else {
                    while before(&d) {
                        out.push(
                            d.next_frame()
                                .unwrap()
                                .expect("a frame before a group start"),
                        );
                    }
                }
            }
            out
        };
        let sevens: Vec<usize> = (7..bytes.len()).step_by(7).collect();
        assert_eq!(feed(&sevens), whole, "given 7 bytes at a time");
        for cut in 4..bytes.len() {
            assert_eq!(feed(&[cut]), whole, "cut at byte {cut}");
        }
    }
}
