//! The mixer's invariants (proptest) and its precedence on examples.

use fap_behaviour::groups::mask_of;
use fap_behaviour::mix::{Blend, EndPolicy, Held, Layer, MixConfig, MixOptions, Mixer};
use fap_behaviour::{IdleSource, LifeParams};
use fap_source::{FapFrame, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::{Expression, FapMask, Viseme};
use proptest::prelude::*;

/// Frames from a list at 25 fps, `Pending` once before the pulls listed.
#[derive(Clone)]
struct Frames {
    frames: Vec<FapFrame>,
    next: usize,
    pending_before: Vec<usize>,
    pulls: usize,
}

impl Frames {
    fn new(frames: Vec<FapFrame>) -> Frames {
        Frames {
            frames,
            next: 0,
            pending_before: Vec::new(),
            pulls: 0,
        }
    }
}

impl FapSource for Frames {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: 25,
            fps_den: 1,
            duration_us: Some(self.frames.len() as i64 * 40_000),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.pulls += 1;
        if let Some(i) = self.pending_before.iter().position(|&p| p == self.pulls) {
            self.pending_before.remove(i);
            return Ok(Pull::Pending);
        }
        let f = self.frames.get(self.next).copied();
        self.next += 1;
        Ok(f.map_or(Pull::End, Pull::Frame))
    }
}

/// Every frame of a mix (`Pending` is asked again).
fn drain(mixer: &mut Mixer) -> Vec<FapFrame> {
    let mut out = Vec::new();
    for _ in 0..100_000 {
        match mixer.pull().unwrap() {
            Pull::Frame(f) => out.push(f),
            Pull::Pending => {}
            Pull::End => return out,
        }
    }
    panic!("the mix did not end");
}

/// The values in force after each frame, as the player holds them.
fn in_force(frames: &[FapFrame]) -> Vec<Held> {
    let mut held = Held::default();
    frames
        .iter()
        .map(|f| {
            held.apply(f, FapMask::ALL);
            held.clone()
        })
        .collect()
}

fn value_of(h: &Held, n: usize) -> (f32, Viseme, Expression) {
    match n {
        1 if h.mask.contains(1) => (0.0, h.viseme, Expression::default()),
        2 if h.mask.contains(2) => (0.0, Viseme::default(), h.expression),
        _ => (h.value(n), Viseme::default(), Expression::default()),
    }
}

fn frame_strategy() -> impl Strategy<Value = (u128, Vec<f32>, Viseme, Expression)> {
    (
        any::<u128>().prop_map(|m| m & FapMask::ALL.0),
        prop::collection::vec(-500.0f32..500.0, 68),
        (0u8..=14, 0u8..=14, 0u8..=63).prop_map(|(select1, select2, blend)| Viseme {
            select1,
            select2,
            blend,
            def: false,
        }),
        (0u8..=6, 0u8..=63, 0u8..=6, 0u8..=63).prop_map(|(s1, i1, s2, i2)| Expression {
            select1: s1,
            intensity1: i1,
            select2: s2,
            intensity2: i2,
            ..Expression::default()
        }),
    )
}

fn stream(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<FapFrame>> {
    prop::collection::vec(frame_strategy(), n).prop_map(|fs| {
        fs.into_iter()
            .enumerate()
            .map(|(k, (mask, values, viseme, expression))| FapFrame {
                time_us: k as i64 * 40_000,
                mask: FapMask(mask),
                values: values.try_into().unwrap(),
                viseme,
                expression,
            })
            .collect()
    })
}

fn mix(layers: Vec<Layer>) -> Vec<FapFrame> {
    drain(&mut Mixer::new(layers, MixOptions::default()).unwrap())
}

fn layer(frames: &[FapFrame]) -> Layer {
    Layer::new("test", Box::new(Frames::new(frames.to_vec())))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_layer_restricted_to_a_group_never_changes_faps_outside_it(
        base in stream(1..40),
        top in stream(1..40),
        top_mask in any::<u128>(),
        add in any::<bool>(),
    ) {
        let mask = FapMask(top_mask & FapMask::ALL.0);
        let alone = in_force(&mix(vec![layer(&base)]));
        let blend = if add { Blend::Add } else { Blend::Layer };
        let mixed = in_force(&mix(vec![
            layer(&base),
            layer(&top).with_mask(mask).with_blend(blend),
        ]));
        prop_assert_eq!(mixed.len(), base.len().max(top.len()));
        for (k, m) in mixed.iter().enumerate() {
            // Past the base's end, the base holds its last values.
            let a = &alone[k.min(alone.len() - 1)];
            for n in (1..=68).filter(|&n| !mask.contains(n)) {
                prop_assert_eq!(value_of(m, n), value_of(a, n), "frame {} FAP {}", k, n);
            }
        }
    }

    #[test]
    fn adding_a_neutral_source_changes_nothing(
        base in stream(1..40),
        neutral_masks in prop::collection::vec(any::<u128>(), 1..60),
        groups in prop::sample::subsequence(vec!["all", "eyes", "head", "jaw", "low-level"], 1..3),
    ) {
        // A neutral source: zero low-level FAPs, no viseme or expression.
        let neutral: Vec<FapFrame> = neutral_masks
            .iter()
            .enumerate()
            .map(|(k, m)| FapFrame {
                time_us: k as i64 * 40_000,
                mask: FapMask(m & FapMask::ALL.0 & !0b11),
                ..FapFrame::default()
            })
            .collect();
        let mask = fap_behaviour::groups::mask_of_all(&groups).unwrap();
        let alone = in_force(&mix(vec![layer(&base)]));
        let mixed = in_force(&mix(vec![
            layer(&base),
            layer(&neutral).with_mask(mask).with_blend(Blend::Add).endless(true),
        ]));
        prop_assert_eq!(mixed.len(), alone.len());
        for (m, a) in mixed.iter().zip(&alone) {
            for n in 1..=68 {
                prop_assert_eq!(value_of(m, n), value_of(a, n));
            }
        }
    }

    #[test]
    fn the_mix_ends_when_its_finite_layers_end_and_pending_changes_nothing(
        lengths in prop::collection::vec(1usize..50, 1..4),
        pending in prop::collection::vec(1usize..60, 0..6),
        endless_idle in any::<bool>(),
    ) {
        let layers = |with_pending: bool| {
            let mut v: Vec<Layer> = lengths
                .iter()
                .enumerate()
                .map(|(i, &n)| {
                    let frames = (0..n)
                        .map(|k| {
                            let mut f = FapFrame { time_us: k as i64 * 40_000, ..FapFrame::default() };
                            f.set(3 + i, k as f32).unwrap();
                            f
                        })
                        .collect();
                    let mut s = Frames::new(frames);
                    if with_pending {
                        s.pending_before = pending.clone();
                    }
                    Layer::new(format!("l{i}"), Box::new(s))
                })
                .collect();
            if endless_idle {
                let idle = IdleSource::new(LifeParams::idle(1), 25.0, None).unwrap();
                v.push(Layer::new("idle", Box::new(idle)).endless(true));
            }
            v
        };
        let plain = mix(layers(false));
        prop_assert_eq!(plain.len(), *lengths.iter().max().unwrap());
        // With Pending in between: the mixer says Pending, then the same frames.
        let mut m = Mixer::new(layers(true), MixOptions::default()).unwrap();
        let mut pendings = 0;
        let mut frames = Vec::new();
        loop {
            match m.pull().unwrap() {
                Pull::Frame(f) => frames.push(f),
                Pull::Pending => pendings += 1,
                Pull::End => break,
            }
        }
        prop_assert_eq!(&frames, &plain);
        prop_assert!(pendings <= pending.len() * lengths.len());
        // The first pull of every layer pending makes the mix pending; no
        // pending layer, no pending mix.
        if pending.contains(&1) {
            prop_assert!(pendings > 0);
        }
        if pending.is_empty() {
            prop_assert_eq!(pendings, 0);
        }
    }
}

#[test]
fn speech_drives_the_mouth_and_idle_life_the_eyes() {
    let mut speech = Vec::new();
    for k in 0..50 {
        let mut f = FapFrame {
            time_us: k * 40_000,
            ..FapFrame::default()
        };
        f.set(3, 300.0).unwrap();
        f.set(19, 0.0).unwrap(); // a source's eyelids, not wanted here
        f.mask.set(1, true);
        f.viseme = Viseme {
            select1: 10,
            select2: 0,
            blend: 63,
            def: false,
        };
        speech.push(f);
    }
    let config = MixConfig::parse(
        r#"{"layers": [{"source": "speech", "groups": ["jaw", "lips"]},
                       {"source": "idle", "groups": ["eyes"]}]}"#,
    )
    .unwrap();
    let idle = IdleSource::new(LifeParams::idle(2), 25.0, None).unwrap();
    let layers = vec![
        config.layers[0]
            .layer(Box::new(Frames::new(speech)), false)
            .unwrap(),
        config.layers[1]
            .layer(Box::new(idle.clone()), true)
            .unwrap(),
    ];
    let out = drain(&mut Mixer::new(layers, MixOptions::default()).unwrap());
    assert_eq!(out.len(), 50, "idle life does not hold the mix open");
    let idle_frames: Vec<FapFrame> = {
        let mut s = idle;
        (0..50)
            .map(|_| match s.pull().unwrap() {
                Pull::Frame(f) => f,
                _ => unreachable!(),
            })
            .collect()
    };
    for (f, i) in out.iter().zip(&idle_frames) {
        assert_eq!(f.get(3), Some(300.0));
        assert_eq!(f.viseme.select1, 10);
        assert_eq!(f.get(19), i.get(19), "the eyelids are idle life's");
        assert_eq!(f.get(23), i.get(23));
        assert_eq!(f.get(49), None, "idle's head is outside its groups");
    }
}

#[test]
fn a_later_layer_wins_and_an_added_layer_adds() {
    let one = |faps: &[(usize, f32)], viseme: Option<u8>| {
        let mut f = FapFrame::default();
        for &(n, v) in faps {
            f.set(n, v).unwrap();
        }
        if let Some(v) = viseme {
            f.mask.set(1, true);
            f.viseme = Viseme {
                select1: v,
                select2: 0,
                blend: 63,
                def: false,
            };
        }
        vec![f]
    };
    let out = mix(vec![
        layer(&one(&[(3, 100.0), (4, 10.0)], Some(2))),
        layer(&one(&[(3, 40.0)], Some(10))).with_blend(Blend::Add),
        layer(&one(&[(4, 7.0)], None)),
    ]);
    assert_eq!(out[0].get(3), Some(140.0), "low-level FAPs add");
    assert_eq!(out[0].get(4), Some(7.0), "the topmost plain layer replaces");
    // Two full visemes averaged: half each.
    let v = out[0].viseme;
    assert_eq!(([v.select1, v.select2], v.blend), ([2, 10], 32));
    let replaced = mix(vec![
        layer(&one(&[(3, 100.0)], Some(2))),
        layer(&one(&[(3, 40.0)], Some(10))),
    ]);
    assert_eq!(replaced[0].get(3), Some(40.0));
    assert_eq!(replaced[0].viseme.select1, 10);
}

#[test]
fn end_policies_and_bad_configurations() {
    let n = |k: usize| {
        (0..k)
            .map(|i| FapFrame {
                time_us: i as i64 * 40_000,
                ..FapFrame::default()
            })
            .collect::<Vec<_>>()
    };
    let run = |end| {
        drain(
            &mut Mixer::new(
                vec![layer(&n(5)), layer(&n(9))],
                MixOptions { fps: None, end },
            )
            .unwrap(),
        )
        .len()
    };
    assert_eq!(run(EndPolicy::Finite), 9);
    assert_eq!(run(EndPolicy::All), 9);
    assert_eq!(run(EndPolicy::First), 5);
    // At another rate the mix samples its layers.
    let mut m = Mixer::new(
        vec![layer(&n(25))],
        MixOptions {
            fps: Some(50.0),
            end: EndPolicy::Finite,
        },
    )
    .unwrap();
    assert_eq!(drain(&mut m).len(), 49);
    for bad in [
        r#"{"layers": []}"#,
        r#"{"layers": [{"source": "idle", "groups": ["lipz"]}]}"#,
        r#"{"layers": [{"source": "idle", "colour": 1}]}"#,
        r#"{"layers": [{"source": "idle"}], "end": "never"}"#,
    ] {
        let e = MixConfig::parse(bad).unwrap_err();
        assert!(matches!(e, SourceError::InvalidConfig(_)), "{bad}: {e}");
    }
    assert!(
        MixConfig::parse(r#"{"layers": [{"source": "idle", "groups": ["lipz"]}]}"#)
            .unwrap_err()
            .to_string()
            .contains("layers[0].groups")
    );
    assert!(mask_of("eyes").unwrap().contains(19));
}
