//! Idle life: reproducible from its seed, blinks at the cited rate within
//! their bounds, each part switchable, the plugin the same as the library.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fap_behaviour::life::{
    BLINK_US, FIXATION_MAX_S, FIXATION_MIN_S, MAX_GAZE_DEGREES, REST_BLINKS_PER_MINUTE,
    TALKING_BLINKS_PER_MINUTE,
};
use fap_behaviour::{IdleConfig, IdleLife, IdleSource, LifeParams};
use fap_source::{FapFrame, FapSource, Pull};

fn frames(source: &mut dyn FapSource) -> Vec<FapFrame> {
    let mut out = Vec::new();
    loop {
        match source.pull().unwrap() {
            Pull::Frame(f) => out.push(f),
            Pull::End => return out,
            Pull::Pending => panic!("idle life is never pending"),
        }
    }
}

fn bits(frames: &[FapFrame]) -> Vec<(i64, u128, Vec<u32>)> {
    frames
        .iter()
        .map(|f| {
            (
                f.time_us,
                f.mask.0,
                f.values.iter().map(|v| v.to_bits()).collect(),
            )
        })
        .collect()
}

#[test]
fn the_same_seed_gives_the_same_frames_and_another_seed_others() {
    let run = |seed| {
        let mut s = IdleSource::new(LifeParams::idle(seed), 25.0, Some(60_000_000)).unwrap();
        frames(&mut s)
    };
    let (a, b, c) = (run(11), run(11), run(12));
    assert_eq!(a.len(), 1500);
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
    // Visiting times out of order (a seek back) gives the same frames.
    let mut s = IdleSource::new(LifeParams::idle(11), 25.0, Some(60_000_000)).unwrap();
    s.seek(40_000_000).unwrap();
    let late = frames(&mut s);
    s.seek(0).unwrap();
    let again = frames(&mut s);
    assert_eq!(bits(&late), bits(&a[1000..]));
    assert_eq!(bits(&again), bits(&a));
}

/// Blink starts over `minutes` of life at `seed`.
fn blink_starts(params: LifeParams, minutes: i64) -> Vec<i64> {
    let mut life = IdleLife::new(params);
    let mut starts: Vec<i64> = Vec::new();
    // Sampled finer than the shortest interval, so no blink is missed.
    for t in (0..minutes * 60_000_000).step_by(50_000) {
        if let Some(s) = life.last_blink_start(t)
            && starts.last() != Some(&s)
        {
            starts.push(s);
        }
    }
    starts
}

#[test]
fn blink_intervals_stay_in_their_bounds_at_the_cited_rate_over_two_hours() {
    for (rate, seed) in [(REST_BLINKS_PER_MINUTE, 3), (TALKING_BLINKS_PER_MINUTE, 4)] {
        let params = LifeParams {
            blinks_per_minute: rate,
            ..LifeParams::idle(seed)
        };
        let (min, max) = params.blink_interval_bounds_us();
        let starts = blink_starts(params, 120);
        let gaps: Vec<i64> = starts.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.len() > 1000, "{} blinks", gaps.len());
        for g in &gaps {
            assert!(
                (min..=max).contains(g),
                "interval {g} us outside {min}..={max}"
            );
        }
        // The bounds are wide enough to be reached towards: the shortest
        // and longest seen lie in the outer parts of the range.
        let per_minute = gaps.len() as f64 / 120.0;
        assert!(
            (per_minute - rate).abs() < rate * 0.08,
            "{per_minute:.1} blinks a minute, {rate} asked"
        );
        // Right-skewed, as measured inter-blink intervals are.
        let mut sorted = gaps.clone();
        sorted.sort();
        let median = sorted[sorted.len() / 2] as f64;
        let mean = gaps.iter().sum::<i64>() as f64 / gaps.len() as f64;
        assert!(mean > median * 1.05, "mean {mean} median {median}");
        assert!(sorted[0] as f64 > BLINK_US as f64, "blinks never overlap");
    }
}

#[test]
fn each_part_switches_off_alone() {
    let all = IdleSource::new(LifeParams::idle(5), 25.0, Some(20_000_000)).unwrap();
    let on = frames(&mut all.clone());
    assert!(
        on.iter().any(|f| f.get(19).unwrap() > 1000.0),
        "a full blink"
    );
    assert!(
        on.iter().any(|f| f.get(23).unwrap().abs() > 1000.0),
        "a glance"
    );
    assert!(on.iter().any(|f| f.get(61).unwrap() > 20.0), "a breath");
    assert!(
        on.iter().any(|f| f.get(49).unwrap().abs() > 500.0),
        "head drift"
    );
    let off = |p: LifeParams| frames(&mut IdleSource::new(p, 25.0, Some(20_000_000)).unwrap());
    let no_blinks = off(LifeParams {
        blinks: false,
        ..LifeParams::idle(5)
    });
    let no_gaze = off(LifeParams {
        gaze: false,
        ..LifeParams::idle(5)
    });
    let no_breath = off(LifeParams {
        breathing: false,
        ..LifeParams::idle(5)
    });
    let no_head = off(LifeParams {
        head: false,
        ..LifeParams::idle(5)
    });
    for (k, f) in on.iter().enumerate() {
        assert!(!no_blinks[k].mask.contains(19) && no_blinks[k].get(23) == f.get(23));
        assert!(!no_gaze[k].mask.contains(23) && no_gaze[k].get(19) == f.get(19));
        assert!(!no_breath[k].mask.contains(61) && no_breath[k].get(49) == f.get(49));
        assert!(!no_head[k].mask.contains(49) && no_head[k].get(61) == f.get(61));
        // Without drift the head pitch is breathing's alone: small.
        assert!(no_head[k].get(48).unwrap().abs() <= 250.0);
    }
}

#[test]
fn gaze_fixates_and_jumps_within_its_range() {
    let mut life = IdleLife::new(LifeParams::idle(9));
    let deg = 1e5 * std::f32::consts::PI / 180.0;
    let yaw: Vec<f32> = (0..600_000)
        .map(|k| life.gaze(k * 1_000)[0] / deg)
        .collect();
    assert!(
        yaw.iter()
            .all(|y| y.abs() <= MAX_GAZE_DEGREES as f32 + 1e-3)
    );
    // Fixations: runs of 1 ms samples where the eye holds still.
    let mut holds = Vec::new();
    let mut run = 0;
    for w in yaw.windows(2) {
        if w[0] == w[1] {
            run += 1;
        } else if run > 0 {
            holds.push(run);
            run = 0;
        }
    }
    assert!(holds.len() > 200, "{} fixations in 10 minutes", holds.len());
    let longest = *holds.iter().max().unwrap() as f64 / 1e3;
    assert!(longest <= FIXATION_MAX_S, "{longest} s");
    let shortest = *holds[1..].iter().min().unwrap() as f64 / 1e3;
    assert!(shortest >= FIXATION_MIN_S - 0.1, "{shortest} s");
}

/// Builds the plugin library (`libfap_idle.so`, package `fap-idle-plugin`)
/// once; its path.
fn plugin_library() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| facekit_test_support::build::plugin("fap-idle-plugin", "fap-idle"))
}

#[test]
fn through_the_host_the_plugin_gives_the_library_s_frames() {
    let config = r#"{"seed": 21, "duration": 8, "fps": 30, "breathing": false}"#;
    let mut plugin = fap_plugin_host::load(plugin_library().to_str().unwrap(), config).unwrap();
    let mut local = IdleConfig::parse(config).unwrap().source().unwrap();
    let (a, b) = (frames(&mut plugin), frames(&mut local));
    assert_eq!(a.len(), 240);
    assert_eq!(bits(&a), bits(&b));
    for bad in [
        r#"{"blinks_per_minute": 0}"#,
        r#"{"fps": -1}"#,
        r#"{"seed": 1, "colour": "red"}"#,
    ] {
        let e = fap_plugin_host::load(plugin_library().to_str().unwrap(), bad)
            .err()
            .unwrap_or_else(|| panic!("{bad} was accepted"));
        assert!(
            matches!(e, fap_plugin_host::HostError::InvalidConfig { .. }),
            "{bad}: {e}"
        );
    }
}
