//! How long `Renderer::render` takes: a 2,000,000-triangle grid covering the
//! view (the hostile face of issue 15), the demo face at the command's
//! default size (384 x 384, supersampling 2), and two hostile faces of as
//! many triangles: a fan of thin wedges and a stack of view-sized quads.
//!
//! `cargo run --release -p facekit-render --example render_cost [QUADS_PER_SIDE [HOSTILE_TRIANGLES]]`

#![forbid(unsafe_code)]

use std::time::Instant;

use facekit_render::{Camera, RenderOptions, Renderer, Textures};
use fat::{FaceModel, Mesh};
use glam::Vec3;
use player::Engine;

/// A gently curved grid of `n` x `n` quads (2 n^2 triangles) in the unit
/// square, so that framed it covers the whole view.
fn grid(n: u32) -> FaceModel {
    let mut positions = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                i as f32 / n as f32 * 2.0 - 1.0,
                j as f32 / n as f32 * 2.0 - 1.0,
            );
            positions.push(Vec3::new(x, y, 0.3 * (1.0 - x * x) * (1.0 - y * y)));
        }
    }
    let mut triangles = Vec::with_capacity((2 * n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let v = j * (n + 1) + i;
            triangles.push([v, v + 1, v + n + 2]);
            triangles.push([v, v + n + 2, v + n + 1]);
        }
    }
    FaceModel {
        meshes: vec![Mesh {
            positions,
            triangles,
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// `n` thin wedges from the centre to a circle that fills the view: a
/// hostile face whose triangles each have a large bounding box but cover
/// few samples.
fn fan(n: u32) -> FaceModel {
    let mut positions = vec![Vec3::new(0.0, 0.0, 0.2)];
    for i in 0..n {
        let t = i as f32 / n as f32 * std::f32::consts::TAU;
        positions.push(Vec3::new(t.cos(), t.sin(), 0.0));
    }
    let triangles = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    FaceModel {
        meshes: vec![Mesh {
            positions,
            triangles,
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// `n` copies of one quad that covers the whole view, front to back
/// nearest last (every sample shaded again by every layer in the old
/// renderer).
fn stack(n: u32) -> FaceModel {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..n {
        let z = i as f32 / n as f32;
        let v = positions.len() as u32;
        positions.extend([
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(-1.0, 1.0, z),
        ]);
        triangles.extend([[v, v + 1, v + 2], [v, v + 2, v + 3]]);
    }
    FaceModel {
        meshes: vec![Mesh {
            positions,
            triangles,
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// CPU seconds this thread has run (user + system), from Linux's
/// /proc/thread-self/stat, in clock ticks (1/100 s); 0 elsewhere. On a
/// shared machine it says more than the wall clock.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/thread-self/stat") else {
        return 0.0;
    };
    // The fields after the command name (in parentheses, may hold spaces).
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15 of the line, 11 and 12 after ')'.
    (ticks(11) + ticks(12)) / 100.0
}

fn time(name: &str, model: &FaceModel, options: &RenderOptions, runs: u32) {
    // RENDER_COST_ONLY=fan (say) times only the case whose name holds it.
    if std::env::var("RENDER_COST_ONLY").is_ok_and(|only| !name.contains(&only)) {
        return;
    }
    let engine = Engine::new(model).expect("a valid model");
    let face = engine.new_output();
    let renderer = Renderer::new(model, &Textures::new());
    let camera = Camera::framing(&face, options);
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut checksum = 0u64;
    let mut stats = facekit_render::RenderStats::default();
    for _ in 0..runs {
        let start = Instant::now();
        let cpu = cpu_seconds();
        let (image, s) = renderer.render_with_stats(&face, &camera, options);
        best = best.min(start.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_seconds() - cpu);
        stats = s;
        checksum = image.rgb.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        });
    }
    println!(
        "{name}: {best:.3} s wall, {best_cpu:.2} s CPU (best of {runs}), {}x{} ss {}, pixels fnv1a {checksum:016x}",
        options.width, options.height, options.supersampling
    );
    println!("    {stats:?}");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u32 = args
        .get(1)
        .map_or(1000, |s| s.parse().expect("QUADS_PER_SIDE is a number"));
    let hostile: u32 = args.get(2).map_or(2_000_000, |s| {
        s.parse().expect("HOSTILE_TRIANGLES is a number")
    });
    let options = RenderOptions {
        width: 384,
        height: 384,
        margin: 0.12,
        ..Default::default()
    };
    time("demo face", &facekit_demo::face(), &options, 5);
    for (size, supersampling) in [(1024, 2), (8192, 1)] {
        let large = RenderOptions {
            width: size,
            height: size,
            supersampling,
            ..options.clone()
        };
        time("demo face, large", &facekit_demo::face(), &large, 1);
    }
    time(
        &format!("grid of {} triangles", 2 * n * n),
        &grid(n),
        &options,
        1,
    );
    time(
        &format!("fan of {hostile} wedges"),
        &fan(hostile),
        &options,
        1,
    );
    time(
        &format!("stack of {hostile} view-sized triangles"),
        &stack(hostile / 2),
        &options,
        1,
    );
}
