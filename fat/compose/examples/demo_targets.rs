//! Writes a neutral face and a set of morph target files to try
//! `facekit compose` on: the demo face without its FATs (`neutral.wrl`) and
//! the demo face deformed by some of its own FATs through the player engine,
//! one OBJ per target, named by the compositor's naming convention.
//!
//! ```text
//! cargo run -p fat-compose --example demo_targets -- targets/
//! facekit compose targets/neutral.wrl targets/*.obj --out face.wrl
//! ```

use std::fmt::Write as _;
use std::path::PathBuf;

use fat::{FaceModel, FatTarget};
use player::{Engine, FapState};

/// The targets written, with the values they show.
const TARGETS: [(FatTarget, f32); 8] = [
    (FatTarget::LowLevel(3), 400.0),   // open_jaw
    (FatTarget::LowLevel(3), 1024.0),  // open_jaw, a second border
    (FatTarget::LowLevel(12), 300.0),  // raise_l_cornerlip
    (FatTarget::LowLevel(13), 300.0),  // raise_r_cornerlip
    (FatTarget::LowLevel(19), 1024.0), // close_t_l_eyelid
    (FatTarget::LowLevel(20), 1024.0), // close_t_r_eyelid
    (FatTarget::Viseme(10), 63.0),     // viseme_aa
    (FatTarget::Expression(1), 63.0),  // joy
];

fn obj(engine: &Engine, face: &FaceModel, state: &FapState) -> String {
    let mut out = engine.new_output();
    engine.evaluate(state, &mut out);
    let mut text = String::new();
    let mut base = 1;
    for (m, mesh) in face.meshes.iter().enumerate() {
        writeln!(text, "o {}", mesh.name).unwrap();
        for p in out.world_positions(m) {
            writeln!(text, "v {} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in &mesh.triangles {
            writeln!(text, "f {} {} {}", t[0] + base, t[1] + base, t[2] + base).unwrap();
        }
        base += mesh.positions.len() as u32;
    }
    text
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "targets".into()));
    std::fs::create_dir_all(&dir)?;
    let face = facekit_demo::face();
    let engine = Engine::new(&face)?;
    let neutral = FaceModel {
        fats: Vec::new(),
        ..face.clone()
    };
    std::fs::write(dir.join("neutral.wrl"), fat::format::write(&neutral)?)?;
    for (target, value) in TARGETS {
        let mut state = FapState::default();
        match target {
            FatTarget::LowLevel(n) => state.set_fap(n, value)?,
            FatTarget::Viseme(v) => state.visemes[v as usize] = value / 63.0,
            FatTarget::Expression(e) => state.expressions[e as usize] = value / 63.0,
        }
        let name = fat_compose::names::target_name(target);
        let file = if value == fat_compose::names::default_value(target) {
            format!("{name}.obj")
        } else {
            format!("{name}@{value}.obj")
        };
        std::fs::write(dir.join(&file), obj(&engine, &face, &state))?;
        println!("{}", dir.join(file).display());
    }
    Ok(())
}
