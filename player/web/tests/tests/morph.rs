//! The GPU path's morph targets (src/morph.rs) against the engine: the
//! positions the vertex shader forms are the CPU path's, and its normals
//! are close to the engine's.

use facekit_web::morph::MorphSet;
use facekit_web::{MESH_MATRIX_FLOATS, Player};
use glam::{Mat3, Mat4, Vec3};

/// World positions and unit world normals the GPU path draws at `time_s`
/// (the core's inputs, the weights gpu.js forms from them, the vertex
/// shader's arithmetic, done here on the CPU).
fn gpu_frame(p: &mut Player, m: &mut MorphSet, time_s: f64) -> (Vec<Vec3>, Vec<Vec3>) {
    p.evaluate_inputs(time_s);
    m.set_weights(p.table_inputs());
    let (local, normals) = m.apply();
    let mut pos = Vec::new();
    let mut nor = Vec::new();
    let mut v = 0;
    for mi in 0..p.draws().len() {
        let m = &p.mesh_matrices()[mi * MESH_MATRIX_FLOATS..][..MESH_MATRIX_FLOATS];
        let world = Mat4::from_cols_slice(&m[..16]);
        let nm = Mat3::from_cols_slice(&m[16..]);
        let count = p.mesh_vertex_count(mi);
        for k in v..v + count {
            let q = Vec3::from_slice(&local[k * 3..]);
            let n = Vec3::from_slice(&normals[k * 3..]).normalize_or_zero();
            pos.push(world.transform_point3(q));
            nor.push((nm * n).normalize_or_zero());
        }
        v += count;
    }
    (pos, nor)
}

#[test]
fn the_gpu_paths_positions_are_the_engines_and_its_normals_close() {
    let mut cpu = Player::demo();
    let mut gpu = Player::demo();
    let mut m = MorphSet::of_model(&facekit_demo::face()).unwrap();
    eprintln!(
        "morph targets {}, entries {} ({} KB), vertices {}, max entries a vertex {}",
        m.target_count(),
        m.entry_count(),
        m.entries().len() * 4 / 1024,
        gpu.vertex_count(),
        m.ranges().chunks_exact(2).map(|r| r[1]).max().unwrap_or(0)
    );
    let mut worst_angle = 0.0f32;
    let mut over_5 = 0usize;
    let mut count = 0usize;
    for &t in &[0.0, 0.5, 1.3, 2.6, 4.1, 5.5] {
        cpu.evaluate(t);
        let (pos, nor) = gpu_frame(&mut gpu, &mut m, t);
        assert_eq!(gpu.state(), cpu.state(), "{t} s");
        let scale = {
            let (lo, hi) = cpu.bounds();
            (hi - lo).length()
        };
        for (k, p) in pos.iter().enumerate() {
            let c = Vec3::from_slice(&cpu.positions()[k * 3..]);
            assert!(
                (*p - c).length() <= 1e-5 * scale,
                "{t} s vertex {k}: GPU path {p}, engine {c}"
            );
            let cn = Vec3::from_slice(&cpu.normals()[k * 3..]);
            let a = nor[k].dot(cn).clamp(-1.0, 1.0).acos().to_degrees();
            worst_angle = worst_angle.max(a);
            over_5 += usize::from(a > 5.0);
            count += 1;
        }
    }
    eprintln!(
        "normals: worst {worst_angle:.1} deg, {:.2}% over 5 deg",
        over_5 as f64 * 100.0 / count as f64
    );
    assert!(
        (over_5 as f64) < 0.02 * count as f64,
        "{over_5} of {count} normals more than 5 degrees off the engine's"
    );
}
