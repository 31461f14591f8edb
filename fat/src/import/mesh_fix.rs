//! Consistent triangle winding, for meshes whose files mix orientations.
//!
//! Two triangles that share an edge face the same side when they traverse
//! that edge in opposite directions. A file that breaks this (CANDIDE-3
//! v3.1.6 does, on 24 triangles of the cheeks and mouth) makes the computed
//! vertex normals cancel where the two orientations meet, and the face
//! shades dark there; glTF viewers that cull back faces drop the flipped
//! triangles altogether. [`orient`] repairs it in two steps:
//!
//! 1. **Agreement.** Over the edge-adjacency graph (edges shared by exactly
//!    two triangles), one orientation is propagated through each connected
//!    component, so every shared edge ends up traversed once each way.
//! 2. **Outside.** Each component is then turned as a whole to the side that
//!    [`Facing`] names as its outside: toward a direction (an open face mask
//!    looks along +z in MPEG-4 coordinates), along the vertex normals the
//!    file gives, or the way most of its triangles were written.
//!
//! Edges with three or more triangles (non-manifold) carry no orientation
//! and do not propagate; a component that cannot be oriented (a Möbius-like
//! strip) keeps the orientation of a spanning tree and is counted in
//! [`Orientation::non_orientable_components`]. Triangles with a repeated or
//! out-of-range corner are left alone. Nothing here panics on any mesh.
//!
//! ```
//! use fat::Mesh;
//! use fat::import::mesh_fix::{Facing, orient};
//! use glam::Vec3;
//!
//! // A strip of two triangles in the z = 0 plane; the second runs clockwise.
//! let mut mesh = Mesh {
//!     positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
//!     triangles: vec![[0, 1, 2], [1, 2, 3]],
//!     ..Default::default()
//! };
//! let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
//! assert_eq!(o.against_neighbours, [1]);
//! assert_eq!(mesh.triangles, [[0, 1, 2], [1, 3, 2]]);
//! ```

use std::collections::VecDeque;
use std::fmt::Write as _;

use glam::Vec3;

use crate::model::Mesh;

/// Which side of a component is its outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Facing {
    /// The side whose area-weighted normals sum toward this direction (for
    /// an open face mask, +z: the face looks along +z).
    Toward(Vec3),
    /// The side the mesh's own vertex normals point to; as written where the
    /// mesh has no normals (or not one per vertex).
    GivenNormals,
    /// The orientation of most of the component's triangles as written.
    AsWritten,
}

/// What [`orient`] found and did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Orientation {
    /// The mesh's triangles.
    pub triangles: usize,
    /// Connected components over shared edges (triangles that can be oriented).
    pub components: usize,
    /// The triangles (indices, ascending) that were wound against the rest
    /// of their component: in each component, the smaller of the two sets
    /// that agreement splits it into. They are now wound like their neighbours.
    pub against_neighbours: Vec<u32>,
    /// Shared edges that both their triangles traversed the same way, before.
    pub mismatched_edges: usize,
    /// Components turned over as a whole so that their outside is the one
    /// [`Facing`] names (their majority was wound the other way).
    pub turned_components: usize,
    /// Triangles whose winding changed, all told.
    pub flipped: usize,
    /// Edges shared by three or more triangles (not propagated across).
    pub non_manifold_edges: usize,
    /// Components in which some shared edge stays mismatched whatever the
    /// orientation (non-orientable surfaces).
    pub non_orientable_components: usize,
    /// Triangles with a repeated or out-of-range corner, left as they are.
    pub skipped: usize,
}

impl Orientation {
    /// Whether the mesh was already consistent and facing out.
    pub fn unchanged(&self) -> bool {
        self.flipped == 0
    }

    /// A one-line account for a model's metadata, or `None` when there is
    /// nothing to say (nothing flipped, nothing left inconsistent).
    pub fn note(&self) -> Option<String> {
        if self.flipped == 0 && self.non_orientable_components == 0 {
            return None;
        }
        let mut s = format!("{} of {} triangles flipped", self.flipped, self.triangles);
        if !self.against_neighbours.is_empty() {
            let _ = write!(
                s,
                "; wound against their neighbours (counted from 0): {}; shared edges that both \
                 their triangles traversed the same way: {}",
                ranges(&self.against_neighbours),
                self.mismatched_edges
            );
        }
        if self.turned_components > 0 {
            let _ = write!(
                s,
                "; {} of {} components turned over whole to face outward",
                self.turned_components, self.components
            );
        }
        if self.non_orientable_components > 0 {
            let _ = write!(
                s,
                "; {} components cannot be oriented consistently (some shared edges stay mismatched)",
                self.non_orientable_components
            );
        }
        Some(s)
    }
}

/// Ascending indices as `1-3, 7, 9-10`.
pub(crate) fn ranges(v: &[u32]) -> String {
    let mut out = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        out.push(if j == i {
            v[i].to_string()
        } else {
            format!("{}-{}", v[i], v[j])
        });
        i = j + 1;
    }
    out.join(", ")
}

/// Makes the winding of `mesh`'s triangles agree across shared edges and
/// turns each connected component to face outward as `facing` says (see the
/// module docs). Texture triangles are reordered with their triangles;
/// positions, normals and texture coordinates are not touched.
pub fn orient(mesh: &mut Mesh, facing: Facing) -> Orientation {
    let n = mesh.triangles.len();
    let vertex_count = mesh.positions.len();
    let usable = |t: &[u32; 3]| {
        t[0] != t[1]
            && t[1] != t[2]
            && t[0] != t[2]
            && t.iter().all(|&i| (i as usize) < vertex_count)
    };
    let mut report = Orientation {
        triangles: n,
        ..Orientation::default()
    };

    // Every directed edge as (low, high, triangle, runs low -> high), sorted
    // so the triangles of one undirected edge are next to each other.
    let mut edges: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(3 * n);
    for (ti, t) in mesh.triangles.iter().enumerate() {
        if !usable(t) {
            report.skipped += 1;
            continue;
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.push((a.min(b), a.max(b), ti as u32, a < b));
        }
    }
    edges.sort_unstable();
    // Per triangle: (neighbour, whether both traverse the shared edge the same way).
    let mut links: Vec<Vec<(u32, bool)>> = vec![Vec::new(); n];
    for group in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        match group {
            [_] => {}
            [p, q] => {
                let same = p.3 == q.3;
                report.mismatched_edges += usize::from(same);
                links[p.2 as usize].push((q.2, same));
                links[q.2 as usize].push((p.2, same));
            }
            _ => report.non_manifold_edges += 1,
        }
    }

    let corner = |t: usize| mesh.triangles[t].map(|i| mesh.positions[i as usize]);
    // Twice the area along the normal, as written.
    let cross = |t: usize| {
        let [a, b, c] = corner(t);
        (b - a).cross(c - a)
    };
    let has_normals = mesh.normals.len() == vertex_count;
    let written_score = |t: usize| -> f32 {
        match facing {
            Facing::Toward(d) => cross(t).dot(d),
            Facing::GivenNormals if has_normals => {
                let along: Vec3 = mesh.triangles[t]
                    .iter()
                    .map(|&i| mesh.normals[i as usize])
                    .sum();
                cross(t).dot(along)
            }
            Facing::GivenNormals | Facing::AsWritten => 0.0,
        }
    };

    // flip[t]: whether triangle t is reversed relative to the file.
    let mut flip: Vec<Option<bool>> = vec![None; n];
    let mut flips = vec![false; n];
    let mut queue = VecDeque::new();
    let mut component = Vec::new();
    for seed in 0..n {
        if flip[seed].is_some() || !usable(&mesh.triangles[seed]) {
            continue;
        }
        report.components += 1;
        component.clear();
        flip[seed] = Some(false);
        queue.push_back(seed);
        let mut orientable = true;
        while let Some(t) = queue.pop_front() {
            component.push(t);
            let ft = flip[t].unwrap_or(false);
            for &(o, same) in &links[t] {
                // Traversing the edge the same way means one of the two must turn.
                let want = ft ^ same;
                match flip[o as usize] {
                    None => {
                        flip[o as usize] = Some(want);
                        queue.push_back(o as usize);
                    }
                    Some(f) if f != want => orientable = false,
                    Some(_) => {}
                }
            }
        }
        report.non_orientable_components += usize::from(!orientable);

        let reversed = component.iter().filter(|&&t| flip[t] == Some(true)).count();
        let kept = component.len() - reversed;
        // The seed's side; `minority_reversed` says which side is smaller.
        let minority_reversed = reversed <= kept;
        report.against_neighbours.extend(
            component
                .iter()
                .filter(|&&t| flip[t] == Some(minority_reversed))
                .map(|&t| t as u32),
        );
        let score: f32 = component
            .iter()
            .map(|&t| {
                let s = written_score(t);
                if flip[t] == Some(true) { -s } else { s }
            })
            .sum();
        // Unless the outside is clear, the component's majority as written decides.
        let turn_all = if score.is_finite() && score != 0.0 {
            score < 0.0
        } else {
            reversed > kept
        };
        if turn_all != (reversed > kept) {
            report.turned_components += 1;
        }
        for &t in &component {
            flips[t] = flip[t].unwrap_or(false) ^ turn_all;
        }
    }
    report.against_neighbours.sort_unstable();

    let tex = mesh.tex_triangles.len() == n;
    for (t, &f) in flips.iter().enumerate() {
        if f {
            mesh.triangles[t].swap(1, 2);
            if tex {
                mesh.tex_triangles[t].swap(1, 2);
            }
            report.flipped += 1;
        }
    }
    report
}

/// Orients every mesh of an imported model as its file gives it (along the
/// file's vertex normals, or its triangles' majority) and notes what changed
/// in the metadata key `winding`, one line per mesh.
pub(crate) fn orient_all(model: &mut crate::FaceModel) {
    let mut notes = Vec::new();
    for mesh in &mut model.meshes {
        if let Some(note) = orient(mesh, Facing::GivenNormals).note() {
            notes.push(format!("mesh `{}`: {note}", mesh.name));
        }
    }
    if !notes.is_empty() {
        model.metadata.insert("winding".into(), notes.join("\n"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shared edge, and how many triangles traverse it each way.
    fn mismatched(triangles: &[[u32; 3]]) -> usize {
        let mut directed = std::collections::BTreeMap::new();
        for t in triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        directed.values().filter(|&&c| c > 1).count()
    }

    /// A strip of `2 * quads` triangles along x in the z = 0 plane, all
    /// counter-clockwise seen from +z.
    fn strip(quads: u32) -> Mesh {
        let mut positions = Vec::new();
        for i in 0..=quads {
            positions.push(Vec3::new(i as f32, 0.0, 0.0));
            positions.push(Vec3::new(i as f32, 1.0, 0.0));
        }
        let mut triangles = Vec::new();
        for i in 0..quads {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
        Mesh {
            positions,
            triangles,
            ..Default::default()
        }
    }

    #[test]
    fn one_flipped_triangle_in_a_strip_is_turned_back() {
        let good = strip(4);
        let mut mesh = good.clone();
        mesh.triangles[3].swap(0, 1);
        assert_eq!(mismatched(&mesh.triangles), 2);
        let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
        assert_eq!(o.against_neighbours, [3]);
        assert_eq!(o.mismatched_edges, 2);
        assert_eq!((o.flipped, o.turned_components, o.components), (1, 0, 1));
        assert_eq!(mismatched(&mesh.triangles), 0);
        // The same triangle, now in the order of its neighbours.
        let mut t = mesh.triangles[3];
        while t[0] != good.triangles[3][0] {
            t.rotate_left(1);
        }
        assert_eq!(t, good.triangles[3]);
        assert_eq!(mesh.triangles[..3], good.triangles[..3]);
        assert_eq!(mesh.triangles[4..], good.triangles[4..]);
    }

    #[test]
    fn a_strip_facing_away_is_turned_over_toward_the_direction() {
        let mut mesh = strip(3);
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
        mesh.triangles[0].swap(1, 2);
        let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
        // Triangle 0 was the odd one out, but it was the one facing +z.
        assert_eq!(o.against_neighbours, [0]);
        assert_eq!((o.flipped, o.turned_components), (5, 1));
        assert_eq!(mesh.triangles, strip(3).triangles);
    }

    #[test]
    fn as_written_keeps_the_majority_and_given_normals_decide_the_side() {
        let mut mesh = strip(2);
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
        mesh.triangles[2].swap(1, 2);
        let mut as_written = mesh.clone();
        let o = orient(&mut as_written, Facing::AsWritten);
        assert_eq!((o.flipped, o.turned_components), (1, 0));
        assert_eq!(mismatched(&as_written.triangles), 0);
        let facing_z = |m: &Mesh, t: [u32; 3]| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(c - a).z
        };
        assert!(
            as_written
                .triangles
                .iter()
                .all(|&t| facing_z(&as_written, t) < 0.0)
        );

        mesh.normals = vec![Vec3::Z; mesh.positions.len()];
        let o = orient(&mut mesh, Facing::GivenNormals);
        assert_eq!((o.flipped, o.turned_components), (3, 1));
        assert_eq!(mesh.triangles, strip(2).triangles);
    }

    #[test]
    fn texture_triangles_turn_with_their_triangles() {
        let mut mesh = strip(2);
        mesh.tex_triangles = mesh.triangles.iter().map(|t| t.map(|i| i + 10)).collect();
        mesh.triangles[1].swap(1, 2);
        mesh.tex_triangles[1].swap(1, 2);
        orient(&mut mesh, Facing::Toward(Vec3::Z));
        for (t, tt) in mesh.triangles.iter().zip(&mesh.tex_triangles) {
            assert_eq!(t.map(|i| i + 10), *tt);
        }
    }

    #[test]
    fn components_are_oriented_each_on_its_own() {
        // A second strip far away, written the other way round: it faces -z
        // and gets turned, the first stays.
        let mut mesh = strip(1);
        let second = strip(1);
        let base = mesh.positions.len() as u32;
        mesh.positions
            .extend(second.positions.iter().map(|p| *p + Vec3::X * 10.0));
        mesh.triangles.extend(
            second
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[2] + base, t[1] + base]),
        );
        let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
        assert_eq!((o.components, o.turned_components, o.flipped), (2, 1, 2));
        assert!(o.against_neighbours.is_empty());
    }

    #[test]
    fn a_moebius_strip_is_reported_and_nothing_panics() {
        // A band of 6 quads whose last quad joins the first with a half twist.
        let k = 6u32;
        let mut positions = Vec::new();
        for i in 0..k {
            let a = i as f32 / k as f32 * std::f32::consts::TAU;
            for s in [1.0, -1.0] {
                let r = 3.0 + s * (a / 2.0).cos();
                positions.push(Vec3::new(r * a.cos(), s * (a / 2.0).sin(), r * a.sin()));
            }
        }
        let mut triangles = Vec::new();
        for i in 0..k {
            let (a, b) = (2 * i, 2 * i + 1);
            let (c, d) = if i + 1 < k {
                (2 * i + 2, 2 * i + 3)
            } else {
                (1, 0)
            };
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
        let mut mesh = Mesh {
            positions,
            triangles,
            ..Default::default()
        };
        let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
        assert_eq!((o.components, o.non_orientable_components), (1, 1));
        assert!(o.note().is_some());
    }

    #[test]
    fn degenerate_out_of_range_and_non_manifold_triangles_are_left_alone() {
        let mut mesh = strip(1);
        mesh.positions.push(Vec3::new(0.5, 0.5, 1.0));
        // A fin on the diagonal edge 0-3: three triangles share it.
        mesh.triangles.push([0, 3, 4]);
        mesh.triangles.push([0, 0, 1]);
        mesh.triangles.push([0, 1, 99]);
        let before = mesh.triangles.clone();
        let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
        assert_eq!((o.skipped, o.non_manifold_edges), (2, 1));
        assert_eq!(mesh.triangles[3..], before[3..]);
        assert_eq!(o.triangles, 5);
    }

    #[test]
    fn an_empty_mesh_has_nothing_to_say() {
        let mut mesh = Mesh::default();
        let o = orient(&mut mesh, Facing::AsWritten);
        assert!(o.unchanged() && o.note().is_none());
        assert_eq!(o.components, 0);
    }

    proptest::proptest! {
        /// On a grid of quads split either way, any set of flipped
        /// triangles is turned back, and the smaller set is the one named.
        #[test]
        fn any_flips_on_a_grid_are_undone(
            w in 1u32..6,
            h in 1u32..6,
            diagonals in proptest::collection::vec(proptest::bool::ANY, 25),
            flips in proptest::collection::vec(proptest::bool::ANY, 50),
        ) {
            let at = |x: u32, y: u32| y * (w + 1) + x;
            let mut positions = Vec::new();
            for y in 0..=h {
                for x in 0..=w {
                    positions.push(Vec3::new(x as f32, y as f32, 0.1 * (x * y) as f32));
                }
            }
            let mut triangles = Vec::new();
            for y in 0..h {
                for x in 0..w {
                    let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1));
                    if diagonals[(y * w + x) as usize] {
                        triangles.extend([[a, b, c], [a, c, d]]);
                    } else {
                        triangles.extend([[a, b, d], [b, c, d]]);
                    }
                }
            }
            let good = triangles.clone();
            let mut flipped = 0;
            for (t, &f) in triangles.iter_mut().zip(&flips) {
                if f {
                    t.swap(0, 2);
                    flipped += 1;
                }
            }
            let mut mesh = Mesh { positions, triangles, ..Default::default() };
            let o = orient(&mut mesh, Facing::Toward(Vec3::Z));
            proptest::prop_assert_eq!(mismatched(&mesh.triangles), 0);
            proptest::prop_assert_eq!(o.components, 1);
            proptest::prop_assert_eq!(o.flipped, flipped);
            proptest::prop_assert_eq!(
                o.against_neighbours.len(),
                flipped.min(good.len() - flipped)
            );
            for (t, g) in mesh.triangles.iter().zip(&good) {
                let mut t = *t;
                while t[0] != g[0] {
                    t.rotate_left(1);
                }
                proptest::prop_assert_eq!(t, *g);
            }
        }
    }

    #[test]
    fn ranges_are_written_short() {
        assert_eq!(ranges(&[1, 2, 3, 7, 9, 10]), "1-3, 7, 9-10");
        assert_eq!(ranges(&[]), "");
    }
}
