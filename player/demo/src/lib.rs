#![forbid(unsafe_code)]
#![warn(missing_docs)]
//! The built-in demo: a face model built by facekit's own code, and a
//! built-in FAP sequence to animate it with.
//!
//! [`face`] models a head procedurally: an ellipsoid skull shaped by smooth
//! bumps (brow ridge, nose, cheek bones, muzzle, lips, chin), split along a
//! mouth line so the lips can part, with eyeballs (sclera, iris, pupil) under
//! `LeftEye`/`RightEye` transforms that pivot about the eyeball centres,
//! eyelids that close over them, teeth, a tongue, a mouth cavity, ears and a
//! neck. Its FDP binds every feature point the FAPs and FAPU need to a vertex
//! (or, for 7.1 and 11.5, to a position), and it carries a Facial Animation
//! Table for every low-level FAP 3..=68, every viseme 1..=14 and every
//! expression 1..=6:
//!
//! * A low-level FAP moves the region around its feature point in the FAP's
//!   direction of positive motion (from [`fat::fap`]), by `value x FAPU` at
//!   the feature point, with a raised-cosine falloff. Lip FAPs move only their
//!   side of the mouth line. Where the motion is really a rotation (the jaw
//!   about its hinge, eyelids about the eyeball centre, the tongue's roll) the
//!   table samples the rotation at several interval borders, so the
//!   piecewise-linear FAT follows the arc.
//! * The eyeballs and the head are rotated by `TransformTable`s (FAPs 23-28
//!   on the eye transforms, 48-50 on `Head` about feature point 7.1); the jaw
//!   transform carries the lower teeth and the tongue for FAPs 3, 14, 15.
//!   The neck is no child of `Head`: mesh tables in the FATs of 48-50 bend
//!   it, its top ring (hidden in the head) taking all of the head's rotation
//!   and its cut end none, so the head never slides over a still neck.
//! * A viseme or expression table is the sum of the low-level tables at the
//!   FAP values listed in [`VISEME_FAPS`] and [`EXPRESSION_FAPS`], sampled at
//!   weights 0, 21, 42 and 63 so the jaw's arc carries over.
//!
//! [`sequence()`] is a [`FapSource`](fap_source::FapSource) of
//! [`SEQUENCE_SECONDS`] seconds at [`SEQUENCE_FPS`] (25) frames per second:
//! speech-like visemes, expressions fading in and out, blinks (one of them
//! slow, so a 16-frame contact sheet shows the eyes closed), gaze shifts and
//! head motion.
//!
//! ```
//! let face = facekit_demo::face();
//! assert!(face.fats.len() >= 66 + 14 + 6);
//! let mut seq = facekit_demo::sequence();
//! assert_eq!(seq.info().fps(), 25.0);
//! # use fap_source::FapSource;
//! ```

mod fats;
mod fdp;
mod geometry;
mod maths;
mod sequence;

use fat::{FaceAnimationTable, FaceModel, FatTarget, Mesh};

pub use sequence::DemoSequence;

use fats::{FatBuilder, composite};
use fdp::build_fdp;
use geometry::{build_head, parent_of, solid, transforms};

/// Length of the built-in sequence.
pub const SEQUENCE_SECONDS: f32 = 6.0;
/// Frame rate of the built-in sequence.
pub const SEQUENCE_FPS: u32 = 25;

/// The low-level FAP values (FAP number, value in FAPU counts) each viseme
/// 1..=14 is made of, at full weight (63). Index 0 is viseme 1 (`PP`).
#[rustfmt::skip]
pub const VISEME_FAPS: [&[(usize, f32)]; 14] = [
    // 1 PP (p, b, m): lips pressed together.
    &[(4, 40.0), (5, 100.0), (51, 30.0), (52, 90.0), (8, 30.0), (9, 30.0), (10, 80.0), (11, 80.0)],
    // 2 FF (f, v): lower lip tucked under the upper teeth.
    &[(3, 150.0), (5, 140.0), (10, 110.0), (11, 110.0), (16, -150.0), (52, 100.0), (4, -60.0), (51, -80.0)],
    // 3 TH: tongue tip between the teeth.
    &[(3, 200.0), (45, 350.0), (44, 80.0), (4, -40.0), (51, -40.0)],
    // 4 DD (t, d): tongue tip up at the teeth ridge.
    &[(3, 220.0), (44, 300.0), (5, -40.0), (52, -40.0), (6, 20.0), (7, 20.0)],
    // 5 kk (k, g): tongue body raised.
    &[(3, 280.0), (46, 250.0), (6, 30.0), (7, 30.0)],
    // 6 CH (tS, dZ, S): lips rounded and pushed forward.
    &[(3, 150.0), (16, 250.0), (17, 250.0), (6, -100.0), (7, -100.0), (53, -100.0), (54, -100.0),
      (4, -80.0), (51, -80.0), (5, -60.0), (52, -60.0)],
    // 7 SS (s, z): teeth nearly closed, lips spread.
    &[(3, 80.0), (6, 100.0), (7, 100.0), (53, 100.0), (54, 100.0), (4, -80.0), (51, -80.0),
      (5, -80.0), (52, -80.0)],
    // 8 nn (n, l): tongue tip up, jaw half open.
    &[(3, 200.0), (44, 250.0), (6, 40.0), (7, 40.0)],
    // 9 RR (r): lips slightly rounded.
    &[(3, 180.0), (16, 120.0), (17, 120.0), (6, -60.0), (7, -60.0), (53, -60.0), (54, -60.0)],
    // 10 aa (A:): jaw wide open.
    &[(3, 650.0), (4, -60.0), (51, -60.0), (6, 40.0), (7, 40.0), (53, 40.0), (54, 40.0),
      (5, -80.0), (52, -80.0)],
    // 11 E (e): jaw open, lips spread.
    &[(3, 380.0), (6, 120.0), (7, 120.0), (53, 120.0), (54, 120.0), (4, -60.0), (51, -60.0)],
    // 12 ih (I): jaw a little open, lips spread wide.
    &[(3, 230.0), (6, 180.0), (7, 180.0), (53, 180.0), (54, 180.0), (12, 40.0), (13, 40.0),
      (59, 40.0), (60, 40.0)],
    // 13 oh (Q): jaw open, lips rounded.
    &[(3, 500.0), (6, -160.0), (7, -160.0), (53, -160.0), (54, -160.0), (16, 120.0), (17, 120.0)],
    // 14 ou (U): lips rounded and protruded.
    &[(3, 250.0), (6, -260.0), (7, -260.0), (53, -260.0), (54, -260.0), (16, 300.0), (17, 300.0),
      (4, -60.0), (51, -60.0), (5, -60.0), (52, -60.0)],
];

/// The low-level FAP values each expression 1..=6 is made of at full
/// intensity (63), following the standard's descriptions. Index 0 is joy.
#[rustfmt::skip]
pub const EXPRESSION_FAPS: [&[(usize, f32)]; 6] = [
    // 1 joy: mouth corners pulled back and up, cheeks lifted, mouth open.
    &[(12, 250.0), (13, 250.0), (59, 250.0), (60, 250.0), (6, 150.0), (7, 150.0), (53, 150.0),
      (54, 150.0), (41, 250.0), (42, 250.0), (3, 150.0), (21, 150.0), (22, 150.0), (4, -60.0),
      (51, -60.0), (31, 40.0), (32, 40.0), (33, 40.0), (34, 40.0)],
    // 2 sadness: inner eyebrows bent upward, eyes slightly closed, corners down.
    &[(31, 250.0), (32, 250.0), (33, 60.0), (34, 60.0), (35, -100.0), (36, -100.0), (19, 250.0),
      (20, 250.0), (12, -180.0), (13, -180.0), (59, -180.0), (60, -180.0), (18, 120.0), (5, 60.0)],
    // 3 anger: inner eyebrows down and together, eyes wide, lips pressed.
    &[(31, -220.0), (32, -220.0), (33, -150.0), (34, -150.0), (35, -60.0), (36, -60.0),
      (37, 120.0), (38, 120.0), (19, -150.0), (20, -150.0), (21, 100.0), (22, 100.0), (4, 60.0),
      (5, 80.0), (51, 60.0), (52, 80.0), (6, -40.0), (7, -40.0), (61, 80.0), (62, 80.0)],
    // 4 fear: eyebrows raised and pulled together, eyes wide, mouth stretched.
    &[(31, 350.0), (32, 350.0), (33, 250.0), (34, 250.0), (35, 150.0), (36, 150.0), (37, 80.0),
      (38, 80.0), (19, -200.0), (20, -200.0), (6, 150.0), (7, 150.0), (53, 150.0), (54, 150.0),
      (12, -80.0), (13, -80.0), (3, 200.0)],
    // 5 disgust: upper lip raised and curled, more on the left; nose wrinkled.
    &[(4, -200.0), (51, -250.0), (8, -150.0), (55, -180.0), (9, -60.0), (56, -60.0), (63, 150.0),
      (61, 60.0), (62, 60.0), (31, -100.0), (32, -100.0), (21, 120.0), (22, 120.0), (12, -80.0),
      (13, -80.0)],
    // 6 surprise: eyebrows raised, upper eyelids wide open, jaw open.
    &[(31, 400.0), (32, 400.0), (33, 400.0), (34, 400.0), (35, 350.0), (36, 350.0), (19, -250.0),
      (20, -250.0), (3, 500.0), (6, -60.0), (7, -60.0)],
];

/// The built-in demo face: its meshes, transforms and FDP, and a FAT for
/// every low-level FAP, viseme and expression (see the crate documentation).
pub fn face() -> FaceModel {
    let head = build_head();
    let fdp = build_fdp(&head);
    let mut model = FaceModel {
        name: "facekit demo head".to_string(),
        meshes: head
            .parts
            .iter()
            .map(|p| Mesh {
                parent: parent_of(p.kind, &p.mesh.name),
                solid: solid(p.kind),
                ..p.mesh.clone()
            })
            .collect(),
        transforms: transforms(),
        fdp,
        ..FaceModel::default()
    };
    let fapu = model.fapu().expect("the demo FDP has every FAPU point");
    let fp = model
        .fdp
        .points
        .keys()
        .map(|&k| {
            (
                k,
                model
                    .feature_point_position(k)
                    .expect("bound")
                    .expect("valid"),
            )
        })
        .collect();
    let builder = FatBuilder {
        head: &head,
        fapu,
        fp,
    };
    let low: Vec<FaceAnimationTable> = (3..=68).map(|f| builder.low_level(f)).collect();
    let mut fats = low.clone();
    for (i, faps) in VISEME_FAPS.iter().enumerate() {
        fats.push(composite(FatTarget::Viseme(i as u8 + 1), faps, &low));
    }
    for (i, faps) in EXPRESSION_FAPS.iter().enumerate() {
        fats.push(composite(FatTarget::Expression(i as u8 + 1), faps, &low));
    }
    model.fats = fats;
    model
        .metadata
        .insert("generator".into(), "facekit_demo::face".into());
    model.metadata.insert(
        "licence".into(),
        "made by facekit's own code; same licence as facekit".into(),
    );
    model
}

/// The built-in sequence, from its first frame.
pub fn sequence() -> DemoSequence {
    DemoSequence {
        next: 0,
        frames: (SEQUENCE_SECONDS * SEQUENCE_FPS as f32).round() as u32,
    }
}
