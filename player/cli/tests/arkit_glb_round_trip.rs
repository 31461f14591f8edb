//! The round trip ARKit -> FAPs -> ARKit names in the GLB: the corpus's
//! Live Link Face take played through fap-tracking into FAPs, written back
//! as ARKit weights by `facekit convert-stream`, and those weights driving
//! the ARKit-named morph targets that `facekit convert M out.glb --morphs
//! arkit` bakes. A rig fed the round-tripped weights must show what the
//! same rig fed the take's own weights shows: the shapes that move the
//! face most in each frame come back, and the whole displacement field
//! stays close.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use fap_codec::text::{FapFileWriter, FapHeader};
use fap_tracking::arkit::{ARKIT_BLENDSHAPES, index_of};
use fap_tracking::blendshapes::{BlendshapeCsvReader, CsvFlavour};
use fap_tracking::read::{Sample, TrackReader};
use fap_tracking::{FapSource, Plugin, Pull, TrackingPlugin};
use serde_json::Value;

const TAKE: &str = "tracking/livelinkface/alex_rom_3_rows1631-1780.csv";

/// How far a round-tripped weight of one of a frame's strongest shapes may
/// be from the take's. Measured (this test prints it): at worst 0.0048 on
/// the demo face, 0.0051 on CANDIDE-3 (mouthLowerDownRight both), over
/// about 430 strong shapes each.
const WEIGHT_TOLERANCE: f32 = 0.02;

/// How far the round trip's displacement field may be from the take's, as
/// a share of the take's (the root of summed squared vertex differences
/// over the root of summed squared take displacements), in frames where
/// the face moves. Measured (printed below): median 0.013 and worst 0.053
/// on the demo face, median 0.034 and worst 0.096 on CANDIDE-3. Where
/// unmap's least squares trades one shape for a neighbour moving the same
/// vertices, the field stays close while the weights differ.
const FIELD_TOLERANCE: f64 = 0.2;

fn facekit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("facekit runs")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "facekit failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("arkit-glb-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read_take(path: &Path) -> Vec<Sample> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let name = path.display().to_string();
    let mut r = BlendshapeCsvReader::new(file, &name, CsvFlavour::LiveLinkFace, 30.0).unwrap();
    std::iter::from_fn(|| r.next_sample().unwrap()).collect()
}

/// The take through the fap-tracking plugin (its reader and mapping; the
/// filter off so that the frames are the take's own), into a .fap file at
/// the take's 30 frames a second.
fn take_through_fap_tracking(take: &Path, out: &Path) -> usize {
    let config = serde_json::json!({
        "format": "livelinkface",
        "path": take,
        "filter": {"enabled": false},
    });
    let mut source = TrackingPlugin::new(&config.to_string()).unwrap();
    let mut frames = Vec::new();
    loop {
        match source.pull().unwrap() {
            Pull::Frame(f) => frames.push(f),
            Pull::End => break,
            Pull::Pending => panic!("a file source is never pending"),
        }
    }
    let header = FapHeader::new("alex_rom_3", 30.0, frames.len() as u64);
    let mut w = FapFileWriter::new(std::fs::File::create(out).unwrap(), &header).unwrap();
    for (k, mut f) in frames.iter().cloned().enumerate() {
        // The take's frames are 33.3 ms apart; the file numbers them at 30 fps.
        f.time_us = (k as f64 * 1e6 / 30.0).round() as i64;
        w.write_frame(&f).unwrap();
    }
    w.finish().unwrap();
    frames.len()
}

/// One morph target of a GLB primitive: its vertices and their deltas.
struct Target {
    vertices: Vec<u32>,
    deltas: Vec<[f32; 3]>,
}

/// The ARKit index of each morph target of every primitive, and the
/// targets' POSITION deltas, read from the GLB's JSON and binary chunks
/// (the writer's sparse accessors, or dense ones).
fn glb_targets(path: &Path) -> Vec<Vec<(usize, Target)>> {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[0..4], b"glTF");
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let json: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len + 8;
    let bin = &bytes[bin_at..bin_at + u32_at(20 + json_len)];
    let view = |i: &Value| -> &[u8] {
        let v = &json["bufferViews"][i.as_u64().unwrap() as usize];
        let off = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        &bin[off..off + v["byteLength"].as_u64().unwrap() as usize]
    };
    let f32s = |b: &[u8]| -> Vec<f32> {
        b.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let mut out = Vec::new();
    for mesh in json["meshes"].as_array().unwrap() {
        let names: Vec<&str> = mesh["extras"]["targetNames"]
            .as_array()
            .map(|a| a.iter().map(|n| n.as_str().unwrap()).collect())
            .unwrap_or_default();
        for prim in mesh["primitives"].as_array().unwrap() {
            let Some(targets) = prim["targets"].as_array() else {
                continue;
            };
            assert_eq!(names.len(), targets.len(), "every target is named");
            let mut prim_targets = Vec::new();
            for (t, name) in targets.iter().zip(&names) {
                let arkit = index_of(name).unwrap_or_else(|| {
                    panic!("{name}: not an ARKit name in an --morphs arkit GLB")
                });
                let acc = &json["accessors"][t["POSITION"].as_u64().unwrap() as usize];
                let mut vertices = Vec::new();
                let mut deltas = Vec::new();
                if let Some(sp) = acc.get("sparse") {
                    let n = sp["count"].as_u64().unwrap() as usize;
                    let idx = view(&sp["indices"]["bufferView"]);
                    let off = sp["indices"]["byteOffset"].as_u64().unwrap_or(0) as usize;
                    for k in 0..n {
                        vertices.push(match sp["indices"]["componentType"].as_u64().unwrap() {
                            5125 => u32::from_le_bytes(
                                idx[off + 4 * k..off + 4 * k + 4].try_into().unwrap(),
                            ),
                            5123 => u32::from(u16::from_le_bytes(
                                idx[off + 2 * k..off + 2 * k + 2].try_into().unwrap(),
                            )),
                            5121 => u32::from(idx[off + k]),
                            c => panic!("index component type {c}"),
                        });
                    }
                    let off = sp["values"]["byteOffset"].as_u64().unwrap_or(0) as usize;
                    let v = f32s(&view(&sp["values"]["bufferView"])[off..off + 12 * n]);
                    deltas = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                    assert!(acc.get("bufferView").is_none(), "sparse over zeros");
                } else {
                    let off = acc["byteOffset"].as_u64().unwrap_or(0) as usize;
                    let n = acc["count"].as_u64().unwrap() as usize;
                    let v = f32s(&view(&acc["bufferView"])[off..off + 12 * n]);
                    for (k, c) in v.chunks_exact(3).enumerate() {
                        if c != [0.0, 0.0, 0.0] {
                            vertices.push(k as u32);
                            deltas.push([c[0], c[1], c[2]]);
                        }
                    }
                }
                prim_targets.push((arkit, Target { vertices, deltas }));
            }
            out.push(prim_targets);
        }
    }
    out
}

/// The shapes that a frame's weights drive. The eyeLook* shapes are left
/// out: the take carries eye angles too, and its FAPs 23-26 come from
/// those (a rig turns its eye bones by the angles the CSV carries back),
/// so the round trip gives the gaze back as angles, not as these shapes.
fn driven(i: usize) -> bool {
    !ARKIT_BLENDSHAPES[i].starts_with("eyeLook")
}

/// The displacement of every moved vertex of every primitive at `weights`.
fn field(targets: &[Vec<(usize, Target)>], weights: &[f32]) -> Vec<BTreeMap<u32, [f64; 3]>> {
    targets
        .iter()
        .map(|prim| {
            let mut d: BTreeMap<u32, [f64; 3]> = BTreeMap::new();
            for (i, t) in prim.iter().filter(|(i, _)| driven(*i)) {
                let w = f64::from(weights[*i]);
                if w == 0.0 {
                    continue;
                }
                for (v, delta) in t.vertices.iter().zip(&t.deltas) {
                    let e = d.entry(*v).or_default();
                    for c in 0..3 {
                        e[c] += w * f64::from(delta[c]);
                    }
                }
            }
            d
        })
        .collect()
}

/// The root of the summed squared differences of two fields, and of the
/// first one's own squares.
fn field_error(a: &[BTreeMap<u32, [f64; 3]>], b: &[BTreeMap<u32, [f64; 3]>]) -> (f64, f64) {
    let (mut diff, mut norm) = (0.0, 0.0);
    for (pa, pb) in a.iter().zip(b) {
        for (v, x) in pa {
            let y = pb.get(v).copied().unwrap_or_default();
            norm += x.iter().map(|c| c * c).sum::<f64>();
            diff += (0..3).map(|c| (x[c] - y[c]).powi(2)).sum::<f64>();
        }
        for (v, y) in pb {
            if !pa.contains_key(v) {
                diff += y.iter().map(|c| c * c).sum::<f64>();
            }
        }
    }
    (diff.sqrt(), norm.sqrt())
}

/// Each shape's size in the GLB: the root of its summed squared deltas.
fn sizes(targets: &[Vec<(usize, Target)>]) -> [f64; 52] {
    let mut s = [0.0f64; 52];
    for prim in targets {
        for (i, t) in prim {
            s[*i] += t
                .deltas
                .iter()
                .map(|d| d.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>())
                .sum::<f64>();
        }
    }
    s.map(f64::sqrt)
}

fn round_trip_on(model: &str, label: &str, take: &Path, dir: &Path) {
    let glb = dir.join(format!("{label}-arkit.glb"));
    ok(&facekit(&[
        "convert",
        model,
        glb.to_str().unwrap(),
        "--morphs",
        "arkit",
    ]));
    let targets = glb_targets(&glb);
    let named: std::collections::BTreeSet<usize> =
        targets.iter().flatten().map(|(i, _)| *i).collect();
    assert_eq!(
        named.len(),
        52,
        "{label}: the GLB names all 52 ARKit shapes"
    );

    let fap = dir.join("take.fap");
    let back = dir.join("back.csv");
    assert_eq!(take_through_fap_tracking(take, &fap), 150);
    ok(&facekit(&[
        "convert-stream",
        fap.to_str().unwrap(),
        back.to_str().unwrap(),
    ]));
    let original = read_take(take);
    let returned = read_take(&back);
    assert_eq!((original.len(), returned.len()), (150, 150));

    let size = sizes(&targets);
    let mut strong = 0;
    let mut worst_weight = (0.0f32, "", 0);
    let mut errors = Vec::new();
    for (k, (a, b)) in original.iter().zip(&returned).enumerate() {
        // A shape's part in the frame: its weight times its size in the GLB.
        let part = |w: &[f32], i: usize| f64::from(w[i]) * size[i];
        let mut order: Vec<usize> = (0..52).filter(|&i| driven(i) && size[i] > 0.0).collect();
        order.sort_by(|&i, &j| part(&a.values, j).total_cmp(&part(&a.values, i)));
        let mut back_order = order.clone();
        back_order.sort_by(|&i, &j| part(&b.values, j).total_cmp(&part(&b.values, i)));
        // The frame's three strongest shapes (weight above 0.2) come back
        // among the round trip's five strongest, with their weights.
        for &i in order.iter().take(3).filter(|&&i| a.values[i] > 0.2) {
            assert!(
                back_order[..5].contains(&i),
                "{label} frame {k}: {} ({} -> {}) is not among the round trip's strongest {:?}",
                ARKIT_BLENDSHAPES[i],
                a.values[i],
                b.values[i],
                back_order[..5]
                    .iter()
                    .map(|&j| ARKIT_BLENDSHAPES[j])
                    .collect::<Vec<_>>()
            );
            let err = (a.values[i] - b.values[i]).abs();
            if err > worst_weight.0 {
                worst_weight = (err, ARKIT_BLENDSHAPES[i], k);
            }
            strong += 1;
        }
        let (diff, norm) = field_error(&field(&targets, &a.values), &field(&targets, &b.values));
        // Frames where the face barely moves (a share is meaningless there):
        // less than a fifth of the jaw opening fully.
        if norm > 0.2 * size[index_of("jawOpen").unwrap()] {
            errors.push((diff / norm, k));
        }
    }
    errors.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (worst_field, worst_frame) = *errors.last().unwrap();
    eprintln!(
        "{label}: {strong} strong shapes, worst weight error {:.4} ({} in frame {}); field error over {} moving frames: median {:.3}, worst {:.3} (frame {worst_frame})",
        worst_weight.0,
        worst_weight.1,
        worst_weight.2,
        errors.len(),
        errors[errors.len() / 2].0,
        worst_field
    );
    assert!(strong >= 150, "{label}: {strong} strong shapes checked");
    assert!(
        errors.len() >= 100,
        "{label}: only {} frames move the face",
        errors.len()
    );
    assert!(
        worst_weight.0 <= WEIGHT_TOLERANCE,
        "{label}: {} in frame {} is off by {}",
        worst_weight.1,
        worst_weight.2,
        worst_weight.0
    );
    assert!(
        worst_field <= FIELD_TOLERANCE,
        "{label}: frame {worst_frame}'s displacement field is off by {worst_field:.3} of itself"
    );
}

#[test]
fn corpus_the_take_round_trips_into_the_glb_arkit_shapes() {
    let Some(root) =
        facekit_test_support::corpus::root("corpus_the_take_round_trips_into_the_glb_arkit_shapes")
    else {
        return;
    };
    let take = root.join(TAKE);
    let dir = scratch("round-trip");
    round_trip_on("demo", "demo", &take, &dir);
    let candide = root.join("faces/candide3/candide3-v3.1.6.wfm");
    round_trip_on(candide.to_str().unwrap(), "candide3", &take, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}
