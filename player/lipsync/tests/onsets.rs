//! Viseme onsets against phoneme onsets on the corpus sentence
//! (`corpus/speech/espeak-ng/events_en-us_ipa.tsv`), with dominance
//! coarticulation and with plain keyframe blending.

use std::fs;
use std::io::BufReader;

use fap_lipsync::coart::shown_weights;
use fap_lipsync::readers::{self, Format};
use fap_lipsync::{Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme, viseme_of};
use fap_source::FapFrame;

use crate::common::{corpus, drain};

const FRAME_US: i64 = 40_000;

/// The weight FAP 1 of `f` shows for viseme `v`.
fn weight(f: &FapFrame, v: u8) -> f32 {
    shown_weights(&f.viseme)[usize::from(v)]
}

/// Where the onset of a phoneme's viseme is measured and what it is.
struct Onset {
    phoneme: String,
    start_us: i64,
    /// The first frame in which the viseme is the dominant one (its FAP 1
    /// weight at least one half), from the previous phoneme's start.
    dominant_us: Option<i64>,
    /// The first frame in which its FAP 1 weight reaches half of its peak
    /// over the phoneme, from the previous phoneme's start.
    half_peak_us: Option<i64>,
    peak: f32,
}

/// The onsets of every phoneme that changes the viseme (not silence), in
/// `frames` of `phonemes`.
fn onsets(phonemes: &[TimedPhoneme], frames: &[FapFrame]) -> Vec<Onset> {
    let mut out = Vec::new();
    for (i, p) in phonemes.iter().enumerate() {
        let class = viseme_of(Alphabet::Ipa, &p.phoneme).unwrap();
        let previous = i.checked_sub(1).map(|j| &phonemes[j]);
        let same = previous.is_some_and(|q| viseme_of(Alphabet::Ipa, &q.phoneme).unwrap() == class);
        if class.number() == 0 || same || p.end_us <= p.start_us {
            continue;
        }
        let v = class.number();
        let from = previous.map_or(0, |q| q.start_us);
        let during: Vec<&FapFrame> = frames
            .iter()
            .filter(|f| f.time_us >= p.start_us && f.time_us < p.end_us.max(p.start_us + FRAME_US))
            .collect();
        let peak = during.iter().map(|f| weight(f, v)).fold(0.0, f32::max);
        // The first crossing of `level` from `from` on, linear between
        // frames (the frame before is below it).
        let crossing = |level: f32| {
            let window: Vec<&FapFrame> = frames
                .iter()
                .filter(|f| f.time_us >= from && f.time_us < p.end_us.max(p.start_us + FRAME_US))
                .collect();
            let k = window.iter().position(|f| weight(f, v) >= level)?;
            if k == 0 {
                return Some(window[0].time_us);
            }
            let (a, b) = (window[k - 1], window[k]);
            let (wa, wb) = (weight(a, v), weight(b, v));
            let x = f64::from((level - wa) / (wb - wa));
            Some(a.time_us + (x * (b.time_us - a.time_us) as f64).round() as i64)
        };
        out.push(Onset {
            phoneme: p.phoneme.clone(),
            start_us: p.start_us,
            dominant_us: crossing(0.5),
            half_peak_us: (peak > 0.0).then(|| crossing(peak * 0.5)).flatten(),
            peak,
        });
    }
    out
}

fn corpus_track(options: LipSyncOptions) -> Option<(Vec<TimedPhoneme>, Vec<FapFrame>)> {
    let root = corpus("viseme_onsets")?;
    let path = root.join("speech/espeak-ng/events_en-us_ipa.tsv");
    let file = fs::File::open(&path).unwrap();
    let phonemes: Vec<TimedPhoneme> = readers::read_phonemes(
        Format::EspeakEvents(Alphabet::Ipa),
        BufReader::new(file),
        "events_en-us_ipa.tsv",
    )
    .unwrap()
    .map(|p| p.unwrap().value)
    .collect();
    let mut track =
        PhonemeTrackSource::from_phonemes(Alphabet::Ipa, options, phonemes.clone()).unwrap();
    let frames = drain(&mut track);
    Some((phonemes, frames))
}

/// The onset of a viseme, as FAP 1 carries it (two visemes and a blend),
/// is when its shown weight crosses half of its peak over the phoneme: for
/// a viseme that becomes the dominant one that is at or before it does; a
/// short consonant under a strong vowel (coarticulation) may never
/// dominate, yet its shape shows, and its half-peak marks when.
///
/// Every phoneme of the corpus sentence that changes the viseme (24 of its
/// 27; the others are silence or repeat the viseme before), however short:
/// its viseme's onset lies within one frame (40 ms at 25 fps) of the
/// phoneme's, with dominance coarticulation and with keyframe blending.
#[test]
fn viseme_onsets_lie_within_one_frame_of_phoneme_onsets() {
    for (name, options) in [
        ("dominance", LipSyncOptions::default()),
        ("keyframe", LipSyncOptions::default().keyframe()),
    ] {
        let Some((phonemes, frames)) = corpus_track(options) else {
            return;
        };
        let onsets = onsets(&phonemes, &frames);
        assert_eq!(onsets.len(), 24, "{name}");
        let mut never_dominant = Vec::new();
        for o in &onsets {
            let half = o.half_peak_us.unwrap_or_else(|| {
                panic!("{name}: {} at {} µs never shows", o.phoneme, o.start_us)
            });
            assert!(
                (half - o.start_us).abs() <= FRAME_US,
                "{name}: {} at {} µs: its viseme (peak {:.2}) reaches half its peak at {half} µs",
                o.phoneme,
                o.start_us,
                o.peak
            );
            match o.dominant_us {
                // Dominant no later than one frame after the phoneme starts.
                Some(t) => assert!(
                    (t - o.start_us).abs() <= FRAME_US,
                    "{name}: {} at {} µs is dominant from {t} µs",
                    o.phoneme,
                    o.start_us
                ),
                None => never_dominant.push(o.phoneme.as_str()),
            }
        }
        // Keyframe blending shows every viseme alone at its core; the
        // dominance model lets the short /t/ (40 ms), /l/ (32 ms) and /d/
        // (14 ms) of "not an ill disposed" stay under their vowels.
        let expected: &[&str] = if name == "keyframe" {
            &[]
        } else {
            &["t", "l", "d"]
        };
        assert_eq!(never_dominant, expected, "{name}");
    }
}
