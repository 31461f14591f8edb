//! The FAT mesh tables as morph targets for the page's GPU path.
//!
//! A FAT mesh table is piecewise linear in its variable: at a value between
//! borders `lo` and `hi` (fraction `t`) a vertex moves by
//! `(1 - t) D[lo] + t D[hi]`, where `D[b]` is its displacement at border `b`
//! (zero at the border 0). So every border but the zero one is a morph
//! target whose deltas are `D[b]`, and a frame's weights are two numbers a
//! table: `(1 - t) * factor` and `t * factor`, with the variable and factor
//! of [`player::Engine::table_inputs`] and the segment of
//! [`fat::eval::Segment::locate`], exactly as the engine's own deformation
//! reads them. The positions the vertex shader forms are the engine's (up to
//! the order of float additions).
//!
//! The page computes the targets once per face in the lazily loaded
//! `facekit-gpu.wasm` (feature `gpu-module`, [`MorphSet::to_bytes`]) and
//! the weights each frame in `js/gpu.js` (the arithmetic of
//! [`MorphSet::set_weights`], in `Math.fround` steps) from the core's
//! [`crate::Player::table_inputs`]: the core wasm, which every page loads,
//! carries none of it.
//!
//! The deltas are stored per vertex (CSR), not per target: a target touches
//! a few hundred of the face's vertices, so dense per-target textures (as
//! three.js keeps them) would hold mostly zeros (hundreds of megabytes for
//! the demo face); per vertex the vertex shader reads only its own entries,
//! and skips those whose target has no weight this frame.
//!
//! Normals: the engine recomputes area-weighted normals from the deformed
//! surface, which a vertex shader cannot (it sees one vertex). Each entry
//! also carries the change of the engine's vertex normals when its table
//! sits at that border alone ([`player::Engine::normals_of`]), so a table
//! acting alone at a border gives the engine's normal exactly; in between
//! and where tables combine it is the first-order approximation that
//! `player/gltf` writes into GLB morph targets as well.

use crate::WebError;
use fat::FaceModel;
use fat::eval::Segment;
use glam::Vec3;
use player::Engine;

/// Floats per entry: position delta x, y, z, the target's number, then the
/// normal delta x, y, z and a zero (two RGBA32F texels).
pub const ENTRY_FLOATS: usize = 8;

/// Normal changes shorter than this (squared) are left out: below what an
/// 8-bit channel can show.
const MIN_NORMAL_DELTA_SQ: f32 = 1e-10;

/// One usable mesh table (the engine's rule: a zero border, at least two
/// borders, some vertices).
#[derive(Clone, Debug)]
struct TablePlan {
    fat: usize,
    zero: usize,
    borders: Vec<f32>,
    /// The target of border `b` is `first_target + b`, minus one past the
    /// zero border (which has none).
    first_target: u32,
}

impl TablePlan {
    fn target(&self, border: usize) -> Option<u32> {
        match border.cmp(&self.zero) {
            std::cmp::Ordering::Less => Some(self.first_target + border as u32),
            std::cmp::Ordering::Equal => None,
            std::cmp::Ordering::Greater => Some(self.first_target + border as u32 - 1),
        }
    }
}

/// The morph targets of a face and their per-vertex deltas.
#[derive(Clone, Debug)]
pub struct MorphSet {
    tables: Vec<TablePlan>,
    target_count: usize,
    /// Per vertex of the flat arrays: first entry, entry count.
    ranges: Vec<u32>,
    /// Vertex after vertex.
    entries: Vec<[f32; ENTRY_FLOATS]>,
    weights: Vec<f32>,
    /// The neutral positions in their meshes' own coordinates, and the
    /// engine's normals of the neutral surface, 3 floats a vertex.
    neutral: Vec<f32>,
    neutral_normals: Vec<f32>,
}

impl MorphSet {
    /// The targets of `model`'s mesh tables, its meshes' vertices one after
    /// the other as [`crate::Player`] lays them out; an error when the
    /// engine refuses the model.
    pub fn of_model(model: &FaceModel) -> Result<MorphSet, WebError> {
        let engine = Engine::new(model)?;
        let mut offsets = Vec::with_capacity(model.meshes.len());
        let mut total = 0;
        for m in &model.meshes {
            offsets.push(total);
            total += m.positions.len();
        }
        Ok(MorphSet::new(model, &engine, &offsets))
    }

    /// The targets of `model`'s mesh tables; `vertex_offsets` says where
    /// each mesh starts in the flat vertex arrays.
    pub fn new(model: &FaceModel, engine: &Engine, vertex_offsets: &[usize]) -> MorphSet {
        let total = vertex_offsets.last().map_or(0, |&o| {
            o + model.meshes.last().map_or(0, |m| m.positions.len())
        });
        let mut tables = Vec::new();
        let mut target_count = 0u32;
        // The entries as they are found, table after table; the last float
        // holds the vertex's number (its bits) until they are sorted.
        let mut entries: Vec<[f32; ENTRY_FLOATS]> = Vec::new();
        let rest_normals: Vec<Vec<Vec3>> = (0..model.meshes.len())
            .map(|m| {
                engine
                    .normals_of(m, &model.meshes[m].positions)
                    .unwrap_or_default()
            })
            .collect();
        for (fi, fat) in model.fats.iter().enumerate() {
            for t in &fat.meshes {
                let Some(zero) = t.borders.iter().position(|&b| b == 0.0) else {
                    continue;
                };
                let Some(mesh) = model.meshes.get(t.mesh) else {
                    continue;
                };
                if t.vertices.is_empty() || t.borders.len() < 2 {
                    continue;
                }
                let plan = TablePlan {
                    fat: fi,
                    zero,
                    borders: t.borders.clone(),
                    first_target: target_count,
                };
                target_count += t.borders.len() as u32 - 1;
                let n = t.vertices.len();
                let base = vertex_offsets[t.mesh] as u32;
                let rest = &rest_normals[t.mesh];
                for b in 0..t.borders.len() {
                    let Some(target) = plan.target(b) else {
                        continue;
                    };
                    let d = &t.displacements[b * n..(b + 1) * n];
                    let mut moved = mesh.positions.clone();
                    for (&v, &dv) in t.vertices.iter().zip(d) {
                        moved[v as usize] += dv;
                    }
                    let normals = engine.normals_of(t.mesh, &moved).unwrap_or_default();
                    // Vertices the table moves, and those whose normal it
                    // turns (their neighbours), in ascending order.
                    let mut k = 0;
                    for (v, (nb, n0)) in normals.iter().zip(rest).enumerate() {
                        let mut pd = Vec3::ZERO;
                        if k < n && t.vertices[k] as usize == v {
                            pd = d[k];
                            k += 1;
                        }
                        let nd = *nb - *n0;
                        if pd != Vec3::ZERO || nd.length_squared() > MIN_NORMAL_DELTA_SQ {
                            let vertex = f32::from_bits(base + v as u32);
                            let t = target as f32;
                            entries.push([pd.x, pd.y, pd.z, t, nd.x, nd.y, nd.z, vertex]);
                        }
                    }
                }
                tables.push(plan);
            }
        }
        // Grouped by vertex, each vertex's in table order (the order the
        // engine adds them in: targets are numbered in it), sorted in place
        // so the entries are held once.
        entries.sort_unstable_by_key(|e| (e[7].to_bits(), e[3] as u32));
        let mut ranges = vec![0u32; total * 2];
        for e in &mut entries {
            ranges[e[7].to_bits() as usize * 2 + 1] += 1;
            e[7] = 0.0;
        }
        let mut next = 0u32;
        for r in ranges.chunks_exact_mut(2) {
            r[0] = next;
            next += r[1];
        }
        let flat = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
        MorphSet {
            neutral: model
                .meshes
                .iter()
                .flat_map(|m| flat(&m.positions))
                .collect(),
            neutral_normals: rest_normals.iter().flat_map(|n| flat(n)).collect(),
            tables,
            target_count: target_count as usize,
            ranges,
            entries,
            weights: vec![0.0; target_count as usize],
        }
    }

    /// How many targets (borders of mesh tables other than the zero one).
    pub fn target_count(&self) -> usize {
        self.target_count
    }

    /// Per vertex of the flat arrays: its first entry and how many.
    pub fn ranges(&self) -> &[u32] {
        &self.ranges
    }

    /// The entries, [`ENTRY_FLOATS`] each, grouped by vertex.
    pub fn entries(&self) -> &[f32] {
        self.entries.as_flattened()
    }

    /// The neutral positions, each mesh in its own coordinates (before its
    /// world matrix), 3 floats a vertex.
    pub fn neutral(&self) -> &[f32] {
        &self.neutral
    }

    /// The engine's unit normals of the neutral surface, as
    /// [`MorphSet::neutral`].
    pub fn neutral_normals(&self) -> &[f32] {
        &self.neutral_normals
    }

    /// How many entries.
    pub fn entry_count(&self) -> usize {
        self.entries.len()
    }

    /// The weights [`MorphSet::set_weights`] last wrote, one per target.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// Each target's weight for the FAT inputs of one frame: per FAT in the
    /// model's order, its tables' variable and factor
    /// ([`Engine::table_inputs`], as [`crate::Player::table_inputs`] holds
    /// them). `js/gpu.js` does the same arithmetic in the page.
    pub fn set_weights(&mut self, inputs: &[f32]) {
        self.weights.fill(0.0);
        for t in &self.tables {
            let Some(&[x, factor]) = inputs.get(t.fat * 2..t.fat * 2 + 2) else {
                continue;
            };
            if x == 0.0 || factor == 0.0 {
                continue;
            }
            let Segment { lo, hi, t: f } = Segment::locate(&t.borders, x);
            for (b, w) in [(lo, 1.0 - f), (hi, f)] {
                if let Some(target) = t.target(b) {
                    self.weights[target as usize] += w * factor;
                }
            }
        }
    }

    /// The targets as `facekit-gpu.wasm` hands them to `js/gpu.js`, 4-byte
    /// little-endian words: the counts of FATs, targets, vertices, entries
    /// and tables (u32); per table its FAT, zero border, first target and
    /// border count (u32), then its borders (f32); per vertex its first
    /// entry and entry count (u32, [`MorphSet::ranges`]); the entries
    /// ([`ENTRY_FLOATS`] f32 each); the neutral positions and normals (3
    /// f32 a vertex each). `fat_count` is the model's number of FATs (the
    /// length of the inputs [`MorphSet::set_weights`] reads, halved).
    pub fn to_bytes(&self, fat_count: usize) -> Vec<u8> {
        let vertices = self.ranges.len() / 2;
        let mut words: Vec<u32> = vec![
            fat_count as u32,
            self.target_count as u32,
            vertices as u32,
            self.entries.len() as u32,
            self.tables.len() as u32,
        ];
        for t in &self.tables {
            words.extend([
                t.fat as u32,
                t.zero as u32,
                t.first_target,
                t.borders.len() as u32,
            ]);
            words.extend(t.borders.iter().map(|b| b.to_bits()));
        }
        words.extend(&self.ranges);
        for f in [self.entries(), &self.neutral, &self.neutral_normals] {
            words.extend(f.iter().map(|x| x.to_bits()));
        }
        words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    /// The positions and (unnormalised) normals the vertex shader forms
    /// with the current weights, in the meshes' own coordinates: the GPU
    /// path's arithmetic on the CPU, for tests.
    pub fn apply(&self) -> (Vec<f32>, Vec<f32>) {
        let mut p = self.neutral.clone();
        let mut n = self.neutral_normals.clone();
        for (v, r) in self.ranges.chunks_exact(2).enumerate() {
            for e in r[0]..r[0] + r[1] {
                let e = &self.entries[e as usize];
                let w = self.weights[e[3] as usize];
                if w == 0.0 {
                    continue;
                }
                for c in 0..3 {
                    p[v * 3 + c] += e[c] * w;
                    n[v * 3 + c] += e[4 + c] * w;
                }
            }
        }
        (p, n)
    }
}
