//! The compositor: a neutral face and target shapes into FATs.

use std::collections::BTreeMap;

use fat::eval::{axis_angle, rotation_vector};
use fat::validate::MIN_INTERVAL_WIDTH;
use fat::{FaceAnimationTable, FaceModel, FatTarget, MeshTable, Transform, TransformTable};
use glam::{Mat4, Quat, Vec3};

use crate::error::ComposeError;
use crate::names::{TargetSpec, target_name};
use crate::shape::TargetShape;

/// The default [`Options::epsilon`]: a vertex is stored when it moves
/// farther than this fraction of the neutral face's size (the diagonal of
/// its bounding box), 0.02 mm on a 20 cm head: above the rounding of
/// positions written with six decimals, below anything visible.
pub const DEFAULT_EPSILON: f32 = 1e-4;

/// Smallest change of a transform's rotation (radians) or scale (factor)
/// that makes it driven by a table.
pub const TRANSFORM_EPSILON: f32 = 1e-5;

/// How to compose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Vertices that move less than `epsilon` times the neutral face's size
    /// in every file of a target are not stored (see [`DEFAULT_EPSILON`]).
    /// Translations of transforms use the same threshold.
    pub epsilon: f32,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            epsilon: DEFAULT_EPSILON,
        }
    }
}

/// One target file: what it shows and its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// The target and the value the file shows.
    pub spec: TargetSpec,
    /// The file's meshes (and transforms).
    pub shape: TargetShape,
}

/// A composed face and what went into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Composed {
    /// The neutral face with one FAT per composed target.
    pub model: FaceModel,
    /// One entry per composed target, in target order (FAPs, visemes,
    /// expressions).
    pub report: Vec<TargetReport>,
}

/// What one FAT was made of.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetReport {
    /// The target.
    pub target: FatTarget,
    /// The files, in the order of the values they show.
    pub files: Vec<String>,
    /// The table's interval borders (the shown values and 0).
    pub borders: Vec<f32>,
    /// Vertices stored, over all meshes.
    pub moved_vertices: usize,
    /// The transforms the table drives, by name.
    pub transforms: Vec<String>,
    /// How many FATs of the neutral face for this target it replaced.
    pub replaced: usize,
}

/// What one file does, before the files of a target are put together.
struct Measured {
    file: String,
    value: f32,
    /// Per mesh, per vertex: displacement from the neutral, in the mesh's
    /// own coordinates.
    displacements: Vec<Vec<Vec3>>,
    /// Per neutral transform: rotation vector, translation offset, scale
    /// factors on top of the neutral values.
    transforms: Vec<(Vec3, Vec3, Vec3)>,
}

fn local_matrix(t: &Transform) -> Mat4 {
    Mat4::from_translation(t.translation + t.center)
        * Mat4::from_quat(Quat::from_scaled_axis(rotation_vector(t.rotation)))
        * Mat4::from_scale(t.scale)
        * Mat4::from_translation(-t.center)
}

/// World matrices of `values`, with the neutral face's parents.
fn world_matrices(neutral: &[Transform], values: &[&Transform]) -> Vec<Mat4> {
    let mut world: Vec<Mat4> = Vec::with_capacity(neutral.len());
    for (t, v) in neutral.iter().zip(values) {
        let local = local_matrix(v);
        let w = match t.parent {
            Some(p) if p < world.len() => world[p] * local,
            _ => local,
        };
        world.push(w);
    }
    world
}

/// The diagonal of the neutral face's bounding box, in world coordinates.
fn face_size(neutral: &FaceModel, world: &[Mat4]) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for m in &neutral.meshes {
        let w = m.parent.and_then(|p| world.get(p)).copied();
        for &p in &m.positions {
            let p = w.map_or(p, |w| w.transform_point3(p));
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if lo.x > hi.x { 0.0 } else { (hi - lo).length() }
}

fn sorted_corners(t: [u32; 3]) -> [u32; 3] {
    let mut c = t;
    c.sort_unstable();
    c
}

fn measure(neutral: &FaceModel, target: &Target, eps: f32) -> Result<Measured, ComposeError> {
    let file = &target.shape.file;
    let shape = &target.shape.model;
    if shape.meshes.len() != neutral.meshes.len() {
        return Err(ComposeError::MeshCountMismatch {
            file: file.clone(),
            expected: neutral.meshes.len(),
            found: shape.meshes.len(),
        });
    }
    // Per mesh, the neutral vertex each target vertex is (None: the same
    // numbers).
    let mut maps: Vec<Option<Vec<u32>>> = Vec::with_capacity(neutral.meshes.len());
    for (i, (n, t)) in neutral.meshes.iter().zip(&shape.meshes).enumerate() {
        let map = if n.positions.len() == t.positions.len() {
            None
        } else {
            // The OBJ importer keeps only the vertices that faces use, in
            // their order: a neutral face (from a face model file) with
            // unused vertices then has more. Skipping the neutral's unused
            // vertices matches the two exactly when the file was written in
            // the neutral's vertex order, which the triangles then show.
            let mut used = vec![false; n.positions.len()];
            for tri in &n.triangles {
                for &v in tri {
                    used[v as usize] = true;
                }
            }
            let used: Vec<u32> = (0..n.positions.len() as u32)
                .filter(|&v| used[v as usize])
                .collect();
            if used.len() != t.positions.len() {
                return Err(ComposeError::VertexCountMismatch {
                    file: file.clone(),
                    mesh: i,
                    name: n.name.clone(),
                    expected: n.positions.len(),
                    found: t.positions.len(),
                });
            }
            Some(used)
        };
        let mismatch = |detail: String| ComposeError::TopologyMismatch {
            file: file.clone(),
            mesh: i,
            name: n.name.clone(),
            detail,
        };
        if n.triangles.len() != t.triangles.len() {
            return Err(mismatch(format!(
                "{} triangles, the neutral face's has {}",
                t.triangles.len(),
                n.triangles.len()
            )));
        }
        let in_neutral = |tri: [u32; 3]| match &map {
            None => tri,
            Some(m) => tri.map(|v| m[v as usize]),
        };
        // Importers may turn a triangle to agree with its neighbours, so the
        // winding is not compared: the corners are.
        if let Some((k, (a, b))) = n
            .triangles
            .iter()
            .zip(&t.triangles)
            .enumerate()
            .find(|(_, (a, b))| sorted_corners(**a) != sorted_corners(in_neutral(**b)))
        {
            return Err(mismatch(format!(
                "triangle {k} joins vertices {:?}, the neutral face's joins {:?}",
                sorted_corners(in_neutral(*b)),
                sorted_corners(*a)
            )));
        }
        maps.push(map);
    }

    // The target's value of every neutral transform: its own transform of
    // the same name (a face model file), else a DEF'd Transform of its
    // scene, else the neutral's (an OBJ says nothing of transforms).
    let values: Vec<&Transform> = neutral
        .transforms
        .iter()
        .map(|nt| {
            shape
                .transforms
                .iter()
                .chain(&target.shape.scene_transforms)
                .find(|t| t.name == nt.name)
                .unwrap_or(nt)
        })
        .collect();
    let target_world = world_matrices(&neutral.transforms, &values);
    // The target file's own scene graph, for its meshes that hang under
    // transforms the neutral face does not put them under.
    let own_values: Vec<&Transform> = shape.transforms.iter().collect();
    let own_world = world_matrices(&shape.transforms, &own_values);

    let mut displacements = Vec::with_capacity(neutral.meshes.len());
    let mut moved = false;
    for ((n, t), map) in neutral.meshes.iter().zip(&shape.meshes).zip(&maps) {
        // A mesh under the same transform in the target file is in that
        // transform's coordinates already. Otherwise its world position
        // (a flattened mesh, OBJ or plain scene, is in world coordinates)
        // is taken into the neutral mesh's transform as the target places it.
        let same_parent = match (t.parent, n.parent) {
            (None, None) => true,
            (Some(pt), Some(pn)) => {
                shape.transforms.get(pt).map(|x| &x.name)
                    == neutral.transforms.get(pn).map(|x| &x.name)
            }
            _ => false,
        };
        let to_local = if same_parent {
            None
        } else {
            let to_world = t
                .parent
                .and_then(|p| own_world.get(p))
                .copied()
                .unwrap_or(Mat4::IDENTITY);
            let from_world = n
                .parent
                .and_then(|p| target_world.get(p))
                .map_or(Mat4::IDENTITY, |w| w.inverse());
            Some(from_world * to_world)
        };
        let local = |p: Vec3| to_local.map_or(p, |m| m.transform_point3(p));
        let mut d = vec![Vec3::ZERO; n.positions.len()];
        match map {
            None => {
                for ((d, &p0), &p) in d.iter_mut().zip(&n.positions).zip(&t.positions) {
                    *d = local(p) - p0;
                }
            }
            Some(m) => {
                for (&v, &p) in m.iter().zip(&t.positions) {
                    d[v as usize] = local(p) - n.positions[v as usize];
                }
            }
        }
        moved |= d.iter().any(|d| d.length() > eps);
        displacements.push(d);
    }
    let transforms: Vec<(Vec3, Vec3, Vec3)> = neutral
        .transforms
        .iter()
        .zip(&values)
        .map(|(n, v)| {
            let rn = Quat::from_scaled_axis(rotation_vector(n.rotation));
            let rv = Quat::from_scaled_axis(rotation_vector(v.rotation));
            let turn = (rv * rn.inverse()).normalize().to_scaled_axis();
            let scale = v.scale / n.scale;
            (turn, v.translation - n.translation, scale)
        })
        .collect();
    moved |= transforms.iter().any(|&(r, t, s)| {
        r.length() > TRANSFORM_EPSILON
            || t.length() > eps
            || (s - Vec3::ONE).abs().max_element() > TRANSFORM_EPSILON
    });
    if !moved {
        return Err(ComposeError::MovesNothing {
            file: file.clone(),
            epsilon: eps,
        });
    }
    Ok(Measured {
        file: file.clone(),
        value: target.spec.value,
        displacements,
        transforms,
    })
}

/// Composes `neutral` and `targets` into one face model: one FAT per
/// target named, whose interval borders are 0 and the values its files
/// show (a piecewise-linear table when several files show one target),
/// storing only the vertices that move (see [`Options::epsilon`]) and
/// driving the transforms whose values differ. A FAT of the neutral face
/// for a composed target is replaced; the others are kept.
///
/// Every target must have the neutral face's meshes, vertex counts and
/// triangles, and move something; the errors name the file.
pub fn compose(
    neutral: &FaceModel,
    targets: &[Target],
    options: &Options,
) -> Result<Composed, ComposeError> {
    neutral.validate().map_err(ComposeError::Neutral)?;
    let neutral_values: Vec<&Transform> = neutral.transforms.iter().collect();
    let neutral_world = world_matrices(&neutral.transforms, &neutral_values);
    let size = face_size(neutral, &neutral_world);
    let eps = if size > 0.0 {
        options.epsilon * size
    } else {
        options.epsilon
    };

    let mut by_target: BTreeMap<FatTarget, Vec<Measured>> = BTreeMap::new();
    for t in targets {
        crate::names::check_value(t.spec.target, t.spec.value, &t.shape.file)?;
        let m = measure(neutral, t, eps)?;
        let files = by_target.entry(t.spec.target).or_default();
        if let Some(other) = files
            .iter()
            .find(|o| (o.value - m.value).abs() < MIN_INTERVAL_WIDTH)
        {
            return Err(ComposeError::DuplicateValue {
                file: m.file,
                target: t.spec.target,
                value: m.value,
                other: other.file.clone(),
            });
        }
        files.push(m);
    }

    let mut model = neutral.clone();
    let mut report = Vec::new();
    let mut fats = Vec::new();
    for (target, mut files) in by_target {
        files.sort_by(|a, b| a.value.total_cmp(&b.value));
        let zero = files
            .iter()
            .position(|f| f.value > 0.0)
            .unwrap_or(files.len());
        let mut borders: Vec<f32> = files.iter().map(|f| f.value).collect();
        borders.insert(zero, 0.0);
        // The file at each border; none at 0, the neutral face.
        let at = |k: usize| -> Option<&Measured> {
            match k.cmp(&zero) {
                std::cmp::Ordering::Less => Some(&files[k]),
                std::cmp::Ordering::Equal => None,
                std::cmp::Ordering::Greater => Some(&files[k - 1]),
            }
        };
        let mut meshes = Vec::new();
        let mut moved_vertices = 0;
        for mesh in 0..neutral.meshes.len() {
            let vertices: Vec<u32> = (0..neutral.meshes[mesh].positions.len())
                .filter(|&v| {
                    files
                        .iter()
                        .any(|f| f.displacements[mesh][v].length() > eps)
                })
                .map(|v| v as u32)
                .collect();
            if vertices.is_empty() {
                continue;
            }
            moved_vertices += vertices.len();
            let mut displacements = Vec::with_capacity(borders.len() * vertices.len());
            for k in 0..borders.len() {
                match at(k) {
                    None => displacements.extend(std::iter::repeat_n(Vec3::ZERO, vertices.len())),
                    Some(f) => displacements
                        .extend(vertices.iter().map(|&v| f.displacements[mesh][v as usize])),
                }
            }
            meshes.push(MeshTable {
                mesh,
                borders: borders.clone(),
                vertices,
                displacements,
            });
        }
        let mut transforms = Vec::new();
        let mut driven = Vec::new();
        for (ti, nt) in neutral.transforms.iter().enumerate() {
            let rotates = files
                .iter()
                .any(|f| f.transforms[ti].0.length() > TRANSFORM_EPSILON);
            let moves = files.iter().any(|f| f.transforms[ti].1.length() > eps);
            let scales = files
                .iter()
                .any(|f| (f.transforms[ti].2 - Vec3::ONE).abs().max_element() > TRANSFORM_EPSILON);
            if !(rotates || moves || scales) {
                continue;
            }
            let field = |pick: &dyn Fn(&Measured) -> Vec3, rest: Vec3| -> Vec<Vec3> {
                (0..borders.len())
                    .map(|k| at(k).map_or(rest, pick))
                    .collect()
            };
            let rotations = if rotates {
                field(&|f| f.transforms[ti].0, Vec3::ZERO)
                    .into_iter()
                    .map(axis_angle)
                    .collect()
            } else {
                Vec::new()
            };
            let translations = if moves {
                field(&|f| f.transforms[ti].1, Vec3::ZERO)
            } else {
                Vec::new()
            };
            let scales = if scales {
                field(&|f| f.transforms[ti].2, Vec3::ONE)
            } else {
                Vec::new()
            };
            transforms.push(TransformTable {
                transform: ti,
                borders: borders.clone(),
                rotations,
                translations,
                scales,
            });
            driven.push(nt.name.clone());
        }
        let replaced = model.fats.iter().filter(|f| f.target == target).count();
        model.fats.retain(|f| f.target != target);
        report.push(TargetReport {
            target,
            files: files.iter().map(|f| f.file.clone()).collect(),
            borders,
            moved_vertices,
            transforms: driven,
            replaced,
        });
        fats.push(FaceAnimationTable {
            target,
            meshes,
            transforms,
        });
    }
    model.fats.extend(fats);
    let summary: Vec<String> = report
        .iter()
        .map(|r| format!("{} ({})", target_name(r.target), r.files.join(", ")))
        .collect();
    model
        .metadata
        .insert("compose.targets".into(), summary.join("; "));
    model.metadata.insert(
        "compose.epsilon".into(),
        format!(
            "vertices moving less than {eps} model units ({} of the face's size {size}) not stored",
            options.epsilon
        ),
    );
    model.validate().map_err(ComposeError::Composed)?;
    Ok(Composed { model, report })
}
