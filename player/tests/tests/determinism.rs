//! Same input, same output, bit for bit; rayon or not.

use facekit_test_support::Lcg;
use fat::{FaceAnimationTable, FapFrame, FatTarget, MeshTable, Viseme};
use glam::Vec3;
use player::{Engine, FapState, Threads};
use proptest::prelude::*;

use crate::common::{bits, grid, model};

/// A 120 x 100 grid (several work chunks) with overlapping regional tables
/// for every low-level FAP, two visemes and two expressions.
fn big_engine() -> Engine {
    let mesh = grid(120, 100);
    let n = mesh.positions.len() as u32;
    let mut rng = Lcg(7);
    let mut fats = Vec::new();
    let targets = (3..=68usize)
        .map(FatTarget::LowLevel)
        .chain([FatTarget::Viseme(1), FatTarget::Viseme(5)])
        .chain([FatTarget::Expression(1), FatTarget::Expression(3)]);
    for target in targets {
        let start = rng.next_u31() % n;
        let len = 200 + rng.next_u31() % 800;
        let vertices: Vec<u32> = (start..(start + len).min(n)).collect();
        let borders = vec![-500.0, 0.0, 300.0, 1000.0];
        let mut displacements = Vec::new();
        for k in 0..borders.len() {
            for _ in &vertices {
                displacements.push(if k == 1 {
                    Vec3::ZERO
                } else {
                    Vec3::new(rng.signed_unit(), rng.signed_unit(), rng.signed_unit()) * 0.01
                });
            }
        }
        fats.push(FaceAnimationTable {
            target,
            meshes: vec![MeshTable {
                mesh: 0,
                borders,
                vertices,
                displacements,
            }],
            transforms: vec![],
        });
    }
    Engine::new(&model(mesh, fats)).unwrap()
}

fn busy_state(seed: u64) -> FapState {
    let mut rng = Lcg(seed);
    let mut f = FapFrame::default();
    for fap in 3..=68 {
        f.set(fap, rng.signed_unit() * 1200.0).unwrap();
    }
    f.mask.set(1, true);
    f.viseme = Viseme {
        select1: 1,
        select2: 5,
        blend: 40,
        def: false,
    };
    f.mask.set(2, true);
    f.expression.select1 = 3;
    f.expression.intensity1 = 50;
    let mut s = FapState::default();
    s.apply(&f);
    s
}

#[test]
fn twice_the_same_bits() {
    let e = big_engine();
    let s = busy_state(1);
    let mut a = e.new_output();
    let mut b = e.new_output();
    e.evaluate_with(&s, &mut a, Threads::Single);
    // Evaluate something else in between: no state leaks across frames.
    e.evaluate_with(&busy_state(2), &mut b, Threads::Single);
    e.evaluate_with(&s, &mut b, Threads::Single);
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&e.new_output()), "the state moved something");
}

#[test]
fn rayon_and_single_thread_give_the_same_bits() {
    let e = big_engine();
    for seed in 1..4 {
        let s = busy_state(seed);
        let mut single = e.new_output();
        let mut parallel = e.new_output();
        e.evaluate_with(&s, &mut single, Threads::Single);
        e.evaluate_with(&s, &mut parallel, Threads::Parallel);
        assert_eq!(bits(&single), bits(&parallel), "seed {seed}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_state_is_deterministic_across_threading(
        values in proptest::collection::vec(-2000.0f32..2000.0, 66),
        blend in 0u8..=63,
        intensity in 0u8..=63,
    ) {
        let e = small_engine();
        let mut f = FapFrame::default();
        for (i, v) in values.iter().enumerate() {
            f.set(i + 3, *v).unwrap();
        }
        f.mask.set(1, true);
        f.viseme = Viseme { select1: 1, select2: 5, blend, def: false };
        f.mask.set(2, true);
        f.expression.select1 = 1;
        f.expression.intensity1 = intensity;
        let mut s = FapState::default();
        s.apply(&f);
        let mut a = e.new_output();
        let mut b = e.new_output();
        e.evaluate_with(&s, &mut a, Threads::Single);
        e.evaluate_with(&s, &mut b, Threads::Parallel);
        prop_assert_eq!(bits(&a), bits(&b));
    }
}

fn small_engine() -> Engine {
    use std::sync::OnceLock;
    static E: OnceLock<Engine> = OnceLock::new();
    E.get_or_init(big_engine).clone()
}

/// Tables over scattered vertices (every third one: no runs), over
/// contiguous ranges (runs) and mixed, on a mesh of several work chunks.
fn mixed_model() -> fat::FaceModel {
    let mesh = grid(90, 80);
    let n = mesh.positions.len() as u32;
    let mut rng = Lcg(11);
    let mut fats = Vec::new();
    for (i, fap) in (3..=20usize).enumerate() {
        let start = rng.next_u31() % (n / 2);
        let vertices: Vec<u32> = match i % 3 {
            0 => (start..n).step_by(3).take(900).collect(),
            1 => (start..(start + 1500).min(n)).collect(),
            _ => (start..n).filter(|v| v % 7 < 4).take(1200).collect(),
        };
        let borders = vec![-400.0, 0.0, 500.0];
        let displacements = (0..3)
            .flat_map(|k| {
                let v = vertices.len();
                let rng = &mut rng;
                (0..v)
                    .map(|_| {
                        if k == 1 {
                            Vec3::ZERO
                        } else {
                            Vec3::new(rng.signed_unit(), rng.signed_unit(), rng.signed_unit())
                                * 0.02
                        }
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        fats.push(FaceAnimationTable {
            target: FatTarget::LowLevel(fap),
            meshes: vec![MeshTable {
                mesh: 0,
                borders,
                vertices,
                displacements,
            }],
            transforms: vec![],
        });
    }
    model(mesh, fats)
}

#[test]
fn engine_matches_the_plain_fat_sum_on_scattered_and_contiguous_tables() {
    let m = mixed_model();
    let e = Engine::new(&m).unwrap();
    let mut rng = Lcg(5);
    for _ in 0..3 {
        let mut s = FapState::default();
        for fap in 3..=20 {
            s.set_fap(fap, rng.signed_unit() * 700.0).unwrap();
        }
        // The reference: fat's own evaluation, table by table in model order.
        let mut want = m.meshes[0].positions.clone();
        for fat in &m.fats {
            let fat::FatTarget::LowLevel(n) = fat.target else {
                unreachable!()
            };
            fat.meshes[0].accumulate(s.fap(n), 1.0, &mut want);
        }
        let mut single = e.new_output();
        let mut parallel = e.new_output();
        e.evaluate_with(&s, &mut single, Threads::Single);
        e.evaluate_with(&s, &mut parallel, Threads::Parallel);
        assert_eq!(bits(&single), bits(&parallel));
        for (got, want) in single.meshes[0].positions.iter().zip(&want) {
            assert!((*got - *want).length() <= 1e-5, "{got} vs {want}");
        }
    }
}
