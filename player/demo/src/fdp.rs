//! The demo face's FDP: the vertex each feature point is bound to.
//!
//! Each feature point is placed where the standard puts it on a face of
//! this layout and bound to the nearest vertex of the parts it belongs to,
//! so that it moves with the face when FAPs deform it. Only 7.1 (the top of
//! the spine, inside the head) and 11.5 (above the skull) lie off the
//! surface and are bound to positions.

use std::collections::BTreeMap;

use fat::{Fdp, FeaturePoint, FeaturePointBinding};
use glam::Vec3;

use crate::geometry::{
    AX, AY, AZ, EYE_AZ, EYE_R, EyePart, Head, Kind, LID_R, MOUTH_HALF, MOUTH_Y, Part, SPINE_TOP,
    Side, eye_centre, front_z, lid_edge,
};

/// Finds the vertex nearest `target` among the parts `filter` accepts.
fn nearest(
    head: &Head,
    target: Vec3,
    filter: &dyn Fn(&Part, usize) -> bool,
) -> FeaturePointBinding {
    let mut best = (f32::INFINITY, 0usize, 0u32);
    for (m, part) in head.parts.iter().enumerate() {
        for (v, p) in part.mesh.positions.iter().enumerate() {
            if !filter(part, v) {
                continue;
            }
            let d = (*p - target).length_squared();
            if d < best.0 {
                best = (d, m, v as u32);
            }
        }
    }
    FeaturePointBinding::Vertex {
        mesh: best.1,
        vertex: best.2,
    }
}

/// The face surface at (x, y), before the eye sockets: where the feature
/// points on the face are looked for.
fn on_front(x: f32, y: f32) -> Vec3 {
    Vec3::new(x, y, front_z(x, y))
}

/// Binds every feature point that the FAPs, their FAPU and the FATs need.
pub(crate) fn build_fdp(head: &Head) -> Fdp {
    let mut points = BTreeMap::new();
    let surface = |part: &Part, _v: usize| part.kind == Kind::Surface;
    let lips_side = |side: i8| {
        move |part: &Part, v: usize| part.mesh.name == "Lips" && part.mouth_side[v] == side
    };
    let mut put = |g: u8, i: u8, b: FeaturePointBinding| {
        points.insert(FeaturePoint::new(g, i), b);
    };
    let y_m = MOUTH_Y;
    let c = MOUTH_HALF;
    // Group 2: chin, jaw, inner lip contour.
    put(2, 1, nearest(head, on_front(0.0, -0.9), &surface));
    put(2, 2, nearest(head, on_front(0.0, y_m), &lips_side(1)));
    put(2, 3, nearest(head, on_front(0.0, y_m), &lips_side(-1)));
    put(2, 4, nearest(head, on_front(c, y_m), &surface));
    put(2, 5, nearest(head, on_front(-c, y_m), &surface));
    put(2, 6, nearest(head, on_front(c / 2.0, y_m), &lips_side(1)));
    put(2, 7, nearest(head, on_front(-c / 2.0, y_m), &lips_side(1)));
    put(2, 8, nearest(head, on_front(c / 2.0, y_m), &lips_side(-1)));
    put(2, 9, nearest(head, on_front(-c / 2.0, y_m), &lips_side(-1)));
    put(2, 10, nearest(head, on_front(0.0, -0.79), &surface));
    put(2, 11, nearest(head, on_front(0.13, -0.8), &surface));
    put(2, 12, nearest(head, on_front(-0.13, -0.8), &surface));
    put(2, 13, nearest(head, on_front(0.47, -0.55), &surface));
    put(2, 14, nearest(head, on_front(-0.47, -0.55), &surface));
    // Group 3: eyes.
    for (side, k) in [(Side::Left, 0u8), (Side::Right, 1u8)] {
        let s = side.sign();
        let ec = eye_centre(s);
        let shell = |az: f32, e: f32| {
            ec + LID_R * Vec3::new(az.sin() * e.cos(), e.sin(), az.cos() * e.cos())
        };
        let edge = lid_edge(0.0);
        let upper = move |part: &Part, _v: usize| part.kind == Kind::UpperLid(side);
        let lower = move |part: &Part, _v: usize| part.kind == Kind::LowerLid(side);
        let pupil = move |part: &Part, _v: usize| part.kind == Kind::Eye(side, EyePart::Pupil);
        let lids = move |part: &Part, _v: usize| matches!(part.kind, Kind::UpperLid(sd) | Kind::LowerLid(sd) if sd == side);
        put(3, 1 + k, nearest(head, shell(0.0, edge), &upper));
        put(3, 3 + k, nearest(head, shell(0.0, -edge), &lower));
        put(
            3,
            5 + k,
            nearest(head, ec + Vec3::Z * EYE_R * 1.009, &pupil),
        );
        // Outer and inner corners: +x is outward for the left eye.
        let (outer_az, inner_az) = (s * EYE_AZ, -s * EYE_AZ);
        put(
            3,
            if side == Side::Left { 7 } else { 12 },
            nearest(head, shell(outer_az, 0.0), &lids),
        );
        put(
            3,
            if side == Side::Left { 11 } else { 8 },
            nearest(head, shell(inner_az, 0.0), &lids),
        );
        put(3, 9 + k, nearest(head, shell(0.0, -edge - 0.35), &lower));
        put(3, 13 + k, nearest(head, shell(0.0, edge + 0.35), &upper));
    }
    // Group 4: eyebrows (inner, top, outer).
    for (s, k) in [(1.0f32, 0u8), (-1.0, 1u8)] {
        put(4, 1 + k, nearest(head, on_front(s * 0.1, 0.2), &surface));
        put(4, 3 + k, nearest(head, on_front(s * 0.27, 0.255), &surface));
        put(4, 5 + k, nearest(head, on_front(s * 0.45, 0.19), &surface));
        put(5, 1 + k, nearest(head, on_front(s * 0.3, -0.3), &surface));
        put(5, 3 + k, nearest(head, on_front(s * 0.36, -0.1), &surface));
    }
    // Group 6: tongue.
    let tongue = |part: &Part, _v: usize| part.kind == Kind::Tongue;
    let ti = head.part(Kind::Tongue, "Tongue");
    let tp = &head.parts[ti].mesh.positions;
    let tip = tp
        .iter()
        .copied()
        .max_by(|a, b| a.z.total_cmp(&b.z))
        .expect("tongue");
    let top = tp
        .iter()
        .copied()
        .max_by(|a, b| a.y.total_cmp(&b.y))
        .expect("tongue");
    let lx = tp
        .iter()
        .copied()
        .max_by(|a, b| a.x.total_cmp(&b.x))
        .expect("tongue");
    let rx = tp
        .iter()
        .copied()
        .min_by(|a, b| a.x.total_cmp(&b.x))
        .expect("tongue");
    put(6, 1, nearest(head, tip, &tongue));
    put(6, 2, nearest(head, top, &tongue));
    put(6, 3, nearest(head, lx, &tongue));
    put(6, 4, nearest(head, rx, &tongue));
    // Group 7: the top of the spine.
    put(7, 1, FeaturePointBinding::Position(SPINE_TOP));
    // Group 8: outer lip contour.
    let lips = |part: &Part, _v: usize| part.mesh.name == "Lips";
    let up = |x: f32| {
        let t = (x.abs() / c).min(1.0);
        y_m + 0.05 * (1.0 - t * t).sqrt()
    };
    let low = |x: f32| {
        let t = (x.abs() / c).min(1.0);
        y_m - 0.065 * (1.0 - t * t).powf(0.6)
    };
    put(8, 1, nearest(head, on_front(0.0, up(0.0)), &lips));
    put(8, 2, nearest(head, on_front(0.0, low(0.0)), &lips));
    put(8, 3, nearest(head, on_front(c + 0.01, y_m), &surface));
    put(8, 4, nearest(head, on_front(-c - 0.01, y_m), &surface));
    put(8, 5, nearest(head, on_front(c / 2.0, up(c / 2.0)), &lips));
    put(8, 6, nearest(head, on_front(-c / 2.0, up(c / 2.0)), &lips));
    put(8, 7, nearest(head, on_front(c / 2.0, low(c / 2.0)), &lips));
    put(8, 8, nearest(head, on_front(-c / 2.0, low(c / 2.0)), &lips));
    put(
        8,
        9,
        nearest(head, on_front(-0.05, up(0.05) + 0.006), &lips),
    );
    put(
        8,
        10,
        nearest(head, on_front(0.05, up(0.05) + 0.006), &lips),
    );
    // Group 9: nose and teeth.
    put(9, 1, nearest(head, on_front(0.085, -0.26), &surface));
    put(9, 2, nearest(head, on_front(-0.085, -0.26), &surface));
    put(9, 3, nearest(head, on_front(0.0, -0.2), &surface));
    put(9, 4, nearest(head, on_front(-0.05, -0.3), &surface));
    put(9, 5, nearest(head, on_front(0.05, -0.3), &surface));
    put(9, 6, nearest(head, on_front(-0.04, 0.08), &surface));
    put(9, 7, nearest(head, on_front(0.04, 0.08), &surface));
    let teeth = |kind: Kind| move |part: &Part, _v: usize| part.kind == kind;
    let z_t = front_z(0.0, MOUTH_Y) - 0.045;
    put(
        9,
        8,
        nearest(
            head,
            Vec3::new(0.0, y_m + 0.075, z_t),
            &teeth(Kind::UpperTeeth),
        ),
    );
    put(
        9,
        9,
        nearest(
            head,
            Vec3::new(0.0, y_m - 0.065, z_t),
            &teeth(Kind::LowerTeeth),
        ),
    );
    put(
        9,
        10,
        nearest(
            head,
            Vec3::new(0.0, y_m + 0.003, z_t),
            &teeth(Kind::UpperTeeth),
        ),
    );
    put(
        9,
        11,
        nearest(
            head,
            Vec3::new(0.0, y_m - 0.003, z_t),
            &teeth(Kind::LowerTeeth),
        ),
    );
    put(9, 12, nearest(head, on_front(0.0, -0.05), &surface));
    put(9, 13, nearest(head, on_front(0.04, -0.05), &surface));
    put(9, 14, nearest(head, on_front(-0.04, -0.05), &surface));
    put(9, 15, nearest(head, on_front(0.0, -0.3), &surface));
    // Group 10: ears.
    for (side, k) in [(Side::Left, 0u8), (Side::Right, 1u8)] {
        let s = side.sign();
        let ear = move |part: &Part, _v: usize| part.kind == Kind::Ear(side);
        let ex = s * (AX + 0.04);
        put(10, 1 + k, nearest(head, Vec3::new(ex, 0.14, -0.07), &ear));
        put(10, 3 + k, nearest(head, Vec3::new(ex, -0.02, -0.17), &ear));
        put(10, 5 + k, nearest(head, Vec3::new(ex, -0.18, -0.07), &ear));
        let skin_side = move |part: &Part, v: usize| {
            part.kind == Kind::Surface && part.mesh.positions[v].x * s > 0.0
        };
        put(
            10,
            7 + k,
            nearest(head, Vec3::new(s * AX, -0.14, -0.02), &skin_side),
        );
        put(
            10,
            9 + k,
            nearest(head, Vec3::new(s * AX, 0.1, -0.02), &skin_side),
        );
    }
    // Group 11: hair line and skull.
    put(11, 1, nearest(head, on_front(0.0, 0.64), &surface));
    put(11, 2, nearest(head, on_front(-0.3, 0.6), &surface));
    put(11, 3, nearest(head, on_front(0.3, 0.6), &surface));
    put(11, 4, nearest(head, Vec3::new(0.0, AY, 0.0), &surface));
    put(
        11,
        5,
        FeaturePointBinding::Position(Vec3::new(0.0, AY + 0.03, 0.0)),
    );
    put(
        11,
        6,
        nearest(head, Vec3::new(0.0, 0.0, -AZ * 1.12), &surface),
    );
    Fdp { points }
}

#[cfg(test)]
mod tests {
    use crate::face;

    #[test]
    fn fapu_are_those_of_a_plausible_face() {
        let f = face().fapu().expect("FAPU");
        // Proportions of an adult face: eye separation about 1.3 mouth widths,
        // the iris about a fifth of the eye separation.
        assert!((1.1..1.6).contains(&(f.es0 / f.mw0)), "{f:?}");
        assert!((0.15..0.3).contains(&(f.irisd0 / f.es0)), "{f:?}");
        assert!(f.ens0 > f.mns0 && f.mns0 > 0.1, "{f:?}");
    }
}
