//! The demo head's geometry, modelled procedurally: the skull surface with
//! its features, split along the mouth line so the lips can part; eyeballs,
//! eyelids, teeth, tongue, mouth cavity, ears and neck as parts of their
//! own; and the transforms the parts hang from.
//!
//! Every part remembers what it is (`Kind`), and the mouth line's vertices
//! which lip they are on, so the FDP and the FATs can pick the vertices a
//! feature point or a FAP belongs to.

use std::collections::BTreeMap;
use std::f32::consts::{FRAC_PI_2, PI};

use fat::{Material, Mesh, Transform, TransformRole};
use glam::Vec3;

use crate::maths::{gauss, gauss2, smin, smoothstep};

// The layout of the head, in model units (the head is about 2 units tall,
// centred on the origin; y up, the face looks along +z, +x is its left).
pub(crate) const AX: f32 = 0.74;
pub(crate) const AY: f32 = 1.0;
pub(crate) const AZ: f32 = 0.86;
pub(crate) const MOUTH_Y: f32 = -0.48;
/// Half the width of the inner lip contour: 2.4.x.
pub(crate) const MOUTH_HALF: f32 = 0.2;
const EYE_X: f32 = 0.29;
const EYE_Y: f32 = 0.04;
pub(crate) const EYE_R: f32 = 0.112;
pub(crate) const LID_R: f32 = EYE_R * 1.06;
/// Half the opening of the eyelids (azimuth) in radians.
pub(crate) const EYE_AZ: f32 = 62.0 * PI / 180.0;
pub(crate) const LID_TOP: f32 = 72.0 * PI / 180.0;
const IRIS_ANGLE: f32 = 30.0 * PI / 180.0;
pub(crate) const PUPIL_ANGLE: f32 = 11.0 * PI / 180.0;
/// 7.1, the top of the spine: the centre of head rotation.
pub(crate) const SPINE_TOP: Vec3 = Vec3::new(0.0, -0.45, -0.15);
/// The neck's top ring (inside the head, under the jaw) and its cut end.
pub(crate) const NECK_TOP: f32 = -0.5;
pub(crate) const NECK_BOTTOM: f32 = -1.2;
/// The jaw's hinge: the centre of the `Jaw` transform and of FAP 3's rotation.
pub(crate) const JAW_HINGE: Vec3 = Vec3::new(0.0, -0.35, -0.3);

// ---------------------------------------------------------------------------
// The head surface

/// Half width and half depth of the skull at height `y` (the jaw narrows).
fn widths(y: f32) -> (f32, f32) {
    let jaw = smoothstep(0.0, -0.95, y);
    (AX * (1.0 - 0.24 * jaw), AZ * (1.0 - 0.05 * jaw))
}

/// The nose as a height field over the face plane.
fn nose(x: f32, y: f32) -> f32 {
    if !(-0.32..=0.16).contains(&y) {
        return 0.0;
    }
    let h = if y >= -0.2 {
        let t = (0.16 - y) / 0.36;
        0.015 + 0.17 * t.powf(1.5)
    } else {
        let t = (-0.2 - y) / 0.12;
        0.185 * (1.0 - t * t).max(0.0)
    };
    let w = 0.045 + 0.05 * ((0.16 - y) / 0.48).clamp(0.0, 1.0);
    let alae = 0.05 * gauss2((x.abs() - 0.075) / 0.035, (y + 0.26) / 0.04);
    h * gauss(x / w) + alae
}

/// How far the face's features stand out of the skull at (x, y), along +z.
fn features(x: f32, y: f32) -> f32 {
    let ax = x.abs();
    let mut dz = nose(x, y);
    dz += 0.035 * gauss((y - 0.19) / 0.07) * (1.0 - smoothstep(0.3, 0.5, ax));
    dz += 0.035 * gauss2((ax - 0.33) / 0.1, (y + 0.12) / 0.1);
    dz += 0.055 * gauss2(x / 0.3, (y - MOUTH_Y) / 0.2);
    dz += 0.03 * gauss2(x / 0.17, (y - (MOUTH_Y + 0.03)) / 0.035);
    dz += 0.035 * gauss2(x / 0.16, (y - (MOUTH_Y - 0.035)) / 0.04);
    dz -= 0.015 * gauss2(x / 0.12, (y + 0.61) / 0.03);
    dz += 0.045 * gauss2(x / 0.12, (y + 0.8) / 0.08);
    dz -= 0.04 * gauss2((ax - EYE_X) / 0.13, (y - EYE_Y) / 0.1);
    dz
}

/// The head before the eye sockets, from longitude `theta` (0 = the front,
/// positive toward +x) and latitude `phi`. Also returns the point on the
/// plain ellipsoid, which is convex and so fixes the triangles' winding.
fn head_point(theta: f32, phi: f32) -> (Vec3, Vec3) {
    let y = AY * phi.sin();
    let (wx, wz) = widths(y);
    let x = wx * theta.sin() * phi.cos();
    let mut z = wz * theta.cos() * phi.cos();
    if z < 0.0 {
        z *= 1.12;
    }
    let base = Vec3::new(x, y, z);
    let front = smoothstep(0.15, 0.6, theta.cos());
    (Vec3::new(x, y, z + front * features(x, y)), base)
}

/// The front surface's depth at (x, y) before the eye sockets.
pub(crate) fn front_z(x: f32, y: f32) -> f32 {
    let phi = (y / AY).clamp(-1.0, 1.0).asin();
    let (wx, _) = widths(y);
    let s = (x / (wx * phi.cos()).max(1e-6)).clamp(-1.0, 1.0);
    head_point(s.asin(), phi).0.z
}

pub(crate) fn eye_centre(side: f32) -> Vec3 {
    let z = front_z(side * EYE_X, EYE_Y) - 0.66 * EYE_R;
    Vec3::new(side * EYE_X, EYE_Y, z)
}

/// Presses the skin into a socket under the eyelids and behind the eyeball.
fn socket(p: Vec3, centre: Vec3) -> f32 {
    let d = Vec3::new(p.x - centre.x, p.y - centre.y, 0.0).length();
    let r_in = 0.92 * EYE_R;
    let pit = if d < r_in {
        centre.z + (r_in * r_in - d * d).sqrt()
    } else {
        centre.z + 2.0 * (d - r_in)
    };
    smin(p.z, pit, 0.015)
}

/// The elevation of the upper (or lower) lid's edge at azimuth `az`.
pub(crate) fn lid_edge(az: f32) -> f32 {
    let e = (EYE_R * IRIS_ANGLE.sin() / LID_R).asin();
    if az.abs() >= EYE_AZ {
        0.0
    } else {
        e * (FRAC_PI_2 * az / EYE_AZ).cos().powf(0.7)
    }
}

// ---------------------------------------------------------------------------
// Building meshes

/// What a part of the face is, for deciding which FAPs move it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// The face's skin surface (skin, lips, eyebrows, hair).
    Surface,
    UpperLid(Side),
    LowerLid(Side),
    Eye(Side, EyePart),
    UpperTeeth,
    LowerTeeth,
    Tongue,
    Cavity,
    Ear(Side),
    Neck,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    Left,
    Right,
}

impl Side {
    pub(crate) fn sign(self) -> f32 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EyePart {
    Sclera,
    Iris,
    Pupil,
}

pub(crate) struct Part {
    pub(crate) mesh: Mesh,
    pub(crate) kind: Kind,
    /// Per vertex: +1 on the upper lip's copy of the mouth line, -1 on the
    /// lower lip's, 0 elsewhere (then the side follows from y).
    pub(crate) mouth_side: Vec<i8>,
}

impl Part {
    fn new(name: &str, kind: Kind, diffuse: [f32; 3], shininess: f32) -> Part {
        Part {
            mesh: Mesh {
                name: name.to_string(),
                material: Material {
                    diffuse,
                    specular: [0.15, 0.15, 0.15],
                    shininess,
                    ..Material::default()
                },
                ..Mesh::default()
            },
            kind,
            mouth_side: Vec::new(),
        }
    }

    /// Adds a grid of `rows x cols` points (row-major) and its quads,
    /// wound counter-clockwise as seen from outside: `inside` gives, for a
    /// triangle's centroid, a point inside the (locally convex) shape.
    fn add_grid(
        &mut self,
        points: &[Vec3],
        rows: usize,
        cols: usize,
        wrap: bool,
        inside: &dyn Fn(Vec3) -> Vec3,
    ) {
        let first = self.mesh.positions.len() as u32;
        self.mesh.positions.extend_from_slice(points);
        self.mouth_side.extend(std::iter::repeat_n(0, points.len()));
        let ncols = if wrap { cols } else { cols - 1 };
        for r in 0..rows - 1 {
            for c in 0..ncols {
                let c1 = (c + 1) % cols;
                let a = first + (r * cols + c) as u32;
                let b = first + (r * cols + c1) as u32;
                let cc = first + ((r + 1) * cols + c1) as u32;
                let d = first + ((r + 1) * cols + c) as u32;
                self.add_oriented([a, b, cc], points, first, inside);
                self.add_oriented([a, cc, d], points, first, inside);
            }
        }
    }

    fn add_oriented(
        &mut self,
        t: [u32; 3],
        points: &[Vec3],
        first: u32,
        inside: &dyn Fn(Vec3) -> Vec3,
    ) {
        let p = |i: u32| points[(i - first) as usize];
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        let n = (b - a).cross(c - a);
        if n.length_squared() < 1e-16 {
            return;
        }
        let centroid = (a + b + c) / 3.0;
        if n.dot(centroid - inside(centroid)) >= 0.0 {
            self.mesh.triangles.push(t);
        } else {
            self.mesh.triangles.push([t[0], t[2], t[1]]);
        }
    }
}

/// A closed ellipsoid about `centre` with the poles on the z axis: the
/// first row is the front pole.
fn ellipsoid_points(centre: Vec3, radii: Vec3, rings: usize, segments: usize) -> Vec<Vec3> {
    let mut pts = Vec::with_capacity((rings + 1) * segments);
    for r in 0..=rings {
        let a = PI * r as f32 / rings as f32;
        for s in 0..segments {
            let b = 2.0 * PI * s as f32 / segments as f32;
            pts.push(centre + radii * Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos()));
        }
    }
    pts
}

fn add_ellipsoid(part: &mut Part, centre: Vec3, radii: Vec3, rings: usize, segments: usize) {
    let pts = ellipsoid_points(centre, radii, rings, segments);
    part.add_grid(&pts, rings + 1, segments, true, &|_| centre);
}

/// A cap of a sphere about `centre` looking along +z, from the pole out to
/// polar angle `angle`.
fn add_cap(part: &mut Part, centre: Vec3, radius: f32, angle: f32, rings: usize, segments: usize) {
    let mut pts = Vec::new();
    for r in 0..=rings {
        let a = angle * r as f32 / rings as f32;
        for s in 0..segments {
            let b = 2.0 * PI * s as f32 / segments as f32;
            pts.push(centre + radius * Vec3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos()));
        }
    }
    part.add_grid(&pts, rings + 1, segments, true, &|_| centre);
}

/// Values from `a` to `b` in `n` equal steps, `b` excluded.
fn steps(a: f32, b: f32, n: usize) -> impl Iterator<Item = f32> {
    (0..n).map(move |i| a + (b - a) * i as f32 / n as f32)
}

/// Which surface part a skin triangle belongs to, from its centroid.
fn surface_class(c: Vec3) -> usize {
    const SKIN: usize = 0;
    const LIPS: usize = 1;
    const BROWS: usize = 2;
    const HAIR: usize = 3;
    let ax = c.x.abs();
    if c.z > 0.3 && ax < MOUTH_HALF + 0.005 {
        let t = (ax / (MOUTH_HALF + 0.005)).min(1.0);
        let upper = 0.05 * (1.0 - t * t).sqrt() + 0.008 * gauss((ax - 0.05) / 0.03);
        let lower = 0.065 * (1.0 - t * t).powf(0.6);
        if c.y >= MOUTH_Y - lower && c.y <= MOUTH_Y + upper - 0.01 * gauss(c.x / 0.02) {
            return LIPS;
        }
    }
    if c.z > 0.3 && (0.09..0.47).contains(&ax) {
        let u = (ax - 0.09) / 0.38;
        let mid = 0.19 + 0.06 * (PI * u.powf(0.8)).sin();
        let half = 0.022 * (1.0 - 0.6 * u);
        if (c.y - mid).abs() < half {
            return BROWS;
        }
    }
    // The hair line runs from the forehead over the temples, above the
    // ears and down to the nape.
    let around = c.x.atan2(c.z).abs();
    let front = 0.53 + 0.06 * (ax / 0.25).min(1.0).powi(2);
    let hairline = front + (-0.38 - front) * smoothstep(0.75, 2.3, around);
    let over_ear = (around - 1.5).abs() < 0.3 && (c.y - 0.0).abs() < 0.25;
    if c.y > hairline && !over_ear {
        return HAIR;
    }
    SKIN
}

/// All the parts of the head, neutral. Their order is the model's mesh
/// order: the FDP and the FATs name a part by its index here.
pub(crate) struct Head {
    pub(crate) parts: Vec<Part>,
}

impl Head {
    pub(crate) fn part(&self, kind: Kind, name: &str) -> usize {
        self.parts
            .iter()
            .position(|p| p.kind == kind && p.mesh.name == name)
            .expect("part exists")
    }
}

/// Longitudes of the head grid: dense over the face, with columns exactly
/// at the mouth corners.
fn longitudes() -> Vec<f32> {
    let phi_m = (MOUTH_Y / AY).asin();
    let (wx, _) = widths(MOUTH_Y);
    let corner = (MOUTH_HALF / (wx * phi_m.cos())).asin();
    let mut v: Vec<f32> = Vec::new();
    v.extend(steps(-PI, -1.2, 14));
    v.extend(steps(-1.2, -corner, 30));
    v.extend(steps(-corner, corner, 40));
    v.extend(steps(corner, 1.2, 30));
    v.extend(steps(1.2, PI, 14));
    v
}

/// Latitudes from the bottom pole to the top one, with a row exactly on
/// the mouth line.
fn latitudes() -> Vec<f32> {
    let phi_m = (MOUTH_Y / AY).asin();
    let mut v: Vec<f32> = Vec::new();
    v.extend(steps(-FRAC_PI_2, -1.2, 6));
    // The lips get rows of their own.
    let below = ((MOUTH_Y - 0.13) / AY).asin();
    let above = ((MOUTH_Y + 0.12) / AY).asin();
    v.extend(steps(-1.2, below, 12));
    v.extend(steps(below, phi_m, 11));
    v.extend(steps(phi_m, above, 10));
    v.extend(steps(above, 0.4, 56));
    v.extend(steps(0.4, FRAC_PI_2, 14));
    v.push(FRAC_PI_2);
    v
}

pub(crate) fn build_head() -> Head {
    let skin = [0.88, 0.67, 0.56];
    let mut parts = vec![
        Part::new("Skin", Kind::Surface, skin, 0.1),
        Part::new("Lips", Kind::Surface, [0.74, 0.36, 0.36], 0.3),
        Part::new("Eyebrows", Kind::Surface, [0.28, 0.18, 0.11], 0.05),
        Part::new("Hair", Kind::Surface, [0.24, 0.15, 0.09], 0.1),
    ];
    let eyes = [eye_centre(1.0), eye_centre(-1.0)];

    // The skull grid, with the mouth line's vertices doubled.
    let lons = longitudes();
    let lats = latitudes();
    let phi_m = (MOUTH_Y / AY).asin();
    let mouth_row = lats
        .iter()
        .position(|&l| (l - phi_m).abs() < 1e-6)
        .expect("mouth row");
    let cols = lons.len();
    let mut pos = Vec::new();
    let mut base = Vec::new();
    for &phi in &lats {
        for &theta in &lons {
            let (mut p, b) = head_point(theta, phi);
            if theta.cos() > 0.3 {
                for e in &eyes {
                    p.z = socket(p, *e);
                }
            }
            pos.push(p);
            base.push(b);
        }
    }
    // Lower-lip copies of the mouth line between the corners.
    let phi_corner_cols: Vec<usize> = (0..cols)
        .filter(|&c| {
            let p = pos[mouth_row * cols + c];
            p.z > 0.0 && p.x.abs() < MOUTH_HALF - 1e-4
        })
        .collect();
    let mut lower_copy = BTreeMap::new();
    for &c in &phi_corner_cols {
        lower_copy.insert(c, pos.len());
        let i = mouth_row * cols + c;
        pos.push(pos[i]);
        base.push(base[i]);
    }
    // Triangles of the grid, by class, rows of the poles collapsed.
    let idx = |r: usize, c: usize, lower: bool| -> usize {
        if r == mouth_row
            && lower
            && let Some(&i) = lower_copy.get(&c)
        {
            return i;
        }
        if r == 0 {
            return 0;
        }
        if r == lats.len() - 1 {
            return (lats.len() - 1) * cols;
        }
        r * cols + c
    };
    let mut class_tris: [Vec<[usize; 3]>; 4] = Default::default();
    for r in 0..lats.len() - 1 {
        // Quads below the mouth line use the lower copies.
        let lower = r + 1 == mouth_row;
        for c in 0..cols {
            let c1 = (c + 1) % cols;
            let a = idx(r, c, false);
            let b = idx(r, c1, false);
            let cc = idx(r + 1, c1, lower);
            let d = idx(r + 1, c, lower);
            for t in [[a, b, cc], [a, cc, d]] {
                if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                    continue;
                }
                let nb = (base[t[1]] - base[t[0]]).cross(base[t[2]] - base[t[0]]);
                let cb = (base[t[0]] + base[t[1]] + base[t[2]]) / 3.0;
                let t = if nb.dot(cb) >= 0.0 {
                    t
                } else {
                    [t[0], t[2], t[1]]
                };
                let centroid = (pos[t[0]] + pos[t[1]] + pos[t[2]]) / 3.0;
                class_tris[surface_class(centroid)].push(t);
            }
        }
    }
    let lower_set: BTreeMap<usize, ()> = lower_copy.values().map(|&i| (i, ())).collect();
    for (class, tris) in class_tris.iter().enumerate() {
        let part = &mut parts[class];
        let mut remap = BTreeMap::new();
        for t in tris {
            let mut nt = [0u32; 3];
            for k in 0..3 {
                let g = t[k];
                let local = *remap.entry(g).or_insert_with(|| {
                    part.mesh.positions.push(pos[g]);
                    let on_line = (mouth_row * cols..(mouth_row + 1) * cols).contains(&g)
                        && phi_corner_cols.contains(&(g - mouth_row * cols));
                    part.mouth_side.push(if lower_set.contains_key(&g) {
                        -1
                    } else if on_line {
                        1
                    } else {
                        0
                    });
                    part.mesh.positions.len() as u32 - 1
                });
                nt[k] = local;
            }
            part.mesh.triangles.push(nt);
        }
    }

    // Eyes: eyeball parts under the eye transforms, lids on the head.
    for (side, name) in [(Side::Left, "Left"), (Side::Right, "Right")] {
        let c = eyes[if side == Side::Left { 0 } else { 1 }];
        let mut sclera = Part::new(
            &format!("{name}Eyeball"),
            Kind::Eye(side, EyePart::Sclera),
            [0.95, 0.94, 0.9],
            0.6,
        );
        add_ellipsoid(&mut sclera, c, Vec3::splat(EYE_R), 16, 24);
        let mut iris = Part::new(
            &format!("{name}Iris"),
            Kind::Eye(side, EyePart::Iris),
            [0.27, 0.45, 0.62],
            0.6,
        );
        add_cap(&mut iris, c, EYE_R * 1.004, IRIS_ANGLE, 4, 24);
        let mut pupil = Part::new(
            &format!("{name}Pupil"),
            Kind::Eye(side, EyePart::Pupil),
            [0.03, 0.03, 0.04],
            0.8,
        );
        add_cap(&mut pupil, c, EYE_R * 1.009, PUPIL_ANGLE, 3, 24);
        parts.extend([sclera, iris, pupil]);

        let mut upper = Part::new(&format!("{name}UpperLid"), Kind::UpperLid(side), skin, 0.1);
        let mut lash = Part::new(
            &format!("{name}Lashes"),
            Kind::UpperLid(side),
            [0.12, 0.08, 0.06],
            0.1,
        );
        let mut lower = Part::new(&format!("{name}LowerLid"), Kind::LowerLid(side), skin, 0.1);
        let n_az = 31;
        let az_of =
            |i: usize| -85f32.to_radians() + 170f32.to_radians() * i as f32 / (n_az - 1) as f32;
        let on_shell = |az: f32, e: f32| {
            c + LID_R * Vec3::new(az.sin() * e.cos(), e.sin(), az.cos() * e.cos())
        };
        let lash_band = 5f32.to_radians();
        let mut up_pts = Vec::new();
        let mut lash_pts = Vec::new();
        let mut low_pts = Vec::new();
        let rows = 9;
        for r in 0..rows {
            let s = r as f32 / (rows - 1) as f32;
            for i in 0..n_az {
                let az = az_of(i);
                let edge = lid_edge(az);
                let start = edge + if edge > 0.0 { lash_band } else { 0.0 };
                up_pts.push(on_shell(az, start + s * (LID_TOP - start)));
                low_pts.push(on_shell(az, -LID_TOP + s * (LID_TOP - edge)));
            }
        }
        for r in 0..2 {
            for i in 0..n_az {
                let az = az_of(i);
                let edge = lid_edge(az);
                let band = if edge > 0.0 { lash_band } else { 0.0 };
                lash_pts.push(on_shell(az, edge + band * r as f32));
            }
        }
        upper.add_grid(&up_pts, rows, n_az, false, &|_| c);
        lower.add_grid(&low_pts, rows, n_az, false, &|_| c);
        lash.add_grid(&lash_pts, 2, n_az, false, &|_| c);
        parts.extend([upper, lash, lower]);
    }

    // Teeth on a dental arch behind the lips.
    let z_t = front_z(0.0, MOUTH_Y) - 0.045;
    for (kind, name, top, bottom, back) in [
        (
            Kind::UpperTeeth,
            "UpperTeeth",
            MOUTH_Y + 0.075,
            MOUTH_Y - 0.012,
            0.0,
        ),
        (
            Kind::LowerTeeth,
            "LowerTeeth",
            MOUTH_Y - 0.008,
            MOUTH_Y - 0.058,
            0.025,
        ),
    ] {
        let mut teeth = Part::new(name, kind, [0.96, 0.94, 0.86], 0.5);
        let n = 33;
        let mut pts = Vec::new();
        let mut centres = Vec::new();
        for i in 0..n {
            let psi = (-75f32 + 150.0 * i as f32 / (n - 1) as f32).to_radians();
            let bump = 0.004 * (psi * 7.0).sin().abs();
            let a = 0.155 + bump;
            let front = Vec3::new(
                a * psi.sin(),
                0.0,
                z_t - back - 0.16 * (1.0 - psi.cos()) + bump,
            );
            let inward = Vec3::new(-psi.sin(), 0.0, -psi.cos()) * 0.03;
            let section = [
                front + Vec3::Y * top,
                front + Vec3::Y * bottom,
                front + inward + Vec3::Y * bottom,
                front + inward + Vec3::Y * top,
            ];
            centres.push(front + inward * 0.5 + Vec3::Y * (0.5 * (top + bottom)));
            pts.extend(section);
        }
        // Rows are arch positions, columns the four corners of the section.
        let centres2 = centres.clone();
        teeth.add_grid(&pts, n, 4, true, &move |p: Vec3| {
            *centres2
                .iter()
                .min_by(|a, b| {
                    (**a - p)
                        .length_squared()
                        .total_cmp(&(**b - p).length_squared())
                })
                .expect("centres")
        });
        parts.push(teeth);
    }

    // Tongue, mouth cavity.
    let mut tongue = Part::new("Tongue", Kind::Tongue, [0.66, 0.22, 0.26], 0.4);
    add_ellipsoid(
        &mut tongue,
        Vec3::new(0.0, MOUTH_Y - 0.045, z_t - 0.115),
        Vec3::new(0.1, 0.028, 0.095),
        12,
        20,
    );
    parts.push(tongue);
    let mut cavity = Part::new("MouthUpper", Kind::Cavity, [0.28, 0.07, 0.08], 0.0);
    add_ellipsoid(
        &mut cavity,
        Vec3::new(0.0, MOUTH_Y + 0.02, z_t - 0.17),
        Vec3::new(0.16, 0.07, 0.1),
        10,
        18,
    );
    parts.push(cavity);
    let mut cavity = Part::new("MouthLower", Kind::Cavity, [0.28, 0.07, 0.08], 0.0);
    add_ellipsoid(
        &mut cavity,
        Vec3::new(0.0, MOUTH_Y - 0.055, z_t - 0.18),
        Vec3::new(0.15, 0.07, 0.1),
        10,
        18,
    );
    parts.push(cavity);

    // The back of the throat: whatever the mouth shows beyond the cavities.
    let mut throat = Part::new("Throat", Kind::Cavity, [0.2, 0.05, 0.06], 0.0);
    add_ellipsoid(
        &mut throat,
        Vec3::new(0.0, MOUTH_Y - 0.1, 0.35),
        Vec3::new(0.2, 0.2, 0.12),
        10,
        18,
    );
    parts.push(throat);

    // Ears and neck.
    for (side, name) in [(Side::Left, "LeftEar"), (Side::Right, "RightEar")] {
        let mut ear = Part::new(name, Kind::Ear(side), [0.86, 0.63, 0.53], 0.1);
        let centre = Vec3::new(side.sign() * (AX - 0.015), -0.02, -0.07);
        add_ellipsoid(&mut ear, centre, Vec3::new(0.05, 0.1, 0.16), 10, 16);
        // Stand the ear up: the ellipsoid's long axis is z; swap to y.
        for p in &mut ear.mesh.positions {
            let d = *p - centre;
            *p = centre + Vec3::new(d.x, d.z, -d.y);
        }
        parts.push(ear);
    }
    let mut neck = Part::new("Neck", Kind::Neck, skin, 0.1);
    let mut pts = Vec::new();
    // Rings close enough for the neck to bend smoothly when its top follows
    // the head (see `fats::neck_follow`).
    let (ring, heights): (usize, Vec<f32>) = (
        24,
        steps(NECK_TOP, NECK_BOTTOM, 8)
            .chain([NECK_BOTTOM])
            .collect(),
    );
    for &y in &heights {
        for s in 0..ring {
            let b = 2.0 * PI * s as f32 / ring as f32;
            pts.push(Vec3::new(0.3 * b.sin(), y, -0.14 + 0.3 * b.cos()));
        }
    }
    neck.add_grid(&pts, heights.len(), ring, true, &|p| {
        Vec3::new(0.0, p.y, -0.14)
    });
    parts.push(neck);

    Head { parts }
}

// ---------------------------------------------------------------------------
// Transforms: what each part hangs from

// Indices into `transforms()`, by which meshes name their parent and
// transform tables their transform.
pub(crate) const T_HEAD: usize = 0;
pub(crate) const T_LEFT_EYE: usize = 1;
pub(crate) const T_RIGHT_EYE: usize = 2;
pub(crate) const T_JAW: usize = 3;
const T_UPPER_TEETH: usize = 4;
const T_LOWER_TEETH: usize = 5;
const T_TONGUE: usize = 6;

/// The transform hierarchy: everything hangs from `Head`, which turns
/// about 7.1; the eyes pivot about the eyeball centres, the jaw about its
/// hinge, and the lower teeth and the tongue ride on the jaw.
pub(crate) fn transforms() -> Vec<Transform> {
    let t = |name: &str, role, parent, center| Transform {
        name: name.to_string(),
        role,
        parent,
        center,
        ..Transform::default()
    };
    vec![
        t("Head", TransformRole::Head, None, SPINE_TOP),
        t(
            "LeftEye",
            TransformRole::LeftEye,
            Some(T_HEAD),
            eye_centre(1.0),
        ),
        t(
            "RightEye",
            TransformRole::RightEye,
            Some(T_HEAD),
            eye_centre(-1.0),
        ),
        t("Jaw", TransformRole::Jaw, Some(T_HEAD), JAW_HINGE),
        t(
            "UpperTeeth",
            TransformRole::UpperTeeth,
            Some(T_HEAD),
            Vec3::ZERO,
        ),
        t(
            "LowerTeeth",
            TransformRole::LowerTeeth,
            Some(T_JAW),
            Vec3::ZERO,
        ),
        t("Tongue", TransformRole::Tongue, Some(T_JAW), Vec3::ZERO),
    ]
}

/// Whether a part is drawn one-sided (VRML's `solid`, glTF's single-sided
/// material): the parts whose back no pose of the demo shows. Measured part
/// by part (each culled alone): the skin shows its back inside the opened
/// mouth (715 pixels over all the poses at 160 px), the hair, lips, neck
/// and eyelids in a few poses (10 to 48 pixels each); the eyes, teeth,
/// tongue, mouth cavity and ears never do. The eyebrows and lashes, thin
/// parts laid on the skin and the lids, showed no back either but stay
/// two-sided with them.
/// facekit-render's `solid_demo` test checks that culling these changes no
/// pixel of the demo sequence or of the head turned to the demo page's
/// limits.
pub(crate) fn solid(kind: Kind) -> bool {
    matches!(
        kind,
        Kind::Eye(..)
            | Kind::UpperTeeth
            | Kind::LowerTeeth
            | Kind::Tongue
            | Kind::Cavity
            | Kind::Ear(_)
    )
}

/// The transform a part hangs from. The neck hangs from none: its FATs
/// bend it with the head instead, so its cut end stays put.
pub(crate) fn parent_of(kind: Kind, name: &str) -> Option<usize> {
    Some(match kind {
        Kind::Eye(Side::Left, _) => T_LEFT_EYE,
        Kind::Eye(Side::Right, _) => T_RIGHT_EYE,
        Kind::UpperTeeth => T_UPPER_TEETH,
        Kind::LowerTeeth => T_LOWER_TEETH,
        Kind::Tongue => T_TONGUE,
        Kind::Cavity if name == "MouthLower" => T_JAW,
        Kind::Neck => return None,
        _ => T_HEAD,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face;

    #[test]
    fn the_mouth_insides_stay_behind_the_face() {
        let face = face();
        for mesh in &face.meshes {
            if ![
                "UpperTeeth",
                "LowerTeeth",
                "Tongue",
                "MouthUpper",
                "MouthLower",
            ]
            .contains(&mesh.name.as_str())
            {
                continue;
            }
            for p in &mesh.positions {
                assert!(
                    p.z < front_z(p.x, p.y) - 0.005,
                    "{} pokes out at {p}",
                    mesh.name
                );
            }
        }
    }

    #[test]
    fn surfaces_face_outward() {
        for mesh in &face().meshes {
            // A closed or nearly closed surface wound outward encloses a
            // positive volume about its centroid.
            let c = mesh.positions.iter().copied().sum::<Vec3>() / mesh.positions.len() as f32;
            let vol: f32 = mesh
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, d] = t.map(|i| mesh.positions[i as usize] - c);
                    a.dot(b.cross(d))
                })
                .sum();
            assert!(vol > 0.0, "{} is wound inward ({vol})", mesh.name);
        }
    }
}
