//! Coarticulation: from timed viseme segments to a weight per viseme class
//! at any instant, and from those weights to FAP 1 and to low-level FAPs.
//!
//! The dominance model is Cohen & Massaro's (1993, "Modeling
//! coarticulation in synthetic visual speech", after Löfqvist 1990;
//! `content-sources.md` §1.5): every segment `s` has a peak dominance `α`,
//! an anticipatory rate `θ←` and a carry-over rate `θ→`, and
//!
//! ```text
//! D_s(t) = α · exp(−θ · τ^c)        τ = distance from t to the segment
//! W_v(t) = Σ_{s shows v} D_s(t) / Σ_s D_s(t)
//! ```
//!
//! Two changes make it a streaming model with exact lookahead, both
//! documented on [`DominanceModel`]: `τ` is measured to the segment's
//! *core* (the segment less [`DominanceModel::ramp_us`] at each end, its
//! centre for a short segment) so a long phoneme holds its target, and the
//! dominance is shifted down to reach zero at `τ = window` (continuous, with
//! compact support), so a frame needs only the segments within
//! [`DominanceModel::window_us`] of it.
//!
//! The per-parameter targets `T_sp` of the paper are per viseme class here
//! (§1.5: "per-viseme parameters suffice"), so the low-level FAP tracks are
//! `F_p(t) = Σ_v W_v(t) · T_vp` ([`LOW_LEVEL_TARGETS`]).

use mpeg4_fap::Viseme;

use crate::viseme::VisemeClass;

/// A weight per viseme class (index = viseme number, 0 = silence), summing
/// to 1.
pub type VisemeWeights = [f32; 15];

/// The dominance parameters of one viseme class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dominance {
    /// Peak dominance `α` (> 0): how strongly the segment imposes its target.
    pub alpha: f32,
    /// Anticipatory rate `θ←`, per second (> 0): how early the segment's
    /// shape shows before it (smaller = earlier).
    pub anticipation: f32,
    /// Carry-over rate `θ→`, per second (> 0): how long it lingers after.
    pub carryover: f32,
}

const fn dom(alpha: f32, anticipation: f32, carryover: f32) -> Dominance {
    Dominance {
        alpha,
        anticipation,
        carryover,
    }
}

/// The default dominance of each class, index = viseme number.
///
/// Chosen (a proposal, not fitted to data) from the model's qualitative findings (§1.5:
/// "α high for /p b m f v/ lip closure, low for /h/ and /k/"; Löfqvist's
/// gestures: lip rounding anticipates over several consonants, so the
/// rounded classes have the slowest anticipatory rates):
/// - silence: α 0.5, θ← 20, θ→ 12: pauses take the mouth to neutral
///   gently after speech; the anticipation is faster (it was 12) so that a
///   weak consonant before a pause still shows on time (the final /n/ of
///   the corpus sentence became dominant 59 ms after its onset with 12,
///   27 ms with 20: `tests/onsets.rs`);
/// - PP, FF (bilabial, labiodental closure): α 1.0 / 0.95, θ 40/40 and
///   35/35: strong and narrow, so the lips close even between open vowels;
/// - TH, SS: α 0.7 / 0.6, θ 30/30: the teeth are visible, moderately strong;
/// - DD, NN, KK (tongue articulations the lips barely show): α 0.45 / 0.4 /
///   0.3, θ 30/30: the neighbouring vowels show through;
/// - CH, RR (rounded, protruded consonants): α 0.85 / 0.6, θ 20/30:
///   protrusion anticipates;
/// - AA, E, I (open and spread vowels): α 0.8 / 0.7 / 0.7, θ 20-22;
/// - O, U (rounded vowels): α 0.8 / 0.9, θ← 15 / 12, θ→ 20: rounding
///   starts early.
pub const DEFAULT_DOMINANCE: [Dominance; 15] = [
    dom(0.5, 20.0, 12.0),
    dom(1.0, 40.0, 40.0),
    dom(0.95, 35.0, 35.0),
    dom(0.7, 30.0, 30.0),
    dom(0.45, 30.0, 30.0),
    dom(0.3, 30.0, 30.0),
    dom(0.85, 20.0, 30.0),
    dom(0.6, 30.0, 30.0),
    dom(0.4, 30.0, 30.0),
    dom(0.6, 20.0, 30.0),
    dom(0.8, 20.0, 20.0),
    dom(0.7, 22.0, 22.0),
    dom(0.7, 22.0, 22.0),
    dom(0.8, 15.0, 20.0),
    dom(0.9, 12.0, 20.0),
];

/// The dominance of a transparent phoneme (h, the glottal stop): so weak
/// that its neighbours' shapes show through, yet never zero, so an isolated
/// /h/ still has a defined (neutral) face.
pub const TRANSPARENT_DOMINANCE: Dominance = dom(0.02, 30.0, 30.0);

/// The parameters of the dominance model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DominanceModel {
    /// Per class, index = viseme number ([`DEFAULT_DOMINANCE`]).
    pub classes: [Dominance; 15],
    /// For transparent phonemes ([`TRANSPARENT_DOMINANCE`]).
    pub transparent: Dominance,
    /// The shape exponent `c` (the paper uses 1).
    pub shape: f32,
    /// The support of every dominance function: a segment affects the
    /// frames within this distance of its core and no others (§1.5: "a
    /// window of about ±300 ms"). It is the source's lookahead.
    pub window_us: i64,
    /// How much of each end of a segment is transition rather than core
    /// (at most half the segment). Must be below half of `window_us`.
    pub ramp_us: i64,
}

impl Default for DominanceModel {
    fn default() -> Self {
        DominanceModel {
            classes: DEFAULT_DOMINANCE,
            transparent: TRANSPARENT_DOMINANCE,
            shape: 1.0,
            window_us: 300_000,
            ramp_us: 40_000,
        }
    }
}

impl DominanceModel {
    /// Why these parameters cannot be used, if they cannot.
    pub fn check(&self) -> Result<(), String> {
        let good = |d: &Dominance| {
            d.alpha.is_finite()
                && d.alpha > 0.0
                && d.anticipation.is_finite()
                && d.anticipation > 0.0
                && d.carryover.is_finite()
                && d.carryover > 0.0
        };
        if let Some(i) = self.classes.iter().position(|d| !good(d)) {
            return Err(format!(
                "dominance of viseme {i}: alpha and both rates must be finite and positive"
            ));
        }
        if !good(&self.transparent) {
            return Err(
                "transparent dominance: alpha and both rates must be finite and positive".into(),
            );
        }
        if !(self.shape.is_finite() && self.shape > 0.0) {
            return Err("the shape exponent must be finite and positive".into());
        }
        if !(self.window_us > 0 && self.window_us <= 10_000_000) {
            return Err("window_us must be in 1..=10,000,000".into());
        }
        // Below half the window: a segment's ramps (and the bilabial
        // closure over them) then stay inside the window it is kept for.
        if !(0..=self.window_us / 2 - 1).contains(&self.ramp_us) {
            return Err("ramp_us must be at least 0 and below half of window_us".into());
        }
        Ok(())
    }
}

/// One timed viseme segment (part of a phoneme: a diphthong gives two).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Segment {
    pub start_us: i64,
    pub end_us: i64,
    pub class: VisemeClass,
    pub transparent: bool,
}

impl Segment {
    /// The core, in µs: the segment less the ramps (its centre when short).
    pub fn core(&self, ramp_us: i64) -> (i64, i64) {
        let r = ramp_us.min((self.end_us - self.start_us) / 2);
        (self.start_us + r, self.end_us - r)
    }
}

/// The shifted dominance at distance `tau` (seconds) with rate `theta`.
fn shaped(alpha: f32, theta: f32, tau: f64, window: f64, shape: f32) -> f64 {
    if tau >= window {
        return 0.0;
    }
    let c = f64::from(shape);
    let th = f64::from(theta);
    let edge = (-th * window.powf(c)).exp();
    let d = (-th * tau.powf(c)).exp();
    f64::from(alpha) * ((d - edge) / (1.0 - edge)).max(0.0)
}

/// How much a bilabial segment forces closure at `t_us`: 1 over its core,
/// falling as a raised cosine to 0 at `ramp_us` beyond each end.
pub(crate) fn closure(s: &Segment, ramp_us: i64, t_us: i64) -> f32 {
    let (c0, c1) = s.core(ramp_us);
    let (dist, span) = if t_us < c0 {
        (c0 - t_us, c0 - s.start_us + ramp_us)
    } else if t_us > c1 {
        (t_us - c1, s.end_us - c1 + ramp_us)
    } else {
        return 1.0;
    };
    if span <= 0 || dist >= span {
        return 0.0;
    }
    let x = dist as f64 / span as f64;
    (0.5 + 0.5 * (std::f64::consts::PI * x).cos()) as f32
}

/// Cohen-Massaro weights at `t_us` over `segments` (those not in reach add
/// nothing). All zero dominance (no segment in reach) is silence.
pub(crate) fn dominance_weights<'a>(
    model: &DominanceModel,
    segments: impl IntoIterator<Item = &'a Segment>,
    t_us: i64,
) -> VisemeWeights {
    let window = model.window_us as f64 / 1e6;
    let mut acc = [0f64; 15];
    for s in segments {
        let (c0, c1) = s.core(model.ramp_us);
        let d = if s.transparent {
            model.transparent
        } else {
            model.classes[usize::from(s.class.number())]
        };
        let (tau_us, theta) = if t_us < c0 {
            (c0 - t_us, d.anticipation)
        } else if t_us > c1 {
            (t_us - c1, d.carryover)
        } else {
            (0, d.anticipation)
        };
        acc[usize::from(s.class.number())] +=
            shaped(d.alpha, theta, tau_us as f64 / 1e6, window, model.shape);
    }
    normalise(acc)
}

fn normalise(acc: [f64; 15]) -> VisemeWeights {
    let total: f64 = acc.iter().sum();
    let mut w = [0f32; 15];
    if total > 0.0 {
        for (o, a) in w.iter_mut().zip(acc) {
            *o = (a / total) as f32;
        }
    } else {
        w[0] = 1.0;
    }
    w
}

/// Plain keyframe blending, to compare with the dominance model: each
/// non-transparent segment holds its viseme over its core; between cores
/// the weight moves linearly from one to the next. `keys` are (time, class)
/// in time order.
pub(crate) fn keyframe_weights(keys: &[(i64, VisemeClass)], t_us: i64) -> VisemeWeights {
    let mut w = [0f32; 15];
    let after = keys.partition_point(|&(k, _)| k <= t_us);
    match (after.checked_sub(1).map(|i| keys[i]), keys.get(after)) {
        (Some((k0, c0)), Some(&(k1, c1))) => {
            let a = ((t_us - k0) as f64 / (k1 - k0).max(1) as f64) as f32;
            w[usize::from(c0.number())] += 1.0 - a;
            w[usize::from(c1.number())] += a;
        }
        (Some((_, c)), None) | (None, Some(&(_, c))) => w[usize::from(c.number())] = 1.0,
        (None, None) => w[0] = 1.0,
    }
    w
}

/// FAP 1 for `weights`: the two strongest visemes, blended.
///
/// The standard carries two visemes, so a mixture of three or more is
/// projected: with the weights sorted `w1 ≥ w2 ≥ w3 ≥ ...`, the face shows
/// `v1` and `v2` in the ratio `(w1 − w3) : (w2 − w3)`. Subtracting the
/// third weight makes the projection continuous where the ranking changes
/// (when `v3` overtakes `v2` both have weight `w3`, so `v2`'s share is
/// already zero). It cannot be continuous where three visemes have equal
/// weight: no continuous map from three-way mixtures onto two-viseme blends
/// keeps the two-viseme blends unchanged (the triangle does not retract onto
/// its boundary), so there the face may switch within one frame. The
/// low-level output ([`low_level_values`]) has no such limit.
pub fn fap1_of(weights: &VisemeWeights) -> Viseme {
    let mut order: [usize; 15] = core::array::from_fn(|i| i);
    // Stable: equal weights keep the lower viseme number first.
    order.sort_by(|&a, &b| weights[b].total_cmp(&weights[a]));
    let (v1, v2, v3) = (order[0], order[1], order[2]);
    let (a, b) = (
        (weights[v1] - weights[v3]).max(0.0),
        (weights[v2] - weights[v3]).max(0.0),
    );
    let blend = if a + b > 0.0 { a / (a + b) } else { 1.0 };
    Viseme {
        select1: v1 as u8,
        select2: v2 as u8,
        blend: (blend * 63.0).round().clamp(0.0, 63.0) as u8,
        def: false,
    }
}

/// What a FAP 1 value shows, as weights per viseme (`select1` at
/// `blend / 63`, `select2` at the rest; the same viseme twice adds up).
pub fn shown_weights(viseme: &Viseme) -> VisemeWeights {
    let mut w = [0f32; 15];
    let b = f32::from(viseme.blend.min(63)) / 63.0;
    w[usize::from(viseme.select1.min(14))] += b;
    w[usize::from(viseme.select2.min(14))] += 1.0 - b;
    w
}

/// The low-level FAPs the lip-sync output drives when asked to
/// ([`crate::LipSyncOptions::low_level`]): the jaw (3), the inner lip
/// midpoints (4, 5), corners (6, 7, 12, 13), lip protrusion (16, 17) and the
/// outer lip (51-54, 59, 60).
pub const LOW_LEVEL_FAPS: [usize; 15] = [3, 4, 5, 6, 7, 12, 13, 16, 17, 51, 52, 53, 54, 59, 60];

/// The low-level targets of each class (FAP number, value in FAPU counts),
/// index = viseme number; FAPs not listed are 0 (neutral). A proposal: the
/// values are those of `facekit-demo`'s `VISEME_FAPS` (the project's own
/// viseme shapes, written from the standard's viseme descriptions),
/// restricted to [`LOW_LEVEL_FAPS`]: tongue FAPs are left out because
/// coarticulated tongue motion is not what these tables model.
#[rustfmt::skip]
pub const LOW_LEVEL_TARGETS: [&[(usize, f32)]; 15] = [
    // 0 silence: neutral.
    &[],
    // 1 PP: lips pressed together.
    &[(4, 40.0), (5, 100.0), (51, 30.0), (52, 90.0)],
    // 2 FF: lower lip under the upper teeth.
    &[(3, 150.0), (5, 140.0), (16, -150.0), (52, 100.0), (4, -60.0), (51, -80.0)],
    // 3 TH.
    &[(3, 200.0), (4, -40.0), (51, -40.0)],
    // 4 DD.
    &[(3, 220.0), (5, -40.0), (52, -40.0), (6, 20.0), (7, 20.0)],
    // 5 kk.
    &[(3, 280.0), (6, 30.0), (7, 30.0)],
    // 6 CH: rounded, pushed forward.
    &[(3, 150.0), (16, 250.0), (17, 250.0), (6, -100.0), (7, -100.0), (53, -100.0), (54, -100.0),
      (4, -80.0), (51, -80.0), (5, -60.0), (52, -60.0)],
    // 7 SS: teeth nearly closed, lips spread.
    &[(3, 80.0), (6, 100.0), (7, 100.0), (53, 100.0), (54, 100.0), (4, -80.0), (51, -80.0),
      (5, -80.0), (52, -80.0)],
    // 8 nn.
    &[(3, 200.0), (6, 40.0), (7, 40.0)],
    // 9 RR: slightly rounded.
    &[(3, 180.0), (16, 120.0), (17, 120.0), (6, -60.0), (7, -60.0), (53, -60.0), (54, -60.0)],
    // 10 aa: jaw wide open.
    &[(3, 650.0), (4, -60.0), (51, -60.0), (6, 40.0), (7, 40.0), (53, 40.0), (54, 40.0),
      (5, -80.0), (52, -80.0)],
    // 11 E: open, spread.
    &[(3, 380.0), (6, 120.0), (7, 120.0), (53, 120.0), (54, 120.0), (4, -60.0), (51, -60.0)],
    // 12 I: a little open, spread wide.
    &[(3, 230.0), (6, 180.0), (7, 180.0), (53, 180.0), (54, 180.0), (12, 40.0), (13, 40.0),
      (59, 40.0), (60, 40.0)],
    // 13 O: open, rounded.
    &[(3, 500.0), (6, -160.0), (7, -160.0), (53, -160.0), (54, -160.0), (16, 120.0), (17, 120.0)],
    // 14 U: rounded and protruded.
    &[(3, 250.0), (6, -260.0), (7, -260.0), (53, -260.0), (54, -260.0), (16, 300.0), (17, 300.0),
      (4, -60.0), (51, -60.0), (5, -60.0), (52, -60.0)],
];

/// The low-level FAP values for `weights`, in the order of
/// [`LOW_LEVEL_FAPS`]: `Σ_v W_v · T_v`.
pub fn low_level_values(weights: &VisemeWeights) -> [f32; 15] {
    let mut out = [0f32; 15];
    for (v, targets) in LOW_LEVEL_TARGETS.iter().enumerate() {
        let w = weights[v];
        if w == 0.0 {
            continue;
        }
        for &(fap, value) in *targets {
            if let Some(i) = LOW_LEVEL_FAPS.iter().position(|&f| f == fap) {
                out[i] += w * value;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_use_only_the_listed_faps() {
        for t in LOW_LEVEL_TARGETS {
            for (fap, _) in t {
                assert!(LOW_LEVEL_FAPS.contains(fap), "{fap}");
            }
        }
    }

    #[test]
    fn projection_keeps_two_viseme_blends_and_is_continuous_at_rank_swaps() {
        let mut w = [0f32; 15];
        w[10] = 0.75;
        w[1] = 0.25;
        let v = fap1_of(&w);
        assert_eq!((v.select1, v.select2), (10, 1));
        assert_eq!(v.blend, 47); // 0.75 * 63 = 47.25
        // v3 equal to v2: v2's share is zero, whichever is second.
        let mut w = [0f32; 15];
        w[10] = 0.5;
        w[1] = 0.25;
        w[4] = 0.25;
        assert_eq!(shown_weights(&fap1_of(&w))[10], 1.0);
    }

    #[test]
    fn dominance_is_zero_at_the_window_and_peak_at_the_core() {
        assert_eq!(shaped(0.8, 20.0, 0.3, 0.3, 1.0), 0.0);
        assert!((shaped(0.8, 20.0, 0.0, 0.3, 1.0) - 0.8).abs() < 1e-6);
        assert!(shaped(0.8, 20.0, 0.299, 0.3, 1.0) < 1e-3);
    }
}
