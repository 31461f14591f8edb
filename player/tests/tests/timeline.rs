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

fn collect<S: fap_source::FapSource>(tl: &mut Timeline<S>) -> Vec<player::OutputFrame> {
    let mut out = Vec::new();
    loop {
        match tl.step().unwrap() {
            Step::Frame(f) => out.push(f),
            Step::Pending => continue,
            Step::End => return out,
        }
    }
}

#[test]
fn seeking_the_demo_sequence_gives_the_frames_of_a_full_play() {
    // 30 fps output over a 25 fps source: every frame interpolates.
    let full = collect(&mut Timeline::new(facekit_demo::sequence(), 30, 1).unwrap());
    assert_eq!(full.len(), 180);
    let mut tl = Timeline::new(facekit_demo::sequence(), 30, 1).unwrap();
    // Back and forth, to a frame time, between frame times, to the start.
    for (time_us, want) in [
        (3_000_000, 90usize),
        (1_000_001, 31),
        (5_500_000, 165),
        (0, 0),
        (2_033_333, 61),
        (-5, 0),
    ] {
        tl.seek(time_us).unwrap();
        for (k, expected) in full.iter().enumerate().skip(want).take(5) {
            let Step::Frame(f) = tl.step().unwrap() else {
                panic!("frame {k} after seeking to {time_us}")
            };
            assert_eq!(&f, expected, "frame {k} after seeking to {time_us} us");
        }
    }
    tl.seek(6_000_000).unwrap();
    assert_eq!(tl.step().unwrap(), Step::End);
    tl.seek(5_950_000).unwrap();
    assert_eq!(collect(&mut tl), full[180 - 1..].to_vec());
}

/// Frames where FAP 3 is sent only in the first one (it holds after) and
/// FAP 4 ramps.
fn sparse_frames() -> Vec<FapFrame> {
    (0..10)
        .map(|i| {
            let mut f = frame(i * 100_000, &[(4, i as f32 * 10.0)]);
            if i == 0 {
                f.set(3, 77.0).unwrap();
            }
            f
        })
        .collect()
}

#[test]
fn seeking_forward_on_a_source_that_cannot_seek_reads_on_exactly() {
    let full = run(VecSource::new(10, Some(1_000_000), sparse_frames()), 20);
    let mut tl =
        Timeline::new(VecSource::new(10, Some(1_000_000), sparse_frames()), 20, 1).unwrap();
    tl.seek(525_000).unwrap();
    let rest: Vec<(i64, FapState)> = collect(&mut tl)
        .into_iter()
        .map(|f| (f.time_us, f.state))
        .collect();
    assert_eq!(rest, full[11..].to_vec());
    // FAP 3, sent only at 0, still holds.
    assert_eq!(rest[0].1.fap(3), 77.0);
}

#[test]
fn seeking_back_on_a_source_that_cannot_seek_is_an_error() {
    let mut tl =
        Timeline::new(VecSource::new(10, Some(1_000_000), sparse_frames()), 20, 1).unwrap();
    for _ in 0..6 {
        tl.step().unwrap();
    }
    let err = tl.seek(100_000).unwrap_err();
    assert!(
        matches!(
            err,
            TimelineError::CannotSeekBack {
                from_us: 300_000,
                to_us: 100_000
            }
        ),
        "{err}"
    );
    // The timeline is left where it was.
    let Step::Frame(f) = tl.step().unwrap() else {
        panic!()
    };
    assert_eq!(f.time_us, 300_000);
}

/// A source that can only go back to its start (`seek(0)`).
struct Rewindable {
    frames: Vec<FapFrame>,
    next: usize,
}

impl fap_source::FapSource for Rewindable {
    fn info(&self) -> fap_source::StreamInfo {
        fap_source::StreamInfo {
            fps_num: 10,
            fps_den: 1,
            duration_us: Some(1_000_000),
        }
    }
    fn pull(&mut self) -> Result<fap_source::Pull, fap_source::SourceError> {
        self.next += 1;
        Ok(match self.frames.get(self.next - 1) {
            Some(&f) => fap_source::Pull::Frame(f),
            None => fap_source::Pull::End,
        })
    }
    fn seek(&mut self, time_us: i64) -> Result<(), fap_source::SourceError> {
        if time_us != 0 {
            return Err(fap_source::SourceError::Unsupported("seeking"));
        }
        self.next = 0;
        Ok(())
    }
}

#[test]
fn seeking_back_restarts_a_source_that_can_restart_and_stays_exact() {
    let full = run(VecSource::new(10, Some(1_000_000), sparse_frames()), 20);
    let mut tl = Timeline::new(
        Rewindable {
            frames: sparse_frames(),
            next: 0,
        },
        20,
        1,
    )
    .unwrap();
    let all: Vec<(i64, FapState)> = collect(&mut tl)
        .into_iter()
        .map(|f| (f.time_us, f.state))
        .collect();
    assert_eq!(all, full);
    tl.seek(350_000).unwrap();
    let rest: Vec<(i64, FapState)> = collect(&mut tl)
        .into_iter()
        .map(|f| (f.time_us, f.state))
        .collect();
    assert_eq!(rest, full[7..].to_vec());
    assert_eq!(rest[0].1.fap(3), 77.0, "held from the first frame");
}
