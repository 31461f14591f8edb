//! The engine: FAP values in, deformed meshes and transform matrices out.
//!
//! See the crate documentation for the blending rule; this module keeps it.

use std::collections::BTreeSet;

use fat::eval::rotation_vector;
use fat::{
    FaceModel, FatTarget, FeaturePoint, FeaturePointBinding, Mesh, ModelError, Segment,
    TransformRole, TransformTable,
};
use glam::{Mat4, Quat, Vec3, Vec3A};

use crate::state::FapState;

/// The angle unit of FAPs 23-26 and 48-50: 1e-5 radian.
pub const AU: f32 = 1e-5;

/// Vertices deformed as one piece of work. Both the single-threaded and the
/// rayon path cut meshes at the same places, and each vertex's sum is formed
/// in the same order whatever the cut, so the two are bit-identical.
const VERTEX_CHUNK: usize = 2048;
const TRIANGLE_CHUNK: usize = 4096;

/// Why a model cannot be played.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    /// The model is inconsistent: the error names the mesh, transform,
    /// feature point or table.
    #[error("invalid face model: {0}")]
    InvalidModel(#[from] ModelError),
}

/// How to spread one evaluation over threads. Both give bit-identical
/// results.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// Everything on the calling thread.
    Single,
    /// Vertex and triangle ranges on rayon's pool. Without the `parallel`
    /// feature this is the same as `Single`.
    Parallel,
}

impl Default for Threads {
    /// `Parallel` when the `parallel` feature is on, otherwise `Single`.
    fn default() -> Self {
        if cfg!(feature = "parallel") {
            Threads::Parallel
        } else {
            Threads::Single
        }
    }
}

/// What a table's variable is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    /// Low-level FAP n (3..=68): the variable is the FAP value.
    Low(usize),
    /// Viseme v (1..=14): the variable is 63 x its weight.
    Viseme(usize),
    /// Expression e (1..=6): the variable is 63 x its intensity.
    Expression(usize),
}

impl Slot {
    /// The slot of a target that [`FaceModel::validate`] accepted.
    fn from_target(target: FatTarget) -> Slot {
        match target {
            FatTarget::LowLevel(n) => Slot::Low(n),
            FatTarget::Viseme(v) => Slot::Viseme(usize::from(v)),
            FatTarget::Expression(e) => Slot::Expression(usize::from(e)),
        }
    }

    /// The table's variable in `state`, and the factor the high-level rule
    /// puts on the table's result.
    fn variable(self, state: &FapState, high_factor: f32) -> (f32, f32) {
        match self {
            Slot::Low(n) => (state.low[n - 1], 1.0),
            Slot::Viseme(v) => (state.visemes[v] * 63.0, high_factor),
            Slot::Expression(e) => (state.expressions[e] * 63.0, high_factor),
        }
    }
}

/// What one FAT reads from a frame's [`FapState`] (see
/// [`Engine::table_inputs`]): the result of each of its tables is the
/// table's value at `variable`, times `factor`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableInput {
    /// Index of the FAT in the model's `fats`.
    pub fat: usize,
    /// The tables' variable: a FAP value in FAPU counts, or 63 x a viseme
    /// weight or an expression intensity.
    pub variable: f32,
    /// The factor on the tables' result.
    pub factor: f32,
}

/// One mesh table and what its variable is. The displacements stay
/// border-major as in [`fat::MeshTable`], so a frame reads one or two
/// contiguous runs, but are widened to 16-byte `Vec3A`s: one aligned SIMD
/// load each, which makes the inner loop several times faster than
/// 12-byte `Vec3`s for a third more bytes.
#[derive(Clone, Debug)]
struct MeshTablePlan {
    /// The table's FAT (index into the model's `fats`).
    fat: usize,
    /// Index of the border 0, whose displacements are zero and never read.
    zero: usize,
    borders: Vec<f32>,
    vertices: Vec<u32>,
    displacements: Vec<Vec3A>,
    /// Bytes of vertex indices or runs a frame reads to apply the table.
    index_bytes: usize,
}

#[derive(Clone, Debug)]
struct MeshPlan {
    neutral: Vec<Vec3>,
    /// The same, widened for the SIMD accumulation.
    neutral_a: Vec<Vec3A>,
    triangles: Vec<[u32; 3]>,
    tables: Vec<MeshTablePlan>,
    /// Triangles around each vertex, ascending (CSR): vertex `v`'s are
    /// `vertex_triangles[vertex_offsets[v]..vertex_offsets[v + 1]]`. Summing
    /// in this fixed order keeps normals independent of threading.
    vertex_offsets: Vec<u32>,
    vertex_triangles: Vec<u32>,
    /// Used where a deformed vertex has no area around it.
    fallback_normals: Vec<Vec3>,
    /// Per vertex chunk, the tables that move a vertex in it, in table
    /// order. Found once here rather than searched per frame.
    chunk_entries: Vec<Vec<ChunkEntry>>,
    /// Runs of consecutive vertices, which [`ChunkEntry::runs`] points into.
    runs: Vec<Run>,
}

/// The entries `lo..hi` of table `table` that fall in one vertex chunk.
#[derive(Clone, Copy, Debug)]
struct ChunkEntry {
    table: u32,
    lo: u32,
    hi: u32,
    /// When the entries' vertices come in runs of consecutive indices (as
    /// the regions of real meshes mostly do), the range of `MeshPlan::runs`
    /// that lists them: a run is updated as one contiguous slice, with no
    /// index to read per vertex. Empty: entry by entry through the indices.
    runs: (u32, u32),
}

/// `len` consecutive vertices from `local` (relative to the chunk start),
/// displaced by the table's entries from `entry` on.
#[derive(Clone, Copy, Debug)]
struct Run {
    local: u32,
    entry: u32,
    len: u32,
}

/// Runs shorter than this on average are not worth their bookkeeping.
const MIN_MEAN_RUN: usize = 4;

/// The border runs a frame reads from one table, with their weights.
type Blocks = (Option<(usize, f32)>, Option<(usize, f32)>);

impl MeshTablePlan {
    /// Which border runs `state` reads and with what weights (the runs of
    /// the border 0 are zero and skipped); `None` when the table is idle.
    fn blocks(&self, inputs: &[TableInput]) -> Option<Blocks> {
        let TableInput {
            variable: x,
            factor,
            ..
        } = inputs[self.fat];
        if x == 0.0 || factor == 0.0 {
            return None;
        }
        let Segment { lo, hi, t } = Segment::locate(&self.borders, x);
        let block = |k: usize, w: f32| (k != self.zero && w != 0.0).then_some((k, w * factor));
        let (a, b) = (block(lo, 1.0 - t), block(hi, t));
        (a.is_some() || b.is_some()).then_some((a, b))
    }
}

impl MeshPlan {
    fn index_chunks(&mut self) {
        let chunks = self.neutral.len().div_ceil(VERTEX_CHUNK);
        self.chunk_entries = vec![Vec::new(); chunks];
        self.runs.clear();
        for (ti, t) in self.tables.iter_mut().enumerate() {
            t.index_bytes = 0;
            let mut lo = 0;
            while lo < t.vertices.len() {
                let chunk = t.vertices[lo] as usize / VERTEX_CHUNK;
                let (start, end) = (chunk * VERTEX_CHUNK, (chunk + 1) * VERTEX_CHUNK);
                let hi = lo + t.vertices[lo..].partition_point(|&v| (v as usize) < end);
                let mut runs = Vec::new();
                let mut e = lo;
                while e < hi {
                    let mut len = 1;
                    while e + len < hi && t.vertices[e + len] == t.vertices[e] + len as u32 {
                        len += 1;
                    }
                    runs.push(Run {
                        local: (t.vertices[e] as usize - start) as u32,
                        entry: e as u32,
                        len: len as u32,
                    });
                    e += len;
                }
                let range = if (hi - lo) >= MIN_MEAN_RUN * runs.len() {
                    t.index_bytes += runs.len() * size_of::<Run>();
                    let first = self.runs.len() as u32;
                    self.runs.extend(runs);
                    (first, self.runs.len() as u32)
                } else {
                    t.index_bytes += (hi - lo) * size_of::<u32>();
                    (0, 0)
                };
                self.chunk_entries[chunk].push(ChunkEntry {
                    table: ti as u32,
                    lo: lo as u32,
                    hi: hi as u32,
                    runs: range,
                });
                lo = hi;
            }
        }
    }

    fn new(mesh: &Mesh) -> MeshPlan {
        let n = mesh.positions.len();
        let (vertex_offsets, vertex_triangles) = vertex_triangle_lists(n, &mesh.triangles);
        let mut plan = MeshPlan {
            neutral: mesh.positions.clone(),
            neutral_a: mesh.positions.iter().map(|&p| Vec3A::from(p)).collect(),
            triangles: mesh.triangles.clone(),
            tables: Vec::new(),
            vertex_offsets,
            vertex_triangles,
            fallback_normals: vec![Vec3::Z; n],
            chunk_entries: Vec::new(),
            runs: Vec::new(),
        };
        let mut face = vec![Vec3A::ZERO; plan.triangles.len()];
        let mut normals = vec![Vec3::ZERO; n];
        compute_normals(
            &plan,
            &plan.neutral,
            &mut face,
            &mut normals,
            Threads::Single,
        );
        // Where the surface has no area, a given normal beats the guess.
        plan.fallback_normals = (0..n)
            .map(|i| {
                mesh.normals
                    .get(i)
                    .and_then(|g| g.try_normalize())
                    .unwrap_or(normals[i])
            })
            .collect();
        plan
    }
}

#[derive(Clone, Debug)]
struct TransformTablePlan {
    fat: usize,
    table: TransformTable,
}

#[derive(Clone, Debug)]
struct TransformPlan {
    parent: Option<usize>,
    translation: Vec3,
    rotation: Quat,
    scale: Vec3,
    center: Vec3,
    tables: Vec<TransformTablePlan>,
    /// Standard eyeball motion when the model has no FAT for it:
    /// (yaw FAP, pitch FAP, thrust FAP, ES in model units per FAP count).
    eyeball: Option<EyeballStd>,
    /// Standard head rotation about 7.1 (given in the parent's frame).
    head_pivot: Option<Vec3>,
}

#[derive(Clone, Copy, Debug)]
struct EyeballStd {
    yaw: Option<usize>,
    pitch: Option<usize>,
    thrust: Option<(usize, f32)>,
}

/// Which of FAPs 48, 49, 50 get the standard rotation (no FAT for them).
#[derive(Clone, Copy, Debug)]
struct HeadStd {
    pitch: bool,
    yaw: bool,
    roll: bool,
}

/// A face prepared for playing: per-target tables flattened for fast
/// evaluation, plus everything needed for normals and transforms.
///
/// Build it once with [`Engine::new`]; evaluate any number of [`FapState`]s
/// with [`Engine::evaluate`] into a [`DeformedFace`] from
/// [`Engine::new_output`]. An `Engine` is immutable while evaluating, so one
/// engine serves many threads.
#[derive(Clone, Debug)]
pub struct Engine {
    meshes: Vec<MeshPlan>,
    mesh_parents: Vec<Option<usize>>,
    transforms: Vec<TransformPlan>,
    head_std: HeadStd,
    /// What each of the model's FATs reads from a [`FapState`], in the
    /// model's order.
    fat_slots: Vec<Slot>,
    /// Feature point 7.1 in model coordinates.
    head_pivot: Vec3,
    /// `true` when no transform has the Head role: the standard head
    /// rotation then moves every root mesh and root transform.
    implicit_head: bool,
}

/// One evaluated frame: deformed meshes and world matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct DeformedFace {
    /// One per model mesh, in the model's order.
    pub meshes: Vec<DeformedMesh>,
    /// World matrix of each model transform, in the model's order.
    pub transforms: Vec<Mat4>,
    /// World matrix of each mesh: its parent transform's, or for a mesh with
    /// no parent the implicit head rotation (identity when the model has a
    /// Head transform).
    pub mesh_world: Vec<Mat4>,
    /// The standard head rotation about 7.1 in model coordinates; it is
    /// already inside `transforms` and `mesh_world` where it applies.
    pub head: Mat4,
}

/// A deformed mesh, in the mesh's own coordinates (before `mesh_world`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DeformedMesh {
    /// Deformed vertex positions, one per vertex of the model mesh.
    pub positions: Vec<Vec3>,
    /// Unit, area-weighted vertex normals of the deformed surface.
    pub normals: Vec<Vec3>,
    face_normals: Vec<Vec3A>,
}

impl DeformedFace {
    /// Mesh `mesh`'s deformed positions in model (world) coordinates.
    pub fn world_positions(&self, mesh: usize) -> Vec<Vec3> {
        let m = self.mesh_world[mesh];
        self.meshes[mesh]
            .positions
            .iter()
            .map(|&p| m.transform_point3(p))
            .collect()
    }

    /// Mesh `mesh`'s normals in model (world) coordinates, unit length.
    pub fn world_normals(&self, mesh: usize) -> Vec<Vec3> {
        let m = self.mesh_world[mesh].inverse().transpose();
        self.meshes[mesh]
            .normals
            .iter()
            .map(|&n| m.transform_vector3(n).normalize_or_zero())
            .collect()
    }
}

impl Engine {
    /// Prepares `model` for playing. The model is checked first
    /// ([`FaceModel::validate`]), so evaluation never fails.
    pub fn new(model: &FaceModel) -> Result<Engine, EngineError> {
        model.validate()?;
        let defined: BTreeSet<usize> = model
            .fats
            .iter()
            .filter_map(|f| match f.target {
                FatTarget::LowLevel(n) => Some(n),
                _ => None,
            })
            .collect();

        let mut meshes: Vec<MeshPlan> = model.meshes.iter().map(MeshPlan::new).collect();
        let mut transforms: Vec<TransformPlan> = model
            .transforms
            .iter()
            .map(|t| TransformPlan {
                parent: t.parent,
                translation: t.translation,
                rotation: Quat::from_scaled_axis(rotation_vector(t.rotation)),
                scale: t.scale,
                center: t.center,
                tables: Vec::new(),
                eyeball: None,
                head_pivot: None,
            })
            .collect();
        for (fi, fat) in model.fats.iter().enumerate() {
            for t in &fat.meshes {
                let Some(zero) = t.borders.iter().position(|&b| b == 0.0) else {
                    continue;
                };
                if t.vertices.is_empty() || t.borders.len() < 2 {
                    continue;
                }
                meshes[t.mesh].tables.push(MeshTablePlan {
                    fat: fi,
                    zero,
                    borders: t.borders.clone(),
                    vertices: t.vertices.clone(),
                    displacements: t.displacements.iter().map(|&d| Vec3A::from(d)).collect(),
                    index_bytes: 0,
                });
            }
            for t in &fat.transforms {
                if t.borders.len() >= 2 {
                    transforms[t.transform].tables.push(TransformTablePlan {
                        fat: fi,
                        table: t.clone(),
                    });
                }
            }
        }

        for plan in &mut meshes {
            plan.index_chunks();
        }
        let neutral_world = neutral_world_matrices(&transforms);
        let head_pivot = head_pivot(model, &neutral_world);
        let std_fap = |n: usize| !defined.contains(&n);
        // The standard eyeball thrust is in ES; without FAPU there is none.
        let es = model.fapu().ok().map(|f| f.unit(fat::FapuKind::ES));
        let mut has_head = false;
        for (t, plan) in model.transforms.iter().zip(transforms.iter_mut()) {
            let eye = match t.role {
                TransformRole::LeftEye => Some((23usize, 25usize, 27usize)),
                TransformRole::RightEye => Some((24, 26, 28)),
                _ => None,
            };
            if let Some((yaw, pitch, thrust)) = eye {
                plan.eyeball = Some(EyeballStd {
                    yaw: std_fap(yaw).then_some(yaw),
                    pitch: std_fap(pitch).then_some(pitch),
                    thrust: es.filter(|_| std_fap(thrust)).map(|es| (thrust, es)),
                });
            }
            if t.role == TransformRole::Head && !has_head {
                has_head = true;
                let parent_world = plan.parent.map_or(Mat4::IDENTITY, |p| neutral_world[p]);
                plan.head_pivot = Some(parent_world.inverse().transform_point3(head_pivot));
            }
        }

        Ok(Engine {
            meshes,
            mesh_parents: model.meshes.iter().map(|m| m.parent).collect(),
            transforms,
            head_std: HeadStd {
                pitch: std_fap(48),
                yaw: std_fap(49),
                roll: std_fap(50),
            },
            fat_slots: model
                .fats
                .iter()
                .map(|f| Slot::from_target(f.target))
                .collect(),
            head_pivot,
            implicit_head: !has_head,
        })
    }

    /// A [`DeformedFace`] sized for this engine, holding the neutral face.
    pub fn new_output(&self) -> DeformedFace {
        let mut out = DeformedFace {
            meshes: self
                .meshes
                .iter()
                .map(|m| DeformedMesh {
                    positions: m.neutral.clone(),
                    normals: m.fallback_normals.clone(),
                    face_normals: vec![Vec3A::ZERO; m.triangles.len()],
                })
                .collect(),
            transforms: vec![Mat4::IDENTITY; self.transforms.len()],
            mesh_world: vec![Mat4::IDENTITY; self.meshes.len()],
            head: Mat4::IDENTITY,
        };
        self.transforms_into(&FapState::default(), &mut out);
        out
    }

    /// Number of vertices of mesh `mesh`.
    pub fn vertex_count(&self, mesh: usize) -> usize {
        self.meshes[mesh].neutral.len()
    }

    /// Feature point 7.1, the centre of head rotation, in model coordinates
    /// (estimated when the FDP lacks it: see the crate documentation).
    pub fn head_pivot(&self) -> Vec3 {
        self.head_pivot
    }

    /// Evaluates `state` into `out` (from [`Engine::new_output`]): deformed
    /// positions, normals and world matrices, with the default [`Threads`].
    pub fn evaluate(&self, state: &FapState, out: &mut DeformedFace) {
        self.evaluate_with(state, out, Threads::default());
    }

    /// [`Engine::evaluate`] with a choice of threading; every choice gives
    /// the same bits.
    pub fn evaluate_with(&self, state: &FapState, out: &mut DeformedFace, threads: Threads) {
        self.deform(state, out, threads);
        self.update_normals(out, threads);
        self.transforms_into(state, out);
    }

    /// Only the vertex positions of [`Engine::evaluate_with`] (normals and
    /// matrices are left as they were). For measuring and for callers that
    /// compute their own normals.
    pub fn deform(&self, state: &FapState, out: &mut DeformedFace, threads: Threads) {
        self.ensure_shape(out);
        let inputs: Vec<TableInput> = self.table_inputs(state).collect();
        let mut active: Vec<Option<Blocks>> = Vec::new();
        for (plan, dm) in self.meshes.iter().zip(out.meshes.iter_mut()) {
            active.clear();
            active.extend(plan.tables.iter().map(|t| t.blocks(&inputs)));
            let work = |(ci, chunk): (usize, &mut [Vec3])| deform_chunk(plan, &active, ci, chunk);
            match threads {
                #[cfg(feature = "parallel")]
                Threads::Parallel => {
                    use rayon::prelude::*;
                    dm.positions
                        .par_chunks_mut(VERTEX_CHUNK)
                        .enumerate()
                        .for_each(work);
                }
                _ => dm
                    .positions
                    .chunks_mut(VERTEX_CHUNK)
                    .enumerate()
                    .for_each(work),
            }
        }
    }

    /// Only the world matrices of [`Engine::evaluate_with`] (`transforms`,
    /// `mesh_world`, `head`); positions and normals are left as they were.
    /// For a renderer that deforms the meshes itself (the web player's GPU
    /// morphing applies the mesh tables in its vertex shader).
    pub fn update_transforms(&self, state: &FapState, out: &mut DeformedFace) {
        self.ensure_shape(out);
        self.transforms_into(state, out);
    }

    /// Recomputes `out`'s normals from its positions: unit, area-weighted
    /// sums of the normals of the triangles around each vertex.
    pub fn update_normals(&self, out: &mut DeformedFace, threads: Threads) {
        self.ensure_shape(out);
        for (plan, dm) in self.meshes.iter().zip(out.meshes.iter_mut()) {
            compute_normals(
                plan,
                &dm.positions,
                &mut dm.face_normals,
                &mut dm.normals,
                threads,
            );
        }
    }

    /// Bytes of FAT data one [`Engine::deform`] of `state` reads: the
    /// displacement runs of every active table and its vertex indices (or
    /// runs of consecutive vertices, where the table has them). The
    /// neutral positions copied and the positions written come on top.
    pub fn fat_bytes_touched(&self, state: &FapState) -> usize {
        let inputs: Vec<TableInput> = self.table_inputs(state).collect();
        let mut bytes = 0;
        for plan in &self.meshes {
            for t in &plan.tables {
                if let Some((a, b)) = t.blocks(&inputs) {
                    let blocks = usize::from(a.is_some()) + usize::from(b.is_some());
                    bytes += t.index_bytes + t.vertices.len() * blocks * size_of::<Vec3A>();
                }
            }
        }
        bytes
    }

    /// For each of the model's FATs, in the model's order, the variable its
    /// tables are evaluated at in `state` and the factor on their result:
    /// the FAP value (factor 1) for a low-level FAP; 63 x the weight or
    /// intensity for a viseme or an expression, with factor 1/2 when both a
    /// viseme and an expression are active (their movements are averaged),
    /// else 1. This is the one place the rule is written; the engine's
    /// evaluation and `facekit_gltf`'s animation baking both read it.
    pub fn table_inputs<'a>(
        &'a self,
        state: &'a FapState,
    ) -> impl Iterator<Item = TableInput> + 'a {
        let high = if state.viseme_active() && state.expression_active() {
            0.5
        } else {
            1.0
        };
        self.fat_slots.iter().enumerate().map(move |(fat, slot)| {
            let (variable, factor) = slot.variable(state, high);
            TableInput {
                fat,
                variable,
                factor,
            }
        })
    }

    /// The engine's vertex normals (unit, area-weighted, the model's
    /// normals where a vertex has no area around it) of mesh `mesh` with
    /// its vertices at `positions`; `None` when there is no such mesh or
    /// `positions` is not one per vertex of it.
    pub fn normals_of(&self, mesh: usize, positions: &[Vec3]) -> Option<Vec<Vec3>> {
        let plan = self.meshes.get(mesh)?;
        if positions.len() != plan.neutral.len() {
            return None;
        }
        let mut face = vec![Vec3A::ZERO; plan.triangles.len()];
        let mut normals = vec![Vec3::ZERO; positions.len()];
        compute_normals(plan, positions, &mut face, &mut normals, Threads::Single);
        Some(normals)
    }

    /// How many FATs the engine was built with (the model's `fats.len()`).
    pub fn fat_count(&self) -> usize {
        self.fat_slots.len()
    }

    fn ensure_shape(&self, out: &mut DeformedFace) {
        let ok = out.meshes.len() == self.meshes.len()
            && out.transforms.len() == self.transforms.len()
            && self.meshes.iter().zip(&out.meshes).all(|(p, d)| {
                d.positions.len() == p.neutral.len()
                    && d.normals.len() == p.neutral.len()
                    && d.face_normals.len() == p.triangles.len()
            });
        if !ok {
            *out = self.new_output();
        }
    }

    fn transforms_into(&self, state: &FapState, out: &mut DeformedFace) {
        let inputs: Vec<TableInput> = self.table_inputs(state).collect();
        let s = &self.head_std;
        let head_rot = {
            let angle = |on: bool, fap: usize| if on { state.fap(fap) * AU } else { 0.0 };
            Quat::from_rotation_y(angle(s.yaw, 49))
                * Quat::from_rotation_x(angle(s.pitch, 48))
                * Quat::from_rotation_z(angle(s.roll, 50))
        };
        let about = |pivot: Vec3| {
            Mat4::from_translation(pivot)
                * Mat4::from_quat(head_rot)
                * Mat4::from_translation(-pivot)
        };
        out.head = about(self.head_pivot);
        let root = if self.implicit_head {
            out.head
        } else {
            Mat4::IDENTITY
        };

        for (i, t) in self.transforms.iter().enumerate() {
            let mut rotation = Quat::IDENTITY;
            let mut translation = t.translation;
            let mut scale = t.scale;
            if let Some(eye) = t.eyeball {
                let angle = |fap: Option<usize>| fap.map_or(0.0, |f| state.fap(f) * AU);
                rotation =
                    Quat::from_rotation_y(angle(eye.yaw)) * Quat::from_rotation_x(angle(eye.pitch));
                if let Some((fap, es)) = eye.thrust {
                    translation.z += state.fap(fap) * es;
                }
            }
            // Table rotations add as rotation vectors (fat's rule for several
            // tables), so their order does not matter.
            let mut turn = Vec3::ZERO;
            for plan in &t.tables {
                let TableInput {
                    variable: x,
                    factor,
                    ..
                } = inputs[plan.fat];
                if x == 0.0 || factor == 0.0 {
                    continue;
                }
                if let Some(r) = plan.table.rotation_vector_at(x) {
                    turn += r * factor;
                }
                if let Some(d) = plan.table.translation_at(x) {
                    translation += d * factor;
                }
                if let Some(f) = plan.table.scale_at(x) {
                    scale *= Vec3::ONE + (f - Vec3::ONE) * factor;
                }
            }
            rotation *= Quat::from_scaled_axis(turn);
            let mut local = Mat4::from_translation(translation + t.center)
                * Mat4::from_quat(rotation * t.rotation)
                * Mat4::from_scale(scale)
                * Mat4::from_translation(-t.center);
            if let Some(pivot) = t.head_pivot {
                local = about(pivot) * local;
            }
            out.transforms[i] = match t.parent {
                Some(p) => out.transforms[p] * local,
                None => root * local,
            };
        }
        for (w, parent) in out.mesh_world.iter_mut().zip(&self.mesh_parents) {
            *w = parent.map_or(root, |p| out.transforms[p]);
        }
    }
}

fn deform_chunk(plan: &MeshPlan, active: &[Option<Blocks>], chunk: usize, out: &mut [Vec3]) {
    let start = chunk * VERTEX_CHUNK;
    let end = start + out.len();
    let mut acc: Vec<Vec3A> = plan.neutral_a[start..end].to_vec();
    for entry in &plan.chunk_entries[chunk] {
        let Some(blocks) = active[entry.table as usize] else {
            continue;
        };
        let t = &plan.tables[entry.table as usize];
        let n = t.vertices.len();
        let block = |k: usize| &t.displacements[k * n..(k + 1) * n];
        let (rs, re) = (entry.runs.0 as usize, entry.runs.1 as usize);
        if rs < re {
            for r in &plan.runs[rs..re] {
                let (l, e, len) = (r.local as usize, r.entry as usize, r.len as usize);
                let dst = &mut acc[l..l + len];
                match blocks {
                    (Some((ka, wa)), Some((kb, wb))) => {
                        let (da, db) = (&block(ka)[e..e + len], &block(kb)[e..e + len]);
                        for ((o, &x), &y) in dst.iter_mut().zip(da).zip(db) {
                            *o += x * wa + y * wb;
                        }
                    }
                    (Some((k, w)), None) | (None, Some((k, w))) => {
                        for (o, &x) in dst.iter_mut().zip(&block(k)[e..e + len]) {
                            *o += x * w;
                        }
                    }
                    (None, None) => {}
                }
            }
            continue;
        }
        let (lo, hi) = (entry.lo as usize, entry.hi as usize);
        let idx = &t.vertices[lo..hi];
        let run = |k: usize| &block(k)[lo..hi];
        match blocks {
            (Some((ka, wa)), Some((kb, wb))) => {
                for ((&v, &da), &db) in idx.iter().zip(run(ka)).zip(run(kb)) {
                    debug_assert!(
                        (v as usize) >= start && (v as usize) - start < acc.len(),
                        "vertex {v} outside chunk {start}..{end}: index_chunks files a \
                         table's entries lo..hi under the chunk holding them (vertices \
                         ascending and in range, checked by FaceModel::validate in \
                         Engine::new)"
                    );
                    // SAFETY: index_chunks put every entry lo..hi of this
                    // table in this chunk, so start <= v < end, and acc holds
                    // end - start entries.
                    unsafe { *acc.get_unchecked_mut(v as usize - start) += da * wa + db * wb };
                }
            }
            (Some((k, w)), None) | (None, Some((k, w))) => {
                for (&v, &d) in idx.iter().zip(run(k)) {
                    debug_assert!(
                        (v as usize) >= start && (v as usize) - start < acc.len(),
                        "vertex {v} outside chunk {start}..{end}: index_chunks files a \
                         table's entries lo..hi under the chunk holding them (vertices \
                         ascending and in range, checked by FaceModel::validate in \
                         Engine::new)"
                    );
                    // SAFETY: as above.
                    unsafe { *acc.get_unchecked_mut(v as usize - start) += d * w };
                }
            }
            (None, None) => {}
        }
    }
    for (o, a) in out.iter_mut().zip(&acc) {
        *o = Vec3::from(*a);
    }
}

fn compute_normals(
    plan: &MeshPlan,
    positions: &[Vec3],
    face: &mut [Vec3A],
    normals: &mut [Vec3],
    threads: Threads,
) {
    // The unchecked reads below rely on these.
    assert_eq!(
        face.len(),
        plan.triangles.len(),
        "one face normal per triangle"
    );
    assert_eq!(normals.len(), plan.neutral.len(), "one normal per vertex");
    let faces = |(ci, chunk): (usize, &mut [Vec3A])| {
        let tris = &plan.triangles[ci * TRIANGLE_CHUNK..ci * TRIANGLE_CHUNK + chunk.len()];
        for (n, &[a, b, c]) in chunk.iter_mut().zip(tris) {
            let p = |i: u32| Vec3A::from(positions[i as usize]);
            let (a, b, c) = (p(a), p(b), p(c));
            // The cross product's length is twice the area: the weight.
            *n = (b - a).cross(c - a);
        }
    };
    match threads {
        #[cfg(feature = "parallel")]
        Threads::Parallel => {
            use rayon::prelude::*;
            face.par_chunks_mut(TRIANGLE_CHUNK)
                .enumerate()
                .for_each(faces);
        }
        _ => face.chunks_mut(TRIANGLE_CHUNK).enumerate().for_each(faces),
    }
    let face_ro: &[Vec3A] = face;
    let gather = |(ci, chunk): (usize, &mut [Vec3])| {
        let base = ci * VERTEX_CHUNK;
        // Eight vertices at a time: their sums first, then the square roots
        // and divisions side by side, which the compiler turns into packed
        // instructions instead of one long-latency chain per vertex. Each
        // lane is the same IEEE operation either way.
        for (gi, group) in chunk.chunks_mut(8).enumerate() {
            let first = base + gi * 8;
            let mut sums = [Vec3A::ZERO; 8];
            for (j, sum) in sums.iter_mut().enumerate().take(group.len()) {
                let v = first + j;
                let (s, e) = (
                    plan.vertex_offsets[v] as usize,
                    plan.vertex_offsets[v + 1] as usize,
                );
                // A local, so the sum stays in a register rather than
                // bouncing through the array on every add.
                let mut acc = Vec3A::ZERO;
                for &t in &plan.vertex_triangles[s..e] {
                    debug_assert!(
                        (t as usize) < face_ro.len(),
                        "triangle {t} of {}: vertex_triangle_lists lists only indices \
                         of plan.triangles, and face has one entry per triangle \
                         (asserted on entry)",
                        face_ro.len()
                    );
                    // SAFETY: vertex_triangle_lists only lists indices of
                    // `plan.triangles`, and `face_ro` has one entry each.
                    acc += unsafe { *face_ro.get_unchecked(t as usize) };
                }
                *sum = acc;
            }
            let mut recip = [0f32; 8];
            for (r, sum) in recip.iter_mut().zip(&sums) {
                *r = 1.0 / sum.length_squared().sqrt();
            }
            for (j, n) in group.iter_mut().enumerate() {
                let r = recip[j];
                *n = if r.is_finite() && r > 0.0 {
                    Vec3::from(sums[j] * r)
                } else {
                    plan.fallback_normals[first + j]
                };
            }
        }
    };
    match threads {
        #[cfg(feature = "parallel")]
        Threads::Parallel => {
            use rayon::prelude::*;
            normals
                .par_chunks_mut(VERTEX_CHUNK)
                .enumerate()
                .for_each(gather);
        }
        _ => normals
            .chunks_mut(VERTEX_CHUNK)
            .enumerate()
            .for_each(gather),
    }
}

fn vertex_triangle_lists(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut counts = vec![0u32; n + 1];
    for tri in triangles {
        for &v in tri {
            counts[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        counts[i + 1] += counts[i];
    }
    let mut fill = counts.clone();
    let mut list = vec![0u32; counts[n] as usize];
    for (ti, tri) in triangles.iter().enumerate() {
        for &v in tri {
            list[fill[v as usize] as usize] = ti as u32;
            fill[v as usize] += 1;
        }
    }
    (counts, list)
}

fn neutral_world_matrices(transforms: &[TransformPlan]) -> Vec<Mat4> {
    let mut world: Vec<Mat4> = Vec::with_capacity(transforms.len());
    for t in transforms {
        let local = Mat4::from_translation(t.translation + t.center)
            * Mat4::from_quat(t.rotation)
            * Mat4::from_scale(t.scale)
            * Mat4::from_translation(-t.center);
        let w = t.parent.map_or(local, |p| world[p] * local);
        world.push(w);
    }
    world
}

/// Feature point 7.1 in model coordinates, or when the FDP lacks it an
/// estimate: below the middle of the face, at the bottom of the meshes'
/// bounding box (where the neck meets the head).
fn head_pivot(model: &FaceModel, neutral_world: &[Mat4]) -> Vec3 {
    let mesh_world = |m: usize| {
        model.meshes[m]
            .parent
            .map_or(Mat4::IDENTITY, |p| neutral_world[p])
    };
    let point = FeaturePoint::new(7, 1);
    if let Some(found) = model.feature_point_position(point) {
        // validate() has checked the binding.
        let p = found.unwrap_or(Vec3::ZERO);
        return match model.fdp.points.get(&point) {
            Some(FeaturePointBinding::Vertex { mesh, .. }) => mesh_world(*mesh).transform_point3(p),
            _ => p,
        };
    }
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for (mi, m) in model.meshes.iter().enumerate() {
        let w = mesh_world(mi);
        for &p in &m.positions {
            let p = w.transform_point3(p);
            min = min.min(p);
            max = max.max(p);
        }
    }
    if min.x > max.x {
        return Vec3::ZERO;
    }
    let c = (min + max) * 0.5;
    Vec3::new(c.x, min.y, c.z)
}
