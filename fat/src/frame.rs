//! One frame of Facial Animation Parameters.

use serde::{Deserialize, Serialize};

/// The number of FAPs in MPEG-4 FBA: FAP 1 (viseme), FAP 2 (expression) and
/// the 66 low-level FAPs 3..=68.
pub const FAP_COUNT: usize = 68;

/// Which FAPs a frame carries. Bit `n - 1` stands for FAP `n` (1-based, as in
/// the standard). A FAP that is masked off keeps its previous value in the
/// player.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
        assert!((1..=FAP_COUNT).contains(&fap), "FAP number {fap} is not in 1..=68");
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FapFrame {
    /// Presentation time in microseconds from the start of the stream.
    pub time_us: i64,
    /// Which FAPs this frame carries.
    pub mask: FapMask,
    /// `values[n - 1]` is FAP `n` in its FAPU (counts of the unit, as in a
    /// .fap file). Entries 0 and 1 (FAP 1 and 2) are unused: see `viseme`
    /// and `expression`.
    #[serde(with = "values_serde")]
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

    /// Sets low-level FAP `fap` (3..=68) and marks it present.
    ///
    /// # Panics
    /// If `fap` is not in 3..=68.
    pub fn set(&mut self, fap: usize, value: f32) {
        assert!((3..=FAP_COUNT).contains(&fap), "low-level FAP number {fap} is not in 3..=68");
        self.values[fap - 1] = value;
        self.mask.set(fap, true);
    }
}

// serde does not derive for arrays longer than 32.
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
