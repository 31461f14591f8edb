//! The visual classes phonemes map to: silence or one of the 14 MPEG-4
//! visemes (FAP 1 `viseme_select`, ISO/IEC 14496-2; `mpeg4_fap::viseme`).

use core::fmt;

/// Silence (the neutral face, viseme 0) or one of the 14 MPEG-4 visemes.
///
/// The discriminant is the viseme number FAP 1 carries; the names are the
/// visage / Oculus ones (`viseme_PP` ...), in the same order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum VisemeClass {
    /// 0: no articulation, the neutral (closed, relaxed) mouth.
    Silence = 0,
    /// 1: p, b, m (lips pressed together).
    Pp = 1,
    /// 2: f, v (lower lip under the upper teeth).
    Ff = 2,
    /// 3: θ, ð (tongue between the teeth).
    Th = 3,
    /// 4: t, d (tongue tip at the teeth ridge).
    Dd = 4,
    /// 5: k, g (tongue body raised).
    Kk = 5,
    /// 6: tʃ, dʒ, ʃ (lips rounded and pushed forward).
    Ch = 6,
    /// 7: s, z (teeth nearly closed, lips spread).
    Ss = 7,
    /// 8: n, l.
    Nn = 8,
    /// 9: r.
    Rr = 9,
    /// 10: ɑː (car): jaw wide open.
    Aa = 10,
    /// 11: e (bed).
    E = 11,
    /// 12: ɪ (tip).
    I = 12,
    /// 13: ɒ (top): jaw open, lips rounded.
    O = 13,
    /// 14: ʊ (book): lips rounded.
    U = 14,
}

impl VisemeClass {
    /// Every class, `ALL[n]` is viseme number `n`.
    pub const ALL: [VisemeClass; 15] = [
        VisemeClass::Silence,
        VisemeClass::Pp,
        VisemeClass::Ff,
        VisemeClass::Th,
        VisemeClass::Dd,
        VisemeClass::Kk,
        VisemeClass::Ch,
        VisemeClass::Ss,
        VisemeClass::Nn,
        VisemeClass::Rr,
        VisemeClass::Aa,
        VisemeClass::E,
        VisemeClass::I,
        VisemeClass::O,
        VisemeClass::U,
    ];

    /// The viseme number FAP 1 carries (0 for silence).
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The class of viseme number `n` (0..=14).
    pub fn from_number(n: u8) -> Option<VisemeClass> {
        VisemeClass::ALL.get(usize::from(n)).copied()
    }

    /// The name `mpeg4_fap::viseme::VISEMES` gives it (`viseme_sil`, `viseme_PP` ...).
    pub fn name(self) -> &'static str {
        mpeg4_fap::viseme::VISEMES[usize::from(self.number())].name
    }

    /// Whether the class is a vowel (visemes 10-14): vowels take a larger
    /// share of a word's time when phonemes are spread over it.
    pub fn is_vowel(self) -> bool {
        self.number() >= 10
    }
}

impl fmt::Display for VisemeClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What one phoneme shows, as the tables give it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Articulation {
    /// One viseme, or a sequence for a diphthong or an r-coloured vowel
    /// (`aɪ` is `[Aa, I]`): the first takes [`DIPHTHONG_SPLIT`] of the
    /// phoneme's time, the rest share the remainder equally.
    Visemes(&'static [VisemeClass]),
    /// No visible articulation of its own (h, the glottal stop): the
    /// neighbours' visemes show through. It is a segment of very low
    /// dominance whose target is the neutral face.
    Transparent,
}

/// The share of a diphthong's time its first viseme takes (Rhubarb splits
/// diphthongs 60/40: content-sources.md §1.4).
pub const DIPHTHONG_SPLIT: f64 = 0.6;

impl Articulation {
    /// The viseme shown alone: the first of a sequence, silence for a
    /// transparent phoneme.
    pub fn main(self) -> VisemeClass {
        match self {
            Articulation::Visemes(v) => v.first().copied().unwrap_or(VisemeClass::Silence),
            Articulation::Transparent => VisemeClass::Silence,
        }
    }
}
