//! Deformation cost per frame against a measured memory-bandwidth bound.
//!
//! Faces of about 1k, 10k and 100k vertices (regular grids), with a FAT for
//! every one of the 66 low-level FAPs. Each FAP moves one region: a disc of
//! the face holding 2-10 % of its vertices (sizes and centres from a fixed
//! seed), with the interval layouts real tables have (bidirectional
//! `[-1000, 0, 1000]`, unidirectional `[0, 500, 1000]`). Every FAP is active
//! in every frame, at values that change from frame to frame.
//!
//! For each face it measures `Engine::deform` (positions only) and
//! `Engine::evaluate_with` (positions, normals, matrices), single-threaded
//! and with rayon, and compares the deformation with the time it takes just
//! to stream-read the FAT bytes the frame touches (vertex indices and the
//! displacement runs, `Engine::fat_bytes_touched`) at the bandwidth
//! measured in the same run, twice: for a buffer of exactly that size (the
//! same cache level as the frame's data: the fair bound) and for 64 MiB
//! (main memory).
//!
//! Run: `cargo run --release -p facekit-bench --bin deform`
//! (`-- --quick` for a short run). Timings are the fastest ~2 ms batch, for
//! the engine and the bandwidth alike, so a busy machine distorts them less.
//! `DEFORM_PROFILE=10k` (or `1k`, `100k`) instead deforms that face 20 000
//! times single-threaded and prints nothing, for `perf record` (`10k-full`:
//! whole frames, with normals; `10k-normals`: normals only).

#![forbid(unsafe_code)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use fat::{FaceAnimationTable, FaceModel, FapFrame, FatTarget, Mesh, MeshTable};
use glam::Vec3;
use player::{Engine, FapState, Threads};

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
    fn unit(&mut self) -> f32 {
        self.next() as f32 / (1u64 << 31) as f32
    }
}

fn face(side: u32, seed: u64) -> FaceModel {
    let mut positions = Vec::new();
    for y in 0..side {
        for x in 0..side {
            positions.push(Vec3::new(x as f32, y as f32, 0.0) / side as f32);
        }
    }
    let mut triangles = Vec::new();
    for y in 0..side - 1 {
        for x in 0..side - 1 {
            let i = y * side + x;
            triangles.push([i, i + 1, i + side + 1]);
            triangles.push([i, i + side + 1, i + side]);
        }
    }
    let n = positions.len();
    let mut rng = Lcg(seed);
    let mut fats = Vec::new();
    for fap in 3..=68usize {
        let share = 0.02 + 0.08 * rng.unit();
        let radius = (share / std::f32::consts::PI).sqrt();
        let centre = Vec3::new(
            radius + (1.0 - 2.0 * radius) * rng.unit(),
            radius + (1.0 - 2.0 * radius) * rng.unit(),
            0.0,
        );
        let vertices: Vec<u32> = (0..n as u32)
            .filter(|&i| positions[i as usize].distance(centre) < radius)
            .collect();
        let bidirectional = fap % 3 != 0;
        let borders = if bidirectional {
            vec![-1000.0, 0.0, 1000.0]
        } else {
            vec![0.0, 500.0, 1000.0]
        };
        let zero = if bidirectional { 1 } else { 0 };
        let mut displacements = Vec::with_capacity(borders.len() * vertices.len());
        for k in 0..borders.len() {
            for &v in &vertices {
                let falloff = 1.0 - positions[v as usize].distance(centre) / radius;
                let d = if k == zero {
                    Vec3::ZERO
                } else {
                    Vec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5)
                        * (0.01 * falloff * (k as f32 - zero as f32))
                };
                displacements.push(d);
            }
        }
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
    FaceModel {
        name: format!("grid{side}"),
        meshes: vec![Mesh {
            name: "skin".into(),
            positions,
            triangles,
            ..Default::default()
        }],
        fats,
        ..Default::default()
    }
}

/// Frame states with every low-level FAP active; values vary per frame and
/// stay inside the tables' borders, so unidirectional tables sit in either
/// interval.
fn states(count: usize) -> Vec<FapState> {
    let mut rng = Lcg(99);
    (0..count)
        .map(|_| {
            let mut f = FapFrame::default();
            for fap in 3..=68 {
                let v = if fap % 3 != 0 {
                    (rng.unit() * 2.0 - 1.0) * 900.0
                } else {
                    50.0 + rng.unit() * 900.0
                };
                f.set(fap, v).unwrap();
            }
            let mut s = FapState::default();
            s.apply(&f);
            s
        })
        .collect()
}

/// Best time per call of `f(i)` (`i` counts the calls). Calls run in
/// batches of about 2 ms, short enough to fit between the scheduler's
/// interruptions on a shared machine, for `budget` in all; the fastest
/// batch counts. The same rule times the engine and the bandwidth, so their
/// ratio is fair.
fn best_per_call(budget: Duration, mut f: impl FnMut(usize)) -> Duration {
    let mut i = 0usize;
    let t = Instant::now();
    f(i);
    i += 1;
    let one = t.elapsed().max(Duration::from_nanos(1));
    let batch = (Duration::from_millis(2).as_nanos() / one.as_nanos()).clamp(1, 1 << 20) as u32;
    let start = Instant::now();
    let mut best = Duration::MAX;
    let mut batches = 0;
    while start.elapsed() < budget || batches < 5 {
        let t = Instant::now();
        for _ in 0..batch {
            f(i);
            i += 1;
        }
        best = best.min(t.elapsed() / batch);
        batches += 1;
    }
    best
}

fn sum_words(words: &[u64]) -> [u64; 8] {
    // Eight accumulators so the loop is bound by loads, not by one add chain.
    let mut acc = [0u64; 8];
    for c in words.chunks_exact(8) {
        for k in 0..8 {
            acc[k] = acc[k].wrapping_add(c[k]);
        }
    }
    acc
}

/// Stream-read bandwidth (bytes/s) over a buffer of `bytes` bytes (which
/// then sits in the cache level a frame's FAT data of that size sits in).
fn read_bandwidth(bytes: usize, budget: Duration) -> f64 {
    let words = vec![1u64; bytes.div_ceil(64).max(1) * 8];
    let t = best_per_call(budget, |_| {
        black_box(sum_words(black_box(&words[..])));
    });
    (words.len() * 8) as f64 / t.as_secs_f64()
}

/// Size of the pieces the main-memory measurements time one by one.
const PIECE: usize = 8 << 20;

/// Main-memory stream-read bandwidth: a 1 GiB buffer (past the caches)
/// read 8 MiB piece after piece, each piece cold when it is read.
fn dram_read_bandwidth(budget: Duration) -> f64 {
    let words = vec![1u64; (1usize << 30) / 8];
    let pieces = words.len() * 8 / PIECE;
    let t = best_per_call(budget, |i| {
        let p = i % pieces * (PIECE / 8);
        black_box(sum_words(black_box(&words[p..p + PIECE / 8])));
    });
    PIECE as f64 / t.as_secs_f64()
}

/// Main-memory memcpy bandwidth (bytes read + written per second): 512 MiB
/// copied into another 512 MiB, 8 MiB at a time.
fn dram_copy_bandwidth(budget: Duration) -> f64 {
    // Both filled, so no page is first touched while timing.
    let src = vec![1u8; 512 << 20];
    let mut dst = vec![2u8; 512 << 20];
    let pieces = src.len() / PIECE;
    let t = best_per_call(budget, |i| {
        let p = i % pieces * PIECE;
        dst[p..p + PIECE].copy_from_slice(black_box(&src[p..p + PIECE]));
        black_box(&mut dst);
    });
    (2 * PIECE) as f64 / t.as_secs_f64()
}

fn main() {
    if let Ok(label) = std::env::var("DEFORM_PROFILE") {
        // For `perf stat`: only single-threaded deformation of one face.
        let full = label.ends_with("-full");
        let normals = label.ends_with("-normals");
        let side = match label.trim_end_matches("-full").trim_end_matches("-normals") {
            "1k" => 32,
            "100k" => 317,
            _ => 100,
        };
        let engine = Engine::new(&face(side, 7)).unwrap();
        let frames = states(64);
        let mut out = engine.new_output();
        for i in 0..20_000 {
            if normals {
                engine.update_normals(&mut out, Threads::Single);
            } else if full {
                engine.evaluate_with(&frames[i % 64], &mut out, Threads::Single);
            } else {
                engine.deform(&frames[i % 64], &mut out, Threads::Single);
            }
        }
        black_box(&out);
        return;
    }
    let quick = std::env::args().any(|a| a == "--quick");
    let budget = Duration::from_millis(if quick { 150 } else { 1000 });
    let dram_read = dram_read_bandwidth(budget);
    let dram_copy = dram_copy_bandwidth(budget);
    println!(
        "facekit deformation benchmark ({} threads in rayon's pool)",
        rayon_threads()
    );
    println!(
        "main-memory bandwidth (1 GiB, timed 8 MiB at a time): stream read {:.1} GB/s, memcpy {:.1} GB/s (read + write)",
        dram_read / 1e9,
        dram_copy / 1e9
    );
    println!();
    println!(
        "| face | vertices | moved/frame | FAT KiB/frame | bound read GB/s | bound fps | deform 1T fps | 1T/bound | deform rayon fps | rayon/bound | DRAM-bound fps | 1T/DRAM | full frame 1T fps | full frame rayon fps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let frames = states(64);
    for (label, side) in [("1k", 32u32), ("10k", 100), ("100k", 317)] {
        let model = face(side, 7);
        let engine = Engine::new(&model).expect("the benchmark face is valid");
        let moved: usize = model.fats.iter().map(|f| f.meshes[0].vertices.len()).sum();
        let fat_bytes = frames
            .iter()
            .map(|s| engine.fat_bytes_touched(s))
            .sum::<usize>()
            / frames.len();
        let bound_read = read_bandwidth(fat_bytes, budget);
        let bound_fps = bound_read / fat_bytes as f64;
        let dram_fps = dram_read / fat_bytes as f64;
        let mut out = engine.new_output();
        let mut fps = |threads: Threads, full: bool| {
            let t = best_per_call(budget, |i| {
                let s = &frames[i % frames.len()];
                if full {
                    engine.evaluate_with(s, &mut out, threads);
                } else {
                    engine.deform(s, &mut out, threads);
                }
                black_box(&out);
            });
            1.0 / t.as_secs_f64()
        };
        let single = fps(Threads::Single, false);
        let rayon = fps(Threads::Parallel, false);
        let full_single = fps(Threads::Single, true);
        let full_rayon = fps(Threads::Parallel, true);
        println!(
            "| {label} | {} | {moved} | {:.0} | {:.1} | {:.0} | {:.0} | {:.2} | {:.0} | {:.2} | {:.0} | {:.2} | {:.0} | {:.0} |",
            engine.vertex_count(0),
            fat_bytes as f64 / 1024.0,
            bound_read / 1e9,
            bound_fps,
            single,
            single / bound_fps,
            rayon,
            rayon / bound_fps,
            dram_fps,
            single / dram_fps,
            full_single,
            full_rayon,
        );
    }
    println!();
    println!(
        "moved/frame: vertex entries of all 66 tables (each FAP's region is 2-10 % of the face)."
    );
    println!(
        "bound: stream-reading the frame's FAT bytes once, at the bandwidth of a buffer that size."
    );
    println!("deform: positions only; full frame: positions + area-weighted normals + matrices.");
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
