//! FAPU: the units FAP values count in, measured on the neutral face.
//!
//! Each distance unit is a neutral-face distance divided by 1024; the angle
//! unit AU is 1e-5 rad (`reference/mpeg4-fba.md` §2.1). The distances are
//! measured between feature points:
//!
//! | unit | distance | fallback when a left point is missing |
//! |---|---|---|
//! | IRISD0 | 3.1.y − 3.3.y | 3.2.y − 3.4.y |
//! | ES0 | 3.5.x − 3.6.x | — |
//! | ENS0 | 3.5.y − 9.15.y | 3.6.y − 9.15.y |
//! | MNS0 | 9.15.y − 2.2.y | — |
//! | MW0 | 8.3.x − 8.4.x | — |
//!
//! We follow the standard's definitions with the left eye; the reference
//! lists variants (M4FDP measures ENS0 from 3.11, CANDIDE-3 from the mean of
//! the pupils), which importers that need them pass through
//! [`FaceModel::fapu_override`].

use glam::Vec3;
use thiserror::Error;

use crate::fap::{AU_RADIANS, FapuKind};
use crate::model::{FaceModel, Fapu, Fdp, FeaturePoint, FeaturePointBinding, Mesh};

/// Why FAPU could not be measured on a face.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum FapuError {
    /// The FDP lacks a feature point that a FAPU distance is measured from.
    #[error("FAPU {unit}0 needs feature point {point}, which the FDP does not have")]
    MissingFeaturePoint {
        /// The unit's name without its trailing 0 (`IRISD`, `ES`, ...).
        unit: &'static str,
        /// The missing feature point.
        point: FeaturePoint,
    },
    /// An FDP feature point is bound to a vertex that is not in the model.
    #[error(
        "feature point {point} is bound to vertex {vertex} of mesh {mesh}, which does not exist"
    )]
    BadBinding {
        /// The feature point.
        point: FeaturePoint,
        /// The mesh index it is bound to.
        mesh: usize,
        /// The vertex index it is bound to.
        vertex: u32,
    },
    /// A FAPU distance is zero, negative or not finite: the face is not in
    /// the standard's orientation, or its feature points are misplaced.
    #[error(
        "FAPU {unit}0 measures {value}, but must be a positive finite distance (is +x the face's left and +y up?)"
    )]
    NotPositive {
        /// The unit's name without its trailing 0.
        unit: &'static str,
        /// The distance measured, in model units.
        value: f32,
    },
}

impl Fapu {
    /// The size of one `kind` unit in model units (radians for AU).
    pub fn unit(&self, kind: FapuKind) -> f32 {
        match kind {
            FapuKind::IRISD => self.irisd0 / 1024.0,
            FapuKind::ES => self.es0 / 1024.0,
            FapuKind::ENS => self.ens0 / 1024.0,
            FapuKind::MNS => self.mns0 / 1024.0,
            FapuKind::MW => self.mw0 / 1024.0,
            FapuKind::AU => AU_RADIANS,
        }
    }

    /// The neutral distance (`IRISD0` ...) of a distance unit; `None` for AU.
    pub fn distance(&self, kind: FapuKind) -> Option<f32> {
        match kind {
            FapuKind::IRISD => Some(self.irisd0),
            FapuKind::ES => Some(self.es0),
            FapuKind::ENS => Some(self.ens0),
            FapuKind::MNS => Some(self.mns0),
            FapuKind::MW => Some(self.mw0),
            FapuKind::AU => None,
        }
    }

    /// These FAPU with every distance multiplied by `factor`.
    pub fn scaled(&self, factor: f32) -> Fapu {
        Fapu {
            irisd0: self.irisd0 * factor,
            es0: self.es0 * factor,
            ens0: self.ens0 * factor,
            mns0: self.mns0 * factor,
            mw0: self.mw0 * factor,
        }
    }

    /// Checks that every distance is positive and finite.
    pub fn validate(&self) -> Result<(), FapuError> {
        for kind in FapuKind::ALL {
            if let Some(value) = self.distance(kind)
                && !(value.is_finite() && value > 0.0)
            {
                return Err(FapuError::NotPositive {
                    unit: kind.name(),
                    value,
                });
            }
        }
        Ok(())
    }

    /// Measures FAPU on the neutral face whose feature points are `fdp`,
    /// bound to vertices of `meshes`.
    pub fn from_fdp(fdp: &Fdp, meshes: &[Mesh]) -> Result<Fapu, FapuError> {
        let at = |unit: &'static str, (g, i): (u8, u8)| -> Result<Vec3, FapuError> {
            let point = FeaturePoint::new(g, i);
            match fdp.position(point, meshes) {
                Some(Ok(p)) => Ok(p),
                Some(Err(e)) => Err(e),
                None => Err(FapuError::MissingFeaturePoint { unit, point }),
            }
        };
        let pair = |unit: &'static str, [a, b]: [(u8, u8); 2]| {
            Ok::<_, FapuError>((at(unit, a)?, at(unit, b)?))
        };
        // The standard's left-eye points first, the mirrored right eye when a
        // left point is missing; if both are missing, name the left one.
        let either = |unit: &'static str, left: [(u8, u8); 2], right: [(u8, u8); 2]| match pair(
            unit, left,
        ) {
            Err(missing @ FapuError::MissingFeaturePoint { .. }) => {
                pair(unit, right).map_err(|e| match e {
                    FapuError::MissingFeaturePoint { .. } => missing,
                    other => other,
                })
            }
            other => other,
        };
        let (a, b) = either("IRISD", [(3, 1), (3, 3)], [(3, 2), (3, 4)])?;
        let irisd0 = a.y - b.y;
        let es0 = at("ES", (3, 5))?.x - at("ES", (3, 6))?.x;
        let (a, b) = either("ENS", [(3, 5), (9, 15)], [(3, 6), (9, 15)])?;
        let ens0 = a.y - b.y;
        let mns0 = at("MNS", (9, 15))?.y - at("MNS", (2, 2))?.y;
        let mw0 = at("MW", (8, 3))?.x - at("MW", (8, 4))?.x;
        let fapu = Fapu {
            irisd0,
            es0,
            ens0,
            mns0,
            mw0,
        };
        fapu.validate()?;
        Ok(fapu)
    }
}

impl Fdp {
    /// Where feature point `point` is on the neutral face: `None` if the FDP
    /// does not have it, an error if it is bound to a vertex that does not exist.
    pub fn position(
        &self,
        point: FeaturePoint,
        meshes: &[Mesh],
    ) -> Option<Result<Vec3, FapuError>> {
        let binding = self.points.get(&point)?;
        Some(match *binding {
            FeaturePointBinding::Position(p) => Ok(p),
            FeaturePointBinding::Vertex { mesh, vertex } => meshes
                .get(mesh)
                .and_then(|m| m.positions.get(vertex as usize))
                .copied()
                .ok_or(FapuError::BadBinding {
                    point,
                    mesh,
                    vertex,
                }),
        })
    }
}

impl FaceModel {
    /// The FAPU of this face: [`FaceModel::fapu_override`] when set,
    /// otherwise measured on the FDP.
    pub fn fapu(&self) -> Result<Fapu, FapuError> {
        match self.fapu_override {
            Some(f) => {
                f.validate()?;
                Ok(f)
            }
            None => Fapu::from_fdp(&self.fdp, &self.meshes),
        }
    }

    /// Where feature point `point` is on the neutral face (see [`Fdp::position`]).
    pub fn feature_point_position(&self, point: FeaturePoint) -> Option<Result<Vec3, FapuError>> {
        self.fdp.position(point, &self.meshes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face() -> FaceModel {
        let mut m = FaceModel::default();
        let pts = [
            ((3, 1), Vec3::new(0.3, 1.1, 0.0)),
            ((3, 3), Vec3::new(0.3, 0.9, 0.0)),
            ((3, 5), Vec3::new(0.3, 1.0, 0.1)),
            ((3, 6), Vec3::new(-0.3, 1.0, 0.1)),
            ((9, 15), Vec3::new(0.0, 0.5, 0.2)),
            ((2, 2), Vec3::new(0.0, 0.2, 0.2)),
            ((8, 3), Vec3::new(0.25, 0.15, 0.2)),
            ((8, 4), Vec3::new(-0.25, 0.15, 0.2)),
        ];
        m.meshes.push(Mesh {
            positions: pts.iter().map(|p| p.1).collect(),
            ..Mesh::default()
        });
        for (k, ((g, i), _)) in pts.iter().enumerate() {
            m.fdp.points.insert(
                FeaturePoint::new(*g, *i),
                FeaturePointBinding::Vertex {
                    mesh: 0,
                    vertex: k as u32,
                },
            );
        }
        m
    }

    #[test]
    fn measured_from_feature_points() {
        let f = face().fapu().unwrap();
        let close = |a: f32, b: f32| (a - b).abs() < 1e-6;
        assert!(close(f.irisd0, 0.2) && close(f.es0, 0.6) && close(f.ens0, 0.5));
        assert!(close(f.mns0, 0.3) && close(f.mw0, 0.5));
        assert!(close(f.unit(FapuKind::MW), 0.5 / 1024.0));
        assert_eq!(f.unit(FapuKind::AU), 1e-5);
    }

    #[test]
    fn override_wins_and_missing_points_are_named() {
        let mut m = face();
        let o = Fapu {
            irisd0: 1.0,
            es0: 2.0,
            ens0: 3.0,
            mns0: 4.0,
            mw0: 5.0,
        };
        m.fapu_override = Some(o);
        assert_eq!(m.fapu().unwrap(), o);
        m.fapu_override = None;
        m.fdp.points.remove(&FeaturePoint::new(8, 3));
        assert_eq!(
            m.fapu().unwrap_err(),
            FapuError::MissingFeaturePoint {
                unit: "MW",
                point: FeaturePoint::new(8, 3)
            }
        );
    }

    #[test]
    fn right_eye_fallback_and_mirrored_face_rejected() {
        let mut m = face();
        let b3 = m.fdp.points.remove(&FeaturePoint::new(3, 1)).unwrap();
        m.fdp.points.insert(FeaturePoint::new(3, 2), b3);
        m.fdp.points.insert(
            FeaturePoint::new(3, 4),
            m.fdp.points[&FeaturePoint::new(3, 3)],
        );
        assert!((m.fapu().unwrap().irisd0 - 0.2).abs() < 1e-6);
        let mut m = face();
        m.meshes[0].positions.iter_mut().for_each(|p| p.x = -p.x);
        assert!(matches!(
            m.fapu(),
            Err(FapuError::NotPositive { unit: "ES", .. })
        ));
    }
}
