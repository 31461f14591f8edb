//! Prints how well the demo face cloned onto a remeshed (subdivided),
//! rescaled and non-uniformly stretched copy of itself reproduces its own
//! FATs, per FAT, as a fraction of the local FAPU (docs/cloning.md).
//!
//! `cargo run --release -p fat-cloning --example accuracy`

use fat_cloning::measure;
use glam::Vec3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let source = facekit_demo::face();
    let factor = Vec3::new(1.3, 0.8, 1.1) * 2.5;
    let (target, origins) = measure::remeshed_copy(&source, factor);
    let start = std::time::Instant::now();
    let cloned = fat_cloning::clone_face(&source, &target)?;
    let took = start.elapsed();
    let rows = measure::accuracy(&source, &cloned.model, &origins, factor)?;
    println!(
        "demo face ({} vertices) -> subdivided copy ({} vertices) x {factor}: {} FATs cloned in {:.2} s",
        source
            .meshes
            .iter()
            .map(|m| m.positions.len())
            .sum::<usize>(),
        target
            .meshes
            .iter()
            .map(|m| m.positions.len())
            .sum::<usize>(),
        cloned.model.fats.len(),
        took.as_secs_f64()
    );
    println!("| FAT | value | vertices | largest motion | mean error | worst error |");
    println!("|---|---:|---:|---:|---:|---:|");
    let (mut mean_sum, mut worst) = (0.0f32, 0.0f32);
    for r in &rows {
        println!(
            "| {:?} | {} | {} | {:.3} | {:.4}% | {:.3}% |",
            r.target,
            r.value,
            r.vertices,
            r.largest_motion,
            100.0 * r.mean,
            100.0 * r.worst
        );
        mean_sum += r.mean;
        worst = worst.max(r.worst);
    }
    println!(
        "over {} FATs: mean of means {:.4}%, worst vertex {:.3}%",
        rows.len(),
        100.0 * mean_sum / rows.len().max(1) as f32,
        100.0 * worst
    );
    if std::env::var_os("WORST").is_some() {
        for r in &rows {
            let (m, v) = r.worst_at;
            println!(
                "{:?}: worst at {} vertex {v} {}",
                r.target,
                target.meshes[m].name,
                target.meshes[m].positions[v as usize] / factor
            );
        }
    }
    for n in &cloned.report.notes {
        println!("note: {n}");
    }
    Ok(())
}
