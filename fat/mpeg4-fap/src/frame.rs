//! One frame of Facial Animation Parameters.

use core::fmt;

use crate::fap;

/// The number of FAPs in MPEG-4 FBA: FAP 1 (viseme), FAP 2 (expression) and
/// the 66 low-level FAPs 3..=68.
pub const FAP_COUNT: usize = 68;

/// Which FAPs a frame carries. Bit `n - 1` stands for FAP `n` (1-based, as in
/// the standard). A FAP that is masked off keeps its previous value in the
/// player.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FapMask(pub u128);

impl FapMask {
    /// The mask with every FAP 1..=68 set.
    pub const ALL: FapMask = FapMask((1u128 << FAP_COUNT) - 1);

    /// Whether FAP `fap` (1..=68) is present. Out-of-range numbers are absent.
    pub fn contains(self, fap: usize) -> bool {
        (1..=FAP_COUNT).contains(&fap) && self.0 & (1u128 << (fap - 1)) != 0
    }

    /// Marks FAP `fap` (1..=68) present or absent.
    ///
    /// # Panics
    /// If `fap` is not in 1..=68: that is a programming error, not bad input.
    pub fn set(&mut self, fap: usize, present: bool) {
        assert!(
            (1..=FAP_COUNT).contains(&fap),
            "FAP number {fap} is not in 1..=68"
        );
        if present {
            self.0 |= 1u128 << (fap - 1);
        } else {
            self.0 &= !(1u128 << (fap - 1));
        }
    }

    /// The FAP numbers present, ascending.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (1..=FAP_COUNT).filter(move |&f| self.contains(f))
    }
}

/// FAP 1: a blend of two visemes, `select1 * blend/63 + select2 * (1 - blend/63)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Viseme {
    /// First viseme, 0 (neutral) ..= 14.
    pub select1: u8,
    /// Second viseme, 0 ..= 14.
    pub select2: u8,
    /// 0 ..= 63: 63 shows `select1` alone, 0 shows `select2` alone.
    pub blend: u8,
    /// The standard's `viseme_def` bit.
    pub def: bool,
}

/// FAP 2: two expressions, each at `intensity / 63`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Expression {
    /// First expression, 0 (neutral) ..= 6.
    pub select1: u8,
    /// 0 ..= 63.
    pub intensity1: u8,
    /// Second expression, 0 ..= 6.
    pub select2: u8,
    /// 0 ..= 63.
    pub intensity2: u8,
    /// The standard's `init_face` bit.
    pub init_face: bool,
    /// The standard's `expression_def` bit.
    pub def: bool,
}

/// One frame of FAPs at a presentation time.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FapFrame {
    /// Presentation time in microseconds from the start of the stream.
    pub time_us: i64,
    /// Which FAPs this frame carries.
    pub mask: FapMask,
    /// `values[n - 1]` is FAP `n` in its FAPU (counts of the unit, as in a
    /// .fap file). Entries 0 and 1 (FAP 1 and 2) are unused: see `viseme`
    /// and `expression`.
    #[cfg_attr(feature = "serde", serde(with = "values_serde"))]
    pub values: [f32; FAP_COUNT],
    /// FAP 1, meaningful when `mask.contains(1)`.
    pub viseme: Viseme,
    /// FAP 2, meaningful when `mask.contains(2)`.
    pub expression: Expression,
}

impl Default for FapFrame {
    fn default() -> Self {
        FapFrame {
            time_us: 0,
            mask: FapMask::default(),
            values: [0.0; FAP_COUNT],
            viseme: Viseme::default(),
            expression: Expression::default(),
        }
    }
}

impl FapFrame {
    /// The value of low-level FAP `fap` (3..=68) if this frame carries it.
    pub fn get(&self, fap: usize) -> Option<f32> {
        (self.mask.contains(fap) && fap >= 3).then(|| self.values[fap - 1])
    }

    /// Sets low-level FAP `fap` (3..=68) and marks it present; another
    /// number is a [`FapNumberError`] and changes nothing. (FAPs 1 and 2 are
    /// the [`Viseme`] and [`Expression`] fields.) The value is not checked
    /// here: [`FapFrame::validate`] does that.
    pub fn set(&mut self, fap: usize, value: f32) -> Result<(), FapNumberError> {
        let fap = low_level(fap)?;
        self.values[fap - 1] = value;
        self.mask.set(fap, true);
        Ok(())
    }
}

/// A number that is not a low-level FAP (3..=68) where one was asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FapNumberError(pub usize);

impl fmt::Display for FapNumberError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} is not a low-level FAP number (3..=68)", self.0)
    }
}

impl std::error::Error for FapNumberError {}

/// `fap` when it is a low-level FAP number (3..=68).
pub fn low_level(fap: usize) -> Result<usize, FapNumberError> {
    if (3..=FAP_COUNT).contains(&fap) {
        Ok(fap)
    } else {
        Err(FapNumberError(fap))
    }
}

/// How strictly [`FapFrame::validate_with`] checks low-level FAP values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RangeCheck {
    /// Values the FBA bitstream can carry at all: ±1860 quantiser steps
    /// ([`fap::FapInfo::codable_range`]), for every FAP.
    #[default]
    Codable,
    /// The default intra ranges of the standard's table
    /// ([`fap::FapInfo::default_intra_range`]). Real animations exceed these
    /// (encoders send new ranges), so this is a lint, not a rule.
    DefaultIntra,
}

/// Why a [`FapFrame`] is not a valid frame.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameError {
    /// The mask has bits set beyond FAP 68 (the whole mask is given).
    MaskBeyond68(u128),
    /// A low-level value is NaN or infinite.
    NotFinite {
        /// The FAP number.
        fap: usize,
        /// The FAP's name.
        name: &'static str,
        /// The value.
        value: f32,
    },
    /// A low-level value lies outside the range checked.
    OutOfRange {
        /// The FAP number.
        fap: usize,
        /// The FAP's name.
        name: &'static str,
        /// The value.
        value: f32,
        /// The smallest value allowed.
        min: f32,
        /// The largest value allowed.
        max: f32,
    },
    /// A viseme select is beyond 14.
    VisemeSelect {
        /// `select1` or `select2`.
        field: &'static str,
        /// The select.
        value: u8,
    },
    /// The viseme blend is beyond 63.
    VisemeBlend(u8),
    /// An expression select is beyond 6.
    ExpressionSelect {
        /// `select1` or `select2`.
        field: &'static str,
        /// The select.
        value: u8,
    },
    /// An expression intensity is beyond 63.
    ExpressionIntensity {
        /// `intensity1` or `intensity2`.
        field: &'static str,
        /// The intensity.
        value: u8,
    },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::MaskBeyond68(m) => {
                write!(f, "the FAP mask has bits set beyond FAP 68 ({m:#x})")
            }
            FrameError::NotFinite { fap, name, value } => {
                write!(
                    f,
                    "FAP {fap} ({name}) is {value}, which is not a finite number"
                )
            }
            FrameError::OutOfRange {
                fap,
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "FAP {fap} ({name}) is {value}, outside its range {min}..={max}"
            ),
            FrameError::VisemeSelect { field, value } => {
                write!(f, "viseme_{field} is {value}, but visemes are 0..=14")
            }
            FrameError::VisemeBlend(v) => write!(f, "viseme_blend is {v}, but it is 0..=63"),
            FrameError::ExpressionSelect { field, value } => {
                write!(
                    f,
                    "expression_{field} is {value}, but expressions are 0..=6"
                )
            }
            FrameError::ExpressionIntensity { field, value } => {
                write!(
                    f,
                    "expression_{field} is {value}, but intensities are 0..=63"
                )
            }
        }
    }
}

impl std::error::Error for FrameError {}

impl FapFrame {
    /// Checks the FAPs this frame carries with [`RangeCheck::Codable`].
    pub fn validate(&self) -> Result<(), FrameError> {
        self.validate_with(RangeCheck::Codable)
    }

    /// Checks the FAPs this frame carries (those not in the mask are not
    /// looked at): low-level values finite and within `check`'s range,
    /// viseme selects ≤ 14 and blend ≤ 63, expression selects ≤ 6 and
    /// intensities ≤ 63.
    pub fn validate_with(&self, check: RangeCheck) -> Result<(), FrameError> {
        if self.mask.0 & !FapMask::ALL.0 != 0 {
            return Err(FrameError::MaskBeyond68(self.mask.0));
        }
        if self.mask.contains(1) {
            let v = self.viseme;
            for (field, value) in [("select1", v.select1), ("select2", v.select2)] {
                if value > crate::viseme::MAX {
                    return Err(FrameError::VisemeSelect { field, value });
                }
            }
            if v.blend > 63 {
                return Err(FrameError::VisemeBlend(v.blend));
            }
        }
        if self.mask.contains(2) {
            let e = self.expression;
            for (field, value) in [("select1", e.select1), ("select2", e.select2)] {
                if value > crate::expression::MAX {
                    return Err(FrameError::ExpressionSelect { field, value });
                }
            }
            for (field, value) in [("intensity1", e.intensity1), ("intensity2", e.intensity2)] {
                if value > 63 {
                    return Err(FrameError::ExpressionIntensity { field, value });
                }
            }
        }
        for n in self.mask.iter().filter(|&n| n >= 3) {
            let info = &fap::FAPS[n - 1];
            let value = self.values[n - 1];
            if !value.is_finite() {
                return Err(FrameError::NotFinite {
                    fap: n,
                    name: info.name,
                    value,
                });
            }
            let (min, max) = match check {
                RangeCheck::Codable => info.codable_range(),
                RangeCheck::DefaultIntra => info.default_intra_range(),
            };
            if !(min..=max).contains(&value) {
                return Err(FrameError::OutOfRange {
                    fap: n,
                    name: info.name,
                    value,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_refuses_numbers_that_are_not_low_level_faps() {
        let mut f = FapFrame::default();
        for bad in [0, 1, 2, 69, 1000] {
            assert_eq!(f.set(bad, 1.0), Err(FapNumberError(bad)));
        }
        assert_eq!(f, FapFrame::default(), "a refused set changes nothing");
        assert_eq!(f.set(68, 1.0), Ok(()));
        assert_eq!(f.get(68), Some(1.0));
    }

    #[test]
    fn valid_frames_pass() {
        let mut f = FapFrame::default();
        f.set(3, 500.0).unwrap();
        f.set(48, -20_000.0).unwrap();
        f.mask.set(1, true);
        f.viseme = Viseme {
            select1: 14,
            select2: 0,
            blend: 63,
            def: false,
        };
        f.mask.set(2, true);
        f.expression = Expression {
            select1: 6,
            intensity1: 63,
            select2: 1,
            intensity2: 0,
            ..Expression::default()
        };
        assert_eq!(f.validate(), Ok(()));
        assert_eq!(f.validate_with(RangeCheck::DefaultIntra), Ok(()));
    }

    #[test]
    fn each_fault_is_named() {
        let mut f = FapFrame::default();
        // Real files hold small negative values of unidirectional FAPs.
        f.set(3, -7.0).unwrap();
        assert_eq!(f.validate(), Ok(()));
        f.set(3, -7441.0).unwrap();
        assert!(matches!(
            f.validate(),
            Err(FrameError::OutOfRange {
                fap: 3,
                name: "open_jaw",
                ..
            })
        ));
        f.set(3, f32::NAN).unwrap();
        assert!(matches!(
            f.validate(),
            Err(FrameError::NotFinite { fap: 3, .. })
        ));
        // Unmasked values are not looked at.
        f.mask.set(3, false);
        assert_eq!(f.validate(), Ok(()));
        f.set(4, 1300.0).unwrap();
        assert_eq!(f.validate(), Ok(()));
        assert!(matches!(
            f.validate_with(RangeCheck::DefaultIntra),
            Err(FrameError::OutOfRange { fap: 4, .. })
        ));

        let mut f = FapFrame::default();
        f.mask.set(1, true);
        f.viseme.select2 = 15;
        assert_eq!(
            f.validate(),
            Err(FrameError::VisemeSelect {
                field: "select2",
                value: 15
            })
        );
        f.viseme.select2 = 0;
        f.viseme.blend = 64;
        assert_eq!(f.validate(), Err(FrameError::VisemeBlend(64)));

        let mut f = FapFrame::default();
        f.mask.set(2, true);
        f.expression.select1 = 7;
        assert_eq!(
            f.validate(),
            Err(FrameError::ExpressionSelect {
                field: "select1",
                value: 7
            })
        );
        f.expression.select1 = 0;
        f.expression.intensity2 = 100;
        assert_eq!(
            f.validate(),
            Err(FrameError::ExpressionIntensity {
                field: "intensity2",
                value: 100
            })
        );

        let f = FapFrame {
            mask: FapMask(1 << 70),
            ..FapFrame::default()
        };
        assert!(matches!(f.validate(), Err(FrameError::MaskBeyond68(_))));
    }
}

// serde does not derive for arrays longer than 32.
#[cfg(feature = "serde")]
mod values_serde {
    use super::FAP_COUNT;
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &[f32; FAP_COUNT], s: S) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; FAP_COUNT], D::Error> {
        let v = Vec::<f32>::deserialize(d)?;
        let n = v.len();
        v.try_into()
            .map_err(|_| D::Error::custom(format!("expected {FAP_COUNT} FAP values, found {n}")))
    }
}
