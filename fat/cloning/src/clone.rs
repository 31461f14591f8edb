//! The cloning itself: alignment, the source triangulations, the weights
//! of every target vertex, and the tables built from them.

use std::collections::{BTreeMap, BTreeSet, HashSet};

use fat::{FaceAnimationTable, FaceModel, FeaturePoint, MeshTable, TransformRole, TransformTable};
use glam::{Mat3, Vec2, Vec3};

use crate::error::{CloneError, Which};
use crate::smooth;
use crate::space::{Layer, Line, Prepared, Side, across, transform_worlds};
use crate::surface::{Hit, Surface};
use crate::tri::Tri;

/// A face with the cloned tables, and what was done.
#[derive(Clone, Debug)]
pub struct Cloned {
    /// The target's geometry, FDP and transforms with the cloned FATs.
    pub model: FaceModel,
    /// What the cloning made and left out.
    pub report: CloneReport,
}

/// What [`clone_face`] made.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CloneReport {
    /// FATs written (one per source FAT that moves something on the target).
    pub fats: usize,
    /// Mesh tables written.
    pub mesh_tables: usize,
    /// Transform tables written.
    pub transform_tables: usize,
    /// Target vertices that some table moves.
    pub moved_vertices: usize,
    /// What was left out, and why.
    pub notes: Vec<String>,
}

/// One source vertex at a point of a triangulation.
#[derive(Clone, Copy, Debug)]
struct SourceVertex {
    global: u32,
    side: Side,
    norm: Vec3,
}

/// How close (normalised units, about an eye separation) a target point
/// must be to the source's surface for the surface to give its motion.
const NEAR_SURFACE: f32 = 0.05;

/// How much farther (normalised units) the nearest triangle of a vertex's
/// own side of a lip or lid line may be than the nearest of any side,
/// besides twice as far: where the lips touch, both lips' triangles are at
/// the same distance (and the own side's is taken), but a triangle that
/// spans the line at a mouth or eye corner is the surface itself there.
const SIDE_SLACK: f32 = 1e-4;

/// How far outside the source's hull in the alignment space (radians /
/// normalised heights) its border motion fades to nothing.
const FADE_OUTSIDE: f32 = 0.35;

/// The source's vertices, flat over its meshes.
struct Flat {
    norm: Vec<Vec3>,
    side: Vec<Side>,
    /// Whether the faces coincide in the normalised space (every common
    /// feature point within [`NEAR_SURFACE`]): only then is the nearest
    /// point of the source's surface the same place on the face, and the
    /// fold fallback used. Between differently shaped faces a switch from
    /// the 2D triangle to the 3D surface would tear neighbouring vertices
    /// apart.
    coincide: bool,
}

/// The triangulated source vertices of one layer.
struct Layered {
    tri: Tri,
    copies: Vec<Vec<SourceVertex>>,
    surface: Surface,
}

impl Layered {
    /// The source vertices and weights a target vertex takes its motion
    /// from: at `p` in the alignment space, on side `side`; `norm` is its
    /// aligned position in the normalised space. Returns the share of the
    /// weights that comes from the source's surface (0 to 1).
    fn weights(
        &self,
        flat: &Flat,
        p: Vec2,
        side: Side,
        norm: Vec3,
        scratch: &mut Vec<(usize, f32)>,
        out: &mut Vec<(u32, f32)>,
    ) -> f32 {
        if !flat.coincide {
            self.weights_2d(p, side, norm, scratch, out);
            return 0.0;
        }
        // Where the faces coincide (the same face remeshed, or very alike)
        // the nearest point of the source's own surface is the same place
        // on the face, and its barycentric mix reproduces the source's
        // motion there exactly; the projection cannot, where it folds
        // (under the nose and chin, inside the lips, behind the lids, the
        // tongue, the neck seen edge-on). Elsewhere the nearest point in
        // 3D could be on any part of a differently shaped face, so the 3D
        // weights fade into the 2D ones between NEAR_SURFACE / 5 and
        // NEAR_SURFACE from the surface: no switch tears neighbours apart.
        let Some(hit) = self.nearest_on_side(flat, side, norm) else {
            self.weights_2d(p, side, norm, scratch, out);
            return 0.0;
        };
        let inner = 0.2 * NEAR_SURFACE;
        let k = ((NEAR_SURFACE - hit.distance) / (NEAR_SURFACE - inner)).clamp(0.0, 1.0);
        if k < 1.0 {
            self.weights_2d(p, side, norm, scratch, out);
        } else {
            out.clear();
        }
        if k <= 0.0 {
            return 0.0;
        }
        for x in out.iter_mut() {
            x.1 *= 1.0 - k;
        }
        out.extend(
            hit.corners
                .into_iter()
                .zip(hit.weights)
                .map(|(g, w)| (g, w * k)),
        );
        out.retain(|x| x.1 > 0.0);
        k
    }

    /// The nearest point of the source's surface to `norm` on a triangle
    /// with no vertex on the other side of the vertex's line (an upper-lip
    /// vertex where the lips touch takes the upper lip's triangle); a
    /// triangle with vertices on both sides (at a mouth or eye corner) is
    /// taken when it is much nearer than any of the own side.
    fn nearest_on_side(&self, flat: &Flat, side: Side, norm: Vec3) -> Option<Hit> {
        let Some((id, s)) = side.filter(|x| x.1 != 0) else {
            return self
                .surface
                .nearest(&flat.norm, norm, &|_| true, 0.0)
                .map(|x| x.0);
        };
        let accept = |t: &[u32; 3]| t.iter().all(|&g| flat.side[g as usize] != Some((id, -s)));
        let (any, own) = self
            .surface
            .nearest(&flat.norm, norm, &accept, SIDE_SLACK)?;
        Some(own.unwrap_or(any))
    }

    fn weights_2d(
        &self,
        p: Vec2,
        side: Side,
        norm: Vec3,
        scratch: &mut Vec<(usize, f32)>,
        out: &mut Vec<(u32, f32)>,
    ) {
        out.clear();
        let outside = self.tri.weights(p, scratch);
        // Beyond the source's reach (a neck, the back of a head the source
        // does not have), the motion of its border fades out.
        let fade = (1.0 - outside / FADE_OUTSIDE).max(0.0);
        if fade <= 0.0 {
            return;
        }
        for &(h, w) in scratch.iter() {
            let Some(copies) = self.copies.get(h) else {
                continue;
            };
            if copies.is_empty() || w == 0.0 {
                continue;
            }
            // Copies on the vertex's own side first, then those on no side,
            // then any; among those, the one nearest in the facial space
            // (which makes a face cloned onto itself exact).
            let pick = |f: &dyn Fn(&SourceVertex) -> bool| {
                copies
                    .iter()
                    .filter(|c| f(c))
                    .min_by(|a, b| {
                        (a.norm - norm)
                            .length_squared()
                            .total_cmp(&(b.norm - norm).length_squared())
                    })
                    .copied()
            };
            let chosen = match side {
                Some((_, s)) if s != 0 => pick(&|c| c.side == side)
                    .or_else(|| pick(&|c| matches!(c.side, None | Some((_, 0)))))
                    .or_else(|| pick(&|_| true)),
                _ => pick(&|_| true),
            };
            if let Some(c) = chosen {
                out.push((c.global, w * fade));
            }
        }
    }
}

/// One side variant of the alignment: its side, the triangulation of the
/// target's feature points, and each point's offset to the source's (in
/// the alignment space and in the normalised space).
type Variant = (Side, Tri, Vec<(Vec2, Vec3)>);

/// Moves the target's alignment space onto the source's: feature points
/// exactly, everything else by the barycentric pull of the three feature
/// points around it.
struct Aligner {
    /// Per side variant (none, above, below): the triangulation of the
    /// target's feature points and each point's offset to the source's.
    variants: Vec<Variant>,
}

impl Aligner {
    fn new(t: &Prepared, s: &Prepared) -> Result<Aligner, CloneError> {
        let mut variants = Vec::new();
        for side in [None, Some((0, 1)), Some((0, -1))] {
            let mut tri = Tri::new();
            let mut offsets: Vec<(Vec2, Vec3)> = Vec::new();
            for (fp, tp) in &t.fp_uv {
                let Some(sp) = s.fp_uv.get(fp) else { continue };
                // A point at the back of the head (11.4-11.6, 7.1) sits by
                // the seam where the angle wraps from +pi to -pi: the same
                // point can land a whole turn away on the other face.
                if across(*fp, side) || t.behind(*tp) || s.behind(*sp) {
                    continue;
                }
                let i = tri.insert(*tp).map_err(|what| CloneError::Triangulation {
                    which: Which::Target,
                    what,
                })?;
                if i == offsets.len() {
                    let n3 = s.normalise(s.fp_world[fp]) - t.normalise(t.fp_world[fp]);
                    offsets.push((*sp - *tp, n3));
                }
            }
            tri.finish();
            variants.push((side, tri, offsets));
        }
        Ok(Aligner { variants })
    }

    /// The aligned position of a target point at `p` (alignment space)
    /// and `n` (normalised space) on side `side`.
    /// `strength` is how strongly the point belongs to its side
    /// ([`Line::strength`]): the side's alignment blends into the one of
    /// all feature points towards the edge of the line's band, so that the
    /// neighbours on both sides of that edge move alike.
    fn align(
        &self,
        p: Vec2,
        n: Vec3,
        side: Side,
        strength: f32,
        scratch: &mut Vec<(usize, f32)>,
    ) -> (Vec2, Vec3) {
        let offset = |variant: &Variant, scratch: &mut Vec<(usize, f32)>| {
            variant.1.weights(p, scratch);
            let (mut d2, mut d3) = (Vec2::ZERO, Vec3::ZERO);
            for &(i, w) in scratch.iter() {
                if let Some((a, b)) = variant.2.get(i) {
                    d2 += *a * w;
                    d3 += *b * w;
                }
            }
            (d2, d3)
        };
        let sided = match side {
            Some((_, 1)) => Some(&self.variants[1]),
            Some((_, -1)) => Some(&self.variants[2]),
            _ => None,
        };
        let strength = strength.clamp(0.0, 1.0);
        let (d2, d3) = match sided {
            Some(v) if strength >= 1.0 => offset(v, scratch),
            Some(v) if strength > 0.0 => {
                let (a2, a3) = offset(&self.variants[0], scratch);
                let (b2, b3) = offset(v, scratch);
                (a2.lerp(b2, strength), a3.lerp(b3, strength))
            }
            _ => offset(&self.variants[0], scratch),
        };
        (p + d2, n + d3)
    }
}

/// Keeps an aligned point on its own side of the source's line, so that
/// it is located among the triangles of its own lip or lid.
fn keep_side(p: Vec2, side: Side, lines: &[Line]) -> Vec2 {
    let Some((id, s)) = side else { return p };
    if s == 0 {
        return p;
    }
    let Some(line) = lines.iter().find(|l| l.id == id) else {
        return p;
    };
    let v = line.v_at(p.x);
    let eps = 1e-4 * line.band.max(1e-3);
    match s {
        1 if p.y < v + eps => Vec2::new(p.x, v + eps),
        -1 if p.y > v - eps => Vec2::new(p.x, v - eps),
        _ => p,
    }
}

/// The source's lines with the points where its upper and lower halves
/// touch (vertices of both sides at one position) added, so that the
/// constraint follows the real contact line of a closed mouth.
fn source_lines(model: &FaceModel, s: &Prepared) -> Vec<Line> {
    let mut lines = s.lines.clone();
    for line in &mut lines {
        let mut up = HashSet::new();
        let mut down = HashSet::new();
        for (m, sides) in s.sides.iter().enumerate() {
            if s.layers[m] != Layer::Skin || model.meshes[m].positions.is_empty() {
                continue;
            }
            for (v, side) in sides.iter().enumerate() {
                let key = (s.uv[m][v].x.to_bits(), s.uv[m][v].y.to_bits());
                match side {
                    Some((id, 1)) if *id == line.id => {
                        up.insert(key);
                    }
                    Some((id, -1)) if *id == line.id => {
                        down.insert(key);
                    }
                    _ => {}
                }
            }
        }
        for k in up.intersection(&down) {
            line.points
                .push(Vec2::new(f32::from_bits(k.0), f32::from_bits(k.1)));
        }
        line.points.sort_by(|a, b| a.x.total_cmp(&b.x));
        line.points
            .dedup_by(|a, b| (*a - *b).length_squared() < 1e-14);
    }
    lines
}

fn build_layer(
    model: &FaceModel,
    s: &Prepared,
    include: &dyn Fn(usize) -> bool,
    layer: Layer,
    offsets: &[usize],
    lines: &[Line],
    flat: &Flat,
) -> Result<Option<Layered>, CloneError> {
    let mut tri = Tri::new();
    let mut copies: Vec<Vec<SourceVertex>> = Vec::new();
    let tri_err = |what| CloneError::Triangulation {
        which: Which::Source,
        what,
    };
    let mut all: Vec<(Vec2, SourceVertex)> = Vec::new();
    let mut tris = Vec::new();
    for (m, mesh) in model.meshes.iter().enumerate() {
        if !include(m) {
            continue;
        }
        let n = mesh.positions.len() as u32;
        let mut used = vec![false; mesh.positions.len()];
        for t in mesh.triangles.iter().filter(|t| t.iter().all(|&i| i < n)) {
            for &i in t {
                used[i as usize] = true;
            }
            tris.push(t.map(|i| offsets[m] as u32 + i));
        }
        // A vertex in no triangle (a mesh of lines or points, like lashes)
        // still has a place on the surface: a triangle of its own.
        tris.extend(
            (0..n)
                .filter(|&i| !used[i as usize])
                .map(|i| [offsets[m] as u32 + i; 3]),
        );
        let facing = (layer == Layer::Skin).then(|| facing_axis(s, m, &mesh.triangles));
        for v in 0..mesh.positions.len() {
            // A skin vertex on a sheet seen edge-on from the axis (under the
            // chin and the jaw, the top of the head, the shoulders) lands
            // in the alignment space among the vertices of the sheet in
            // front of it or behind it (the chin's underside over the
            // neck), and the triangulation would mix the motion of both
            // sheets: neighbouring target vertices fall in triangles of
            // different sheets and tear apart. Such vertices are left out;
            // the triangles of the facing sheets span the gap.
            if facing.as_ref().is_some_and(|f| f[v] < MIN_FACING) {
                continue;
            }
            let copy = SourceVertex {
                global: (offsets[m] + v) as u32,
                side: s.sides[m][v],
                norm: s.norm[m][v],
            };
            if !s.uv[m][v].is_finite() {
                continue;
            }
            let h = tri.insert(s.uv[m][v]).map_err(tri_err)?;
            if copies.len() <= h {
                copies.resize(h + 1, Vec::new());
            }
            copies[h].push(copy);
            all.push((s.uv[m][v], copy));
        }
    }
    if all.is_empty() {
        return Ok(None);
    }
    if layer == Layer::Skin {
        for line in lines {
            let mut handles = Vec::new();
            for &p in &line.points {
                let h = tri.insert(p).map_err(tri_err)?;
                if copies.len() <= h {
                    copies.resize(h + 1, Vec::new());
                }
                if copies[h].is_empty() {
                    // A line point between vertices: each side's nearest vertex.
                    for want in [1i8, -1] {
                        let best = all
                            .iter()
                            .filter(|(_, c)| c.side == Some((line.id, want)))
                            .min_by(|a, b| {
                                (a.0 - p)
                                    .length_squared()
                                    .total_cmp(&(b.0 - p).length_squared())
                            });
                        if let Some((_, c)) = best {
                            copies[h].push(*c);
                        }
                    }
                    if copies[h].is_empty()
                        && let Some((_, c)) = all.iter().min_by(|a, b| {
                            (a.0 - p)
                                .length_squared()
                                .total_cmp(&(b.0 - p).length_squared())
                        })
                    {
                        copies[h].push(*c);
                    }
                }
                handles.push(h);
            }
            for w in handles.windows(2) {
                tri.constrain(w[0], w[1]);
            }
        }
    }
    tri.finish();
    copies.resize(tri.len().max(copies.len()), Vec::new());
    Ok(Some(Layered {
        tri,
        copies,
        surface: Surface::new(&flat.norm, tris),
    }))
}

/// How squarely a source skin vertex must face away from the projection's
/// axis (the cosine between its normal and the horizontal direction from
/// the axis) to be triangulated: about 70 degrees from edge-on.
const MIN_FACING: f32 = 0.35;

/// Per vertex of source mesh `m`: the absolute cosine between its normal
/// (in the normalised space, from its triangles' areas, either winding)
/// and the horizontal direction away from the projection's axis; 1 for a
/// vertex in no triangle.
fn facing_axis(s: &Prepared, m: usize, triangles: &[[u32; 3]]) -> Vec<f32> {
    let norm = &s.norm[m];
    let mut normals = vec![Vec3::ZERO; norm.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize);
        if a.max(b).max(c) >= norm.len() {
            continue;
        }
        let n = (norm[b] - norm[a]).cross(norm[c] - norm[a]);
        if !n.is_finite() {
            continue;
        }
        for v in [a, b, c] {
            normals[v] += n;
        }
    }
    norm.iter()
        .zip(&normals)
        .map(|(p, n)| {
            let radial = Vec3::new(p.x, 0.0, p.z + s.cylinder);
            match (n.try_normalize(), radial.try_normalize()) {
                (Some(n), Some(r)) => n.dot(r).abs(),
                _ => 1.0,
            }
        })
        .collect()
}

/// The source's region FAPU at the point of its surface that weights `w`
/// mix (normalised space).
fn source_unit(s: &Prepared, flat: &Flat, w: &[(u32, f32)]) -> Vec3 {
    let (mut p, mut sum) = (Vec3::ZERO, 0.0f32);
    for &(g, k) in w {
        p += flat.norm[g as usize] * k;
        sum += k;
    }
    if sum > 0.0 {
        s.unit_at_norm(p / sum)
    } else {
        Vec3::ONE
    }
}

/// How a target mesh gets its motion.
enum Source {
    /// Per vertex: source vertices and weights, and the ratio of the
    /// target's region FAPU at the vertex to the source's at the point the
    /// weights mix.
    PerVertex(Vec<(Vec<(u32, f32)>, Vec3)>),
    /// Every vertex moves as the skin at one point (lower teeth and tongue
    /// follow the chin when the source has none of their own), scaled by
    /// the ratio of the two faces' region FAPU there.
    Rigid(Vec<(u32, f32)>, Vec3),
    /// Nothing moves it.
    None,
}

/// How [`clone_face_with`] clones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CloneOptions {
    /// Where the two faces coincide in the normalised space (every common
    /// feature point within 0.05 units: the same face remeshed or
    /// rescaled, or a very alike one), take a vertex's motion from the
    /// nearest point of the source's surface instead of the cylindrical
    /// projection, which folds under the nose and chin, inside the lips
    /// and behind the lids. On by default; off measures the projection
    /// path alone.
    pub surface_where_faces_coincide: bool,
    /// Where the source is much coarser than the target (its edges more
    /// than 1.5 times as long as the target's there), smooth the cloned
    /// motion over the target's own mesh, as far as a fifth of the local
    /// source edge, so that the bends of the linear interpolation along the
    /// source's triangle edges do not show as creases on the target's fine
    /// surface. The lips and lids are never smoothed across their line. On
    /// by default; off measures the interpolation alone.
    pub smooth_coarse_source: bool,
}

impl Default for CloneOptions {
    fn default() -> Self {
        CloneOptions {
            surface_where_faces_coincide: true,
            smooth_coarse_source: true,
        }
    }
}

/// Per vertex of the flat source: the mean length of its mesh edges in the
/// normalised space (0 for a vertex in no triangle).
fn source_edges(source: &FaceModel, flat: &Flat, offsets: &[usize]) -> Vec<f32> {
    let mut sum = vec![0.0f32; flat.norm.len()];
    let mut count = vec![0u32; flat.norm.len()];
    for (m, mesh) in source.meshes.iter().enumerate() {
        let n = mesh.positions.len() as u32;
        for t in mesh.triangles.iter().filter(|t| t.iter().all(|&i| i < n)) {
            for k in 0..3 {
                let (a, b) = (
                    offsets[m] + t[k] as usize,
                    offsets[m] + t[(k + 1) % 3] as usize,
                );
                let l = (flat.norm[a] - flat.norm[b]).length();
                if l.is_finite() && l > 0.0 {
                    for v in [a, b] {
                        sum[v] += l;
                        count[v] += 1;
                    }
                }
            }
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(s, &c)| if c > 0 { s / c as f32 } else { 0.0 })
        .collect()
}

/// Smooths the weights of the target's skin meshes where the source is
/// coarse ([`crate::smooth`]), and gives them the unit ratio of their new
/// mix.
#[allow(clippy::too_many_arguments)]
fn smooth_skin(
    source: &FaceModel,
    target: &FaceModel,
    s: &Prepared,
    t: &Prepared,
    flat: &Flat,
    offsets: &[usize],
    sources: &mut [Source],
    surface_shares: &[Vec<f32>],
) {
    let edges = source_edges(source, flat, offsets);
    let mut ids = Vec::new();
    let mut meshes = Vec::new();
    for (m, src) in sources.iter().enumerate() {
        let Source::PerVertex(per) = src else {
            continue;
        };
        if t.layers[m] != Layer::Skin {
            continue;
        }
        let verts: Vec<smooth::Vertex> = per
            .iter()
            .enumerate()
            .map(|(v, (w, _))| smooth::Vertex {
                norm: t.norm[m][v],
                side: t.sides[m][v],
                weights: w.clone(),
                surface: surface_shares[m].get(v).copied().unwrap_or(0.0),
            })
            .collect();
        ids.push(m);
        meshes.push((verts, target.meshes[m].triangles.as_slice()));
    }
    // The feature points keep their motion.
    let held: Vec<(usize, usize)> = target
        .fdp
        .points
        .values()
        .filter_map(|b| match b {
            fat::FeaturePointBinding::Vertex { mesh, vertex } => ids
                .iter()
                .position(|m| m == mesh)
                .map(|k| (k, *vertex as usize)),
            fat::FeaturePointBinding::Position(_) => None,
        })
        .collect();
    if smooth::smooth(&mut meshes, &edges, &held) == 0 {
        return;
    }
    for (m, (verts, _)) in ids.into_iter().zip(meshes) {
        let Source::PerVertex(per) = &mut sources[m] else {
            continue;
        };
        for (v, x) in verts.into_iter().enumerate() {
            if x.weights != per[v].0 {
                per[v].1 = t.units[m][v] / source_unit(s, flat, &x.weights);
                per[v].0 = x.weights;
            }
        }
    }
}

/// Copies every FAT of `source` onto `target`: the result is `target`'s
/// geometry, FDP and transforms with tables cloned from `source`'s (the
/// target's own FATs are replaced).
///
/// Both faces need the feature points of [`crate::REQUIRED_POINTS`]
/// (and one eye's two lids); a face that lacks some gives
/// [`CloneError::MissingFeaturePoints`] naming them.
pub fn clone_face(source: &FaceModel, target: &FaceModel) -> Result<Cloned, CloneError> {
    clone_face_with(source, target, &CloneOptions::default())
}

/// [`clone_face`] with [`CloneOptions`].
pub fn clone_face_with(
    source: &FaceModel,
    target: &FaceModel,
    options: &CloneOptions,
) -> Result<Cloned, CloneError> {
    let s = Prepared::new(source, Which::Source)?;
    let t = Prepared::new(target, Which::Target)?;
    let mut report = CloneReport::default();

    // The source vertices, flat.
    let mut offsets = Vec::with_capacity(source.meshes.len());
    let mut total = 0usize;
    for m in &source.meshes {
        offsets.push(total);
        total += m.positions.len();
    }
    let lines = source_lines(source, &s);
    let flat = Flat {
        norm: s.norm.iter().flatten().copied().collect(),
        side: s.sides.iter().flatten().copied().collect(),
        coincide: options.surface_where_faces_coincide
            && t.fp_world.iter().all(|(fp, p)| {
                s.fp_world
                    .get(fp)
                    .is_none_or(|q| (s.normalise(*q) - t.normalise(*p)).length() < NEAR_SURFACE)
            }),
    };
    let mut layers: BTreeMap<Layer, Layered> = BTreeMap::new();
    for layer in [
        Layer::Skin,
        Layer::Eyes,
        Layer::UpperMouth,
        Layer::LowerMouth,
    ] {
        let include = |m: usize| s.layers[m] == layer;
        if let Some(l) = build_layer(source, &s, &include, layer, &offsets, &lines, &flat)? {
            layers.insert(layer, l);
        }
    }
    // A target mesh named like a source mesh of its layer (the same face,
    // remeshed) takes motion from that mesh only, so surfaces that overlap
    // in the alignment space (lids over the eye, ears) stay apart.
    let mut by_name: BTreeMap<&str, Layered> = BTreeMap::new();
    for (m, mesh) in source.meshes.iter().enumerate() {
        let named = target
            .meshes
            .iter()
            .enumerate()
            .any(|(tm, tmesh)| tmesh.name == mesh.name && t.layers[tm] == s.layers[m]);
        if !named || mesh.name.is_empty() || by_name.contains_key(mesh.name.as_str()) {
            continue;
        }
        if source.meshes.iter().filter(|o| o.name == mesh.name).count() > 1 {
            continue;
        }
        let include = |k: usize| k == m;
        if let Some(l) = build_layer(source, &s, &include, s.layers[m], &offsets, &lines, &flat)? {
            by_name.insert(mesh.name.as_str(), l);
        }
    }
    let skin = layers
        .get(&Layer::Skin)
        .ok_or(CloneError::NoSourceSurface)?;

    // Where each target vertex takes its motion from.
    let aligner = Aligner::new(&t, &s)?;
    let mut scratch = Vec::new();
    let mut sources = Vec::with_capacity(target.meshes.len());
    let mut surface_shares: Vec<Vec<f32>> = Vec::with_capacity(target.meshes.len());
    for (m, mesh) in target.meshes.iter().enumerate() {
        let layer = t.layers[m];
        let own = by_name
            .get(mesh.name.as_str())
            .or_else(|| layers.get(&layer));
        let mut surface_share = Vec::new();
        let src = if let Some(l) = own {
            let mut per = Vec::with_capacity(mesh.positions.len());
            for v in 0..mesh.positions.len() {
                let side = t.sides[m][v];
                let strength = side
                    .and_then(|(id, _)| t.lines.iter().find(|l| l.id == id))
                    .map_or(0.0, |l| l.strength(t.uv[m][v]));
                let (p, n) = aligner.align(t.uv[m][v], t.norm[m][v], side, strength, &mut scratch);
                // Kept on its own side of the source's line as strongly
                // as it belongs to that side.
                let p = p.lerp(keep_side(p, side, &lines), strength);
                let mut w = Vec::new();
                surface_share.push(l.weights(&flat, p, side, n, &mut scratch, &mut w));
                let ratio = t.units[m][v] / source_unit(&s, &flat, &w);
                per.push((w, ratio));
            }
            Source::PerVertex(per)
        } else if layer == Layer::LowerMouth {
            let chin = [FeaturePoint::new(2, 10), FeaturePoint::new(2, 1)]
                .into_iter()
                .find(|fp| s.fp_uv.contains_key(fp) && t.fp_world.contains_key(fp));
            match chin {
                Some(fp) => {
                    let mut w = Vec::new();
                    let n = s.normalise(s.fp_world[&fp]);
                    skin.weights(&flat, s.fp_uv[&fp], None, n, &mut scratch, &mut w);
                    report.notes.push(format!(
                        "mesh {:?}: the source has no lower teeth or tongue; it follows the chin ({fp})",
                        mesh.name
                    ));
                    let ratio = t.unit_at(t.fp_world[&fp]) / source_unit(&s, &flat, &w);
                    Source::Rigid(w, ratio)
                }
                None => Source::None,
            }
        } else {
            if !mesh.positions.is_empty() {
                report.notes.push(format!(
                    "mesh {:?} ({layer:?}): the source has no part of this kind; no vertex table moves it",
                    mesh.name
                ));
            }
            Source::None
        };
        sources.push(src);
        surface_shares.push(surface_share);
    }
    if options.smooth_coarse_source {
        smooth_skin(
            source,
            target,
            &s,
            &t,
            &flat,
            &offsets,
            &mut sources,
            &surface_shares,
        );
    }

    // Transforms by role.
    let s_worlds = transform_worlds(source);
    let t_worlds = transform_worlds(target);
    let pivot = |worlds: &[glam::Mat4], model: &FaceModel, i: usize| {
        worlds[i].transform_point3(model.transforms[i].center)
    };
    let target_of_role = |role: TransformRole| {
        (role != TransformRole::Other)
            .then(|| target.transforms.iter().position(|t| t.role == role))
            .flatten()
    };

    let s_linear: Vec<Mat3> = s.world.iter().map(|w| Mat3::from_mat4(*w)).collect();
    let scale_eps = 1e-6 * t.fapu.es0;
    let mut moved: BTreeSet<(usize, u32)> = BTreeSet::new();
    let mut fats = Vec::new();
    let mut dropped_roles = BTreeSet::new();
    for fat in &source.fats {
        let mut borders: Vec<f32> = fat
            .meshes
            .iter()
            .flat_map(|m| m.borders.iter().copied())
            .filter(|b| b.is_finite())
            .collect();
        borders.push(0.0);
        borders.sort_by(f32::total_cmp);
        borders.dedup();
        // Source motion (world frame) per border, dense over the flat
        // vertices. It is normalised after the mix, by the source's region
        // FAPU at the point mixed: normalising each vertex by its own unit
        // before would bend the motion wherever the unit changes across a
        // triangle.
        let mut motion = vec![vec![Vec3::ZERO; total]; borders.len()];
        let mut any = false;
        for table in &fat.meshes {
            let ms = table.mesh;
            if ms >= source.meshes.len() || table.borders.is_empty() {
                continue;
            }
            for (j, &v) in table.vertices.iter().enumerate() {
                let v = v as usize;
                if v >= source.meshes[ms].positions.len() {
                    continue;
                }
                for (k, &b) in borders.iter().enumerate() {
                    let d = s_linear[ms] * table.displacement_at(j, b);
                    if d != Vec3::ZERO {
                        any = true;
                        motion[k][offsets[ms] + v] += d;
                    }
                }
            }
        }
        let mut out = FaceAnimationTable {
            target: fat.target,
            meshes: Vec::new(),
            transforms: Vec::new(),
        };
        if any {
            for (m, src) in sources.iter().enumerate() {
                let mut vertices = Vec::new();
                let mut by_vertex: Vec<Vec<Vec3>> = Vec::new();
                let n = target.meshes[m].positions.len();
                let mut push = |v: usize, w: &[(u32, f32)], ratio: Vec3| {
                    let mut ds = Vec::with_capacity(borders.len());
                    let mut big = false;
                    for per_border in &motion {
                        let mut d = Vec3::ZERO;
                        for &(g, wt) in w {
                            d += per_border[g as usize] * wt;
                        }
                        let local = t.to_local[m] * (d * ratio);
                        big |= local.abs().max_element() > scale_eps;
                        ds.push(local);
                    }
                    if big {
                        vertices.push(v as u32);
                        by_vertex.push(ds);
                    }
                };
                match src {
                    Source::PerVertex(per) => {
                        for (v, (w, ratio)) in per.iter().enumerate() {
                            push(v, w, *ratio);
                        }
                    }
                    Source::Rigid(w, ratio) => {
                        for v in 0..n {
                            push(v, w, *ratio);
                        }
                    }
                    Source::None => {}
                }
                if vertices.is_empty() {
                    continue;
                }
                let mut displacements = Vec::with_capacity(vertices.len() * borders.len());
                for k in 0..borders.len() {
                    for ds in &by_vertex {
                        // The border 0 is the neutral face: exactly no motion.
                        displacements.push(if borders[k] == 0.0 { Vec3::ZERO } else { ds[k] });
                    }
                }
                moved.extend(vertices.iter().map(|&v| (m, v)));
                out.meshes.push(MeshTable {
                    mesh: m,
                    borders: borders.clone(),
                    vertices,
                    displacements,
                });
            }
        }
        for tt in &fat.transforms {
            let Some(st) = source.transforms.get(tt.transform) else {
                continue;
            };
            let Some(ti) = target_of_role(st.role) else {
                dropped_roles.insert(format!("{:?}", st.role));
                continue;
            };
            let ratio = t.unit_at(pivot(&t_worlds, target, ti))
                / s.unit_at(pivot(&s_worlds, source, tt.transform));
            out.transforms.push(TransformTable {
                transform: ti,
                borders: tt.borders.clone(),
                rotations: tt.rotations.clone(),
                translations: tt.translations.iter().map(|d| *d * ratio).collect(),
                scales: tt.scales.clone(),
            });
        }
        if out.meshes.is_empty() && out.transforms.is_empty() {
            report.notes.push(format!(
                "{:?}: moves nothing on the target; left out",
                fat.target
            ));
            continue;
        }
        report.mesh_tables += out.meshes.len();
        report.transform_tables += out.transforms.len();
        fats.push(out);
    }
    for role in dropped_roles {
        report.notes.push(format!(
            "the target has no {role} transform: the source's tables for it are left out"
        ));
    }
    report.fats = fats.len();
    report.moved_vertices = moved.len();

    let mut model = target.clone();
    model.fats = fats;
    model
        .metadata
        .insert("cloning.source".into(), source.name.clone());
    model.metadata.insert(
        "cloning.method".into(),
        "fat-cloning: FAPU-normalised motion, cylindrical alignment, constrained Delaunay interpolation".into(),
    );
    model.validate().map_err(CloneError::Invalid)?;
    Ok(Cloned { model, report })
}
