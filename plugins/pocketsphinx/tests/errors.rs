//! Bad input: typed errors, never a panic.

use std::path::Path;

use crate::common::*;
use fap_pocketsphinx::{Models, Pronunciations, Recogniser, RecogniserError, phone_grammar};

#[test]
fn empty_audio_is_an_error() {
    let mut r = recogniser();
    let e = r.recognise(&[]).unwrap_err();
    assert!(
        matches!(e, RecogniserError::TooLittleAudio { samples: 0 }),
        "{e}"
    );
    let e = r.align(&[0; 100], "hello").unwrap_err();
    assert!(
        matches!(e, RecogniserError::TooLittleAudio { samples: 100 }),
        "{e}"
    );
    assert!(e.to_string().contains("at least 800"), "{e}");
}

#[test]
fn an_unknown_word_is_named_with_its_place() {
    let mut r = recogniser();
    let pcm = vec![0i16; 16_000];
    let e = r.align(&pcm, "he was\nnot an zqxwv, man").unwrap_err();
    match &e {
        RecogniserError::UnknownWord {
            word, line, column, ..
        } => {
            assert_eq!((word.as_str(), *line, *column), ("zqxwv", 2, 8));
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("\"zqxwv\"") && msg.contains("line 2, column 8"),
        "{msg}"
    );
    assert!(msg.contains("cmudict-en-us.dict"), "{msg}");
}

#[test]
fn an_empty_transcript_is_an_error() {
    let mut r = recogniser();
    let e = r.align(&[0; 16_000], " ... -- ").unwrap_err();
    assert!(matches!(e, RecogniserError::EmptyTranscript), "{e}");
}

#[test]
fn a_missing_model_names_the_debian_package() {
    let e = Recogniser::new(Models::in_dir(Path::new("/nonexistent/models")))
        .err()
        .expect("refused");
    assert!(matches!(e, RecogniserError::MissingModel { .. }), "{e}");
    assert!(e.to_string().contains("pocketsphinx-en-us"), "{e}");
    // The acoustic model there, the phonetic language model not.
    let mut models = Models::debian();
    models.phone_lm = "/nonexistent/en-us-phone.lm.bin".into();
    let e = Recogniser::new(models)
        .unwrap()
        .recognise(&[0; 16_000])
        .unwrap_err();
    assert!(
        e.to_string().contains("/nonexistent/en-us-phone.lm.bin"),
        "{e}"
    );
    assert!(
        e.to_string().contains("apt-get install pocketsphinx-en-us"),
        "{e}"
    );
}

/// Audio that cannot hold the transcript (half a second of near-silence for
/// a long sentence) is an error, not an empty or invented alignment.
#[test]
fn audio_that_does_not_fit_is_an_error() {
    let mut r = recogniser();
    let pcm: Vec<i16> = (0..8_000).map(|i| ((i * 7919) % 13) as i16 - 6).collect();
    let text =
        "he was not an ill disposed young man and she was not an ill disposed young woman either";
    match r.align(&pcm, text) {
        Err(RecogniserError::NoAlignment { phones }) => assert!(phones > 50),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_bad_dictionary_line_is_located() {
    let e = Pronunciations::parse("hello HH AH L OW\nworld W ER L DX\n", Path::new("d.dict"))
        .err()
        .expect("refused");
    assert_eq!(
        e.to_string(),
        "d.dict, line 2, column 14: an ARPAbet phone of the acoustic model was expected, found \"DX\""
    );
    let e = Pronunciations::parse("lonely\n", Path::new("d.dict"))
        .err()
        .expect("refused");
    assert!(
        e.to_string()
            .starts_with("d.dict, line 1, column 7: the word \"lonely\" has no phones"),
        "{e}"
    );
}

#[test]
fn transcripts_become_phone_grammars() {
    let d = Pronunciations::parse(
        "ill IH L\ndisposed D IH S P OW Z D\nwas W AA Z\nwas(2) W AH Z\ndon't D OW N T\n",
        Path::new("d.dict"),
    )
    .unwrap();
    let words = d.transcribe("\"Was ill-disposed,\" (don't)").unwrap();
    let texts: Vec<&str> = words.iter().map(|w| w.text.as_str()).collect();
    assert_eq!(texts, ["was", "ill", "disposed", "don't"]);
    assert_eq!(
        phone_grammar(&words),
        "#JSGF V1.0;\ngrammar align;\npublic <s> = ( w_ aa_ z_ | w_ ah_ z_ ) ih_ l_ d_ ih_ s_ p_ ow_ z_ d_ d_ ow_ n_ t_ ;\n"
    );
}
