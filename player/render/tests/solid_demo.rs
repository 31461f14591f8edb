//! The demo face's solid meshes hide nothing: culling their back faces (as
//! the web player, facekit-render and every glTF viewer do for a solid mesh)
//! leaves every pixel of every pose the demo reaches as it was with both
//! sides drawn.

use facekit_render::{Camera, Image, RenderOptions, Renderer, Textures};
use player::{Engine, FapState, RecordLimits, Timeline};

fn options() -> RenderOptions {
    RenderOptions {
        width: 160,
        height: 160,
        supersampling: 1,
        margin: 0.12,
        ..Default::default()
    }
}

/// The demo sequence's frames (every `step`th) and head turns at the ends
/// of the demo page's drag range with the jaw shut and wide open.
fn poses(step: usize) -> Vec<FapState> {
    let mut timeline = Timeline::new(Box::new(facekit_demo::sequence()), 25, 1).unwrap();
    let recording = timeline
        .record(&RecordLimits::default(), &mut |_| {})
        .unwrap();
    let mut states: Vec<FapState> = recording
        .samples()
        .iter()
        .step_by(step)
        .map(|s| s.state.clone())
        .collect();
    for yaw in [-60000.0, 0.0, 60000.0] {
        for pitch in [-40000.0, 0.0, 40000.0] {
            for jaw in [0.0, 600.0] {
                let mut s = FapState::default();
                s.set_fap(49, yaw).unwrap();
                s.set_fap(48, pitch).unwrap();
                s.set_fap(3, jaw).unwrap();
                states.push(s);
            }
        }
    }
    states
}

fn renders(model: &fat::FaceModel, states: &[FapState]) -> Vec<Image> {
    let engine = Engine::new(model).unwrap();
    let renderer = Renderer::new(model, &Textures::new());
    let camera = Camera::framing(&engine.new_output(), &options());
    let mut out = engine.new_output();
    states
        .iter()
        .map(|s| {
            engine.evaluate(s, &mut out);
            renderer.render(&out, &camera, &options())
        })
        .collect()
}

fn differing(a: &[Image], b: &[Image]) -> usize {
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            a.rgb
                .chunks_exact(3)
                .zip(b.rgb.chunks_exact(3))
                .filter(|(p, q)| p != q)
                .count()
        })
        .sum()
}

/// The demo face with every mesh drawn from both sides.
fn two_sided() -> fat::FaceModel {
    let mut face = facekit_demo::face();
    for m in &mut face.meshes {
        m.solid = false;
    }
    face
}

#[test]
fn the_demo_faces_solid_meshes_hide_nothing() {
    let face = facekit_demo::face();
    let solid: Vec<&str> = face
        .meshes
        .iter()
        .filter(|m| m.solid)
        .map(|m| m.name.as_str())
        .collect();
    // The eyes (3 meshes each), teeth, tongue, mouth cavity and ears.
    assert_eq!(solid.len(), 6 + 2 + 1 + 3 + 2, "{solid:?}");
    let states = poses(2);
    let culled = renders(&face, &states);
    let both = renders(&two_sided(), &states);
    assert_eq!(
        differing(&culled, &both),
        0,
        "culling {solid:?} changed pixels"
    );
}

/// The poses reach what culling would hide: the skin's back shows inside
/// the opened mouth, so the check above can fail.
#[test]
fn the_skin_is_seen_from_behind_in_the_open_mouth() {
    let states = poses(2);
    let both = two_sided();
    let mut skin = both.clone();
    let i = skin.meshes.iter().position(|m| m.name == "Skin").unwrap();
    skin.meshes[i].solid = true;
    let d = differing(&renders(&skin, &states), &renders(&both, &states));
    assert!(d > 100, "culling the skin changes {d} pixels");
}
