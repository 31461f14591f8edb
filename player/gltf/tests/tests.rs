//! facekit-gltf's integration tests. GLB export: the baked animation
//! reproduces the engine, the Khronos glTF-Validator accepts the files,
//! three.js GLTFLoader loads them (the Node scripts in `tests/js`, run
//! through `facekit-test-support`).

use facekit_demo as demo;
use facekit_gltf::{Animation, write_glb};
use facekit_test_support::node::GltfChecks;
use fat::{
    FaceAnimationTable, FaceModel, FatTarget, Mesh, MeshTable, Transform, TransformRole,
    TransformTable,
};
use glam::{Mat4, Quat, Vec2, Vec3};
use gltf::json::{self, validation::Checked::Valid};
use player::{Engine, FapState};

mod common;
use common::demo_animation;

/// A GLB read back with nothing but the glTF JSON types and the bytes.
struct Parsed {
    root: json::Root,
    bin: Vec<u8>,
}

fn parse(bytes: &[u8]) -> Parsed {
    let glb = gltf::binary::Glb::from_slice(bytes).expect("a GLB");
    let root: json::Root = serde_json::from_slice(&glb.json).expect("glTF JSON");
    Parsed {
        root,
        bin: glb.bin.expect("a BIN chunk").into_owned(),
    }
}

impl Parsed {
    fn floats_of_view(&self, view: usize, offset: usize, n: usize) -> Vec<f32> {
        let v = &self.root.buffer_views[view];
        let start = v.byte_offset.map_or(0, |o| o.0 as usize) + offset;
        assert!(v.byte_stride.is_none(), "tightly packed views");
        self.bin[start..start + 4 * n]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    /// An accessor's floats, dense or sparse.
    fn floats(&self, index: usize) -> Vec<f32> {
        let a = &self.root.accessors[index];
        let width = match a.type_ {
            Valid(json::accessor::Type::Scalar) => 1,
            Valid(json::accessor::Type::Vec2) => 2,
            Valid(json::accessor::Type::Vec3) => 3,
            Valid(json::accessor::Type::Vec4) => 4,
            ref t => panic!("unexpected accessor type {t:?}"),
        };
        let n = a.count.0 as usize * width;
        let mut out = match a.buffer_view {
            Some(v) => self.floats_of_view(v.value(), a.byte_offset.map_or(0, |o| o.0 as usize), n),
            None => vec![0.0; n],
        };
        if let Some(s) = &a.sparse {
            let count = s.count.0 as usize;
            let iv = &self.root.buffer_views[s.indices.buffer_view.value()];
            let istart =
                iv.byte_offset.map_or(0, |o| o.0 as usize) + s.indices.byte_offset.0 as usize;
            let values = self.floats_of_view(
                s.values.buffer_view.value(),
                s.values.byte_offset.0 as usize,
                count * width,
            );
            for k in 0..count {
                let b = &self.bin[istart + 4 * k..istart + 4 * k + 4];
                let i = u32::from_le_bytes(b.try_into().unwrap()) as usize;
                out[i * width..(i + 1) * width]
                    .copy_from_slice(&values[k * width..(k + 1) * width]);
            }
        }
        out
    }

    /// Every node's world matrix at animation sample `k` (or the rest pose).
    fn world(&self, k: Option<usize>) -> Vec<Mat4> {
        let nodes = &self.root.nodes;
        let mut local: Vec<(Vec3, Quat, Vec3)> = nodes
            .iter()
            .map(|n| {
                (
                    n.translation.map_or(Vec3::ZERO, Vec3::from_array),
                    n.rotation
                        .as_ref()
                        .map_or(Quat::IDENTITY, |r| Quat::from_array(r.0)),
                    n.scale.map_or(Vec3::ONE, Vec3::from_array),
                )
            })
            .collect();
        if let (Some(k), Some(anim)) = (k, self.root.animations.first()) {
            for ch in &anim.channels {
                let out = self.floats(anim.samplers[ch.sampler.value()].output.value());
                let node = ch.target.node.value();
                match ch.target.path {
                    Valid(json::animation::Property::Translation) => {
                        local[node].0 = Vec3::from_slice(&out[3 * k..3 * k + 3])
                    }
                    Valid(json::animation::Property::Rotation) => {
                        local[node].1 = Quat::from_slice(&out[4 * k..4 * k + 4])
                    }
                    Valid(json::animation::Property::Scale) => {
                        local[node].2 = Vec3::from_slice(&out[3 * k..3 * k + 3])
                    }
                    _ => {}
                }
            }
        }
        let mut parent = vec![None; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            for c in n.children.iter().flatten() {
                parent[c.value()] = Some(i);
            }
        }
        fn world_of(i: usize, parent: &[Option<usize>], local: &[(Vec3, Quat, Vec3)]) -> Mat4 {
            let (t, r, s) = local[i];
            let m = Mat4::from_scale_rotation_translation(s, r, t);
            parent[i].map_or(m, |p| world_of(p, parent, local) * m)
        }
        (0..nodes.len())
            .map(|i| world_of(i, &parent, &local))
            .collect()
    }

    /// The morph weights of mesh node `node` at sample `k`.
    fn weights(&self, node: usize, k: usize, targets: usize) -> Vec<f32> {
        let anim = self.root.animations.first().expect("an animation");
        let ch = anim
            .channels
            .iter()
            .find(|c| {
                c.target.node.value() == node
                    && c.target.path == Valid(json::animation::Property::MorphTargetWeights)
            })
            .expect("a weights channel");
        let out = self.floats(anim.samplers[ch.sampler.value()].output.value());
        out[k * targets..(k + 1) * targets].to_vec()
    }

    /// Mesh `mesh`'s positions morphed by `weights`, in world coordinates.
    fn morphed(&self, node: usize, weights: &[f32], world: Mat4) -> Vec<Vec3> {
        let mesh = &self.root.meshes[self.root.nodes[node].mesh.expect("a mesh node").value()];
        let prim = &mesh.primitives[0];
        let pos = self.floats(prim.attributes[&Valid(json::mesh::Semantic::Positions)].value());
        let mut p: Vec<Vec3> = pos.chunks_exact(3).map(Vec3::from_slice).collect();
        for (t, w) in prim.targets.iter().flatten().zip(weights) {
            if *w == 0.0 {
                continue;
            }
            let d = self.floats(t.positions.expect("position deltas").value());
            for (q, d) in p.iter_mut().zip(d.chunks_exact(3)) {
                *q += Vec3::from_slice(d) * *w;
            }
        }
        p.into_iter().map(|q| world.transform_point3(q)).collect()
    }

    /// Mesh `mesh`'s normals morphed by `weights`, in world coordinates and
    /// unit length (as a renderer normalises them).
    fn morphed_normals(&self, node: usize, weights: &[f32], world: Mat4) -> Vec<Vec3> {
        let mesh = &self.root.meshes[self.root.nodes[node].mesh.expect("a mesh node").value()];
        let prim = &mesh.primitives[0];
        let nor = self.floats(prim.attributes[&Valid(json::mesh::Semantic::Normals)].value());
        let mut n: Vec<Vec3> = nor.chunks_exact(3).map(Vec3::from_slice).collect();
        for (t, w) in prim.targets.iter().flatten().zip(weights) {
            if *w == 0.0 {
                continue;
            }
            let d = self.floats(t.normals.expect("normal deltas").value());
            for (q, d) in n.iter_mut().zip(d.chunks_exact(3)) {
                *q += Vec3::from_slice(d) * *w;
            }
        }
        let m = world.inverse().transpose();
        n.into_iter()
            .map(|q| m.transform_vector3(q).normalize_or_zero())
            .collect()
    }
}

fn size_of(face: &player::DeformedFace) -> f32 {
    let (lo, hi) = facekit_render::bounding_box(face);
    (hi - lo).length()
}

/// How far a GLB is from the engine over some samples.
struct Errors {
    /// Largest vertex distance, relative to the model's size.
    position: f32,
    /// Largest and mean angle between a vertex normal and the engine's, in
    /// degrees.
    normal_max_deg: f32,
    normal_mean_deg: f32,
    /// The share of vertex normals more than 5 degrees off.
    normals_over_5_deg: f64,
}

/// Compares the GLB's morphed and animated meshes with the engine at the
/// given samples.
fn errors(model: &FaceModel, anim: &Animation, samples: &[usize]) -> Errors {
    let engine = Engine::new(model).expect("engine");
    let glb = write_glb(model, &engine, Some(anim)).expect("GLB");
    let parsed = parse(&glb.bytes);
    let size = size_of(&engine.new_output());
    let mut out = engine.new_output();
    let mut worst = 0.0f32;
    let (mut worst_angle, mut angle_sum, mut angles) = (0.0f32, 0.0f64, 0usize);
    let mut over_5 = 0usize;
    for &k in samples {
        engine.evaluate(&anim.recording.samples()[k].state, &mut out);
        let world = parsed.world(Some(k));
        for (m, _) in model.meshes.iter().enumerate() {
            let node = parsed
                .root
                .nodes
                .iter()
                .position(|n| n.mesh.map(|i| i.value()) == Some(m))
                .expect("a node for every mesh");
            let targets = parsed.root.meshes[m].primitives[0]
                .targets
                .as_ref()
                .map_or(0, Vec::len);
            let weights = if targets > 0 {
                parsed.weights(node, k, targets)
            } else {
                Vec::new()
            };
            let got = parsed.morphed(node, &weights, world[node]);
            let want = out.world_positions(m);
            assert_eq!(got.len(), want.len(), "mesh {m}: vertex count");
            for (g, w) in got.iter().zip(&want) {
                worst = worst.max((*g - *w).length() / size);
            }
            let got = parsed.morphed_normals(node, &weights, world[node]);
            let want = out.world_normals(m);
            for (g, w) in got.iter().zip(&want) {
                let angle = g.dot(*w).clamp(-1.0, 1.0).acos().to_degrees();
                worst_angle = worst_angle.max(angle);
                over_5 += usize::from(angle > 5.0);
                angle_sum += f64::from(angle);
                angles += 1;
            }
        }
    }
    Errors {
        position: worst,
        normal_max_deg: worst_angle,
        normal_mean_deg: (angle_sum / angles.max(1) as f64) as f32,
        normals_over_5_deg: over_5 as f64 / angles.max(1) as f64,
    }
}

fn max_relative_error(model: &FaceModel, anim: &Animation, samples: &[usize]) -> f32 {
    errors(model, anim, samples).position
}

#[test]
fn the_baked_demo_animation_equals_the_engine_at_every_sample() {
    let model = demo::face();
    let anim = demo_animation();
    assert_eq!(anim.recording.len(), 150);
    let samples: Vec<usize> = (0..anim.recording.len()).collect();
    let e = errors(&model, &anim, &samples);
    let err = e.position;
    eprintln!(
        "demo GLB against the engine: largest error {err:e} of the model's size; normals {:.3} deg at most, {:.4} deg on average, {:.4}% over 5 deg",
        e.normal_max_deg,
        e.normal_mean_deg,
        e.normals_over_5_deg * 100.0
    );
    assert!(err < 1e-4, "largest error {err} of the model's size");
    // Normals are first-order where several tables act (the mouth with the
    // jaw, a viseme and an expression): far off only at a few folds.
    assert!(
        e.normal_mean_deg < 1.0,
        "mean normal error {}",
        e.normal_mean_deg
    );
    assert!(e.normals_over_5_deg < 0.01, "{}", e.normals_over_5_deg);
}

#[test]
fn at_a_border_of_a_table_acting_alone_the_glb_normals_are_the_engines() {
    let model = demo::face();
    let mut anim = Animation {
        name: "borders".into(),
        ..Default::default()
    };
    let mut jaw = FapState::default();
    jaw.set_fap(3, 800.0).unwrap();
    let mut brow = FapState::default();
    brow.set_fap(31, 1000.0).unwrap();
    let mut aa = FapState::default();
    aa.visemes[10] = 1.0;
    for (i, s) in [FapState::default(), jaw, brow, aa].into_iter().enumerate() {
        anim.recording.push(i as f32, s).unwrap();
    }
    let e = errors(&model, &anim, &[0, 1, 2, 3]);
    eprintln!(
        "demo GLB at table borders: normals {:.5} deg at most",
        e.normal_max_deg
    );
    assert!(e.position < 1e-5, "{}", e.position);
    assert!(e.normal_max_deg < 0.05, "{} deg", e.normal_max_deg);
}

/// A mesh whose tables have several intervals on both sides of 0, driven
/// past its outermost borders, with a viseme and an expression at once
/// (the engine halves both), a rotating and translating transform chain
/// and a parentless mesh.
fn multi_interval_model() -> FaceModel {
    let mut positions = Vec::new();
    let mut tex_coords = Vec::new();
    for y in 0..6 {
        for x in 0..6 {
            positions.push(Vec3::new(x as f32 * 0.2, y as f32 * 0.2, 0.0));
            tex_coords.push(Vec2::new(x as f32 / 5.0, y as f32 / 5.0));
        }
    }
    let mut triangles = Vec::new();
    for y in 0..5u32 {
        for x in 0..5u32 {
            let i = y * 6 + x;
            triangles.push([i, i + 1, i + 7]);
            triangles.push([i, i + 7, i + 6]);
        }
    }
    let mesh = |name: &str, parent| Mesh {
        name: name.into(),
        positions: positions.clone(),
        tex_coords: tex_coords.clone(),
        triangles: triangles.clone(),
        parent,
        ..Default::default()
    };
    let table = |mesh: usize, borders: Vec<f32>, scale: f32| {
        let vertices: Vec<u32> = (0..36).step_by(2).collect();
        let mut displacements = Vec::new();
        for b in &borders {
            for &v in &vertices {
                let s = (b * scale).sin() * 0.1 + b * 1e-4;
                displacements.push(if *b == 0.0 {
                    Vec3::ZERO
                } else {
                    Vec3::new(s, -s * 0.5, s * (v as f32 * 0.01))
                });
            }
        }
        MeshTable {
            mesh,
            borders,
            vertices,
            displacements,
        }
    };
    FaceModel {
        name: "intervals".into(),
        meshes: vec![mesh("a", Some(1)), mesh("b", None)],
        transforms: vec![
            Transform {
                name: "Head".into(),
                role: TransformRole::Head,
                center: Vec3::new(0.5, 0.0, 0.0),
                ..Default::default()
            },
            Transform {
                name: "Jaw".into(),
                role: TransformRole::Jaw,
                parent: Some(0),
                center: Vec3::new(0.5, 0.5, 0.0),
                ..Default::default()
            },
        ],
        fats: vec![
            FaceAnimationTable {
                target: FatTarget::LowLevel(3),
                meshes: vec![table(0, vec![0.0, 100.0, 300.0, 700.0], 0.01)],
                transforms: vec![TransformTable {
                    transform: 1,
                    borders: vec![0.0, 500.0, 1000.0],
                    rotations: vec![
                        [1.0, 0.0, 0.0, 0.0],
                        [1.0, 0.0, 0.0, 0.2],
                        [1.0, 0.0, 0.0, 0.3],
                    ],
                    translations: vec![
                        Vec3::ZERO,
                        Vec3::new(0.0, -0.1, 0.0),
                        Vec3::new(0.0, -0.12, 0.05),
                    ],
                    scales: vec![],
                }],
            },
            FaceAnimationTable {
                target: FatTarget::LowLevel(31),
                meshes: vec![
                    table(0, vec![-400.0, -150.0, 0.0, 200.0, 600.0], 0.007),
                    table(1, vec![-50.0, 0.0], 0.02),
                ],
                transforms: vec![],
            },
            FaceAnimationTable {
                target: FatTarget::Viseme(4),
                meshes: vec![table(0, vec![0.0, 30.0, 63.0], 0.05)],
                transforms: vec![],
            },
            FaceAnimationTable {
                target: FatTarget::Expression(2),
                meshes: vec![table(1, vec![0.0, 63.0], 0.03)],
                transforms: vec![],
            },
        ],
        ..Default::default()
    }
}

#[test]
fn piecewise_tables_bake_exactly_inside_and_beyond_their_borders() {
    let model = multi_interval_model();
    let mut anim = Animation {
        name: "sweep".into(),
        ..Default::default()
    };
    for k in 0..60 {
        let t = k as f32 / 59.0;
        let mut s = FapState::default();
        s.set_fap(3, -200.0 + 1400.0 * t).unwrap();
        s.set_fap(31, 900.0 - 1800.0 * t).unwrap();
        s.set_fap(48, 30_000.0 * (t * 6.0).sin()).unwrap();
        s.visemes[4] = t;
        s.expressions[2] = if k % 3 == 0 { 0.0 } else { 1.0 - t };
        anim.recording.push(k as f32 / 25.0, s).unwrap();
    }
    let err = max_relative_error(&model, &anim, &(0..60).collect::<Vec<_>>());
    eprintln!("piecewise GLB against the engine: largest error {err:e} of the model's size");
    assert!(err < 1e-5, "largest error {err} of the model's size");
}

#[test]
fn morph_targets_are_named_per_interval() {
    let model = multi_interval_model();
    let engine = Engine::new(&model).expect("engine");
    let glb = write_glb(&model, &engine, None).expect("GLB");
    let parsed = parse(&glb.bytes);
    let extras = parsed.root.meshes[0].extras.as_ref().expect("extras");
    let v: serde_json::Value = serde_json::from_str(extras.get()).expect("JSON");
    let names: Vec<&str> = v["targetNames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "open_jaw+0",
            "open_jaw+1",
            "open_jaw+2",
            "raise_l_i_eyebrow-1",
            "raise_l_i_eyebrow-0",
            "raise_l_i_eyebrow+0",
            "raise_l_i_eyebrow+1",
            "viseme_DD+0",
            "viseme_DD+1"
        ]
    );
    assert_eq!(glb.summary.morph_targets, 9 + 2);
    assert!(parsed.root.animations.is_empty());
}

#[test]
fn every_glb_passes_the_khronos_validator_and_loads_in_three_js() {
    let Some(checks) =
        GltfChecks::find("every_glb_passes_the_khronos_validator_and_loads_in_three_js")
    else {
        return;
    };
    let scratch = std::env::temp_dir().join(format!("facekit-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch dir");
    let demo_face = demo::face();
    let mut textured = multi_interval_model();
    textured.meshes[0].material.texture = Some("skin.png".into());
    let mut images = facekit_gltf::Images::new();
    let png = facekit_render::Image::filled(8, 8, [200, 120, 90])
        .to_png()
        .expect("PNG");
    images.insert("skin.png".into(), png);
    let cases: Vec<(&str, FaceModel, Option<Animation>)> = vec![
        ("demo-animated", demo_face.clone(), Some(demo_animation())),
        ("demo-static", demo_face, None),
        ("intervals", multi_interval_model(), None),
        ("textured", textured, None),
    ];
    for (name, model, anim) in cases {
        let engine = Engine::new(&model).expect("engine");
        let glb = facekit_gltf::write_glb_with_images(&model, &engine, anim.as_ref(), &images)
            .expect("GLB");
        if name == "textured" {
            let parsed = parse(&glb.bytes);
            assert_eq!(parsed.root.images.len(), 1, "the PNG is embedded");
            assert!(
                parsed.root.materials[0]
                    .pbr_metallic_roughness
                    .base_color_texture
                    .is_some()
            );
        }
        let file = scratch.join(format!("{name}.glb"));
        std::fs::write(&file, &glb.bytes).expect("write");
        let (_, three) = checks.assert_valid_glb(&file);
        assert_eq!(three["vertices"], glb.summary.vertices, "{name}: {three}");
        assert_eq!(
            three["morphTargets"], glb.summary.morph_targets,
            "{name}: {three}"
        );
        assert_eq!(
            three["namedMorphTargets"], glb.summary.morph_targets,
            "{name}: {three}"
        );
        assert_eq!(three["meshes"], glb.summary.meshes, "{name}: {three}");
        if anim.is_some() {
            assert_eq!(
                three["animations"][0]["tracks"], glb.summary.animation_channels,
                "{name}: {three}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

/// VRML's `solid` is glTF's single-sided material: a mesh that is not solid
/// is written `doubleSided` (glTF viewers cull back faces otherwise), a
/// solid one is not.
#[test]
fn meshes_that_are_not_solid_are_double_sided() {
    let model = demo::face();
    let engine = Engine::new(&model).expect("engine");
    let glb = write_glb(&model, &engine, None).expect("GLB");
    let parsed = parse(&glb.bytes);
    let mut sides = (0, 0);
    for mesh in &model.meshes {
        let gm = parsed
            .root
            .meshes
            .iter()
            .find(|m| m.name.as_deref() == Some(mesh.name.as_str()))
            .expect("a glTF mesh per mesh");
        let material = gm.primitives[0].material.expect("a material").value();
        assert_eq!(
            parsed.root.materials[material].double_sided, !mesh.solid,
            "{}",
            mesh.name
        );
        if mesh.solid {
            sides.0 += 1
        } else {
            sides.1 += 1
        }
    }
    assert!(
        sides.0 > 0 && sides.1 > 0,
        "both kinds in the demo face: {sides:?}"
    );
}
