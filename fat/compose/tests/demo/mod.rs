//! The demo face's own FATs, evaluated by the engine, written as OBJ
//! targets and composed back onto its neutral face.

use std::sync::OnceLock;

use fat::{FaceModel, FatTarget};
use fat_compose::{Options, Target, compose, names::target_name};
use player::FapState;

use crate::support::{
    Player, borders_of, face_file_at, max_difference, obj_at, size, state_at, target, without_fats,
};

/// Targets of every kind: a unidirectional FAP, bidirectional ones, an
/// eyelid, a viseme and an expression.
const TARGETS: [FatTarget; 7] = [
    FatTarget::LowLevel(3),  // open_jaw
    FatTarget::LowLevel(6),  // stretch_l_cornerlip
    FatTarget::LowLevel(12), // raise_l_cornerlip (bidirectional)
    FatTarget::LowLevel(19), // close_t_l_eyelid
    FatTarget::LowLevel(31), // raise_l_i_eyebrow
    FatTarget::Viseme(10),   // viseme_aa
    FatTarget::Expression(1),
];

/// One target file per non-zero border of the demo's table for each
/// target: an OBJ (world positions) or a face model file (`.wrl`, meshes in
/// their transforms' coordinates and the transforms placed).
fn demo_targets(demo: &FaceModel, which: &[FatTarget], wrl: bool) -> Vec<Target> {
    let player = Player::new(demo);
    let mut out = Vec::new();
    for &t in which {
        for b in borders_of(demo, t) {
            if b == 0.0 {
                continue;
            }
            let name = target_name(t);
            out.push(if wrl {
                target(&format!("{name}@{b}.wrl"), &face_file_at(&player, t, b))
            } else {
                target(
                    &format!("{name}@{b}.obj"),
                    &obj_at(&player, &state_at(t, b)),
                )
            });
        }
    }
    out
}

/// The midpoints between a table's borders and a little beyond the
/// outermost.
fn between(borders: &[f32]) -> Vec<f32> {
    let mut v: Vec<f32> = borders.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    v.push(borders[borders.len() - 1] * 1.1);
    v
}

struct Demo {
    demo: FaceModel,
    neutral: FaceModel,
    from_obj: fat_compose::Composed,
    from_wrl: fat_compose::Composed,
}

/// The demo face's targets composed once from OBJ and once from face
/// model files (an engine over the demo face is slow in a debug build).
fn composed_demo() -> &'static Demo {
    static DEMO: OnceLock<Demo> = OnceLock::new();
    DEMO.get_or_init(|| {
        let demo = facekit_demo::face();
        let neutral = without_fats(&demo);
        let compose_from = |wrl| {
            compose(
                &neutral,
                &demo_targets(&demo, &TARGETS, wrl),
                &Options::default(),
            )
            .unwrap_or_else(|e| panic!("{e}"))
        };
        let (from_obj, from_wrl) = (compose_from(false), compose_from(true));
        Demo {
            demo,
            neutral,
            from_obj,
            from_wrl,
        }
    })
}

/// Whether `target`'s FAT in `model` drives a transform (the jaw).
fn turns_a_transform(model: &FaceModel, target: FatTarget) -> bool {
    model
        .fats
        .iter()
        .any(|f| f.target == target && !f.transforms.is_empty())
}

#[test]
fn demo_targets_compose_back_to_the_demos_own_deformation_at_and_between_the_shown_values() {
    let d = composed_demo();
    let tolerance = 3.0 * fat_compose::DEFAULT_EPSILON * size(&d.demo);
    let original = Player::new(&d.demo);
    let (obj, wrl) = (
        Player::new(&d.from_obj.model),
        Player::new(&d.from_wrl.model),
    );
    let mut checked = 0;
    let mut chord = 0.0f32;
    for &t in &TARGETS {
        let borders = borders_of(&d.demo, t);
        for composed in [&d.from_obj.model, &d.from_wrl.model] {
            assert_eq!(
                borders_of(composed, t),
                borders,
                "{}: the composed table's borders are the shown values and 0",
                target_name(t)
            );
        }
        let check = |played: &Player<'_>, v: f32, what: &str| {
            let s = state_at(t, v);
            let worst = max_difference(played, &s, &original, &s);
            assert!(
                worst <= tolerance,
                "{} at {v} from {what}: composed face {worst} from the demo's (tolerance {tolerance})",
                target_name(t)
            );
        };
        for &v in &borders {
            check(&obj, v, "OBJ targets");
            check(&wrl, v, "face model file targets");
            checked += 2;
        }
        for v in between(&borders) {
            check(&wrl, v, "face model file targets");
            checked += 1;
            if turns_a_transform(&d.demo, t) {
                // An OBJ has no transforms: the jaw's turn became vertex
                // motion, a chord of the arc between the shown values.
                let s = state_at(t, v);
                chord = chord.max(max_difference(&obj, &s, &original, &s));
            } else {
                check(&obj, v, "OBJ targets");
                checked += 1;
            }
        }
    }
    assert!(checked >= 4 * TARGETS.len(), "{checked} values checked");
    assert!(turns_a_transform(&d.from_wrl.model, FatTarget::LowLevel(3)));
    assert!(!turns_a_transform(
        &d.from_obj.model,
        FatTarget::LowLevel(3)
    ));
    println!(
        "{checked} values of {} targets within {tolerance} model units; from OBJ, the jaw's chord between borders is off by {chord} ({:.2e} of the face's size)",
        TARGETS.len(),
        chord / size(&d.demo)
    );
}

#[test]
fn only_moved_vertices_are_stored() {
    let d = composed_demo();
    let (neutral, composed) = (&d.neutral, &d.from_obj);
    let eps = fat_compose::DEFAULT_EPSILON * size(&d.demo);
    for fat in &composed.model.fats {
        let stored: usize = fat.meshes.iter().map(|t| t.vertices.len()).sum();
        let all: usize = neutral.meshes.iter().map(|m| m.positions.len()).sum();
        assert!(
            stored > 0 && stored < all,
            "{:?}: {stored} of {all}",
            fat.target
        );
        // Every stored vertex moves by more than epsilon at some border.
        for t in &fat.meshes {
            let n = t.vertices.len();
            for (e, _) in t.vertices.iter().enumerate() {
                let most = (0..t.borders.len())
                    .map(|k| t.displacements[k * n + e].length())
                    .fold(0.0f32, f32::max);
                assert!(most > eps, "{:?}: a stored vertex moves {most}", fat.target);
            }
        }
    }
    // The eyelid target moves fewer vertices than the jaw.
    let count = |t| {
        composed
            .report
            .iter()
            .find(|r| r.target == t)
            .unwrap()
            .moved_vertices
    };
    assert!(count(FatTarget::LowLevel(19)) < count(FatTarget::LowLevel(3)));
}

#[test]
fn the_composed_face_validates_and_round_trips_through_the_face_model_file() {
    let d = composed_demo();
    for composed in [&d.from_obj, &d.from_wrl] {
        composed.model.validate().unwrap();
        assert_eq!(composed.model.fats.len(), TARGETS.len());
        let text = fat::format::write(&composed.model).unwrap();
        let back = fat::format::read(&text, "composed.wrl").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, composed.model);
    }
}

#[test]
fn several_files_for_one_fap_make_a_piecewise_linear_table() {
    let demo = facekit_demo::face();
    let neutral = without_fats(&demo);
    let jaw = FatTarget::LowLevel(3);
    let values = [300.0f32, 1000.0];
    let original = Player::new(&demo);
    let targets: Vec<Target> = values
        .iter()
        .map(|&v| {
            target(
                &format!("open_jaw@{v}.obj"),
                &obj_at(&original, &state_at(jaw, v)),
            )
        })
        .collect();
    let composed = compose(&neutral, &targets, &Options::default()).unwrap();
    let played = Player::new(&composed.model);
    let table = &composed.model.fats[0].meshes[0];
    assert_eq!(table.borders, [0.0, 300.0, 1000.0]);
    let tol = 3.0 * fat_compose::DEFAULT_EPSILON * size(&demo);
    // Exact at each shown value.
    for v in values {
        let s = state_at(jaw, v);
        let d = max_difference(&played, &s, &original, &s);
        assert!(d <= tol, "at {v}: {d}");
    }
    // Between them, the table goes from one shape to the next: at 650 the
    // skin is halfway between the two files' skins.
    let mid = played.at(&state_at(jaw, 650.0));
    let a = original.at(&state_at(jaw, 300.0));
    let b = original.at(&state_at(jaw, 1000.0));
    let skin = composed
        .model
        .meshes
        .iter()
        .position(|m| m.name == "Skin")
        .unwrap_or(0);
    let (pm, pa, pb) = (
        mid.world_positions(skin),
        a.world_positions(skin),
        b.world_positions(skin),
    );
    let worst = pm
        .iter()
        .zip(pa.iter().zip(&pb))
        .map(|(m, (a, b))| (*m - (*a + *b) * 0.5).length())
        .fold(0.0f32, f32::max);
    assert!(worst <= tol, "halfway: {worst}");
    // And the two files' order on the command line does not matter.
    let reversed: Vec<Target> = targets.into_iter().rev().collect();
    assert_eq!(
        compose(&neutral, &reversed, &Options::default())
            .unwrap()
            .model,
        composed.model
    );
}

#[test]
fn a_composed_target_replaces_the_neutrals_table_and_keeps_the_others() {
    let demo = facekit_demo::face();
    let jaw = FatTarget::LowLevel(3);
    let original = Player::new(&demo);
    let targets = vec![target(
        "open_jaw@512.obj",
        &obj_at(&original, &state_at(jaw, 512.0)),
    )];
    let composed = compose(&demo, &targets, &Options::default()).unwrap();
    let played = Player::new(&composed.model);
    assert_eq!(composed.report[0].replaced, 1);
    assert_eq!(composed.model.fats.len(), demo.fats.len());
    assert_eq!(
        composed
            .model
            .fats
            .iter()
            .filter(|f| f.target == jaw)
            .count(),
        1
    );
    let s = state_at(jaw, 512.0);
    let tol = 3.0 * fat_compose::DEFAULT_EPSILON * size(&demo);
    assert!(max_difference(&played, &s, &original, &s) <= tol);
    // The other FATs are untouched: a smile plays as before.
    let smile = state_at(FatTarget::LowLevel(12), 300.0);
    assert_eq!(max_difference(&played, &smile, &original, &smile), 0.0);
}

#[test]
fn an_obj_neutral_and_obj_targets_compose_and_play_the_targets_shapes() {
    let demo = facekit_demo::face();
    let player = Player::new(&demo);
    let rest = obj_at(&player, &FapState::default());
    let neutral = fat_compose::read_shape(rest.as_bytes(), "neutral.obj")
        .unwrap()
        .model;
    let jaw = FatTarget::LowLevel(3);
    let t = target("open_jaw@400.obj", &obj_at(&player, &state_at(jaw, 400.0)));
    let shown = t.shape.model.clone();
    let composed = compose(&neutral, &[t], &Options::default()).unwrap_or_else(|e| panic!("{e}"));
    let played = Player::new(&composed.model).at(&state_at(jaw, 400.0));
    let tol = 3.0 * fat_compose::DEFAULT_EPSILON * size(&demo);
    let mut worst = 0.0f32;
    for (m, mesh) in shown.meshes.iter().enumerate() {
        for (p, q) in played.world_positions(m).iter().zip(&mesh.positions) {
            worst = worst.max((*p - *q).length());
        }
    }
    assert!(worst <= tol, "{worst}");
}
