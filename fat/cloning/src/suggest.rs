//! Feature points proposed from a face's geometry, for a person to check
//! (`facekit fdp suggest` draws them on a picture).
//!
//! The face must be in MPEG-4's orientation (+y up, looking along +z, +x
//! its left). The nose tip is the front-most point near the middle; the
//! profile along the symmetry plane below it gives, by its extremes, the
//! bottom of the nose, the lips and the mouth line between them, and the
//! chin; mesh borders (the mouth opening, the eye openings) give the mouth
//! and eye corners and the lids when the mesh has them, proportions
//! otherwise; eyeballs give the pupils. Left and right points are made
//! mirror images of each other about the nose tip's plane, and every point
//! is bound to its nearest vertex. [`Suggestion::how`] says how each point
//! was found.

use std::collections::{BTreeMap, HashMap};

use fat::{FaceModel, Fdp, FeaturePoint, FeaturePointBinding};
use glam::Vec3;
use thiserror::Error;

use crate::space::{Layer, mesh_layers, transform_worlds};

/// Why no feature points could be proposed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SuggestError {
    /// The model has no skin surface to look at.
    #[error("the model has no surface to find feature points on")]
    NoSurface,
    /// The surface is not shaped like a face in MPEG-4's orientation.
    #[error("the surface does not look like a face looking along +z with +y up: {0}")]
    NotAFace(String),
}

/// Proposed feature points.
#[derive(Clone, Debug, PartialEq)]
pub struct Suggestion {
    /// The points, each bound to a vertex.
    pub fdp: Fdp,
    /// How each point was found ("profile: local minimum below the nose
    /// tip", "proportion", ...).
    pub how: BTreeMap<FeaturePoint, String>,
}

struct Surface {
    points: Vec<(Vec3, usize, u32)>,
}

impl Surface {
    fn nearest(&self, p: Vec3) -> Option<(Vec3, usize, u32)> {
        self.points
            .iter()
            .min_by(|a, b| {
                (a.0 - p)
                    .length_squared()
                    .total_cmp(&(b.0 - p).length_squared())
            })
            .copied()
    }
}

/// Proposes feature points for `model` from its geometry.
pub fn suggest_fdp(model: &FaceModel) -> Result<Suggestion, SuggestError> {
    let worlds = transform_worlds(model);
    let layers = mesh_layers(model);
    let mut skin = Surface { points: Vec::new() };
    let mut eyes = Surface { points: Vec::new() };
    let mut border: Vec<Vec3> = Vec::new();
    for (m, mesh) in model.meshes.iter().enumerate() {
        let w = mesh
            .parent
            .and_then(|p| worlds.get(p).copied())
            .unwrap_or(glam::Mat4::IDENTITY);
        let world: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|p| w.transform_point3(*p))
            .collect();
        let into = match layers[m] {
            Layer::Skin => &mut skin,
            Layer::Eyes => &mut eyes,
            _ => continue,
        };
        for (v, p) in world.iter().enumerate() {
            if p.is_finite() {
                into.points.push((*p, m, v as u32));
            }
        }
        if layers[m] == Layer::Skin {
            let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
            for t in &mesh.triangles {
                for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            for ((a, b), n) in edges {
                if n == 1 {
                    for v in [a, b] {
                        if let Some(p) = world.get(v as usize) {
                            border.push(*p);
                        }
                    }
                }
            }
        }
    }
    if skin.points.len() < 10 {
        return Err(SuggestError::NoSurface);
    }
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (p, _, _) in &skin.points {
        min = min.min(*p);
        max = max.max(*p);
    }
    let size = max - min;
    if !(size.x > 0.0 && size.y > 0.0 && size.z > 0.0) {
        return Err(SuggestError::NotAFace(format!(
            "the surface is flat ({size})"
        )));
    }
    let (w, h) = (size.x, size.y);
    let mut how = BTreeMap::new();
    let mut put: BTreeMap<FeaturePoint, Vec3> = BTreeMap::new();
    let mut note = |fp: (u8, u8), p: Vec3, why: &str, put: &mut BTreeMap<FeaturePoint, Vec3>| {
        let fp = FeaturePoint::new(fp.0, fp.1);
        put.insert(fp, p);
        how.insert(fp, why.to_string());
    };

    // The nose tip: the front-most point near the middle.
    let cx0 = 0.5 * (min.x + max.x);
    let nose = skin
        .points
        .iter()
        .filter(|(p, _, _)| {
            (p.x - cx0).abs() < 0.15 * w && p.y > min.y + 0.15 * h && p.y < max.y - 0.15 * h
        })
        .max_by(|a, b| a.0.z.total_cmp(&b.0.z))
        .map(|x| x.0)
        .ok_or_else(|| SuggestError::NotAFace("nothing near the middle".into()))?;
    let cx = nose.x;
    note((9, 3), nose, "front-most point near the middle", &mut put);
    // The eyeballs' front-most points above the nose tip (an eye mesh may
    // hold the teeth too) give the scale of the face.
    let mut pupils = [None, None];
    for (k, sign) in [(0usize, 1.0f32), (1, -1.0)] {
        pupils[k] = eyes
            .points
            .iter()
            .filter(|(p, _, _)| (p.x - cx) * sign > 0.02 * w && p.y > nose.y)
            .max_by(|a, b| a.0.z.total_cmp(&b.0.z))
            .map(|x| x.0);
    }
    // The eye separation, or a guess from the width of the head at the nose.
    let es = match pupils {
        [Some(l), Some(r)] => (l.x - r.x).abs(),
        _ => {
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for (p, _, _) in &skin.points {
                if (p.y - nose.y).abs() < 0.02 * h {
                    lo = lo.min(p.x);
                    hi = hi.max(p.x);
                }
            }
            if hi > lo { 0.45 * (hi - lo) } else { 0.35 * w }
        }
    };
    let min = Vec3::new(min.x, min.y.max(nose.y - 2.0 * es), min.z);

    // The profile below the nose: the front-most z in each band of height.
    let bins = 80usize;
    let dy = (nose.y - min.y) / bins as f32;
    let mut profile = vec![(f32::NEG_INFINITY, Vec3::ZERO); bins];
    for half in [0.02f32, 0.04, 0.08] {
        for (p, _, _) in &skin.points {
            if (p.x - cx).abs() > half * es || p.y >= nose.y || p.y < min.y {
                continue;
            }
            let k = (((nose.y - p.y) / dy) as usize).min(bins - 1);
            if p.z > profile[k].0 {
                profile[k] = (p.z, *p);
            }
        }
        if profile.iter().filter(|b| b.0.is_finite()).count() > bins / 4 {
            break;
        }
    }
    // Fill empty bands (an open mouth) with the lowest z, smooth.
    // An empty band (an open mouth, a sparse mesh) takes its nearest
    // filled neighbour's point.
    let filled: Vec<usize> = (0..bins).filter(|&k| profile[k].0.is_finite()).collect();
    if filled.is_empty() {
        return Err(SuggestError::NotAFace(
            "nothing below the nose tip near the middle".into(),
        ));
    }
    for k in 0..bins {
        if !profile[k].0.is_finite() {
            let near = *filled
                .iter()
                .min_by_key(|&&f| f.abs_diff(k))
                .expect("not empty");
            profile[k] = profile[near];
        }
    }
    let raw: Vec<f32> = profile.iter().map(|b| b.0).collect();
    let smooth: Vec<f32> = (0..bins)
        .map(|k| {
            let (a, b) = (k.saturating_sub(2), (k + 2).min(bins - 1));
            raw[a..=b].iter().sum::<f32>() / (b - a + 1) as f32
        })
        .collect();
    let y_of = |k: usize| nose.y - (k as f32 + 0.5) * dy;
    let bin_of = |y: f32| (((nose.y - y) / dy).max(0.0) as usize).min(bins - 1);
    let arg = |a: f32, b: f32, max: bool| {
        // The band between heights a > b where the profile is highest
        // (max) or deepest.
        let (ka, kb) = (bin_of(a), bin_of(b));
        (ka..=kb.max(ka)).max_by(|&i, &j| {
            let o = smooth[i].total_cmp(&smooth[j]);
            if max { o } else { o.reverse() }
        })
    };
    // The mouth: the border of the mouth opening when the mesh has one
    // (its vertices below the nose, near the middle, at the front), else
    // the deepest notch of the profile under the nose.
    let opening: Vec<Vec3> = border
        .iter()
        .filter(|p| {
            (p.x - cx).abs() < 0.45 * es
                && p.y < nose.y - 0.25 * es
                && p.y > nose.y - 1.3 * es
                && p.z > nose.z - 0.7 * es
        })
        .copied()
        .collect();
    let (y_mouth, why_mouth) = if opening.len() >= 6 {
        let mid: Vec<&Vec3> = opening
            .iter()
            .filter(|p| (p.x - cx).abs() < 0.1 * es)
            .collect();
        let y = if mid.is_empty() {
            opening.iter().map(|p| p.y).sum::<f32>() / opening.len() as f32
        } else {
            let (lo, hi) = mid
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.y), hi.max(p.y))
                });
            0.5 * (lo + hi)
        };
        (y, "the mouth opening's border")
    } else {
        let k = arg(nose.y - 0.3 * es, nose.y - 1.2 * es, false)
            .ok_or_else(|| SuggestError::NotAFace("no profile under the nose".into()))?;
        (y_of(k), "profile: the deepest notch under the nose")
    };
    let lip = 0.3 * es;
    let k81 = arg(y_mouth + lip, y_mouth, true);
    let k82 = arg(y_mouth, y_mouth - lip, true);
    let (Some(k81), Some(k82)) = (k81, k82) else {
        return Err(SuggestError::NotAFace(
            "no lips around the mouth line".into(),
        ));
    };
    let k915 = arg(nose.y - 0.05 * es, y_of(k81) + 0.05 * es, false).unwrap_or(k81);
    let k_sulcus = arg(y_of(k82) - 0.05 * es, y_of(k82) - 0.5 * es, false).unwrap_or(k82);
    let k210 = arg(y_of(k_sulcus) - 0.03 * es, y_of(k_sulcus) - 0.6 * es, true).unwrap_or(k_sulcus);
    let at_bin = |k: usize| profile[k].1;
    note(
        (9, 15),
        at_bin(k915),
        "profile: the hollow under the nose",
        &mut put,
    );
    note((8, 1), at_bin(k81), "profile: the upper lip", &mut put);
    note((8, 2), at_bin(k82), "profile: the lower lip", &mut put);
    note((2, 10), at_bin(k210), "profile: the chin", &mut put);
    let _ = why_mouth;
    let mouth_z = at_bin(bin_of(y_mouth)).z.min(at_bin(k81).z);
    let lip_height = y_of(k81) - y_of(k82);
    // Inner lip points: the nearest midline vertices above and below the line.
    let near_mid = |above: bool| {
        skin.points
            .iter()
            .filter(|(p, _, _)| {
                (p.x - cx).abs() < 0.08 * es
                    && (p.y - y_mouth).abs() < 0.5 * lip_height
                    && if above {
                        p.y >= y_mouth
                    } else {
                        p.y <= y_mouth
                    }
                    && p.z > mouth_z - 0.25 * es
            })
            .min_by(|a, b| (a.0.y - y_mouth).abs().total_cmp(&(b.0.y - y_mouth).abs()))
            .map(|x| x.0)
    };
    let mouth_mid = Vec3::new(cx, y_mouth, mouth_z);
    note(
        (2, 2),
        near_mid(true).unwrap_or(mouth_mid),
        "profile: above the mouth line",
        &mut put,
    );
    note(
        (2, 3),
        near_mid(false).unwrap_or(mouth_mid),
        "profile: below the mouth line",
        &mut put,
    );
    // The chin's bottom: the lowest front point under the chin boss.
    let boss = put[&FeaturePoint::new(2, 10)];
    if let Some(c) = skin
        .points
        .iter()
        .filter(|(p, _, _)| {
            (p.x - cx).abs() < 0.1 * es
                && p.y < boss.y
                && p.y > boss.y - 0.5 * es
                && p.z > boss.z - 0.3 * es
        })
        .min_by(|a, b| a.0.y.total_cmp(&b.0.y))
    {
        note(
            (2, 1),
            c.0,
            "the lowest front point under the chin",
            &mut put,
        );
    }
    if let Some(top) = skin
        .points
        .iter()
        .filter(|(p, _, _)| (p.x - cx).abs() < 0.05 * w)
        .max_by(|a, b| a.0.y.total_cmp(&b.0.y))
    {
        note(
            (11, 4),
            top.0,
            "the highest point near the middle",
            &mut put,
        );
    }

    // Eyes: the eyeballs' front-most points, or proportions.
    let eye_y_guess = nose.y + 0.8 * (nose.y - y_mouth);
    let (left_pupil, right_pupil, why_pupil) = match pupils {
        [Some(l), Some(r)] => (l, r, "the eyeball's front-most point"),
        _ => {
            let guess = |s: f32| {
                let q = Vec3::new(cx + s * 0.5 * es, eye_y_guess, max.z);
                skin.nearest(q).map(|x| x.0).unwrap_or(q)
            };
            (guess(1.0), guess(-1.0), "proportion (no eyeballs)")
        }
    };
    // Eye openings: the border vertices around each pupil.
    let eye_r = 0.35 * (left_pupil.x - right_pupil.x).abs();
    for (pupil, sign, ids) in [
        (
            left_pupil,
            1.0f32,
            [(3, 5), (3, 7), (3, 11), (3, 1), (3, 3)],
        ),
        (right_pupil, -1.0, [(3, 6), (3, 12), (3, 8), (3, 2), (3, 4)]),
    ] {
        note(ids[0], pupil, why_pupil, &mut put);
        let around: Vec<Vec3> = border
            .iter()
            .filter(|p| {
                (p.x - pupil.x).abs() < eye_r
                    && (p.y - pupil.y).abs() < 0.6 * eye_r
                    && p.z > pupil.z - eye_r
            })
            .copied()
            .collect();
        let (outer, inner, upper, lower, why) = if around.len() >= 6 {
            let by = |f: &dyn Fn(&Vec3) -> f32| {
                *around
                    .iter()
                    .max_by(|a, b| f(a).total_cmp(&f(b)))
                    .expect("not empty")
            };
            let mid_x = |p: &Vec3| -(p.x - pupil.x).abs();
            let top = around
                .iter()
                .filter(|p| p.y > pupil.y)
                .max_by(|a, b| mid_x(a).total_cmp(&mid_x(b)))
                .copied();
            let bottom = around
                .iter()
                .filter(|p| p.y < pupil.y)
                .max_by(|a, b| mid_x(a).total_cmp(&mid_x(b)))
                .copied();
            (
                by(&|p| p.x * sign),
                by(&|p| -p.x * sign),
                top.unwrap_or(pupil + Vec3::Y * 0.3 * eye_r),
                bottom.unwrap_or(pupil - Vec3::Y * 0.3 * eye_r),
                "the eye opening's border",
            )
        } else {
            (
                pupil + Vec3::X * sign * 0.6 * eye_r,
                pupil - Vec3::X * sign * 0.6 * eye_r,
                pupil + Vec3::Y * 0.3 * eye_r,
                pupil - Vec3::Y * 0.3 * eye_r,
                "proportion (no eye opening in the mesh)",
            )
        };
        note(ids[1], outer, why, &mut put);
        note(ids[2], inner, why, &mut put);
        note(ids[3], upper, why, &mut put);
        note(ids[4], lower, why, &mut put);
    }

    // Mouth corners: the mouth opening's border, or proportion.
    let half = 0.5 * lip_height.max(0.02 * h);
    let mouth_border: Vec<Vec3> = border
        .iter()
        .filter(|p| {
            (p.y - y_mouth).abs() < half && (p.x - cx).abs() < 0.9 * es && p.z > nose.z - 1.2 * es
        })
        .copied()
        .collect();
    let (corner, why) = if mouth_border.len() >= 4 {
        let c = mouth_border
            .iter()
            .max_by(|a, b| (a.x - cx).abs().total_cmp(&(b.x - cx).abs()))
            .copied()
            .expect("not empty");
        (c.x - cx, "the mouth opening's border")
    } else {
        (
            0.8 * 0.5 * (left_pupil.x - right_pupil.x),
            "proportion (0.8 of the pupils' distance)",
        )
    };
    let corner = corner.abs().max(0.15 * es);
    for (fp, s) in [
        ((8, 3), 1.0f32),
        ((8, 4), -1.0),
        ((2, 4), 1.0),
        ((2, 5), -1.0),
    ] {
        let q = Vec3::new(cx + s * corner, y_mouth, max.z);
        // The front-most vertex near the corner's height and width.
        let p = skin
            .points
            .iter()
            .filter(|(p, _, _)| (p.y - y_mouth).abs() < 0.5 * half && (p.x - q.x).abs() < 0.08 * es)
            .max_by(|a, b| a.0.z.total_cmp(&b.0.z))
            .map(|x| x.0)
            .unwrap_or(q);
        note(fp, p, why, &mut put);
    }

    // Symmetry: each left point and its right twin mirrored onto each other.
    for (l, r) in [
        ((3, 5), (3, 6)),
        ((3, 7), (3, 12)),
        ((3, 11), (3, 8)),
        ((3, 1), (3, 2)),
        ((3, 3), (3, 4)),
        ((8, 3), (8, 4)),
        ((2, 4), (2, 5)),
    ] {
        let (lk, rk) = (FeaturePoint::new(l.0, l.1), FeaturePoint::new(r.0, r.1));
        if let (Some(a), Some(b)) = (put.get(&lk).copied(), put.get(&rk).copied()) {
            let dx = 0.5 * ((a.x - cx) + (cx - b.x));
            let y = 0.5 * (a.y + b.y);
            let z = 0.5 * (a.z + b.z);
            put.insert(lk, Vec3::new(cx + dx, y, z));
            put.insert(rk, Vec3::new(cx - dx, y, z));
        }
    }

    // Bind each point to its nearest vertex (pupils on the eyeballs).
    let mut fdp = Fdp::default();
    for (fp, p) in &put {
        let surface =
            if fp.group == 3 && (fp.index == 5 || fp.index == 6) && !eyes.points.is_empty() {
                &eyes
            } else {
                &skin
            };
        if let Some((_, mesh, vertex)) = surface.nearest(*p) {
            fdp.points
                .insert(*fp, FeaturePointBinding::Vertex { mesh, vertex });
        }
    }
    Ok(Suggestion { fdp, how })
}
