//! Spot checks of the standard's tables against `reference/mpeg4-fba.md`.

use fat::fap::{self, Directionality, FapuKind, Motion};
use fat::{FeaturePoint, expression, feature_points, viseme};
use glam::Vec3;

#[test]
fn fap_rows_match_the_reference() {
    // (number, name, unit, bidirectional, +dir, group, FP, QP, I max, P max), copied from §1.
    type Row = (
        usize,
        &'static str,
        FapuKind,
        bool,
        Vec3,
        u8,
        (u8, u8),
        u16,
        u16,
        u16,
    );
    let rows: [Row; 10] = [
        (
            3,
            "open_jaw",
            FapuKind::MNS,
            false,
            Vec3::NEG_Y,
            2,
            (2, 1),
            4,
            1080,
            360,
        ),
        (
            6,
            "stretch_l_cornerlip",
            FapuKind::MW,
            true,
            Vec3::X,
            2,
            (2, 4),
            2,
            600,
            180,
        ),
        (
            15,
            "shift_jaw",
            FapuKind::MW,
            true,
            Vec3::NEG_X,
            2,
            (2, 1),
            1,
            1080,
            360,
        ),
        (
            19,
            "close_t_l_eyelid",
            FapuKind::IRISD,
            true,
            Vec3::NEG_Y,
            3,
            (3, 1),
            1,
            1080,
            600,
        ),
        (
            37,
            "squeeze_l_eyebrow",
            FapuKind::ES,
            true,
            Vec3::NEG_X,
            4,
            (4, 1),
            1,
            900,
            300,
        ),
        (
            41,
            "lift_l_cheek",
            FapuKind::ENS,
            false,
            Vec3::Y,
            5,
            (5, 3),
            2,
            600,
            180,
        ),
        (
            45,
            "thrust_tongue_tip",
            FapuKind::MW,
            true,
            Vec3::Z,
            6,
            (6, 1),
            1,
            1080,
            420,
        ),
        (
            53,
            "stretch_l_cornerlip_o",
            FapuKind::MW,
            true,
            Vec3::X,
            8,
            (8, 3),
            2,
            600,
            180,
        ),
        (
            63,
            "raise_nose",
            FapuKind::ENS,
            true,
            Vec3::Y,
            9,
            (9, 3),
            1,
            680,
            180,
        ),
        (
            68,
            "pull_r_ear",
            FapuKind::ENS,
            true,
            Vec3::NEG_X,
            10,
            (10, 4),
            1,
            900,
            300,
        ),
    ];
    for (n, name, unit, bi, dir, group, (g, i), qp, imax, pmax) in rows {
        let f = fap::info(n).unwrap();
        assert_eq!(f.name, name);
        assert_eq!(f.unit, Some(unit), "{name}");
        assert_eq!(f.is_bidirectional(), bi, "{name}");
        assert_eq!(f.direction.map(Vec3::from), Some(dir), "{name}");
        assert_eq!(f.group, group, "{name}");
        assert_eq!(f.feature_points, &[FeaturePoint::new(g, i)], "{name}");
        assert_eq!(
            (f.qp, f.intra_max, f.predicted_max),
            (qp, imax, pmax),
            "{name}"
        );
        assert_eq!(fap::by_name(name).unwrap().number, n);
    }
}

#[test]
fn unidirectional_faps_are_the_five_gpac_bounds_say() {
    let uni: Vec<usize> = fap::FAPS
        .iter()
        .filter(|f| f.directionality == Some(Directionality::Unidirectional))
        .map(|f| f.number)
        .collect();
    assert_eq!(uni, vec![3, 14, 41, 42, 47]);
}

#[test]
fn angle_faps_rotate_about_the_standard_axes() {
    let au: Vec<usize> = fap::FAPS
        .iter()
        .filter(|f| f.unit == Some(FapuKind::AU))
        .map(|f| f.number)
        .collect();
    assert_eq!(au, vec![23, 24, 25, 26, 47, 48, 49, 50]);
    assert_eq!(
        fap::info(48).unwrap().motion,
        Motion::Rotation {
            axis: [1.0, 0.0, 0.0]
        }
    );
    assert_eq!(
        fap::info(49).unwrap().motion,
        Motion::Rotation {
            axis: [0.0, 1.0, 0.0]
        }
    );
    assert_eq!(
        fap::info(50).unwrap().motion,
        Motion::Rotation {
            axis: [0.0, 0.0, 1.0]
        }
    );
    // A positive rotation about the axis moves the front of the face in +dir.
    for n in [23, 24, 25, 26, 48, 49, 50] {
        let f = fap::info(n).unwrap();
        let Motion::Rotation { axis } = f.motion else {
            panic!("FAP {n}")
        };
        let axis = Vec3::from(axis);
        let direction = f.direction.map(Vec3::from);
        let front = glam::Quat::from_axis_angle(axis, 0.1) * Vec3::Z;
        let moved = front - Vec3::Z;
        if n == 50 {
            // Roll moves the top of the head, not the front.
            let top = glam::Quat::from_axis_angle(axis, 0.1) * Vec3::Y - Vec3::Y;
            assert!(top.dot(direction.unwrap()) > 0.0);
        } else {
            assert!(moved.dot(direction.unwrap()) > 0.0, "FAP {n}");
        }
    }
}

#[test]
fn bifs_spellings() {
    assert_eq!(fap::info(6).unwrap().bifs_name, "stretch_l_corner");
    assert_eq!(fap::info(10).unwrap().bifs_name, "lower_b_lip_lm");
    assert_eq!(fap::info(54).unwrap().bifs_name, "stretch_r_cornerlip");
    assert_eq!(fap::by_any_name("strecth_l_nose").unwrap().number, 61);
}

#[test]
fn group_mask_bits() {
    let bits: Vec<u8> = fap::GROUPS.iter().map(|g| g.mask_bits).collect();
    assert_eq!(bits, vec![2, 16, 12, 8, 4, 5, 3, 10, 4, 4]);
    let starts: Vec<usize> = fap::GROUPS.iter().map(|g| g.first - 1).collect();
    assert_eq!(starts, vec![0, 2, 18, 30, 38, 42, 47, 50, 60, 64]);
}

#[test]
fn feature_points_visemes_expressions() {
    assert_eq!(feature_points::ALL.len(), 84);
    let fp = |g, i| {
        feature_points::info(FeaturePoint::new(g, i))
            .unwrap()
            .description
    };
    assert_eq!(fp(2, 1), "bottom of the chin");
    assert_eq!(fp(9, 15), "bottom middle edge of nose");
    assert!(fp(2, 6).contains("left"));
    assert_eq!(viseme::VISEMES.len(), 15);
    assert_eq!(viseme::VISEMES[7].name, "viseme_SS");
    assert_eq!(viseme::VISEMES[7].phonemes, &["s", "z"]);
    assert_eq!(expression::EXPRESSIONS[3].name, "anger");
    assert_eq!(expression::EXPRESSIONS.len(), 7);
}
