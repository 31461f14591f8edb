//! The built-in demo: a face model built by facekit's own code, and a
//! built-in FAP sequence to animate it with.
//!
//! [`face`] models a head procedurally: an ellipsoid skull shaped by smooth
//! bumps (brow ridge, nose, cheek bones, muzzle, lips, chin), split along a
//! mouth line so the lips can part, with eyeballs (sclera, iris, pupil) under
//! `LeftEye`/`RightEye` transforms that pivot about the eyeball centres,
//! eyelids that close over them, teeth, a tongue, a mouth cavity, ears and a
//! neck. Its FDP binds every feature point the FAPs and FAPU need to a vertex
//! (or, for 7.1 and 11.5, to a position), and it carries a Facial Animation
//! Table for every low-level FAP 3..=68, every viseme 1..=14 and every
//! expression 1..=6:
//!
//! * A low-level FAP moves the region around its feature point in the FAP's
//!   direction of positive motion (from [`fat::fap`]), by `value x FAPU` at
//!   the feature point, with a raised-cosine falloff. Lip FAPs move only their
//!   side of the mouth line. Where the motion is really a rotation (the jaw
//!   about its hinge, eyelids about the eyeball centre, the tongue's roll) the
//!   table samples the rotation at several interval borders, so the
//!   piecewise-linear FAT follows the arc.
//! * The eyeballs and the head are rotated by `TransformTable`s (FAPs 23-28
//!   on the eye transforms, 48-50 on `Head` about feature point 7.1); the jaw
//!   transform carries the lower teeth and the tongue for FAPs 3, 14, 15.
//!   The neck is no child of `Head`: mesh tables in the FATs of 48-50 bend
//!   it, its top ring (hidden in the head) taking all of the head's rotation
//!   and its cut end none, so the head never slides over a still neck.
//! * A viseme or expression table is the sum of the low-level tables at the
//!   FAP values listed in [`VISEME_FAPS`] and [`EXPRESSION_FAPS`], sampled at
//!   weights 0, 21, 42 and 63 so the jaw's arc carries over.
//!
//! [`sequence`] is a [`FapSource`] of [`SEQUENCE_SECONDS`] seconds at 25 fps:
//! speech-like visemes, expressions fading in and out, blinks (one of them
//! slow, so a 16-frame contact sheet shows the eyes closed), gaze shifts and
//! head motion.
//!
//! ```
//! let face = facekit_demo::face();
//! assert!(face.fats.len() >= 66 + 14 + 6);
//! let mut seq = facekit_demo::sequence();
//! assert_eq!(seq.info().fps(), 25.0);
//! # use fap_source::FapSource;
//! ```

use std::collections::BTreeMap;
use std::f32::consts::{FRAC_PI_2, PI};

use fap_source::{FapSource, Pull, SourceError, StreamInfo};
use fat::{
    Expression, FaceAnimationTable, FaceModel, FapFrame, Fapu, FatTarget, Fdp, FeaturePoint,
    FeaturePointBinding, Material, Mesh, MeshTable, Transform, TransformRole, TransformTable,
    Viseme,
};
use glam::{Quat, Vec3};

// The layout of the head, in model units (the head is about 2 units tall,
// centred on the origin; y up, the face looks along +z, +x is its left).
const AX: f32 = 0.74;
const AY: f32 = 1.0;
const AZ: f32 = 0.86;
const MOUTH_Y: f32 = -0.48;
/// Half the width of the inner lip contour: 2.4.x.
const MOUTH_HALF: f32 = 0.2;
const EYE_X: f32 = 0.29;
const EYE_Y: f32 = 0.04;
const EYE_R: f32 = 0.112;
const LID_R: f32 = EYE_R * 1.06;
/// Half the opening of the eyelids (azimuth) in radians.
const EYE_AZ: f32 = 62.0 * PI / 180.0;
const LID_TOP: f32 = 72.0 * PI / 180.0;
const IRIS_ANGLE: f32 = 30.0 * PI / 180.0;
const PUPIL_ANGLE: f32 = 11.0 * PI / 180.0;
/// 7.1, the top of the spine: the centre of head rotation.
const SPINE_TOP: Vec3 = Vec3::new(0.0, -0.45, -0.15);
/// The neck's top ring (inside the head, under the jaw) and its cut end.
const NECK_TOP: f32 = -0.5;
const NECK_BOTTOM: f32 = -1.2;

/// How much of the head's rotation a neck vertex at height `y` takes: all
/// of it at the top ring, which stays hidden inside the head, none at the
/// cut end, smoothly between, so the neck bends instead of the head's
/// underside sliding over a still neck.
fn neck_follow(y: f32) -> f32 {
    smoothstep(NECK_BOTTOM, NECK_TOP, y)
}
const JAW_HINGE: Vec3 = Vec3::new(0.0, -0.35, -0.3);

/// Length of the built-in sequence.
pub const SEQUENCE_SECONDS: f32 = 6.0;
/// Frame rate of the built-in sequence.
pub const SEQUENCE_FPS: u32 = 25;

/// The low-level FAP values (FAP number, value in FAPU counts) each viseme
/// 1..=14 is made of, at full weight (63). Index 0 is viseme 1 (`PP`).
#[rustfmt::skip]
pub const VISEME_FAPS: [&[(u8, f32)]; 14] = [
    // 1 PP (p, b, m): lips pressed together.
    &[(4, 40.0), (5, 100.0), (51, 30.0), (52, 90.0), (8, 30.0), (9, 30.0), (10, 80.0), (11, 80.0)],
    // 2 FF (f, v): lower lip tucked under the upper teeth.
    &[(3, 150.0), (5, 140.0), (10, 110.0), (11, 110.0), (16, -150.0), (52, 100.0), (4, -60.0), (51, -80.0)],
    // 3 TH: tongue tip between the teeth.
    &[(3, 200.0), (45, 350.0), (44, 80.0), (4, -40.0), (51, -40.0)],
    // 4 DD (t, d): tongue tip up at the teeth ridge.
    &[(3, 220.0), (44, 300.0), (5, -40.0), (52, -40.0), (6, 20.0), (7, 20.0)],
    // 5 kk (k, g): tongue body raised.
    &[(3, 280.0), (46, 250.0), (6, 30.0), (7, 30.0)],
    // 6 CH (tS, dZ, S): lips rounded and pushed forward.
    &[(3, 150.0), (16, 250.0), (17, 250.0), (6, -100.0), (7, -100.0), (53, -100.0), (54, -100.0),
      (4, -80.0), (51, -80.0), (5, -60.0), (52, -60.0)],
    // 7 SS (s, z): teeth nearly closed, lips spread.
    &[(3, 80.0), (6, 100.0), (7, 100.0), (53, 100.0), (54, 100.0), (4, -80.0), (51, -80.0),
      (5, -80.0), (52, -80.0)],
    // 8 nn (n, l): tongue tip up, jaw half open.
    &[(3, 200.0), (44, 250.0), (6, 40.0), (7, 40.0)],
    // 9 RR (r): lips slightly rounded.
    &[(3, 180.0), (16, 120.0), (17, 120.0), (6, -60.0), (7, -60.0), (53, -60.0), (54, -60.0)],
    // 10 aa (A:): jaw wide open.
    &[(3, 650.0), (4, -60.0), (51, -60.0), (6, 40.0), (7, 40.0), (53, 40.0), (54, 40.0),
      (5, -80.0), (52, -80.0)],
    // 11 E (e): jaw open, lips spread.
    &[(3, 380.0), (6, 120.0), (7, 120.0), (53, 120.0), (54, 120.0), (4, -60.0), (51, -60.0)],
    // 12 ih (I): jaw a little open, lips spread wide.
    &[(3, 230.0), (6, 180.0), (7, 180.0), (53, 180.0), (54, 180.0), (12, 40.0), (13, 40.0),
      (59, 40.0), (60, 40.0)],
    // 13 oh (Q): jaw open, lips rounded.
    &[(3, 500.0), (6, -160.0), (7, -160.0), (53, -160.0), (54, -160.0), (16, 120.0), (17, 120.0)],
    // 14 ou (U): lips rounded and protruded.
    &[(3, 250.0), (6, -260.0), (7, -260.0), (53, -260.0), (54, -260.0), (16, 300.0), (17, 300.0),
      (4, -60.0), (51, -60.0), (5, -60.0), (52, -60.0)],
];

/// The low-level FAP values each expression 1..=6 is made of at full
/// intensity (63), following the standard's descriptions. Index 0 is joy.
#[rustfmt::skip]
pub const EXPRESSION_FAPS: [&[(u8, f32)]; 6] = [
    // 1 joy: mouth corners pulled back and up, cheeks lifted, mouth open.
    &[(12, 250.0), (13, 250.0), (59, 250.0), (60, 250.0), (6, 150.0), (7, 150.0), (53, 150.0),
      (54, 150.0), (41, 250.0), (42, 250.0), (3, 150.0), (21, 150.0), (22, 150.0), (4, -60.0),
      (51, -60.0), (31, 40.0), (32, 40.0), (33, 40.0), (34, 40.0)],
    // 2 sadness: inner eyebrows bent upward, eyes slightly closed, corners down.
    &[(31, 250.0), (32, 250.0), (33, 60.0), (34, 60.0), (35, -100.0), (36, -100.0), (19, 250.0),
      (20, 250.0), (12, -180.0), (13, -180.0), (59, -180.0), (60, -180.0), (18, 120.0), (5, 60.0)],
    // 3 anger: inner eyebrows down and together, eyes wide, lips pressed.
    &[(31, -220.0), (32, -220.0), (33, -150.0), (34, -150.0), (35, -60.0), (36, -60.0),
      (37, 120.0), (38, 120.0), (19, -150.0), (20, -150.0), (21, 100.0), (22, 100.0), (4, 60.0),
      (5, 80.0), (51, 60.0), (52, 80.0), (6, -40.0), (7, -40.0), (61, 80.0), (62, 80.0)],
    // 4 fear: eyebrows raised and pulled together, eyes wide, mouth stretched.
    &[(31, 350.0), (32, 350.0), (33, 250.0), (34, 250.0), (35, 150.0), (36, 150.0), (37, 80.0),
      (38, 80.0), (19, -200.0), (20, -200.0), (6, 150.0), (7, 150.0), (53, 150.0), (54, 150.0),
      (12, -80.0), (13, -80.0), (3, 200.0)],
    // 5 disgust: upper lip raised and curled, more on the left; nose wrinkled.
    &[(4, -200.0), (51, -250.0), (8, -150.0), (55, -180.0), (9, -60.0), (56, -60.0), (63, 150.0),
      (61, 60.0), (62, 60.0), (31, -100.0), (32, -100.0), (21, 120.0), (22, 120.0), (12, -80.0),
      (13, -80.0)],
    // 6 surprise: eyebrows raised, upper eyelids wide open, jaw open.
    &[(31, 400.0), (32, 400.0), (33, 400.0), (34, 400.0), (35, 350.0), (36, 350.0), (19, -250.0),
      (20, -250.0), (3, 500.0), (6, -60.0), (7, -60.0)],
];

// ---------------------------------------------------------------------------
// Small maths

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn gauss(t: f32) -> f32 {
    (-t * t).exp()
}

fn gauss2(a: f32, b: f32) -> f32 {
    (-(a * a + b * b)).exp()
}

/// Polynomial smooth minimum: a min() without a crease.
fn smin(a: f32, b: f32, k: f32) -> f32 {
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}

/// The raised-cosine falloff of a FAP's region: 1 at the centre, 0 from `t = 1` on.
fn falloff(t: f32) -> f32 {
    if t >= 1.0 {
        0.0
    } else {
        0.5 * (1.0 + (PI * t).cos())
    }
}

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
fn front_z(x: f32, y: f32) -> f32 {
    let phi = (y / AY).clamp(-1.0, 1.0).asin();
    let (wx, _) = widths(y);
    let s = (x / (wx * phi.cos()).max(1e-6)).clamp(-1.0, 1.0);
    head_point(s.asin(), phi).0.z
}

fn eye_centre(side: f32) -> Vec3 {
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
fn lid_edge(az: f32) -> f32 {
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
enum Kind {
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
enum Side {
    Left,
    Right,
}

impl Side {
    fn sign(self) -> f32 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum EyePart {
    Sclera,
    Iris,
    Pupil,
}

struct Part {
    mesh: Mesh,
    kind: Kind,
    /// Per vertex: +1 on the upper lip's copy of the mouth line, -1 on the
    /// lower lip's, 0 elsewhere (then the side follows from y).
    mouth_side: Vec<i8>,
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

struct Head {
    parts: Vec<Part>,
}

impl Head {
    fn part(&self, kind: Kind, name: &str) -> usize {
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

fn build_head() -> Head {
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
    // the head (see `neck_follow`).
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
// The face model: transforms, FDP

const T_HEAD: usize = 0;
const T_LEFT_EYE: usize = 1;
const T_RIGHT_EYE: usize = 2;
const T_JAW: usize = 3;
const T_UPPER_TEETH: usize = 4;
const T_LOWER_TEETH: usize = 5;
const T_TONGUE: usize = 6;

fn transforms() -> Vec<Transform> {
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

fn parent_of(kind: Kind, name: &str) -> Option<usize> {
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

fn on_front(x: f32, y: f32) -> Vec3 {
    Vec3::new(x, y, front_z(x, y))
}

fn build_fdp(head: &Head) -> Fdp {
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

// ---------------------------------------------------------------------------
// Facial Animation Tables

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

fn how(fap: u8) -> How {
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

struct FatBuilder<'a> {
    head: &'a Head,
    fapu: Fapu,
    fp: BTreeMap<FeaturePoint, Vec3>,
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

    fn low_level(&self, fap: u8) -> FaceAnimationTable {
        let info = fat::fap::info(usize::from(fap)).expect("FAP 3..=68");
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
fn composite(
    target: FatTarget,
    faps: &[(u8, f32)],
    low: &[FaceAnimationTable],
) -> FaceAnimationTable {
    let borders = [0.0f32, 21.0, 42.0, 63.0];
    let of = |fap: u8| {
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

/// The built-in demo face (see the module documentation).
pub fn face() -> FaceModel {
    let head = build_head();
    let fdp = build_fdp(&head);
    let mut model = FaceModel {
        name: "facekit demo head".to_string(),
        meshes: head
            .parts
            .iter()
            .map(|p| Mesh {
                parent: parent_of(p.kind, &p.mesh.name),
                ..p.mesh.clone()
            })
            .collect(),
        transforms: transforms(),
        fdp,
        ..FaceModel::default()
    };
    let fapu = model.fapu().expect("the demo FDP has every FAPU point");
    let fp = model
        .fdp
        .points
        .keys()
        .map(|&k| {
            (
                k,
                model
                    .feature_point_position(k)
                    .expect("bound")
                    .expect("valid"),
            )
        })
        .collect();
    let builder = FatBuilder {
        head: &head,
        fapu,
        fp,
    };
    let low: Vec<FaceAnimationTable> = (3..=68).map(|f| builder.low_level(f)).collect();
    let mut fats = low.clone();
    for (i, faps) in VISEME_FAPS.iter().enumerate() {
        fats.push(composite(FatTarget::Viseme(i as u8 + 1), faps, &low));
    }
    for (i, faps) in EXPRESSION_FAPS.iter().enumerate() {
        fats.push(composite(FatTarget::Expression(i as u8 + 1), faps, &low));
    }
    model.fats = fats;
    model
        .metadata
        .insert("generator".into(), "facekit_demo::face".into());
    model.metadata.insert(
        "licence".into(),
        "made by facekit's own code; same licence as facekit".into(),
    );
    model
}

// ---------------------------------------------------------------------------
// The built-in sequence

/// Blinks of the demo sequence: when each starts closing (s) and how long it
/// stays closed (s).
/// The slow one comes in sadness (which lowers the lids a little), not in
/// surprise, which raises them and would keep the eye from closing.
const BLINKS: [(f32, f32); 3] = [(1.28, 0.0), (3.18, 0.0), (4.2, 0.3)];

/// A built-in FAP stream for the demo face: speech-like visemes, expressions
/// fading in and out, blinks, gaze shifts and head motion.
///
/// Every frame carries FAP 1, FAP 2, the eyelids (19-22), the eyeballs
/// (23-26) and the head (48-50). It is a pure function of the frame number,
/// so seeking is exact.
#[derive(Clone, Debug)]
pub struct DemoSequence {
    next: u32,
    frames: u32,
}

/// The built-in sequence, from its first frame.
pub fn sequence() -> DemoSequence {
    DemoSequence {
        next: 0,
        frames: (SEQUENCE_SECONDS * SEQUENCE_FPS as f32).round() as u32,
    }
}

/// "Hello, facekit plays faces": the viseme of each phoneme, with its length in frames.
#[rustfmt::skip]
const SPEECH: [(u8, u32); 24] = [
    (0, 8), (10, 3), (11, 3), (8, 3), (13, 4), (0, 4), (2, 3), (10, 4), (7, 3), (11, 3),
    (5, 3), (12, 3), (4, 3), (0, 5), (1, 3), (8, 3), (11, 4), (12, 3), (7, 3), (0, 4),
    (2, 3), (11, 3), (7, 3), (14, 5),
];

impl DemoSequence {
    /// The frame with number `index` (at 25 fps).
    pub fn frame(index: u32) -> FapFrame {
        let t = index as f32 / SEQUENCE_FPS as f32;
        let mut f = FapFrame {
            time_us: i64::from(index) * 1_000_000 / i64::from(SEQUENCE_FPS),
            ..FapFrame::default()
        };
        // Speech: the current and the previous viseme, cross-fading over
        // two frames; twice through the phrase, from 0.4 s on.
        let total: u32 = SPEECH.iter().map(|s| s.1).sum();
        let start = 10u32;
        let (cur, prev, into) = if index < start {
            (0, 0, 0)
        } else {
            let mut k = (index - start) % total;
            let mut i = 0;
            while k >= SPEECH[i].1 {
                k -= SPEECH[i].1;
                i += 1;
            }
            (
                SPEECH[i].0,
                SPEECH[(i + SPEECH.len() - 1) % SPEECH.len()].0,
                k,
            )
        };
        let blend = ((into + 1) as f32 / 2.0).min(1.0);
        f.viseme = Viseme {
            select1: cur,
            select2: prev,
            blend: (blend * 63.0).round() as u8,
            def: false,
        };
        f.mask.set(1, true);
        // Expressions: joy, then surprise, then sadness, each fading in and out.
        let env =
            |t0: f32, t1: f32| smoothstep(t0, t0 + 0.5, t) * (1.0 - smoothstep(t1 - 0.5, t1, t));
        let phases = [(1u8, 0.3f32, 2.4f32), (6, 2.2, 3.9), (2, 3.7, 5.9)];
        let mut active: Vec<(u8, f32)> = phases
            .iter()
            .map(|&(e, a, b)| (e, env(a, b)))
            .filter(|&(_, w)| w > 0.0)
            .collect();
        active.sort_by(|a, b| b.1.total_cmp(&a.1));
        let first = active.first().copied().unwrap_or((0, 0.0));
        let second = active.get(1).copied().unwrap_or((0, 0.0));
        f.expression = Expression {
            select1: first.0,
            intensity1: (first.1 * 63.0).round() as u8,
            select2: second.0,
            intensity2: (second.1 * 63.0).round() as u8,
            init_face: false,
            def: false,
        };
        f.mask.set(2, true);
        // Blinks: the upper lids close fully, the lower ones a little.
        // Each closes in 0.12 s, holds, and opens in 0.12 s; the last one is
        // a slow blink held long enough (0.3 s) that sixteen frames spread
        // evenly over the sequence (a contact sheet's) catch it closed.
        let blink = BLINKS
            .iter()
            .map(|&(start, hold)| {
                let closing = (t - start) / 0.12;
                let opening = 1.0 - (t - start - 0.12 - hold) / 0.12;
                closing.min(opening).clamp(0.0, 1.0)
            })
            .fold(0.0, f32::max);
        let close = 1.0 - (1.0 - blink).powi(2);
        f.set(19, 1024.0 * close)
            .expect("the sequence sets low-level FAPs");
        f.set(20, 1024.0 * close)
            .expect("the sequence sets low-level FAPs");
        f.set(21, 120.0 * close)
            .expect("the sequence sets low-level FAPs");
        f.set(22, 120.0 * close)
            .expect("the sequence sets low-level FAPs");
        // Gaze: glances left, then right, then back.
        let yaw = 9000.0
            * (smoothstep(1.0, 1.2, t) - 2.0 * smoothstep(2.6, 2.8, t) + smoothstep(4.2, 4.4, t));
        let pitch = 4000.0 * (smoothstep(3.0, 3.2, t) - smoothstep(4.6, 4.8, t));
        for (fap, v) in [(23, yaw), (24, yaw), (25, pitch), (26, pitch)] {
            f.set(fap, v).expect("the sequence sets low-level FAPs");
        }
        // Head: a slow nod, turn and tilt.
        f.set(48, 6000.0 * (2.0 * PI * t / 3.0).sin())
            .expect("the sequence sets low-level FAPs");
        f.set(49, 12000.0 * (2.0 * PI * t / 6.0).sin())
            .expect("the sequence sets low-level FAPs");
        f.set(50, 4000.0 * (2.0 * PI * t / 4.0 + 1.0).sin())
            .expect("the sequence sets low-level FAPs");
        f
    }
}

impl FapSource for DemoSequence {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: SEQUENCE_FPS,
            fps_den: 1,
            duration_us: Some(i64::from(self.frames) * 1_000_000 / i64::from(SEQUENCE_FPS)),
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        if self.next >= self.frames {
            return Ok(Pull::End);
        }
        let f = DemoSequence::frame(self.next);
        self.next += 1;
        Ok(Pull::Frame(f))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        let fps = i64::from(SEQUENCE_FPS);
        let index = (time_us.max(0) * fps + 999_999) / 1_000_000;
        self.next = index.min(i64::from(self.frames)) as u32;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use player::{Engine, FapState};

    #[test]
    fn has_a_table_for_every_fap_viseme_and_expression() {
        let face = face();
        for fap in 3..=68u8 {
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

    #[test]
    fn fapu_are_those_of_a_plausible_face() {
        let f = face().fapu().expect("FAPU");
        // Proportions of an adult face: eye separation about 1.3 mouth widths,
        // the iris about a fifth of the eye separation.
        assert!((1.1..1.6).contains(&(f.es0 / f.mw0)), "{f:?}");
        assert!((0.15..0.3).contains(&(f.irisd0 / f.es0)), "{f:?}");
        assert!(f.ens0 > f.mns0 && f.mns0 > 0.1, "{f:?}");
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
    fn a_contact_sheet_of_the_sequence_catches_a_blink() {
        // The CLI's sheet: sixteen frames spread evenly over the 150. An eye
        // shows closed when its upper lid (3.1) comes down to its lower lid
        // (3.3), with whatever expression is on at the time.
        let face = face();
        let engine = Engine::new(&face).expect("engine");
        let mut out = engine.new_output();
        let lid = |out: &player::DeformedFace, g, i| {
            let FeaturePointBinding::Vertex { mesh, vertex } =
                face.fdp.points[&FeaturePoint::new(g, i)]
            else {
                panic!()
            };
            out.world_positions(mesh)[vertex as usize]
        };
        let closed = (0..16u32)
            .map(|k| k * 149 / 15)
            .filter(|&i| {
                let mut state = FapState::default();
                for j in 0..=i {
                    state.apply(&DemoSequence::frame(j));
                }
                engine.evaluate(&state, &mut out);
                // Open the gap is about 0.1; closing lids may overlap.
                lid(&out, 3, 1).y - lid(&out, 3, 3).y < 0.005
            })
            .count();
        assert!(closed >= 1, "no sheet frame shows a closed eye");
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

    #[test]
    fn the_sequence_is_valid_and_seeks_exactly() {
        let mut seq = sequence();
        let info = seq.info();
        assert_eq!((info.fps_num, info.fps_den), (25, 1));
        let mut frames = Vec::new();
        while let Pull::Frame(f) = seq.pull().expect("pull") {
            f.validate().expect("valid frame");
            frames.push(f);
        }
        assert_eq!(frames.len(), 150);
        assert!(frames.iter().any(|f| f.viseme.select1 == 10));
        assert!(frames.iter().any(|f| f.expression.intensity1 > 50));
        assert!(frames.iter().any(|f| f.values[18] > 1000.0), "a full blink");
        seq.seek(2_000_000).expect("seek");
        let Pull::Frame(f) = seq.pull().expect("pull") else {
            panic!()
        };
        assert_eq!(f, frames[50]);
    }
}
