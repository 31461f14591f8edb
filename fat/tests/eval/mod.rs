//! The evaluation invariants of FATs: exact at borders, continuous, linear
//! between borders, zero at 0, extended by the outer slopes; FAPU scaling.

use fat::{MeshTable, TransformField, TransformTable};
use glam::Vec3;
use proptest::prelude::*;

use crate::strategies::{borders, mesh_table_of, moderate_vec3, transform_table};

fn mesh_table(mesh: usize, n: usize) -> impl Strategy<Value = MeshTable> {
    mesh_table_of(mesh, n, moderate_vec3().boxed())
}

fn close(a: Vec3, b: Vec3, scale: f32) -> bool {
    (a - b).length() <= 1e-4 * (1.0 + scale)
}

fn magnitude(t: &MeshTable) -> f32 {
    t.displacements
        .iter()
        .map(|d| d.length())
        .fold(0.0, f32::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn mesh_table_invariants(t in mesh_table(0, 10), frac in 0.0f32..1.0, beyond in 0.0f32..3.0) {
        let n = t.vertices.len();
        let scale = magnitude(&t);
        for (k, &b) in t.borders.iter().enumerate() {
            for m in 0..n {
                prop_assert_eq!(t.displacement_at(m, b), t.displacements[k * n + m]);
            }
        }
        for m in 0..n {
            prop_assert_eq!(t.displacement_at(m, 0.0), Vec3::ZERO);
        }
        for w in 0..t.borders.len().saturating_sub(1) {
            let (a, b) = (t.borders[w], t.borders[w + 1]);
            let v = a + (b - a) * frac;
            for m in 0..n {
                let expect = t.displacements[w * n + m] * (1.0 - (v - a) / (b - a)) + t.displacements[(w + 1) * n + m] * ((v - a) / (b - a));
                prop_assert!(close(t.displacement_at(m, v), expect, scale));
            }
            // Continuity: just either side of an inner border the values
            // differ by no more than the slopes allow.
            if w > 0 {
                let before = t.borders[w - 1];
                let eps = (b - a).min(a - before) * 1e-3;
                for m in 0..n {
                    let l = t.displacement_at(m, a - eps);
                    let r = t.displacement_at(m, a + eps);
                    let sl = (t.displacements[w * n + m] - t.displacements[(w - 1) * n + m]).length() / (a - before);
                    let sr = (t.displacements[(w + 1) * n + m] - t.displacements[w * n + m]).length() / (b - a);
                    prop_assert!((l - r).length() <= (sl + sr) * eps * 1.01 + 1e-4 * (1.0 + scale));
                }
            }
        }
        let nb = t.borders.len();
        if nb >= 2 {
            let (a, b) = (t.borders[nb - 2], t.borders[nb - 1]);
            let v = b + (b - a) * beyond;
            let (a0, a1) = (t.borders[0], t.borders[1]);
            let u = a0 - (a1 - a0) * beyond;
            for m in 0..n {
                let slope = (t.displacements[(nb - 1) * n + m] - t.displacements[(nb - 2) * n + m]) / (b - a);
                prop_assert!(close(t.displacement_at(m, v), t.displacements[(nb - 1) * n + m] + slope * (v - b), scale * 4.0));
                let slope0 = (t.displacements[n + m] - t.displacements[m]) / (a1 - a0);
                prop_assert!(close(t.displacement_at(m, u), t.displacements[m] + slope0 * (u - a0), scale * 4.0));
            }
        }
    }

    #[test]
    fn buffer_evaluation_agrees(t in mesh_table(0, 10), v in -5000.0f32..5000.0, weight in -2.0f32..2.0) {
        let n = t.vertices.len();
        let mut out = vec![Vec3::ZERO; n];
        t.eval_into(v, &mut out);
        let mut pos = vec![Vec3::ZERO; 10];
        t.accumulate(v, weight, &mut pos);
        let scale = magnitude(&t) * (1.0 + v.abs() / 100.0);
        for (m, &i) in t.vertices.iter().enumerate() {
            prop_assert_eq!(out[m], t.displacement_at(m, v));
            prop_assert!(close(pos[i as usize], out[m] * weight, scale * 4.0));
        }
        for (i, p) in pos.iter().enumerate() {
            if !t.vertices.contains(&(i as u32)) {
                prop_assert_eq!(*p, Vec3::ZERO);
            }
        }
    }

    #[test]
    fn transform_table_invariants(t in transform_table(0), frac in 0.0f32..1.0) {
        for (k, &b) in t.borders.iter().enumerate() {
            prop_assert_eq!(t.rotation_at(b), t.rotations.get(k).copied());
            prop_assert_eq!(t.translation_at(b), t.translations.get(k).copied());
            prop_assert_eq!(t.scale_at(b), t.scales.get(k).copied());
        }
        if let Some(r) = t.rotation_at(0.0) { prop_assert_eq!(r[3], 0.0); }
        if let Some(r) = t.rotation_vector_at(0.0) { prop_assert_eq!(r, Vec3::ZERO); }
        if let Some(s) = t.scale_at(0.0) { prop_assert_eq!(s, Vec3::ONE); }
        if let Some(tr) = t.translation_at(0.0) { prop_assert_eq!(tr, Vec3::ZERO); }
        // The rotation vector is linear between borders.
        if !t.rotations.is_empty() && t.borders.len() >= 2 {
            let (a, b) = (t.borders[0], t.borders[1]);
            let v = a + (b - a) * frac;
            let ra = fat::eval::rotation_vector(t.rotations[0]);
            let rb = fat::eval::rotation_vector(t.rotations[1]);
            let expect = ra * (1.0 - frac) + rb * frac;
            let scale = ra.length().max(rb.length());
            prop_assert!(close(t.rotation_vector_at(v).unwrap(), expect, scale));
        }
    }

    /// Scaling the FAPU scales a table built from the BIFS slope form linearly.
    #[test]
    fn fapu_scaling_is_linear(
        borders in borders(),
        slopes in proptest::collection::vec(moderate_vec3(), 12),
        unit in 1e-4f32..1.0,
        k in 0.1f32..10.0,
        v in -4000.0f32..4000.0,
    ) {
        let intervals = borders.len() - 1;
        let vertices: Vec<u32> = (0..(12 / intervals) as u32).collect();
        let slopes = &slopes[..vertices.len() * intervals];
        let t1 = MeshTable::from_slopes(0, borders.clone(), vertices.clone(), slopes, unit).unwrap();
        let tk = MeshTable::from_slopes(0, borders.clone(), vertices.clone(), slopes, unit * k).unwrap();
        let scale = magnitude(&tk).max(magnitude(&t1)) * (1.0 + v.abs() / 100.0);
        for m in 0..vertices.len() {
            prop_assert!(close(tk.displacement_at(m, v), t1.displacement_at(m, v) * k, scale));
        }
        // And the slope form comes back.
        let back = t1.to_slopes(unit);
        let smax = slopes.iter().map(|s| s.length()).fold(0.0, f32::max);
        for (a, b) in back.iter().zip(slopes) {
            prop_assert!((*a - *b).length() <= 1e-2 * (1.0 + smax), "{} vs {}", a, b);
        }
    }
}

#[test]
fn bifs_transform_scales_with_fapu() {
    let r1 = TransformTable::from_bifs(
        0,
        TransformField::Translation,
        [0.0, 0.0, 1.0, 0.0],
        Vec3::ONE,
        Vec3::new(0.0, -1.0, 0.0),
        0.001,
    );
    let r2 = TransformTable::from_bifs(
        0,
        TransformField::Translation,
        [0.0, 0.0, 1.0, 0.0],
        Vec3::ONE,
        Vec3::new(0.0, -1.0, 0.0),
        0.002,
    );
    let a = r1.translation_at(300.0).unwrap();
    let b = r2.translation_at(300.0).unwrap();
    assert!((b - a * 2.0).length() < 1e-6);
    assert!((a - Vec3::new(0.0, -0.3, 0.0)).length() < 1e-6);
    // Negative values of a bidirectional FAP go the other way.
    assert!((r1.translation_at(-300.0).unwrap() + a).length() < 1e-6);
}
