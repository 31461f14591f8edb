//! The demo face's Facial Animation Tables (FATs).
//!
//! A FAT gives the displacement of each vertex it moves (or the rotation
//! and translation of a transform) at a few FAP values, the interval
//! borders, and is linear in between. A FAP whose motion is really a
//! rotation (the jaw, the eyelids, the tongue's roll, the neck bending with
//! the head) is therefore sampled at several borders so the table follows
//! the arc. Viseme and expression tables are sums of the low-level ones.

use std::collections::BTreeMap;
use std::f32::consts::PI;

use fat::{FaceAnimationTable, Fapu, FatTarget, FeaturePoint, MeshTable, TransformTable};
use glam::{Quat, Vec3};

use crate::geometry::{
    EYE_R, EyePart, Head, JAW_HINGE, Kind, LID_R, LID_TOP, MOUTH_HALF, MOUTH_Y, NECK_BOTTOM,
    NECK_TOP, PUPIL_ANGLE, Part, SPINE_TOP, Side, T_HEAD, T_JAW, T_LEFT_EYE, T_RIGHT_EYE,
    eye_centre, lid_edge,
};
use crate::maths::smoothstep;

/// The raised-cosine falloff of a FAP's region: 1 at the centre, 0 from `t = 1` on.
fn falloff(t: f32) -> f32 {
    if t >= 1.0 {
        0.0
    } else {
        0.5 * (1.0 + (PI * t).cos())
    }
}

/// Which side of the mouth line a lip FAP moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lip {
    Any,
    Upper,
    Lower,
}

/// How the demo face realises one low-level FAP.
enum How {
    /// The face surface around the feature point moves along the FAP's
    /// direction, with a raised-cosine falloff over the ellipsoid `radius`.
    Region {
        radius: Vec3,
        lip: Lip,
    },
    /// The jaw: 3 (rotation about the hinge), 14 and 15 (translations).
    Jaw,
    /// An eyelid turning about the eyeball centre.
    Lid {
        side: Side,
        upper: bool,
    },
    /// An eyeball transform (23-28).
    Eyeball {
        side: Side,
    },
    Pupil {
        side: Side,
    },
    /// The head transform (48-50).
    Head,
    Ear {
        side: Side,
    },
    /// The tongue around its feature point.
    Tongue {
        radius: f32,
    },
    TongueRoll,
}

fn how(fap: usize) -> How {
    use How::Region as R;
    let r = Vec3::new;
    match fap {
        3 | 14 | 15 => How::Jaw,
        4 => R {
            radius: r(0.1, 0.06, 0.3),
            lip: Lip::Upper,
        },
        5 => R {
            radius: r(0.1, 0.07, 0.3),
            lip: Lip::Lower,
        },
        6 | 7 => R {
            radius: r(0.1, 0.07, 0.3),
            lip: Lip::Any,
        },
        8 | 9 => R {
            radius: r(0.1, 0.06, 0.3),
            lip: Lip::Upper,
        },
        10 | 11 => R {
            radius: r(0.1, 0.07, 0.3),
            lip: Lip::Lower,
        },
        12 | 13 => R {
            radius: r(0.1, 0.08, 0.3),
            lip: Lip::Any,
        },
        16 => R {
            radius: r(0.12, 0.07, 0.3),
            lip: Lip::Lower,
        },
        17 => R {
            radius: r(0.12, 0.06, 0.3),
            lip: Lip::Upper,
        },
        18 => R {
            radius: r(0.13, 0.1, 0.3),
            lip: Lip::Lower,
        },
        19 => How::Lid {
            side: Side::Left,
            upper: true,
        },
        20 => How::Lid {
            side: Side::Right,
            upper: true,
        },
        21 => How::Lid {
            side: Side::Left,
            upper: false,
        },
        22 => How::Lid {
            side: Side::Right,
            upper: false,
        },
        23 | 25 | 27 => How::Eyeball { side: Side::Left },
        24 | 26 | 28 => How::Eyeball { side: Side::Right },
        29 => How::Pupil { side: Side::Left },
        30 => How::Pupil { side: Side::Right },
        31..=36 => R {
            radius: r(0.17, 0.22, 0.3),
            lip: Lip::Any,
        },
        37 | 38 => R {
            radius: r(0.14, 0.1, 0.3),
            lip: Lip::Any,
        },
        39 | 40 => R {
            radius: r(0.15, 0.15, 0.3),
            lip: Lip::Any,
        },
        41 | 42 => R {
            radius: r(0.14, 0.12, 0.3),
            lip: Lip::Any,
        },
        43..=45 => How::Tongue { radius: 0.12 },
        46 => How::Tongue { radius: 0.11 },
        47 => How::TongueRoll,
        48..=50 => How::Head,
        51 => R {
            radius: r(0.11, 0.08, 0.3),
            lip: Lip::Upper,
        },
        52 => R {
            radius: r(0.11, 0.09, 0.3),
            lip: Lip::Lower,
        },
        53 | 54 | 59 | 60 => R {
            radius: r(0.11, 0.085, 0.3),
            lip: Lip::Any,
        },
        55 | 56 => R {
            radius: r(0.1, 0.08, 0.3),
            lip: Lip::Upper,
        },
        57 | 58 => R {
            radius: r(0.1, 0.085, 0.3),
            lip: Lip::Lower,
        },
        61 | 62 => R {
            radius: r(0.06, 0.06, 0.08),
            lip: Lip::Any,
        },
        63 | 64 => R {
            radius: r(0.09, 0.09, 0.12),
            lip: Lip::Any,
        },
        65 => How::Ear { side: Side::Left },
        66 => How::Ear { side: Side::Right },
        67 => How::Ear { side: Side::Left },
        68 => How::Ear { side: Side::Right },
        _ => unreachable!("low-level FAPs are 3..=68"),
    }
}

/// How much of the upper (1) or lower (0) lip a vertex is.
fn upper_share(part: &Part, v: usize) -> f32 {
    match part.mouth_side[v] {
        1 => 1.0,
        -1 => 0.0,
        _ => smoothstep(MOUTH_Y - 0.012, MOUTH_Y + 0.012, part.mesh.positions[v].y),
    }
}

/// How much of the jaw's motion a face-surface vertex follows: all of it
/// on the chin, a lens-shaped share along the lower lip, none on the upper
/// lip, fading out over the cheeks and toward the back.
fn jaw_share(part: &Part, v: usize) -> f32 {
    let p = part.mesh.positions[v];
    let ax = p.x.abs();
    let below = MOUTH_Y - p.y;
    let lower = match part.mouth_side[v] {
        -1 => true,
        1 => false,
        _ => p.y < MOUTH_Y - 1e-5,
    };
    let inner = if lower {
        let lens = 1.0 - 0.6 * (ax / MOUTH_HALF).min(1.0).powi(2);
        lens + (1.0 - lens) * smoothstep(0.0, 0.12, below)
    } else {
        0.0
    };
    let outside = smoothstep(MOUTH_HALF - 0.01, MOUTH_HALF + 0.1, ax);
    let ramp = smoothstep(-0.12, 0.12, below);
    let w = inner + (ramp - inner) * outside;
    w * smoothstep(-0.2, 0.15, p.z)
}

/// How much of the head's rotation a neck vertex at height `y` takes: all
/// of it at the top ring, which stays hidden inside the head, none at the
/// cut end, smoothly between, so the neck bends instead of the head's
/// underside sliding over a still neck.
fn neck_follow(y: f32) -> f32 {
    smoothstep(NECK_BOTTOM, NECK_TOP, y)
}

/// Makes the low-level tables. The FAPU and feature point positions it
/// works from are measured on the finished model through its FDP, so they
/// are the ones anyone reading the model will measure.
pub(crate) struct FatBuilder<'a> {
    pub(crate) head: &'a Head,
    pub(crate) fapu: Fapu,
    pub(crate) fp: BTreeMap<FeaturePoint, Vec3>,
}

/// A FAT's per-mesh displacement fields, sampled at each border.
type Field<'f> = dyn Fn(&Part, usize, f32) -> Vec3 + 'f;

impl FatBuilder<'_> {
    fn point(&self, g: u8, i: u8) -> Vec3 {
        self.fp[&FeaturePoint::new(g, i)]
    }

    /// One `MeshTable` per part that `field` moves.
    fn mesh_tables(
        &self,
        borders: &[f32],
        kinds: &dyn Fn(Kind) -> bool,
        field: &Field,
    ) -> Vec<MeshTable> {
        let mut tables = Vec::new();
        for (m, part) in self.head.parts.iter().enumerate() {
            if !kinds(part.kind) {
                continue;
            }
            let mut vertices = Vec::new();
            let mut per_border: Vec<Vec<Vec3>> = vec![Vec::new(); borders.len()];
            for v in 0..part.mesh.positions.len() {
                let ds: Vec<Vec3> = borders.iter().map(|&b| field(part, v, b)).collect();
                if ds.iter().all(|d| d.length_squared() < 1e-14) {
                    continue;
                }
                vertices.push(v as u32);
                for (k, d) in ds.into_iter().enumerate() {
                    per_border[k].push(if borders[k] == 0.0 { Vec3::ZERO } else { d });
                }
            }
            if vertices.is_empty() {
                continue;
            }
            tables.push(MeshTable {
                mesh: m,
                borders: borders.to_vec(),
                vertices,
                displacements: per_border.concat(),
            });
        }
        tables
    }

    /// The table of the low-level FAP `fap` (3..=68), made the way `how`
    /// says the demo face realises it.
    pub(crate) fn low_level(&self, fap: usize) -> FaceAnimationTable {
        let info = fat::fap::info(fap).expect("FAP 3..=68");
        let unit = info.unit.map_or(0.0, |u| self.fapu.unit(u));
        let dir = info.direction.map_or(Vec3::ZERO, Vec3::from);
        let centre = info
            .feature_points
            .first()
            .map(|p| self.fp[p])
            .unwrap_or(SPINE_TOP);
        let mut fat = FaceAnimationTable {
            target: FatTarget::LowLevel(fap),
            meshes: Vec::new(),
            transforms: Vec::new(),
        };
        let skin_like =
            |k: Kind| matches!(k, Kind::Surface | Kind::UpperLid(_) | Kind::LowerLid(_));
        match how(fap) {
            How::Region { radius, lip } => {
                let field = move |part: &Part, v: usize, x: f32| {
                    let p = part.mesh.positions[v];
                    let t = ((p - centre) / radius).length();
                    let share = match lip {
                        Lip::Any => 1.0,
                        Lip::Upper => upper_share(part, v),
                        Lip::Lower => 1.0 - upper_share(part, v),
                    };
                    dir * (x * unit * falloff(t) * share)
                };
                fat.meshes = self.mesh_tables(&[0.0, 1000.0], &skin_like, &field);
            }
            How::Jaw => {
                let surface = |k: Kind| k == Kind::Surface;
                if fap == 3 {
                    let chin = self.point(2, 1);
                    let borders = [0.0, 400.0, 800.0, 1200.0, 1600.0];
                    let angle = move |x: f32| jaw_angle(chin, x * unit);
                    let field = move |part: &Part, v: usize, x: f32| {
                        let p = part.mesh.positions[v];
                        let q = Quat::from_rotation_x(angle(x) * jaw_share(part, v));
                        JAW_HINGE + q * (p - JAW_HINGE) - p
                    };
                    fat.meshes = self.mesh_tables(&borders, &surface, &field);
                    fat.transforms.push(TransformTable {
                        transform: T_JAW,
                        borders: borders.to_vec(),
                        rotations: borders.iter().map(|&b| [1.0, 0.0, 0.0, angle(b)]).collect(),
                        translations: Vec::new(),
                        scales: Vec::new(),
                    });
                } else {
                    let borders = [0.0, 600.0];
                    let field =
                        move |part: &Part, v: usize, x: f32| dir * (x * unit * jaw_share(part, v));
                    fat.meshes = self.mesh_tables(&borders, &surface, &field);
                    fat.transforms.push(TransformTable {
                        transform: T_JAW,
                        borders: borders.to_vec(),
                        rotations: Vec::new(),
                        translations: borders.iter().map(|&b| dir * (b * unit)).collect(),
                        scales: Vec::new(),
                    });
                }
            }
            How::Lid { side, upper } => {
                let c = eye_centre(side.sign());
                let e0 = lid_edge(0.0);
                let borders: &[f32] = if upper {
                    &[-300.0, 0.0, 300.0, 600.0, 900.0, 1200.0]
                } else {
                    &[-300.0, 0.0, 300.0, 600.0]
                };
                // The angle that moves the lid's middle by x IRISD vertically.
                let angle = move |x: f32| {
                    let s = (e0.sin() - x * unit / LID_R).clamp(-1.0, 1.0);
                    e0 - s.asin()
                };
                let field = move |part: &Part, v: usize, x: f32| {
                    let p = part.mesh.positions[v];
                    let d = (p - c) / LID_R;
                    let az = d.x.atan2(d.z);
                    let e = d.y.clamp(-1.0, 1.0).asin();
                    let edge = lid_edge(az);
                    let taper = edge / e0;
                    let (w, sign) = if upper {
                        (((LID_TOP - e) / (LID_TOP - edge)).clamp(0.0, 1.0), 1.0)
                    } else {
                        (((e + LID_TOP) / (LID_TOP - edge)).clamp(0.0, 1.0), -1.0)
                    };
                    let q = Quat::from_rotation_x(sign * angle(x) * taper * w);
                    c + q * (p - c) - p
                };
                let kinds = move |k: Kind| {
                    if upper {
                        k == Kind::UpperLid(side)
                    } else {
                        k == Kind::LowerLid(side)
                    }
                };
                fat.meshes = self.mesh_tables(borders, &kinds, &field);
            }
            How::Eyeball { side } => {
                let t = if side == Side::Left {
                    T_LEFT_EYE
                } else {
                    T_RIGHT_EYE
                };
                fat.transforms
                    .push(self.transform_table(t, info, unit, dir));
            }
            How::Head => {
                fat.transforms
                    .push(self.transform_table(T_HEAD, info, unit, dir));
                if let fat::fap::Motion::Rotation { axis } = info.motion {
                    let axis = Vec3::from(axis);
                    // The neck is no child of Head: its top follows the
                    // head's rotation (about the same centre) by
                    // `neck_follow`, sampled every 0.25 rad up to 1.5 rad
                    // either way.
                    let axis = axis.normalize_or_zero();
                    let field = move |part: &Part, v: usize, x: f32| {
                        let p = part.mesh.positions[v];
                        let q = Quat::from_axis_angle(axis, x * unit * neck_follow(p.y));
                        SPINE_TOP + q * (p - SPINE_TOP) - p
                    };
                    let borders: Vec<f32> = (-6..=6).map(|k| k as f32 * 25_000.0).collect();
                    fat.meshes = self.mesh_tables(&borders, &|k| k == Kind::Neck, &field);
                }
            }
            How::Pupil { side } => {
                let c = eye_centre(side.sign());
                let rho0 = EYE_R * PUPIL_ANGLE.sin();
                let field = move |part: &Part, v: usize, x: f32| {
                    let p = part.mesh.positions[v];
                    let d = p - c;
                    let rho = Vec3::new(d.x, d.y, 0.0).length();
                    if rho < 1e-7 {
                        return Vec3::ZERO;
                    }
                    let radius = d.length();
                    let scale = ((rho0 + 0.5 * x * unit) / rho0).max(0.05);
                    let new_rho = (rho * scale).min(0.95 * radius);
                    let planar = Vec3::new(d.x, d.y, 0.0) * (new_rho / rho);
                    let z = (radius * radius - new_rho * new_rho).sqrt();
                    c + planar + Vec3::Z * z - p
                };
                let kinds = move |k: Kind| k == Kind::Eye(side, EyePart::Pupil);
                fat.meshes = self.mesh_tables(&[-200.0, 0.0, 300.0, 600.0], &kinds, &field);
            }
            How::Ear { side } => {
                let field = move |_: &Part, _: usize, x: f32| dir * (x * unit);
                let kinds = move |k: Kind| k == Kind::Ear(side);
                fat.meshes = self.mesh_tables(&[0.0, 1000.0], &kinds, &field);
            }
            How::Tongue { radius } => {
                let field = move |part: &Part, v: usize, x: f32| {
                    let t = (part.mesh.positions[v] - centre).length() / radius;
                    dir * (x * unit * falloff(t))
                };
                let kinds = |k: Kind| k == Kind::Tongue;
                fat.meshes = self.mesh_tables(&[0.0, 1000.0], &kinds, &field);
            }
            How::TongueRoll => {
                let mid = (self.point(6, 3) + self.point(6, 4)) * 0.5;
                let field = move |part: &Part, v: usize, x: f32| {
                    let p = part.mesh.positions[v];
                    let d = p - mid;
                    let w = smoothstep(0.0, 0.07, d.x.abs());
                    let q = Quat::from_rotation_z(d.x.signum() * x * unit * w);
                    mid + q * d - p
                };
                let kinds = |k: Kind| k == Kind::Tongue;
                fat.meshes =
                    self.mesh_tables(&[0.0, 50_000.0, 100_000.0, 150_000.0], &kinds, &field);
            }
        }
        fat
    }

    /// A transform table for an eyeball or head FAP: a rotation about the
    /// FAP's axis in AU, or a translation along its direction.
    fn transform_table(
        &self,
        transform: usize,
        info: &fat::FapInfo,
        unit: f32,
        dir: Vec3,
    ) -> TransformTable {
        match info.motion {
            fat::fap::Motion::Rotation { axis } => TransformTable {
                transform,
                borders: vec![0.0, 100_000.0],
                rotations: vec![
                    [axis[0], axis[1], axis[2], 0.0],
                    [axis[0], axis[1], axis[2], 100_000.0 * unit],
                ],
                translations: Vec::new(),
                scales: Vec::new(),
            },
            _ => TransformTable {
                transform,
                borders: vec![0.0, 1000.0],
                rotations: Vec::new(),
                translations: vec![Vec3::ZERO, dir * (1000.0 * unit)],
                scales: Vec::new(),
            },
        }
    }
}

/// The jaw rotation (about +x through the hinge) that lowers the chin
/// feature point by `drop` model units.
fn jaw_angle(chin: Vec3, drop: f32) -> f32 {
    let r = chin - JAW_HINGE;
    let lowered = |a: f32| r.y - (r.y * a.cos() - r.z * a.sin());
    let (mut lo, mut hi) = (0.0f32, 1.2f32);
    if drop <= 0.0 {
        return 0.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if lowered(mid) < drop {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// A transform table's rotation (as a quaternion) and translation at `x`,
/// evaluated by `fat`.
fn transform_at(t: &TransformTable, x: f32) -> (Quat, Vec3) {
    let rot = t.rotation_at(x).map_or(Quat::IDENTITY, |r| {
        let axis = Vec3::new(r[0], r[1], r[2]).normalize_or(Vec3::X);
        Quat::from_axis_angle(axis, r[3])
    });
    (rot, t.translation_at(x).unwrap_or(Vec3::ZERO))
}

/// A viseme's or expression's table: the sum of the low-level tables at
/// `faps` (values at 63), sampled at weights 0, 21, 42 and 63.
pub(crate) fn composite(
    target: FatTarget,
    faps: &[(usize, f32)],
    low: &[FaceAnimationTable],
) -> FaceAnimationTable {
    let borders = [0.0f32, 21.0, 42.0, 63.0];
    let of = |fap: usize| {
        low.iter()
            .find(|f| f.target == FatTarget::LowLevel(fap))
            .expect("table")
    };
    let mut per_mesh: BTreeMap<usize, BTreeMap<u32, [Vec3; 4]>> = BTreeMap::new();
    let mut per_transform: BTreeMap<usize, [(Quat, Vec3); 4]> = BTreeMap::new();
    for &(fap, value) in faps {
        let f = of(fap);
        for (k, &b) in borders.iter().enumerate() {
            let x = value * b / 63.0;
            for t in &f.meshes {
                let entry = per_mesh.entry(t.mesh).or_default();
                for (m, &v) in t.vertices.iter().enumerate() {
                    entry.entry(v).or_insert([Vec3::ZERO; 4])[k] += t.displacement_at(m, x);
                }
            }
            for t in &f.transforms {
                let (q, tr) = transform_at(t, x);
                let slot = per_transform
                    .entry(t.transform)
                    .or_insert([(Quat::IDENTITY, Vec3::ZERO); 4]);
                slot[k] = (slot[k].0 * q, slot[k].1 + tr);
            }
        }
    }
    let meshes = per_mesh
        .into_iter()
        .map(|(mesh, verts)| {
            let vertices: Vec<u32> = verts.keys().copied().collect();
            let mut displacements = Vec::with_capacity(vertices.len() * 4);
            for k in 0..4 {
                displacements.extend(
                    verts
                        .values()
                        .map(|d| if k == 0 { Vec3::ZERO } else { d[k] }),
                );
            }
            MeshTable {
                mesh,
                borders: borders.to_vec(),
                vertices,
                displacements,
            }
        })
        .collect();
    let transforms = per_transform
        .into_iter()
        .map(|(transform, values)| {
            let rotations = values
                .iter()
                .map(|(q, _)| {
                    let (axis, angle) = q.to_axis_angle();
                    // Keep one axis along the table so angles interpolate.
                    let axis = if angle.abs() < 1e-9 {
                        values[3].0.to_axis_angle().0
                    } else {
                        axis
                    };
                    [axis.x, axis.y, axis.z, angle]
                })
                .collect();
            TransformTable {
                transform,
                borders: borders.to_vec(),
                rotations,
                translations: values.iter().map(|(_, t)| *t).collect(),
                scales: Vec::new(),
            }
        })
        .collect();
    FaceAnimationTable {
        target,
        meshes,
        transforms,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face;
    use fat::FeaturePointBinding;
    use player::{Engine, FapState};

    #[test]
    fn has_a_table_for_every_fap_viseme_and_expression() {
        let face = face();
        for fap in 3..=68usize {
            assert!(
                face.fats
                    .iter()
                    .any(|f| f.target == FatTarget::LowLevel(fap)),
                "FAP {fap}"
            );
        }
        for v in 1..=14u8 {
            assert!(
                face.fats.iter().any(|f| f.target == FatTarget::Viseme(v)),
                "viseme {v}"
            );
        }
        for e in 1..=6u8 {
            assert!(
                face.fats
                    .iter()
                    .any(|f| f.target == FatTarget::Expression(e)),
                "expr {e}"
            );
        }
        for fat in &face.fats {
            assert!(
                !fat.meshes.is_empty() || !fat.transforms.is_empty(),
                "{:?} moves nothing",
                fat.target
            );
        }
    }

    /// Every translation FAP moves its feature point along the FAP's
    /// direction of positive motion, by about `value x FAPU`.
    #[test]
    fn each_fap_moves_its_feature_point_the_standard_way() {
        let face = face();
        let engine = Engine::new(&face).expect("engine");
        let fapu = face.fapu().expect("FAPU");
        let neutral = engine.new_output();
        for fap in 3..=68usize {
            let info = fat::fap::info(fap).expect("info");
            let Some(dir) = info.direction.map(Vec3::from) else {
                continue;
            };
            if !matches!(info.motion, fat::fap::Motion::Translation) || fap == 27 || fap == 28 {
                continue;
            }
            let point = info.feature_points[0];
            let FeaturePointBinding::Vertex { mesh, vertex } = face.fdp.points[&point] else {
                panic!("{point} is not on a vertex");
            };
            let value = 200.0;
            let mut state = FapState::default();
            state.set_fap(fap, value).unwrap();
            let mut out = engine.new_output();
            engine.evaluate(&state, &mut out);
            let moved = out.world_positions(mesh)[vertex as usize]
                - neutral.world_positions(mesh)[vertex as usize];
            let expect = value * fapu.unit(info.unit.expect("unit"));
            let along = moved.dot(dir);
            assert!(
                along > 0.6 * expect && along < 1.4 * expect,
                "FAP {fap} {} moves {point} by {moved} (expected {expect} along {dir})",
                info.name
            );
        }
    }

    #[test]
    fn the_eyes_and_head_turn_the_standard_way() {
        let face = face();
        let engine = Engine::new(&face).expect("engine");
        for (fap, transform, front_moves) in [
            (23usize, T_LEFT_EYE, Vec3::X),
            (24, T_RIGHT_EYE, Vec3::X),
            (25, T_LEFT_EYE, -Vec3::Y),
            (48, T_HEAD, -Vec3::Y),
            (49, T_HEAD, Vec3::X),
        ] {
            let mut state = FapState::default();
            state.set_fap(fap, 10_000.0).unwrap();
            let mut out = engine.new_output();
            engine.evaluate(&state, &mut out);
            let front = face.transforms[transform].center + Vec3::Z;
            let moved = out.transforms[transform].transform_point3(front) - front;
            assert!(moved.dot(front_moves) > 0.05, "FAP {fap}: {moved}");
        }
    }

    #[test]
    fn the_neck_top_follows_the_head_and_its_end_stays() {
        let face = face();
        let engine = Engine::new(&face).expect("engine");
        let neck = face
            .meshes
            .iter()
            .position(|m| m.name == "Neck")
            .expect("a neck");
        assert_eq!(face.meshes[neck].parent, None);
        for (fap, value) in [(48usize, -50_000.0f32), (49, 75_000.0), (50, 40_000.0)] {
            let mut state = FapState::default();
            state.set_fap(fap, value).unwrap();
            let mut out = engine.new_output();
            engine.evaluate(&state, &mut out);
            let moved = out.world_positions(neck);
            let head = out.transforms[T_HEAD];
            for (p, q) in face.meshes[neck].positions.iter().zip(&moved) {
                if p.y == NECK_TOP {
                    // Where the head's rotation takes it, up to the
                    // sampling of the arc between borders (0.25 rad apart).
                    let want = head.transform_point3(*p);
                    assert!((*q - want).length() < 5e-3, "FAP {fap}: {q} vs {want}");
                } else if p.y == NECK_BOTTOM {
                    assert_eq!(q, p, "FAP {fap}");
                }
            }
        }
    }

    #[test]
    fn a_blink_closes_the_eye() {
        let face = face();
        let engine = Engine::new(&face).expect("engine");
        let pos = |state: &FapState, g, i| {
            let FeaturePointBinding::Vertex { mesh, vertex } =
                face.fdp.points[&FeaturePoint::new(g, i)]
            else {
                panic!()
            };
            let mut out = engine.new_output();
            engine.evaluate(state, &mut out);
            out.world_positions(mesh)[vertex as usize]
        };
        let mut closed = FapState::default();
        closed.set_fap(19, 1024.0).unwrap();
        let lower = pos(&FapState::default(), 3, 3);
        let upper = pos(&closed, 3, 1);
        assert!(
            (upper - lower).length() < 0.01,
            "upper lid at {upper}, lower at {lower}"
        );
    }
}
