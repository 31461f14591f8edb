//! The 14 visemes of FAP 1 (`viseme_select1/2`), with 0 the neutral face
//! (`reference/mpeg4-fba.md` §3.1).
//!
//! The names are visage's (`viseme_PP` ...), which the Oculus/OVR LipSync set
//! of 15 morph targets also uses in the same order.

/// One viseme.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VisemeInfo {
    /// 0..=14.
    pub number: u8,
    /// The name, e.g. `viseme_aa`.
    pub name: &'static str,
    /// The phonemes it shows, in the standard's notation.
    pub phonemes: &'static [&'static str],
    /// Example words.
    pub examples: &'static [&'static str],
}

/// The largest viseme number.
pub const MAX: u8 = 14;

/// The visemes, `VISEMES[n]` is viseme `n`; entry 0 is the neutral face.
pub const VISEMES: [VisemeInfo; 15] = [
    VisemeInfo {
        number: 0,
        name: "viseme_sil",
        phonemes: &[],
        examples: &[],
    },
    VisemeInfo {
        number: 1,
        name: "viseme_PP",
        phonemes: &["p", "b", "m"],
        examples: &["put", "bed", "mill"],
    },
    VisemeInfo {
        number: 2,
        name: "viseme_FF",
        phonemes: &["f", "v"],
        examples: &["far", "voice"],
    },
    VisemeInfo {
        number: 3,
        name: "viseme_TH",
        phonemes: &["T", "D"],
        examples: &["think", "that"],
    },
    VisemeInfo {
        number: 4,
        name: "viseme_DD",
        phonemes: &["t", "d"],
        examples: &["tip", "doll"],
    },
    VisemeInfo {
        number: 5,
        name: "viseme_kk",
        phonemes: &["k", "g"],
        examples: &["call", "gas"],
    },
    VisemeInfo {
        number: 6,
        name: "viseme_CH",
        phonemes: &["tS", "dZ", "S"],
        examples: &["chair", "join", "she"],
    },
    VisemeInfo {
        number: 7,
        name: "viseme_SS",
        phonemes: &["s", "z"],
        examples: &["sir", "zeal"],
    },
    VisemeInfo {
        number: 8,
        name: "viseme_nn",
        phonemes: &["n", "l"],
        examples: &["lot", "not"],
    },
    VisemeInfo {
        number: 9,
        name: "viseme_RR",
        phonemes: &["r"],
        examples: &["red"],
    },
    VisemeInfo {
        number: 10,
        name: "viseme_aa",
        phonemes: &["A:"],
        examples: &["car"],
    },
    VisemeInfo {
        number: 11,
        name: "viseme_E",
        phonemes: &["e"],
        examples: &["bed"],
    },
    VisemeInfo {
        number: 12,
        name: "viseme_ih",
        phonemes: &["I"],
        examples: &["tip"],
    },
    VisemeInfo {
        number: 13,
        name: "viseme_oh",
        phonemes: &["Q"],
        examples: &["top"],
    },
    VisemeInfo {
        number: 14,
        name: "viseme_ou",
        phonemes: &["U"],
        examples: &["book"],
    },
];

/// Viseme `n` (0..=14).
pub fn info(n: usize) -> Option<&'static VisemeInfo> {
    VISEMES.get(n)
}

/// The viseme named `name`: visage's name (`viseme_PP`), its OVR variant
/// (`viseme_I`, `viseme_O`, `viseme_U`), or the part after `viseme_`; ASCII
/// case is ignored.
pub fn by_name(name: &str) -> Option<&'static VisemeInfo> {
    let name = name.trim();
    let bare = |s: &'static str| s.strip_prefix("viseme_").unwrap_or(s);
    let wanted = name
        .get(..7)
        .filter(|p| p.eq_ignore_ascii_case("viseme_"))
        .map_or(name, |_| &name[7..]);
    const OVR: [(&str, u8); 3] = [("I", 12), ("O", 13), ("U", 14)];
    VISEMES
        .iter()
        .find(|v| bare(v.name).eq_ignore_ascii_case(wanted))
        .or_else(|| {
            OVR.iter()
                .find(|(n, _)| n.eq_ignore_ascii_case(wanted))
                .map(|&(_, k)| &VISEMES[k as usize])
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_and_names() {
        for (i, v) in VISEMES.iter().enumerate() {
            assert_eq!(v.number as usize, i);
        }
        assert_eq!(by_name("viseme_PP").unwrap().number, 1);
        assert_eq!(by_name("aa").unwrap().number, 10);
        assert_eq!(by_name("VISEME_O").unwrap().number, 13);
        assert_eq!(by_name("viseme_kk").unwrap().number, 5);
        assert!(by_name("viseme_zz").is_none());
    }
}
