//! Small models built in the tests.

use fat::{FaceAnimationTable, FaceModel, FatTarget, Mesh, MeshTable};
use glam::Vec3;
use player::{DeformedFace, Engine, FapState};

/// A flat `nx` x `ny` grid of vertices in the z = 0 plane, spacing 1,
/// facing +z.
pub fn grid(nx: u32, ny: u32) -> Mesh {
    let mut positions = Vec::new();
    for y in 0..ny {
        for x in 0..nx {
            positions.push(Vec3::new(x as f32, y as f32, 0.0));
        }
    }
    let mut triangles = Vec::new();
    for y in 0..ny - 1 {
        for x in 0..nx - 1 {
            let i = y * nx + x;
            triangles.push([i, i + 1, i + nx + 1]);
            triangles.push([i, i + nx + 1, i + nx]);
        }
    }
    Mesh {
        name: "patch".into(),
        positions,
        triangles,
        ..Default::default()
    }
}

/// A linear table over `[0, top]` moving each vertex by `at_top[i]` at `top`.
pub fn linear(
    target: FatTarget,
    vertices: Vec<u32>,
    top: f32,
    at_top: Vec<Vec3>,
) -> FaceAnimationTable {
    let mut displacements = vec![Vec3::ZERO; vertices.len()];
    displacements.extend(at_top);
    FaceAnimationTable {
        target,
        meshes: vec![MeshTable {
            mesh: 0,
            borders: vec![0.0, top],
            vertices,
            displacements,
        }],
        transforms: vec![],
    }
}

/// A one-mesh model with the given tables.
pub fn model(mesh: Mesh, fats: Vec<FaceAnimationTable>) -> FaceModel {
    FaceModel {
        name: "test".into(),
        meshes: vec![mesh],
        fats,
        ..Default::default()
    }
}

pub fn eval(engine: &Engine, state: &FapState) -> DeformedFace {
    let mut out = engine.new_output();
    engine.evaluate(state, &mut out);
    out
}

/// Every float of a frame as bits, for bit-for-bit comparisons.
pub fn bits(face: &DeformedFace) -> Vec<u32> {
    let mut v = Vec::new();
    for m in &face.meshes {
        for p in m.positions.iter().chain(&m.normals) {
            v.extend(p.to_array().map(f32::to_bits));
        }
    }
    for t in face.transforms.iter().chain(&face.mesh_world) {
        v.extend(t.to_cols_array().map(f32::to_bits));
    }
    v
}

pub fn assert_close(a: Vec3, b: Vec3, tol: f32) {
    assert!(
        (a - b).length() <= tol,
        "{a} differs from {b} by more than {tol}"
    );
}

/// A source over a list of frames; `pending` lists pulls (0-based) that
/// answer `Pending` first.
pub struct VecSource {
    pub info: fap_source::StreamInfo,
    pub frames: std::collections::VecDeque<fat::FapFrame>,
    pub pending: Vec<usize>,
    pub pulls: usize,
}

impl VecSource {
    pub fn new(fps: u32, duration_us: Option<i64>, frames: Vec<fat::FapFrame>) -> Self {
        VecSource {
            info: fap_source::StreamInfo {
                fps_num: fps,
                fps_den: 1,
                duration_us,
            },
            frames: frames.into(),
            pending: vec![],
            pulls: 0,
        }
    }
}

impl fap_source::FapSource for VecSource {
    fn info(&self) -> fap_source::StreamInfo {
        self.info.clone()
    }
    fn pull(&mut self) -> Result<fap_source::Pull, fap_source::SourceError> {
        let n = self.pulls;
        self.pulls += 1;
        if self.pending.contains(&n) {
            return Ok(fap_source::Pull::Pending);
        }
        Ok(match self.frames.pop_front() {
            Some(f) => fap_source::Pull::Frame(f),
            None => fap_source::Pull::End,
        })
    }
}

/// A frame at `time_us` carrying the given low-level FAPs.
pub fn frame(time_us: i64, faps: &[(usize, f32)]) -> fat::FapFrame {
    let mut f = fat::FapFrame {
        time_us,
        ..Default::default()
    };
    for &(n, v) in faps {
        f.set(n, v).unwrap();
    }
    f
}
