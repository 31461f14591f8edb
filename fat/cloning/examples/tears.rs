//! Finds tears in cloned motion: for each pair of the cloning grid's faces
//! (CANDIDE-3, the demo face, MorphFaces with suggested feature points)
//! and each of the grid's poses, the skin edges whose displacement
//! gradient (`measure::discontinuity`) is largest, and where they are.
//! The source's own pose on the source is printed first for comparison.
//! Each line also gives the creases (`measure::creases`: how much the
//! displacement gradient changes across an edge), where a coarse source's
//! linear interpolation bends on a fine target.
//!
//! `FACEKIT_CORPUS=/work/shared/corpus cargo run --release -p fat-cloning --example tears`
//! (`TOP=n` prints the n worst edges of each pose; `PAIR=c-d` only one
//! pair: c CANDIDE-3, d demo, m MorphFaces; `SMOOTH=0` without
//! `CloneOptions::smooth_coarse_source`.)

use fat::{FaceModel, FatTarget, FeaturePoint, FeaturePointBinding};
use fat_cloning::{CloneOptions, Layer, clone_face_with, measure, mesh_layers};

const POSES: [(FatTarget, &str); 6] = [
    (FatTarget::Expression(1), "joy"),
    (FatTarget::Expression(6), "surprise"),
    (FatTarget::Expression(3), "anger"),
    (FatTarget::Viseme(10), "aa"),
    (FatTarget::Viseme(13), "O"),
    (FatTarget::Viseme(2), "FF"),
];

fn recipe(pose: FatTarget) -> &'static [(usize, f32)] {
    match pose {
        FatTarget::Expression(n) => facekit_demo::EXPRESSION_FAPS[usize::from(n) - 1],
        FatTarget::Viseme(n) => facekit_demo::VISEME_FAPS[usize::from(n) - 1],
        FatTarget::LowLevel(_) => &[],
    }
}

fn report(label: &str, model: &FaceModel, top: usize) {
    let layers = mesh_layers(model);
    let skin = |m: usize| layers[m] == Layer::Skin;
    let es0 = model.fapu().map_or(1.0, |f| f.es0);
    for (pose, name) in POSES {
        let d = measure::pose_displacements(model, pose, recipe(pose));
        let largest = d
            .iter()
            .flatten()
            .map(|x| x.length())
            .fold(0.0f32, f32::max);
        let r = measure::discontinuity(model, &d, &skin);
        let c = measure::creases(model, &d, &skin);
        println!(
            "{label:24} {name:9} worst gradient {:7.3}  p99.9 {:6.3}  edges over 1: {:5} of {:6}  crease p99 {:.3} p99.9 {:.3} worst {:.3}  largest motion {:.3} ES0",
            r.worst,
            r.p999,
            r.over_one,
            r.edges,
            c.p99,
            c.p999,
            c.worst,
            largest / es0
        );
        for e in r.top.iter().take(top) {
            let mesh = &model.meshes[e.mesh];
            let (a, b) = e.edge;
            println!(
                "    {:>10} {a:5}-{b:<5} gradient {:7.3} at {:?} d {:?} / {:?}",
                mesh.name,
                e.gradient,
                mesh.positions[a as usize],
                d[e.mesh][a as usize],
                d[e.mesh][b as usize],
            );
        }
        for e in c.top.iter().take(top) {
            let mesh = &model.meshes[e.mesh];
            let (a, b) = e.edge;
            println!(
                "    {:>10} {a:5}-{b:<5} crease   {:7.3} at {:?}",
                mesh.name, e.crease, mesh.positions[a as usize],
            );
        }
    }
}

/// How the smoothing changed the motion of the feature points bound to
/// vertices, per pose: the largest change (ES0) and where, and the mouth's
/// opening (2.2 over 2.3) with and without.
fn feature_points(smoothed: &FaceModel, raw: &FaceModel) {
    let es0 = smoothed.fapu().map_or(1.0, |f| f.es0);
    let at = |d: &[Vec<glam::Vec3>], fp: FeaturePoint| match smoothed.fdp.points.get(&fp) {
        Some(FeaturePointBinding::Vertex { mesh, vertex }) => {
            d.get(*mesh).and_then(|m| m.get(*vertex as usize)).copied()
        }
        _ => None,
    };
    for (pose, name) in POSES {
        let a = measure::pose_displacements(smoothed, pose, recipe(pose));
        let b = measure::pose_displacements(raw, pose, recipe(pose));
        let mut worst = (0.0f32, 0.0f32, None);
        for &fp in smoothed.fdp.points.keys() {
            if let (Some(x), Some(y)) = (at(&a, fp), at(&b, fp)) {
                let change = (x - y).length() / es0;
                if change > worst.0 {
                    worst = (change, y.length() / es0, Some(fp));
                }
            }
        }
        let open = |d: &[Vec<glam::Vec3>]| match (
            at(d, FeaturePoint::new(2, 2)),
            at(d, FeaturePoint::new(2, 3)),
        ) {
            (Some(u), Some(l)) => (u.y - l.y) / es0,
            _ => 0.0,
        };
        println!(
            "    {name:9} smoothing moved the feature points by {:.4} ES0 at most (at {:?}, whose motion is {:.4}); the mouth opens {:.4} ES0 (unsmoothed {:.4})",
            worst.0,
            worst.2,
            worst.1,
            open(&a),
            open(&b)
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::env::var("FACEKIT_CORPUS").map_err(|_| "set FACEKIT_CORPUS")?;
    let root = std::path::Path::new(&root);
    let top: usize = std::env::var("TOP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let only = std::env::var("PAIR").ok();
    let options = CloneOptions {
        smooth_coarse_source: std::env::var("SMOOTH").map_or(true, |s| s != "0"),
        ..CloneOptions::default()
    };
    let path = root.join("faces/candide3/candide3-v3.1.6.wfm");
    let candide = fat::import::candide3::import(&std::fs::read(&path)?, "candide3-v3.1.6.wfm")?;
    let dir = root.join("faces/wildmagic-morphfaces");
    let mut files = Vec::new();
    for entry in std::fs::read_dir(&dir)? {
        let p = entry?.path();
        if p.extension().is_some_and(|e| e == "txt") {
            files.push((p.display().to_string(), std::fs::read(&p)?));
        }
    }
    files.sort();
    let refs: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (n.as_str(), &b[..])).collect();
    let mut morph = fat::import::morphfaces::import(&refs)?.model;
    morph.fdp = fat_cloning::suggest_fdp(&morph)?.fdp;
    let demo = facekit_demo::face();
    let faces = [
        ("c", "CANDIDE-3", &candide),
        ("d", "demo", &demo),
        ("m", "MorphFaces", &morph),
    ];
    for (sk, sn, s) in faces {
        for (tk, tn, t) in faces {
            let key = format!("{sk}-{tk}");
            if only.as_ref().is_some_and(|o| *o != key) {
                continue;
            }
            if sk == tk {
                report(&format!("{sn} (own)"), s, top);
                continue;
            }
            let cloned = clone_face_with(s, t, &options)?;
            report(&format!("{sn} -> {tn}"), &cloned.model, top);
            if options.smooth_coarse_source {
                let raw = CloneOptions {
                    smooth_coarse_source: false,
                    ..options
                };
                let raw = clone_face_with(s, t, &raw)?;
                feature_points(&cloned.model, &raw.model);
            }
        }
    }
    Ok(())
}
