//! Properties of the coarticulated tracks (proptest).

use fap_lipsync::coart::{low_level_values, shown_weights};
use fap_lipsync::{
    Alphabet, LipSyncOptions, PhonemeTrackSource, TimedPhoneme, VisemeClass, VisemeWeights,
};
use fap_source::FapSource;
use proptest::prelude::*;

use crate::common::drain;

/// The IPA names of every class (one each) and a transparent one.
const NAMES: &[&str] = &[
    "", "p", "f", "θ", "t", "k", "ʃ", "s", "n", "ɹ", "ɑː", "ɛ", "ɪ", "ɒ", "ʊ", "h", "aɪ",
];

fn phonemes() -> impl Strategy<Value = Vec<TimedPhoneme>> {
    // Gaps are none or at least 20 ms, phonemes at least 40 ms: keyframe
    // blending moves as fast as keys are close, so the step bound below
    // needs a floor on segment length (a diphthong's second part is 16 ms).
    let gap = prop_oneof![Just(0i64), 20_000i64..120_000];
    prop::collection::vec((0..NAMES.len(), gap, 40_000i64..400_000), 1..14).prop_map(|v| {
        let mut t = 0;
        v.into_iter()
            .map(|(name, gap, dur)| {
                let p = TimedPhoneme::new(t + gap, t + gap + dur, NAMES[name]);
                t = p.end_us;
                p
            })
            .collect()
    })
}

fn l1(a: &VisemeWeights, b: &VisemeWeights) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

/// `w1 + w2 - 2 w3` of the sorted weights: how far the mixture is from a
/// three-way tie.
fn margin(w: &VisemeWeights) -> f32 {
    let mut s = *w;
    s.sort_by(|x, y| y.total_cmp(x));
    s[0] + s[1] - 2.0 * s[2]
}

fn options(keyframe: bool, fps: f64) -> LipSyncOptions {
    let o = LipSyncOptions {
        low_level: true,
        ..LipSyncOptions::at_fps(fps)
    };
    if keyframe { o.keyframe() } else { o }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// At 1000 fps consecutive frames differ little: the weight mixture
    /// (and the jaw it drives) by a small step, and FAP 1 (two visemes) by
    /// at most what its projection allows: the mixture's step over the
    /// margin of the two strongest over the third (`coart::fap1_of`; the
    /// two-viseme form cannot carry a three-way tie continuously).
    #[test]
    fn the_blend_is_continuous_in_time(p in phonemes(), keyframe in any::<bool>()) {
        let mut t = PhonemeTrackSource::from_phonemes(Alphabet::Ipa, options(keyframe, 1000.0), p).unwrap();
        let mut prev: Option<(fap_source::FapFrame, VisemeWeights)> = None;
        loop {
            let f = match t.pull().unwrap() {
                fap_source::Pull::Frame(f) => f,
                fap_source::Pull::End => break,
                fap_source::Pull::Pending => unreachable!(),
            };
            let w = *t.weights();
            prop_assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-4);
            if let Some((f0, w0)) = &prev {
                let step = l1(w0, &w);
                // Dominance: the rates are at most 40/s; keyframe: linear
                // between keys at least 8 ms apart.
                let bound = if keyframe { 0.25 } else { 0.1 };
                prop_assert!(step < bound, "mixture step {step} at {} µs", f.time_us);
                let (jaw0, jaw1) = (f0.get(3).unwrap(), f.get(3).unwrap());
                prop_assert!((jaw1 - jaw0).abs() < 650.0 * bound, "jaw {jaw0} -> {jaw1} at {}", f.time_us);
                let margin = margin(w0).min(margin(&w));
                let shown = l1(&shown_weights(&f0.viseme), &shown_weights(&f.viseme));
                // 2/63 is the blend's quantisation, counted twice in the L1 norm.
                prop_assert!(margin < 1e-3 || shown <= 4.0 * step / margin + 4.0 / 63.0 + 1e-4,
                    "FAP 1 jumps by {shown} (mixture {step}, margin {margin}) at {} µs: {:?} -> {:?}",
                    f.time_us, f0.viseme, f.viseme);
            }
            prev = Some((f, w));
        }
    }

    /// FAP 1 is always a valid viseme pair and blend; low-level values stay
    /// within the targets' range.
    #[test]
    fn weights_stay_in_range(p in phonemes(), keyframe in any::<bool>(), fps in 10.0f64..120.0) {
        let mut t = PhonemeTrackSource::from_phonemes(Alphabet::Ipa, options(keyframe, fps), p).unwrap();
        for f in drain(&mut t) {
            prop_assert!(f.validate().is_ok(), "{:?}", f.validate());
            prop_assert!(f.viseme.select1 <= 14 && f.viseme.select2 <= 14 && f.viseme.blend <= 63);
            let jaw = f.get(3).unwrap();
            prop_assert!((0.0..=650.0 + 1e-3).contains(&jaw), "{jaw}");
        }
    }

    /// A phoneme held for 800 ms shows its viseme alone in its middle,
    /// whatever surrounds it.
    #[test]
    fn a_single_long_phoneme_reaches_its_viseme(
        before in phonemes(), after in phonemes(), class in 1usize..15, keyframe in any::<bool>(),
    ) {
        let mut list = before;
        let start = list.last().unwrap().end_us;
        list.push(TimedPhoneme::new(start, start + 800_000, NAMES[class]));
        for mut p in after {
            p.start_us += start + 800_000;
            p.end_us += start + 800_000;
            list.push(p);
        }
        let mut t = PhonemeTrackSource::from_phonemes(Alphabet::Ipa, options(keyframe, 100.0), list).unwrap();
        let frames = drain(&mut t);
        let mid = frames.iter().find(|f| f.time_us >= start + 400_000).unwrap();
        let v = VisemeClass::ALL[class];
        prop_assert_eq!(shown_weights(&mid.viseme)[class], 1.0, "{:?} at {}", mid.viseme, mid.time_us);
        let mut w = [0f32; 15];
        w[class] = 1.0;
        prop_assert_eq!(mid.get(3).unwrap(), low_level_values(&w)[0], "{}", v);
    }

    /// A pause of 700 ms closes the mouth in its middle (neutral: viseme 0,
    /// every low-level FAP 0), and every track ends so.
    #[test]
    fn silence_closes_the_mouth(before in phonemes(), after in phonemes(), keyframe in any::<bool>()) {
        let mut list = before;
        let pause = list.last().unwrap().end_us;
        for mut p in after {
            p.start_us += pause + 700_000;
            p.end_us += pause + 700_000;
            list.push(p);
        }
        let mut t = PhonemeTrackSource::from_phonemes(Alphabet::Ipa, options(keyframe, 50.0), list).unwrap();
        let frames = drain(&mut t);
        let mid = frames.iter().find(|f| f.time_us >= pause + 350_000).unwrap();
        for f in [mid, frames.last().unwrap()] {
            prop_assert_eq!(shown_weights(&f.viseme)[0], 1.0, "{:?} at {}", f.viseme, f.time_us);
            for fap in f.mask.iter().filter(|&n| n >= 3) {
                prop_assert_eq!(f.get(fap), Some(0.0));
            }
        }
    }

    /// Pushing phonemes one at a time, pulling whatever is ready between
    /// pushes, gives exactly the frames of the track built whole (the
    /// streamed track forgets what is behind its window; the whole one
    /// keeps it to seek).
    #[test]
    fn streamed_equals_whole(p in phonemes(), keyframe in any::<bool>()) {
        let o = options(keyframe, 25.0);
        let whole = drain(&mut PhonemeTrackSource::from_phonemes(Alphabet::Ipa, o, p.clone()).unwrap());
        let mut t = PhonemeTrackSource::new(Alphabet::Ipa, o).unwrap();
        let mut got = Vec::new();
        for ph in p {
            t.push(ph).unwrap();
            while let fap_source::Pull::Frame(f) = t.pull().unwrap() {
                got.push(f);
            }
        }
        t.finish();
        got.extend(drain(&mut t));
        prop_assert_eq!(got, whole);
    }
}
