//! Measuring cloning: a face cloned onto a remeshed (subdivided), rescaled
//! and non-uniformly stretched copy of itself should reproduce its own
//! targets, stretched. [`remeshed_copy`] makes the copy and remembers where
//! each of its vertices came from; [`accuracy`] compares the cloned tables
//! with the source's, per FAT, in the target's local FAPU.
//!
//! Between differently shaped faces there is nothing to compare with;
//! [`discontinuity`] measures whether the cloned motion tears the target
//! (the displacement gradient along every skin edge) for a pose that
//! [`pose_displacements`] evaluates.

use std::collections::HashMap;

use fat::{FaceModel, FatTarget, FeaturePointBinding, Mesh};
use glam::{Vec2, Vec3};

use crate::CloneError;
use crate::space::Prepared;

/// Where a vertex of the copy came from: the mean of these vertices of the
/// same mesh of the original (one for a kept vertex, two for an edge's
/// midpoint).
pub type Origin = Vec<u32>;

/// Multiplies every position, pivot, translation and fixed feature point
/// of `model` by `factor` per axis (about the origin), and its FAPU
/// override to match. Transforms' rotations are kept, so `factor` should
/// be uniform for a model whose neutral transforms rotate.
pub fn stretch(model: &mut FaceModel, factor: Vec3) {
    for m in &mut model.meshes {
        for p in &mut m.positions {
            *p *= factor;
        }
        m.normals.clear();
    }
    for t in &mut model.transforms {
        t.translation *= factor;
        t.center *= factor;
    }
    for b in model.fdp.points.values_mut() {
        if let FeaturePointBinding::Position(p) = b {
            *p *= factor;
        }
    }
    for fat in &mut model.fats {
        for t in &mut fat.meshes {
            for d in &mut t.displacements {
                *d *= factor;
            }
        }
        for t in &mut fat.transforms {
            for d in &mut t.translations {
                *d *= factor;
            }
        }
    }
    if let Some(f) = &mut model.fapu_override {
        f.es0 *= factor.x;
        f.mw0 *= factor.x;
        f.ens0 *= factor.y;
        f.mns0 *= factor.y;
        f.irisd0 *= factor.y;
    }
}

/// Splits every triangle into four at its edges' midpoints. Vertices keep
/// their indices (so the FDP stays bound), midpoints follow; the FATs are
/// dropped (the copy is a target). Returns the copy and, per mesh, the
/// [`Origin`] of each vertex.
pub fn subdivide(model: &FaceModel) -> (FaceModel, Vec<Vec<Origin>>) {
    let mut out = model.clone();
    out.fats.clear();
    let mut origins = Vec::new();
    for mesh in &mut out.meshes {
        let n = mesh.positions.len();
        let mut origin: Vec<Origin> = (0..n as u32).map(|v| vec![v]).collect();
        let uv = mesh.tex_triangles.is_empty() && mesh.tex_coords.len() == n;
        if !uv {
            mesh.tex_coords.clear();
            mesh.tex_triangles.clear();
            mesh.material.texture = None;
        }
        let mut mids: HashMap<(u32, u32), u32> = HashMap::new();
        let mut tris = Vec::with_capacity(mesh.triangles.len() * 4);
        let Mesh {
            positions,
            tex_coords,
            triangles,
            ..
        } = mesh;
        for t in triangles.iter() {
            let mut mid = |a: u32, b: u32| {
                *mids.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    positions.push((positions[a as usize] + positions[b as usize]) * 0.5);
                    if uv {
                        let c: Vec2 = (tex_coords[a as usize] + tex_coords[b as usize]) * 0.5;
                        tex_coords.push(c);
                    }
                    origin.push(vec![a, b]);
                    (positions.len() - 1) as u32
                })
            };
            let [a, b, c] = *t;
            let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
            tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        *triangles = tris;
        mesh.normals.clear();
        origins.push(origin);
    }
    (out, origins)
}

/// [`subdivide`] then [`stretch`] by `factor`: the target of the accuracy
/// measurement.
pub fn remeshed_copy(model: &FaceModel, factor: Vec3) -> (FaceModel, Vec<Vec<Origin>>) {
    let (mut copy, origins) = subdivide(model);
    stretch(&mut copy, factor);
    (copy, origins)
}

/// How well one FAT was reproduced, in the target's local FAPU.
#[derive(Clone, Debug, PartialEq)]
pub struct FatAccuracy {
    /// The FAT.
    pub target: FatTarget,
    /// The value the tables were compared at (the outermost border).
    pub value: f32,
    /// Vertices compared (those the expected or the cloned table moves).
    pub vertices: usize,
    /// Mean error over those vertices, as a fraction of the local FAPU
    /// distances (the error per axis over the region's FAPU distance on that
    /// axis, then its length).
    pub mean: f32,
    /// The worst vertex's error, likewise.
    pub worst: f32,
    /// Where the worst error is: mesh and vertex of the copy.
    pub worst_at: (usize, u32),
    /// The largest expected displacement, likewise (how far the FAT moves).
    pub largest_motion: f32,
}

fn displacements(model: &FaceModel, target: FatTarget, value: f32) -> Vec<Vec<Vec3>> {
    let mut out: Vec<Vec<Vec3>> = model
        .meshes
        .iter()
        .map(|m| vec![Vec3::ZERO; m.positions.len()])
        .collect();
    for fat in model.fats.iter().filter(|f| f.target == target) {
        for t in &fat.meshes {
            if let Some(o) = out.get_mut(t.mesh) {
                t.accumulate(value, 1.0, o);
            }
        }
    }
    out
}

/// Compares the tables of `cloned` (cloned from `source` onto a
/// [`remeshed_copy`] made with `factor` and `origins`) with `source`'s own,
/// stretched: one row per FAT of the source that moves vertices.
pub fn accuracy(
    source: &FaceModel,
    cloned: &FaceModel,
    origins: &[Vec<Origin>],
    factor: Vec3,
) -> Result<Vec<FatAccuracy>, CloneError> {
    let t = Prepared::new(cloned, crate::Which::Target)?;
    let mut rows = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for fat in &source.fats {
        if !seen.insert(fat.target) || fat.meshes.is_empty() {
            continue;
        }
        let value = fat
            .meshes
            .iter()
            .flat_map(|m| m.borders.iter().copied())
            .max_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap_or(0.0);
        if value == 0.0 {
            continue;
        }
        let src = displacements(source, fat.target, value);
        let got = displacements(cloned, fat.target, value);
        let (mut sum, mut worst, mut largest, mut n) = (0.0f64, 0.0f32, 0.0f32, 0usize);
        let mut worst_at = (0, 0);
        for (m, origin) in origins.iter().enumerate() {
            for (v, o) in origin.iter().enumerate() {
                let expected =
                    o.iter().map(|&i| src[m][i as usize]).sum::<Vec3>() / o.len() as f32 * factor;
                let cloned = got[m][v];
                let tiny = 1e-6 * t.fapu.es0;
                if expected.abs().max_element() <= tiny && cloned.abs().max_element() <= tiny {
                    continue;
                }
                let unit = t.units[m][v];
                let e = ((cloned - expected) / unit).length();
                sum += f64::from(e);
                if e > worst {
                    worst = e;
                    worst_at = (m, v as u32);
                }
                largest = largest.max((expected / unit).length());
                n += 1;
            }
        }
        if n > 0 {
            rows.push(FatAccuracy {
                target: fat.target,
                value,
                vertices: n,
                mean: (sum / n as f64) as f32,
                worst,
                worst_at,
                largest_motion: largest,
            });
        }
    }
    Ok(rows)
}

/// The displacement of every vertex (each mesh's own frame) for a pose:
/// the model's table for `target` at its outermost border when it has one,
/// otherwise the low-level FAP values of `recipe` (FAP number, value) on
/// its low-level tables, the way a player shows a viseme or expression on a
/// face that has low-level tables only.
pub fn pose_displacements(
    model: &FaceModel,
    target: FatTarget,
    recipe: &[(usize, f32)],
) -> Vec<Vec<Vec3>> {
    let own = model.fats.iter().find(|f| f.target == target);
    if let Some(fat) = own {
        let value = fat
            .meshes
            .iter()
            .flat_map(|m| m.borders.iter().copied())
            .max_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap_or(0.0);
        return displacements(model, target, value);
    }
    let mut out: Vec<Vec<Vec3>> = model
        .meshes
        .iter()
        .map(|m| vec![Vec3::ZERO; m.positions.len()])
        .collect();
    for &(fap, value) in recipe {
        for fat in model
            .fats
            .iter()
            .filter(|f| f.target == FatTarget::LowLevel(fap))
        {
            for t in &fat.meshes {
                if let Some(o) = out.get_mut(t.mesh) {
                    t.accumulate(value, 1.0, o);
                }
            }
        }
    }
    out
}

/// One mesh edge's motion jump: how much the displacement changes along
/// the edge for its length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeJump {
    /// The mesh.
    pub mesh: usize,
    /// The edge's two vertices.
    pub edge: (u32, u32),
    /// `|d(a) − d(b)| / |p(a) − p(b)|`: the displacement gradient along the
    /// edge (0 for a rigid move, 1 when the edge grows or shrinks by its own
    /// length or turns over).
    pub gradient: f32,
}

/// How smooth a motion field is over a mesh: the displacement gradient
/// along every edge of the skin's triangles. A tear (neighbours taking
/// their motion from unrelated places) shows as a few edges whose gradient
/// is far above the rest: a motion that jumps by `J` across one edge of
/// length `h` has a gradient `J / h`, which grows as the mesh gets finer,
/// while a smooth motion's gradient is the same on any mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Discontinuity {
    /// Edges measured (both vertices with a finite position, length > 0).
    pub edges: usize,
    /// The largest gradient, 0 for no edges.
    pub worst: f32,
    /// The gradient that 99.9% of the edges stay under.
    pub p999: f32,
    /// Edges whose gradient is above 1 (stretched by their own length,
    /// folded or turned over).
    pub over_one: usize,
    /// The largest jumps, largest first (up to 16).
    pub top: Vec<EdgeJump>,
}

/// The [`Discontinuity`] of `displacements` (per mesh, per vertex, each
/// mesh's own frame, as [`pose_displacements`] gives) over the meshes of
/// `model` whose index `include` accepts.
pub fn discontinuity(
    model: &FaceModel,
    displacements: &[Vec<Vec3>],
    include: &dyn Fn(usize) -> bool,
) -> Discontinuity {
    let mut all: Vec<EdgeJump> = Vec::new();
    for (m, mesh) in model.meshes.iter().enumerate() {
        let Some(d) = displacements.get(m) else {
            continue;
        };
        if !include(m) {
            continue;
        }
        let n = mesh.positions.len().min(d.len()) as u32;
        let mut seen = std::collections::HashSet::new();
        for t in &mesh.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                if a >= n || b >= n || !seen.insert((a.min(b), a.max(b))) {
                    continue;
                }
                let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
                let length = (pa - pb).length();
                let jump = (d[a as usize] - d[b as usize]).length();
                if !(length > 0.0 && length.is_finite() && jump.is_finite()) {
                    continue;
                }
                all.push(EdgeJump {
                    mesh: m,
                    edge: (a.min(b), a.max(b)),
                    gradient: jump / length,
                });
            }
        }
    }
    all.sort_by(|a, b| b.gradient.total_cmp(&a.gradient));
    let edges = all.len();
    let p999 = if edges == 0 {
        0.0
    } else {
        all[((edges as f64) * 0.001).floor() as usize].gradient
    };
    Discontinuity {
        edges,
        worst: all.first().map_or(0.0, |e| e.gradient),
        p999,
        over_one: all.iter().take_while(|e| e.gradient > 1.0).count(),
        top: all.into_iter().take(16).collect(),
    }
}

/// One interior mesh edge's crease: how much the displacement's derivative
/// across the edge changes from one of its triangles to the other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeCrease {
    /// The mesh.
    pub mesh: usize,
    /// The edge's two vertices.
    pub edge: (u32, u32),
    /// `|g₁ + g₂|`, where `gₖ` is the derivative of the displacement in
    /// triangle `k` in the direction away from the edge, towards its third
    /// vertex (in the triangle's plane): 0 where the motion is linear across
    /// the edge, the change of the displacement gradient (dimensionless,
    /// like [`EdgeJump::gradient`]) where it bends.
    pub crease: f32,
}

/// How smoothly a motion field bends over a mesh: the change of the
/// displacement gradient across every interior edge of the skin's
/// triangles ([`EdgeCrease`]). A motion interpolated linearly inside the
/// large triangles of a coarse source and shown on a fine target bends
/// along the source's edges: the gradient changes there within one target
/// edge, whatever its length, so the crease along that line stays as
/// large on a finer target, while a smooth motion's crease gets smaller
/// with the target's edges (its second derivative times their length). A
/// person sees the first as a straight line drawn on the face.
#[derive(Clone, Debug, PartialEq)]
pub struct Creases {
    /// Interior edges measured.
    pub edges: usize,
    /// The largest crease, 0 for no edges.
    pub worst: f32,
    /// The crease that 99.9% of the edges stay under.
    pub p999: f32,
    /// The crease that 99% of the edges stay under.
    pub p99: f32,
    /// The largest creases, largest first (up to 16).
    pub top: Vec<EdgeCrease>,
}

/// The [`Creases`] of `displacements` (per mesh, per vertex, each mesh's
/// own frame, as [`pose_displacements`] gives) over the meshes of `model`
/// whose index `include` accepts. An edge whose third vertex on either
/// side lies within a hundredth of the edge's length of its line (a
/// sliver, at a pole of a sphere) is left out: the derivative across it
/// is noise.
pub fn creases(
    model: &FaceModel,
    displacements: &[Vec<Vec3>],
    include: &dyn Fn(usize) -> bool,
) -> Creases {
    let mut all: Vec<EdgeCrease> = Vec::new();
    for (m, mesh) in model.meshes.iter().enumerate() {
        let Some(d) = displacements.get(m) else {
            continue;
        };
        if !include(m) {
            continue;
        }
        let n = mesh.positions.len().min(d.len()) as u32;
        // Per undirected edge: the third vertex of each triangle on it.
        let mut opposite: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
        for t in &mesh.triangles {
            if t.iter().any(|&i| i >= n) {
                continue;
            }
            for k in 0..3 {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                opposite.entry((a.min(b), a.max(b))).or_default().push(c);
            }
        }
        let p = |i: u32| mesh.positions[i as usize];
        let dd = |i: u32| d[i as usize];
        // The derivative of the displacement from the edge towards `c`.
        let across = |a: u32, b: u32, c: u32| -> Option<Vec3> {
            let ab = p(b) - p(a);
            let len2 = ab.length_squared();
            if !(len2 > 0.0 && len2.is_finite()) {
                return None;
            }
            let t = (p(c) - p(a)).dot(ab) / len2;
            let foot = p(a) + ab * t;
            let dist = (p(c) - foot).length();
            if dist.is_nan() || dist <= 0.01 * len2.sqrt() {
                return None;
            }
            let at_foot = dd(a) + (dd(b) - dd(a)) * t;
            let g = (dd(c) - at_foot) / dist;
            g.is_finite().then_some(g)
        };
        let mut edges: Vec<_> = opposite.into_iter().filter(|(_, o)| o.len() == 2).collect();
        edges.sort_by_key(|(e, _)| *e);
        for ((a, b), o) in edges {
            let (Some(g1), Some(g2)) = (across(a, b, o[0]), across(a, b, o[1])) else {
                continue;
            };
            all.push(EdgeCrease {
                mesh: m,
                edge: (a, b),
                crease: (g1 + g2).length(),
            });
        }
    }
    all.sort_by(|a, b| b.crease.total_cmp(&a.crease));
    let edges = all.len();
    let at = |q: f64| {
        if edges == 0 {
            0.0
        } else {
            all[((edges as f64) * q).floor() as usize].crease
        }
    };
    Creases {
        edges,
        worst: all.first().map_or(0.0, |e| e.crease),
        p999: at(0.001),
        p99: at(0.01),
        top: all.into_iter().take(16).collect(),
    }
}
