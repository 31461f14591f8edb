//! Prints how well the demo face cloned onto a remeshed (subdivided),
//! rescaled and non-uniformly stretched copy of itself reproduces its own
//! FATs, per FAT, as a fraction of the local FAPU (docs/cloning.md): the
//! whole table for the cloning as `clone_face` does it, then a summary of
//! the cylindrical projection path alone (the path differently shaped
//! faces take).
//!
//! `cargo run --release -p fat-cloning --example accuracy`
//! (`WORST=1` also prints where each FAT's worst vertex is.)

use fat::FaceModel;
use fat_cloning::{CloneOptions, measure};
use glam::Vec3;

fn vertices(model: &FaceModel) -> usize {
    model.meshes.iter().map(|m| m.positions.len()).sum()
}

/// Prints the summary line of `rows`: how many FATs keep their mean and
/// their worst vertex under 2% of the local FAPU.
fn summary(label: &str, rows: &[measure::FatAccuracy]) {
    let under =
        |f: &dyn Fn(&measure::FatAccuracy) -> f32| rows.iter().filter(|r| f(r) < 0.02).count();
    let mean = rows.iter().map(|r| r.mean).sum::<f32>() / rows.len().max(1) as f32;
    let worst = rows.iter().map(|r| r.worst).fold(0.0f32, f32::max);
    println!(
        "{label}: {} of {} FATs have a mean error under 2% of the local FAPU, {} of {} a worst vertex under 2%; mean of means {:.4}%, worst vertex {:.4}%",
        under(&|r| r.mean),
        rows.len(),
        under(&|r| r.worst),
        rows.len(),
        100.0 * mean,
        100.0 * worst
    );
}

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
        vertices(&source),
        vertices(&target),
        cloned.model.fats.len(),
        took.as_secs_f64()
    );
    println!("| FAT | value | vertices | largest motion | mean error | worst error |");
    println!("|---|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {:?} | {} | {} | {:.3} | {:.4}% | {:.4}% |",
            r.target,
            r.value,
            r.vertices,
            r.largest_motion,
            100.0 * r.mean,
            100.0 * r.worst
        );
    }
    summary("clone_face", &rows);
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

    // The projection path alone, as for two differently shaped faces.
    let options = CloneOptions {
        surface_where_faces_coincide: false,
        ..CloneOptions::default()
    };
    let projected = fat_cloning::clone_face_with(&source, &target, &options)?;
    let rows = measure::accuracy(&source, &projected.model, &origins, factor)?;
    summary("projection path only", &rows);
    let mut misses: Vec<_> = rows.iter().filter(|r| r.worst >= 0.02).collect();
    misses.sort_by(|a, b| b.worst.total_cmp(&a.worst));
    for r in misses.iter().take(12) {
        let (m, v) = r.worst_at;
        println!(
            "  {:?}: mean {:.4}%, worst {:.3}% at {} vertex {v}",
            r.target,
            100.0 * r.mean,
            100.0 * r.worst,
            target.meshes[m].name
        );
    }
    Ok(())
}
