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
    /// lines and points, and for geometry no interpolator animates): how a
    /// frame of an animated mesh finds the normal each vertex takes.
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
    /// Where each face starts in `corners`, and one past the last face
    /// (`u32`: the vertex budget keeps the corners far below 2^32).
    pub face_starts: Vec<u32>,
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
        self.face_starts.push(self.corners.len() as u32);
    }

    pub fn faces(&self) -> usize {
        self.face_starts.len() - 1
    }

    fn face_range(&self, f: usize) -> std::ops::Range<usize> {
        self.face_starts[f] as usize..self.face_starts[f + 1] as usize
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
        n += newell_term(p, q);
    }
    n
}

/// Newell's term of the edge from `p` to `q`.
#[inline(always)]
fn newell_term(p: Vec3, q: Vec3) -> Vec3 {
    Vec3::new(
        (p.y - q.y) * (p.z + q.z),
        (p.z - q.z) * (p.x + q.x),
        (p.x - q.x) * (p.y + q.y),
    )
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

/// The normal of each corner, worked out point by point when the rule is
/// set up and held once per point where all the point's corners agree (a
/// smooth surface: every point of a 2M-triangle grid), per corner only
/// where they differ: a `Vec3` for each of a 2M-triangle grid's 6M corners
/// (72 MB) was the largest allocation of a conversion. A corner's normal
/// depends only on its point and its face (VRML's creaseAngle rule looks
/// at the faces around the point), so nothing is lost.
pub(crate) struct CornerNormals<'m> {
    corners: &'m [u32],
    rule: NormalRule<'m>,
}

enum NormalRule<'m> {
    /// The mesh's own `normal` values (by the mesh's normal index), the
    /// face's normal where an index is out of range.
    Given {
        index: &'m [u32],
        values: &'m [Vec3],
        face_normals: Vec<Vec3>,
    },
    /// `creaseAngle` 0: every corner takes its face's normal.
    Flat(Vec<Vec3>),
    /// `creaseAngle` π or more: every corner takes the summed normal of
    /// the faces around its point, summed once per point (per corner, a
    /// point shared by a million faces would cost a million squared).
    Smooth {
        sum: Vec<Vec3>,
        face_normals: Vec<Vec3>,
    },
    Crease(PointNormals),
}

/// The creaseAngle normals by point: where each point's entries start in
/// `entries`, and one past the last point. A point whose corners all take
/// one normal has one entry (face `u32::MAX`); any other point has an entry
/// per corner, (face, normal) in face order.
struct PointNormals {
    start: Vec<u32>,
    entries: Vec<(u32, Vec3)>,
}

/// The faces around every point, in face order: what the creaseAngle rule
/// looks at. The same for every key frame of a morph (only the points
/// move), so made once for all of them.
pub(crate) struct Rings {
    /// Where each point's faces start in `around`, and one past the last.
    start: Vec<u32>,
    around: Vec<u32>,
}

impl Rings {
    fn new(mesh: &PolyMesh, np: usize) -> Rings {
        // A counting sort by point.
        let mut start = vec![0u32; np + 1];
        for &p in &mesh.corners {
            start[p as usize + 1] += 1;
        }
        for i in 0..np {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut around = vec![0u32; mesh.corners.len()];
        for f in 0..mesh.faces() {
            for &p in &mesh.corners[mesh.face_range(f)] {
                let slot = &mut fill[p as usize];
                around[*slot as usize] = f as u32;
                *slot += 1;
            }
        }
        Rings { start, around }
    }
}

/// Newell's normal of every face (area-weighted, as written or flipped by
/// `ccw FALSE`), of the faces as `points` place them.
fn face_normals(mesh: &PolyMesh, points: &[Vec3]) -> Vec<Vec3> {
    (0..mesh.faces())
        .map(|f| {
            let corners = &mesh.corners[mesh.face_range(f)];
            let n = match *corners {
                // A triangle (most faces): Newell's sum written out, the same
                // terms added in the same order, so the same bits.
                [a, b, c] => {
                    let [a, b, c] = [a, b, c].map(|p| points[p as usize]);
                    Vec3::ZERO + newell_term(a, b) + newell_term(b, c) + newell_term(c, a)
                }
                _ => newell(corners.iter().map(|&p| points[p as usize])),
            };
            if mesh.ccw { n } else { -n }
        })
        .collect()
}

impl<'m> CornerNormals<'m> {
    pub(crate) fn new(mesh: &'m PolyMesh) -> CornerNormals<'m> {
        CornerNormals::with(mesh, &mesh.points, &mesh.normals.values, &mut None)
    }

    /// The normals of `mesh` with its points moved to `points` and its
    /// normal values replaced by `normal_values` (a key frame of a morph),
    /// without a copy of the mesh; `rings` is made on first use and kept
    /// for the next frame.
    pub(crate) fn with(
        mesh: &'m PolyMesh,
        points: &[Vec3],
        normal_values: &'m [Vec3],
        rings: &mut Option<Rings>,
    ) -> CornerNormals<'m> {
        let fnorm = face_normals(mesh, points);
        let rule = if mesh.normals.is_some() {
            NormalRule::Given {
                index: &mesh.normals.index,
                values: normal_values,
                face_normals: fnorm,
            }
        } else if mesh.crease_angle <= 0.0 {
            NormalRule::Flat(fnorm)
        } else if mesh.crease_angle >= std::f32::consts::PI {
            let mut sum = vec![Vec3::ZERO; points.len()];
            for (f, &n) in fnorm.iter().enumerate() {
                for &p in &mesh.corners[mesh.face_range(f)] {
                    sum[p as usize] += n;
                }
            }
            NormalRule::Smooth {
                sum,
                face_normals: fnorm,
            }
        } else {
            NormalRule::Crease(point_normals(mesh, rings, &fnorm, points.len()))
        };
        CornerNormals {
            corners: &mesh.corners,
            rule,
        }
    }

    /// The normal (unit length) of corner `c`, which belongs to face `f`.
    pub(crate) fn get(&self, c: usize, f: usize) -> Vec3 {
        match &self.rule {
            NormalRule::Given {
                index,
                values,
                face_normals,
            } => match values.get(index[c] as usize) {
                Some(&n) => unit_or(n, Vec3::Y),
                None => unit_or_up(face_normals[f]),
            },
            NormalRule::Flat(face_normals) => unit_or_up(face_normals[f]),
            NormalRule::Smooth { sum, face_normals } => {
                unit_or(sum[self.corners[c] as usize], face_normals[f])
            }
            NormalRule::Crease(k) => {
                let p = self.corners[c] as usize;
                let own = &k.entries[k.start[p] as usize..k.start[p + 1] as usize];
                match own {
                    [(u32::MAX, n)] => *n,
                    _ => {
                        let at = own.partition_point(|&(g, _)| (g as usize) < f);
                        own.get(at).map_or(Vec3::Y, |&(_, n)| n)
                    }
                }
            }
        }
    }
}

/// The normal of every point whose faces certainly all lie within the crease
/// angle of each other, found in one pass over the faces, without the rings:
/// every face's direction within half the angle (less a margin) of the
/// point's first face's, so any two within the angle (less twice the margin,
/// far more than the rounding of a dot product). Such a point's normal is
/// its faces' normals summed in face order, the sum the ring rule makes, so
/// the same bits. `Vec3::ZERO` for any other point (a crease near it, a
/// degenerate face, no face): the rings decide those. `None` for a crease
/// angle within 0.1 of 0 or of pi, where the margin would not hold.
fn certainly_smooth(mesh: &PolyMesh, fnorm: &[Vec3], np: usize) -> Option<Vec<Vec3>> {
    const MARGIN: f32 = 0.01;
    let angle = mesh.crease_angle;
    if !(0.1..=std::f32::consts::PI - 0.1).contains(&angle) {
        return None;
    }
    let cos_half = (angle / 2.0 - MARGIN).cos();
    let mut sums = vec![Vec3::ZERO; np];
    let mut first = vec![Vec3::ZERO; np];
    let mut unsure = vec![false; np];
    for (f, &n) in fnorm.iter().enumerate() {
        let dir = n.normalize_or_zero();
        for &p in &mesh.corners[mesh.face_range(f)] {
            let p = p as usize;
            sums[p] += n;
            if dir == Vec3::ZERO {
                unsure[p] = true;
            } else if first[p] == Vec3::ZERO {
                first[p] = dir;
            } else if first[p].dot(dir) < cos_half {
                unsure[p] = true;
            }
        }
    }
    for (p, sum) in sums.iter_mut().enumerate() {
        let n = sum.normalize_or_zero();
        *sum = if unsure[p] || first[p] == Vec3::ZERO || !n.is_finite() {
            Vec3::ZERO
        } else {
            n
        };
    }
    Some(sums)
}

/// VRML's creaseAngle rule, point by point: a corner takes the
/// (area-weighted) sum of the normals of the faces around its point whose
/// direction is within the crease angle of its own face's, made unit.
/// `rings` is made when a point needs it (not every point is
/// [`certainly_smooth`]) and kept for the next key frame.
fn point_normals(
    mesh: &PolyMesh,
    rings: &mut Option<Rings>,
    fnorm: &[Vec3],
    np: usize,
) -> PointNormals {
    let smooth = certainly_smooth(mesh, fnorm, np);
    point_normals_with(mesh, rings, fnorm, np, smooth)
}

/// [`point_normals`] with the points `smooth` gives a normal to taken from
/// it, all others (all, for `None`) from the rings.
fn point_normals_with(
    mesh: &PolyMesh,
    rings: &mut Option<Rings>,
    fnorm: &[Vec3],
    np: usize,
    smooth: Option<Vec<Vec3>>,
) -> PointNormals {
    let mut start = Vec::with_capacity(np + 1);
    start.push(0u32);
    let cos_crease = mesh.crease_angle.min(std::f32::consts::PI).cos();
    let mut entries = Vec::with_capacity(np);
    let (mut dirs, mut ring_normals) = (Vec::new(), Vec::new());
    for p in 0..np {
        if let Some(&n) = smooth.as_ref().map(|s| &s[p]).filter(|n| **n != Vec3::ZERO) {
            entries.push((u32::MAX, n));
            start.push(entries.len() as u32);
            continue;
        }
        // Made on the first point that needs them, kept for a morph's next frame.
        let rings = rings.get_or_insert_with(|| Rings::new(mesh, np));
        let ring = &rings.around[rings.start[p] as usize..rings.start[p + 1] as usize];
        ring_normals.clear();
        if ring.len() <= PAIRWISE_LIMIT {
            dirs.clear();
            dirs.extend(ring.iter().map(|&g| fnorm[g as usize].normalize_or_zero()));
            // The common case, a smooth surface: every face within the
            // crease angle of every other, so every corner sums the whole
            // ring (in the same order, so to the same bits).
            let all_within = ring.iter().zip(&dirs).enumerate().all(|(i, (&f, &own))| {
                ring[i + 1..]
                    .iter()
                    .zip(&dirs[i + 1..])
                    .all(|(&g, &d)| g == f || own.dot(d) >= cos_crease)
            });
            if all_within {
                let sum: Vec3 = ring.iter().map(|&g| fnorm[g as usize]).sum();
                let n = sum.normalize_or_zero();
                if n != Vec3::ZERO && n.is_finite() {
                    entries.push((u32::MAX, n));
                    start.push(entries.len() as u32);
                    continue;
                }
            }
            for (i, &f) in ring.iter().enumerate() {
                let own = dirs[i];
                let sum: Vec3 = ring
                    .iter()
                    .zip(&dirs)
                    .filter(|&(&g, &d)| g == f || own.dot(d) >= cos_crease)
                    .map(|(&g, _)| fnorm[g as usize])
                    .sum();
                ring_normals.push((f, unit_or(sum, fnorm[f as usize])));
            }
        } else {
            clustered(ring, fnorm, cos_crease, &mut ring_normals);
        }
        let bits = |n: Vec3| n.to_array().map(f32::to_bits);
        match ring_normals.first() {
            Some(&(_, n)) if ring_normals.iter().all(|&(_, m)| bits(m) == bits(n)) => {
                entries.push((u32::MAX, n));
            }
            _ => entries.extend_from_slice(&ring_normals),
        }
        // In range: there are no more entries than corners.
        start.push(entries.len() as u32);
    }
    entries.shrink_to_fit();
    PointNormals { start, entries }
}

/// The normals around a point with many faces: each face joins the first
/// cluster whose seed (the first face of the cluster) is within the crease
/// angle of its own, and takes the cluster's summed normal; one pass, so a
/// point shared by a million faces costs a million steps times the clusters.
fn clustered(ring: &[u32], face_normals: &[Vec3], cos_crease: f32, out: &mut Vec<(u32, Vec3)>) {
    let mut seeds: Vec<(Vec3, Vec3)> = Vec::new();
    let mut which = Vec::with_capacity(ring.len());
    for &f in ring {
        let own = face_normals[f as usize].normalize_or_zero();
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
    out.extend(
        ring.iter()
            .zip(&which)
            .map(|(&f, &k)| (f, unit_or(seeds[k].1, face_normals[f as usize]))),
    );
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
/// the face, into `out` (cleared first; reused from face to face, so the
/// common triangles and quads allocate nothing): a triangle as it is, a
/// convex quad by its shorter diagonal, anything else through `fat`'s
/// constrained Delaunay triangulator.
fn cut(points: &[Vec3], out: &mut Vec<[usize; 3]>) {
    out.clear();
    match points.len() {
        0..=2 => {}
        3 => out.push([0, 1, 2]),
        4 if convex_quad(points) => {
            if points[0].distance_squared(points[2]) <= points[1].distance_squared(points[3]) {
                out.extend([[0, 1, 2], [0, 2, 3]]);
            } else {
                out.extend([[0, 1, 3], [1, 2, 3]]);
            }
        }
        _ => out.extend(fat::import::triangulate::triangulate_polygon(points).unwrap_or_default()),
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

/// How many vertices made from one point are found by walking the point's
/// chain before the rest go to a hash map: one to a few in any real mesh,
/// but a hostile file can give one point a million distinct normals.
const CHAIN_LIMIT: u32 = 16;

/// The vertices made so far, found by the point they were made from: each
/// point keeps a chain of its vertices (`first`, `next`), so welding
/// corners costs two `u32` per point and vertex instead of a hash map entry
/// per vertex (a 1M-vertex grid spent a third of its conversion hashing).
struct Welder {
    /// The newest vertex of each point (`u32::MAX`: none yet).
    first: Vec<u32>,
    /// For each vertex, the next older vertex of the same point.
    next: Vec<u32>,
    /// The vertices of points whose chain is full ([`CHAIN_LIMIT`]).
    overflow: HashMap<(u32, [u32; 3], u32, u32), u32>,
}

/// The mesh as one indexed triangle primitive: faces triangulated, normals
/// generated by the crease angle where none are given, `ccw FALSE` turned
/// into glTF's counter-clockwise fronts, corners that agree in every
/// attribute merged into one vertex (numbered in the order their first
/// corner comes).
pub fn triangles(mesh: &PolyMesh) -> Prim {
    triangulate(mesh, false)
}

/// [`triangles`] for a mesh whose points or normals an interpolator moves:
/// also [`Prim::vertex_corner`], which [`frame_normals`] needs.
pub(crate) fn animated_triangles(mesh: &PolyMesh) -> Prim {
    triangulate(mesh, true)
}

fn triangulate(mesh: &PolyMesh, keep_corners: bool) -> Prim {
    let nf = mesh.faces();
    let np = mesh.points.len();
    let mut prim = Prim::empty(Mode::Triangles);
    prim.double_sided = !mesh.solid;
    prim.skipped_faces = mesh.skipped_faces;
    let normals = CornerNormals::new(mesh);
    let has_colors = mesh.colors.is_some();
    let has_uvs = mesh.uvs.is_some();
    // Each vertex's colour and texture coordinate index, to weld by.
    let (mut vertex_col, mut vertex_uv) = (Vec::new(), Vec::new());
    prim.normals.reserve(np);
    prim.source_point.reserve(np);
    if keep_corners {
        prim.vertex_corner.reserve(np);
    }
    prim.indices
        .reserve(3 * mesh.corners.len().saturating_sub(2 * nf));
    let mut weld = Welder {
        first: vec![u32::MAX; np],
        next: Vec::with_capacity(np),
        overflow: HashMap::new(),
    };
    let mut face_vertex: Vec<u32> = Vec::new();
    let mut pts = Vec::new();
    let mut tris = Vec::new();
    for f in 0..nf {
        let r = mesh.face_range(f);
        face_vertex.clear();
        for c in r.clone() {
            let p = mesh.corners[c];
            let n = normals.get(c, f);
            let bits = n.to_array().map(f32::to_bits);
            let col = if has_colors {
                mesh.colors.index[c]
            } else {
                u32::MAX
            };
            let uv = if has_uvs { mesh.uvs.index[c] } else { u32::MAX };
            let same = |v: u32| {
                let v = v as usize;
                prim.normals[v].to_array().map(f32::to_bits) == bits
                    && (!has_colors || vertex_col[v] == col)
                    && (!has_uvs || vertex_uv[v] == uv)
            };
            let mut found = None;
            let mut walked = 0;
            let mut v = weld.first[p as usize];
            while v != u32::MAX {
                if same(v) {
                    found = Some(v);
                    break;
                }
                walked += 1;
                v = weld.next[v as usize];
            }
            let key = (p, bits, col, uv);
            if found.is_none() && walked >= CHAIN_LIMIT {
                found = weld.overflow.get(&key).copied();
            }
            let v = match found {
                Some(v) => v,
                None => {
                    let v = prim.normals.len() as u32;
                    if walked < CHAIN_LIMIT {
                        weld.next.push(weld.first[p as usize]);
                        weld.first[p as usize] = v;
                    } else {
                        weld.next.push(u32::MAX);
                        weld.overflow.insert(key, v);
                    }
                    prim.normals.push(n);
                    prim.source_point.push(p);
                    if keep_corners {
                        prim.vertex_corner.push(c as u32);
                    }
                    if has_colors {
                        vertex_col.push(col);
                        let c = mesh
                            .colors
                            .values
                            .get(col as usize)
                            .copied()
                            .unwrap_or(Vec3::ONE);
                        prim.colors.push(c);
                    }
                    if has_uvs {
                        vertex_uv.push(uv);
                        let t = mesh
                            .uvs
                            .values
                            .get(uv as usize)
                            .copied()
                            .unwrap_or(Vec2::ZERO);
                        prim.uvs.push(Vec2::new(t.x, 1.0 - t.y));
                    }
                    v
                }
            };
            face_vertex.push(v);
        }
        pts.clear();
        pts.extend(
            mesh.corners[r.clone()]
                .iter()
                .map(|&p| mesh.points[p as usize]),
        );
        cut(&pts, &mut tris);
        for t in &tris {
            let [a, b, c] = t.map(|k| face_vertex[k]);
            if mesh.ccw {
                prim.indices.extend([a, b, c]);
            } else {
                prim.indices.extend([a, c, b]);
            }
        }
    }
    // The positions last, once the normals' and the welder's tables are
    // freed, so that they are not all held at once (the peak of a
    // conversion is here).
    drop((normals, weld, vertex_col, vertex_uv));
    prim.positions = prim
        .source_point
        .iter()
        .map(|&p| mesh.points[p as usize])
        .collect();
    prim
}

/// The normal of every corner: the mesh's own `normal` values where it has
/// them, otherwise VRML's creaseAngle rule over the faces as the points
/// place them (so a key frame of a morph gets the normals it would have).
#[cfg(test)]
pub(crate) fn corner_normals(mesh: &PolyMesh) -> Vec<Vec3> {
    let normals = CornerNormals::new(mesh);
    let mut out = Vec::with_capacity(mesh.corners.len());
    for f in 0..mesh.faces() {
        for c in mesh.face_range(f) {
            out.push(normals.get(c, f));
        }
    }
    out
}

/// The normal each vertex of `prim` has in one key frame of an animated
/// mesh: from the frame's points by the mesh's normal rule, or from the
/// frame's normal values. `None` for a primitive without its polygons.
pub(crate) fn frame_normals(
    prim: &Prim,
    points: Option<&[Vec3]>,
    normal_values: Option<&[Vec3]>,
    rings: &mut Option<Rings>,
) -> Option<Vec<Vec3>> {
    let mesh = prim.poly.as_deref()?;
    let points = match points {
        Some(p) if p.len() < mesh.points.len() => return None,
        Some(p) => &p[..mesh.points.len()],
        None => &mesh.points,
    };
    let values = normal_values.unwrap_or(&mesh.normals.values);
    // Only the corners a vertex was made from: a frame's normals for
    // every corner would be made and all but one per vertex dropped.
    let normals = CornerNormals::with(mesh, points, values, rings);
    Some(
        prim.vertex_corner
            .iter()
            .map(|&c| {
                let f = mesh.face_starts.partition_point(|&s| s <= c) - 1;
                normals.get(c as usize, f)
            })
            .collect(),
    )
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

    /// The one-pass smooth-point test never changes a normal: on smooth
    /// and creased surfaces, a fan past the pairwise limit, a degenerate
    /// face, a face using a point twice, an unused point and two faces
    /// just inside and just outside the crease angle, every point's
    /// entries are bit for bit those of the ring rule alone, and the fast
    /// path is taken for the smooth points.
    #[test]
    fn certainly_smooth_points_get_the_ring_rules_normals() {
        let bits = |pn: &PointNormals| {
            let e: Vec<(u32, [u32; 3])> = pn
                .entries
                .iter()
                .map(|&(f, n)| (f, n.to_array().map(f32::to_bits)))
                .collect();
            (pn.start.clone(), e)
        };
        let mut meshes = Vec::new();
        // A wavy grid (smooth) and the same grid folded along a line (a crease).
        for fold in [0.0f32, 1.5] {
            let n = 12;
            let pts = (0..n * n)
                .map(|k| {
                    let (i, j) = ((k % n) as f32 / 4.0, (k / n) as f32 / 4.0);
                    let y = 0.2 * (3.0 * i).sin() * (2.0 * j).cos() + fold * (i - 1.5).max(0.0);
                    Vec3::new(i, y, j)
                })
                .collect();
            let mut m = PolyMesh::new(pts);
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    let a = (j * n + i) as u32;
                    m.face([a, a + 1, a + 1 + n as u32]);
                    m.face([a, a + 1 + n as u32, a + n as u32]);
                }
            }
            meshes.push(m);
        }
        // A fan of 100 triangles around point 0 (a ring past the pairwise
        // limit), gently curved; point 101 unused.
        let mut pts = vec![Vec3::ZERO];
        for k in 0..=100 {
            let t = k as f32 / 100.0 * std::f32::consts::PI;
            pts.push(Vec3::new(t.cos(), 0.05 * t.sin(), t.sin()));
        }
        pts.push(Vec3::new(5.0, 5.0, 5.0));
        let mut fan = PolyMesh::new(pts);
        for k in 1..=100u32 {
            fan.face([0, k, k + 1]);
        }
        // A degenerate face and a face with a point twice.
        fan.face([1, 2, 1]);
        fan.face([3, 4, 3, 5]);
        meshes.push(fan);
        // Two faces meeting at an angle just inside and just outside 0.5.
        for angle in [0.5f32 - 2e-3, 0.5 - 2e-5, 0.5 + 2e-5] {
            let mut m = PolyMesh::new(vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(-angle.cos(), angle.sin(), 0.0),
            ]);
            m.face([0, 1, 2]);
            m.face([0, 3, 1]);
            meshes.push(m);
        }
        // Three faces at point 0 tilted 0, +0.4 and -0.4 from the first:
        // each within 0.5 of the first, but the last two 0.8 apart.
        let mut pts = vec![Vec3::ZERO];
        let mut m = PolyMesh::new(Vec::new());
        for t in [0.0f32, 0.4, -0.4] {
            let k = pts.len() as u32;
            pts.push(Vec3::X);
            pts.push(Vec3::new(0.0, t.sin(), t.cos()));
            m.face([0, k, k + 1]);
        }
        m.points = pts;
        meshes.push(m);
        let mut fast = 0;
        for (k, mut m) in meshes.into_iter().enumerate() {
            for crease in [0.5f32, 1.0, 2.5] {
                m.crease_angle = crease;
                let fnorm = face_normals(&m, &m.points);
                let np = m.points.len();
                let smooth = certainly_smooth(&m, &fnorm, np).unwrap();
                fast += smooth.iter().filter(|n| **n != Vec3::ZERO).count();
                let with = point_normals_with(&m, &mut None, &fnorm, np, Some(smooth));
                let rings_only = point_normals_with(&m, &mut None, &fnorm, np, None);
                assert_eq!(bits(&with), bits(&rings_only), "mesh {k}, crease {crease}");
            }
        }
        assert!(fast > 400, "the fast path was taken for {fast} points");
    }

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

    /// A fan of `n` triangles around point 0, each tilted its own way, so
    /// that with creaseAngle 0 point 0 makes `n` vertices: past the
    /// welder's chain limit.
    fn tilted_fan(n: usize) -> PolyMesh {
        let mut points = vec![Vec3::ZERO];
        for i in 0..=n {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            points.push(Vec3::new(a.cos(), a.sin(), 0.1 * i as f32));
        }
        let mut m = PolyMesh::new(points);
        for i in 0..n as u32 {
            m.face([0, i + 1, i + 2]);
        }
        m
    }

    /// VRML's creaseAngle rule corner by corner, as plainly as it reads:
    /// the reference the point-by-point tables are held to.
    fn crease_by_corner(m: &PolyMesh) -> Vec<Vec3> {
        let fnorm = face_normals(m, &m.points);
        let cos = m.crease_angle.cos();
        let mut out = Vec::new();
        for f in 0..m.faces() {
            for c in m.face_range(f) {
                let p = m.corners[c];
                let own = fnorm[f].normalize_or_zero();
                let sum: Vec3 = (0..m.faces())
                    .flat_map(|g| m.corners[m.face_range(g)].iter().map(move |&q| (g, q)))
                    .filter(|&(g, q)| {
                        q == p && (g == f || own.dot(fnorm[g].normalize_or_zero()) >= cos)
                    })
                    .map(|(g, _)| fnorm[g])
                    .sum();
                out.push(unit_or(sum, fnorm[f]));
            }
        }
        out
    }

    #[test]
    fn crease_normals_by_point_agree_with_the_rule_by_corner() {
        // A fan whose faces tilt apart (the hub's corners differ) and a
        // flat strip (its corners agree: one normal a point).
        let mut strip = PolyMesh::new(
            (0..8)
                .map(|i| Vec3::new((i / 2) as f32, (i % 2) as f32, 0.0))
                .collect(),
        );
        for i in 0..3u32 {
            strip.face([2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1]);
        }
        for (mut m, crease) in [(tilted_fan(12), 0.3), (tilted_fan(12), 1.2), (strip, 0.5)] {
            m.crease_angle = crease;
            let want = crease_by_corner(&m);
            let got = corner_normals(&m);
            let bits = |v: &[Vec3]| {
                v.iter()
                    .map(|n| n.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got), bits(&want), "crease {crease}");
            if crease == 0.3 {
                // Point 0 is every face's first corner: its corners differ.
                let hub: Vec<Vec3> = (0..m.faces()).map(|f| got[m.face_range(f).start]).collect();
                assert!(
                    hub.windows(2).any(|w| w[0] != w[1]),
                    "the hub is a mixed point"
                );
            }
        }
    }

    #[test]
    fn frame_normals_with_the_rings_kept_agree_with_each_frame_alone() {
        let mut m = tilted_fan(12);
        m.crease_angle = 0.6;
        let mut prim = animated_triangles(&m);
        prim.poly = Some(Box::new(m.clone()));
        let frames: Vec<Vec<Vec3>> = (0..3)
            .map(|k| {
                m.points
                    .iter()
                    .map(|p| *p + Vec3::new(0.0, 0.0, 0.2 * k as f32 * p.x))
                    .collect()
            })
            .collect();
        let mut rings = None;
        for frame in &frames {
            let kept = frame_normals(&prim, Some(frame), None, &mut rings).unwrap();
            let alone = frame_normals(&prim, Some(frame), None, &mut None).unwrap();
            let mut moved = m.clone();
            moved.points = frame.clone();
            let by_corner = crease_by_corner(&moved);
            let want: Vec<Vec3> = prim
                .vertex_corner
                .iter()
                .map(|&c| by_corner[c as usize])
                .collect();
            assert_eq!(kept, alone);
            assert_eq!(kept, want);
        }
        assert!(rings.is_some(), "the rings are kept for the next frame");
    }

    #[test]
    fn welding_agrees_with_a_hash_map_past_the_chain_limit() {
        for (n, crease) in [(8, 0.0), (200, 0.0), (200, 0.5), (200, 3.2)] {
            let mut m = tilted_fan(n);
            m.crease_angle = crease;
            let p = triangles(&m);
            // The weld as a plain map from (point, normal) to the vertex,
            // numbered in corner order.
            let normals = corner_normals(&m);
            let mut seen = HashMap::new();
            let mut want = Vec::new();
            for (c, &pt) in m.corners.iter().enumerate() {
                let key = (pt, normals[c].to_array().map(f32::to_bits));
                let next = seen.len() as u32;
                want.push(*seen.entry(key).or_insert(next));
            }
            assert_eq!(p.positions.len(), seen.len(), "n {n} crease {crease}");
            assert_eq!(p.indices, want, "n {n} crease {crease}");
            for (v, &pt) in p.source_point.iter().enumerate() {
                assert_eq!(p.positions[v], m.points[pt as usize]);
            }
        }
        let flat = triangles(&tilted_fan(200));
        let hub = flat.source_point.iter().filter(|&&p| p == 0).count();
        assert_eq!(hub, 200, "every face its own normal at the hub");
    }

    #[test]
    fn default_texture_coordinates_follow_the_largest_dimension() {
        let uv = default_uvs(&[Vec3::new(0., 0., 0.), Vec3::new(4., 2., 0.)]);
        assert_eq!(uv, [Vec2::new(0., 0.), Vec2::new(1., 0.5)]);
    }
}
