//! Making target files from a face and a FAP state, and comparing faces.

use std::fmt::Write as _;

use fat::{FaceModel, FatTarget};
use fat_compose::{Target, names, read_shape};
use glam::Vec3;
use player::{DeformedFace, Engine, FapState};

/// The state that shows `target` at `value` (a viseme or expression value
/// is the table's variable, 63 x the weight).
pub fn state_at(target: FatTarget, value: f32) -> FapState {
    let mut s = FapState::default();
    match target {
        FatTarget::LowLevel(n) => s.set_fap(n, value).unwrap(),
        FatTarget::Viseme(v) => s.visemes[v as usize] = value / 63.0,
        FatTarget::Expression(e) => s.expressions[e as usize] = value / 63.0,
    }
    s
}

/// A face and its engine, built once (an engine flattens every table).
pub struct Player<'a> {
    /// The face.
    pub model: &'a FaceModel,
    engine: Engine,
}

impl<'a> Player<'a> {
    /// The engine of `model`.
    pub fn new(model: &'a FaceModel) -> Player<'a> {
        Player {
            model,
            engine: Engine::new(model).unwrap_or_else(|e| panic!("{e}")),
        }
    }

    /// The face at `state`.
    pub fn at(&self, state: &FapState) -> DeformedFace {
        let mut out = self.engine.new_output();
        self.engine.evaluate(state, &mut out);
        out
    }
}

/// The face at `state` (an engine built for the call).
pub fn deformed(model: &FaceModel, state: &FapState) -> DeformedFace {
    Player::new(model).at(state)
}

/// The face at `state` as an OBJ: one object per mesh, world positions,
/// the neutral face's triangles (what a modelling tool exports).
pub fn obj_at(player: &Player<'_>, state: &FapState) -> String {
    let model = player.model;
    let face = player.at(state);
    let mut s = String::new();
    let mut base = 1;
    for (m, mesh) in model.meshes.iter().enumerate() {
        writeln!(s, "o {}", mesh.name).unwrap();
        for p in face.world_positions(m) {
            // `{}` writes the shortest text that reads back as the same f32.
            writeln!(s, "v {} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in &mesh.triangles {
            writeln!(s, "f {} {} {}", t[0] + base, t[1] + base, t[2] + base).unwrap();
        }
        base += mesh.positions.len() as u32;
    }
    s
}

/// A target read from `text` under the name `file` by the naming convention.
pub fn target(file: &str, text: &str) -> Target {
    Target {
        spec: names::target_from_file_name(file).unwrap_or_else(|e| panic!("{e}")),
        shape: read_shape(text.as_bytes(), file).unwrap_or_else(|e| panic!("{e}")),
    }
}

/// The largest distance between the world positions of two faces (same
/// meshes) at two states.
pub fn max_difference(a: &Player<'_>, sa: &FapState, b: &Player<'_>, sb: &FapState) -> f32 {
    let (fa, fb) = (a.at(sa), b.at(sb));
    let mut worst = 0.0f32;
    for m in 0..a.model.meshes.len() {
        for (p, q) in fa.world_positions(m).iter().zip(fb.world_positions(m)) {
            worst = worst.max((*p - q).length());
        }
    }
    worst
}

/// The diagonal of a face's neutral bounding box (world coordinates).
pub fn size(model: &FaceModel) -> f32 {
    let face = deformed(model, &FapState::default());
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for m in 0..model.meshes.len() {
        for p in face.world_positions(m) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    (hi - lo).length()
}

/// The face without its FATs: the neutral an artist starts from.
pub fn without_fats(model: &FaceModel) -> FaceModel {
    FaceModel {
        fats: Vec::new(),
        ..model.clone()
    }
}

/// The FAT's interval borders (of its first table), as the model holds them.
pub fn borders_of(model: &FaceModel, target: FatTarget) -> Vec<f32> {
    let fat = model
        .fats
        .iter()
        .find(|f| f.target == target)
        .unwrap_or_else(|| panic!("no FAT for {target:?}"));
    fat.meshes
        .first()
        .map(|t| t.borders.clone())
        .or_else(|| fat.transforms.first().map(|t| t.borders.clone()))
        .unwrap()
}

/// The face at `state` as a facekit face model file: the deformed meshes in
/// their own coordinates and the transforms as `target`'s FAT places them at
/// `value` (no FATs): a target file that keeps the transforms.
pub fn face_file_at(player: &Player<'_>, target: FatTarget, value: f32) -> String {
    let face = player.at(&state_at(target, value));
    let mut model = without_fats(player.model);
    for (mesh, deformed) in model.meshes.iter_mut().zip(&face.meshes) {
        mesh.positions = deformed.positions.clone();
    }
    // The table's variable: the FAP value, or 63 x the weight.
    for fat in player.model.fats.iter().filter(|f| f.target == target) {
        for table in &fat.transforms {
            let t = &mut model.transforms[table.transform];
            let v = table.eval(value);
            if let Some(r) = v.rotation {
                let r0 = glam::Quat::from_scaled_axis(fat::eval::rotation_vector(t.rotation));
                let r1 = glam::Quat::from_scaled_axis(fat::eval::rotation_vector(r));
                t.rotation = fat::eval::axis_angle((r1 * r0).to_scaled_axis());
            }
            if let Some(d) = v.translation {
                t.translation += d;
            }
            if let Some(f) = v.scale {
                t.scale *= f;
            }
        }
    }
    fat::format::write(&model).unwrap()
}
