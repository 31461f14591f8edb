//! Cutting one polygon of a mesh file into triangles, whatever its shape.
//!
//! Importers meet polygons with any number of corners, convex or not, with
//! a corner visited twice, repeated points and straight runs, or with no
//! area at all. [`triangulate_polygon`] covers exactly the inside of such a
//! polygon with triangles whose corners are the polygon's own, in about
//! `O(n log n)` time for `n` corners: the Delaunay triangulation takes
//! expected `O(n log n)` (randomized incremental insertion), each boundary
//! edge then about as much as the triangles it cuts through (most cut
//! none), and the rest is linear. Steps:
//!
//! 1. the corners are projected onto the polygon's best-fit plane, the one
//!    across Newell's normal (which is also the polygon's orientation as
//!    written: seen from the normal's side, the corners turn
//!    counter-clockwise);
//! 2. the distinct projected points go into a constrained Delaunay
//!    triangulation ([`spade::ConstrainedDelaunayTriangulation`]), then each
//!    boundary edge as a constraint (one that would cross an earlier one, in
//!    a self-crossing polygon, is left out);
//! 3. a flood fill from the outer face gives every triangle its winding
//!    number: crossing a constraint edge changes it by the number of times
//!    the boundary runs along that edge (each direction counting against
//!    the other), crossing any other edge keeps it. Triangles of nonzero
//!    winding are inside. A boundary that goes along an edge and back (a
//!    slit, the bridge to a hole) thus does not cut the inside in two.
//!
//! The triangulation works in `f64`, in coordinates centred on the polygon
//! and scaled by a power of two into `[-1, 1]`, so every finite `f32` input
//! is within what `spade` accepts and an axis-aligned polygon keeps its
//! coordinates exactly (a straight run stays straight).
//!
//! ```
//! use fat::import::triangulate::triangulate_polygon;
//! use glam::Vec3;
//!
//! // An L written from its inner corner's neighbour: a fan from corner 0
//! // would start with (2 1) (1 1) (1 2), the notch outside the L.
//! let l = [[2., 1., 0.], [1., 1., 0.], [1., 2., 0.], [0., 2., 0.], [0., 0., 0.], [2., 0., 0.]]
//!     .map(Vec3::from);
//! let tris = triangulate_polygon(&l).unwrap();
//! assert_eq!(tris.len(), 4);
//! assert!(!tris.iter().any(|t| t.contains(&0) && t.contains(&1) && t.contains(&2)));
//! let area: f32 = tris
//!     .iter()
//!     .map(|t| (l[t[1]] - l[t[0]]).cross(l[t[2]] - l[t[0]]).z / 2.0)
//!     .sum();
//! assert_eq!(area, 3.0);
//! ```

use std::collections::{HashMap, VecDeque};

use glam::{DVec2, DVec3, Vec3};
use spade::handles::{
    FixedDirectedEdgeHandle, FixedFaceHandle, FixedVertexHandle, PossiblyOuterTag,
};
use spade::{ConstrainedDelaunayTriangulation, HierarchyHintGenerator, Point2, Triangulation as _};

/// The triangulation used: plain `f64` points, spade's hierarchy of coarser
/// triangulations to find where each new point goes in O(log n).
type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>, (), (), (), HierarchyHintGenerator<f64>>;

/// Why a polygon could not be triangulated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TriangulateError {
    /// A corner has a NaN or infinite coordinate: there is no plane to cut in.
    #[error("corner {corner} is not a finite point")]
    NotFinite {
        /// The corner's number in the polygon.
        corner: usize,
    },
    /// The triangulator refused the projected points (not expected for finite
    /// input, which is scaled into the range it accepts).
    #[error("the projected corners were refused by the triangulator: {0}")]
    Refused(String),
}

/// The triangles of one polygon, and what the triangulation found on the way.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Triangulation {
    /// The triangles, as corner numbers of the polygon, wound like the polygon
    /// (counter-clockwise seen from the side its Newell normal points to).
    /// Where several corners are at one point the first of them is used.
    pub triangles: Vec<[usize; 3]>,
    /// Whether the polygon turns right at some corner in its plane (has a
    /// reflex corner), so that a fan from one corner could leave its outline.
    pub concave: bool,
    /// Boundary edges left out because they cross another boundary edge (a
    /// self-crossing polygon): near such a crossing the triangles may cover a
    /// little more or less than the polygon. Zero for a polygon that at most
    /// touches itself.
    pub crossing_edges: usize,
}

/// The triangles covering a polygon, as corner numbers of the polygon, wound
/// like it (see the [module docs](self) for how): `n - 2` for a simple
/// polygon of `n` distinct corners. A triangle is returned as it is (even a
/// flat one: it is already a triangle); a polygon of more corners with no
/// area (all on a line, or lobes of opposite turn that cancel out) gives no
/// triangles. A corner that is not finite is an error; no input panics.
pub fn triangulate_polygon(points: &[Vec3]) -> Result<Vec<[usize; 3]>, TriangulateError> {
    triangulate(points).map(|t| t.triangles)
}

/// [`triangulate_polygon`], also telling whether the polygon was concave and
/// how many boundary edges crossed others.
pub fn triangulate(points: &[Vec3]) -> Result<Triangulation, TriangulateError> {
    if let Some(corner) = points.iter().position(|p| !p.is_finite()) {
        return Err(TriangulateError::NotFinite { corner });
    }
    let n = points.len();
    if n < 3 {
        return Ok(Triangulation::default());
    }
    if n == 3 {
        return Ok(Triangulation {
            triangles: vec![[0, 1, 2]],
            ..Triangulation::default()
        });
    }
    let Some(q) = project(points) else {
        return Ok(Triangulation::default());
    };

    // One vertex per distinct projected point (spade would merge them anyway,
    // and its handles must map back to corners): `first[u]` is the first
    // corner at point `u`, `ring[k]` the point of corner `k`.
    let mut ids: HashMap<(u64, u64), usize> = HashMap::with_capacity(n);
    let mut unique: Vec<DVec2> = Vec::with_capacity(n);
    let mut first: Vec<usize> = Vec::with_capacity(n);
    let ring: Vec<usize> = q
        .iter()
        .enumerate()
        .map(|(k, p)| {
            *ids.entry(key(*p)).or_insert_with(|| {
                unique.push(*p);
                first.push(k);
                unique.len() - 1
            })
        })
        .collect();
    if unique.len() < 3 {
        return Ok(Triangulation::default());
    }
    // The boundary without repeated consecutive points (a zero-length edge is
    // no constraint).
    let mut cycle: Vec<usize> = ring.clone();
    cycle.dedup();
    while cycle.len() > 1 && cycle.first() == cycle.last() {
        cycle.pop();
    }
    let m = cycle.len();
    let turn = |i: usize| {
        let (a, b, c) = (
            unique[cycle[(i + m - 1) % m]],
            unique[cycle[i]],
            unique[cycle[(i + 1) % m]],
        );
        (b - a).perp_dot(c - a)
    };
    let concave = (0..m).any(|i| turn(i) < 0.0);
    // A strictly convex quad keeps the fan from corner 0, as files and tests
    // have always had it (the Delaunay diagonal could be the other one).
    if n == 4 && unique.len() == 4 && (0..4).all(|i| turn(i) > 0.0) {
        return Ok(Triangulation {
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            ..Triangulation::default()
        });
    }

    // The points go in one at a time in a shuffled (but fixed) order, located
    // through spade's hierarchy: randomized incremental construction takes
    // expected O(n log n) whatever the outline. Spade's bulk loader (a sweep
    // from the centre) is quicker on most outlines but tends to quadratic on
    // grid-like ones (a comb of 160,000 corners took it two to three times as
    // long, growing about as n^1.7), and
    // inserting in the polygon's own order can be quadratic too (points along
    // a convex curve).
    let mut cdt = Cdt::new();
    let mut handle: Vec<FixedVertexHandle> = vec![FixedVertexHandle::from_index(0); unique.len()];
    // The point id of each vertex handle (usize::MAX: none).
    let mut point_of: Vec<usize> = Vec::with_capacity(unique.len());
    for u in shuffled(unique.len()) {
        let p = unique[u];
        let h = cdt
            .insert(Point2::new(p.x, p.y))
            .map_err(|e| TriangulateError::Refused(e.to_string()))?;
        handle[u] = h;
        if point_of.len() <= h.index() {
            point_of.resize(h.index() + 1, usize::MAX);
        }
        // Points are distinct, so each gets its own vertex; were one merged,
        // the first keeps it.
        if point_of[h.index()] == usize::MAX {
            point_of[h.index()] = u;
        }
    }

    // Each boundary edge as a constraint; spade splits one that runs through
    // another vertex into pieces and returns them all, already present or new.
    let mut pieces: Vec<(FixedDirectedEdgeHandle, DVec2)> = Vec::with_capacity(m);
    let mut crossing_edges = 0;
    for i in 0..m {
        let (a, b) = (cycle[i], cycle[(i + 1) % m]);
        let got = cdt.try_add_constraint(handle[a], handle[b]);
        if got.is_empty() {
            // It crosses a boundary edge added before: leaving it out keeps the
            // triangulation valid (spade's add_constraint would panic).
            crossing_edges += 1;
        }
        let along = unique[b] - unique[a];
        pieces.extend(got.into_iter().map(|e| (e, along)));
    }

    // How many times the boundary runs along each directed edge. Counted after
    // all constraints are in: constraint edges are never flipped, and the
    // direction is read from the positions rather than trusted.
    let mut runs = vec![0i64; cdt.num_directed_edges()];
    for (e, along) in pieces {
        let d = cdt.directed_edge(e);
        if !d.is_constraint_edge() {
            continue;
        }
        let [p0, p1] = d.positions();
        let dot = DVec2::new(p1.x - p0.x, p1.y - p0.y).dot(along);
        let e = if dot > 0.0 {
            e
        } else if dot < 0.0 {
            e.rev()
        } else {
            continue;
        };
        if let Some(r) = runs.get_mut(e.index()) {
            *r += 1;
        }
    }
    let net = |e: FixedDirectedEdgeHandle| {
        runs.get(e.index()).copied().unwrap_or(0) - runs.get(e.rev().index()).copied().unwrap_or(0)
    };

    // Winding numbers by flood fill from the outer face (0). A boundary run
    // along directed edge e has the inside on its left, so the face on the
    // left of e winds `net(e)` more than the face on its right.
    let mut winding: Vec<Option<i64>> = vec![None; cdt.num_all_faces()];
    let outer = cdt.outer_face().fix();
    let mut queue: VecDeque<FixedFaceHandle<PossiblyOuterTag>> = VecDeque::new();
    if let Some(w) = winding.get_mut(outer.index()) {
        *w = Some(0);
        queue.push_back(outer);
    }
    let max_steps = cdt.num_directed_edges();
    while let Some(f) = queue.pop_front() {
        let Some(wf) = winding.get(f.index()).copied().flatten() else {
            continue;
        };
        let Some(start) = cdt.face(f).adjacent_edge() else {
            continue;
        };
        let mut e = start;
        // The outer face's boundary is the hull, longer than three edges; the
        // step limit only guards against a broken topology.
        for _ in 0..=max_steps {
            let across = e.rev().face().fix();
            if let Some(slot @ None) = winding.get_mut(across.index()) {
                *slot = Some(wf - net(e.fix()));
                queue.push_back(across);
            }
            e = e.next();
            if e.fix() == start.fix() {
                break;
            }
        }
    }

    let corner = |v: usize| point_of.get(v).and_then(|&u| first.get(u)).copied();
    let triangles = cdt
        .inner_faces()
        .filter(|f| winding.get(f.fix().index()).copied().flatten().unwrap_or(0) != 0)
        .filter_map(|f| {
            let [a, b, c] = f.vertices().map(|v| corner(v.fix().index()));
            Some([a?, b?, c?])
        })
        .collect();
    Ok(Triangulation {
        triangles,
        concave,
        crossing_edges,
    })
}

/// `0..n` in a shuffled order, the same every time (xorshift, Fisher-Yates):
/// the triangles of a polygon do not change from run to run.
fn shuffled(n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
    for i in (1..n).rev() {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        order.swap(i, (seed % (i as u64 + 1)) as usize);
    }
    order
}

/// A hashable key for a point, `-0.0` and `0.0` alike.
fn key(p: DVec2) -> (u64, u64) {
    ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits())
}

/// The corners in the polygon's best-fit plane, counter-clockwise as the
/// polygon is written, centred and scaled into `[-1, 1]`; `None` when the
/// polygon has no area to give it a plane.
fn project(points: &[Vec3]) -> Option<Vec<DVec2>> {
    let n = points.len();
    let p: Vec<DVec3> = points.iter().map(|v| v.as_dvec3()).collect();
    // Centred for precision; the centre is rounded to f32 so that an
    // axis-aligned polygon's differences stay exact.
    let centre = (p.iter().sum::<DVec3>() / n as f64).as_vec3().as_dvec3();
    let d: Vec<DVec3> = p.iter().map(|x| *x - centre).collect();
    // Newell's normal (twice the vector area) of the centred corners.
    let mut normal = DVec3::ZERO;
    for i in 0..n {
        normal += d[i].cross(d[(i + 1) % n]);
    }
    let extent2 = d.iter().map(|x| x.length_squared()).fold(0.0, f64::max);
    // Below this the normal's direction is rounding noise.
    if normal.length() <= extent2 * 1e-12 || !normal.is_finite() {
        return None;
    }
    let w = normal.normalize();
    let u = w.any_orthonormal_vector();
    // (u, v, w) right-handed: counter-clockwise about w is counter-clockwise in (u, v).
    let v = w.cross(u);
    let q: Vec<DVec2> = d.iter().map(|x| DVec2::new(x.dot(u), x.dot(v))).collect();
    let max = q
        .iter()
        .map(|x| x.x.abs().max(x.y.abs()))
        .fold(0.0, f64::max);
    if max <= 0.0 || !max.is_finite() {
        return None;
    }
    // A power of two changes no digit; spade takes |x| <= 2^201 and nonzero
    // values no smaller than 2^-142, so tiny ones (far below the polygon's
    // precision) are flushed to zero.
    let scale = 2f64.powi(-(max.log2().ceil() as i32));
    Some(
        q.iter()
            .map(|x| {
                let s = *x * scale;
                let flush = |c: f64| if c.abs() < 1e-30 { 0.0 } else { c };
                DVec2::new(flush(s.x), flush(s.y))
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed area (about +z) of a triangle of `pts`.
    fn area(pts: &[Vec3], t: [usize; 3]) -> f64 {
        let [a, b, c] = t.map(|i| pts[i].as_dvec3());
        (b - a).cross(c - a).z / 2.0
    }

    /// Signed area (about +z) of a polygon (shoelace).
    fn polygon_area(pts: &[Vec3]) -> f64 {
        let n = pts.len();
        (0..n)
            .map(|i| {
                let (a, b) = (pts[i].as_dvec3(), pts[(i + 1) % n].as_dvec3());
                a.x * b.y - a.y * b.x
            })
            .sum::<f64>()
            / 2.0
    }

    /// Even-odd test of a point against a polygon's outline in the xy plane.
    fn inside(pts: &[Vec3], p: DVec2) -> bool {
        let n = pts.len();
        let mut c = false;
        for i in 0..n {
            let (a, b) = (pts[i].as_dvec3(), pts[(i + 1) % n].as_dvec3());
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if p.x < x {
                    c = !c;
                }
            }
        }
        c
    }

    fn check_covers(pts: &[Vec3], tris: &[[usize; 3]]) {
        let want = polygon_area(pts);
        let got: f64 = tris.iter().map(|t| area(pts, *t)).sum();
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{got} vs {want}"
        );
        for t in tris {
            assert!(area(pts, *t) > 0.0, "{t:?} is not counter-clockwise");
            let c = t
                .iter()
                .map(|&i| pts[i].truncate().as_dvec2())
                .sum::<DVec2>()
                / 3.0;
            assert!(inside(pts, c), "{t:?} has its centroid outside");
        }
    }

    /// A comb of `teeth` teeth (1 wide, 1 apart, 4 tall) on a base 1 high:
    /// `4 * teeth` corners, counter-clockwise.
    fn comb(teeth: usize) -> Vec<Vec3> {
        let right = (2 * teeth - 1) as f32;
        let mut p = vec![[0.0, 0.0], [right, 0.0]];
        for k in (0..teeth).rev() {
            let x = 2.0 * k as f32;
            p.extend([[x + 1.0, 5.0], [x, 5.0]]);
            if k > 0 {
                p.extend([[x, 1.0], [x - 1.0, 1.0]]);
            }
        }
        xy(&p)
    }

    fn xy(p: &[[f32; 2]]) -> Vec<Vec3> {
        p.iter().map(|&[x, y]| Vec3::new(x, y, 0.0)).collect()
    }

    #[test]
    fn l_shape_is_cut_inside_its_outline() {
        let pts = xy(&[[0., 0.], [2., 0.], [2., 1.], [1., 1.], [1., 2.], [0., 2.]]);
        let t = triangulate(&pts).unwrap();
        assert!(t.concave);
        assert_eq!(t.triangles.len(), 4);
        check_covers(&pts, &t.triangles);
    }

    #[test]
    fn star_and_comb() {
        let star: Vec<Vec3> = (0..10)
            .map(|i| {
                let a = i as f32 * std::f32::consts::TAU / 10.0;
                let r = if i % 2 == 0 { 2.0 } else { 0.7 };
                Vec3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect();
        let t = triangulate_polygon(&star).unwrap();
        assert_eq!(t.len(), 8);
        check_covers(&star, &t);

        let comb = comb(5);
        let t = triangulate_polygon(&comb).unwrap();
        assert_eq!(t.len(), comb.len() - 2);
        check_covers(&comb, &t);
    }

    #[test]
    fn clockwise_polygon_is_wound_clockwise() {
        let mut pts = xy(&[[0., 0.], [2., 0.], [2., 1.], [1., 1.], [1., 2.], [0., 2.]]);
        pts.reverse();
        let t = triangulate_polygon(&pts).unwrap();
        assert_eq!(t.len(), 4);
        assert!(t.iter().all(|&t| area(&pts, t) < 0.0));
    }

    #[test]
    fn tilted_plane() {
        // The L turned about x by 60 degrees and moved far from the origin.
        let rot = glam::Quat::from_rotation_x(1.0);
        let l = xy(&[[0., 0.], [2., 0.], [2., 1.], [1., 1.], [1., 2.], [0., 2.]]);
        let pts: Vec<Vec3> = l.iter().map(|p| rot * *p + Vec3::splat(1000.0)).collect();
        let t = triangulate_polygon(&pts).unwrap();
        assert_eq!(t.len(), 4);
        check_covers(&l, &t);
    }

    #[test]
    fn a_corner_visited_twice() {
        // Two pieces touching at (1, 1), both counter-clockwise: the corner
        // at (1, 1) is written twice (corners 1 and 4).
        let pts = xy(&[
            [0., 0.],
            [1., 1.],
            [2., 1.],
            [2., 2.],
            [1., 1.],
            [1., 2.],
            [0., 2.],
            [-0.0, 1.0],
        ]);
        let t = triangulate_polygon(&pts).unwrap();
        let got: f64 = t.iter().map(|t| area(&pts, *t)).sum();
        // The left piece has area 1.5, the right one 0.5.
        assert!((got - polygon_area(&pts)).abs() < 1e-9, "{got}");
        assert!(t.iter().all(|t| area(&pts, *t) > 0.0));
        assert!(t.iter().all(|t| !t.contains(&4)), "corner 1 stands for 4");
    }

    #[test]
    fn slit_and_keyhole() {
        // A square with a hole reached by a bridge walked both ways.
        let pts = xy(&[
            [0., 0.],
            [4., 0.],
            [4., 4.],
            [0., 4.],
            [0., 2.],
            [1., 2.],
            [1., 3.],
            [3., 3.],
            [3., 1.],
            [1., 1.],
            [1., 2.],
            [0., 2.],
        ]);
        let t = triangulate_polygon(&pts).unwrap();
        let got: f64 = t.iter().map(|t| area(&pts, *t)).sum();
        assert!((got - 12.0).abs() < 1e-9, "{got}");
        for tr in &t {
            let c = tr
                .iter()
                .map(|&i| pts[i].truncate().as_dvec2())
                .sum::<DVec2>()
                / 3.0;
            assert!(
                !(c.x > 1.0 && c.x < 3.0 && c.y > 1.0 && c.y < 3.0),
                "{tr:?} in the hole"
            );
        }
    }

    #[test]
    fn collinear_runs_and_repeated_points() {
        // A square with extra points along its edges and a point written twice.
        let pts = xy(&[
            [0., 0.],
            [1., 0.],
            [1., 0.],
            [2., 0.],
            [3., 0.],
            [3., 3.],
            [1.5, 3.],
            [0., 3.],
            [0., 1.],
        ]);
        let t = triangulate_polygon(&pts).unwrap();
        // Eight distinct points on a simple outline: six triangles.
        assert_eq!(t.len(), 6);
        assert!(t.iter().all(|t| !t.contains(&2)));
        let got: f64 = t.iter().map(|t| area(&pts, *t)).sum();
        assert!((got - 9.0).abs() < 1e-9, "{got}");
        assert!(t.iter().all(|t| area(&pts, *t) > 0.0));
    }

    #[test]
    fn degenerate_polygons_give_nothing() {
        let line = xy(&[[0., 0.], [1., 0.], [2., 0.], [3., 0.]]);
        assert_eq!(
            triangulate_polygon(&line).unwrap(),
            Vec::<[usize; 3]>::new()
        );
        let same = vec![Vec3::ONE; 6];
        assert!(triangulate_polygon(&same).unwrap().is_empty());
        let back = xy(&[[0., 0.], [1., 1.], [2., 2.], [1., 1.]]);
        assert!(triangulate_polygon(&back).unwrap().is_empty());
        // A bow tie whose lobes cancel has no plane.
        let bow = xy(&[[0., 0.], [2., 2.], [2., 0.], [0., 2.]]);
        assert!(triangulate_polygon(&bow).unwrap().is_empty());
        assert!(triangulate_polygon(&[]).unwrap().is_empty());
        assert!(
            triangulate_polygon(&[Vec3::ZERO, Vec3::X])
                .unwrap()
                .is_empty()
        );
        // A triangle stays as it is, flat or not.
        assert_eq!(
            triangulate_polygon(&[Vec3::ZERO, Vec3::X, Vec3::X * 2.0]).unwrap(),
            [[0, 1, 2]]
        );
    }

    #[test]
    fn self_crossing_polygon_does_not_panic() {
        let bow = xy(&[[0., 0.], [3., 3.], [3., 0.], [0., 2.]]);
        let t = triangulate(&bow).unwrap();
        assert!(t.triangles.iter().all(|&[a, b, c]| a < 4 && b < 4 && c < 4));
        // The pentagram {5/2} crosses itself five times.
        let star: Vec<Vec3> = (0..5)
            .map(|i| {
                let a = (2 * i) as f32 * std::f32::consts::TAU / 5.0;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let t = triangulate(&star).unwrap();
        assert!(t.crossing_edges > 0);
    }

    #[test]
    fn non_finite_and_extreme_points() {
        let mut pts = xy(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]]);
        pts[2].y = f32::NAN;
        assert_eq!(
            triangulate_polygon(&pts),
            Err(TriangulateError::NotFinite { corner: 2 })
        );
        pts[2].y = f32::INFINITY;
        assert!(triangulate_polygon(&pts).is_err());
        let big = xy(&[
            [-3e38, -3e38],
            [3e38, -3e38],
            [0., 0.],
            [3e38, 3e38],
            [-3e38, 3e38],
        ]);
        assert_eq!(triangulate_polygon(&big).unwrap().len(), 3);
        let tiny = xy(&[
            [0., 0.],
            [1e-44, 0.],
            [1e-44, 1e-44],
            [5e-45, 5e-45],
            [0., 1e-44],
        ]);
        let _ = triangulate_polygon(&tiny).unwrap();
    }

    #[test]
    fn convex_quad_keeps_the_fan() {
        let q = xy(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]]);
        assert_eq!(triangulate_polygon(&q).unwrap(), [[0, 1, 2], [0, 2, 3]]);
        // A concave quad (a dart) is cut along its inner diagonal.
        let dart = xy(&[[0., 0.], [2., 1.], [0., 2.], [0.5, 1.]]);
        let t = triangulate(&dart).unwrap();
        assert!(t.concave);
        check_covers(&dart, &t.triangles);
    }
}
