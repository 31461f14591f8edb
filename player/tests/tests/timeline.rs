//! Resampling source frames to the output frame rate.

use fat::{FapFrame, Viseme};
use player::{FapState, Step, Timeline, TimelineError};

use crate::common::{VecSource, frame};

fn run(source: VecSource, fps: u32) -> Vec<(i64, FapState)> {
    let mut tl = Timeline::new(source, fps, 1).unwrap();
    let mut out = Vec::new();
    loop {
        match tl.step().unwrap() {
            Step::Frame(f) => out.push((f.time_us, f.state)),
            Step::Pending => continue,
            Step::End => return out,
        }
    }
}

#[test]
fn doubling_the_frame_rate_interpolates_midpoints() {
    // 10 fps source, FAP 3 at 0, 100, 300; duration 0.3 s.
    let src = VecSource::new(
        10,
        Some(300_000),
        vec![
            frame(0, &[(3, 0.0)]),
            frame(100_000, &[(3, 100.0)]),
            frame(200_000, &[(3, 300.0)]),
        ],
    );
    let got = run(src, 20);
    let times: Vec<i64> = got.iter().map(|g| g.0).collect();
    assert_eq!(times, [0, 50_000, 100_000, 150_000, 200_000, 250_000]);
    let values: Vec<f32> = got.iter().map(|g| g.1.fap(3)).collect();
    // After the last source frame its value holds.
    assert_eq!(values, [0.0, 50.0, 100.0, 200.0, 300.0, 300.0]);
}

#[test]
fn odd_output_rates_interpolate_at_the_right_fractions() {
    let src = VecSource::new(
        25,
        Some(80_000),
        vec![frame(0, &[(4, 0.0)]), frame(40_000, &[(4, 40.0)])],
    );
    let mut tl = Timeline::new(src, 30, 1).unwrap();
    assert_eq!(tl.frame_count(), Some(3));
    let mut vals = Vec::new();
    while let Step::Frame(f) = tl.step().unwrap() {
        vals.push((f.time_us, f.state.fap(4)));
    }
    assert_eq!(vals.len(), 3);
    assert_eq!(vals[1].0, 33_333);
    assert!((vals[1].1 - 33.333).abs() < 1e-3, "{:?}", vals);
    assert_eq!(vals[2], (66_666, 40.0));
}

#[test]
fn masked_off_faps_hold_through_interpolation() {
    // FAP 3 only in the first frame, FAP 5 only in the second: FAP 3 holds
    // at 80, FAP 5 ramps from 0.
    let src = VecSource::new(
        10,
        None,
        vec![frame(0, &[(3, 80.0)]), frame(100_000, &[(5, 10.0)])],
    );
    let got = run(src, 20);
    assert_eq!(
        got.len(),
        3,
        "without a duration the output ends at the last source frame"
    );
    assert_eq!(
        got.iter().map(|g| g.1.fap(3)).collect::<Vec<_>>(),
        [80.0, 80.0, 80.0]
    );
    assert_eq!(
        got.iter().map(|g| g.1.fap(5)).collect::<Vec<_>>(),
        [0.0, 5.0, 10.0]
    );
}

#[test]
fn viseme_changes_cross_fade_between_frames() {
    let mut a = FapFrame::default();
    a.mask.set(1, true);
    a.viseme = Viseme {
        select1: 3,
        select2: 0,
        blend: 63,
        def: false,
    };
    let mut b = FapFrame {
        time_us: 100_000,
        ..a
    };
    b.viseme = Viseme {
        select1: 7,
        select2: 0,
        blend: 63,
        def: false,
    };
    let got = run(VecSource::new(10, Some(200_000), vec![a, b]), 20);
    let mid = &got[1].1;
    assert_eq!((mid.visemes[3], mid.visemes[7]), (0.5, 0.5));
    assert_eq!((got[2].1.visemes[3], got[2].1.visemes[7]), (0.0, 1.0));
}

#[test]
fn before_the_first_source_frame_its_state_holds() {
    let src = VecSource::new(10, Some(200_000), vec![frame(100_000, &[(3, 10.0)])]);
    let got = run(src, 10);
    assert_eq!(
        got.iter().map(|g| g.1.fap(3)).collect::<Vec<_>>(),
        [10.0, 10.0]
    );
}

#[test]
fn pending_sources_are_waited_for() {
    let mut src = VecSource::new(
        10,
        None,
        vec![frame(0, &[(3, 0.0)]), frame(100_000, &[(3, 10.0)])],
    );
    src.pending = vec![0, 2];
    let mut tl = Timeline::new(src, 10, 1).unwrap();
    assert_eq!(tl.step().unwrap(), Step::Pending);
    let mut frames = 0;
    let mut pendings = 1;
    loop {
        match tl.step().unwrap() {
            Step::Frame(_) => frames += 1,
            Step::Pending => pendings += 1,
            Step::End => break,
        }
    }
    assert_eq!((frames, pendings), (2, 2));
}

#[test]
fn frames_out_of_order_are_an_error() {
    let src = VecSource::new(
        10,
        None,
        vec![frame(100_000, &[(3, 0.0)]), frame(50_000, &[(3, 1.0)])],
    );
    let mut tl = Timeline::new(src, 10, 1).unwrap();
    let mut err = None;
    for _ in 0..5 {
        match tl.step() {
            Err(e) => {
                err = Some(e);
                break;
            }
            Ok(Step::End) => break,
            Ok(_) => {}
        }
    }
    assert!(
        matches!(
            err,
            Some(TimelineError::OutOfOrder {
                previous_us: 100_000,
                found_us: 50_000
            })
        ),
        "{err:?}"
    );
}

#[test]
fn zero_frame_rate_is_rejected() {
    assert!(matches!(
        Timeline::new(VecSource::new(10, None, vec![]), 0, 1),
        Err(TimelineError::InvalidFrameRate { .. })
    ));
}
