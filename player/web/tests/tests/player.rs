//! The player the page drives, natively.

use facekit_web::{Player, WebError};
use player::{Engine, FapState, Step, Timeline};

#[test]
fn the_demo_sequence_plays_the_timelines_frames_at_their_times() {
    let mut p = Player::demo();
    assert_eq!(p.fps(), 25.0);
    assert!((p.duration_s() - 6.0).abs() < 1e-9);
    assert_eq!(p.frame_count(), 150);
    let mut timeline = Timeline::at_source_rate(facekit_demo::sequence()).unwrap();
    let mut k = 0;
    while let Step::Frame(f) = timeline.step().unwrap() {
        let t = f.time_us as f64 * 1e-6;
        assert_eq!(p.sequence_state(t), f.state, "frame {k}");
        assert_eq!(p.evaluate(t), k, "frame number at {t} s");
        k += 1;
    }
    assert_eq!(k, 150);
}

#[test]
fn between_frames_the_state_is_linear_and_the_ends_hold() {
    let p = Player::demo();
    let (a, b) = (p.sequence_state(1.0), p.sequence_state(1.04));
    let mid = FapState::lerp(&a, &b, 0.5);
    let got = p.sequence_state(1.02);
    for (x, y) in got.low.iter().zip(&mid.low) {
        assert!((x - y).abs() <= 1e-2 * y.abs().max(1.0), "{x} vs {y}");
    }
    assert_eq!(p.sequence_state(-1.0), p.sequence_state(0.0));
    assert_eq!(p.sequence_state(100.0), p.sequence_state(5.96));
}

#[test]
fn positions_are_the_engines_world_positions() {
    let model = facekit_demo::face();
    let engine = Engine::new(&model).unwrap();
    let mut p = Player::demo();
    p.evaluate(2.6);
    let mut face = engine.new_output();
    engine.evaluate(&p.state_at(2.6), &mut face);
    let flat: Vec<f32> = (0..model.meshes.len())
        .flat_map(|m| face.world_positions(m))
        .flat_map(|v| v.to_array())
        .collect();
    assert_eq!(p.positions(), &flat[..]);
    assert_eq!(p.normals().len(), flat.len());
    let n = p.vertex_count() as u32;
    assert!(p.indices().iter().all(|&i| i < n));
    let drawn: u32 = p.draws().iter().map(|d| d.index_count).sum();
    assert_eq!(drawn as usize, p.indices().len());
}

#[test]
fn pushed_faps_override_the_sequence_until_let_go() {
    let mut p = Player::demo();
    let seq = p.sequence_state(1.0).fap(3);
    p.set_fap(3, 777.0).unwrap();
    p.evaluate(1.0);
    assert_eq!(p.state().fap(3), 777.0);
    let open = p.positions().to_vec();
    p.clear_faps(3);
    p.evaluate(1.0);
    assert_eq!(p.state().fap(3), seq);
    assert_ne!(p.positions(), &open[..], "the jaw moved back");
    p.set_viseme(10, 1.0).unwrap();
    p.set_expression(1, 0.5).unwrap();
    p.evaluate(0.0);
    assert_eq!(p.viseme(), 10);
    assert!((p.state().expressions[1] - 32.0 / 63.0).abs() < 1e-6);
    p.clear_faps(0);
    p.evaluate(0.0);
    assert_eq!(p.state(), &p.sequence_state(0.0));
}

#[test]
fn values_out_of_range_are_refused() {
    let mut p = Player::demo();
    assert!(matches!(p.set_fap(1, 1.0), Err(WebError::Value(_))));
    assert!(matches!(p.set_fap(69, 1.0), Err(WebError::Value(_))));
    assert!(matches!(p.set_fap(3, f32::NAN), Err(WebError::Value(_))));
    assert!(matches!(p.set_viseme(15, 1.0), Err(WebError::Value(_))));
    assert!(matches!(p.set_viseme(3, 1.5), Err(WebError::Value(_))));
    assert!(matches!(p.set_expression(7, 1.0), Err(WebError::Value(_))));
}

fn mask(on: &[usize]) -> String {
    (1..=68)
        .map(|f| if on.contains(&f) { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn a_fap_file_plays_and_a_malformed_one_says_where() {
    let mut p = Player::demo();
    let m = mask(&[3]);
    let text = format!("2.1 test 25 3\n{m}\n0 0\n{m}\n1 300\n{m}\n2 600\n");
    p.load_fap(text.as_bytes(), "jaw.fap").unwrap();
    assert_eq!(p.frame_count(), 3);
    assert!((p.duration_s() - 0.12).abs() < 1e-9);
    assert_eq!(p.sequence_state(0.04).fap(3), 300.0);
    assert_eq!(p.sequence_state(0.06).fap(3), 450.0);
    let err = p
        .load_fap(
            format!("2.1 test 25 2\n{m}\n0 zero\n").as_bytes(),
            "bad.fap",
        )
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, WebError::Fap(_)));
    assert!(msg.contains("bad.fap:3:"), "{msg}");
    // The failed load left the previous sequence in place.
    assert_eq!(p.frame_count(), 3);
}

#[test]
fn a_face_file_loads_and_a_malformed_one_is_a_typed_error() {
    let text = fat::format::write(&facekit_demo::face()).unwrap();
    let p = Player::from_face_file(text.as_bytes(), "demo.wrl").unwrap();
    assert_eq!(p.vertex_count(), Player::demo().vertex_count());
    assert_eq!(p.frame_count(), 0);
    let err = Player::from_face_file(b"#VRML V2.0 utf8\nTransform { children [ }", "bad.wrl")
        .err()
        .expect("malformed");
    assert!(matches!(err, WebError::Face(_)), "{err}");
    assert!(err.to_string().contains("bad.wrl:2:"), "{err}");
}

#[test]
fn an_fba_stream_plays_the_frames_it_codes() {
    let frames: Vec<fat::FapFrame> = (0..150).map(facekit_demo::DemoSequence::frame).collect();
    let encoder = fap_codec::fba::Encoder::new(fap_codec::fba::EncoderConfig {
        fap_quant: 0,
        ..Default::default()
    })
    .unwrap();
    let bytes = encoder.encode(&frames).unwrap();
    let mut p = Player::demo();
    p.load_stream(&bytes, "demo.fba").unwrap();
    assert_eq!(p.frame_count(), 150);
    assert!((p.duration_s() - 6.0).abs() < 1e-6, "{}", p.duration_s());
    let demo = Player::demo();
    for t in [0.0, 1.0, 2.6, 5.96] {
        let (a, b) = (p.sequence_state(t), demo.sequence_state(t));
        for f in 3..=68 {
            // fap_quant 0 codes each FAP to one FAPU.
            assert!(
                (a.fap(f) - b.fap(f)).abs() <= 0.5 + 1e-3,
                "FAP {f} at {t}: {} vs {}",
                a.fap(f),
                b.fap(f)
            );
        }
    }
    let err = p
        .load_stream(&bytes[..bytes.len() / 2], "demo.fba")
        .unwrap_err();
    assert!(matches!(err, WebError::Fba(_)), "{err}");
}
