//! What facekit-gltf's test binaries share.

use facekit_demo as demo;
use facekit_gltf::Animation;
use player::{Step, Timeline};

/// The demo sequence played on its own clock, baked as the animation "demo".
pub fn demo_animation() -> Animation {
    let mut timeline = Timeline::at_source_rate(demo::sequence()).expect("timeline");
    let mut anim = Animation {
        name: "demo".into(),
        ..Default::default()
    };
    while let Step::Frame(f) = timeline.step().expect("step") {
        anim.recording.push_frame(f).expect("frames in time order");
    }
    anim
}
