//! The phoneme tables against the corpus.

use std::collections::BTreeSet;

use fap_lipsync::{Alphabet, Articulation, VisemeClass, articulation_of, viseme_of};

use crate::common::corpus;

fn lines(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect()
}

/// Every ASCII/IPA pair espeak-ng emitted maps, and the ASCII name gives
/// the same articulation as its IPA twin (for en-us, whose names the ASCII
/// table follows).
#[test]
fn corpus_espeak_pairs_map_and_agree() {
    let Some(root) = corpus("corpus_espeak_pairs_map_and_agree") else {
        return;
    };
    let mut checked = 0;
    for accent in ["en-us", "en-gb"] {
        let path = root.join(format!(
            "speech/espeak-ng/phoneme_pairs_{accent}_ascii_ipa.tsv"
        ));
        for line in lines(&path).iter().skip(1) {
            let cols: Vec<&str> = line.split('\t').collect();
            let (ascii, ipa) = (cols[0], cols[1]);
            let ipa = if ipa == "(pause)" { "" } else { ipa };
            let a = articulation_of(Alphabet::EspeakAscii, ascii)
                .unwrap_or_else(|e| panic!("{accent}: {e}"));
            let i = articulation_of(Alphabet::Ipa, ipa).unwrap_or_else(|e| panic!("{accent}: {e}"));
            // en-GB gives some names other sounds (0 is ɒ, 3 is ə): the ASCII
            // table is en-us's, so only en-us must agree name for name.
            if accent == "en-us" {
                assert_eq!(a, i, "{accent}: {ascii} vs {ipa}");
            }
            checked += 1;
        }
    }
    assert!(checked >= 110, "only {checked} pairs");
}

/// Every phoneme of both espeak-ng event dumps maps.
#[test]
fn corpus_espeak_event_phonemes_map() {
    let Some(root) = corpus("corpus_espeak_event_phonemes_map") else {
        return;
    };
    let mut seen = BTreeSet::new();
    for (file, alphabet) in [
        ("events_en-us_ascii.tsv", Alphabet::EspeakAscii),
        ("events_en-us_ipa.tsv", Alphabet::Ipa),
    ] {
        for line in lines(&root.join("speech/espeak-ng").join(file)) {
            let cols: Vec<&str> = line.split('\t').collect();
            if cols.get(1) == Some(&"phoneme") {
                viseme_of(alphabet, cols[3]).unwrap();
                seen.insert((file, cols[3].to_owned()));
            }
        }
    }
    assert!(seen.len() >= 40, "{}", seen.len());
}

/// The ARPAbet phones of every PocketSphinx output and its phone dictionary
/// map.
#[test]
fn corpus_pocketsphinx_phones_map() {
    let Some(root) = corpus("corpus_pocketsphinx_phones_map") else {
        return;
    };
    let dir = root.join("speech/pocketsphinx");
    let mut n = 0;
    for line in lines(&dir.join("phones_as_words.dict")) {
        let phone = line.split_whitespace().nth(1).unwrap();
        viseme_of(Alphabet::Arpabet, phone).unwrap();
        n += 1;
    }
    for line in lines(&dir.join("librivox_0880.allphone.txt"))
        .iter()
        .skip(1)
    {
        viseme_of(Alphabet::Arpabet, line.split_whitespace().next().unwrap()).unwrap();
        n += 1;
    }
    assert!(n >= 45, "{n}");
}

/// Xface's Italian dictionary names phonemes in Festival's Italian set: all
/// of them are SAMPA names the table knows.
#[test]
fn corpus_xface_italian_phonemes_are_sampa() {
    let Some(root) = corpus("corpus_xface_italian_phonemes_are_sampa") else {
        return;
    };
    let mut n = 0;
    for line in lines(&root.join("speech/phoneme-viseme-dicts/italian.dic"))
        .iter()
        .skip(1)
    {
        let name = line.split_whitespace().next().unwrap();
        if name == "#" {
            continue;
        }
        viseme_of(Alphabet::Sampa, name).unwrap_or_else(|e| panic!("{e}"));
        n += 1;
    }
    assert!(n >= 29, "{n}");
}

#[test]
fn the_standard_examples_map_to_their_visemes() {
    use VisemeClass as V;
    let cases: &[(Alphabet, &str, V)] = &[
        (Alphabet::Ipa, "p", V::Pp),
        (Alphabet::Ipa, "f", V::Ff),
        (Alphabet::Ipa, "θ", V::Th),
        (Alphabet::Ipa, "t", V::Dd),
        (Alphabet::Ipa, "k", V::Kk),
        (Alphabet::Ipa, "ʃ", V::Ch),
        (Alphabet::Ipa, "s", V::Ss),
        (Alphabet::Ipa, "n", V::Nn),
        (Alphabet::Ipa, "ɹ", V::Rr),
        (Alphabet::Ipa, "ɑː", V::Aa),
        (Alphabet::Ipa, "ɛ", V::E),
        (Alphabet::Ipa, "ɪ", V::I),
        (Alphabet::Ipa, "ɒ", V::O),
        (Alphabet::Ipa, "ʊ", V::U),
        (Alphabet::Arpabet, "B", V::Pp),
        (Alphabet::Arpabet, "DH", V::Th),
        (Alphabet::Arpabet, "UH1", V::U),
        (Alphabet::Sampa, "Q", V::O),
        (Alphabet::Sampa, "{", V::Aa),
        (Alphabet::Rhubarb, "A", V::Pp),
        (Alphabet::Rhubarb, "X", V::Silence),
        (Alphabet::Azure, "0", V::Silence),
        (Alphabet::Azure, "18", V::Ff),
    ];
    for &(a, p, v) in cases {
        assert_eq!(viseme_of(a, p), Ok(v), "{a} {p}");
    }
    // Every Azure ID and Rhubarb shape maps; nothing else does.
    for id in 0..22 {
        viseme_of(Alphabet::Azure, &id.to_string()).unwrap();
    }
    for s in ["A", "B", "C", "D", "E", "F", "G", "H", "X"] {
        viseme_of(Alphabet::Rhubarb, s).unwrap();
    }
    assert!(viseme_of(Alphabet::Azure, "-1").is_err());
    assert_eq!(
        articulation_of(Alphabet::Ipa, "h"),
        Ok(Articulation::Transparent)
    );
    assert_eq!(
        articulation_of(Alphabet::Ipa, "aɪ"),
        Ok(Articulation::Visemes(&[V::Aa, V::I]))
    );
}
