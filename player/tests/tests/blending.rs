//! The blending rule: low-level FAPs add, visemes blend, expressions scale,
//! high-level movements average.

use fat::{Expression, FapFrame, FatTarget, Viseme};
use glam::Vec3;
use player::{Engine, FapState};

use crate::common::{assert_close, eval, grid, linear, model};

const UP: Vec3 = Vec3::new(0.0, 1.0, 0.0);
const LEFT: Vec3 = Vec3::new(1.0, 0.0, 0.0);
const FWD: Vec3 = Vec3::new(0.0, 0.0, 1.0);

/// Vertex 0 moved up by viseme 1, left by viseme 2, forward by expression
/// 1 and back-left by expression 2 (each at full weight 63); FAPs 3 and 4
/// move it down and forward by 1 per 100 units.
fn engine() -> Engine {
    let fats = vec![
        linear(FatTarget::Viseme(1), vec![0], 63.0, vec![UP]),
        linear(FatTarget::Viseme(2), vec![0], 63.0, vec![LEFT]),
        linear(FatTarget::Expression(1), vec![0], 63.0, vec![FWD * 2.0]),
        linear(FatTarget::Expression(2), vec![0], 63.0, vec![-FWD + LEFT]),
        linear(FatTarget::LowLevel(3), vec![0], 100.0, vec![-UP]),
        linear(FatTarget::LowLevel(4), vec![0], 100.0, vec![FWD]),
    ];
    Engine::new(&model(grid(2, 2), fats)).unwrap()
}

fn with_viseme(select1: u8, select2: u8, blend: u8) -> FapFrame {
    let mut f = FapFrame::default();
    f.mask.set(1, true);
    f.viseme = Viseme {
        select1,
        select2,
        blend,
        def: false,
    };
    f
}

fn with_expression(frame: &mut FapFrame, select1: u8, intensity1: u8, select2: u8, intensity2: u8) {
    frame.mask.set(2, true);
    frame.expression = Expression {
        select1,
        intensity1,
        select2,
        intensity2,
        ..Default::default()
    };
}

fn vertex0(engine: &Engine, frame: &FapFrame) -> Vec3 {
    let mut s = FapState::default();
    s.apply(frame);
    eval(engine, &s).meshes[0].positions[0]
}

#[test]
fn viseme_blend_63_shows_select1_alone() {
    assert_eq!(vertex0(&engine(), &with_viseme(1, 2, 63)), UP);
}

#[test]
fn viseme_blend_0_shows_select2_alone() {
    assert_eq!(vertex0(&engine(), &with_viseme(1, 2, 0)), LEFT);
}

#[test]
fn viseme_blend_midpoint_weighs_both() {
    let b = 31.5_f32 / 63.0;
    let got = vertex0(&engine(), &with_viseme(1, 2, 21));
    let w1 = 21.0 / 63.0;
    assert_close(got, UP * w1 + LEFT * (1.0 - w1), 1e-6);
    // blend 31 and 32 straddle the middle symmetrically.
    let lo = vertex0(&engine(), &with_viseme(1, 2, 31));
    let hi = vertex0(&engine(), &with_viseme(1, 2, 32));
    assert_close((lo + hi) * 0.5, (UP + LEFT) * b, 1e-6);
}

#[test]
fn neutral_viseme_selects_nothing() {
    // select1 = 0 (neutral) at blend 63: nothing moves.
    assert_eq!(vertex0(&engine(), &with_viseme(0, 2, 63)), Vec3::ZERO);
}

#[test]
fn expressions_scale_by_intensity_and_add() {
    let mut f = FapFrame::default();
    with_expression(&mut f, 1, 63, 0, 0);
    assert_eq!(vertex0(&engine(), &f), FWD * 2.0);
    with_expression(&mut f, 1, 21, 0, 0);
    assert_close(vertex0(&engine(), &f), FWD * 2.0 * (21.0 / 63.0), 1e-6);
    with_expression(&mut f, 1, 42, 2, 21);
    let want = FWD * 2.0 * (42.0 / 63.0) + (-FWD + LEFT) * (21.0 / 63.0);
    assert_close(vertex0(&engine(), &f), want, 1e-6);
}

#[test]
fn viseme_and_expression_together_are_averaged() {
    let mut f = with_viseme(1, 2, 63);
    with_expression(&mut f, 1, 63, 0, 0);
    let got = vertex0(&engine(), &f);
    assert_close(got, (UP + FWD * 2.0) * 0.5, 1e-6);
    // Neither alone is halved.
    assert_eq!(vertex0(&engine(), &with_viseme(1, 2, 63)), UP);
}

#[test]
fn table_inputs_state_each_fats_variable_and_factor() {
    let e = engine();
    let mut f = with_viseme(1, 2, 63);
    with_expression(&mut f, 1, 63, 0, 0);
    f.set(3, 40.0).unwrap();
    let mut state = FapState::default();
    state.apply(&f);
    let got: Vec<(usize, f32, f32)> = e
        .table_inputs(&state)
        .map(|i| (i.fat, i.variable, i.factor))
        .collect();
    // Viseme 1 and expression 1 at 63, both halved; FAP 3 whole.
    assert_eq!(
        got,
        vec![
            (0, 63.0, 0.5),
            (1, 0.0, 0.5),
            (2, 63.0, 0.5),
            (3, 0.0, 0.5),
            (4, 40.0, 1.0),
            (5, 0.0, 1.0),
        ]
    );
    assert_eq!(e.fat_count(), 6);
    // With the expression gone nothing is halved.
    let mut state = FapState::default();
    state.apply(&with_viseme(1, 2, 63));
    assert!(e.table_inputs(&state).all(|i| i.factor == 1.0));
}

#[test]
fn low_level_faps_add_up() {
    let e = engine();
    let mut a = FapFrame::default();
    a.set(3, 50.0).unwrap();
    let mut b = FapFrame::default();
    b.set(4, 30.0).unwrap();
    let mut both = a;
    both.set(4, 30.0).unwrap();
    let (va, vb, vab) = (vertex0(&e, &a), vertex0(&e, &b), vertex0(&e, &both));
    assert_close(va, -UP * 0.5, 1e-6);
    assert_close(vb, FWD * 0.3, 1e-6);
    assert_close(vab, va + vb, 1e-6);
}

#[test]
fn low_level_adds_unscaled_to_the_averaged_high_level() {
    let mut f = with_viseme(1, 2, 63);
    with_expression(&mut f, 1, 63, 0, 0);
    f.set(3, 100.0).unwrap();
    assert_close(vertex0(&engine(), &f), (UP + FWD * 2.0) * 0.5 - UP, 1e-6);
}

#[test]
fn several_tables_for_one_target_add_up() {
    let mut fats = vec![linear(
        FatTarget::LowLevel(3),
        vec![0, 1],
        100.0,
        vec![UP, UP],
    )];
    fats.push(linear(FatTarget::LowLevel(3), vec![1], 100.0, vec![LEFT]));
    let e = Engine::new(&model(grid(2, 2), fats)).unwrap();
    let mut s = FapState::default();
    s.set_fap(3, 100.0).unwrap();
    let out = eval(&e, &s);
    assert_eq!(out.meshes[0].positions[0], UP);
    assert_eq!(out.meshes[0].positions[1], Vec3::X + UP + LEFT);
}

#[test]
fn piecewise_tables_follow_their_intervals_and_extrapolate() {
    // Borders -100, 0, 100, 200: at -100 the vertex is 1 down, at 100 1 up,
    // at 200 3 up (a steeper second interval).
    let mut t = linear(FatTarget::LowLevel(5), vec![0], 100.0, vec![UP]);
    t.meshes[0].borders = vec![-100.0, 0.0, 100.0, 200.0];
    t.meshes[0].displacements = vec![-UP, Vec3::ZERO, UP, UP * 3.0];
    let e = Engine::new(&model(grid(2, 2), vec![t])).unwrap();
    let at = |v: f32| {
        let mut s = FapState::default();
        s.set_fap(5, v).unwrap();
        eval(&e, &s).meshes[0].positions[0].y
    };
    assert_eq!(at(0.0), 0.0);
    assert_eq!(at(50.0), 0.5);
    assert_eq!(at(150.0), 2.0);
    assert_eq!(at(300.0), 5.0);
    assert_eq!(at(-50.0), -0.5);
    assert_eq!(at(-200.0), -2.0);
}

#[test]
fn masked_off_faps_hold_their_value() {
    let e = engine();
    let mut s = FapState::default();
    let mut first = FapFrame::default();
    first.set(3, 40.0).unwrap();
    first.set(4, 10.0).unwrap();
    s.apply(&first);
    let mut second = FapFrame::default();
    second.set(4, 20.0).unwrap();
    s.apply(&second);
    assert_eq!(s.fap(3), 40.0, "FAP 3 was masked off in the second frame");
    assert_eq!(s.fap(4), 20.0);
    assert_close(
        eval(&e, &s).meshes[0].positions[0],
        -UP * 0.4 + FWD * 0.2,
        1e-6,
    );
    // A frame carrying FAP 1 only leaves the expression and the FAPs alone.
    let mut third = with_viseme(1, 0, 63);
    third.mask.set(1, true);
    let mut withexpr = FapFrame::default();
    with_expression(&mut withexpr, 2, 63, 0, 0);
    s.apply(&withexpr);
    s.apply(&third);
    assert_eq!(s.expressions[2], 1.0);
    assert_eq!(s.visemes[1], 1.0);
    assert_eq!(s.fap(3), 40.0);
}

#[test]
fn bad_models_are_rejected_naming_the_table() {
    let t = linear(FatTarget::LowLevel(3), vec![0, 9], 100.0, vec![UP, UP]);
    let err = Engine::new(&model(grid(2, 2), vec![t]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("FAT 0") && err.contains("vertex 9"), "{err}");
    let mut t = linear(FatTarget::LowLevel(3), vec![0], 100.0, vec![UP]);
    t.meshes[0].borders = vec![10.0, 100.0];
    let err = Engine::new(&model(grid(2, 2), vec![t]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("do not contain 0"), "{err}");
    let t = linear(FatTarget::LowLevel(70), vec![0], 100.0, vec![UP]);
    assert!(Engine::new(&model(grid(2, 2), vec![t])).is_err());
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// blend 63 shows select1 alone and blend 0 select2 alone, exactly,
        /// for any pair of visemes (including the neutral 0 and equal pairs).
        #[test]
        fn viseme_blend_ends_reproduce_one_viseme(s1 in 0u8..=2, s2 in 0u8..=2) {
            let e = engine();
            let alone = |v: u8| vertex0(&e, &with_viseme(v, 0, 63));
            prop_assert_eq!(vertex0(&e, &with_viseme(s1, s2, 63)), alone(s1));
            prop_assert_eq!(vertex0(&e, &with_viseme(s1, s2, 0)), alone(s2));
        }

        /// A FAP that no frame after the first carries keeps its first value,
        /// whatever else the later frames carry.
        #[test]
        fn masked_off_faps_hold_through_any_sequence(
            first in -500.0f32..500.0,
            later in proptest::collection::vec((4usize..=68, -500.0f32..500.0), 0..20),
        ) {
            let mut s = FapState::default();
            let mut f = FapFrame::default();
            f.set(3, first).unwrap();
            s.apply(&f);
            for (fap, v) in later {
                let mut g = FapFrame::default();
                g.set(fap, v).unwrap();
                s.apply(&g);
                prop_assert_eq!(s.fap(3), first);
                prop_assert_eq!(s.fap(fap), v);
            }
        }

        /// Along the blend, the vertex moves on the straight line between
        /// the two visemes, monotonically.
        #[test]
        fn viseme_blend_is_monotone(a in 0u8..=62) {
            let e = engine();
            let lo = vertex0(&e, &with_viseme(1, 2, a));
            let hi = vertex0(&e, &with_viseme(1, 2, a + 1));
            prop_assert!(hi.y > lo.y && hi.x < lo.x, "{} -> {}", lo, hi);
        }
    }
}
