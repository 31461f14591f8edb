//! The nearest point of a source surface in the normalised facial space:
//! where the 2D alignment space folds (a surface seen edge-on from the
//! projection axis, like the underside of the chin), the three points
//! around a vertex in 2D can lie on different sheets; where the two faces
//! coincide, the motion is taken from the nearest point of the source's
//! own surface instead.

use std::collections::HashMap;

use glam::Vec3;

/// Triangles of the source in the normalised space, bucketed in a grid.
pub struct Surface {
    tris: Vec<[u32; 3]>,
    cell: f32,
    grid: HashMap<(i32, i32, i32), Vec<u32>>,
}

fn key(p: Vec3, cell: f32) -> (i32, i32, i32) {
    let k = (p / cell).floor();
    (k.x as i32, k.y as i32, k.z as i32)
}

/// The point of triangle `abc` nearest `p`, as barycentric weights.
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> [f32; 3] {
    // Ericson, Real-Time Collision Detection, 5.1.5.
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = va + vb + vc;
    if denom.abs() < 1e-30 {
        return [1.0 / 3.0; 3];
    }
    let (v, w) = (vb / denom, vc / denom);
    [1.0 - v - w, v, w]
}

impl Surface {
    /// Buckets `tris` (indices into `points`).
    pub fn new(points: &[Vec3], tris: Vec<[u32; 3]>) -> Surface {
        let mut total = 0.0f32;
        let mut n = 0usize;
        for t in &tris {
            let [a, b, c] = t.map(|i| points[i as usize]);
            total += (a - b).length() + (b - c).length() + (c - a).length();
            n += 3;
        }
        let cell = if n > 0 {
            (2.0 * total / n as f32).max(1e-3)
        } else {
            1.0
        };
        let mut grid: HashMap<(i32, i32, i32), Vec<u32>> = HashMap::new();
        for (i, t) in tris.iter().enumerate() {
            let [a, b, c] = t.map(|i| points[i as usize]);
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                continue;
            }
            let (lo, hi) = (key(a.min(b).min(c), cell), key(a.max(b).max(c), cell));
            // A triangle far larger than the cells (a sliver across the
            // face) goes in its corners' cells only.
            let span =
                (hi.0 - lo.0 + 1) as i64 * (hi.1 - lo.1 + 1) as i64 * (hi.2 - lo.2 + 1) as i64;
            if span > 512 {
                for p in [a, b, c] {
                    grid.entry(key(p, cell)).or_default().push(i as u32);
                }
                continue;
            }
            for x in lo.0..=hi.0 {
                for y in lo.1..=hi.1 {
                    for z in lo.2..=hi.2 {
                        grid.entry((x, y, z)).or_default().push(i as u32);
                    }
                }
            }
        }
        Surface { tris, cell, grid }
    }

    /// The nearest point to `p` on any triangle, and the nearest on a
    /// triangle that `accept` takes if it is within `2 d + slack` (`d` the
    /// distance of the first): each as its three corners, their weights
    /// and the distance. One walk over the grid finds both.
    pub fn nearest(
        &self,
        points: &[Vec3],
        p: Vec3,
        accept: &dyn Fn(&[u32; 3]) -> bool,
        slack: f32,
    ) -> Option<(Hit, Option<Hit>)> {
        if self.tris.is_empty() || !p.is_finite() {
            return None;
        }
        let c = key(p, self.cell);
        let mut any: Option<(f32, [u32; 3], [f32; 3])> = None;
        let mut own: Option<(f32, [u32; 3], [f32; 3])> = None;
        for ring in 0..24i32 {
            for x in c.0 - ring..=c.0 + ring {
                for y in c.1 - ring..=c.1 + ring {
                    for z in c.2 - ring..=c.2 + ring {
                        let edge = (x - c.0).abs().max((y - c.1).abs()).max((z - c.2).abs());
                        if edge != ring {
                            continue;
                        }
                        let Some(list) = self.grid.get(&(x, y, z)) else {
                            continue;
                        };
                        for &i in list {
                            let t = self.tris[i as usize];
                            let [a, b, cc] = t.map(|i| points[i as usize]);
                            let w = closest_on_triangle(p, a, b, cc);
                            let q = a * w[0] + b * w[1] + cc * w[2];
                            let d = (q - p).length_squared();
                            if any.is_none_or(|bb| d < bb.0) {
                                any = Some((d, t, w));
                            }
                            if own.is_none_or(|bb| d < bb.0) && accept(&t) {
                                own = Some((d, t, w));
                            }
                        }
                    }
                }
            }
            let reach = ring as f32 * self.cell;
            if let Some((d, _, _)) = any
                && d.sqrt() <= reach
            {
                // The own side's is wanted only up to twice as far.
                let enough = 2.0 * d.sqrt() + slack;
                if own.is_some_and(|o| o.0.sqrt() <= reach) || reach > enough {
                    break;
                }
            }
        }
        let hit = |(d, t, w): (f32, [u32; 3], [f32; 3])| Hit {
            corners: t,
            weights: w,
            distance: d.sqrt(),
        };
        let any = hit(any?);
        let own = own
            .map(hit)
            .filter(|o| o.distance <= 2.0 * any.distance + slack);
        Some((any, own))
    }
}

/// A point of a source surface: its triangle's corners, their weights and
/// the distance to the point asked about.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub corners: [u32; 3],
    pub weights: [f32; 3],
    pub distance: f32,
}
