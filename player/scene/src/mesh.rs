//! Polygon meshes (what every VRML geometry node describes) cut into the
//! indexed triangles, lines or points a glTF primitive holds.

use std::collections::HashMap;

use glam::{Vec2, Vec3};

/// How a primitive's indices are read (glTF `mesh.primitive.mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// glTF mode 0.
    Points,
    /// glTF mode 1: each pair of indices is a segment.
    Lines,
    /// glTF mode 4.
    Triangles,
}

/// One glTF primitive's data, before it is written.
#[derive(Clone, Debug, PartialEq)]
pub struct Prim {
    /// Triangles, lines or points.
    pub mode: Mode,
    /// `POSITION`.
    pub positions: Vec<Vec3>,
    /// `NORMAL` (unit length), for triangles.
    pub normals: Vec<Vec3>,
    /// `COLOR_0` (linear RGB as VRML gives it), empty when the node has none.
    pub colors: Vec<Vec3>,
    /// `TEXCOORD_0`, in glTF's convention (`v` down: `v = 1 - t`), empty
    /// when there are none.
    pub uvs: Vec<Vec2>,
    /// Indices into the vertices.
    pub indices: Vec<u32>,
    /// Drawn from both sides (VRML `solid FALSE`).
    pub double_sided: bool,
    /// For each vertex, the VRML point (`Coordinate.point` index) it was
    /// made from: how a `CoordinateInterpolator` becomes morph targets.
    pub source_point: Vec<u32>,
    /// Faces left out (an index out of range, fewer than three corners).
    pub skipped_faces: usize,
    /// For each vertex, the polygon corner it was made from (empty for
    /// lines and points): how a frame of an animated mesh finds the normal
    /// each vertex takes.
    pub(crate) vertex_corner: Vec<u32>,
    /// The polygons the triangles were cut from, kept where the geometry is
    /// animated (the normals of every key frame are made from it).
    pub(crate) poly: Option<Box<PolyMesh>>,
}

impl Prim {
    pub(crate) fn empty(mode: Mode) -> Prim {
        Prim {
            mode,
            positions: Vec::new(),
            normals: Vec::new(),
            colors: Vec::new(),
            uvs: Vec::new(),
            indices: Vec::new(),
            double_sided: false,
            source_point: Vec::new(),
            skipped_faces: 0,
            vertex_corner: Vec::new(),
            poly: None,
        }
    }

    /// Triangles in the primitive (0 for lines and points).
    pub fn triangles(&self) -> usize {
        if self.mode == Mode::Triangles {
            self.indices.len() / 3
        } else {
            0
        }
    }
}

/// A per-corner attribute: `values`, and for every corner of every face
/// the value it takes (`index[c]`, `u32::MAX` for none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Attr<T> {
    pub values: Vec<T>,
    pub index: Vec<u32>,
}

impl<T> Attr<T> {
    pub fn is_some(&self) -> bool {
        !self.index.is_empty()
    }
}

/// Polygons over shared points, as VRML writes them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyMesh {
    pub points: Vec<Vec3>,
    /// The corners of every face, face after face (point indices, checked
    /// to be in range by whoever builds the mesh).
    pub corners: Vec<u32>,
    /// Where each face starts in `corners`, and one past the last face.
    pub face_starts: Vec<usize>,
    pub normals: Attr<Vec3>,
    pub colors: Attr<Vec3>,
    /// Texture coordinates in VRML's convention (t up).
    pub uvs: Attr<Vec2>,
    pub crease_angle: f32,
    pub ccw: bool,
    pub solid: bool,
    pub skipped_faces: usize,
}

impl PolyMesh {
    pub fn new(points: Vec<Vec3>) -> PolyMesh {
        PolyMesh {
            points,
            face_starts: vec![0],
            ccw: true,
            solid: true,
            ..PolyMesh::default()
        }
    }

    /// Adds one face by its point indices.
    pub fn face(&mut self, corners: impl IntoIterator<Item = u32>) {
        self.corners.extend(corners);
        self.face_starts.push(self.corners.len());
    }

    pub fn faces(&self) -> usize {
        self.face_starts.len() - 1
    }

    fn face_range(&self, f: usize) -> std::ops::Range<usize> {
        self.face_starts[f]..self.face_starts[f + 1]
    }
}

/// Newell's normal of a polygon: its orientation as written, length twice
/// its area (zero for a polygon with none).
fn newell(points: impl Iterator<Item = Vec3> + Clone) -> Vec3 {
    let mut n = Vec3::ZERO;
    let mut it = points.clone().peekable();
    let first = it.peek().copied();
    while let Some(p) = it.next() {
        let q = it.peek().copied().or(first).unwrap_or(p);
        n += Vec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    n
}

fn unit_or_up(v: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n == Vec3::ZERO || !n.is_finite() {
        Vec3::Y
    } else {
        n
    }
}

/// How many faces one point may gather before normals are smoothed by
/// clusters (each face joins the first cluster within the crease angle of
/// its first face) instead of face by face: the pairwise rule costs the
/// square of the count, and a hostile file can make every face share one
/// point.
const PAIRWISE_LIMIT: usize = 64;

/// Corner normals by VRML's creaseAngle rule: a corner takes the
/// (area-weighted) mean of the normals of the faces around its point whose
/// normal is within `crease` of its own face's.
fn crease_normals(mesh: &PolyMesh, face_normals: &[Vec3]) -> Vec<Vec3> {
    let nf = mesh.faces();
    let mut out = vec![Vec3::ZERO; mesh.corners.len()];
    if mesh.crease_angle <= 0.0 {
        for (f, &n) in face_normals.iter().enumerate() {
            for c in mesh.face_range(f) {
                out[c] = unit_or_up(n);
            }
        }
        return out;
    }
    // The corners of every point.
    let mut start = vec![0u32; mesh.points.len() + 1];
    for &p in &mesh.corners {
        start[p as usize + 1] += 1;
    }
    for i in 0..mesh.points.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![(0u32, 0u32); mesh.corners.len()];
    for f in 0..nf {
        for c in mesh.face_range(f) {
            let p = mesh.corners[c] as usize;
            around[fill[p] as usize] = (c as u32, f as u32);
            fill[p] += 1;
        }
    }
    let cos_crease = mesh.crease_angle.min(std::f32::consts::PI).cos();
    let smooth_all = mesh.crease_angle >= std::f32::consts::PI;
    let dir: Vec<Vec3> = face_normals.iter().map(|n| n.normalize_or_zero()).collect();
    for p in 0..mesh.points.len() {
        let ring = &around[start[p] as usize..start[p + 1] as usize];
        if smooth_all {
            let sum: Vec3 = ring.iter().map(|&(_, f)| face_normals[f as usize]).sum();
            for &(c, f) in ring {
                out[c as usize] = unit_or(sum, face_normals[f as usize]);
            }
        } else if ring.len() <= PAIRWISE_LIMIT {
            for &(c, f) in ring {
                let own = dir[f as usize];
                let sum: Vec3 = ring
                    .iter()
                    .filter(|&&(_, g)| g == f || own.dot(dir[g as usize]) >= cos_crease)
                    .map(|&(_, g)| face_normals[g as usize])
                    .sum();
                out[c as usize] = unit_or(sum, face_normals[f as usize]);
            }
        } else {
            let mut seeds: Vec<(Vec3, Vec3)> = Vec::new();
            let mut which = Vec::with_capacity(ring.len());
            for &(_, f) in ring {
                let own = dir[f as usize];
                let k = match seeds.iter().position(|s| s.0.dot(own) >= cos_crease) {
                    Some(k) => k,
                    None => {
                        seeds.push((own, Vec3::ZERO));
                        seeds.len() - 1
                    }
                };
                seeds[k].1 += face_normals[f as usize];
                which.push(k);
            }
            for (&(c, f), &k) in ring.iter().zip(&which) {
                out[c as usize] = unit_or(seeds[k].1, face_normals[f as usize]);
            }
        }
    }
    out
}

fn unit_or(v: Vec3, fallback: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n == Vec3::ZERO || !n.is_finite() {
        unit_or_up(fallback)
    } else {
        n
    }
}

/// Cuts a face into triangles (corner numbers within the face), wound like
/// the face: a triangle as it is, a convex quad by its shorter diagonal,
/// anything else through `fat`'s constrained Delaunay triangulator.
fn cut(points: &[Vec3]) -> Vec<[usize; 3]> {
    match points.len() {
        0..=2 => Vec::new(),
        3 => vec![[0, 1, 2]],
        4 if convex_quad(points) => {
            if points[0].distance_squared(points[2]) <= points[1].distance_squared(points[3]) {
                vec![[0, 1, 2], [0, 2, 3]]
            } else {
                vec![[0, 1, 3], [1, 2, 3]]
            }
        }
        _ => fat::import::triangulate::triangulate_polygon(points).unwrap_or_default(),
    }
}

fn convex_quad(p: &[Vec3]) -> bool {
    let n = newell(p.iter().copied());
    if n.length_squared() == 0.0 {
        return false;
    }
    (0..4).all(|i| {
        let a = p[i];
        let b = p[(i + 1) % 4];
        let c = p[(i + 2) % 4];
        (b - a).cross(c - b).dot(n) > 0.0
    })
}

/// The mesh as one indexed triangle primitive: faces triangulated, normals
/// generated by the crease angle where none are given, `ccw FALSE` turned
/// into glTF's counter-clockwise fronts, corners that agree in every
/// attribute merged into one vertex.
pub fn triangles(mesh: &PolyMesh) -> Prim {
    let nf = mesh.faces();
    let mut prim = Prim::empty(Mode::Triangles);
    prim.double_sided = !mesh.solid;
    prim.skipped_faces = mesh.skipped_faces;
    let normals = corner_normals(mesh);
    let has_colors = mesh.colors.is_some();
    let has_uvs = mesh.uvs.is_some();
    let mut seen: HashMap<(u32, [u32; 3], u32, u32), u32> = HashMap::new();
    let mut corner_vertex = vec![0u32; mesh.corners.len()];
    for (c, &p) in mesh.corners.iter().enumerate() {
        let n = normals[c];
        let col = if has_colors {
            mesh.colors.index[c]
        } else {
            u32::MAX
        };
        let uv = if has_uvs { mesh.uvs.index[c] } else { u32::MAX };
        let key = (p, n.to_array().map(f32::to_bits), col, uv);
        let next = prim.positions.len() as u32;
        let v = *seen.entry(key).or_insert(next);
        if v == next {
            prim.positions.push(mesh.points[p as usize]);
            prim.normals.push(n);
            prim.source_point.push(p);
            prim.vertex_corner.push(c as u32);
            if has_colors {
                let c = mesh
                    .colors
                    .values
                    .get(col as usize)
                    .copied()
                    .unwrap_or(Vec3::ONE);
                prim.colors.push(c);
            }
            if has_uvs {
                let t = mesh
                    .uvs
                    .values
                    .get(uv as usize)
                    .copied()
                    .unwrap_or(Vec2::ZERO);
                prim.uvs.push(Vec2::new(t.x, 1.0 - t.y));
            }
        }
        corner_vertex[c] = v;
    }
    let mut pts = Vec::new();
    for f in 0..nf {
        let r = mesh.face_range(f);
        pts.clear();
        pts.extend(
            mesh.corners[r.clone()]
                .iter()
                .map(|&p| mesh.points[p as usize]),
        );
        for t in cut(&pts) {
            let [a, b, c] = t.map(|k| corner_vertex[r.start + k]);
            if mesh.ccw {
                prim.indices.extend([a, b, c]);
            } else {
                prim.indices.extend([a, c, b]);
            }
        }
    }
    prim
}

/// The normal of every corner: the mesh's own `normal` values where it has
/// them, otherwise VRML's creaseAngle rule over the faces as the points
/// place them (so a key frame of a morph gets the normals it would have).
pub(crate) fn corner_normals(mesh: &PolyMesh) -> Vec<Vec3> {
    let nf = mesh.faces();
    let face_normals: Vec<Vec3> = (0..nf)
        .map(|f| {
            let n = newell(
                mesh.corners[mesh.face_range(f)]
                    .iter()
                    .map(|&p| mesh.points[p as usize]),
            );
            if mesh.ccw { n } else { -n }
        })
        .collect();
    if mesh.normals.is_some() {
        mesh.normals
            .index
            .iter()
            .enumerate()
            .map(|(c, &i)| match mesh.normals.values.get(i as usize) {
                Some(&n) => unit_or(n, Vec3::Y),
                None => unit_or_up(face_normals[face_of(mesh, c)]),
            })
            .collect()
    } else {
        crease_normals(mesh, &face_normals)
    }
}

/// The normal each vertex of `prim` has in one key frame of an animated
/// mesh: from the frame's points by the mesh's normal rule, or from the
/// frame's normal values. `None` for a primitive without its polygons.
pub(crate) fn frame_normals(
    prim: &Prim,
    points: Option<&[Vec3]>,
    normal_values: Option<&[Vec3]>,
) -> Option<Vec<Vec3>> {
    let poly = prim.poly.as_deref()?;
    let mut mesh = poly.clone();
    if let Some(p) = points {
        let n = mesh.points.len();
        if p.len() < n {
            return None;
        }
        mesh.points.copy_from_slice(&p[..n]);
    }
    if let Some(n) = normal_values {
        mesh.normals.values = n.to_vec();
    }
    let normals = corner_normals(&mesh);
    Some(
        prim.vertex_corner
            .iter()
            .map(|&c| normals[c as usize])
            .collect(),
    )
}

fn face_of(mesh: &PolyMesh, corner: usize) -> usize {
    mesh.face_starts.partition_point(|&s| s <= corner) - 1
}

/// VRML's default texture coordinates of an IndexedFaceSet or Extrusion
/// cap without any: `s` runs 0 to 1 along the bounding box's largest
/// dimension, `t` along the second largest, from 0 to its share of the
/// largest (ISO/IEC 14772-1 6.23).
pub fn default_uvs(points: &[Vec3]) -> Vec<Vec2> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for &p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let size = (hi - lo).max(Vec3::ZERO);
    let mut axes = [0usize, 1, 2];
    // Largest first; ties keep X before Y before Z, as the standard says.
    axes.sort_by(|&a, &b| size[b].total_cmp(&size[a]));
    let (s, t) = (axes[0], axes[1]);
    let big = if size[s] > 0.0 { size[s] } else { 1.0 };
    points
        .iter()
        .map(|p| Vec2::new((p[s] - lo[s]) / big, (p[t] - lo[t]) / big))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> PolyMesh {
        let mut m = PolyMesh::new(vec![
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(0., 1., 0.),
        ]);
        m.face([0, 1, 2, 3]);
        m
    }

    #[test]
    fn a_quad_is_two_triangles_facing_its_written_side() {
        let p = triangles(&square());
        assert_eq!(p.triangles(), 2);
        assert_eq!(p.positions.len(), 4);
        assert!(p.normals.iter().all(|n| *n == Vec3::Z));
        let mut cw = square();
        cw.ccw = false;
        let q = triangles(&cw);
        assert!(q.normals.iter().all(|n| *n == -Vec3::Z));
        // Reversed winding: the first triangle's geometric normal is -Z too.
        let [a, b, c] = [q.indices[0], q.indices[1], q.indices[2]].map(|i| q.positions[i as usize]);
        assert!((b - a).cross(c - a).z < 0.0);
    }

    #[test]
    fn crease_angle_splits_a_cube_edge_and_smooths_a_flat_fold() {
        // Two faces folded by 90 degrees along the edge 1-2.
        let mut m = PolyMesh::new(vec![
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(0., 1., 0.),
            Vec3::new(1., 0., -1.),
            Vec3::new(1., 1., -1.),
        ]);
        m.face([0, 1, 2, 3]);
        m.face([1, 4, 5, 2]);
        m.crease_angle = 0.5;
        assert_eq!(triangles(&m).positions.len(), 8, "hard edge: split");
        m.crease_angle = 1.6;
        let smooth = triangles(&m);
        assert_eq!(smooth.positions.len(), 6, "within the crease angle: shared");
        let edge = smooth.source_point.iter().position(|&p| p == 1).unwrap();
        let n = smooth.normals[edge];
        assert!(
            (n - Vec3::new(1., 0., 1.).normalize()).length() < 1e-6,
            "{n}"
        );
    }

    #[test]
    fn a_concave_polygon_stays_inside_its_outline() {
        let mut m = PolyMesh::new(
            [[2., 1.], [1., 1.], [1., 2.], [0., 2.], [0., 0.], [2., 0.]]
                .map(|[x, y]| Vec3::new(x, y, 0.))
                .to_vec(),
        );
        m.face(0..6);
        let p = triangles(&m);
        assert_eq!(p.triangles(), 4);
        let area: f32 = p
            .indices
            .chunks(3)
            .map(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| p.positions[i as usize]);
                (b - a).cross(c - a).z / 2.0
            })
            .sum();
        assert_eq!(area, 3.0);
    }

    #[test]
    fn default_texture_coordinates_follow_the_largest_dimension() {
        let uv = default_uvs(&[Vec3::new(0., 0., 0.), Vec3::new(4., 2., 0.)]);
        assert_eq!(uv, [Vec2::new(0., 0.), Vec2::new(1., 0.5)]);
    }
}
