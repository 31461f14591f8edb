//! The spaces a face is seen in while cloning: world positions, the
//! FAPU-normalised facial space, and the 2D alignment space of the
//! cylindrical projection; and which side of the lip and eyelid lines each
//! vertex is on.

use std::collections::BTreeMap;

use fat::{FaceModel, Fapu, FeaturePoint, FeaturePointBinding, TransformRole};
use glam::{Mat3, Mat4, Quat, Vec2, Vec3};

use crate::error::{CloneError, Which};

/// The angular width of the mouth in the alignment space, the same on every
/// face (the projection centre is placed to make it so).
pub const MOUTH_ANGLE: f32 = std::f32::consts::FRAC_PI_3;

/// What part of a head a mesh is, which decides where its motion comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Layer {
    /// The outer surface: skin, lips, lids, brows, hair, ears.
    Skin,
    /// Eyeballs (sclera, iris, pupil, cornea).
    Eyes,
    /// Parts fixed to the skull inside the mouth: upper teeth, palate.
    UpperMouth,
    /// Parts that move with the jaw: lower teeth, tongue, the mouth floor.
    LowerMouth,
}

/// Which side of a line (lips: 0, left eye: 1, right eye: 2) a vertex is
/// on: `+1` above, `-1` below; `None` away from every line.
pub type Side = Option<(u8, i8)>;

/// A line the upper and lower parts must not borrow motion across: the lip
/// contact line or an eyelid opening, in the alignment space.
#[derive(Clone, Debug)]
pub struct Line {
    /// 0 lips, 1 left eye, 2 right eye.
    pub id: u8,
    /// Points sorted by u.
    pub points: Vec<Vec2>,
    /// How far (in v) from the line a vertex still counts as on one side.
    pub band: f32,
}

impl Line {
    /// The line's v at `u` (held level beyond its ends).
    pub fn v_at(&self, u: f32) -> f32 {
        let p = &self.points;
        if u <= p[0].x {
            return p[0].y;
        }
        for w in p.windows(2) {
            if u <= w[1].x {
                let t = if w[1].x > w[0].x {
                    (u - w[0].x) / (w[1].x - w[0].x)
                } else {
                    0.0
                };
                return w[0].y + t * (w[1].y - w[0].y);
            }
        }
        p[p.len() - 1].y
    }

    /// How strongly a point on one side of the line belongs to that side:
    /// 1 near the line, falling smoothly to 0 at the edge of its band and
    /// past its ends, where [`Line::covers`] stops. Blending by it keeps the
    /// side's own alignment from jumping at the band's edge.
    pub fn strength(&self, q: Vec2) -> f32 {
        let (a, b) = (self.points[0].x, self.points[self.points.len() - 1].x);
        let margin = 0.05 * (b - a).max(1e-3);
        let beyond = (a - q.x).max(q.x - b).max(0.0) / margin;
        let across = (q.y - self.v_at(q.x)).abs() / self.band.max(1e-6);
        let fade = |t: f32| {
            let t = t.clamp(0.0, 1.0);
            1.0 - t * t * (3.0 - 2.0 * t)
        };
        fade(beyond) * fade((across - 0.5) * 2.0)
    }

    fn covers(&self, q: Vec2) -> bool {
        let (a, b) = (self.points[0].x, self.points[self.points.len() - 1].x);
        let margin = 0.05 * (b - a).max(1e-3);
        q.x >= a - margin && q.x <= b + margin && (q.y - self.v_at(q.x)).abs() <= self.band
    }
}

/// How far behind the deepest point of the front profile (as a factor of
/// its depth) the projection's axis goes, so that the profile's neighbours
/// either side of the midline stay well in front of it.
const PROFILE_MARGIN: f32 = 1.25;

/// Half the width (normalised, in ES0) of the band about the midline that
/// the front profile is taken from.
const PROFILE_HALF_WIDTH: f32 = 0.05;

/// The feature points both the FAPU and the alignment need on each face.
pub const REQUIRED: [(u8, u8); 7] = [(2, 2), (3, 5), (3, 6), (8, 3), (8, 4), (9, 3), (9, 15)];

/// Feature points on the upper side of a line (left out when aligning a
/// vertex below it) and on the lower side.
const UPPER_FPS: [(u8, u8); 5] = [(2, 2), (2, 6), (2, 7), (3, 1), (3, 2)];
const LOWER_FPS: [(u8, u8); 5] = [(2, 3), (2, 8), (2, 9), (3, 3), (3, 4)];

/// Whether feature point `fp` sits on the other side of a line than `side`.
pub fn across(fp: FeaturePoint, side: Side) -> bool {
    let pair = (fp.group, fp.index);
    match side {
        Some((_, 1)) => LOWER_FPS.contains(&pair),
        Some((_, -1)) => UPPER_FPS.contains(&pair),
        _ => false,
    }
}

/// A face prepared for cloning.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Per mesh: the world matrix of its parent transform.
    pub world: Vec<Mat4>,
    /// Per mesh: the linear part of `world`, inverted (world -> mesh frame for
    /// displacements).
    pub to_local: Vec<Mat3>,
    /// Per mesh: its layer.
    pub layers: Vec<Layer>,
    /// Per mesh, per vertex: the FAPU-normalised position.
    pub norm: Vec<Vec<Vec3>>,
    /// Per mesh, per vertex: the position in the alignment space.
    pub uv: Vec<Vec<Vec2>>,
    /// Per mesh, per vertex: the region's FAPU distances per axis (model
    /// units) that motion is measured in there.
    pub units: Vec<Vec<Vec3>>,
    /// Per mesh, per vertex: which side of a line it is on.
    pub sides: Vec<Vec<Side>>,
    /// Feature points: world position.
    pub fp_world: BTreeMap<FeaturePoint, Vec3>,
    /// Feature points: position in the alignment space.
    pub fp_uv: BTreeMap<FeaturePoint, Vec2>,
    /// The lip and eyelid lines in this face's alignment space.
    pub lines: Vec<Line>,
    /// The FAPU of the face.
    pub fapu: Fapu,
    origin: Vec3,
    global: Vec3,
    pub(crate) cylinder: f32,
    /// The factor on the angle that makes the mouth span [`MOUTH_ANGLE`]
    /// about an axis placed farther back than the mouth alone would put it.
    pub(crate) angle_scale: f32,
    region: Vec<(Vec3, Vec3)>,
}

/// The world matrix of every transform (VRML `T C R S -C`, parents first).
pub fn transform_worlds(model: &FaceModel) -> Vec<Mat4> {
    let mut out: Vec<Mat4> = Vec::with_capacity(model.transforms.len());
    for t in &model.transforms {
        let [x, y, z, a] = t.rotation;
        let axis = Vec3::new(x, y, z);
        let rot = if axis.length_squared() > 0.0 && a.is_finite() {
            Quat::from_axis_angle(axis.normalize(), a)
        } else {
            Quat::IDENTITY
        };
        let local = Mat4::from_translation(t.translation + t.center)
            * Mat4::from_quat(rot)
            * Mat4::from_scale(t.scale)
            * Mat4::from_translation(-t.center);
        let parent = t
            .parent
            .and_then(|p| out.get(p).copied())
            .unwrap_or(Mat4::IDENTITY);
        out.push(parent * local);
    }
    out
}

/// The layer of each mesh: by the roles of the transforms it hangs under,
/// then by its name.
pub fn mesh_layers(model: &FaceModel) -> Vec<Layer> {
    model
        .meshes
        .iter()
        .map(|mesh| {
            let mut t = mesh.parent;
            let mut guard = 0;
            while let Some(i) = t {
                let Some(tr) = model.transforms.get(i) else {
                    break;
                };
                match tr.role {
                    TransformRole::LeftEye | TransformRole::RightEye => return Layer::Eyes,
                    TransformRole::UpperTeeth => return Layer::UpperMouth,
                    TransformRole::LowerTeeth | TransformRole::Tongue | TransformRole::Jaw => {
                        return Layer::LowerMouth;
                    }
                    _ => {}
                }
                t = tr.parent;
                guard += 1;
                if guard > model.transforms.len() {
                    break;
                }
            }
            let name = mesh.name.to_ascii_lowercase();
            let has = |w: &str| name.contains(w);
            if (has("eye") || has("iris") || has("pupil") || has("cornea"))
                && !(has("lid") || has("lash") || has("brow"))
            {
                Layer::Eyes
            } else if has("tongue") || ((has("teeth") || has("tooth")) && has("low")) {
                Layer::LowerMouth
            } else if has("teeth")
                || has("tooth")
                || has("mouth")
                || has("cavity")
                || has("throat")
                || has("palate")
            {
                if has("low") {
                    Layer::LowerMouth
                } else {
                    Layer::UpperMouth
                }
            } else {
                Layer::Skin
            }
        })
        .collect()
}

/// The per-axis FAPU distances that govern the region of feature point
/// `fp`: horizontal, vertical, and depth (which the standard leaves open;
/// the horizontal unit scaled by the face's depth over its eye separation).
fn region_unit(fp: FeaturePoint, f: &Fapu, depth0: f32) -> Vec3 {
    let (ux, uy) = match fp.group {
        2 | 6 | 8 => (f.mw0, f.mns0),
        3 => (f.es0, f.irisd0),
        // Horizontal motion in a horizontal unit everywhere, so that a face
        // stretched sideways gets its motion stretched alike.
        _ => (f.es0, f.ens0),
    };
    Vec3::new(ux, uy, ux * depth0 / f.es0)
}

impl Prepared {
    /// Prepares `model` (`which` names it in errors).
    pub fn new(model: &FaceModel, which: Which) -> Result<Prepared, CloneError> {
        let worlds = transform_worlds(model);
        let world: Vec<Mat4> = model
            .meshes
            .iter()
            .map(|m| {
                m.parent
                    .and_then(|p| worlds.get(p).copied())
                    .unwrap_or(Mat4::IDENTITY)
            })
            .collect();
        let to_local = world
            .iter()
            .map(|w| {
                let l = Mat3::from_mat4(*w);
                if l.determinant().abs() > 1e-12 {
                    l.inverse()
                } else {
                    Mat3::IDENTITY
                }
            })
            .collect();
        let positions: Vec<Vec<Vec3>> = model
            .meshes
            .iter()
            .zip(&world)
            .map(|(m, w)| m.positions.iter().map(|p| w.transform_point3(*p)).collect())
            .collect();
        // Feature points, in world coordinates.
        let mut fp_world = BTreeMap::new();
        for (&fp, binding) in &model.fdp.points {
            let p = match *binding {
                FeaturePointBinding::Position(p) => p,
                FeaturePointBinding::Vertex { mesh, vertex } => *positions
                    .get(mesh)
                    .and_then(|m| m.get(vertex as usize))
                    .ok_or(CloneError::BadBinding {
                        which,
                        point: fp,
                        mesh,
                        vertex,
                    })?,
            };
            if p.is_finite() {
                fp_world.insert(fp, p);
            }
        }
        let missing = missing_points(&fp_world);
        if !missing.is_empty() {
            return Err(CloneError::MissingFeaturePoints {
                which,
                name: model.name.clone(),
                missing,
            });
        }
        let fapu = match model.fapu_override {
            Some(f) => f,
            None => {
                // Measured on the world positions, like the points themselves.
                let mut fdp = fat::Fdp::default();
                for (&fp, &p) in &fp_world {
                    fdp.points.insert(fp, FeaturePointBinding::Position(p));
                }
                fat::Fapu::from_fdp(&fdp, &[]).map_err(|e| CloneError::Fapu { which, source: e })?
            }
        };
        fapu.validate()
            .map_err(|e| CloneError::Fapu { which, source: e })?;
        let at = |g, i| fp_world[&FeaturePoint::new(g, i)];
        let nose = at(9, 3);
        let pupils = (at(3, 5) + at(3, 6)) * 0.5;
        let corners = (at(8, 3), at(8, 4));
        let depth0 = nose.z - pupils.z;
        if !(depth0.is_finite() && depth0 > 0.02 * fapu.es0) {
            return Err(CloneError::Degenerate {
                which,
                what: format!(
                    "the nose tip (9.3) is not in front of the pupils (3.5, 3.6): depth {depth0}; is the face looking along +z?"
                ),
            });
        }
        let global = Vec3::new(fapu.es0, fapu.ens0 + fapu.mns0, 2.0 * depth0);
        let mut prepared = Prepared {
            world,
            to_local,
            layers: mesh_layers(model),
            norm: Vec::new(),
            uv: Vec::new(),
            units: Vec::new(),
            sides: Vec::new(),
            fp_world,
            fp_uv: BTreeMap::new(),
            lines: Vec::new(),
            fapu,
            origin: nose,
            global,
            cylinder: 1.0,
            angle_scale: 1.0,
            region: Vec::new(),
        };
        prepared.region = prepared
            .fp_world
            .iter()
            .map(|(&fp, &p)| (prepared.normalise(p), region_unit(fp, &fapu, depth0)))
            .collect();
        // The cylinder's axis: behind the nose tip, so far that the mouth
        // corners span MOUTH_ANGLE.
        let (l, r) = (prepared.normalise(corners.0), prepared.normalise(corners.1));
        let width = |c: f32| l.x.atan2(l.z + c) - r.x.atan2(r.z + c);
        let (mut lo, mut hi) = ((-l.z).max(-r.z).max(0.0) + 1e-3, 1e3f32);
        if width(hi) >= MOUTH_ANGLE {
            lo = hi;
        }
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if width(mid) > MOUTH_ANGLE {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mouth_axis = 0.5 * (lo + hi);
        prepared.norm = positions
            .iter()
            .map(|m| m.iter().map(|p| prepared.normalise(*p)).collect())
            .collect();
        // The axis that makes the mouth span MOUTH_ANGLE can lie in front of
        // the chin's underside and the neck (the demo face's by 0.5 units):
        // those then project past the back of the cylinder, where the angle
        // wraps from +pi to -pi, onto the back of the head, and neighbours
        // either side of the midline land half a turn apart (the jaw-line
        // crease and the torn chins of the cloning grid). The axis goes
        // behind the front profile of the lower face and the neck instead,
        // and the angle is scaled so that the mouth still spans MOUTH_ANGLE.
        let profile = prepared.front_profile_depth();
        let axis = mouth_axis.max(PROFILE_MARGIN * profile);
        let span = width(axis);
        prepared.cylinder = axis;
        prepared.angle_scale = if span > 1e-6 { MOUTH_ANGLE / span } else { 1.0 };
        prepared.uv = prepared
            .norm
            .iter()
            .map(|m| m.iter().map(|n| prepared.project(*n)).collect())
            .collect();
        prepared.units = prepared
            .norm
            .iter()
            .map(|m| m.iter().map(|n| prepared.unit_at_norm(*n)).collect())
            .collect();
        prepared.fp_uv = prepared
            .fp_world
            .iter()
            .map(|(&fp, &p)| (fp, prepared.project(prepared.normalise(p))))
            .collect();
        prepared.lines = prepared.own_lines();
        prepared.sides = (0..model.meshes.len())
            .map(|m| prepared.sides_of(model, m, &prepared.uv[m]))
            .collect();
        Ok(prepared)
    }

    /// A world position in the normalised facial space.
    pub fn normalise(&self, p: Vec3) -> Vec3 {
        (p - self.origin) / self.global
    }

    /// A normalised position in the alignment space: the angle about the
    /// vertical axis (0 at the nose tip) and the height.
    pub fn project(&self, n: Vec3) -> Vec2 {
        Vec2::new(self.angle_scale * n.x.atan2(n.z + self.cylinder), n.y)
    }

    /// Whether a point of the alignment space lies on the back half of the
    /// head (more than 3/4 of a half turn from the nose tip), near the
    /// seam where the angle wraps.
    pub fn behind(&self, p: Vec2) -> bool {
        (p.x / self.angle_scale).abs() > 0.75 * std::f32::consts::PI
    }

    /// How far behind the nose tip (normalised depth) the front of the
    /// skin's midline profile lies under the chin: the median, over heights
    /// from the lowest chin point down one normalised height (the chin's
    /// underside and the front of the neck), of the front-most midline
    /// vertex at that height. The median, because a height where the mesh
    /// has no vertex near the midline in front (a coarse mesh) sees only the
    /// back of the neck. 0 when the skin has no vertex there.
    fn front_profile_depth(&self) -> f32 {
        let chin = [(2, 1), (2, 10), (8, 2), (2, 3), (2, 2)]
            .iter()
            .filter_map(|&(g, i)| self.fp_world.get(&FeaturePoint::new(g, i)))
            .map(|p| self.normalise(*p).y)
            .fold(0.0f32, f32::min);
        let (bottom, top) = (chin - 1.0, chin);
        const BUCKETS: usize = 20;
        let mut front = [f32::NEG_INFINITY; BUCKETS];
        for (m, norms) in self.norm.iter().enumerate() {
            if self.layers[m] != Layer::Skin {
                continue;
            }
            for n in norms {
                if !(n.is_finite() && n.x.abs() < PROFILE_HALF_WIDTH && n.y >= bottom && n.y <= top)
                {
                    continue;
                }
                let k = (((n.y - bottom) / (top - bottom)) * BUCKETS as f32) as usize;
                let k = k.min(BUCKETS - 1);
                front[k] = front[k].max(n.z);
            }
        }
        let mut depths: Vec<f32> = front.iter().filter(|z| z.is_finite()).map(|z| -z).collect();
        if depths.is_empty() {
            return 0.0;
        }
        depths.sort_by(f32::total_cmp);
        depths[depths.len() / 2].max(0.0)
    }

    /// The region FAPU distances at a normalised position: the units of
    /// every feature point, weighted by the inverse fourth power of the
    /// distance. The weights are local (the nearest points govern) and,
    /// unlike a blend of the k nearest, change smoothly everywhere: a
    /// unit that jumps where the set of nearest points changes tears the
    /// cloned motion apart along that border (the y unit of the eyes,
    /// IRISD0, is a third of the brows' ENS0).
    pub fn unit_at_norm(&self, n: Vec3) -> Vec3 {
        let (mut sum, mut w) = (Vec3::ZERO, 0.0f32);
        for (q, unit) in &self.region {
            let d = (*q - n).length_squared();
            if d.is_finite() {
                let k = 1.0 / (d + 1e-4).powi(2);
                sum += *unit * k;
                w += k;
            }
        }
        if w > 0.0 && sum.is_finite() {
            sum / w
        } else {
            Vec3::ONE
        }
    }

    /// The region FAPU distances at a world position.
    pub fn unit_at(&self, p: Vec3) -> Vec3 {
        self.unit_at_norm(self.normalise(p))
    }

    fn uv_of(&self, g: u8, i: u8) -> Option<Vec2> {
        self.fp_uv.get(&FeaturePoint::new(g, i)).copied()
    }

    fn mid(&self, a: (u8, u8), b: (u8, u8)) -> Option<Vec2> {
        match (self.uv_of(a.0, a.1), self.uv_of(b.0, b.1)) {
            (Some(p), Some(q)) => Some((p + q) * 0.5),
            (Some(p), None) | (None, Some(p)) => Some(p),
            _ => None,
        }
    }

    /// The lip contact line and the eyelid openings from this face's own
    /// feature points.
    fn own_lines(&self) -> Vec<Line> {
        let mut lines = Vec::new();
        let corner = |inner: (u8, u8), outer: (u8, u8)| {
            self.uv_of(inner.0, inner.1)
                .or_else(|| self.uv_of(outer.0, outer.1))
        };
        let mut lips: Vec<Vec2> = [
            corner((2, 4), (8, 3)),
            self.mid((2, 6), (2, 8)),
            self.mid((2, 2), (2, 3)),
            self.mid((2, 7), (2, 9)),
            corner((2, 5), (8, 4)),
        ]
        .into_iter()
        .flatten()
        .collect();
        let mouth_height = match (self.uv_of(8, 1), self.uv_of(8, 2)) {
            (Some(a), Some(b)) => (a.y - b.y).abs(),
            _ => 0.0,
        }
        .max(0.15 * self.fapu.mns0 / self.global.y);
        if lips.len() >= 2 {
            lips.sort_by(|a, b| a.x.total_cmp(&b.x));
            lines.push(Line {
                id: 0,
                points: lips,
                band: mouth_height,
            });
        }
        for (id, outer, upper, lower, inner) in [
            (1u8, (3, 7), (3, 1), (3, 3), (3, 11)),
            (2u8, (3, 12), (3, 2), (3, 4), (3, 8)),
        ] {
            let (Some(o), Some(i), Some(m)) = (
                self.uv_of(outer.0, outer.1),
                self.uv_of(inner.0, inner.1),
                self.mid(upper, lower),
            ) else {
                continue;
            };
            let mut pts = vec![o, m, i];
            pts.sort_by(|a, b| a.x.total_cmp(&b.x));
            let opening = match (self.uv_of(upper.0, upper.1), self.uv_of(lower.0, lower.1)) {
                (Some(a), Some(b)) => (a.y - b.y).abs(),
                _ => 0.0,
            };
            lines.push(Line {
                id,
                points: pts,
                band: (opening * 1.5).max(0.25 * (o.x - i.x).abs()),
            });
        }
        lines
    }

    /// Which side of the lines each vertex of mesh `m` is on: by where it
    /// is, and for a vertex on a line, by where its triangles are.
    fn sides_of(&self, model: &FaceModel, m: usize, uv: &[Vec2]) -> Vec<Side> {
        if self.layers[m] != Layer::Skin {
            return vec![None; uv.len()];
        }
        side_by_topology(&self.lines, uv, &model.meshes[m].triangles)
    }
}

/// Sides of `uv` points relative to `lines`; a point on a line takes the
/// side where its triangles lie.
pub fn side_by_topology(lines: &[Line], uv: &[Vec2], triangles: &[[u32; 3]]) -> Vec<Side> {
    let mut sides: Vec<Side> = vec![None; uv.len()];
    let mut pending: Vec<Option<(u8, f32)>> = vec![None; uv.len()];
    for (v, q) in uv.iter().enumerate() {
        for line in lines {
            if line.covers(*q) {
                let d = q.y - line.v_at(q.x);
                if d.abs() > 1e-5 * line.band.max(1e-3) {
                    sides[v] = Some((line.id, if d > 0.0 { 1 } else { -1 }));
                } else {
                    pending[v] = Some((line.id, 0.0));
                }
                break;
            }
        }
    }
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize);
        if a.max(b).max(c) >= uv.len() {
            continue;
        }
        let centre = (uv[a] + uv[b] + uv[c]) / 3.0;
        for v in [a, b, c] {
            if let Some((id, sum)) = pending[v]
                && let Some(line) = lines.iter().find(|l| l.id == id)
            {
                pending[v] = Some((id, sum + (centre.y - line.v_at(centre.x))));
            }
        }
    }
    for (v, p) in pending.iter().enumerate() {
        if let Some((id, sum)) = *p {
            sides[v] = Some((
                id,
                if sum > 0.0 {
                    1
                } else if sum < 0.0 {
                    -1
                } else {
                    0
                },
            ));
        }
    }
    sides
}

/// The required feature points a face lacks (an IRISD pair counts when
/// either eye has both lids).
pub fn missing_points(points: &BTreeMap<FeaturePoint, Vec3>) -> Vec<FeaturePoint> {
    let has = |g, i| points.contains_key(&FeaturePoint::new(g, i));
    let mut missing: Vec<FeaturePoint> = REQUIRED
        .iter()
        .filter(|(g, i)| !has(*g, *i))
        .map(|&(g, i)| FeaturePoint::new(g, i))
        .collect();
    if !((has(3, 1) && has(3, 3)) || (has(3, 2) && has(3, 4))) {
        for (g, i) in [(3, 1), (3, 3)] {
            if !has(g, i) {
                missing.push(FeaturePoint::new(g, i));
            }
        }
    }
    missing.sort();
    missing
}
