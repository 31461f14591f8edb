//! Every reader on every corpus file of its kind, on hand-made fixtures of
//! the formats the corpus lacks (MBROLA and Xface `.pho`, Azure viseme
//! events, word and character timestamps), and on malformed input.

use std::collections::HashMap;
use std::fs;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use fap_lipsync::readers::{
    self, Format, Located, Phonemiser, PhonemiserError, PocketSphinxReader, ReadError, TimedWord,
};
use fap_lipsync::{Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme, VisemeClass};

use crate::common::{corpus, drain};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn read(format: Format, path: &Path) -> Result<Vec<Located<TimedPhoneme>>, ReadError> {
    let file = fs::File::open(path).unwrap();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    readers::read_phonemes(format, BufReader::new(file), &name)?.collect()
}

fn read_str(
    format: Format,
    text: &str,
    name: &str,
) -> Result<Vec<Located<TimedPhoneme>>, ReadError> {
    readers::read_phonemes(format, text.as_bytes(), name)?.collect()
}

/// The error's `file:line:column` and its message.
fn place(e: &ReadError) -> String {
    format!("{}:{}:{}", e.file, e.line, e.column)
}

fn names(p: &[Located<TimedPhoneme>]) -> Vec<&str> {
    p.iter().map(|l| l.value.phoneme.as_str()).collect()
}

/// A finished track of the phonemes (pushed with their places) plays to the
/// end, and every frame is valid.
fn plays(format: Format, phonemes: Vec<Located<TimedPhoneme>>, file: &str) -> usize {
    let mut track = PhonemeTrackSource::new(format.alphabet(), LipSyncOptions::default()).unwrap();
    for p in phonemes {
        readers::push_located(&mut track, p, file).unwrap();
    }
    track.finish();
    let frames = drain(&mut track);
    for f in &frames {
        f.validate().unwrap();
    }
    assert_eq!(
        frames.last().unwrap().viseme.select1,
        0,
        "{file} ends neutral"
    );
    frames.len()
}

fn sniffed(path: &Path) -> Option<Format> {
    let text = fs::read_to_string(path).unwrap();
    Format::sniff(&path.file_name().unwrap().to_string_lossy(), &text)
}

#[test]
fn corpus_pocketsphinx_phone_outputs() {
    let Some(root) = corpus("corpus_pocketsphinx_phone_outputs") else {
        return;
    };
    let dir = root.join("speech/pocketsphinx");
    let mut files = 0;
    for (name, count, first_end_us, last) in [
        (
            "librivox_0880.allphone.txt",
            29,
            240_000,
            ("D", 2_720_000, 2_980_000),
        ),
        (
            "librivox_0880.phones_forced.txt",
            27,
            230_000,
            ("SIL", 2_800_000, 2_980_000),
        ),
    ] {
        let path = dir.join(name);
        assert_eq!(sniffed(&path), Some(Format::PocketSphinx), "{name}");
        let p = read(Format::PocketSphinx, &path).unwrap();
        assert_eq!(p.len(), count, "{name}");
        assert_eq!(
            (p[0].value.phoneme.as_str(), p[0].value.end_us),
            ("SIL", first_end_us)
        );
        let l = &p.last().unwrap().value;
        assert_eq!((l.phoneme.as_str(), l.start_us, l.end_us), last, "{name}");
        // Lines 2.. (the first is the hypothesis), column 1.
        assert_eq!((p[0].line, p[0].column), (2, 1));
        // Each phone ends where the next starts (end frame + 10 ms).
        assert!(
            p.windows(2)
                .all(|w| w[0].value.end_us == w[1].value.start_us),
            "{name}"
        );
        assert!(plays(Format::PocketSphinx, p, name) >= 75);
        files += 1;
    }
    let forced = read(
        Format::PocketSphinx,
        &dir.join("librivox_0880.phones_forced.txt"),
    )
    .unwrap();
    assert_eq!(
        names(&forced)[1..4],
        ["hh", "iy", "w"],
        "the trailing _ of phone words is dropped"
    );
    assert_eq!(files, 2);
}

/// A phonemiser over a few CMUdict-style entries (written for this test).
struct Table(HashMap<&'static str, &'static str>);

impl Table {
    fn cmu() -> Table {
        Table(HashMap::from([
            ("he", "HH IY1"),
            ("was", "W AA1 Z"),
            ("not", "N AA1 T"),
            ("an", "AE1 N"),
            ("ill", "IH1 L"),
            ("illness", "IH1 L N AH0 S"),
            ("disposed", "D IH0 S P OW1 Z D"),
            ("those", "DH OW1 Z"),
            ("young", "Y AH1 NG"),
            ("man", "M AE1 N"),
            ("hello", "HH AH0 L OW1"),
            ("world", "W ER1 L D"),
        ]))
    }
}

impl Phonemiser for Table {
    fn alphabet(&self) -> Alphabet {
        Alphabet::Arpabet
    }

    fn phonemise(&mut self, word: &str) -> Result<Vec<String>, PhonemiserError> {
        self.0
            .get(word.to_lowercase().as_str())
            .map(|p| p.split(' ').map(str::to_owned).collect())
            .ok_or_else(|| PhonemiserError {
                word: word.to_owned(),
                reason: "not in the table".to_owned(),
            })
    }
}

fn check_words_play(phonemes: Vec<Located<TimedPhoneme>>, words: &[TimedWord], name: &str) {
    // Phonemes stay inside their word and cover it.
    for w in words {
        let inside: Vec<_> = phonemes
            .iter()
            .filter(|p| p.value.start_us >= w.start_us && p.value.end_us <= w.end_us)
            .collect();
        assert!(!inside.is_empty(), "{name}: {w}");
        assert_eq!(inside[0].value.start_us, w.start_us);
        assert_eq!(inside.last().unwrap().value.end_us, w.end_us);
    }
    let mut track = PhonemeTrackSource::new(Alphabet::Arpabet, LipSyncOptions::default()).unwrap();
    for p in phonemes {
        readers::push_located(&mut track, p, name).unwrap();
    }
    track.finish();
    assert!(drain(&mut track).len() > 10);
}

#[test]
fn corpus_pocketsphinx_word_outputs_through_a_phonemiser() {
    let Some(root) = corpus("corpus_pocketsphinx_word_outputs_through_a_phonemiser") else {
        return;
    };
    let dir = root.join("speech/pocketsphinx");
    let mut files = 0;
    for (name, words) in [
        ("librivox_0880.words_jsgf_forced.txt", 8),
        ("librivox_0880.words_lm_free.txt", 8),
    ] {
        let path = dir.join(name);
        let segs: Vec<_> =
            PocketSphinxReader::new(BufReader::new(fs::File::open(&path).unwrap()), name)
                .collect::<Result<_, _>>()
                .unwrap();
        assert!(
            segs.iter().any(|s| !s.value.is_phone()),
            "{name} is word level"
        );
        let w: Vec<TimedWord> = segs.iter().filter_map(|s| s.value.to_word()).collect();
        assert_eq!(w.len(), words, "{name}: {w:?}");
        assert_eq!(
            w[1].word, "was",
            "the (2) of an alternative pronunciation is dropped"
        );
        let p = readers::phonemise_words(&w, &mut Table::cmu()).unwrap();
        check_words_play(p, &w, name);
        // As phone-level input, the first word is refused at its place.
        let e = read(Format::PocketSphinx, &path).unwrap_err();
        assert!(
            e.to_string()
                .contains("word-level output needs a phonemiser"),
            "{e}"
        );
        assert_eq!(e.line, if name.contains("jsgf") { 3 } else { 4 }, "{e}");
        files += 1;
    }
    assert_eq!(files, 2);
}

#[test]
fn corpus_rhubarb_tsv_xml_and_json_agree() {
    let Some(root) = corpus("corpus_rhubarb_tsv_xml_and_json_agree") else {
        return;
    };
    let dir = root.join("speech/rhubarb");
    let mut files = 0;
    for name in [
        "librivox_0880.tsv",
        "librivox_0880.phonetic.tsv",
        "librivox_0880.basic_shapes.tsv",
        "espeak_en-us.dialog.tsv",
    ] {
        let path = dir.join(name);
        assert_eq!(sniffed(&path), Some(Format::RhubarbTsv), "{name}");
        let p = read(Format::RhubarbTsv, &path).unwrap();
        assert!(p.len() >= 16, "{name}");
        assert_eq!(p[0].value.start_us, 0, "{name}");
        // The last row is the end of the sound: no length.
        let last = &p.last().unwrap().value;
        assert_eq!(last.start_us, last.end_us, "{name}");
        assert!(
            p.windows(2)
                .all(|w| w[0].value.end_us == w[1].value.start_us)
        );
        assert_eq!((p[1].line, p[1].column), (2, 6));
        plays(Format::RhubarbTsv, p, name);
        files += 1;
    }
    let tsv = read(Format::RhubarbTsv, &dir.join("librivox_0880.tsv")).unwrap();
    let xml_path = dir.join("librivox_0880.xml");
    assert_eq!(sniffed(&xml_path), Some(Format::RhubarbXml));
    let xml = read(Format::RhubarbXml, &xml_path).unwrap();
    let json_path = dir.join("librivox_0880.json");
    assert_eq!(sniffed(&json_path), Some(Format::RhubarbJson));
    let json = read(Format::RhubarbJson, &json_path).unwrap();
    assert_eq!(xml.len(), 18);
    let values =
        |p: &[Located<TimedPhoneme>]| p.iter().map(|l| l.value.clone()).collect::<Vec<_>>();
    // The TSV's cues less its end row are the XML's and the JSON's.
    assert_eq!(values(&tsv[..tsv.len() - 1]), values(&xml));
    assert_eq!(values(&xml), values(&json));
    assert_eq!((xml[0].line, xml[0].column), (8, 5));
    assert_eq!((json[0].line, json[0].column), (7, 5));
    files += 2;
    let dialog = read(Format::RhubarbJson, &dir.join("librivox_0880.dialog.json")).unwrap();
    assert_eq!(dialog.len(), 17);
    assert_eq!(
        dialog[9].value,
        TimedPhoneme::new(1_590_000, 1_670_000, "A")
    );
    files += 1;
    for (name, f, p) in [
        ("xml", Format::RhubarbXml, xml),
        ("json", Format::RhubarbJson, json),
        ("dialog", Format::RhubarbJson, dialog),
    ] {
        plays(f, p, name);
    }
    assert_eq!(files, 7);
}

#[test]
fn corpus_espeak_event_dumps() {
    let Some(root) = corpus("corpus_espeak_event_dumps") else {
        return;
    };
    let dir = root.join("speech/espeak-ng");
    let ascii_path = dir.join("events_en-us_ascii.tsv");
    let ipa_path = dir.join("events_en-us_ipa.tsv");
    let ascii_format = sniffed(&ascii_path).unwrap();
    let ipa_format = sniffed(&ipa_path).unwrap();
    assert_eq!(ascii_format, Format::EspeakEvents(Alphabet::EspeakAscii));
    assert_eq!(ipa_format, Format::EspeakEvents(Alphabet::Ipa));
    let ascii = read(ascii_format, &ascii_path).unwrap();
    let ipa = read(ipa_format, &ipa_path).unwrap();
    assert_eq!(ascii.len(), 27);
    assert_eq!(ipa.len(), 27);
    assert_eq!(ascii[0].value, TimedPhoneme::new(11_000, 65_000, "h"));
    assert_eq!((ascii[0].line, ascii[0].column), (4, 14));
    // The same run: the same intervals, names in two alphabets that agree.
    for (a, i) in ascii.iter().zip(&ipa) {
        assert_eq!(
            (a.value.start_us, a.value.end_us),
            (i.value.start_us, i.value.end_us)
        );
        assert_eq!(
            fap_lipsync::articulation_of(Alphabet::EspeakAscii, &a.value.phoneme),
            fap_lipsync::articulation_of(Alphabet::Ipa, &i.value.phoneme),
            "{} / {}",
            a.value.phoneme,
            i.value.phoneme
        );
    }
    let last = &ascii.last().unwrap().value;
    assert_eq!(
        (last.phoneme.as_str(), last.start_us, last.end_us),
        ("_", 2_018_000, 2_018_000)
    );
    // 2018 ms of speech and 300 ms of closing silence at 25 fps.
    assert_eq!(plays(ascii_format, ascii, "ascii"), 59);
    assert_eq!(plays(ipa_format, ipa, "ipa"), 59);
}

#[test]
fn mbrola_pho_fixture() {
    let path = data("hello.pho");
    assert_eq!(sniffed(&path), Some(Format::Mbrola));
    let p = read(Format::Mbrola, &path).unwrap();
    assert_eq!(names(&p), ["_", "h", "@", "l", "@U", "_"]);
    assert_eq!(p[4].value, TimedPhoneme::new(260_000, 410_000, "@U"));
    assert_eq!(p[5].value.end_us, 510_000);
    assert_eq!((p[5].line, p[5].column), (8, 1));
    let n = plays(Format::Mbrola, p, "hello.pho");
    // 510 ms, ending on 100 ms of silence: 200 ms more closing, to 720 ms.
    assert_eq!(n, 19);

    let e = read(Format::Mbrola, &data("bad_duration.pho")).unwrap_err();
    assert_eq!(place(&e), "bad_duration.pho:3:3");
    assert!(
        e.to_string()
            .ends_with("expected a duration in milliseconds (a number ≥ 0), found \"7x\""),
        "{e}"
    );
    let e = read(Format::Mbrola, &data("bad_pitch.pho")).unwrap_err();
    assert_eq!(place(&e), "bad_pitch.pho:2:14");
    for (text, at) in [
        ("a\n", "x:1:2"),
        ("a -5\n", "x:1:3"),
        ("a 50 120 100\n", "x:1:6"),
        ("a 50 10 -3\n", "x:1:9"),
    ] {
        assert_eq!(
            place(&read_str(Format::Mbrola, text, "x").unwrap_err()),
            at,
            "{text:?}"
        );
    }
}

#[test]
fn xface_pho_fixture() {
    let path = data("ciao_xface.pho");
    assert_eq!(sniffed(&path), Some(Format::Xface));
    let p = read(Format::Xface, &path).unwrap();
    assert_eq!(names(&p), ["#", "tS", "a1", "o", "#"]);
    assert_eq!(p[2].value, TimedPhoneme::new(180_000, 350_000, "a1"));
    let frames = {
        let mut t = PhonemeTrackSource::new(Alphabet::Sampa, LipSyncOptions::default()).unwrap();
        for l in p {
            readers::push_located(&mut t, l, "ciao").unwrap();
        }
        t.finish();
        drain(&mut t)
    };
    // 265 ms is inside "a1" (stressed a): jaw wide open.
    assert_eq!(
        frames[6].viseme.select1,
        VisemeClass::Aa.number(),
        "{:?}",
        frames[6]
    );
    let e = read(Format::Xface, &data("ciao_backwards.pho")).unwrap_err();
    assert_eq!(place(&e), "ciao_backwards.pho:3:4");
    assert!(e.to_string().contains("found \"0.150\""), "{e}");
    for (text, at) in [("a\n", "x:1:2"), ("a 0.1 b\n", "x:1:7"), ("a x\n", "x:1:3")] {
        assert_eq!(
            place(&read_str(Format::Xface, text, "x").unwrap_err()),
            at,
            "{text:?}"
        );
    }
}

#[test]
fn azure_viseme_fixtures() {
    let path = data("azure_visemes.json");
    assert_eq!(sniffed(&path), Some(Format::Azure));
    let p = read(Format::Azure, &path).unwrap();
    assert_eq!(names(&p), ["0", "12", "4", "14", "8", "0"]);
    // 100-ns ticks: 1,500,000 ticks = 150 ms.
    assert_eq!(p[2].value, TimedPhoneme::new(150_000, 250_000, "4"));
    assert_eq!((p[2].line, p[2].column), (4, 3));
    plays(Format::Azure, p, "azure");
    let o = read(Format::Azure, &data("azure_object.json")).unwrap();
    assert_eq!(o[1].value, TimedPhoneme::new(80_000, 200_000, "2"));
    let e = read(Format::Azure, &data("azure_bad_id.json")).unwrap_err();
    assert_eq!(e.line, 3, "{e}");
    assert!(
        e.to_string().contains("visemeId of 0-21, found \"25\""),
        "{e}"
    );
    let e = read_str(
        Format::Azure,
        "[{\"audioOffset\": 5, \"visemeId\": 1},\n {\"audioOffset\": 1, \"visemeId\": 1}]",
        "a.json",
    )
    .unwrap_err();
    assert_eq!(place(&e), "a.json:2:2");
    let e = read_str(
        Format::Azure,
        "[{\"audioOffset\": -5, \"visemeId\": 1}]",
        "a.json",
    )
    .unwrap_err();
    assert_eq!(e.line, 1);
}

#[test]
fn word_and_character_timestamps_through_a_phonemiser() {
    let text = fs::read_to_string(data("words_openai.json")).unwrap();
    let words = readers::read_word_timestamps(&text, "words_openai.json").unwrap();
    assert_eq!(
        words.iter().map(|w| w.word.as_str()).collect::<Vec<_>>(),
        ["Hello,", "world."]
    );
    let p = readers::phonemise_words(&words, &mut Table::cmu()).unwrap();
    assert_eq!(names(&p), ["HH", "AH0", "L", "OW1", "W", "ER1", "L", "D"]);
    // Vowels take two shares: hello = 1 + 2 + 1 + 2 shares over 420 ms.
    assert_eq!(p[0].value, TimedPhoneme::new(100_000, 170_000, "HH"));
    assert_eq!(p[1].value, TimedPhoneme::new(170_000, 310_000, "AH0"));
    check_words_play(p, &words, "words");

    let text = fs::read_to_string(data("elevenlabs_alignment.json")).unwrap();
    let words = readers::read_character_timestamps(&text, "elevenlabs_alignment.json").unwrap();
    assert_eq!(
        words,
        [
            TimedWord {
                start_us: 0,
                end_us: 400_000,
                word: "Hello".into()
            },
            TimedWord {
                start_us: 460_000,
                end_us: 900_000,
                word: "world".into()
            },
        ]
    );
    let p = readers::phonemise_words(&words, &mut Table::cmu()).unwrap();
    check_words_play(p, &words, "elevenlabs");

    let e = readers::read_word_timestamps(
        &fs::read_to_string(data("words_bad.json")).unwrap(),
        "words_bad.json",
    )
    .unwrap_err();
    assert_eq!(e.line, 3, "{e}");
    assert!(e.to_string().contains("start 0.9 end 0.6"), "{e}");
    let e = readers::read_character_timestamps(
        &fs::read_to_string(data("elevenlabs_mismatch.json")).unwrap(),
        "m.json",
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("as many start and end times as characters (2)"),
        "{e}"
    );
    let e =
        readers::read_word_timestamps("{\"words\": [{\"word\": \"a\", \"start\": 0.1}]}", "w.json")
            .unwrap_err();
    assert_eq!(place(&e), "w.json:1:38");
    assert!(e.to_string().contains("expected the field `end`"), "{e}");
    let missing = [TimedWord {
        start_us: 0,
        end_us: 10,
        word: "zyzzyva".into(),
    }];
    let e = readers::phonemise_words(&missing, &mut Table::cmu()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "cannot phonemise \"zyzzyva\": not in the table"
    );
}

#[test]
fn malformed_lines_name_file_line_and_column() {
    let cases: &[(Format, &str, &str)] = &[
        (Format::RhubarbTsv, "0.00\tX\n0.5\n", "r.tsv:2:4"),
        (
            Format::RhubarbTsv,
            "0.00\tX\n0.50\tB\n0.20\tC\n",
            "r.tsv:3:1",
        ),
        (Format::RhubarbTsv, "0.00\tX\nabc\tB\n", "r.tsv:2:1"),
        (Format::RhubarbTsv, "0.00\t\n", "r.tsv:1:6"),
        (
            Format::PocketSphinx,
            "hyp\nSIL 0.0 0.2 1.0\nAA 0.3 0.1 1.0\n",
            "r.tsv:3:8",
        ),
        (Format::PocketSphinx, "hyp\nSIL 0.0 0.2\n", "r.tsv:2:12"),
        (
            Format::PocketSphinx,
            "SIL 0.0 0.2 1.0\nAA 0.3 0.4 1.0 extra\n",
            "r.tsv:2:16",
        ),
        (
            Format::PocketSphinx,
            "SIL 0.5 0.6 1.0\nAA 0.3 0.4 1.0\n",
            "r.tsv:2:4",
        ),
        (
            Format::EspeakEvents(Alphabet::Ipa),
            "time\tevent\n",
            "r.tsv:1:1",
        ),
        (
            Format::EspeakEvents(Alphabet::Ipa),
            "audio_position_ms\tevent\ttext_position\tvalue\n10\tphoneme\t1\n",
            "r.tsv:2:13",
        ),
        (
            Format::EspeakEvents(Alphabet::Ipa),
            "audio_position_ms\tevent\ttext_position\tvalue\n10\tphonem\t1\ta\n",
            "r.tsv:2:4",
        ),
        (
            Format::EspeakEvents(Alphabet::Ipa),
            "audio_position_ms\tevent\ttext_position\tvalue\n10\tphoneme\t1\ta\n5\tend\t1\t\n",
            "r.tsv:3:1",
        ),
        (Format::EspeakEvents(Alphabet::Ipa), "", "r.tsv:1:1"),
        (
            Format::RhubarbXml,
            "<rhubarbResult><mouthCues>\n  <mouthCue start=\"0.1\">X</mouthCue>",
            "r.tsv:2:3",
        ),
        (
            Format::RhubarbXml,
            "<rhubarbResult><mouthCues>\n  <mouthCue start=\"0.1\" end=\"x\">X</mouthCue>",
            "r.tsv:2:25",
        ),
        (
            Format::RhubarbXml,
            "<rhubarbResult><mouthCues>\n  <mouthCue start=\"0.3\" end=\"0.1\">X</mouthCue>",
            "r.tsv:2:3",
        ),
        (
            Format::RhubarbXml,
            "<rhubarbResult><mouthCues></mouthCue>",
            "r.tsv:1:27",
        ),
        (
            Format::RhubarbXml,
            "<rhubarbResult><mouthCues>",
            "r.tsv:1:27",
        ),
        (Format::RhubarbXml, "<other/>", "r.tsv:1:1"),
        (
            Format::RhubarbXml,
            "<rhubarbResult><mouthCues><mouthCue start=\"0\" end=\"1\">&bogus;</mouthCue>",
            "r.tsv:1:55",
        ),
        (
            Format::RhubarbJson,
            "{\"mouthCues\": [\n {\"start\": 0.5, \"end\": 0.2, \"value\": \"X\"}]}",
            "r.tsv:2:2",
        ),
        (
            Format::RhubarbJson,
            "{\"mouthCues\": [\n {\"start\": 0.5, \"value\": \"X\"}]",
            "r.tsv:2:29",
        ),
        (
            Format::RhubarbJson,
            "{\"mouthCues\": [\n {\"start\": 0.5, \"end\": 0.6, \"value\": \"X\"},\n {\"start\": 0.1, \"end\": 0.6, \"value\": \"X\"}]}",
            "r.tsv:3:2",
        ),
    ];
    for &(format, text, at) in cases {
        let e = read_str(format, text, "r.tsv").expect_err(text);
        assert_eq!(place(&e), at, "{format:?} {text:?}: {e}");
        assert!(e.to_string().contains("expected"), "{e}");
    }
}

#[test]
fn unknown_shapes_are_reported_at_their_place() {
    let p = read_str(Format::RhubarbTsv, "0.00\tX\n0.10\tQ\n0.30\tX\n", "r.tsv").unwrap();
    let mut track = PhonemeTrackSource::new(Alphabet::Rhubarb, LipSyncOptions::default()).unwrap();
    let mut it = p.into_iter();
    readers::push_located(&mut track, it.next().unwrap(), "r.tsv").unwrap();
    let e = readers::push_located(&mut track, it.next().unwrap(), "r.tsv").unwrap_err();
    assert_eq!(
        e.to_string(),
        "r.tsv:2:6: expected a phoneme of the rhubarb table, found \"Q\""
    );
}

mod never_panic {
    use fap_source::FapSource;
    use proptest::prelude::*;

    use super::*;

    const FORMATS: [Format; 9] = [
        Format::Mbrola,
        Format::Xface,
        Format::PocketSphinx,
        Format::RhubarbTsv,
        Format::RhubarbXml,
        Format::RhubarbJson,
        Format::EspeakEvents(Alphabet::Ipa),
        Format::EspeakEvents(Alphabet::EspeakAscii),
        Format::Azure,
    ];

    /// Valid-looking inputs of every format, for edits to damage.
    fn seeds() -> Vec<String> {
        let mut v: Vec<String> = [
            "hello.pho",
            "ciao_xface.pho",
            "azure_visemes.json",
            "words_openai.json",
            "elevenlabs_alignment.json",
        ]
        .iter()
        .map(|n| fs::read_to_string(data(n)).unwrap())
        .collect();
        v.push("SIL 0.000 0.230 1.0\nIY 0.240 0.320 1.0\n".into());
        v.push("0.00\tX\n0.27\tB\n0.33\tF\n".into());
        v.push("<rhubarbResult><mouthCues><mouthCue start=\"0.00\" end=\"0.27\">X</mouthCue></mouthCues></rhubarbResult>".into());
        v.push("{\"mouthCues\": [{\"start\": 0.0, \"end\": 0.2, \"value\": \"A\"}]}".into());
        v.push(format!(
            "{}\n11\tphoneme\t1\th\n65\tphoneme\t1\ti:\n70\tend\t1\t\n",
            readers::EVENTS_HEADER
        ));
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Damaged input (bytes replaced, inserted, cut) never panics any
        /// reader, the sniffer, or a track fed what the reader gives.
        #[test]
        fn damaged_inputs_never_panic(
            seed in 0usize..10, edits in prop::collection::vec((any::<u16>(), any::<u8>(), 0u8..3), 0..8),
        ) {
            let mut bytes = seeds()[seed].clone().into_bytes();
            for (at, b, op) in edits {
                let at = usize::from(at) % (bytes.len() + 1);
                match op {
                    0 if at < bytes.len() => bytes[at] = b,
                    1 => bytes.insert(at, b),
                    _ => bytes.truncate(at),
                }
            }
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let _ = Format::sniff("x.pho", &text);
            let _ = readers::read_word_timestamps(&text, "x");
            let _ = readers::read_character_timestamps(&text, "x");
            for format in FORMATS {
                let Ok(stream) = readers::read_phonemes(format, &bytes[..], "x") else { continue };
                let mut track = PhonemeTrackSource::new(format.alphabet(), LipSyncOptions::default()).unwrap();
                for item in stream.take(1000) {
                    match item {
                        Ok(p) => { let _ = readers::push_located(&mut track, p, "x"); }
                        Err(e) => { prop_assert!(e.line >= 1 && e.column >= 1); break; }
                    }
                }
                track.finish();
                // A damaged time may make hours of frames: pull a bounded number.
                for _ in 0..20_000 {
                    if track.pull().unwrap() == fap_source::Pull::End {
                        break;
                    }
                }
            }
        }
    }
}
