//! PhonemeTrackSource: streaming, interruption, unknowns, outputs.

use fap_lipsync::coart::{LOW_LEVEL_FAPS, shown_weights};
use fap_lipsync::{
    Alphabet, LipSyncError, LipSyncOptions, OnUnknown, PhonemeTrackSource, TimedPhoneme,
    VisemeClass,
};
use fap_source::{FapSource, Pull};

use crate::common::{drain, track};

const WORD: &[(i64, i64, &str)] = &[(100, 180, "M"), (180, 420, "AE1"), (420, 500, "P")];

#[test]
fn frames_are_on_the_frame_grid_and_end_neutral() {
    let mut t = track(Alphabet::Arpabet, LipSyncOptions::at_fps(25.0), WORD);
    let frames = drain(&mut t);
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.time_us, k as i64 * 40_000);
        assert!(f.mask.contains(1));
        assert_eq!(f.mask.iter().count(), 1, "FAP 1 only by default");
    }
    // 500 ms of speech + 300 ms closing = 800 ms: frames 0..=20.
    assert_eq!(frames.len(), 21);
    assert_eq!(t.info().duration_us, Some(840_000));
    let last = frames.last().unwrap().viseme;
    assert_eq!(shown_weights(&last)[0], 1.0, "{last:?}");
    assert_eq!(frames[0].viseme.select1, 0, "starts neutral");
    // The vowel's middle shows aa, the bilabials close the lips.
    assert_eq!(frames[7].viseme.select1, VisemeClass::Aa.number());
    assert_eq!(frames[12].viseme.select1, VisemeClass::Pp.number());
}

#[test]
fn pushed_phonemes_stream_with_pending_until_the_lookahead_is_covered() {
    let whole = drain(&mut track(
        Alphabet::Arpabet,
        LipSyncOptions::default(),
        WORD,
    ));
    let mut t = PhonemeTrackSource::new(Alphabet::Arpabet, LipSyncOptions::default()).unwrap();
    assert_eq!(t.pull().unwrap(), Pull::Pending);
    let mut got = Vec::new();
    for &(s, e, p) in WORD {
        t.push(TimedPhoneme::new(s * 1000, e * 1000, p)).unwrap();
        while let Pull::Frame(f) = t.pull().unwrap() {
            // Never a frame whose window reaches past what was pushed.
            assert!(f.time_us + t.lookahead_us() <= e * 1000);
            got.push(f);
        }
        assert_eq!(t.pull().unwrap(), Pull::Pending);
    }
    assert_eq!(
        got.len(),
        6,
        "0..=200 ms are covered by 500 ms less the 300 ms window"
    );
    t.finish();
    got.extend(drain(&mut t));
    assert_eq!(got, whole, "streamed frames equal the whole track's");
}

#[test]
fn stop_ends_within_one_frame_and_returns_to_neutral_smoothly() {
    let options = LipSyncOptions::default();
    let mut t = track(
        Alphabet::Arpabet,
        options,
        &[(0, 600, "AA1"), (600, 1200, "IY1"), (1200, 1800, "UW1")],
    );
    let mut before = Vec::new();
    for _ in 0..8 {
        let Pull::Frame(f) = t.pull().unwrap() else {
            panic!()
        };
        before.push(f);
    }
    let last = shown_weights(&before.last().unwrap().viseme);
    assert!(last[10] > 0.9, "speaking aa: {last:?}");
    t.stop();
    assert_eq!(
        t.push(TimedPhoneme::new(2_000_000, 2_100_000, "P")),
        Err(LipSyncError::Finished)
    );
    let after = drain(&mut t);
    // release 120 ms at 25 fps: 3 frames, the last neutral, then End.
    assert_eq!(after.len(), 3);
    assert_eq!(
        after[0].time_us,
        8 * 40_000,
        "the next frame already releases"
    );
    let neutral: Vec<f32> = after.iter().map(|f| shown_weights(&f.viseme)[0]).collect();
    assert!(neutral.windows(2).all(|w| w[1] > w[0]), "{neutral:?}");
    assert_eq!(*neutral.last().unwrap(), 1.0);
    // Smooth: no step larger than the raised cosine's steepest (about 0.5 for three frames).
    let mut prev = last;
    for f in &after {
        let w = shown_weights(&f.viseme);
        let step: f32 = w.iter().zip(&prev).map(|(a, b)| (a - b).abs()).sum::<f32>() / 2.0;
        assert!(step <= 0.55, "step {step}");
        // Nothing of the later vowels (i, u) ever shows.
        assert_eq!(w[12] + w[14], 0.0);
        prev = w;
    }
    assert_eq!(t.pull().unwrap(), Pull::End);
}

#[test]
fn stop_while_pending_streams_out_the_release() {
    let mut t = PhonemeTrackSource::new(Alphabet::Ipa, LipSyncOptions::default()).unwrap();
    t.push(TimedPhoneme::new(0, 900_000, "ɑː")).unwrap();
    let mut n = 0;
    while let Pull::Frame(_) = t.pull().unwrap() {
        n += 1;
    }
    assert_eq!(n, 16, "0..=600 ms");
    t.stop();
    let rest = drain(&mut t);
    assert_eq!(rest.len(), 3);
    assert_eq!(rest[0].time_us, 16 * 40_000);
}

#[test]
fn unknown_phonemes_are_refused_or_collected_with_their_place() {
    let mut t = PhonemeTrackSource::new(Alphabet::Arpabet, LipSyncOptions::default()).unwrap();
    t.push(TimedPhoneme::new(0, 100_000, "AA")).unwrap();
    let err = t
        .push(TimedPhoneme::new(100_000, 200_000, "QQ"))
        .unwrap_err();
    let LipSyncError::Unknown(u) = &err else {
        panic!("{err:?}")
    };
    assert_eq!(
        (u.index, u.start_us, u.phoneme.as_str()),
        (Some(1), Some(100_000), "QQ")
    );
    assert_eq!(
        err.to_string(),
        "unknown arpabet phoneme \"QQ\" (phoneme 2, at 0.100 s)"
    );
    // The refused phoneme changed nothing: the next one is phoneme 2 again.
    t.push(TimedPhoneme::new(100_000, 200_000, "IY")).unwrap();

    let options = LipSyncOptions {
        on_unknown: OnUnknown::Collect,
        ..LipSyncOptions::default()
    };
    let mut t = track(
        Alphabet::Arpabet,
        options,
        &[(0, 100, "AA"), (100, 200, "QQ"), (200, 300, "XX")],
    );
    let names: Vec<_> = t
        .unknowns()
        .iter()
        .map(|u| (u.phoneme.clone(), u.index))
        .collect();
    assert_eq!(
        names,
        [("QQ".to_owned(), Some(1)), ("XX".to_owned(), Some(2))]
    );
    assert!(!drain(&mut t).is_empty());
}

#[test]
fn bad_intervals_and_disorder_are_refused() {
    let mut t = PhonemeTrackSource::new(Alphabet::Ipa, LipSyncOptions::default()).unwrap();
    assert!(matches!(
        t.push(TimedPhoneme::new(-1, 5, "a")),
        Err(LipSyncError::BadInterval { index: 0, .. })
    ));
    assert!(matches!(
        t.push(TimedPhoneme::new(10, 5, "a")),
        Err(LipSyncError::BadInterval { .. })
    ));
    t.push(TimedPhoneme::new(100, 200, "a")).unwrap();
    assert!(matches!(
        t.push(TimedPhoneme::new(50, 200, "a")),
        Err(LipSyncError::OutOfOrder {
            index: 1,
            previous_start_us: 100,
            ..
        })
    ));
    for fps in [0.0, -5.0, f64::NAN, 5000.0] {
        assert!(PhonemeTrackSource::new(Alphabet::Ipa, LipSyncOptions::at_fps(fps)).is_err());
    }
}

#[test]
fn low_level_output_drives_the_jaw_and_lips() {
    let options = LipSyncOptions {
        visemes: false,
        low_level: true,
        ..LipSyncOptions::default()
    };
    let frames = drain(&mut track(Alphabet::Arpabet, options, WORD));
    for f in &frames {
        assert!(!f.mask.contains(1));
        assert_eq!(f.mask.iter().collect::<Vec<_>>(), LOW_LEVEL_FAPS);
    }
    // open_jaw: wide for the vowel, nearly shut at the bilabials' closure, 0 at the end.
    let jaw: Vec<f32> = frames.iter().map(|f| f.get(3).unwrap()).collect();
    assert!(jaw[7] > 500.0, "{jaw:?}");
    assert!(jaw[3] < jaw[7] / 2.0, "{jaw:?}");
    assert_eq!(*jaw.last().unwrap(), 0.0);
}

#[test]
fn keyframe_blending_differs_from_dominance_where_it_should() {
    // p between two long aa: dominance lets the strong p close the lips in
    // its short slot; keyframe does too at its key. Rounding (u) spreads
    // into the preceding s only with dominance.
    let phon = &[(0, 300, "S"), (300, 350, "T"), (350, 650, "UW1")];
    let dom = drain(&mut track(
        Alphabet::Arpabet,
        LipSyncOptions::default(),
        phon,
    ));
    let key = drain(&mut track(
        Alphabet::Arpabet,
        LipSyncOptions::default().keyframe(),
        phon,
    ));
    assert_eq!(dom.len(), key.len());
    // At 200 ms (frame 5), inside s: dominance anticipates u, keyframe holds s.
    let u_dom = shown_weights(&dom[5].viseme)[14];
    let u_key = shown_weights(&key[5].viseme)[14];
    assert!(u_dom > 0.05 && u_key == 0.0, "{u_dom} {u_key}");
}

#[test]
fn bilabials_close_the_lips_between_open_vowels() {
    let phon = &[(0, 300, "AA1"), (300, 360, "P"), (360, 660, "AA1")];
    // At 100 fps frame 33 is the /p/'s centre (330 ms).
    let pp_at_centre = |closure: bool| {
        let o = LipSyncOptions {
            bilabial_closure: closure,
            ..LipSyncOptions::at_fps(100.0)
        };
        let frames = drain(&mut track(Alphabet::Arpabet, o, phon));
        shown_weights(&frames[33].viseme)[1]
    };
    let without = pp_at_centre(false);
    println!("PP weight at the /p/'s centre without closure: {without}");
    assert!(
        without < 0.85,
        "the dominance model alone leaves the lips part open: {without}"
    );
    assert_eq!(pp_at_centre(true), 1.0);
}

#[test]
fn the_length_is_measured_without_keeping_the_phonemes() {
    for phon in [WORD, &[(0, 900, "AA1"), (900, 1000, "SIL")][..], &[][..]] {
        let mut t = track(Alphabet::Arpabet, LipSyncOptions::default(), phon);
        let whole = t.info().duration_us.unwrap();
        let n = drain(&mut t).len() as i64;
        assert_eq!(whole, n * 40_000);
        let measured = PhonemeTrackSource::duration_of(
            Alphabet::Arpabet,
            LipSyncOptions::default(),
            phon.iter()
                .map(|&(s, e, p)| TimedPhoneme::new(s * 1000, e * 1000, p)),
        );
        assert_eq!(measured, Ok(whole));
    }
    let bad = [TimedPhoneme::new(0, 10, "QQ")];
    assert!(
        PhonemeTrackSource::duration_of(Alphabet::Arpabet, LipSyncOptions::default(), bad).is_err()
    );
    let tsv = "0.00\tX\n0.50\tD\n1.00\tX\n";
    let d = fap_lipsync::readers::probe_duration_us(
        fap_lipsync::readers::Format::RhubarbTsv,
        tsv.as_bytes(),
        "r.tsv",
        LipSyncOptions::default(),
    );
    // 1 s + 300 ms closing = 1.3 s, rounded up to frame 33: 34 frames.
    assert_eq!(d, Some(1_360_000));
    let bad = "0.00\tX\nx\tD\n";
    let d = fap_lipsync::readers::probe_duration_us(
        fap_lipsync::readers::Format::RhubarbTsv,
        bad.as_bytes(),
        "r.tsv",
        LipSyncOptions::default(),
    );
    assert_eq!(d, None);
}

#[test]
fn a_whole_track_seeks_anywhere_a_streamed_one_only_forward() {
    for options in [
        LipSyncOptions::default(),
        LipSyncOptions::default().keyframe(),
    ] {
        let mut t = track(Alphabet::Arpabet, options, WORD);
        let all = drain(&mut t);
        for at in [0, 1, 200_000, 239_999, 800_000] {
            t.seek(at).unwrap();
            let rest = drain(&mut t);
            let from = all.iter().position(|f| f.time_us >= at).unwrap();
            assert_eq!(rest, all[from..].to_vec(), "seek to {at}");
        }
        t.seek(10_000_000).unwrap();
        assert_eq!(t.pull().unwrap(), Pull::End);
    }
    let mut t = PhonemeTrackSource::new(Alphabet::Arpabet, LipSyncOptions::default()).unwrap();
    for &(s, e, p) in WORD {
        t.push(TimedPhoneme::new(s * 1000, e * 1000, p)).unwrap();
    }
    t.finish();
    t.seek(400_000).unwrap();
    let Pull::Frame(f) = t.pull().unwrap() else {
        panic!()
    };
    assert_eq!(f.time_us, 400_000);
    assert!(
        t.seek(0).is_err(),
        "a streamed track forgets what it showed"
    );
    t.stop();
    assert!(t.seek(800_000).is_err());
}

#[test]
fn a_release_of_zero_ends_at_the_next_frame_on_the_neutral_face() {
    let options = LipSyncOptions {
        release_us: 0,
        ..LipSyncOptions::default()
    };
    let mut t = track(Alphabet::Arpabet, options, &[(0, 900, "AA1")]);
    for _ in 0..10 {
        t.pull().unwrap();
    }
    t.stop();
    let after = drain(&mut t);
    assert_eq!(after.len(), 1);
    assert_eq!(after[0].time_us, 400_000);
    assert_eq!(shown_weights(&after[0].viseme)[0], 1.0);
}
