//! The compact sequence: FAP frames as little-endian binary, which is how a
//! `.fap` text file reaches the page's core wasm.
//!
//! The core wasm carries no `.fap` text reader (its number parsing, its
//! messages and the reader are about 5 KB of the gzipped core), so the page
//! hands a `.fap` file to `facekit-fap.wasm` (feature `fap-module`), which it
//! loads only then, and that module hands the frames over in this form; the
//! core reads it with a bounds check on every count and field. FBA
//! bitstreams the core decodes itself (live streams arrive as FBA).
//!
//! Layout (`u32`/`i64`/`f32` little-endian):
//! ```text
//! "FKS1"
//! fps_num u32, fps_den u32, duration: u8 (0 none, 1: i64 microseconds)
//! frames: u32, each: time_us i64, mask 16 bytes (u128, bit f-1 for FAP f),
//!     one f32 per FAP in the mask in ascending order,
//!     viseme: select1 u8, select2 u8, blend u8, def u8,
//!     expression: select1 u8, intensity1 u8, select2 u8, intensity2 u8,
//!     init_face u8, def u8
//! ```

use crate::MAX_SEQUENCE_FRAMES;
use fap_source::StreamInfo;
use fat::FapFrame;
use fat::frame::{Expression, FapMask, Viseme};

/// The first four bytes of a compact sequence.
pub const MAGIC: &[u8; 4] = b"FKS1";

/// The fewest bytes a frame takes: time, mask, viseme and expression.
const MIN_FRAME_BYTES: usize = 8 + 16 + 4 + 6;

/// The compact sequence of `frames`, played at `info`'s rate.
pub fn write(info: &StreamInfo, frames: &[FapFrame]) -> Vec<u8> {
    let mut b = Vec::with_capacity(17 + frames.len() * (MIN_FRAME_BYTES + 16));
    b.extend(MAGIC);
    b.extend(info.fps_num.to_le_bytes());
    b.extend(info.fps_den.to_le_bytes());
    match info.duration_us {
        Some(d) => {
            b.push(1);
            b.extend(d.to_le_bytes());
        }
        None => b.push(0),
    }
    b.extend((frames.len() as u32).to_le_bytes());
    for f in frames {
        b.extend(f.time_us.to_le_bytes());
        b.extend(f.mask.0.to_le_bytes());
        for fap in f.mask.iter() {
            b.extend(f.values[fap - 1].to_le_bytes());
        }
        let v = &f.viseme;
        b.extend([v.select1, v.select2, v.blend, u8::from(v.def)]);
        let e = &f.expression;
        b.extend([
            e.select1,
            e.intensity1,
            e.select2,
            e.intensity2,
            u8::from(e.init_face),
            u8::from(e.def),
        ]);
    }
    b
}

/// Why a compact sequence could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SequenceError {
    /// The bytes do not start with [`MAGIC`].
    #[error("stream.fks: not a compact sequence (expected \"FKS1\" at byte 0)")]
    Magic,
    /// The bytes end inside a field.
    #[error("stream.fks: the data ends at byte {at}, inside {what}")]
    Truncated {
        /// Where the field starts.
        at: usize,
        /// Which field.
        what: &'static str,
    },
    /// A field holds a value it may not.
    #[error("stream.fks: byte {at}: {what}")]
    Invalid {
        /// Where the field starts.
        at: usize,
        /// What was expected.
        what: &'static str,
    },
    /// More frames than [`MAX_SEQUENCE_FRAMES`].
    #[error("stream.fks: more than {MAX_SEQUENCE_FRAMES} frames")]
    TooLong,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], SequenceError> {
        let s = self
            .bytes
            .get(self.at..)
            .and_then(|r| r.first_chunk::<N>())
            .ok_or(SequenceError::Truncated { at: self.at, what })?;
        self.at += N;
        Ok(*s)
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, SequenceError> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }

    fn invalid(&self, at: usize, what: &'static str) -> SequenceError {
        SequenceError::Invalid { at, what }
    }
}

/// The stream's rate and duration and its frames, from a compact sequence.
/// Every count is bounded by the bytes left (a hostile count allocates
/// nothing it cannot fill), FAP values are finite, viseme and expression
/// numbers and intensities in the standard's ranges.
pub fn read(bytes: &[u8]) -> Result<(StreamInfo, Vec<FapFrame>), SequenceError> {
    if !bytes.starts_with(MAGIC) {
        return Err(SequenceError::Magic);
    }
    let mut r = Reader { bytes, at: 4 };
    let at = r.at;
    let fps_num = r.u32("the frame rate")?;
    let fps_den = r.u32("the frame rate")?;
    if fps_num == 0 || fps_den == 0 {
        return Err(r.invalid(at, "expected a frame rate above 0"));
    }
    let duration_us = match r.take::<1>("the duration")?[0] {
        0 => None,
        1 => Some(i64::from_le_bytes(r.take("the duration")?)),
        _ => return Err(r.invalid(r.at - 1, "expected a duration flag 0 or 1")),
    };
    let at = r.at;
    let n = r.u32("the frame count")? as usize;
    if n > MAX_SEQUENCE_FRAMES {
        return Err(SequenceError::TooLong);
    }
    if n.saturating_mul(MIN_FRAME_BYTES) > bytes.len() - r.at {
        return Err(SequenceError::Truncated {
            at,
            what: "the frames",
        });
    }
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        let mut f = FapFrame {
            time_us: i64::from_le_bytes(r.take("a frame's time")?),
            ..FapFrame::default()
        };
        let at = r.at;
        f.mask = FapMask(u128::from_le_bytes(r.take("a frame's mask")?));
        if f.mask.0 & !FapMask::ALL.0 != 0 {
            return Err(r.invalid(at, "expected a mask of FAPs 1..=68"));
        }
        for fap in f.mask.iter() {
            let at = r.at;
            let v = f32::from_bits(r.u32("a FAP value")?);
            if !v.is_finite() {
                return Err(r.invalid(at, "a FAP value is not finite"));
            }
            f.values[fap - 1] = v;
        }
        let at = r.at;
        let [select1, select2, blend, def] = r.take("a frame's viseme")?;
        if select1 > 14 || select2 > 14 || blend > 63 || def > 1 {
            return Err(r.invalid(
                at,
                "expected a viseme: selects 0..=14, blend 0..=63, def 0 or 1",
            ));
        }
        f.viseme = Viseme {
            select1,
            select2,
            blend,
            def: def == 1,
        };
        let at = r.at;
        let [select1, intensity1, select2, intensity2, init_face, def] =
            r.take("a frame's expression")?;
        if select1 > 6
            || select2 > 6
            || intensity1 > 63
            || intensity2 > 63
            || init_face > 1
            || def > 1
        {
            return Err(r.invalid(
                at,
                "expected an expression: selects 0..=6, intensities 0..=63, flags 0 or 1",
            ));
        }
        f.expression = Expression {
            select1,
            intensity1,
            select2,
            intensity2,
            init_face: init_face == 1,
            def: def == 1,
        };
        frames.push(f);
    }
    if r.at != bytes.len() {
        return Err(r.invalid(r.at, "expected the end of the sequence"));
    }
    Ok((
        StreamInfo {
            fps_num,
            fps_den,
            duration_us,
        },
        frames,
    ))
}
