//! espeak-ng's own output: the phoneme events and the audio of the corpus
//! sentence are those of `corpus/speech/espeak-ng` (SOURCES.md: voice
//! `en-us`, `AUDIO_OUTPUT_SYNCHRONOUS`, phoneme events, ASCII and IPA runs).

use std::fmt::Write as _;
use std::process::Command;

use fap_espeak::espeak::{self, EventKind, Flow, PhonemeNames, SynthOptions};

use crate::common::{CORPUS_SENTENCE, corpus};

/// The events and sample count of one synthesis, in the corpus files' TSV.
fn tsv_of(names: PhonemeNames) -> String {
    let mut events = Vec::new();
    let mut samples = 0usize;
    let options = SynthOptions {
        voice: "en-us".into(),
        names,
        ..SynthOptions::default()
    };
    let s = espeak::synthesize(CORPUS_SENTENCE, &options, &mut |chunk, e| {
        samples += chunk.len();
        events.extend_from_slice(e);
        Flow::Continue
    })
    .expect("espeak-ng speaks");
    let mut out = String::from("audio_position_ms\tevent\ttext_position\tvalue\n");
    for e in &events {
        let (kind, value) = match &e.kind {
            EventKind::Sentence => ("sentence", String::new()),
            EventKind::Word { length } => ("word", length.to_string()),
            EventKind::Phoneme(name) => ("phoneme", name.clone()),
            EventKind::Mark(name) => ("mark", name.clone()),
            EventKind::End => ("end", String::new()),
        };
        writeln!(out, "{}\t{kind}\t{}\t{value}", e.audio_ms, e.text_position).unwrap();
    }
    writeln!(
        out,
        "# samples={samples} sample_rate={} duration_ms={:.1}",
        s.sample_rate,
        samples as f64 * 1000.0 / f64::from(s.sample_rate)
    )
    .unwrap();
    out
}

/// Run by [`the_corpus_sentence_gives_the_corpus_events_and_audio_length`]
/// in a fresh process (`FAP_ESPEAK_DUMP=ascii|ipa`): libespeak-ng 1.51
/// carries a pitch-flutter phase from one synthesis to the next (a static
/// in its wave generator, with no call to reset it), so only the first
/// synthesis of a process is the corpus's, to the sample.
#[test]
#[ignore = "a helper the corpus test runs in its own process"]
fn dump_events_in_a_fresh_process() {
    let names = match std::env::var("FAP_ESPEAK_DUMP").as_deref() {
        Ok("ascii") => PhonemeNames::Mnemonic,
        Ok("ipa") => PhonemeNames::Ipa,
        other => panic!("FAP_ESPEAK_DUMP must be ascii or ipa, not {other:?}"),
    };
    print!("<<<\n{}>>>\n", tsv_of(names));
}

fn fresh_process_tsv(names: &str) -> String {
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "events::dump_events_in_a_fresh_process",
            "--ignored",
        ])
        .args(["--nocapture", "--test-threads=1"])
        .env("FAP_ESPEAK_DUMP", names)
        .output()
        .expect("the test binary runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let start = text.find("<<<\n").expect("the dump") + 4;
    let end = text.find(">>>\n").expect("the dump's end");
    text[start..end].to_owned()
}

#[test]
fn the_corpus_sentence_gives_the_corpus_events_and_audio_length() {
    let Some(root) = corpus("the_corpus_sentence_gives_the_corpus_events_and_audio_length") else {
        return;
    };
    for (names, file) in [
        ("ascii", "events_en-us_ascii.tsv"),
        ("ipa", "events_en-us_ipa.tsv"),
    ] {
        let expected = std::fs::read_to_string(root.join("speech/espeak-ng").join(file)).unwrap();
        let got = fresh_process_tsv(names);
        assert_eq!(got, expected, "{file}");
        assert!(got.contains("# samples=44498 sample_rate=22050"), "{got}");
    }
}

/// The phoneme onsets (ms) and names of a TSV of [`tsv_of`].
fn onsets(tsv: &str) -> Vec<(i64, String)> {
    tsv.lines()
        .filter(|l| l.contains("\tphoneme\t"))
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[0].parse().unwrap(), f[3].to_owned())
        })
        .collect()
}

/// The largest onset difference (ms) between two runs of the same text,
/// after checking that they carry the same phonemes.
fn worst_onset_shift(a: &[(i64, String)], b: &[(i64, String)]) -> i64 {
    assert_eq!(
        a.iter().map(|x| &x.1).collect::<Vec<_>>(),
        b.iter().map(|x| &x.1).collect::<Vec<_>>()
    );
    a.iter()
        .zip(b)
        .map(|(x, y)| (x.0 - y.0).abs())
        .max()
        .unwrap()
}

/// Run by [`what_came_before_shifts_later_syntheses_by_at_most_two_percent`]
/// in a fresh process, so that no other test synthesises in between: the
/// onsets of the corpus sentence said first, said again, and said after a
/// two-sentence utterance.
#[test]
#[ignore = "a helper the history test runs in its own process"]
fn history_in_a_fresh_process() {
    if std::env::var_os("FAP_ESPEAK_HISTORY").is_none() {
        panic!("run by what_came_before_shifts_later_syntheses_by_at_most_two_percent");
    }
    let first = onsets(&tsv_of(PhonemeNames::Ipa));
    let again = onsets(&tsv_of(PhonemeNames::Ipa));
    espeak::synthesize(
        &format!("{CORPUS_SENTENCE} {CORPUS_SENTENCE}"),
        &SynthOptions::default(),
        &mut |_, _| Flow::Continue,
    )
    .unwrap();
    let after_two = onsets(&tsv_of(PhonemeNames::Ipa));
    let end = first.last().unwrap().0;
    println!(
        "<<<\n{end}\t{}\t{}\n>>>",
        worst_onset_shift(&first, &again),
        worst_onset_shift(&first, &after_two)
    );
}

#[test]
fn what_came_before_shifts_later_syntheses_by_at_most_two_percent() {
    // libespeak-ng 1.51 keeps state from one synthesis to the next that no
    // call resets (espeak_Cancel and a second espeak_Initialize leave it):
    // a pitch-flutter phase (about 1 ms on this sentence) and, after an
    // utterance of several sentences, a shift that grows along the sentence
    // (31 ms at the end of its 2,018 ms, measured). Audio and events of one
    // synthesis always agree; this bounds how far two syntheses of the same
    // text may differ, as the facekit-say docs promise.
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "events::history_in_a_fresh_process", "--ignored"])
        .args(["--nocapture", "--test-threads=1"])
        .env("FAP_ESPEAK_HISTORY", "1")
        .output()
        .expect("the test binary runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}");
    let start = text.find("<<<\n").expect("the result") + 4;
    let line = text[start..].lines().next().unwrap();
    let v: Vec<i64> = line.split('\t').map(|f| f.parse().unwrap()).collect();
    let (end, again, after_two) = (v[0], v[1], v[2]);
    assert!(again <= 5, "said again: onsets {again} ms apart");
    assert!(
        after_two * 50 <= end,
        "after two sentences: onsets {after_two} ms apart in {end} ms"
    );
}

#[test]
fn voices_are_listed_and_an_unknown_one_names_the_installed() {
    let voices = espeak::voices().unwrap();
    assert!(voices.len() > 50, "{} voices", voices.len());
    for wanted in ["en-us", "it", "gmw/en-US"] {
        assert!(voices.iter().any(|v| v.answers_to(wanted)), "{wanted}");
    }
    let options = SynthOptions {
        voice: "xx-nowhere".into(),
        ..SynthOptions::default()
    };
    let e = espeak::synthesize("hello", &options, &mut |_, _| Flow::Continue).unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("xx-nowhere") && message.contains("en-us") && message.contains(", it,"),
        "{message}"
    );
}

#[test]
fn rate_and_pitch_change_the_speech_and_are_range_checked() {
    let length = |rate: u32| {
        let mut n = 0;
        let options = SynthOptions {
            rate,
            ..SynthOptions::default()
        };
        espeak::synthesize(CORPUS_SENTENCE, &options, &mut |s, _| {
            n += s.len();
            Flow::Continue
        })
        .unwrap();
        n
    };
    let (slow, fast) = (length(100), length(300));
    assert!(
        slow > fast * 2,
        "rate 100: {slow} samples, rate 300: {fast}"
    );
    for (rate, pitch) in [(79, 50), (451, 50), (175, 101)] {
        let options = SynthOptions {
            rate,
            pitch,
            ..SynthOptions::default()
        };
        assert!(espeak::synthesize("a", &options, &mut |_, _| Flow::Continue).is_err());
    }
}

#[test]
fn a_sink_that_stops_stops_the_synthesis() {
    let mut chunks = 0;
    let s = espeak::synthesize(
        &CORPUS_SENTENCE.repeat(20),
        &SynthOptions::default(),
        &mut |_, _| {
            chunks += 1;
            if chunks == 3 {
                Flow::Stop
            } else {
                Flow::Continue
            }
        },
    )
    .unwrap();
    assert!(s.stopped);
    assert_eq!(chunks, 3);
    // Nothing of the stopped clause is left for the next call (espeak-ng
    // keeps it in its translator; `synthesize` takes it out).
    assert_eq!(
        espeak::text_to_phonemes("disposed", "en-us").unwrap(),
        [vec!["d", "ɪ", "s", "p", "oʊ", "z", "d"]]
    );
}

#[test]
fn words_become_ipa_phonemes() {
    let words = espeak::text_to_phonemes("disposed young man", "en-us").unwrap();
    assert_eq!(
        words,
        [
            vec!["d", "ɪ", "s", "p", "oʊ", "z", "d"],
            vec!["j", "ʌ", "ŋ"],
            vec!["m", "æ", "n"]
        ]
    );
}
