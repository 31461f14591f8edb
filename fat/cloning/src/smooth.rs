//! Smoothing the cloned motion over the target's own mesh where the source
//! is much coarser than the target.
//!
//! Each target vertex takes its motion as the barycentric mix of the three
//! source vertices around it: inside a source triangle the motion is
//! linear, and it bends along the triangle's edges. On a source as coarse
//! as the target that bend is the source's own look; on a target whose
//! edges are ten times shorter (CANDIDE-3, 113 vertices, onto the demo
//! face, 18,580) its fine, smooth surface shows the bend as a straight
//! crease drawn along the source's edge (from the mouth corners down to the
//! chin, across the forehead). Here the weights of every target vertex are
//! diffused over the target's mesh by a few steps of a mean-value
//! Laplacian, as far as a fraction of the local source triangle's size:
//! the bends are rounded off over that width, while the motion inside the
//! triangles, linear, stays as it was (mean-value weights reproduce a
//! linear field on a flat neighbourhood). Weights, not displacements, are
//! smoothed, so the cloned tables stay linear in the source's motion and
//! the smoothing is done once for all of them.
//!
//! What must not mix does not: the vertices of the two lips and lids are
//! never neighbours here (an edge between the upper and the lower side of
//! a line is dropped, and copies of one position on both sides stay apart),
//! and the border of the mesh, the lips' and lids' openings among it, is
//! smoothed along itself only; where the two lips' copies of the contact
//! line share a position (a closed mouth), they keep their motion, so the
//! mouth opens exactly as much as without the smoothing. Smoothing rounds
//! off the peak of the motion at a source vertex as well (by a fifth at the
//! brows of CANDIDE-3's surprise), and a target feature point is aligned
//! onto the source's and takes its motion: what the smoothing took away at
//! each feature point is given back under a smooth bump about it, so every
//! feature point keeps its motion exactly. A vertex that takes its motion
//! from the source's surface (the faces coincide: the same face remeshed)
//! and a target no finer than the source are not smoothed.

use std::collections::HashMap;

use glam::Vec3;

use crate::space::Side;

/// How far (as a fraction of the local source edge length, one standard
/// deviation of the diffusion) the bends are rounded off over.
pub const WIDTH: f32 = 0.2;

/// Below this ratio of the source's local edge length to the target's, the
/// target is not smoothed; above [`FULL_RATIO`], by the whole [`WIDTH`].
const START_RATIO: f32 = 1.5;
const FULL_RATIO: f32 = 3.0;

/// The largest share of its neighbours' weights a vertex takes in one step
/// (a lazier step keeps the diffusion from oscillating).
const MAX_STEP: f32 = 0.5;

/// At most this many steps (the width is reached by fewer where the target
/// is less dense than that needs).
const MAX_STEPS: usize = 64;

/// Weights below this are dropped after each step (a tail that moves no
/// vertex by anything one could see).
const PRUNE: f32 = 1e-6;

/// One target vertex to smooth.
pub struct Vertex {
    /// Its position in the normalised facial space (copies of a position in
    /// several meshes are the same vertex here).
    pub norm: Vec3,
    /// Its side of the lip and eyelid lines.
    pub side: Side,
    /// The source vertices and weights its motion is mixed from.
    pub weights: Vec<(u32, f32)>,
    /// How much of the motion comes from the source's surface (the faces
    /// coincide there; 0 to 1): that part is not smoothed.
    pub surface: f32,
}

/// Whether two sides are the two sides of one line.
fn opposite(a: Side, b: Side) -> bool {
    matches!((a, b), (Some((i, s)), Some((j, t))) if i == j && s != 0 && t != 0 && s != t)
}

/// The side class a vertex is welded by: its side when it is strictly on
/// one, else none.
fn strict(side: Side) -> Side {
    side.filter(|x| x.1 != 0)
}

/// Smooths the weights of the vertices of `meshes` (each a list of vertices
/// and its triangles, indices into that list) in place. `source_edge` is,
/// per source vertex (the global index the weights use), the mean length of
/// its mesh edges in the source's normalised space (0 for none). Returns
/// the number of steps taken (0 when nothing needed smoothing).
pub fn smooth(
    meshes: &mut [(Vec<Vertex>, &[[u32; 3]])],
    source_edge: &[f32],
    held: &[(usize, usize)],
) -> usize {
    // The same face remeshed takes all its motion from the source's surface.
    if meshes
        .iter()
        .all(|(v, _)| v.iter().all(|x| x.surface >= 1.0))
    {
        return 0;
    }
    // Welded nodes: one per position and strict side (a position with
    // vertices on both sides of a line, like the doubled mouth line of a
    // closed mouth, stays two nodes; a vertex on no side there stays alone,
    // so it cannot join the two).
    let mut groups: HashMap<[u32; 3], Vec<(usize, usize)>> = HashMap::new();
    for (m, (verts, _)) in meshes.iter().enumerate() {
        for (v, x) in verts.iter().enumerate() {
            if x.norm.is_finite() {
                groups
                    .entry(x.norm.to_array().map(f32::to_bits))
                    .or_default()
                    .push((m, v));
            }
        }
    }
    let mut node_of: Vec<Vec<usize>> = meshes
        .iter()
        .map(|(v, _)| vec![usize::MAX; v.len()])
        .collect();
    let mut members: Vec<Vec<(usize, usize)>> = Vec::new();
    // Nodes at a position shared with the other side of a line (the lips'
    // contact line of a closed mouth): they keep their motion, so that the
    // lips open exactly as much as without the smoothing (each lip smoothed
    // on its own would move its copy of the line differently).
    let mut contact: Vec<bool> = Vec::new();
    let mut keys: Vec<_> = groups.into_iter().collect();
    keys.sort_by_key(|(k, _)| *k);
    for (_, group) in keys {
        let sides: Vec<Side> = group
            .iter()
            .map(|&(m, v)| strict(meshes[m].0[v].side))
            .collect();
        let split = sides.iter().any(|a| sides.iter().any(|b| opposite(*a, *b)));
        let mut classes: Vec<(Side, usize)> = Vec::new();
        for (&(m, v), &side) in group.iter().zip(&sides) {
            let class = if split && side.is_none() {
                None
            } else {
                classes.iter().find(|c| c.0 == side).map(|c| c.1)
            };
            let node = match class {
                Some(n) => n,
                None => {
                    members.push(Vec::new());
                    contact.push(split);
                    let n = members.len() - 1;
                    if !(split && side.is_none()) {
                        classes.push((side, n));
                    }
                    n
                }
            };
            members[node].push((m, v));
            node_of[m][v] = node;
        }
    }
    let n = members.len();
    let pos: Vec<Vec3> = members
        .iter()
        .map(|ms| meshes[ms[0].0].0[ms[0].1].norm)
        .collect();
    let side: Vec<Side> = members
        .iter()
        .map(|ms| {
            ms.iter()
                .map(|&(m, v)| meshes[m].0[v].side)
                .find(|s| strict(*s).is_some())
                .unwrap_or(meshes[ms[0].0].0[ms[0].1].side)
        })
        .collect();

    // Edges between nodes, with how many triangles use each (one: the
    // mesh's border) and the mean-value weights of the triangles' corners.
    let mut tris_on: HashMap<(usize, usize), u32> = HashMap::new();
    let mut mean_value: HashMap<(usize, usize), f32> = HashMap::new();
    for (m, (verts, triangles)) in meshes.iter().enumerate() {
        for t in triangles.iter() {
            if t.iter().any(|&i| i as usize >= verts.len()) {
                continue;
            }
            let k = t.map(|i| node_of[m][i as usize]);
            if k.contains(&usize::MAX) || k[0] == k[1] || k[1] == k[2] || k[0] == k[2] {
                continue;
            }
            for c in 0..3 {
                let (i, j, l) = (k[c], k[(c + 1) % 3], k[(c + 2) % 3]);
                *tris_on.entry((i.min(j), i.max(j))).or_default() += 1;
                let (ej, el) = (pos[j] - pos[i], pos[l] - pos[i]);
                let (lj, ll) = (ej.length(), el.length());
                if !(lj > 0.0 && ll > 0.0) {
                    continue;
                }
                let angle = (ej.dot(el) / (lj * ll)).clamp(-1.0, 1.0).acos();
                let half = (0.5 * angle).tan();
                if !half.is_finite() {
                    continue;
                }
                *mean_value.entry((i, j)).or_default() += half / lj;
                *mean_value.entry((i, l)).or_default() += half / ll;
            }
        }
    }
    let border: Vec<(usize, usize)> = tris_on
        .iter()
        .filter(|(e, c)| **c == 1 && !opposite(side[e.0], side[e.1]))
        .map(|(e, _)| *e)
        .collect();
    let mut on_border = vec![Vec::new(); n];
    for &(a, b) in &border {
        on_border[a].push(b);
        on_border[b].push(a);
    }
    // Per node: its neighbours and their shares (summing to 1). Inside the
    // mesh, the mean-value weights; on its border, the two border
    // neighbours by inverse length (linear along the border); a node where
    // the border branches or ends is held.
    let mut nbrs: Vec<Vec<(usize, f32)>> = vec![Vec::new(); n];
    for (&(i, j), &w) in &mean_value {
        if on_border[i].is_empty() && !opposite(side[i], side[j]) && w > 0.0 {
            nbrs[i].push((j, w));
        }
    }
    for (i, b) in on_border.iter().enumerate() {
        if b.len() == 2 {
            for &j in b {
                let l = (pos[j] - pos[i]).length();
                if l > 0.0 {
                    nbrs[i].push((j, 1.0 / l));
                }
            }
        }
    }
    for list in &mut nbrs {
        list.sort_by_key(|x| x.0);
        let sum: f32 = list.iter().map(|x| x.1).sum();
        if sum > 0.0 && sum.is_finite() {
            for x in list.iter_mut() {
                x.1 /= sum;
            }
        } else {
            list.clear();
        }
    }

    // Per node: the width to smooth over, and the mean squared step.
    let mut weights: Vec<Vec<(u32, f32)>> = Vec::with_capacity(n);
    let mut sigma = vec![0.0f32; n];
    let mut step2 = vec![0.0f32; n];
    for i in 0..n {
        let mut w: Vec<(u32, f32)> = Vec::new();
        let mut surface = 0.0f32;
        for &(m, v) in &members[i] {
            let x = &meshes[m].0[v];
            w.extend(x.weights.iter().copied());
            surface = surface.max(x.surface);
        }
        let k = 1.0 / members[i].len() as f32;
        let w = merge(w, k);
        step2[i] = nbrs[i]
            .iter()
            .map(|&(j, s)| s * (pos[j] - pos[i]).length_squared())
            .sum();
        let (mut h_src, mut sum) = (0.0f32, 0.0f32);
        for &(g, wt) in &w {
            if let Some(&e) = source_edge.get(g as usize)
                && e > 0.0
            {
                h_src += e * wt;
                sum += wt;
            }
        }
        let mean_edge: f32 = {
            let ls: Vec<f32> = nbrs[i]
                .iter()
                .map(|&(j, _)| (pos[j] - pos[i]).length())
                .collect();
            ls.iter().sum::<f32>() / ls.len().max(1) as f32
        };
        if sum > 0.0 && mean_edge > 0.0 && step2[i] > 0.0 {
            let h_src = h_src / sum;
            let ratio = h_src / mean_edge;
            let t = ((ratio - START_RATIO) / (FULL_RATIO - START_RATIO)).clamp(0.0, 1.0);
            let ramp = t * t * (3.0 - 2.0 * t);
            sigma[i] = WIDTH * h_src * ramp * (1.0 - surface.clamp(0.0, 1.0));
        }
        weights.push(w);
    }
    // A random walk that moves with probability `a` per step to a
    // neighbour at squared distance `step2` on average spreads, over `N`
    // steps, to a variance of N·a·step2 (over both directions of the
    // surface): a Gaussian of deviation sigma per direction needs 2·sigma².
    let need = (0..n)
        .filter(|&i| sigma[i] > 0.0)
        .map(|i| 2.0 * sigma[i] * sigma[i] / (MAX_STEP * step2[i]))
        .fold(0.0f32, f32::max);
    if need <= 0.0 || !need.is_finite() {
        return 0;
    }
    let steps = (need.ceil() as usize).clamp(1, MAX_STEPS);
    let alpha: Vec<f32> = (0..n)
        .map(|i| {
            if sigma[i] > 0.0 && !contact[i] {
                (2.0 * sigma[i] * sigma[i] / (steps as f32 * step2[i])).min(MAX_STEP)
            } else {
                0.0
            }
        })
        .collect();

    let raw = weights.clone();
    let mut dense = vec![0.0f32; source_edge.len()];
    let mut touched: Vec<u32> = Vec::new();
    for _ in 0..steps {
        let mut next = weights.clone();
        for i in 0..n {
            let a = alpha[i];
            if a <= 0.0 || nbrs[i].is_empty() {
                continue;
            }
            let mut add = |w: &[(u32, f32)], k: f32| {
                for &(g, x) in w {
                    let slot = &mut dense[g as usize];
                    if *slot == 0.0 {
                        touched.push(g);
                    }
                    *slot += x * k;
                }
            };
            add(&weights[i], 1.0 - a);
            for &(j, s) in &nbrs[i] {
                add(&weights[j], a * s);
            }
            touched.sort_unstable();
            touched.dedup();
            let out = &mut next[i];
            out.clear();
            for &g in &touched {
                let x = std::mem::take(&mut dense[g as usize]);
                if x.abs() > PRUNE {
                    out.push((g, x));
                }
            }
            touched.clear();
        }
        weights = next;
    }

    // The feature points get their motion back: what the smoothing took
    // away at a feature point is added back about it under a bump
    // (1 - (d/R)²)² of the distance d along the mesh (so never across the
    // lips or lids), R four widths of the smoothing; where bumps overlap,
    // the residuals blend by inverse square distance, so each feature point
    // gets exactly its own.
    let held: Vec<usize> = {
        let mut h: Vec<usize> = held
            .iter()
            .filter_map(|&(m, v)| node_of.get(m).and_then(|x| x.get(v)).copied())
            .filter(|&i| i < n)
            .collect();
        h.sort_unstable();
        h.dedup();
        h
    };
    let mut adjacent: Vec<Vec<(usize, f32)>> = vec![Vec::new(); n];
    for &(a, b) in tris_on.keys() {
        if !opposite(side[a], side[b]) {
            let l = (pos[a] - pos[b]).length();
            adjacent[a].push((b, l));
            adjacent[b].push((a, l));
        }
    }
    let mut changed = alpha.iter().map(|a| *a > 0.0).collect::<Vec<bool>>();
    // Per node: the feature points within reach, by the bump of each and
    // the distance to it.
    let mut near: HashMap<usize, Vec<(usize, f32, f32)>> = HashMap::new();
    let mut residuals: Vec<Vec<(u32, f32)>> = Vec::with_capacity(held.len());
    for (k, &f) in held.iter().enumerate() {
        residuals.push(
            merge(
                raw[f]
                    .iter()
                    .copied()
                    .chain(weights[f].iter().map(|&(g, x)| (g, -x)))
                    .collect(),
                1.0,
            )
            .into_iter()
            .filter(|x| x.1.abs() > PRUNE)
            .collect(),
        );
        let reach = HOLD_REACH * sigma_near(f, &adjacent, &sigma);
        if reach <= 0.0 {
            continue;
        }
        for (i, d) in geodesic(f, reach, &adjacent) {
            let q = 1.0 - (d / reach).powi(2);
            near.entry(i).or_default().push((k, q * q, d));
        }
    }
    let mut keys: Vec<usize> = near.keys().copied().collect();
    keys.sort_unstable();
    for i in keys {
        let list = &near[&i];
        if contact[i] || list.iter().all(|&(k, _, _)| residuals[k].is_empty()) {
            continue;
        }
        // Inverse-square distance weights, each tapered by its bump: the
        // feature point itself takes its own residual alone; between close
        // ones (the chin's) the residuals blend, rather than each falling
        // to nothing under a narrow bump of its own. The whole fades out
        // with the bumps.
        let mut shares: Vec<(usize, f32)> = Vec::new();
        if let Some(&(k, _, _)) = list.iter().find(|x| x.2 <= 0.0) {
            shares.push((k, 1.0));
        } else {
            let total: f32 = list.iter().map(|&(_, b, d)| b / (d * d)).sum();
            if !(total > 0.0 && total.is_finite()) {
                continue;
            }
            shares.extend(list.iter().map(|&(k, b, d)| (k, b / (d * d) / total)));
        }
        let fade = 1.0 - list.iter().map(|x| 1.0 - x.1).product::<f32>();
        let mut w = std::mem::take(&mut weights[i]);
        for (k, share) in shares {
            w.extend(residuals[k].iter().map(|&(g, x)| (g, x * share * fade)));
        }
        weights[i] = merge(w, 1.0)
            .into_iter()
            .filter(|x| x.1.abs() > PRUNE)
            .collect();
        changed[i] = true;
    }
    for &f in &held {
        // Exactly, and a point whose neighbourhood was not smoothed stays.
        if changed[f] {
            weights[f] = raw[f].clone();
        }
    }
    for i in 0..n {
        if !changed[i] {
            continue;
        }
        for &(m, v) in &members[i] {
            meshes[m].0[v].weights = weights[i].clone();
        }
    }
    steps
}

/// How far (in widths of the smoothing) a feature point's motion is given
/// back about it.
const HOLD_REACH: f32 = 4.0;

/// The largest smoothing width among a node and its neighbours (a feature
/// point on a held border, whose own width may be 0).
fn sigma_near(f: usize, adjacent: &[Vec<(usize, f32)>], sigma: &[f32]) -> f32 {
    adjacent[f]
        .iter()
        .map(|&(j, _)| sigma[j])
        .fold(sigma[f], f32::max)
}

/// The nodes within `reach` of `from` along the mesh's edges, with their
/// distance (Dijkstra).
fn geodesic(from: usize, reach: f32, adjacent: &[Vec<(usize, f32)>]) -> Vec<(usize, f32)> {
    let mut best: HashMap<usize, f32> = HashMap::new();
    let mut heap = std::collections::BinaryHeap::new();
    best.insert(from, 0.0);
    heap.push((std::cmp::Reverse(0u32), from));
    while let Some((std::cmp::Reverse(key), i)) = heap.pop() {
        let d = f32::from_bits(key);
        if best.get(&i).is_some_and(|&b| b < d) {
            continue;
        }
        for &(j, l) in &adjacent[i] {
            let nd = d + l;
            if nd < reach && best.get(&j).is_none_or(|&b| nd < b) {
                best.insert(j, nd);
                // Non-negative floats order like their bits.
                heap.push((std::cmp::Reverse(nd.to_bits()), j));
            }
        }
    }
    let mut out: Vec<(usize, f32)> = best.into_iter().collect();
    out.sort_by_key(|x| x.0);
    out
}

/// `w` with entries of one source vertex summed, sorted, each times `k`.
fn merge(mut w: Vec<(u32, f32)>, k: f32) -> Vec<(u32, f32)> {
    w.sort_by_key(|x| x.0);
    let mut out: Vec<(u32, f32)> = Vec::with_capacity(w.len());
    for (g, x) in w {
        match out.last_mut() {
            Some(last) if last.0 == g => last.1 += x * k,
            _ => out.push((g, x * k)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid `w` x `h` of unit squares above the line y = 0 (side +1) and
    /// one below (side -1), the line's vertices doubled, plus `bridge`
    /// triangles joining the two; `weights` gives each vertex's weights by
    /// its position.
    fn two_lips(
        w: usize,
        h: usize,
        bridge: bool,
        weights: &dyn Fn(Vec3, i8) -> Vec<(u32, f32)>,
    ) -> (Vec<Vertex>, Vec<[u32; 3]>) {
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for (s, dir) in [(1i8, 1.0f32), (-1, -1.0)] {
            let base = verts.len() as u32;
            for j in 0..=h {
                for i in 0..=w {
                    let p = Vec3::new(i as f32, dir * j as f32, 0.0);
                    verts.push(Vertex {
                        norm: p * 0.1,
                        side: Some((0, s)),
                        weights: weights(p, s),
                        surface: 0.0,
                    });
                }
            }
            let at = |i: usize, j: usize| base + (j * (w + 1) + i) as u32;
            for j in 0..h {
                for i in 0..w {
                    tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
        }
        if bridge {
            // A triangle across the opening: its upper-lower edges are
            // never used.
            let lower = ((h + 1) * (w + 1)) as u32;
            let up = (w + 1) as u32 + 3;
            tris.push([up, lower + (w + 1) as u32 + 3, lower + (w + 1) as u32 + 4]);
        }
        (verts, tris)
    }

    #[test]
    fn the_two_sides_of_a_line_never_mix() {
        // Each lip moves with a source of its own, its copy of the line too.
        let (verts, tris) = two_lips(12, 6, true, &|_, s| vec![(u32::from(s < 0), 1.0)]);
        let upper: Vec<bool> = verts.iter().map(|v| v.side == Some((0, 1))).collect();
        let mut meshes = vec![(verts, tris.as_slice())];
        // Source edges ten target edges long: smoothed fully.
        let steps = smooth(&mut meshes, &[1.0, 1.0], &[]);
        assert!(steps > 0);
        for (v, x) in meshes[0].0.iter().enumerate() {
            let other = if upper[v] { 1 } else { 0 };
            assert!(
                x.weights.iter().all(|w| w.0 != other),
                "vertex {v} at {} ({:?}) took weights {:?}",
                x.norm,
                x.side,
                x.weights
            );
        }
    }

    /// A hat over the x axis: 1 at x = 6, 0 at 0 and 12, from the weights
    /// of sources 0 (the peak) and 1.
    fn hat(p: Vec3, _side: i8) -> Vec<(u32, f32)> {
        let k = 1.0 - (p.x - 6.0).abs() / 6.0;
        vec![(0, k), (1, 1.0 - k)]
    }

    #[test]
    fn a_target_as_coarse_as_the_source_is_left_alone() {
        let (verts, tris) = two_lips(12, 6, false, &hat);
        let before: Vec<_> = verts.iter().map(|v| v.weights.clone()).collect();
        let mut meshes = vec![(verts, tris.as_slice())];
        // Source edges as long as the target's (0.1).
        assert_eq!(smooth(&mut meshes, &[0.1, 0.1], &[]), 0);
        let after: Vec<_> = meshes[0].0.iter().map(|v| v.weights.clone()).collect();
        assert_eq!(before, after);
    }

    #[test]
    fn bends_are_rounded_off_and_held_points_keep_their_weights() {
        let (verts, tris) = two_lips(12, 6, false, &hat);
        let raw: Vec<_> = verts.iter().map(|v| v.weights.clone()).collect();
        let peak = verts
            .iter()
            .position(|v| v.norm == Vec3::new(0.6, 0.3, 0.0))
            .unwrap();
        let beside = verts
            .iter()
            .position(|v| v.norm == Vec3::new(0.6, 0.1, 0.0))
            .unwrap();
        let mut meshes = vec![(verts, tris.as_slice())];
        assert!(smooth(&mut meshes, &[1.0, 1.0], &[(0, peak)]) > 0);
        let share = |v: usize| {
            meshes[0].0[v]
                .weights
                .iter()
                .find(|w| w.0 == 0)
                .map_or(0.0, |w| w.1)
        };
        // The held point exactly; elsewhere on the bend the peak is rounded
        // off, and each vertex's weights still sum to one.
        assert_eq!(meshes[0].0[peak].weights, raw[peak]);
        assert!(share(beside) < 0.99, "{}", share(beside));
        for x in &meshes[0].0 {
            let sum: f32 = x.weights.iter().map(|w| w.1).sum();
            assert!((sum - 1.0).abs() < 1e-3, "{sum} at {}", x.norm);
        }
    }
}
