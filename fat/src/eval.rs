//! Evaluating Facial Animation Tables: the displacement a table gives a
//! vertex, and the rotation, translation and scale it gives a transform, at a
//! value `v` of the table's variable (FAP value in FAPU counts, or viseme /
//! expression weight).
//!
//! Tables store values *at* the interval borders ([`MeshTable`]). Between two
//! borders the value is linear; below the first and above the last border it
//! goes on with the slope of the first and last interval. At a border the
//! result is exactly the stored value (the interpolation is written
//! `(1 - t) * a + t * b`, exact at `t = 0` and `t = 1`), so evaluation is
//! continuous and zero at 0 for a valid table.
//!
//! Rotations interpolate the *rotation vector* (axis × angle) linearly. For
//! a table whose rotations share one axis, which is every FAP of the
//! standard, that makes the angle piecewise linear in `v` about the fixed
//! axis, the BIFS `FaceDefTransform` meaning; for tables whose axis changes
//! between borders it is a smooth, continuous path that is still exact at
//! every border.
//!
//! The BIFS `FaceDefMesh` stores the same curve as a *slope form*: per
//! interval and vertex a displacement per FAPU, integrated from 0
//! (`mpeg4-fba.md` §6). [`MeshTable::from_slopes`] and [`MeshTable::to_slopes`]
//! convert.

use glam::Vec3;
use thiserror::Error;

use crate::model::{MeshTable, TransformTable};

/// Where a value falls among a table's borders: the result is
/// `(1 - t) * value[lo] + t * value[lo + 1]`. `t` is outside 0..=1 below the
/// first or above the last border.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Index of the border the interval starts at.
    pub lo: usize,
    /// Index of the border it ends at: `lo + 1` (or 0 with fewer than two
    /// borders).
    pub hi: usize,
    /// Position of the value in the interval: 0 at border `lo`, 1 at `hi`.
    pub t: f32,
}

impl Segment {
    /// Locates `v` among `borders` (strictly increasing, non-empty). With a
    /// single border every `v` maps to it.
    pub fn locate(borders: &[f32], v: f32) -> Segment {
        if borders.len() < 2 {
            return Segment {
                lo: 0,
                hi: 0,
                t: 0.0,
            };
        }
        let last = borders.len() - 2;
        // Largest k with borders[k] <= v, kept inside the intervals so the
        // outer intervals extend outwards; a v exactly on a border gets t = 0
        // (or t = 1 on the last border).
        let lo = borders
            .partition_point(|&b| b <= v)
            .saturating_sub(1)
            .min(last);
        let (a, b) = (borders[lo], borders[lo + 1]);
        Segment {
            lo,
            hi: lo + 1,
            t: (v - a) / (b - a),
        }
    }

    #[inline]
    fn mix(self, a: Vec3, b: Vec3) -> Vec3 {
        a * (1.0 - self.t) + b * self.t
    }
}

impl MeshTable {
    /// The displacements stored at border `k`, one per entry of `vertices`.
    pub fn at_border(&self, k: usize) -> &[Vec3] {
        let n = self.vertices.len();
        &self.displacements[k * n..(k + 1) * n]
    }

    /// The segment of the curve `v` falls in.
    pub fn segment(&self, v: f32) -> Segment {
        Segment::locate(&self.borders, v)
    }

    /// The displacement of `vertices[entry]` at `v`.
    ///
    /// # Panics
    /// If `entry` is not below `vertices.len()` or the table's lengths are
    /// inconsistent (which [`crate::FaceModel::validate`] rules out).
    pub fn displacement_at(&self, entry: usize, v: f32) -> Vec3 {
        let s = self.segment(v);
        let n = self.vertices.len();
        s.mix(
            self.displacements[s.lo * n + entry],
            self.displacements[s.hi * n + entry],
        )
    }

    /// The displacement of every moved vertex at `v`, paired with its index.
    pub fn displacements_at(&self, v: f32) -> impl Iterator<Item = (u32, Vec3)> + '_ {
        let s = self.segment(v);
        let (a, b) = (self.at_border(s.lo), self.at_border(s.hi));
        self.vertices
            .iter()
            .zip(a.iter().zip(b))
            .map(move |(&i, (&a, &b))| (i, s.mix(a, b)))
    }

    /// Writes the displacement of each entry of `vertices` at `v` into `out`.
    ///
    /// # Panics
    /// If `out.len() != vertices.len()`.
    pub fn eval_into(&self, v: f32, out: &mut [Vec3]) {
        assert_eq!(out.len(), self.vertices.len(), "output buffer length");
        let s = self.segment(v);
        for ((o, &a), &b) in out
            .iter_mut()
            .zip(self.at_border(s.lo))
            .zip(self.at_border(s.hi))
        {
            *o = s.mix(a, b);
        }
    }

    /// Adds `weight` times the displacement at `v` to the moved vertices of
    /// `positions` (the whole mesh's buffer). This is the player's inner loop:
    /// no allocation, one pass over the moved vertices.
    ///
    /// # Panics
    /// If a vertex index is out of range of `positions` (ruled out by
    /// [`crate::FaceModel::validate`] when `positions` is the table's mesh).
    pub fn accumulate(&self, v: f32, weight: f32, positions: &mut [Vec3]) {
        if weight == 0.0 {
            return;
        }
        let s = self.segment(v);
        let (wa, wb) = ((1.0 - s.t) * weight, s.t * weight);
        let (a, b) = (self.at_border(s.lo), self.at_border(s.hi));
        for ((&i, &a), &b) in self.vertices.iter().zip(a).zip(b) {
            positions[i as usize] += a * wa + b * wb;
        }
    }

    /// Builds a table from the BIFS `FaceDefMesh` slope form: `borders` (which
    /// contain 0), and `slopes` vertex-major, `borders.len() - 1` per vertex,
    /// each the displacement per FAPU count over one interval. `unit` is the
    /// size of one FAPU count in model units (the FAP's [`crate::Fapu::unit`]).
    pub fn from_slopes(
        mesh: usize,
        borders: Vec<f32>,
        vertices: Vec<u32>,
        slopes: &[Vec3],
        unit: f32,
    ) -> Result<MeshTable, SlopeError> {
        let zero = slope_form_zero(&borders)?;
        let intervals = borders.len() - 1;
        if slopes.len() != vertices.len() * intervals {
            return Err(SlopeError::Count {
                vertices: vertices.len(),
                intervals,
                found: slopes.len(),
            });
        }
        let n = vertices.len();
        let mut displacements = vec![Vec3::ZERO; borders.len() * n];
        for m in 0..n {
            let d = &slopes[m * intervals..(m + 1) * intervals];
            for k in zero..intervals {
                let prev = displacements[k * n + m];
                displacements[(k + 1) * n + m] =
                    prev + d[k] * ((borders[k + 1] - borders[k]) * unit);
            }
            for k in (0..zero).rev() {
                let next = displacements[(k + 1) * n + m];
                displacements[k * n + m] = next - d[k] * ((borders[k + 1] - borders[k]) * unit);
            }
        }
        Ok(MeshTable {
            mesh,
            borders,
            vertices,
            displacements,
        })
    }

    /// The BIFS slope form of this table, vertex-major (see
    /// [`MeshTable::from_slopes`]).
    pub fn to_slopes(&self, unit: f32) -> Vec<Vec3> {
        let n = self.vertices.len();
        let intervals = self.borders.len().saturating_sub(1);
        let mut out = Vec::with_capacity(n * intervals);
        for m in 0..n {
            for k in 0..intervals {
                let width = (self.borders[k + 1] - self.borders[k]) * unit;
                out.push(
                    (self.displacements[(k + 1) * n + m] - self.displacements[k * n + m]) / width,
                );
            }
        }
        out
    }
}

/// Why a slope-form table cannot be converted.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SlopeError {
    /// Fewer than two `intervalBorders` (the count): no interval.
    #[error("intervalBorders has {0} entries; it needs at least 2")]
    TooFewBorders(usize),
    /// The `intervalBorders` entry at this index is not above the one
    /// before it.
    #[error("intervalBorders must be strictly increasing (entry {0})")]
    NotIncreasing(usize),
    /// The `intervalBorders` entry at this index is NaN or infinite.
    #[error("intervalBorders entry {0} is not finite")]
    NotFinite(usize),
    /// No border is 0, the neutral value where the displacement is zero.
    #[error("intervalBorders must contain 0")]
    NoZeroBorder,
    /// The slopes are not one per vertex and interval.
    #[error(
        "displacements has {found} entries; {vertices} vertices × {intervals} intervals expected"
    )]
    Count {
        /// Vertices the table moves.
        vertices: usize,
        /// Intervals between its borders.
        intervals: usize,
        /// Slopes given.
        found: usize,
    },
}

fn slope_form_zero(borders: &[f32]) -> Result<usize, SlopeError> {
    if borders.len() < 2 {
        return Err(SlopeError::TooFewBorders(borders.len()));
    }
    if let Some(k) = borders.iter().position(|b| !b.is_finite()) {
        return Err(SlopeError::NotFinite(k));
    }
    if let Some(k) = borders.windows(2).position(|w| w[0] >= w[1]) {
        return Err(SlopeError::NotIncreasing(k + 1));
    }
    borders
        .iter()
        .position(|&b| b == 0.0)
        .ok_or(SlopeError::NoZeroBorder)
}

/// What a [`TransformTable`] gives its transform at one value: each field is
/// `None` when the table does not drive it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransformValue {
    /// Axis (x, y, z) and angle in radians, on top of the neutral rotation.
    pub rotation: Option<[f32; 4]>,
    /// Offset added to the neutral translation.
    pub translation: Option<Vec3>,
    /// Factors multiplying the neutral scale.
    pub scale: Option<Vec3>,
}

/// The rotation vector (axis × angle) of an axis-angle rotation; the axis need
/// not be normalised.
pub fn rotation_vector(r: [f32; 4]) -> Vec3 {
    let axis = Vec3::new(r[0], r[1], r[2]);
    let len = axis.length();
    if len == 0.0 || r[3] == 0.0 {
        Vec3::ZERO
    } else {
        axis * (r[3] / len)
    }
}

/// The axis-angle form of a rotation vector; the zero vector gives
/// `[0, 0, 1, 0]`, VRML's default rotation.
pub fn axis_angle(v: Vec3) -> [f32; 4] {
    let angle = v.length();
    if angle == 0.0 {
        [0.0, 0.0, 1.0, 0.0]
    } else {
        let a = v / angle;
        [a.x, a.y, a.z, angle]
    }
}

/// Which field of a Transform a BIFS `FaceDefTransform` drives (`fieldId`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TransformField {
    /// `fieldId` 1.
    Rotation,
    /// `fieldId` 2.
    Scale,
    /// `fieldId` 3.
    Translation,
}

impl TransformField {
    /// The BIFS `fieldId` for this field (1 rotation, 2 scale, 3 translation;
    /// marked ⚠ in `mpeg4-fba.md`, not read in the ISO text).
    pub fn field_id(self) -> i32 {
        match self {
            TransformField::Rotation => 1,
            TransformField::Scale => 2,
            TransformField::Translation => 3,
        }
    }

    /// The field a BIFS `fieldId` names (see [`TransformField::field_id`]);
    /// `None` for any other number.
    pub fn from_field_id(id: i32) -> Option<TransformField> {
        match id {
            1 => Some(TransformField::Rotation),
            2 => Some(TransformField::Scale),
            3 => Some(TransformField::Translation),
            _ => None,
        }
    }
}

impl TransformTable {
    /// The segment of the curve `v` falls in.
    pub fn segment(&self, v: f32) -> Segment {
        Segment::locate(&self.borders, v)
    }

    /// The rotation vector (axis × angle, radians) at `v`, or `None` when the
    /// table does not drive rotation. Linear in `v` between borders; players
    /// that add several tables up add these vectors.
    pub fn rotation_vector_at(&self, v: f32) -> Option<Vec3> {
        if self.rotations.is_empty() {
            return None;
        }
        let s = self.segment(v);
        Some(s.mix(
            rotation_vector(self.rotations[s.lo]),
            rotation_vector(self.rotations[s.hi]),
        ))
    }

    /// The rotation at `v` as axis and angle; exactly the stored value at a
    /// border.
    pub fn rotation_at(&self, v: f32) -> Option<[f32; 4]> {
        if self.rotations.is_empty() {
            return None;
        }
        let s = self.segment(v);
        Some(if s.t == 0.0 {
            self.rotations[s.lo]
        } else if s.t == 1.0 {
            self.rotations[s.hi]
        } else {
            axis_angle(s.mix(
                rotation_vector(self.rotations[s.lo]),
                rotation_vector(self.rotations[s.hi]),
            ))
        })
    }

    /// The translation offset at `v`.
    pub fn translation_at(&self, v: f32) -> Option<Vec3> {
        (!self.translations.is_empty()).then(|| {
            let s = self.segment(v);
            s.mix(self.translations[s.lo], self.translations[s.hi])
        })
    }

    /// The scale factors at `v`.
    pub fn scale_at(&self, v: f32) -> Option<Vec3> {
        (!self.scales.is_empty()).then(|| {
            let s = self.segment(v);
            s.mix(self.scales[s.lo], self.scales[s.hi])
        })
    }

    /// Everything the table gives its transform at `v`.
    pub fn eval(&self, v: f32) -> TransformValue {
        TransformValue {
            rotation: self.rotation_at(v),
            translation: self.translation_at(v),
            scale: self.scale_at(v),
        }
    }

    /// The table of a BIFS `FaceDefTransform`: the field's value grows
    /// linearly with the FAP value, reaching `rotationDef` (angle) or
    /// `translationDef` times `unit` per FAPU count, and `1 + (scaleDef - 1)`
    /// times `unit` for scale. The table has the borders 0 and 1, and its
    /// outward slopes carry it to every other value.
    pub fn from_bifs(
        transform: usize,
        field: TransformField,
        rotation_def: [f32; 4],
        scale_def: Vec3,
        translation_def: Vec3,
        unit: f32,
    ) -> TransformTable {
        let mut t = TransformTable {
            transform,
            borders: vec![0.0, 1.0],
            rotations: Vec::new(),
            translations: Vec::new(),
            scales: Vec::new(),
        };
        match field {
            TransformField::Rotation => {
                let [x, y, z, angle] = rotation_def;
                t.rotations = vec![[x, y, z, 0.0], [x, y, z, angle * unit]];
            }
            TransformField::Scale => {
                t.scales = vec![Vec3::ONE, Vec3::ONE + (scale_def - Vec3::ONE) * unit];
            }
            TransformField::Translation => {
                t.translations = vec![Vec3::ZERO, translation_def * unit];
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> MeshTable {
        // Two vertices, borders -10, 0, 10, 30.
        MeshTable {
            mesh: 0,
            borders: vec![-10.0, 0.0, 10.0, 30.0],
            vertices: vec![2, 5],
            displacements: vec![
                Vec3::new(0.0, -1.0, 0.0),
                Vec3::new(-2.0, 0.0, 0.0),
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.5, 0.0),
                Vec3::new(3.0, 0.0, 0.0),
            ],
        }
    }

    #[test]
    fn exact_at_borders_linear_between_extended_outside() {
        let t = table();
        for (k, &b) in t.borders.iter().enumerate() {
            assert_eq!(t.displacement_at(0, b), t.at_border(k)[0]);
            assert_eq!(t.displacement_at(1, b), t.at_border(k)[1]);
        }
        assert_eq!(t.displacement_at(0, 5.0), Vec3::new(0.0, 0.5, 0.0));
        assert_eq!(t.displacement_at(0, 20.0), Vec3::new(0.0, 1.25, 0.0));
        // Last slope 0.025/unit carries on past 30, first slope 0.1 below -10.
        assert!((t.displacement_at(0, 70.0).y - 2.5).abs() < 1e-6);
        assert!((t.displacement_at(0, -20.0).y + 2.0).abs() < 1e-6);
        assert_eq!(t.displacement_at(1, 0.0), Vec3::ZERO);
    }

    #[test]
    fn buffer_forms_agree() {
        let t = table();
        let mut out = [Vec3::ZERO; 2];
        t.eval_into(17.0, &mut out);
        let pairs: Vec<_> = t.displacements_at(17.0).collect();
        assert_eq!(pairs, vec![(2, out[0]), (5, out[1])]);
        let mut pos = vec![Vec3::ONE; 6];
        t.accumulate(17.0, 0.5, &mut pos);
        assert!((pos[2] - (Vec3::ONE + out[0] * 0.5)).length() < 1e-6);
        assert!((pos[5] - (Vec3::ONE + out[1] * 0.5)).length() < 1e-6);
        assert_eq!(pos[0], Vec3::ONE);
    }

    #[test]
    fn slope_form_round_trip() {
        let t = table();
        let unit = 0.5 / 1024.0;
        let slopes = t.to_slopes(unit);
        assert_eq!(slopes.len(), 6);
        let back = MeshTable::from_slopes(0, t.borders.clone(), t.vertices.clone(), &slopes, unit)
            .unwrap();
        for (a, b) in back.displacements.iter().zip(&t.displacements) {
            assert!((*a - *b).length() < 1e-5, "{a} vs {b}");
        }
        assert_eq!(
            MeshTable::from_slopes(0, vec![1.0, 2.0], vec![0], &[Vec3::X], 1.0),
            Err(SlopeError::NoZeroBorder)
        );
        assert_eq!(
            MeshTable::from_slopes(0, vec![0.0, 2.0], vec![0], &[Vec3::X, Vec3::Y], 1.0),
            Err(SlopeError::Count {
                vertices: 1,
                intervals: 1,
                found: 2
            })
        );
    }

    #[test]
    fn transform_tables() {
        let t = TransformTable::from_bifs(
            0,
            TransformField::Rotation,
            [1.0, 0.0, 0.0, 2.0],
            Vec3::ONE,
            Vec3::ZERO,
            1e-5,
        );
        let r = t.rotation_at(100_000.0).unwrap();
        assert!((r[3] - 2.0).abs() < 1e-5 && r[0] == 1.0);
        let r = t.rotation_vector_at(-50_000.0).unwrap();
        assert!((r - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5);
        assert_eq!(t.rotation_at(0.0), Some([1.0, 0.0, 0.0, 0.0]));
        assert_eq!(t.translation_at(3.0), None);
        let s = TransformTable::from_bifs(
            0,
            TransformField::Scale,
            [0.0, 0.0, 1.0, 0.0],
            Vec3::splat(2.0),
            Vec3::ZERO,
            0.5,
        );
        assert_eq!(s.scale_at(2.0), Some(Vec3::splat(2.0)));
        assert_eq!(s.scale_at(0.0), Some(Vec3::ONE));
    }

    #[test]
    fn single_border_is_flat() {
        let t = MeshTable {
            mesh: 0,
            borders: vec![0.0],
            vertices: vec![0],
            displacements: vec![Vec3::ZERO],
        };
        assert_eq!(t.displacement_at(0, 1e6), Vec3::ZERO);
    }
}
