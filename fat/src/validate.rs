//! Checking a [`FaceModel`]'s internal consistency: indices in range, table
//! borders strictly increasing and containing 0, zero displacement at 0,
//! lengths consistent. Importers and the file reader call it so the player can
//! index without checks.

use std::collections::HashSet;
use std::fmt;

use thiserror::Error;

use crate::fapu::FapuError;
use crate::model::{
    FaceModel, FatTarget, FeaturePoint, FeaturePointBinding, MeshTable, TransformTable,
};

/// Which table of a model an error is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableRef {
    /// Index into `FaceModel::fats`.
    pub fat: usize,
    /// The FAP, viseme or expression that FAT animates.
    pub target: FatTarget,
    /// Whether it is one of the FAT's mesh or transform tables.
    pub kind: TableKind,
    /// Index into the FAT's `meshes` or `transforms`.
    pub index: usize,
    /// The mesh's or transform's name, when the index is in range.
    pub target_name: Option<String>,
}

/// The two kinds of table a FAT holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableKind {
    /// A [`MeshTable`]: vertex displacements.
    Mesh,
    /// A [`TransformTable`]: rotation, translation, scale of a transform.
    Transform,
}

impl fmt::Display for TableRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FAT {} ({}), ", self.fat, self.target)?;
        let kind = match self.kind {
            TableKind::Mesh => "mesh",
            TableKind::Transform => "transform",
        };
        write!(f, "{kind} table {}", self.index)?;
        if let Some(n) = &self.target_name {
            write!(f, " (on `{n}`)")?;
        }
        Ok(())
    }
}

impl fmt::Display for FatTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FatTarget::LowLevel(n) => match crate::fap::info(n) {
                Some(i) => write!(f, "FAP {n} {}", i.name),
                None => write!(f, "FAP {n}"),
            },
            FatTarget::Viseme(n) => match crate::viseme::info(n as usize) {
                Some(i) => write!(f, "viseme {n} {}", i.name),
                None => write!(f, "viseme {n}"),
            },
            FatTarget::Expression(n) => match crate::expression::info(n as usize) {
                Some(i) => write!(f, "expression {n} {}", i.name),
                None => write!(f, "expression {n}"),
            },
        }
    }
}

/// What is wrong with one table.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum TableProblem {
    /// The table's mesh index is not a mesh of the model.
    #[error("its mesh index {0} is out of range")]
    NoSuchMesh(usize),
    /// The table's transform index is not a transform of the model.
    #[error("its transform index {0} is out of range")]
    NoSuchTransform(usize),
    /// The table has no interval borders.
    #[error("it has no interval borders")]
    NoBorders,
    /// A border is NaN or infinite.
    #[error("border {index} ({value}) is not finite")]
    BorderNotFinite {
        /// Index into the table's `borders`.
        index: usize,
        /// The border.
        value: f32,
    },
    /// The border at this index is not above the one before it.
    #[error("borders are not strictly increasing at entry {0}")]
    BordersNotIncreasing(usize),
    /// Two borders closer than [`MIN_INTERVAL_WIDTH`]: a degenerate key range.
    #[error("borders {} and {index} are only {width} apart: no real key range (at least {MIN_INTERVAL_WIDTH})", index - 1)]
    IntervalTooNarrow {
        /// Index of the upper border of the interval.
        index: usize,
        /// The interval's width.
        width: f32,
    },
    /// No border is 0, the neutral value where a table does nothing.
    #[error("its borders do not contain 0")]
    NoZeroBorder,
    /// The vertex index at this entry is not above the one before it.
    #[error("vertex indices are not strictly ascending at entry {0}")]
    VerticesNotAscending(usize),
    /// A vertex index past the end of the mesh.
    #[error("vertex {vertex} is out of range (the mesh has {count} vertices)")]
    VertexOutOfRange {
        /// The vertex index.
        vertex: u32,
        /// The mesh's vertex count.
        count: usize,
    },
    /// A list of values with the wrong length for the borders (and
    /// vertices).
    #[error("it has {found} {what} values; {expected} expected")]
    Length {
        /// Which values: `displacement`, `rotation`, `translation`, `scale`.
        what: &'static str,
        /// The length the borders (and vertices) call for.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A value that is NaN or infinite.
    #[error("a {what} value at border {border} is not finite")]
    NotFinite {
        /// Which values: `displacement`, `rotation`, `translation`, `scale`.
        what: &'static str,
        /// Index of the border the value is at.
        border: usize,
    },
    /// A vertex displaced at the border 0, where the face is neutral.
    #[error("vertex {vertex} is displaced at the border 0; tables must be zero there")]
    NonZeroAtZero {
        /// The vertex index.
        vertex: u32,
    },
    /// A transform value that is not the identity at the border 0.
    #[error("its {what} is not neutral at the border 0")]
    NotNeutralAtZero {
        /// Which value: `rotation`, `translation`, `scale`.
        what: &'static str,
    },
    /// The rotation at this border turns by a non-zero angle about no axis.
    #[error("a rotation at border {0} has a zero axis and a non-zero angle")]
    ZeroAxis(usize),
}

/// Why a [`FaceModel`] is not consistent.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ModelError {
    /// A mesh is inconsistent: an index out of range, a value not finite,
    /// lists of unequal length.
    #[error("mesh {mesh} (`{name}`): {problem}")]
    Mesh {
        /// Index into `FaceModel::meshes`.
        mesh: usize,
        /// The mesh's name.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// A transform is inconsistent: a parent that does not come before it,
    /// a value not finite.
    #[error("transform {transform} (`{name}`): {problem}")]
    Transform {
        /// Index into `FaceModel::transforms`.
        transform: usize,
        /// The transform's name.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// Two meshes, or two transforms, have the same name.
    #[error("two {what} are named `{name}`; names must be unique")]
    DuplicateName {
        /// `meshes` or `transforms`.
        what: &'static str,
        /// The name they share.
        name: String,
    },
    /// An FDP feature point is bound to a vertex that does not exist, or
    /// placed at a position that is not finite.
    #[error("feature point {point}: {problem}")]
    FeaturePoint {
        /// The feature point.
        point: FeaturePoint,
        /// What is wrong.
        problem: String,
    },
    /// A FAT animates no real FAP, viseme or expression.
    #[error(
        "FAT {fat}: {target} is not a valid target (FAPs 3..=68, visemes 1..=14, expressions 1..=6)"
    )]
    BadTarget {
        /// Index into `FaceModel::fats`.
        fat: usize,
        /// The target it names.
        target: FatTarget,
    },
    /// One of a FAT's tables is malformed.
    #[error("{table}: {problem}")]
    Table {
        /// Which table.
        table: TableRef,
        /// What is wrong with it.
        problem: TableProblem,
    },
    /// A [`Deformation`](crate::model::Deformation) is inconsistent.
    #[error("deformation {index} (`{name}`): {problem}")]
    Deformation {
        /// Index into `FaceModel::extra_deformations`.
        index: usize,
        /// The deformation's name.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// The model's FAPU override is not a set of positive finite distances.
    #[error("FAPU override: {0}")]
    Fapu(FapuError),
}

impl FatTarget {
    /// Whether the target names a real FAP, viseme or expression.
    pub fn is_valid(self) -> bool {
        match self {
            FatTarget::LowLevel(n) => (3..=68).contains(&n),
            FatTarget::Viseme(n) => (1..=crate::viseme::MAX).contains(&n),
            FatTarget::Expression(n) => (1..=crate::expression::MAX).contains(&n),
        }
    }
}

/// The narrowest interval a table may have, in units of its variable (FAPU
/// counts, or viseme / expression weight steps). A narrower one is no real
/// key range: its slope would turn a FAP value of one unit into a movement
/// thousands of times the table's, and a GLB morph weight into ~1e30.
pub const MIN_INTERVAL_WIDTH: f32 = 1e-3;

fn check_borders(borders: &[f32]) -> Result<usize, TableProblem> {
    if borders.is_empty() {
        return Err(TableProblem::NoBorders);
    }
    if let Some(index) = borders.iter().position(|b| !b.is_finite()) {
        return Err(TableProblem::BorderNotFinite {
            index,
            value: borders[index],
        });
    }
    if let Some(k) = borders.windows(2).position(|w| w[0] >= w[1]) {
        return Err(TableProblem::BordersNotIncreasing(k + 1));
    }
    if let Some(k) = borders
        .windows(2)
        .position(|w| w[1] - w[0] < MIN_INTERVAL_WIDTH)
    {
        return Err(TableProblem::IntervalTooNarrow {
            index: k + 1,
            width: borders[k + 1] - borders[k],
        });
    }
    borders
        .iter()
        .position(|&b| b == 0.0)
        .ok_or(TableProblem::NoZeroBorder)
}

fn check_mesh_table(t: &MeshTable, model: &FaceModel) -> Result<(), TableProblem> {
    let mesh = model
        .meshes
        .get(t.mesh)
        .ok_or(TableProblem::NoSuchMesh(t.mesh))?;
    let zero = check_borders(&t.borders)?;
    if let Some(k) = t.vertices.windows(2).position(|w| w[0] >= w[1]) {
        return Err(TableProblem::VerticesNotAscending(k + 1));
    }
    if let Some(&vertex) = t.vertices.last()
        && vertex as usize >= mesh.positions.len()
    {
        return Err(TableProblem::VertexOutOfRange {
            vertex,
            count: mesh.positions.len(),
        });
    }
    let expected = t.borders.len() * t.vertices.len();
    if t.displacements.len() != expected {
        return Err(TableProblem::Length {
            what: "displacement",
            expected,
            found: t.displacements.len(),
        });
    }
    if let Some(i) = t.displacements.iter().position(|d| !d.is_finite()) {
        return Err(TableProblem::NotFinite {
            what: "displacement",
            border: i / t.vertices.len().max(1),
        });
    }
    if let Some(m) = t
        .at_border(zero)
        .iter()
        .position(|d| *d != glam::Vec3::ZERO)
    {
        return Err(TableProblem::NonZeroAtZero {
            vertex: t.vertices[m],
        });
    }
    Ok(())
}

fn check_transform_table(t: &TransformTable, model: &FaceModel) -> Result<(), TableProblem> {
    if t.transform >= model.transforms.len() {
        return Err(TableProblem::NoSuchTransform(t.transform));
    }
    let zero = check_borders(&t.borders)?;
    let n = t.borders.len();
    for (what, len) in [
        ("rotation", t.rotations.len()),
        ("translation", t.translations.len()),
        ("scale", t.scales.len()),
    ] {
        if len != 0 && len != n {
            return Err(TableProblem::Length {
                what,
                expected: n,
                found: len,
            });
        }
    }
    if let Some(b) = t
        .rotations
        .iter()
        .position(|r| !r.iter().all(|c| c.is_finite()))
    {
        return Err(TableProblem::NotFinite {
            what: "rotation",
            border: b,
        });
    }
    if let Some(b) = t
        .rotations
        .iter()
        .position(|r| r[3] != 0.0 && r[..3] == [0.0; 3])
    {
        return Err(TableProblem::ZeroAxis(b));
    }
    if let Some(b) = t.translations.iter().position(|v| !v.is_finite()) {
        return Err(TableProblem::NotFinite {
            what: "translation",
            border: b,
        });
    }
    if let Some(b) = t.scales.iter().position(|v| !v.is_finite()) {
        return Err(TableProblem::NotFinite {
            what: "scale",
            border: b,
        });
    }
    if t.rotations.get(zero).is_some_and(|r| r[3] != 0.0) {
        return Err(TableProblem::NotNeutralAtZero { what: "rotation" });
    }
    if t.translations
        .get(zero)
        .is_some_and(|v| *v != glam::Vec3::ZERO)
    {
        return Err(TableProblem::NotNeutralAtZero {
            what: "translation",
        });
    }
    if t.scales.get(zero).is_some_and(|v| *v != glam::Vec3::ONE) {
        return Err(TableProblem::NotNeutralAtZero { what: "scale" });
    }
    Ok(())
}

impl FaceModel {
    /// What is legal but likely a mistake, for a person to hear of: two or
    /// more FATs for one target (their movements add up, which a file made
    /// by hand rarely means). Each warning names the tables.
    pub fn warnings(&self) -> Vec<String> {
        let mut by_target: std::collections::BTreeMap<FatTarget, Vec<usize>> = Default::default();
        for (i, f) in self.fats.iter().enumerate() {
            by_target.entry(f.target).or_default().push(i);
        }
        by_target
            .into_iter()
            .filter(|(_, tables)| tables.len() > 1)
            .map(|(target, tables)| {
                let list: Vec<String> = tables.iter().map(|i| format!("FAT {i}")).collect();
                format!(
                    "{} are all for {target}: their movements add up",
                    list.join(" and ")
                )
            })
            .collect()
    }

    /// Checks that every index is in range and every table well formed; the
    /// first problem found is returned, naming the mesh, transform, feature
    /// point or table it is in.
    pub fn validate(&self) -> Result<(), ModelError> {
        let mut names = HashSet::new();
        for (i, m) in self.meshes.iter().enumerate() {
            let err = |problem: String| ModelError::Mesh {
                mesh: i,
                name: m.name.clone(),
                problem,
            };
            if !names.insert(m.name.as_str()) {
                return Err(ModelError::DuplicateName {
                    what: "meshes",
                    name: m.name.clone(),
                });
            }
            let nv = m.positions.len();
            if let Some(k) = m.positions.iter().position(|p| !p.is_finite()) {
                return Err(err(format!("position {k} is not finite")));
            }
            if !m.normals.is_empty() && m.normals.len() != nv {
                return Err(err(format!(
                    "{} normals for {nv} vertices",
                    m.normals.len()
                )));
            }
            if let Some(k) = m.normals.iter().position(|p| !p.is_finite()) {
                return Err(err(format!("normal {k} is not finite")));
            }
            if let Some(k) = m.tex_coords.iter().position(|p| !p.is_finite()) {
                return Err(err(format!("texture coordinate {k} is not finite")));
            }
            if let Some((t, _)) = m
                .triangles
                .iter()
                .enumerate()
                .find(|(_, t)| t.iter().any(|&v| v as usize >= nv))
            {
                return Err(err(format!(
                    "triangle {t} has a vertex index out of range ({nv} vertices)"
                )));
            }
            let nt = m.tex_coords.len();
            if m.tex_triangles.is_empty() {
                if nt != 0 && nt < nv {
                    return Err(err(format!(
                        "{nt} texture coordinates for {nv} vertices and no texture triangles"
                    )));
                }
            } else {
                if m.tex_triangles.len() != m.triangles.len() {
                    return Err(err(format!(
                        "{} texture triangles for {} triangles",
                        m.tex_triangles.len(),
                        m.triangles.len()
                    )));
                }
                if let Some((t, _)) = m
                    .tex_triangles
                    .iter()
                    .enumerate()
                    .find(|(_, t)| t.iter().any(|&v| v as usize >= nt))
                {
                    return Err(err(format!(
                        "texture triangle {t} has an index out of range ({nt} coordinates)"
                    )));
                }
            }
            if let Some(p) = m.parent
                && p >= self.transforms.len()
            {
                return Err(err(format!("parent transform {p} does not exist")));
            }
        }
        let mut names = HashSet::new();
        for (i, t) in self.transforms.iter().enumerate() {
            let err = |problem: String| ModelError::Transform {
                transform: i,
                name: t.name.clone(),
                problem,
            };
            if !names.insert(t.name.as_str()) {
                return Err(ModelError::DuplicateName {
                    what: "transforms",
                    name: t.name.clone(),
                });
            }
            if let Some(p) = t.parent
                && p >= i
            {
                return Err(err(format!("parent {p} does not come before it")));
            }
            let finite = t.translation.is_finite()
                && t.scale.is_finite()
                && t.center.is_finite()
                && t.rotation.iter().all(|c| c.is_finite());
            if !finite {
                return Err(err("a field is not finite".into()));
            }
        }
        for (&point, binding) in &self.fdp.points {
            match *binding {
                FeaturePointBinding::Vertex { mesh, vertex } => {
                    let ok = self
                        .meshes
                        .get(mesh)
                        .is_some_and(|m| (vertex as usize) < m.positions.len());
                    if !ok {
                        return Err(ModelError::FeaturePoint {
                            point,
                            problem: format!(
                                "bound to vertex {vertex} of mesh {mesh}, which does not exist"
                            ),
                        });
                    }
                }
                FeaturePointBinding::Position(p) => {
                    if !p.is_finite() {
                        return Err(ModelError::FeaturePoint {
                            point,
                            problem: "position is not finite".into(),
                        });
                    }
                }
            }
        }
        if let Some(f) = &self.fapu_override {
            f.validate().map_err(ModelError::Fapu)?;
        }
        for (fi, fat) in self.fats.iter().enumerate() {
            if !fat.target.is_valid() {
                return Err(ModelError::BadTarget {
                    fat: fi,
                    target: fat.target,
                });
            }
            for (k, t) in fat.meshes.iter().enumerate() {
                check_mesh_table(t, self).map_err(|problem| ModelError::Table {
                    table: TableRef {
                        fat: fi,
                        target: fat.target,
                        kind: TableKind::Mesh,
                        index: k,
                        target_name: self.meshes.get(t.mesh).map(|m| m.name.clone()),
                    },
                    problem,
                })?;
            }
            for (k, t) in fat.transforms.iter().enumerate() {
                check_transform_table(t, self).map_err(|problem| ModelError::Table {
                    table: TableRef {
                        fat: fi,
                        target: fat.target,
                        kind: TableKind::Transform,
                        index: k,
                        target_name: self.transforms.get(t.transform).map(|m| m.name.clone()),
                    },
                    problem,
                })?;
            }
        }
        for (i, d) in self.extra_deformations.iter().enumerate() {
            let err = |problem: String| ModelError::Deformation {
                index: i,
                name: d.name.clone(),
                problem,
            };
            let Some(mesh) = self.meshes.get(d.mesh) else {
                return Err(err(format!("mesh {} does not exist", d.mesh)));
            };
            if d.vertices.len() != d.displacements.len() {
                return Err(err(format!(
                    "{} vertices but {} displacements",
                    d.vertices.len(),
                    d.displacements.len()
                )));
            }
            if let Some(&v) = d
                .vertices
                .iter()
                .find(|&&v| v as usize >= mesh.positions.len())
            {
                return Err(err(format!(
                    "vertex {v} is out of range ({} vertices)",
                    mesh.positions.len()
                )));
            }
            if d.displacements.iter().any(|v| !v.is_finite()) {
                return Err(err("a displacement is not finite".into()));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{FaceAnimationTable, FaceModel, FatTarget, Mesh, MeshTable};
    use glam::Vec3;

    fn model(borders: Vec<f32>, fats: usize) -> FaceModel {
        let n = borders.len();
        let table = FaceAnimationTable {
            target: FatTarget::LowLevel(3),
            meshes: vec![MeshTable {
                mesh: 0,
                borders,
                vertices: vec![0],
                displacements: vec![Vec3::ZERO; n],
            }],
            transforms: vec![],
        };
        FaceModel {
            meshes: vec![Mesh {
                name: "m".into(),
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                triangles: vec![[0, 1, 2]],
                ..Mesh::default()
            }],
            fats: vec![table; fats],
            ..FaceModel::default()
        }
    }

    #[test]
    fn a_degenerate_key_range_is_an_error() {
        assert!(model(vec![0.0, 1024.0], 1).validate().is_ok());
        assert!(model(vec![0.0, 0.01], 1).validate().is_ok());
        let err = model(vec![0.0, 1e-30], 1).validate().unwrap_err();
        assert!(err.to_string().contains("no real key range"), "{err}");
        assert!(model(vec![-1e-4, 0.0, 100.0], 1).validate().is_err());
    }

    #[test]
    fn two_fats_for_one_fap_are_a_warning_naming_both() {
        assert!(model(vec![0.0, 1.0], 1).warnings().is_empty());
        let w = model(vec![0.0, 1.0], 2).warnings();
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("FAT 0 and FAT 1"), "{}", w[0]);
        assert!(w[0].contains("open_jaw"), "{}", w[0]);
    }
}
