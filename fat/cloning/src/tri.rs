//! Barycentric weights over a spade triangulation of 2D points.

use glam::Vec2;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, PositionInTriangulation, Triangulation};

/// A constrained Delaunay triangulation of points of the alignment space,
/// with its convex hull kept for points that fall outside it.
pub struct Tri {
    cdt: ConstrainedDelaunayTriangulation<Point2<f64>>,
    hull: Vec<(usize, usize, Vec2, Vec2)>,
}

fn point(p: Vec2) -> Point2<f64> {
    Point2::new(f64::from(p.x), f64::from(p.y))
}

impl Tri {
    /// An empty triangulation.
    pub fn new() -> Tri {
        Tri {
            cdt: ConstrainedDelaunayTriangulation::new(),
            hull: Vec::new(),
        }
    }

    /// Inserts `p`; a point already there gives the index it had.
    pub fn insert(&mut self, p: Vec2) -> Result<usize, String> {
        if !p.is_finite() {
            return Err(format!("the point {p} is not finite"));
        }
        self.cdt
            .insert(point(p))
            .map(|h| h.index())
            .map_err(|e| format!("{e:?} at {p}"))
    }

    /// Adds a constraint edge between two inserted points unless it would
    /// cross an earlier one.
    pub fn constrain(&mut self, a: usize, b: usize) {
        if a == b {
            return;
        }
        let (a, b) = (
            FixedVertexHandle::from_index(a),
            FixedVertexHandle::from_index(b),
        );
        if self.cdt.can_add_constraint(a, b) {
            self.cdt.add_constraint(a, b);
        }
    }

    /// Number of distinct points.
    pub fn len(&self) -> usize {
        self.cdt.num_vertices()
    }

    /// Call after the last insertion: keeps the hull for outside points.
    pub fn finish(&mut self) {
        self.hull = self
            .cdt
            .convex_hull()
            .map(|e| {
                let [a, b] = e.vertices();
                let (pa, pb) = (a.position(), b.position());
                (
                    a.fix().index(),
                    b.fix().index(),
                    Vec2::new(pa.x as f32, pa.y as f32),
                    Vec2::new(pb.x as f32, pb.y as f32),
                )
            })
            .collect();
    }

    /// The position of point `i`.
    pub fn position(&self, i: usize) -> Vec2 {
        let p = self.cdt.vertex(FixedVertexHandle::from_index(i)).position();
        Vec2::new(p.x as f32, p.y as f32)
    }

    /// The points around `p` and their barycentric weights (summing to 1):
    /// one point, two on an edge, three in a triangle; outside the hull the
    /// nearest point of the hull. Returns how far outside the hull `p` is
    /// (0 inside).
    pub fn weights(&self, p: Vec2, out: &mut Vec<(usize, f32)>) -> f32 {
        out.clear();
        if !p.is_finite() || self.cdt.num_vertices() == 0 {
            return 0.0;
        }
        let q = point(p);
        match self.cdt.locate(q) {
            PositionInTriangulation::OnVertex(v) => out.push((v.index(), 1.0)),
            PositionInTriangulation::OnEdge(e) => {
                let e = self.cdt.directed_edge(e);
                let [a, b] = e.vertices();
                let (pa, pb) = (a.position(), b.position());
                let seg = |pa: Point2<f64>, pb: Point2<f64>| {
                    let d = (pb.x - pa.x, pb.y - pa.y);
                    let l = d.0 * d.0 + d.1 * d.1;
                    if l > 0.0 {
                        (((q.x - pa.x) * d.0 + (q.y - pa.y) * d.1) / l).clamp(0.0, 1.0)
                    } else {
                        0.0
                    }
                };
                let t = seg(pa, pb) as f32;
                out.push((a.fix().index(), 1.0 - t));
                out.push((b.fix().index(), t));
            }
            PositionInTriangulation::OnFace(f) => {
                let f = self.cdt.face(f);
                let w = f.barycentric_interpolation(q);
                let vs = f.vertices();
                let w: [f64; 3] = w.map(|x| x.max(0.0));
                let sum: f64 = w.iter().sum();
                for k in 0..3 {
                    out.push((
                        vs[k].fix().index(),
                        if sum > 0.0 {
                            (w[k] / sum) as f32
                        } else {
                            1.0 / 3.0
                        },
                    ));
                }
            }
            PositionInTriangulation::OutsideOfConvexHull(_) => {
                let mut best = (f32::INFINITY, 0usize, 0usize, 0f32);
                for &(a, b, pa, pb) in &self.hull {
                    let d = pb - pa;
                    let l = d.length_squared();
                    let t = if l > 0.0 {
                        ((p - pa).dot(d) / l).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let dist = (pa + d * t - p).length_squared();
                    if dist < best.0 {
                        best = (dist, a, b, t);
                    }
                }
                if best.0.is_finite() {
                    out.push((best.1, 1.0 - best.3));
                    out.push((best.2, best.3));
                    return best.0.sqrt();
                }
                self.nearest(p, out);
            }
            PositionInTriangulation::NoTriangulation => self.nearest(p, out),
        }
        0.0
    }

    fn nearest(&self, p: Vec2, out: &mut Vec<(usize, f32)>) {
        let best = self
            .cdt
            .fixed_vertices()
            .map(|v| (v.index(), (self.position(v.index()) - p).length_squared()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = best {
            out.push((i, 1.0));
        }
    }
}
