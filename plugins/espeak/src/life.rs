//! What a talking face does besides its mouth: expressions at SSML marks
//! (FAP 2), blinks (FAPs 19-22) and small head motion (FAPs 48-50). Blinks
//! and head motion are drawn from a seeded generator, so the same seed gives
//! the same face on every run.

use fap_plugin::{Expression, FapFrame};

/// An expression asked for by an SSML mark, from its time on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExpressionCue {
    /// When the mark is reached, in microseconds from the start.
    pub time_us: i64,
    /// The expression (0 neutral, 1 joy .. 6 surprise).
    pub expression: u8,
}

/// The expression a mark named `name` asks for: one of MPEG-4's expression
/// names (`joy`, `sadness`, `anger`, `fear`, `disgust`, `surprise`, and
/// `neutral` to end one), in any case. `None` for other marks.
pub fn expression_of_mark(name: &str) -> Option<u8> {
    mpeg4_fap::expression::EXPRESSIONS
        .iter()
        .find(|e| e.name.eq_ignore_ascii_case(name.trim()))
        .map(|e| e.number)
}

/// How long an expression takes to come in (and the one before to go).
pub const EXPRESSION_RISE_US: i64 = 300_000;
/// The intensity an expression reaches, of 63: a speaking face shows an
/// expression clearly without letting it hide the visemes.
pub const EXPRESSION_INTENSITY: f32 = 0.8;

/// Blinks and head motion of one utterance, a pure function of the seed
/// and the time.
#[derive(Clone, Debug)]
pub struct Life {
    /// Blink start times in microseconds, ascending.
    blinks: Vec<i64>,
    /// Per head FAP (48 pitch, 49 yaw, 50 roll): (amplitude in AU, period
    /// in seconds, phase) of each of two slow sines.
    head: [[(f32, f32, f32); 2]; 3],
    blinking: bool,
    moving: bool,
}

/// The blink shape: closing, closed, opening (microseconds).
const BLINK_CLOSE_US: i64 = 100_000;
const BLINK_HOLD_US: i64 = 50_000;
const BLINK_OPEN_US: i64 = 150_000;
/// The longest utterance blinks are planned for (an hour).
const MAX_PLANNED_US: i64 = 3_600_000_000;

impl Life {
    /// Blinks every 2 to 6 s (people blink 10-20 times a minute) and head
    /// motion of a degree or two, both from `seed`; either can be off.
    pub fn new(seed: u64, blinking: bool, moving: bool) -> Life {
        let mut rng = SplitMix64(seed);
        let mut blinks = Vec::new();
        let mut t = 400_000 + (rng.unit() * 1_500_000.0) as i64;
        while t < MAX_PLANNED_US && blinking {
            blinks.push(t);
            t += 2_000_000 + (rng.unit() * 4_000_000.0) as i64;
        }
        // Amplitudes in AU (1e-5 rad): about 1-2 degrees in all.
        let amplitudes = [1_500.0f32, 2_500.0, 800.0];
        let mut head = [[(0.0, 1.0, 0.0); 2]; 3];
        for (axis, amp) in head.iter_mut().zip(amplitudes) {
            for (k, wave) in axis.iter_mut().enumerate() {
                let period = if k == 0 { 2.5 } else { 5.5 } + rng.unit() as f32 * 2.0;
                let phase = rng.unit() as f32 * std::f32::consts::TAU;
                *wave = (amp / (k as f32 + 1.0), period, phase);
            }
        }
        Life {
            blinks,
            head,
            blinking,
            moving,
        }
    }

    /// How closed the eyes are at `time_us`, 0..=1.
    pub fn eyelid_closure(&self, time_us: i64) -> f32 {
        if !self.blinking {
            return 0.0;
        }
        let i = self.blinks.partition_point(|&s| s <= time_us);
        let Some(&start) = i.checked_sub(1).and_then(|i| self.blinks.get(i)) else {
            return 0.0;
        };
        let dt = time_us - start;
        let x = if dt < BLINK_CLOSE_US {
            dt as f32 / BLINK_CLOSE_US as f32
        } else if dt < BLINK_CLOSE_US + BLINK_HOLD_US {
            1.0
        } else if dt < BLINK_CLOSE_US + BLINK_HOLD_US + BLINK_OPEN_US {
            1.0 - (dt - BLINK_CLOSE_US - BLINK_HOLD_US) as f32 / BLINK_OPEN_US as f32
        } else {
            0.0
        };
        // Eyelids accelerate: ease in and out.
        x * x * (3.0 - 2.0 * x)
    }

    /// Head pitch, yaw and roll (FAPs 48, 49, 50) at `time_us`, in AU.
    pub fn head(&self, time_us: i64) -> [f32; 3] {
        if !self.moving {
            return [0.0; 3];
        }
        let t = time_us as f32 * 1e-6;
        self.head.map(|waves| {
            waves
                .iter()
                .map(|&(a, p, ph)| a * (std::f32::consts::TAU * t / p + ph).sin())
                .sum()
        })
    }

    /// Adds blinks and head motion to `frame` (at its time), when on.
    pub fn apply(&self, frame: &mut FapFrame) {
        if self.blinking {
            let c = self.eyelid_closure(frame.time_us);
            for (fap, full) in [(19, 1024.0), (20, 1024.0), (21, 120.0), (22, 120.0)] {
                // Numbers 3..=68: `set` cannot fail.
                let _ = frame.set(fap, full * c);
            }
        }
        if self.moving {
            for (fap, v) in (48..=50).zip(self.head(frame.time_us)) {
                let _ = frame.set(fap, v);
            }
        }
    }
}

/// FAP 2 at `time_us` for the cues so far (ascending by time): the latest
/// cue's expression rising over [`EXPRESSION_RISE_US`] while the one before
/// it falls. `None` before the first cue.
pub fn expression_at(cues: &[ExpressionCue], time_us: i64) -> Option<Expression> {
    let n = cues.partition_point(|c| c.time_us <= time_us);
    let current = cues.get(n.checked_sub(1)?)?;
    let rise = ((time_us - current.time_us) as f32 / EXPRESSION_RISE_US as f32).clamp(0.0, 1.0);
    let level = |w: f32| (w * EXPRESSION_INTENSITY * 63.0).round() as u8;
    let previous = n
        .checked_sub(2)
        .and_then(|i| cues.get(i))
        .map_or(0, |c| c.expression);
    // The neutral face has no intensity to fade.
    let before = if previous == 0 { 0 } else { level(1.0 - rise) };
    let now = level(rise);
    let (select1, intensity1, select2, intensity2) = if now >= before {
        (current.expression, now, previous, before)
    } else {
        (previous, before, current.expression, now)
    };
    let zero_if_neutral = |s: u8, i: u8| if s == 0 { 0 } else { i };
    Some(Expression {
        select1,
        intensity1: zero_if_neutral(select1, intensity1),
        select2,
        intensity2: zero_if_neutral(select2, intensity2),
        init_face: false,
        def: false,
    })
}

/// A small, fast, seedable generator (SplitMix64): reproducible on every
/// platform, which is all blinks need.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_named_after_expressions_are_expressions() {
        assert_eq!(expression_of_mark("joy"), Some(1));
        assert_eq!(expression_of_mark("Surprise"), Some(6));
        assert_eq!(expression_of_mark("neutral"), Some(0));
        assert_eq!(expression_of_mark("chapter-2"), None);
    }

    #[test]
    fn the_same_seed_gives_the_same_life_and_another_seed_another() {
        let (a, b, c) = (
            Life::new(7, true, true),
            Life::new(7, true, true),
            Life::new(8, true, true),
        );
        assert_eq!(a.blinks, b.blinks);
        assert_ne!(a.blinks, c.blinks);
        for t in (0..10_000_000).step_by(40_000) {
            assert_eq!(a.head(t), b.head(t));
            assert_eq!(a.eyelid_closure(t), b.eyelid_closure(t));
        }
    }

    #[test]
    fn blinks_close_the_eyes_fully_and_reopen_them() {
        let life = Life::new(1, true, false);
        let start = life.blinks[0];
        assert_eq!(life.eyelid_closure(start - 1), 0.0);
        assert_eq!(life.eyelid_closure(start + BLINK_CLOSE_US + 10_000), 1.0);
        assert_eq!(life.eyelid_closure(start + 400_000), 0.0);
        let gaps: Vec<i64> = life.blinks.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().all(|g| (2_000_000..6_000_000).contains(g)));
        let off = Life::new(1, false, false);
        assert_eq!(off.eyelid_closure(start + BLINK_CLOSE_US + 10_000), 0.0);
        assert_eq!(off.head(1_234_567), [0.0; 3]);
    }

    #[test]
    fn head_motion_stays_small() {
        let life = Life::new(3, false, true);
        let max = (0..20_000_000)
            .step_by(10_000)
            .flat_map(|t| life.head(t))
            .fold(0.0f32, |m, v| m.max(v.abs()));
        // Under 0.05 rad (about 3 degrees), yet moving.
        assert!(max > 500.0 && max < 5_000.0, "{max}");
    }

    #[test]
    fn an_expression_rises_at_its_mark_and_hands_over_to_the_next() {
        let cues = [
            ExpressionCue {
                time_us: 1_000_000,
                expression: 1,
            },
            ExpressionCue {
                time_us: 2_000_000,
                expression: 2,
            },
        ];
        assert_eq!(expression_at(&cues, 999_999), None);
        let start = expression_at(&cues, 1_000_000).unwrap();
        assert_eq!(
            (start.select2, start.intensity1.max(start.intensity2)),
            (0, 0)
        );
        let full = expression_at(&cues, 1_500_000).unwrap();
        assert_eq!((full.select1, full.intensity1), (1, 50));
        let half = expression_at(&cues, 2_150_000).unwrap();
        assert_eq!(half.intensity1 + half.intensity2, 50);
        assert!(
            [half.select1, half.select2].contains(&1) && [half.select1, half.select2].contains(&2)
        );
        let after = expression_at(&cues, 2_400_000).unwrap();
        assert_eq!(
            (after.select1, after.intensity1, after.intensity2),
            (2, 50, 0)
        );
    }
}
