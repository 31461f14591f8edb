//! Phoneme -> viseme tables, one per alphabet, as data.
//!
//! Every table maps a phoneme name to an [`Articulation`]: one MPEG-4
//! viseme, a sequence (diphthongs, r-coloured vowels), or transparent (h,
//! the glottal stop). The sources of each table are stated on its constant;
//! the shared reasoning (which vowel is which of MPEG-4's five vowel
//! visemes) is the proposed IPA table of `content-sources.md` §1.4, which
//! covers every symbol espeak-ng `en`/`en-us` emitted on the test corpus.
//!
//! A name that is in no table is an [`UnknownPhoneme`], never a silent
//! neutral face.

use core::fmt;

use crate::viseme::{Articulation, VisemeClass};

/// The phoneme alphabets the tables know.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alphabet {
    /// IPA in UTF-8 as espeak-ng emits it (`espeakINITIALIZE_PHONEME_IPA`,
    /// `--ipa`). Stress marks and tie bars are ignored; an empty name is a
    /// pause (espeak-ng's IPA pause events are empty).
    Ipa,
    /// espeak-ng's own ASCII phoneme mnemonics (the default event names), for
    /// its English voices; where `en-us` and `en` (en-GB) differ, `en-us`.
    EspeakAscii,
    /// ARPAbet as CMUdict and PocketSphinx write it (`AA1`, `hh`), stress
    /// digits 0-2 allowed, PocketSphinx's silence and filler words too.
    Arpabet,
    /// SAMPA as MBROLA `.pho` files (and Xface's Festival `.pho` files)
    /// write it; a trailing stress digit (`a1`) is allowed.
    Sampa,
    /// Rhubarb Lip Sync's mouth shapes `A`-`H` and `X`.
    Rhubarb,
    /// Azure Speech's viseme IDs `0`-`21` (the SAPI 5 `SPVISEMES` set).
    Azure,
}

impl Alphabet {
    /// Every alphabet.
    pub const ALL: [Alphabet; 6] = [
        Alphabet::Ipa,
        Alphabet::EspeakAscii,
        Alphabet::Arpabet,
        Alphabet::Sampa,
        Alphabet::Rhubarb,
        Alphabet::Azure,
    ];

    /// A short lowercase name (`ipa`, `espeak-ascii`, ...), as in
    /// configurations.
    pub fn name(self) -> &'static str {
        match self {
            Alphabet::Ipa => "ipa",
            Alphabet::EspeakAscii => "espeak-ascii",
            Alphabet::Arpabet => "arpabet",
            Alphabet::Sampa => "sampa",
            Alphabet::Rhubarb => "rhubarb",
            Alphabet::Azure => "azure",
        }
    }

    /// The table for this alphabet (before the name normalisation
    /// [`articulation_of`] applies).
    pub fn table(self) -> &'static [(&'static str, Articulation)] {
        match self {
            Alphabet::Ipa => IPA,
            Alphabet::EspeakAscii => ESPEAK_ASCII,
            Alphabet::Arpabet => ARPABET,
            Alphabet::Sampa => SAMPA,
            Alphabet::Rhubarb => RHUBARB,
            Alphabet::Azure => AZURE,
        }
    }
}

impl fmt::Display for Alphabet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A phoneme name that is in no table of its alphabet.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", describe_unknown(self))]
pub struct UnknownPhoneme {
    /// The alphabet it was looked up in.
    pub alphabet: Alphabet,
    /// The name as given.
    pub phoneme: String,
    /// Its index among the phonemes pushed into a track (0-based), when the
    /// lookup was for a track.
    pub index: Option<usize>,
    /// Its start time, when the lookup was for a track.
    pub start_us: Option<i64>,
}

fn describe_unknown(u: &UnknownPhoneme) -> String {
    let mut s = format!("unknown {} phoneme {:?}", u.alphabet, u.phoneme);
    if let Some(i) = u.index {
        s.push_str(&format!(" (phoneme {}", i + 1));
        if let Some(t) = u.start_us {
            s.push_str(&format!(", at {:.3} s", t as f64 / 1e6));
        }
        s.push(')');
    }
    s
}

/// What `phoneme` (a name in `alphabet`) shows.
pub fn articulation_of(alphabet: Alphabet, phoneme: &str) -> Result<Articulation, UnknownPhoneme> {
    lookup(alphabet, phoneme).ok_or_else(|| UnknownPhoneme {
        alphabet,
        phoneme: phoneme.to_owned(),
        index: None,
        start_us: None,
    })
}

/// The viseme `phoneme` shows alone: [`Articulation::main`] of
/// [`articulation_of`] (a diphthong's first viseme; silence for h and the
/// glottal stop, which have no articulation of their own).
pub fn viseme_of(alphabet: Alphabet, phoneme: &str) -> Result<VisemeClass, UnknownPhoneme> {
    articulation_of(alphabet, phoneme).map(Articulation::main)
}

/// The base letter of the precomposed letters with a diacritic that IPA
/// output uses (nasal õ ã ẽ, centralised ä ö ü ...): NFD for just these,
/// without a Unicode-tables dependency.
fn base_letter(c: char) -> char {
    match c {
        'ã' | 'ä' | 'à' | 'á' | 'â' => 'a',
        'ẽ' | 'ë' | 'è' | 'é' | 'ê' => 'e',
        'ĩ' | 'ï' | 'ì' | 'í' | 'î' => 'i',
        'õ' | 'ö' | 'ò' | 'ó' | 'ô' => 'o',
        'ũ' | 'ü' | 'ù' | 'ú' | 'û' => 'u',
        'ỹ' | 'ÿ' | 'ý' => 'y',
        'ñ' => 'n',
        other => other,
    }
}

fn find(table: &[(&str, Articulation)], name: &str) -> Option<Articulation> {
    table.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
}

fn lookup(alphabet: Alphabet, raw: &str) -> Option<Articulation> {
    let name = raw.trim();
    let table = alphabet.table();
    match alphabet {
        Alphabet::Ipa => {
            // Stress and tie bars carry no viseme of their own (espeak-ng's
            // events have none, its `--ipa` text has them).
            let s: String = name
                .chars()
                .filter(|c| !matches!(c, 'ˈ' | 'ˌ' | '\u{361}' | '\u{35C}' | '‿' | '\''))
                .collect();
            let s = s.replace('g', "ɡ");
            find(table, &s).or_else(|| {
                // Diacritics (syllabic, nasal, lowered, centralised: the
                // combining marks), secondary articulations (ʲ ʷ ˠ ˤ ʰ),
                // half-length, tone digits and espeak-ng's `-` and `.`
                // suffixes: the base sound shows the same mouth.
                let t: String = s
                    .chars()
                    .filter(|c| {
                        !matches!(c, '\u{300}'..='\u{36F}' | 'ʲ' | 'ʷ' | 'ˠ' | 'ˤ' | 'ʰ' | 'ˑ')
                    })
                    .map(base_letter)
                    .collect();
                let t = t.trim_end_matches(['1', '2', '3', '4', '5', '-', '.']);
                find(table, t).or_else(|| find(table, &t.replace('ː', "")))
            })
        }
        Alphabet::EspeakAscii => {
            let s: String = name.chars().filter(|c| !matches!(c, '\'' | ',')).collect();
            find(table, &s)
        }
        Alphabet::Arpabet => {
            let upper = name.to_ascii_uppercase();
            // CMUdict writes the unstressed schwa as AH0; stressed AH is ʌ.
            if upper == "AH0" {
                return Some(V_E);
            }
            let base = upper.trim_end_matches(['0', '1', '2']);
            find(table, base).or_else(|| {
                // PocketSphinx fillers are +NAME+ (+NSN+ noise, +BREATH+ ...).
                (base.len() > 2 && base.starts_with('+') && base.ends_with('+')).then_some(SIL)
            })
        }
        Alphabet::Sampa => find(table, name).or_else(|| {
            let base = name.trim_end_matches(|c: char| c.is_ascii_digit());
            find(table, base)
                .or_else(|| find(table, &base.replace('~', "")))
                .or_else(|| find(table, &base.replace([':', '~'], "")))
        }),
        Alphabet::Rhubarb => find(table, name),
        Alphabet::Azure => name
            .parse::<u8>()
            .ok()
            .and_then(|n| AZURE.get(usize::from(n)))
            .map(|(_, a)| *a),
    }
}

use VisemeClass as V;

const SIL: Articulation = Articulation::Visemes(&[V::Silence]);
const PP: Articulation = Articulation::Visemes(&[V::Pp]);
const FF: Articulation = Articulation::Visemes(&[V::Ff]);
const TH: Articulation = Articulation::Visemes(&[V::Th]);
const DD: Articulation = Articulation::Visemes(&[V::Dd]);
const KK: Articulation = Articulation::Visemes(&[V::Kk]);
const CH: Articulation = Articulation::Visemes(&[V::Ch]);
const SS: Articulation = Articulation::Visemes(&[V::Ss]);
const NN: Articulation = Articulation::Visemes(&[V::Nn]);
const RR: Articulation = Articulation::Visemes(&[V::Rr]);
const V_AA: Articulation = Articulation::Visemes(&[V::Aa]);
const V_E: Articulation = Articulation::Visemes(&[V::E]);
const V_I: Articulation = Articulation::Visemes(&[V::I]);
const V_O: Articulation = Articulation::Visemes(&[V::O]);
const V_U: Articulation = Articulation::Visemes(&[V::U]);
const HIDDEN: Articulation = Articulation::Transparent;
const AI: Articulation = Articulation::Visemes(&[V::Aa, V::I]);
const AU: Articulation = Articulation::Visemes(&[V::Aa, V::U]);
const OI: Articulation = Articulation::Visemes(&[V::O, V::I]);
const EI: Articulation = Articulation::Visemes(&[V::E, V::I]);
const OU: Articulation = Articulation::Visemes(&[V::O, V::U]);
const EU: Articulation = Articulation::Visemes(&[V::E, V::U]);
const IE: Articulation = Articulation::Visemes(&[V::I, V::E]);
const UE: Articulation = Articulation::Visemes(&[V::U, V::E]);
const AIE: Articulation = Articulation::Visemes(&[V::Aa, V::I, V::E]);
const AIR: Articulation = Articulation::Visemes(&[V::Aa, V::I, V::Rr]);
const AUE: Articulation = Articulation::Visemes(&[V::Aa, V::U, V::E]);
const AR: Articulation = Articulation::Visemes(&[V::Aa, V::Rr]);
const ER: Articulation = Articulation::Visemes(&[V::E, V::Rr]);
const IR: Articulation = Articulation::Visemes(&[V::I, V::Rr]);
const OR: Articulation = Articulation::Visemes(&[V::O, V::Rr]);
const UR: Articulation = Articulation::Visemes(&[V::U, V::Rr]);
const EL: Articulation = Articulation::Visemes(&[V::E, V::Nn]);

/// IPA as espeak-ng emits it. Source: the proposed table of
/// `content-sources.md` §1.4 (every symbol espeak-ng 1.51 `en`/`en-us` emits
/// on `corpus/speech/espeak-ng/phoneme_pairs_input_text.txt`, see
/// `phoneme_pairs_en-{us,gb}_ascii_ipa.tsv`), with the MPEG-4 groups of
/// ISO/IEC 14496-2's viseme table; a few symbols of other languages
/// (palatals, front rounded vowels, trills) by place of articulation.
/// Checked on espeak-ng 1.51's `--ipa` output for it, de, fr, es, pt, nl,
/// sv, pl, ru, fi, cmn and ja sentences (the unit test
/// `espeak_ng_ipa_of_other_languages_maps`). Pauses are the empty name (IPA
/// mode) and espeak's `_` names; `ʔ` and `h` are transparent (§1.4: "hold the previous viseme", "use the following
/// vowel's viseme").
pub const IPA: &[(&str, Articulation)] = &[
    ("", SIL),
    ("_", SIL),
    ("_:", SIL),
    ("_!", SIL),
    ("_|", SIL),
    ("_::", SIL),
    ("_;_", SIL),
    ("p", PP),
    ("b", PP),
    ("m", PP),
    ("ɱ", FF),
    ("f", FF),
    ("v", FF),
    ("ɸ", PP),
    ("β", PP),
    ("θ", TH),
    ("ð", TH),
    ("t", DD),
    ("d", DD),
    ("ɾ", DD),
    ("ʔ", HIDDEN),
    ("k", KK),
    ("ɡ", KK),
    ("ŋ", KK),
    ("x", KK),
    ("ɣ", KK),
    ("χ", KK),
    ("q", KK),
    ("ç", KK),
    ("tʃ", CH),
    ("dʒ", CH),
    ("ʃ", CH),
    ("ʒ", CH),
    ("ɕ", CH),
    ("ʑ", CH),
    ("tɕ", CH),
    ("dʑ", CH),
    ("ʂ", CH),
    ("ʐ", CH),
    ("ʈ", DD),
    ("ɖ", DD),
    ("c", KK),
    ("ɟ", KK),
    ("s", SS),
    ("z", SS),
    ("ts", SS),
    ("dz", SS),
    ("n", NN),
    ("l", NN),
    ("ɫ", NN),
    ("ɲ", NN),
    ("ʎ", NN),
    ("ɭ", NN),
    ("ɳ", NN),
    ("ɬ", NN),
    ("əl", EL),
    ("ɹ", RR),
    ("r", RR),
    ("ʁ", RR),
    ("ɻ", RR),
    ("ʀ", RR),
    ("ɚ", RR),
    ("ɝ", RR),
    ("ɑː", V_AA),
    ("ɑ", V_AA),
    ("a", V_AA),
    ("aː", V_AA),
    ("æ", V_AA),
    ("ʌ", V_AA),
    ("ɐ", V_AA),
    ("ɑːɹ", AR),
    ("ɛ", V_E),
    ("e", V_E),
    ("eː", V_E),
    ("ɛː", V_E),
    ("ə", V_E),
    ("ɜː", V_E),
    ("ɜ", V_E),
    ("eə", V_E),
    ("ɛɹ", ER),
    ("ɪ", V_I),
    ("i", V_I),
    ("iː", V_I),
    ("iə", V_I),
    ("ɨ", V_I),
    // espeak-ng's en-us reduced vowel between ɪ and ə ("roses" ɹˈoʊzᵻz).
    ("ᵻ", V_I),
    ("ɪɹ", IR),
    ("ɒ", V_O),
    ("ɔ", V_O),
    ("ɔː", V_O),
    ("o", V_O),
    ("oː", V_O),
    ("ø", V_O),
    ("œ", V_O),
    ("ɵ", V_O),
    ("ɔːɹ", OR),
    ("oːɹ", OR),
    ("ʊ", V_U),
    ("u", V_U),
    ("uː", V_U),
    ("ʊə", V_U),
    ("y", V_U),
    ("ʏ", V_U),
    ("ʉ", V_U),
    ("ʊɹ", UR),
    ("w", V_U),
    ("ʍ", V_U),
    ("ʋ", FF),
    ("j", V_I),
    ("h", HIDDEN),
    ("ɦ", HIDDEN),
    ("aɪ", AI),
    ("aʊ", AU),
    ("ɔɪ", OI),
    ("eɪ", EI),
    ("ɛɪ", EI),
    ("ju", Articulation::Visemes(&[V::I, V::U])),
    ("oʊ", OU),
    ("əʊ", EU),
    ("aɪə", AIE),
    ("aɪɚ", AIR),
    ("aʊə", AUE),
];

/// espeak-ng's ASCII mnemonics for its English voices. Source: the pairs
/// espeak-ng 1.51 emits in ASCII and IPA mode for the same text
/// (`corpus/speech/espeak-ng/phoneme_pairs_en-us_ascii_ipa.tsv`, and
/// `_en-gb_` for the names only en-GB uses), each mapped through [`IPA`];
/// the remaining names of `phsource/ph_english` and `base1` listed in
/// `content-sources.md` §1.4 by their IPA value. Where the two accents give
/// one name different sounds (`0` is ɑː in en-us, ɒ in en-GB; `3` is ɚ /
/// ə), the en-us value is used: the corpus events are en-us.
pub const ESPEAK_ASCII: &[(&str, Articulation)] = &[
    ("", SIL),
    ("_", SIL),
    ("_:", SIL),
    ("_!", SIL),
    ("_|", SIL),
    ("_::", SIL),
    ("_;_", SIL),
    ("p", PP),
    ("b", PP),
    ("m", PP),
    ("f", FF),
    ("v", FF),
    ("T", TH),
    ("D", TH),
    ("t", DD),
    ("d", DD),
    ("t#", DD),
    ("t2", DD),
    ("d#", DD),
    ("?", HIDDEN),
    ("k", KK),
    ("g", KK),
    ("N", KK),
    ("x", KK),
    ("tS", CH),
    ("dZ", CH),
    ("S", CH),
    ("Z", CH),
    ("s", SS),
    ("z", SS),
    ("z#", SS),
    ("z/2", SS),
    ("n", NN),
    ("n-", NN),
    ("l", NN),
    ("@L", EL),
    ("r", RR),
    ("r-", RR),
    ("3", RR),
    ("3:", V_E),
    ("0", V_AA),
    ("A:", V_AA),
    ("A#", V_AA),
    ("a", V_AA),
    ("aa", V_AA),
    ("a#", V_AA),
    ("a#2", V_AA),
    ("V", V_AA),
    ("A~", V_AA),
    ("A@", AR),
    ("VR", AR),
    ("E", V_E),
    ("E#", V_E),
    ("E2", V_E),
    ("e:", V_E),
    ("e#", V_E),
    ("@", V_E),
    ("@2", V_E),
    ("@5", V_E),
    ("@#", V_E),
    ("a2", V_E),
    ("e@", ER),
    ("I", V_I),
    ("I2", V_I),
    ("I#", V_I),
    ("I2#", V_I),
    ("i", V_I),
    ("i:", V_I),
    ("i@", V_I),
    ("i@3", IR),
    ("IR", IR),
    ("O", V_O),
    ("O2", V_O),
    ("O:", V_O),
    ("o:", V_O),
    ("02", V_O),
    ("0#", V_O),
    ("O~", V_O),
    ("O@", OR),
    ("o@", OR),
    ("U", V_U),
    ("u:", V_U),
    ("U@", UR),
    ("w", V_U),
    ("w#", V_U),
    ("j", V_I),
    ("h", HIDDEN),
    ("aI", AI),
    ("aU", AU),
    ("OI", OI),
    ("eI", EI),
    ("oU", OU),
    ("oU#", OU),
    ("aI@", AIE),
    ("aI3", AIR),
    ("aU@", AUE),
];

/// ARPAbet (CMUdict's 39 phonemes, PocketSphinx's en-us phone set, TIMIT's
/// extra symbols AX AXR IX UX DX EL EM EN NX Q), after stress digits are
/// removed. Vowels by their IPA value through [`IPA`]; the consonant groups
/// are those of the MPEG-4 table; `AH0` (CMUdict's schwa) is viseme 11,
/// stressed `AH` (ʌ) viseme 10. `HH` and `Q` are transparent, `SIL`/`SP`
/// and PocketSphinx's `<sil>`, `<s>`, `</s>` and `+NOISE+` fillers silence;
/// `+SPN+` (spoken noise: speech the recogniser could not label) is
/// transparent, so the neighbours show.
pub const ARPABET: &[(&str, Articulation)] = &[
    ("SIL", SIL),
    ("SP", SIL),
    ("<SIL>", SIL),
    ("<S>", SIL),
    ("</S>", SIL),
    ("+SPN+", HIDDEN),
    ("AA", V_AA),
    ("AE", V_AA),
    ("AH", V_AA),
    ("AO", V_O),
    ("AW", AU),
    ("AY", AI),
    ("EH", V_E),
    ("ER", RR),
    ("EY", EI),
    ("IH", V_I),
    ("IY", V_I),
    ("OW", OU),
    ("OY", OI),
    ("UH", V_U),
    ("UW", V_U),
    ("AX", V_E),
    ("AXR", RR),
    ("IX", V_I),
    ("UX", V_U),
    ("B", PP),
    ("P", PP),
    ("M", PP),
    ("EM", PP),
    ("F", FF),
    ("V", FF),
    ("TH", TH),
    ("DH", TH),
    ("T", DD),
    ("D", DD),
    ("DX", DD),
    ("K", KK),
    ("G", KK),
    ("NG", KK),
    ("CH", CH),
    ("JH", CH),
    ("SH", CH),
    ("ZH", CH),
    ("S", SS),
    ("Z", SS),
    ("N", NN),
    ("NX", NN),
    ("EN", NN),
    ("L", NN),
    ("EL", EL),
    ("R", RR),
    ("W", V_U),
    ("Y", V_I),
    ("HH", HIDDEN),
    ("Q", HIDDEN),
];

/// SAMPA (J. C. Wells' SAMPA for English and the common European vowels)
/// as MBROLA `.pho` files write it; `_` and `#` are MBROLA's silence. Vowels
/// by their IPA value through [`IPA`]. Also the Festival Italian phone names
/// Xface's `.pho` files use, as `corpus/speech/phoneme-viseme-dicts/italian.dic`
/// lists them (`a1` is a stressed `a`: trailing digits are stress; `ng` is
/// ŋ).
pub const SAMPA: &[(&str, Articulation)] = &[
    ("_", SIL),
    ("#", SIL),
    ("p", PP),
    ("b", PP),
    ("m", PP),
    ("m=", PP),
    ("f", FF),
    ("v", FF),
    ("F", FF),
    ("T", TH),
    ("D", TH),
    ("t", DD),
    ("d", DD),
    ("4", DD),
    ("?", HIDDEN),
    ("k", KK),
    ("g", KK),
    ("N", KK),
    ("ng", KK),
    ("x", KK),
    ("G", KK),
    ("C", KK),
    ("tS", CH),
    ("dZ", CH),
    ("S", CH),
    ("Z", CH),
    ("s", SS),
    ("z", SS),
    ("ts", SS),
    ("dz", SS),
    ("n", NN),
    ("n=", NN),
    ("l", NN),
    ("l=", EL),
    ("J", NN),
    ("L", NN),
    ("r", RR),
    ("r\\", RR),
    ("R", RR),
    ("r=", RR),
    ("@`", RR),
    ("3`", RR),
    ("A", V_AA),
    ("a", V_AA),
    ("{", V_AA),
    ("V", V_AA),
    ("6", V_AA),
    ("e", V_E),
    ("E", V_E),
    ("@", V_E),
    ("3", V_E),
    ("i", V_I),
    ("I", V_I),
    ("1", V_I),
    ("Q", V_O),
    ("O", V_O),
    ("o", V_O),
    ("2", V_O),
    ("9", V_O),
    ("u", V_U),
    ("U", V_U),
    ("y", V_U),
    ("Y", V_U),
    ("w", V_U),
    ("j", V_I),
    ("h", HIDDEN),
    ("eI", EI),
    ("aI", AI),
    ("OI", OI),
    ("@U", EU),
    ("oU", OU),
    ("aU", AU),
    ("I@", IE),
    ("e@", V_E),
    ("E@", V_E),
    ("U@", UE),
];

/// Rhubarb Lip Sync's shapes. Source: the proposed table of
/// `content-sources.md` §2.1 (Rhubarb's own shape descriptions: A closed
/// P B M; B clenched teeth, most consonants; C open EH AE; D wide open AA;
/// E slightly rounded AO ER; F puckered UW OW W; G F V; H long L; X idle).
pub const RHUBARB: &[(&str, Articulation)] = &[
    ("X", SIL),
    ("A", PP),
    ("B", SS),
    ("C", V_E),
    ("D", V_AA),
    ("E", V_O),
    ("F", V_U),
    ("G", FF),
    ("H", NN),
];

/// Azure Speech's 22 viseme IDs (en-US), index = ID. Azure's viseme
/// documentation ("Get facial position with viseme") gives the same 22 IDs
/// as SAPI 5's `SPVISEMES` (Microsoft Speech API 5.4): 0 silence, 1 ae ax
/// ah, 2 aa, 3 ao, 4 ey eh uh, 5 er, 6 y iy ih ix, 7 w uw, 8 ow, 9 aw,
/// 10 oy, 11 ay, 12 h, 13 r, 14 l, 15 s z, 16 sh ch jh zh, 17 th dh, 18 f v,
/// 19 d t n, 20 k g ng, 21 p b m. Each ID maps to the MPEG-4 viseme of its
/// first listed phoneme through [`ARPABET`], diphthongs (9 aw, 10 oy, 11 ay)
/// to their two visemes, 4 (ey eh uh) to E, 12 (h) transparent, 19 (d t n)
/// to DD.
pub const AZURE: &[(&str, Articulation)] = &[
    ("0", SIL),
    ("1", V_AA),
    ("2", V_AA),
    ("3", V_O),
    ("4", V_E),
    ("5", RR),
    ("6", V_I),
    ("7", V_U),
    ("8", V_O),
    ("9", AU),
    ("10", OI),
    ("11", AI),
    ("12", HIDDEN),
    ("13", RR),
    ("14", NN),
    ("15", SS),
    ("16", CH),
    ("17", TH),
    ("18", FF),
    ("19", DD),
    ("20", KK),
    ("21", PP),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalisation_per_alphabet() {
        assert_eq!(viseme_of(Alphabet::Ipa, "ˈɪ"), Ok(V::I));
        assert_eq!(viseme_of(Alphabet::Ipa, "t͡ʃ"), Ok(V::Ch));
        assert_eq!(viseme_of(Alphabet::Ipa, "n̩"), Ok(V::Nn));
        assert_eq!(viseme_of(Alphabet::Ipa, "g"), Ok(V::Kk));
        assert_eq!(viseme_of(Alphabet::Arpabet, "aa1"), Ok(V::Aa));
        assert_eq!(viseme_of(Alphabet::Arpabet, "AH0"), Ok(V::E));
        assert_eq!(viseme_of(Alphabet::Arpabet, "AH1"), Ok(V::Aa));
        assert_eq!(viseme_of(Alphabet::Arpabet, "+NSN+"), Ok(V::Silence));
        assert_eq!(viseme_of(Alphabet::Sampa, "a1"), Ok(V::Aa));
        assert_eq!(viseme_of(Alphabet::Sampa, "i:"), Ok(V::I));
        assert_eq!(viseme_of(Alphabet::Sampa, "a~"), Ok(V::Aa));
        assert_eq!(viseme_of(Alphabet::Azure, "21"), Ok(V::Pp));
        assert!(viseme_of(Alphabet::Azure, "22").is_err());
        assert!(viseme_of(Alphabet::Rhubarb, "Z").is_err());
        assert_eq!(
            articulation_of(Alphabet::EspeakAscii, "oU"),
            Ok(Articulation::Visemes(&[V::O, V::U]))
        );
    }

    /// Every phoneme espeak-ng 1.51 printed (`-q --ipa --sep=' '`) for a
    /// pangram or two in each language (the output copied here; the `(en)`
    /// language-switch marks left out: they are not phonemes).
    #[test]
    fn espeak_ng_ipa_of_other_languages_maps() {
        let outputs = [
            "i n  k w ˌe s t a  p ˈi kː o l a  s t ˈa n ts a  v ʊ ˈɔ t a  tʃ ˈi   ˌɛ r a  p ˈɛ r o  s o l t ˈa n t o   ˌʊ n a  z v ˈe ʎ a ʎ ɪ  ɲ ˈo kː ɪ  s ˌo n o  b ʊ ˈɔ n ɪ",
            "ts v ˈœ l f  b ˈɔ k s k ɛ m p f ɜ  j ˈɑː ɡ ə n  v ˈɪ k t oː ɾ  k v ˈeː ɾ     ˌyː b ɜ  d eː n  ɡ ɾ ˈoː s ə n  z ˈy l t ɜ  d ˈaɪ ç ɪ ç  m ˈœ ç t ə  b ˈyː ç ɜ",
            "p ɔ ʁ t ˈe  s ə-  v j ˈø  w ˈɪ s k i  o  ʒ ˈy ʒ  b l ˈɔ̃  k i  f ˈy m œ̃  b ˈɔ̃  v ˈɛ̃  b l ˈɑ̃ ɑ̃ f ˈɑ̃",
            "e l  β e l ˈo θ  m u ɾ θ j ˈe l a ɣ o  i n d ˈu  k o m ˈi  a  f e l ˈi θ  k a ɾ ð ˈi ʎ o  i  k ˈi w i l a  θ ˌi ɣ u ˈe ɲ a  t o k ˈa β a  e l  s ˌa k s o f ˈo n",
            "l w ˈi z  ˌɐ ɾ ə ɡ u ˈi   ˌaː  ʒ ˈu l j ɐ  k ɨ  b ɹ ɐ s ˈõ j ʃ f ˈɛ ʃ ˈa",
            "p ˈaː  s  ʋ ˈɛɪ z ə  l ˈɪ n k s  b ə z ˈɑ x  v r ˈoː m  h ə t  f ˈɪ k s ə   ˈaː k v aː d ˌɵ k t",
            "f l ˈyː ɡ a n d ə  b ˌɛ kː a s ˈiː n ə r  s ˈøː k a  h v ˈiː l a  p oː  m j ˈʉ k a  t ˈʉ v uː r",
            "p x n ˈɔ ɲ tɕ  f  t ˈɛ  w ˈu tɕ  j ˈɛ ʒ a   l ˈu p  ˈɔ ɕ m   s k ʃ ˈɨ ɲ  f ˈi k",
            "s j j ˈe ʒ  ʒ ˈɛ  j ɪ ɕ ˈɵ  ˈɛ tʲ i x  mʲ ˈɑ x kʲ i x  f  r a n ts ˈu s s kʲ i x  b ˈu ɭ ʌ k  d ˈɑ  v ˈy pʲ i j  tʃʲ ˈɑ ju",
            "t ˈø r k y l ˌe m p ɪ j æ v ˌo ŋ ŋ a h d u s",
            "n ɪ5 θ ɹ ˈiː5 h ˌeɪ5 ə5 s. ˈi.5 dʒ iː1",
            "k ˌo̞ n n i tɕ ˈi h ä",
            // en-us: the reduced vowel ᵻ, a glottal stop, a syllabic n.
            "w ˈɔ n t ᵻ d  ɹ ˈoʊ z ᵻ z  dʒ ˈæ k s  k ˈɪ ʔ n̩",
            // Italian geminates.
            "f ˈa tː o  ɡ ˈa tː o  p ˈi tsː a",
        ];
        let mut n = 0;
        for line in outputs {
            for p in line.split_whitespace() {
                articulation_of(Alphabet::Ipa, p).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n > 300, "{n}");
        assert_eq!(viseme_of(Alphabet::Ipa, "tʲ"), Ok(V::Dd));
        assert_eq!(viseme_of(Alphabet::Ipa, "ɔ̃"), Ok(V::O));
        assert_eq!(viseme_of(Alphabet::Ipa, "ə-"), Ok(V::E));
        assert_eq!(viseme_of(Alphabet::Ipa, "ᵻ"), Ok(V::I));
        assert_eq!(viseme_of(Alphabet::Ipa, "tsː"), Ok(V::Ss));
        assert_eq!(viseme_of(Alphabet::Ipa, "tː"), Ok(V::Dd));
    }

    #[test]
    fn unknown_names_are_errors_that_say_what() {
        let e = viseme_of(Alphabet::Ipa, "ǂ").unwrap_err();
        assert_eq!(e.phoneme, "ǂ");
        assert_eq!(e.to_string(), "unknown ipa phoneme \"ǂ\"");
    }

    #[test]
    fn tables_have_no_duplicate_names() {
        for a in Alphabet::ALL {
            let t = a.table();
            for (i, (n, _)) in t.iter().enumerate() {
                assert!(t[i + 1..].iter().all(|(m, _)| m != n), "{a}: {n:?} twice");
            }
        }
    }
}
