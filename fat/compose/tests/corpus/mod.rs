//! Neutral faces and target sets from the corpus: CANDIDE-3 (54 FAP units)
//! and the Wild Magic MorphFaces morph targets, each deformed by its own
//! FATs, written as one OBJ per target and composed back.

use facekit_test_support::corpus;
use fat::{FaceModel, FatTarget};
use fat_compose::{Options, Target, compose, names};

use crate::support::{
    Player, borders_of, max_difference, obj_at, size, state_at, target, without_fats,
};

/// Writes every FAT of `face` as OBJ targets (at its table's non-zero
/// borders, or at the naming convention's default value when the borders
/// are too close to 0 to show a motion), composes them onto its neutral and
/// checks the composed face against the original at the shown values,
/// halfway to them and on the other side of 0. Returns how many targets.
fn compose_back(face: &FaceModel, label: &str) -> usize {
    let neutral = without_fats(face);
    let original = Player::new(face);
    let targets_of_face: std::collections::BTreeSet<FatTarget> =
        face.fats.iter().map(|f| f.target).collect();
    let mut files: Vec<Target> = Vec::new();
    let mut shown: Vec<(FatTarget, Vec<f32>)> = Vec::new();
    for &t in &targets_of_face {
        let borders: Vec<f32> = borders_of(face, t)
            .into_iter()
            .filter(|&b| b != 0.0)
            .collect();
        // CANDIDE-3's units are tables of one FAPU count: show them at a
        // value whose motion is visible.
        let values = if borders.iter().all(|b| b.abs() < 10.0) {
            vec![names::default_value(t)]
        } else {
            borders
        };
        for &v in &values {
            let file = format!("{label}/{}@{v}.obj", names::target_name(t));
            files.push(target(&file, &obj_at(&original, &state_at(t, v))));
        }
        shown.push((t, values));
    }
    let composed = compose(&neutral, &files, &Options::default()).unwrap_or_else(|e| panic!("{e}"));
    composed.model.validate().unwrap();
    let played = Player::new(&composed.model);
    let tol = 3.0 * fat_compose::DEFAULT_EPSILON * size(face);
    let mut worst = 0.0f32;
    for (t, values) in &shown {
        let info = fat::fap::info(match t {
            FatTarget::LowLevel(n) => *n,
            _ => 1,
        });
        let two_sided =
            matches!(t, FatTarget::LowLevel(_)) && info.is_some_and(|i| i.is_bidirectional());
        for &v in values {
            let mut probes = vec![v, v / 2.0];
            if two_sided && values.len() == 1 {
                probes.push(-v);
            }
            for p in probes {
                let s = state_at(*t, p);
                let d = max_difference(&played, &s, &original, &s);
                worst = worst.max(d);
                assert!(
                    d <= tol,
                    "{label}: {} at {p}: {d} from the original (tolerance {tol})",
                    names::target_name(*t)
                );
            }
        }
    }
    println!(
        "{label}: {} targets from {} files composed back; worst vertex {worst} ({:.2e} of the face's size)",
        shown.len(),
        files.len(),
        worst / size(face)
    );
    shown.len()
}

#[test]
fn corpus_candide3_fap_units_compose_back_from_obj_targets() {
    let Some(root) = corpus::root("corpus_candide3_fap_units_compose_back_from_obj_targets") else {
        return;
    };
    let file = "faces/candide3/candide3-v3.1.6.wfm";
    let face = fat::import::candide3::import(&corpus::read(&root, file), file)
        .unwrap_or_else(|e| panic!("{e}"));
    let n = compose_back(&face, "candide3");
    assert!(n >= 40, "{n} CANDIDE-3 targets");
}

#[test]
fn corpus_morphfaces_targets_compose_back_from_obj_targets() {
    let Some(root) = corpus::root("corpus_morphfaces_targets_compose_back_from_obj_targets") else {
        return;
    };
    let files = corpus::named_files(&root, "faces/wildmagic-morphfaces", ".txt");
    let given: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let set = fat::import::morphfaces::import(&given).unwrap_or_else(|e| panic!("{e}"));
    let n = compose_back(&set.model, "morphfaces");
    assert!(n >= 5, "{n} MorphFaces targets");
}
