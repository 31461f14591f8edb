//! Named morph targets (`GlbOptions::named_targets`): after the FAT targets
//! on every mesh, held at weight 0 by an animation, and a GLB without FAT
//! targets has no weights channel.

use facekit_demo as demo;
use facekit_gltf::{GlbOptions, Images, NamedMeshTarget, NamedTarget};
use facekit_test_support::node::GltfChecks;
use glam::Vec3;
use gltf::json::{self, validation::Checked::Valid};
use player::Engine;

mod common;
use common::demo_animation;

fn root_of(bytes: &[u8]) -> json::Root {
    let glb = gltf::Glb::from_slice(bytes).expect("GLB");
    json::Root::from_slice(&glb.json).expect("glTF JSON")
}

#[test]
fn named_targets_follow_the_fat_targets_at_weight_zero_in_the_animation() {
    let face = demo::face();
    let engine = Engine::new(&face).expect("engine");
    let anim = demo_animation();
    let frames = anim.recording.len();
    let lift = NamedTarget {
        name: "lift".into(),
        meshes: vec![NamedMeshTarget {
            mesh: 0,
            vertices: vec![0, 1],
            displacements: vec![Vec3::Y * 0.01, Vec3::Y * 0.02],
        }],
    };
    let options = GlbOptions {
        fat_targets: true,
        named_targets: vec![lift],
    };
    let plain = facekit_gltf::write_glb(&face, &engine, Some(&anim)).expect("GLB");
    let glb =
        facekit_gltf::write_glb_with_options(&face, &engine, Some(&anim), &Images::new(), &options)
            .expect("GLB");
    let meshes_with_vertices = face
        .meshes
        .iter()
        .filter(|m| !m.positions.is_empty())
        .count();
    assert_eq!(
        glb.summary.morph_targets,
        plain.summary.morph_targets + meshes_with_vertices
    );
    let root = root_of(&glb.bytes);
    let anim_json = &root.animations[0];
    let mut channels = 0;
    for ch in &anim_json.channels {
        if ch.target.path != Valid(json::animation::Property::MorphTargetWeights) {
            continue;
        }
        channels += 1;
        let mesh = &root.meshes[root.nodes[ch.target.node.value()]
            .mesh
            .expect("mesh")
            .value()];
        let targets = mesh.primitives[0].targets.as_ref().expect("targets").len();
        let names = mesh.extras.as_ref().expect("extras").get();
        assert!(names.ends_with("\"lift\"]}"), "{names}");
        let output = &root.accessors[anim_json.samplers[ch.sampler.value()].output.value()];
        assert_eq!(output.count.0 as usize, frames * targets);
    }
    assert!(channels > 0);

    let no_fat = GlbOptions {
        fat_targets: false,
        named_targets: options.named_targets.clone(),
    };
    let bare =
        facekit_gltf::write_glb_with_options(&face, &engine, Some(&anim), &Images::new(), &no_fat)
            .expect("GLB");
    assert_eq!(bare.summary.morph_targets, meshes_with_vertices);
    let root = root_of(&bare.bytes);
    assert!(
        root.animations
            .iter()
            .flat_map(|a| &a.channels)
            .all(|c| c.target.path != Valid(json::animation::Property::MorphTargetWeights))
    );

    if let Some(checks) = GltfChecks::find("named_targets_follow_the_fat_targets") {
        let dir = std::env::temp_dir().join(format!("facekit-gltf-named-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch");
        for (name, g) in [("with-fat", &glb), ("bare", &bare)] {
            let file = dir.join(format!("{name}.glb"));
            std::fs::write(&file, &g.bytes).expect("write");
            let (_, three) = checks.assert_valid_glb(&file);
            assert_eq!(three["morphTargets"], g.summary.morph_targets, "{three}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
