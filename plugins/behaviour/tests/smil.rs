//! The SMIL-Agent subset over the corpus scripts, with a speaker whose
//! timing is known: every word takes 250 ms.

use fap_behaviour::smil::{
    GAZE_TURN_DEGREES, Schedule, Script, SmilError, SmilSource, Speaker, Spoken, Target,
};
use fap_source::{Audio, FapFrame, FapSource, Pull, SourceError};

const WORD_US: i64 = 250_000;

/// Speaks every word in 250 ms: FAP 3 at 100 and viseme 10 throughout,
/// 1 kHz mono sound of the same length; it notes what it was asked.
#[derive(Default)]
struct Words {
    said: Vec<(String, Option<String>)>,
}

impl Speaker for Words {
    fn speak(
        &mut self,
        text: &str,
        language: Option<&str>,
        fps: f64,
    ) -> Result<Spoken, SourceError> {
        self.said
            .push((text.to_string(), language.map(str::to_string)));
        let d = words(text) as i64 * WORD_US;
        let period = (1e6 / fps) as i64;
        let frames = (0..d / period)
            .map(|k| {
                let mut f = FapFrame {
                    time_us: k * period,
                    ..FapFrame::default()
                };
                f.set(3, 100.0).unwrap();
                f.mask.set(1, true);
                f.viseme.select1 = 10;
                f.viseme.blend = 63;
                f
            })
            .collect();
        Ok(Spoken {
            frames,
            audio: Some(Audio::Pcm {
                sample_rate: 1000,
                channels: 1,
                samples: vec![1; (d / 1000) as usize],
            }),
        })
    }
}

fn words(text: &str) -> usize {
    text.split_whitespace().count()
}

fn corpus_script(name: &str) -> Option<(String, String)> {
    let root = facekit_test_support::corpus::root("smil")?;
    let path = root.join("behaviour").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    Some((text, path.display().to_string()))
}

fn schedule(name: &str) -> Option<(Schedule, Words)> {
    let (text, path) = corpus_script(name)?;
    let script = Script::parse(&text, &path).unwrap();
    let mut speaker = Words::default();
    let s = script.schedule(&mut speaker, 25.0).unwrap();
    Some((s, speaker))
}

fn eyes(yaw: f64) -> Target {
    Target::Eyes { yaw, pitch: 0.0 }
}

fn span<T: Clone>(t: &fap_behaviour::smil::Timed<T>) -> (i64, i64) {
    (t.begin_us, t.end_us)
}

#[test]
fn every_corpus_script_loads() {
    let Some(root) = facekit_test_support::corpus::root("smil") else {
        return;
    };
    let mut n = 0;
    for e in std::fs::read_dir(root.join("behaviour")).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "smil") {
            let text = std::fs::read_to_string(&path).unwrap();
            let mut source = SmilSource::load(
                &text,
                &path.display().to_string(),
                &mut Words::default(),
                25.0,
            )
            .unwrap();
            let mut frames = 0;
            while let Pull::Frame(f) = source.pull().unwrap() {
                f.validate().unwrap();
                frames += 1;
            }
            assert!(frames > 0, "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 6, "{n} scripts");
}

#[test]
fn action_only_scripts_follow_their_durations() {
    let Some((s, _)) = schedule("actionOnlySeq.smil") else {
        return;
    };
    let a = GAZE_TURN_DEGREES * 0.5;
    assert_eq!(s.actions.len(), 2);
    assert_eq!(
        (span(&s.actions[0]), s.actions[0].what),
        ((0, 2_000_000), eyes(a))
    );
    assert_eq!(
        (span(&s.actions[1]), s.actions[1].what),
        ((2_000_000, 4_000_000), eyes(-a))
    );
    assert_eq!(s.end_us, 4_000_000);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // The eyes reach the left, then the right.
    let deg = |f: FapFrame| f.get(23).unwrap() as f64 / (1e5 * std::f64::consts::PI / 180.0);
    assert!((deg(s.frame_at(1_000_000)) - a).abs() < 1e-3);
    assert!((deg(s.frame_at(3_000_000)) + a).abs() < 1e-3);
    assert_eq!(s.frame_at(4_500_000).get(23), Some(0.0), "and come back");
}

#[test]
fn speech_affect_and_gaze_span_the_speech() {
    let Some((s, speaker)) = schedule("simpleEnglish.smil") else {
        return;
    };
    let d = words(&speaker.said[0].0) as i64 * WORD_US;
    assert_eq!(speaker.said.len(), 1);
    assert_eq!(speaker.said[0].1.as_deref(), Some("english"));
    assert!(speaker.said[0].0.starts_with("I'm sorry to tell you"));
    assert_eq!((s.speeches[0].begin_us, s.speeches[0].end_us), (0, d));
    assert_eq!(s.affects.len(), 1);
    assert_eq!(
        (span(&s.affects[0]), s.affects[0].what.expression),
        ((0, d), 2)
    );
    assert_eq!(
        (span(&s.actions[0]), s.actions[0].what),
        ((0, d), eyes(GAZE_TURN_DEGREES * 0.7))
    );
    let mid = s.frame_at(d / 2);
    assert_eq!(mid.get(3), Some(100.0), "the speaker's mouth");
    assert_eq!(
        (mid.expression.select1, mid.expression.intensity1),
        (2, 50),
        "sadness"
    );
    assert!(mid.get(23).unwrap() > 30_000.0, "looking left");
    let after = s.frame_at(d + 1_000_000);
    assert_eq!(after.get(3), None, "no speech after its end");
    assert_eq!(after.expression.intensity1, 0);
    // The sound is the speech's, where it is.
    let Some(Audio::Pcm { samples, .. }) = s.audio() else {
        panic!("no sound")
    };
    assert_eq!(samples.len() as i64, d / 1000);
}

#[test]
fn marks_time_expressions_gaze_and_head() {
    let Some((s, speaker)) = schedule("withMarks.smil") else {
        return;
    };
    // Segments between the marks, spoken one by one.
    let seg: Vec<i64> = speaker
        .said
        .iter()
        .map(|(t, _)| words(t) as i64 * WORD_US)
        .collect();
    assert_eq!(seg.len(), 3);
    assert!(
        speaker.said[1]
            .0
            .starts_with("what we call angina pectoris")
    );
    let (m1, m2, m3) = (0, seg[0], seg[0] + seg[1]);
    assert_eq!(
        s.speeches[0].marks,
        [
            ("*1*".to_string(), m1),
            ("*2*".to_string(), m2),
            ("*3*".to_string(), m3)
        ]
    );
    let end = seg.iter().sum::<i64>();
    assert_eq!(s.speeches[0].end_us, end);
    let affects: Vec<_> = s
        .affects
        .iter()
        .map(|a| (span(a), a.what.expression))
        .collect();
    assert_eq!(
        affects,
        [((0, m2), 1), ((m2, i64::MAX), 3)],
        "SmileOpen, then Anger frozen"
    );
    assert_eq!(s.actions.len(), 2);
    assert_eq!(
        (span(&s.actions[0]), s.actions[0].what),
        ((m1, m2), eyes(GAZE_TURN_DEGREES * 0.5))
    );
    assert_eq!(
        (span(&s.actions[1]), s.actions[1].what),
        (
            (m2, m3),
            Target::Head {
                pitch: 15.0,
                yaw: 0.0,
                roll: 5.0
            }
        )
    );
    let head = s.frame_at((m2 + m3) / 2);
    let au = |deg: f64| (deg * 1e5 * std::f64::consts::PI / 180.0) as f32;
    assert!((head.get(48).unwrap() - au(15.0)).abs() < 1.0);
    assert!((head.get(50).unwrap() - au(5.0)).abs() < 1.0);
    // Anger holds past the speech (fill="freeze").
    let late = s.frame_at(end + 2_000_000);
    assert_eq!(
        (late.expression.select1, late.expression.intensity1),
        (3, 50)
    );
}

#[test]
fn italian_marks_and_languages() {
    let Some((s, speaker)) = schedule("italian.smil") else {
        return;
    };
    assert!(
        speaker
            .said
            .iter()
            .all(|(_, l)| l.as_deref() == Some("italian"))
    );
    let seg: Vec<i64> = speaker
        .said
        .iter()
        .map(|(t, _)| words(t) as i64 * WORD_US)
        .collect();
    assert_eq!(seg.len(), 2);
    let affects: Vec<_> = s
        .affects
        .iter()
        .map(|a| (span(a), a.what.expression))
        .collect();
    assert_eq!(affects, [((0, seg[0]), 1), ((seg[0], seg[0] + seg[1]), 3)]);
}

#[test]
fn sequences_delays_and_recorded_speech() {
    let Some((s, speaker)) = schedule("withSilent.smil") else {
        return;
    };
    let d: Vec<i64> = speaker
        .said
        .iter()
        .map(|(t, _)| words(t) as i64 * WORD_US)
        .collect();
    assert_eq!(
        speaker
            .said
            .iter()
            .map(|(t, _)| t.as_str())
            .collect::<Vec<_>>(),
        [
            "Out!",
            "Of the house",
            "from this way please.",
            "I said out!"
        ]
    );
    let out3 = d[0] + 1_000_000;
    let par2 = out3 + d[1] + d[2] + 2_000_000;
    let spans: Vec<_> = s.speeches.iter().map(|x| (x.begin_us, x.end_us)).collect();
    assert_eq!(
        spans,
        [(0, d[0]), (out3, out3 + d[1] + d[2]), (par2, par2 + d[3])]
    );
    assert_eq!(s.speeches[1].marks, [("*1*".to_string(), out3 + d[1])]);
    assert_eq!(s.end_us, par2 + d[3]);

    let Some((s, _)) = schedule("externalWav.smil") else {
        return;
    };
    assert!(
        s.warnings
            .iter()
            .any(|w| w.message.contains("recorded file") && w.at.line == 3),
        "{:?}",
        s.warnings
    );
    assert_eq!(s.actions.len(), 2);
    assert_eq!(
        s.actions[1].what,
        Target::Head {
            pitch: 1.0,
            yaw: 0.0,
            roll: 3.0
        }
    );
}

#[test]
fn unknown_elements_are_warnings_at_their_line_and_column() {
    let text = "<par>\n  <speech id=\"a\" voice=\"x\">Hello there.</speech>\n    <gesture type=\"wave\"/>\n  <action channel=\"alice-hands\" action-type=\"turning\"><parameter>LookLeft</parameter></action>\n  <speech-animation affect=\"Bored\" content-id=\"a\"/>\n  <action channel=\"alice-eyes\" action-type=\"turning\" content-id=\"nobody\"><parameter>LookUp</parameter></action>\n</par>";
    let script = Script::parse(text, "t.smil").unwrap();
    let w: Vec<String> = script.warnings().iter().map(|w| w.to_string()).collect();
    assert!(w[0].starts_with("2:18: attribute `voice`"), "{w:?}");
    assert!(w[1].starts_with("3:5: unknown element <gesture>"), "{w:?}");
    assert!(
        w[2].starts_with("4:3: action channel `alice-hands`"),
        "{w:?}"
    );
    assert!(w[3].starts_with("5:21: affect `Bored`"), "{w:?}");
    let s = script.schedule(&mut Words::default(), 25.0).unwrap();
    assert!(
        s.warnings
            .last()
            .unwrap()
            .to_string()
            .starts_with("6:3: content-id `nobody`")
    );
    assert!(s.actions.is_empty() && s.affects.is_empty());
}

#[test]
fn malformed_scripts_are_errors_at_their_line_and_column() {
    let cases = [
        (
            "<par>\n  <speech>Hi</speach>\n</par>",
            (2, 13),
            "not well-formed XML",
        ),
        (
            "<seq>\n <action channel=\"alice-eyes\" action-type=\"turning\" dur=\"two\"><parameter>LookLeft</parameter></action></seq>",
            (2, 53),
            "`dur` is `two`",
        ),
        (
            "<par>\n<action channel=\"alice-eyes\" action-type=\"turning\" intensity=\"7\"><parameter>LookLeft</parameter></action></par>",
            (2, 52),
            "`intensity` is `7`",
        ),
        (
            "<par><action channel=\"alice-head\" action-type=\"pointing\">\n<parameter>1</parameter><parameter>x</parameter><parameter>3</parameter></action></par>",
            (2, 25),
            "not an angle",
        ),
        ("", (1, 1), "not well-formed XML"),
    ];
    for (text, (line, column), what) in cases {
        let e = Script::parse(text, "bad.smil").unwrap_err();
        assert_eq!((e.at.line, e.at.column), (line, column), "{e}");
        assert!(e.message.contains(what), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("bad.smil:{line}:{column}: ")),
            "{e}"
        );
        // Through the source: malformed, the typed error behind it.
        let err = SmilSource::load(text, "bad.smil", &mut Words::default(), 25.0)
            .err()
            .unwrap();
        let SourceError::Malformed(cause) = err else {
            panic!("{err}")
        };
        assert_eq!(cause.downcast_ref::<SmilError>(), Some(&e));
    }
}

#[test]
fn the_source_seeks_exactly_and_ends_after_the_last_fall() {
    let Some((text, path)) = corpus_script("withMarks.smil") else {
        return;
    };
    let mut a = SmilSource::load(&text, &path, &mut Words::default(), 25.0).unwrap();
    let mut all = Vec::new();
    while let Pull::Frame(f) = a.pull().unwrap() {
        all.push(f);
    }
    let end = a.schedule().end_us;
    assert_eq!(a.info().duration_us, Some(all.len() as i64 * 40_000));
    assert!(all.last().unwrap().time_us >= end);
    a.seek(1_000_000).unwrap();
    let Pull::Frame(f) = a.pull().unwrap() else {
        panic!()
    };
    assert_eq!(f, all[25]);
}
