//! The built-in FAP sequence as a [`FapSource`].
//!
//! Every frame is a pure function of its number, so the source seeks
//! exactly and a test can ask for any frame without playing up to it.

use std::f32::consts::PI;

use fap_source::{FapSource, Pull, SourceError, StreamInfo};
use fat::{Expression, FapFrame, Viseme};

use crate::SEQUENCE_FPS;
use crate::maths::smoothstep;

/// Blinks of the demo sequence: when each starts closing (s) and how long it
/// stays closed (s).
/// The slow one comes in sadness (which lowers the lids a little), not in
/// surprise, which raises them and would keep the eye from closing.
const BLINKS: [(f32, f32); 3] = [(1.28, 0.0), (3.18, 0.0), (4.2, 0.3)];

/// A built-in FAP stream for the demo face: speech-like visemes, expressions
/// fading in and out, blinks, gaze shifts and head motion.
///
/// Every frame carries FAP 1, FAP 2, the eyelids (19-22), the eyeballs
/// (23-26) and the head (48-50). It is a pure function of the frame number,
/// so seeking is exact.
#[derive(Clone, Debug)]
pub struct DemoSequence {
    /// The number of the frame the next `pull` returns.
    pub(crate) next: u32,
    /// The length in frames; `pull` ends there, and `seek` stops there.
    pub(crate) frames: u32,
}

/// "Hello, facekit plays faces": the viseme of each phoneme, with its length in frames.
#[rustfmt::skip]
const SPEECH: [(u8, u32); 24] = [
    (0, 8), (10, 3), (11, 3), (8, 3), (13, 4), (0, 4), (2, 3), (10, 4), (7, 3), (11, 3),
    (5, 3), (12, 3), (4, 3), (0, 5), (1, 3), (8, 3), (11, 4), (12, 3), (7, 3), (0, 4),
    (2, 3), (11, 3), (7, 3), (14, 5),
];

impl DemoSequence {
    /// The frame with number `index` (at 25 fps).
    pub fn frame(index: u32) -> FapFrame {
        let t = index as f32 / SEQUENCE_FPS as f32;
        let mut f = FapFrame {
            time_us: i64::from(index) * 1_000_000 / i64::from(SEQUENCE_FPS),
            ..FapFrame::default()
        };
        // Speech: the current and the previous viseme, cross-fading over
        // two frames; twice through the phrase, from 0.4 s on.
        let total: u32 = SPEECH.iter().map(|s| s.1).sum();
        let start = 10u32;
        let (cur, prev, into) = if index < start {
            (0, 0, 0)
        } else {
            let mut k = (index - start) % total;
            let mut i = 0;
            while k >= SPEECH[i].1 {
                k -= SPEECH[i].1;
                i += 1;
            }
            (
                SPEECH[i].0,
                SPEECH[(i + SPEECH.len() - 1) % SPEECH.len()].0,
                k,
            )
        };
        let blend = ((into + 1) as f32 / 2.0).min(1.0);
        f.viseme = Viseme {
            select1: cur,
            select2: prev,
            blend: (blend * 63.0).round() as u8,
            def: false,
        };
        f.mask.set(1, true);
        // Expressions: joy, then surprise, then sadness, each fading in and out.
        let env =
            |t0: f32, t1: f32| smoothstep(t0, t0 + 0.5, t) * (1.0 - smoothstep(t1 - 0.5, t1, t));
        let phases = [(1u8, 0.3f32, 2.4f32), (6, 2.2, 3.9), (2, 3.7, 5.9)];
        let mut active: Vec<(u8, f32)> = phases
            .iter()
            .map(|&(e, a, b)| (e, env(a, b)))
            .filter(|&(_, w)| w > 0.0)
            .collect();
        active.sort_by(|a, b| b.1.total_cmp(&a.1));
        let first = active.first().copied().unwrap_or((0, 0.0));
        let second = active.get(1).copied().unwrap_or((0, 0.0));
        f.expression = Expression {
            select1: first.0,
            intensity1: (first.1 * 63.0).round() as u8,
            select2: second.0,
            intensity2: (second.1 * 63.0).round() as u8,
            init_face: false,
            def: false,
        };
        f.mask.set(2, true);
        // Blinks: the upper lids close fully, the lower ones a little.
        // Each closes in 0.12 s, holds, and opens in 0.12 s; the last one is
        // a slow blink held long enough (0.3 s) that sixteen frames spread
        // evenly over the sequence (a contact sheet's) catch it closed.
        let blink = BLINKS
            .iter()
            .map(|&(start, hold)| {
                let closing = (t - start) / 0.12;
                let opening = 1.0 - (t - start - 0.12 - hold) / 0.12;
                closing.min(opening).clamp(0.0, 1.0)
            })
            .fold(0.0, f32::max);
        let close = 1.0 - (1.0 - blink).powi(2);
        f.set(19, 1024.0 * close)
            .expect("the sequence sets low-level FAPs");
        f.set(20, 1024.0 * close)
            .expect("the sequence sets low-level FAPs");
        f.set(21, 120.0 * close)
            .expect("the sequence sets low-level FAPs");
        f.set(22, 120.0 * close)
            .expect("the sequence sets low-level FAPs");
        // Gaze: glances left, then right, then back.
        let yaw = 9000.0
            * (smoothstep(1.0, 1.2, t) - 2.0 * smoothstep(2.6, 2.8, t) + smoothstep(4.2, 4.4, t));
        let pitch = 4000.0 * (smoothstep(3.0, 3.2, t) - smoothstep(4.6, 4.8, t));
        for (fap, v) in [(23, yaw), (24, yaw), (25, pitch), (26, pitch)] {
            f.set(fap, v).expect("the sequence sets low-level FAPs");
        }
        // Head: a slow nod, turn and tilt.
        f.set(48, 6000.0 * (2.0 * PI * t / 3.0).sin())
            .expect("the sequence sets low-level FAPs");
        f.set(49, 12000.0 * (2.0 * PI * t / 6.0).sin())
            .expect("the sequence sets low-level FAPs");
        f.set(50, 4000.0 * (2.0 * PI * t / 4.0 + 1.0).sin())
            .expect("the sequence sets low-level FAPs");
        f
    }
}

impl FapSource for DemoSequence {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: SEQUENCE_FPS,
            fps_den: 1,
            duration_us: Some(i64::from(self.frames) * 1_000_000 / i64::from(SEQUENCE_FPS)),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.next >= self.frames {
            return Ok(Pull::End);
        }
        let f = DemoSequence::frame(self.next);
        self.next += 1;
        Ok(Pull::Frame(f))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let fps = i64::from(SEQUENCE_FPS);
        let index = (time_us.max(0) * fps + 999_999) / 1_000_000;
        self.next = index.min(i64::from(self.frames)) as u32;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{face, sequence};
    use fat::{FeaturePoint, FeaturePointBinding};
    use player::{Engine, FapState};

    #[test]
    fn a_contact_sheet_of_the_sequence_catches_a_blink() {
        // The CLI's sheet: sixteen frames spread evenly over the 150. An eye
        // shows closed when its upper lid (3.1) comes down to its lower lid
        // (3.3), with whatever expression is on at the time.
        let face = face();
        let engine = Engine::new(&face).expect("engine");
        let mut out = engine.new_output();
        let lid = |out: &player::DeformedFace, g, i| {
            let FeaturePointBinding::Vertex { mesh, vertex } =
                face.fdp.points[&FeaturePoint::new(g, i)]
            else {
                panic!()
            };
            out.world_positions(mesh)[vertex as usize]
        };
        let closed = (0..16u32)
            .map(|k| k * 149 / 15)
            .filter(|&i| {
                let mut state = FapState::default();
                for j in 0..=i {
                    state.apply(&DemoSequence::frame(j));
                }
                engine.evaluate(&state, &mut out);
                // Open the gap is about 0.1; closing lids may overlap.
                lid(&out, 3, 1).y - lid(&out, 3, 3).y < 0.005
            })
            .count();
        assert!(closed >= 1, "no sheet frame shows a closed eye");
    }

    #[test]
    fn the_sequence_is_valid_and_seeks_exactly() {
        let mut seq = sequence();
        let info = seq.info();
        assert_eq!((info.fps_num, info.fps_den), (25, 1));
        let mut frames = Vec::new();
        while let Pull::Frame(f) = seq.pull().expect("pull") {
            f.validate().expect("valid frame");
            frames.push(f);
        }
        assert_eq!(frames.len(), 150);
        assert!(frames.iter().any(|f| f.viseme.select1 == 10));
        assert!(frames.iter().any(|f| f.expression.intensity1 > 50));
        assert!(frames.iter().any(|f| f.values[18] > 1000.0), "a full blink");
        seq.seek(2_000_000).expect("seek");
        let Pull::Frame(f) = seq.pull().expect("pull") else {
            panic!()
        };
        assert_eq!(f, frames[50]);
    }
}
