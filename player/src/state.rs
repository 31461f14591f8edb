//! The FAP values in force at one instant, and how frames update them.

use fat::{FAP_COUNT, FapFrame, FapNumberError};

/// Visemes 0 ..= 14 (0 is neutral and has no table).
pub const VISEME_COUNT: usize = 15;
/// Expressions 0 ..= 6 (0 is neutral and has no table).
pub const EXPRESSION_COUNT: usize = 7;

/// The FAP values in force at one instant: what the engine evaluates.
///
/// A stream carries FAP 1 and FAP 2 as pairs of selects with a blend or two
/// intensities. The state keeps them resolved into one weight per viseme and
/// one intensity per expression, which is what the FATs are evaluated at and
/// what interpolates linearly between two source frames (see
/// [`FapState::lerp`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FapState {
    /// `low[n - 1]` is low-level FAP `n` (3 ..= 68) in FAPU counts. Entries 0
    /// and 1 are unused and stay 0.
    pub low: [f32; FAP_COUNT],
    /// `visemes[v]` is the weight of viseme `v` in 0 ..= 1. From a FAP 1 of
    /// `select1, select2, blend` it is `blend/63` for `select1` and
    /// `1 - blend/63` for `select2` (the two add when the selects are equal).
    /// Entry 0 (neutral) is kept but moves nothing.
    pub visemes: [f32; VISEME_COUNT],
    /// `expressions[e]` is the intensity of expression `e` in 0 ..= 1: from a
    /// FAP 2, `intensity1/63` for `select1` and `intensity2/63` for `select2`.
    pub expressions: [f32; EXPRESSION_COUNT],
}

impl Default for FapState {
    /// The neutral face: every FAP 0, no viseme, no expression.
    fn default() -> Self {
        FapState {
            low: [0.0; FAP_COUNT],
            visemes: [0.0; VISEME_COUNT],
            expressions: [0.0; EXPRESSION_COUNT],
        }
    }
}

impl FapState {
    /// Low-level FAP `fap` (3 ..= 68); `0.0` for any other number.
    pub fn fap(&self, fap: usize) -> f32 {
        if (3..=FAP_COUNT).contains(&fap) {
            self.low[fap - 1]
        } else {
            0.0
        }
    }

    /// Sets low-level FAP `fap` (3..=68); another number is a
    /// [`FapNumberError`] and changes nothing, as [`FapFrame::set`] does.
    pub fn set_fap(&mut self, fap: usize, value: f32) -> Result<(), FapNumberError> {
        let fap = fat::frame::low_level(fap)?;
        self.low[fap - 1] = value;
        Ok(())
    }

    /// Updates the state with the FAPs that `frame` carries. FAPs that are
    /// masked off keep their previous value: the state persists from frame
    /// to frame, as the standard requires.
    ///
    /// FAP 1 replaces all viseme weights, FAP 2 all expression intensities.
    /// Selects beyond the standard's range (viseme > 14, expression > 6)
    /// select nothing, and blends or intensities above 63 count as 63.
    /// Non-finite low-level values are ignored (the FAP keeps its value), so
    /// one corrupt number cannot poison every later frame.
    pub fn apply(&mut self, frame: &FapFrame) {
        for fap in frame.mask.iter() {
            if fap >= 3 {
                let v = frame.values[fap - 1];
                if v.is_finite() {
                    self.low[fap - 1] = v;
                }
            }
        }
        if frame.mask.contains(1) {
            let v = frame.viseme;
            let blend = f32::from(v.blend.min(63)) / 63.0;
            self.visemes = [0.0; VISEME_COUNT];
            add_weight(&mut self.visemes, v.select1, blend);
            add_weight(&mut self.visemes, v.select2, 1.0 - blend);
        }
        if frame.mask.contains(2) {
            let e = frame.expression;
            self.expressions = [0.0; EXPRESSION_COUNT];
            add_weight(
                &mut self.expressions,
                e.select1,
                f32::from(e.intensity1.min(63)) / 63.0,
            );
            add_weight(
                &mut self.expressions,
                e.select2,
                f32::from(e.intensity2.min(63)) / 63.0,
            );
        }
    }

    /// The state between `a` (at `t = 0`) and `b` (at `t = 1`): every
    /// low-level FAP, viseme weight and expression intensity interpolates
    /// linearly, as `a * (1 - t) + b * t`, so both ends are reproduced
    /// exactly.
    ///
    /// Interpolating the resolved weights rather than the selects means a
    /// change of viseme between two source frames cross-fades: halfway from
    /// viseme 3 alone to viseme 7 alone both weigh 0.5. With the usual linear
    /// viseme and expression FATs this is exactly the cross-fade of the two
    /// frames' high-level shapes.
    pub fn lerp(a: &FapState, b: &FapState, t: f32) -> FapState {
        let s = 1.0 - t;
        let mut out = FapState::default();
        for (o, (x, y)) in out.low.iter_mut().zip(a.low.iter().zip(&b.low)) {
            *o = x * s + y * t;
        }
        for (o, (x, y)) in out.visemes.iter_mut().zip(a.visemes.iter().zip(&b.visemes)) {
            *o = x * s + y * t;
        }
        for (o, (x, y)) in out
            .expressions
            .iter_mut()
            .zip(a.expressions.iter().zip(&b.expressions))
        {
            *o = x * s + y * t;
        }
        out
    }

    /// Whether any viseme other than neutral has a non-zero weight.
    pub fn viseme_active(&self) -> bool {
        self.visemes[1..].iter().any(|&w| w != 0.0)
    }

    /// Whether any expression other than neutral has a non-zero intensity.
    pub fn expression_active(&self) -> bool {
        self.expressions[1..].iter().any(|&w| w != 0.0)
    }
}

fn add_weight<const N: usize>(weights: &mut [f32; N], select: u8, weight: f32) {
    if let Some(w) = weights.get_mut(usize::from(select)) {
        *w += weight;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fat::{Expression, Viseme};

    #[test]
    fn viseme_blend_resolves_to_weights() {
        let mut f = FapFrame::default();
        f.mask.set(1, true);
        f.viseme = Viseme {
            select1: 3,
            select2: 7,
            blend: 21,
            def: false,
        };
        let mut s = FapState::default();
        s.apply(&f);
        assert_eq!(s.visemes[3], 21.0 / 63.0);
        assert_eq!(s.visemes[7], 1.0 - 21.0 / 63.0);
        assert!(s.viseme_active());
        assert!(!s.expression_active());
    }

    #[test]
    fn out_of_range_selects_select_nothing() {
        let mut f = FapFrame::default();
        f.mask.set(2, true);
        f.expression = Expression {
            select1: 9,
            intensity1: 63,
            select2: 2,
            intensity2: 200,
            ..Default::default()
        };
        let mut s = FapState::default();
        s.apply(&f);
        assert_eq!(s.expressions, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn lerp_reproduces_both_ends() {
        let mut a = FapState::default();
        let mut b = FapState::default();
        a.set_fap(3, 0.1).unwrap();
        b.set_fap(3, 0.7).unwrap();
        assert_eq!(FapState::lerp(&a, &b, 0.0).fap(3), 0.1);
        assert_eq!(FapState::lerp(&a, &b, 1.0).fap(3), 0.7);
    }
}
