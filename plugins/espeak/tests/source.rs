//! EspeakSource: frames in sync with the speech, streaming, expressions at
//! marks, seeded life, other languages.

use fap_espeak::{EspeakSource, Utterance};
use fap_lipsync::{Alphabet, VisemeClass, viseme_of};
use fap_plugin::{Audio, FapFrame, FapSource, Pull, SourceError};

use crate::common::{CORPUS_SENTENCE, frames_of, speak};

fn utterance(text: &str) -> Utterance {
    Utterance {
        text: text.into(),
        ..Utterance::default()
    }
}

fn pcm(source: &mut EspeakSource) -> (u32, u16, Vec<i16>) {
    match source.audio().unwrap() {
        Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        }) => (sample_rate, channels, samples),
        other => panic!("expected PCM, got {other:?}"),
    }
}

#[test]
fn the_audio_is_22050_hz_mono_and_as_long_as_the_frames() {
    let (mut source, frames) = speak(&utterance(CORPUS_SENTENCE));
    let (rate, channels, samples) = pcm(&mut source);
    assert_eq!((rate, channels), (22_050, 1));
    // The first synthesis of a process is 44,498 samples (the corpus test
    // checks it in a fresh process); a later one is within a few ms.
    assert!(
        (samples.len() as i64 - 44_498).abs() < 44_498 / 50,
        "{} samples",
        samples.len()
    );
    let audio_us = samples.len() as i64 * 1_000_000 / 22_050;
    // The frames cover the audio: the last frame is at or after its end
    // (the track closes on silence), and not more than the closing tail.
    let last = frames.last().unwrap().time_us;
    assert!(
        last >= audio_us - 40_000,
        "last frame {last} µs, audio {audio_us} µs"
    );
    assert!(
        last <= audio_us + 400_000,
        "last frame {last} µs, audio {audio_us} µs"
    );
    // Frames are at 25 fps from 0.
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.time_us, k as i64 * 40_000);
    }
}

/// The weight FAP 1 of `f` gives `class`.
fn weight(f: &FapFrame, class: VisemeClass) -> f32 {
    let v = f.viseme;
    let blend = f32::from(v.blend) / 63.0;
    let mut w = 0.0;
    if v.select1 == class.number() {
        w += blend;
    }
    if v.select2 == class.number() {
        w += 1.0 - blend;
    }
    w
}

/// When `class` becomes the stronger viseme (its FAP 1 weight crosses
/// one half), from `from_us` on, linear between frames.
fn viseme_onset(
    frames: &[FapFrame],
    class: VisemeClass,
    from_us: i64,
    until_us: i64,
) -> Option<i64> {
    let start = frames.iter().position(|f| f.time_us >= from_us)?;
    let k = start
        + frames[start..]
            .iter()
            .take_while(|f| f.time_us <= until_us)
            .position(|f| weight(f, class) >= 0.5)?;
    if k == 0 {
        return Some(frames[0].time_us);
    }
    let (a, b) = (&frames[k - 1], &frames[k]);
    let (wa, wb) = (weight(a, class), weight(b, class));
    let x = if wb > wa { (0.5 - wa) / (wb - wa) } else { 1.0 };
    Some(a.time_us + (f64::from(x) * (b.time_us - a.time_us) as f64).round() as i64)
}

/// (phonemes checked, those whose viseme never became the stronger one
/// during them, those whose viseme did but not within one frame).
fn onsets_within_one_frame(coarticulation: bool) -> (usize, usize, Vec<String>) {
    let (source, frames) = speak(&Utterance {
        coarticulation,
        ..utterance(CORPUS_SENTENCE)
    });
    let frame_us = 40_000;
    let mut checked = 0;
    let mut unreached = 0;
    let mut misses = Vec::new();
    let mut previous = VisemeClass::Silence;
    for p in source.phonemes() {
        let class = viseme_of(Alphabet::Ipa, &p.phoneme).unwrap();
        let long_enough = p.end_us - p.start_us >= 2 * frame_us;
        if class != VisemeClass::Silence && class != previous && long_enough {
            checked += 1;
            match viseme_onset(&frames, class, p.start_us - 2 * frame_us, p.end_us) {
                Some(t) if (t - p.start_us).abs() <= frame_us => {}
                None => unreached += 1,
                found => misses.push(format!(
                    "{} at {} µs: viseme at {found:?}",
                    p.phoneme, p.start_us
                )),
            }
        }
        previous = class;
    }
    (checked, unreached, misses)
}

#[test]
fn viseme_onsets_lie_within_one_frame_of_phoneme_onsets() {
    // Every phoneme of at least two frames that changes the viseme: its
    // viseme becomes the stronger one within one frame of its onset. With
    // keyframe blending every such viseme is reached; with dominance
    // coarticulation a weak consonant may stay under a strong neighbour
    // (that is coarticulation), but most are reached, and those on time.
    for coarticulation in [false, true] {
        let (checked, unreached, misses) = onsets_within_one_frame(coarticulation);
        assert!(checked >= 10, "only {checked} phonemes checked");
        let allowed = if coarticulation { checked / 5 } else { 0 };
        assert!(
            unreached <= allowed,
            "coarticulation {coarticulation}: {unreached} of {checked} visemes never shown"
        );
        assert!(
            misses.is_empty(),
            "coarticulation {coarticulation}: {misses:#?}"
        );
    }
}

#[test]
fn frames_come_before_the_synthesis_of_a_long_text_ends() {
    let text = CORPUS_SENTENCE.repeat(30);
    let mut source = EspeakSource::new(&utterance(&text)).unwrap();
    let started = std::time::Instant::now();
    let first = loop {
        match source.pull().unwrap() {
            Pull::Frame(f) => break f,
            Pull::Pending => std::thread::sleep(std::time::Duration::from_micros(100)),
            Pull::End => panic!("no frame"),
        }
    };
    // About 60 s of speech, of which the first frame is ready while
    // espeak-ng is still synthesising.
    assert_eq!(first.time_us, 0);
    assert!(
        !source.is_synthesised(),
        "synthesis was over after {:?}",
        started.elapsed()
    );
    let (rest, _) = frames_of(&mut source);
    let (_, _, samples) = pcm(&mut source);
    assert!(samples.len() > 22_050 * 45, "{} samples", samples.len());
    assert!(rest.len() as i64 * 40_000 >= samples.len() as i64 * 1_000_000 / 22_050 - 80_000);
}

#[test]
fn ssml_marks_named_after_expressions_become_fap_2() {
    let ssml = r#"<speak>I am <mark name="joy"/>so happy to see you. <mark name="chapter"/>But now <mark name="sadness"/>I must go.</speak>"#;
    let (source, frames) = speak(&Utterance {
        text: ssml.into(),
        ssml: true,
        ..Utterance::default()
    });
    let cues = source.expression_cues();
    assert_eq!(
        cues.iter().map(|c| c.expression).collect::<Vec<_>>(),
        [1, 2],
        "{cues:?}"
    );
    assert!(cues[0].time_us > 0 && cues[1].time_us > cues[0].time_us);
    // No expression before the first mark; joy after it; sadness at the end.
    let at = |t: i64| frames.iter().find(|f| f.time_us >= t).unwrap();
    assert!(!at(0).mask.contains(2));
    let joy = at(cues[0].time_us + 400_000);
    assert!(joy.mask.contains(2));
    assert_eq!((joy.expression.select1, joy.expression.intensity1), (1, 50));
    let sad = frames.last().unwrap();
    assert_eq!((sad.expression.select1, sad.expression.intensity1), (2, 50));
    // The mark that names no expression changed nothing; the SSML tags
    // were not spoken: "speak" and "mark" are no words here.
    assert!(
        source
            .events()
            .iter()
            .filter(|e| matches!(e.kind, fap_espeak::espeak::EventKind::Word { .. }))
            .count()
            <= 12
    );
}

#[test]
fn prosody_in_ssml_changes_the_timing() {
    let plain = speak(&Utterance {
        text: format!("<speak>{CORPUS_SENTENCE}</speak>"),
        ssml: true,
        ..Utterance::default()
    })
    .0;
    let slow = speak(&Utterance {
        text: format!(r#"<speak><prosody rate="50%">{CORPUS_SENTENCE}</prosody></speak>"#),
        ssml: true,
        ..Utterance::default()
    })
    .0;
    let end = |s: &EspeakSource| s.phonemes().last().unwrap().end_us;
    assert!(
        end(&slow) > end(&plain) * 3 / 2,
        "{} vs {}",
        end(&slow),
        end(&plain)
    );
}

#[test]
fn blinks_and_head_motion_follow_the_seed_and_can_be_off() {
    let text = "One, two, three, four, five, six, seven, eight, nine, ten.";
    let run = |seed: u64, on: bool| {
        speak(&Utterance {
            seed,
            blinks: on,
            head_motion: on,
            ..utterance(text)
        })
        .1
    };
    let faps = |frames: &[FapFrame]| -> Vec<[u32; 5]> {
        frames
            .iter()
            .map(|f| [19, 21, 48, 49, 50].map(|n| f.get(n).unwrap_or(0.0).to_bits()))
            .collect()
    };
    let (a, b, c) = (run(5, true), run(5, true), run(6, true));
    // Blinks and head are a function of the seed and the frame time; the
    // speech of a later synthesis in one process may end a frame earlier or
    // later (see EspeakSource), so the frames they share are compared.
    let n = a.len().min(b.len()).min(c.len());
    assert!(
        a.len().abs_diff(b.len()) <= 2,
        "{} and {} frames",
        a.len(),
        b.len()
    );
    assert_eq!(
        faps(&a[..n]),
        faps(&b[..n]),
        "the same seed gives the same blinks and head"
    );
    assert_ne!(faps(&a[..n]), faps(&c[..n]), "another seed gives others");
    assert!(
        a.iter().any(|f| f.get(19).unwrap() > 1000.0),
        "a full blink in ~4 s"
    );
    assert!(
        a.iter().any(|f| f.get(49).unwrap().abs() > 500.0),
        "the head moves"
    );
    let off = run(5, false);
    assert!(
        off.iter()
            .all(|f| !f.mask.contains(19) && !f.mask.contains(48))
    );
}

#[test]
fn italian_speaks_with_its_own_phonemes() {
    // From corpus/behaviour/italian.smil.
    let text = "Hai partecipato molto attivamente alla discussione, con molti interventi verbali.";
    let (it, frames) = speak(&Utterance {
        voice: "it".into(),
        ..utterance(text)
    });
    let (en, _) = speak(&utterance(text));
    let names = |s: &EspeakSource| {
        s.phonemes()
            .iter()
            .map(|p| p.phoneme.clone())
            .collect::<Vec<_>>()
    };
    let (it_names, en_names) = (names(&it), names(&en));
    assert_ne!(it_names, en_names);
    // Italian's trilled r and its pure vowels; English reads the same
    // letters with its approximant ɹ (alone or in r-coloured vowels) and
    // diphthongs.
    let english = |p: &String| p.contains('ɹ') || p.contains('ɚ') || p == "oʊ" || p == "aɪ";
    assert!(it_names.iter().any(|p| p == "r"), "{it_names:?}");
    assert!(!it_names.iter().any(english), "{it_names:?}");
    assert!(en_names.iter().any(english), "{en_names:?}");
    assert!(
        it.unknown_phonemes().is_empty(),
        "{:?}",
        it.unknown_phonemes()
    );
    // And the mouth moves through the open vowels.
    assert!(
        frames
            .iter()
            .any(|f| f.viseme.select1 == VisemeClass::Aa.number())
    );
}

#[test]
fn stopping_mid_sentence_ends_soon_with_a_neutral_mouth() {
    let mut source = EspeakSource::new(&utterance(&CORPUS_SENTENCE.repeat(10))).unwrap();
    let mut frames = Vec::new();
    while frames.len() < 20 {
        match source.pull().unwrap() {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => std::thread::sleep(std::time::Duration::from_micros(200)),
            Pull::End => panic!("ended after {} frames", frames.len()),
        }
    }
    source.stop();
    let (rest, _) = frames_of(&mut source);
    // The track's release (120 ms): at most 3 frames, the last neutral.
    assert!(rest.len() <= 4, "{} frames after stop", rest.len());
    let last = rest.last().unwrap_or(frames.last().unwrap());
    let v = last.viseme;
    assert!(
        v.select1 == 0 && v.blend == 63 || v.select2 == 0 && v.blend == 0,
        "{v:?}"
    );
}

#[test]
fn bad_configurations_are_refused_before_anything_is_said() {
    let e = EspeakSource::new(&Utterance {
        voice: "xx-nowhere".into(),
        ..utterance("hi")
    })
    .err()
    .unwrap();
    assert!(
        matches!(&e, SourceError::InvalidConfig(m) if m.contains("xx-nowhere") && m.contains("en-us")),
        "{e}"
    );
    let e = EspeakSource::new(&Utterance {
        rate: 20,
        ..utterance("hi")
    })
    .err()
    .unwrap();
    assert!(
        matches!(&e, SourceError::InvalidConfig(m) if m.contains("rate")),
        "{e}"
    );
    let e = EspeakSource::new(&utterance(&"a".repeat(fap_espeak::MAX_TEXT_BYTES + 1)))
        .err()
        .unwrap();
    assert!(matches!(e, SourceError::InvalidConfig(_)));
}

#[test]
fn the_phonemiser_gives_ipa_words() {
    use fap_lipsync::readers::Phonemiser;
    let mut p = fap_espeak::EspeakPhonemiser::new("en-us").unwrap();
    assert_eq!(p.alphabet(), Alphabet::Ipa);
    assert_eq!(p.phonemise("young").unwrap(), ["j", "ʌ", "ŋ"]);
    let mut it = fap_espeak::EspeakPhonemiser::new("it").unwrap();
    assert_eq!(it.phonemise("ciao").unwrap(), ["tʃ", "a", "o"]);
    assert!(fap_espeak::EspeakPhonemiser::new("xx-nowhere").is_err());
}
