//! `FbaFeed`: an FBA stream decoded as its bytes arrive gives the player
//! the sequence the whole stream gives, each frame decoded once.

use facekit_web::feed::FbaFeed;
use facekit_web::{Player, WebError};
use fap_codec::fba::{Encoder, EncoderConfig};

/// The demo's first 6 s as FBA, a group of frames a second.
fn stream() -> (Vec<u8>, usize) {
    let frames: Vec<fat::FapFrame> = (0..150).map(facekit_demo::DemoSequence::frame).collect();
    let config = EncoderConfig {
        intra_period: 25,
        ..EncoderConfig::default()
    };
    (
        Encoder::new(config).unwrap().encode(&frames).unwrap(),
        frames.len(),
    )
}

#[test]
fn a_stream_fed_in_pieces_plays_as_the_whole_stream_each_frame_decoded_once() {
    let (fba, n) = stream();
    let mut whole = Player::demo();
    whole.load_stream(&fba, "demo.fba").unwrap();
    assert_eq!(whole.frame_count(), n);
    for piece in [1, 7, 64, 1000] {
        let mut p = Player::demo();
        let mut feed = FbaFeed::default();
        let mut decoded = 0;
        let mut held = Vec::new();
        let chunks: Vec<&[u8]> = fba.chunks(piece).collect();
        for (i, c) in chunks.iter().enumerate() {
            decoded += feed.push(&mut p, c, i + 1 == chunks.len()).unwrap();
            held.push(p.frame_count());
        }
        assert_eq!(decoded, n, "pieces of {piece} bytes: frames decoded");
        // Frames came while the bytes did (a group, 25 frames, at a time),
        // never fewer than before.
        assert!(held.windows(2).all(|w| w[0] <= w[1]), "{held:?}");
        if chunks.len() > 10 {
            assert!(
                held[chunks.len() / 2] > 0 && held[chunks.len() / 2] < n,
                "{held:?}"
            );
        }
        assert_eq!(p.frame_count(), n);
        assert_eq!(p.duration_s(), whole.duration_s());
        assert_eq!(p.fps(), whole.fps());
        for k in 0..n {
            let t = k as f64 / 25.0;
            assert_eq!(p.sequence_state(t), whole.sequence_state(t), "frame {k}");
        }
    }
}

#[test]
fn a_fed_stream_replaces_the_sequence_and_a_cut_one_is_an_error_at_its_end() {
    let (fba, _) = stream();
    let mut p = Player::demo();
    let demo_frames = p.frame_count();
    let mut feed = FbaFeed::default();
    // The first bytes replace the demo sequence at once.
    assert_eq!(feed.push(&mut p, &fba[..10], false).unwrap(), 0);
    assert_ne!(p.frame_count(), demo_frames);
    assert_eq!(p.duration_s(), 0.0);
    // A stream cut inside a frame and ended there is truncated.
    let mut cut = FbaFeed::default();
    let err = cut
        .push(&mut p, &fba[..fba.len() / 2], true)
        .unwrap_err()
        .to_string();
    assert!(err.contains("truncated") || err.contains("end"), "{err}");
    // Not FBA at all.
    let err = FbaFeed::default()
        .push(&mut p, b"#VRML", true)
        .unwrap_err()
        .to_string();
    assert!(err.contains("00 00 01 BA"), "{err}");
}

#[test]
fn a_pushed_stream_ends_at_its_end_an_error_or_another_sequence() {
    let (fba, n) = stream();
    let half = fba.len() / 2;
    let mut p = Player::demo();
    // Bytes with no stream begun are refused, the sequence kept.
    let demo_frames = p.frame_count();
    let err = p.push_stream(&fba[..10], false, false).unwrap_err();
    assert!(matches!(err, WebError::NoStream), "{err}");
    assert_eq!(p.frame_count(), demo_frames);
    // Begun, then the rest: the whole stream.
    let mut decoded = p.push_stream(&fba[..half], true, false).unwrap();
    decoded += p.push_stream(&fba[half..], false, true).unwrap();
    assert_eq!((decoded, p.frame_count()), (n, n));
    // Ended: more bytes are refused.
    assert!(matches!(
        p.push_stream(&fba[..4], false, false),
        Err(WebError::NoStream)
    ));
    // Another sequence loaded mid-stream ends the stream.
    p.push_stream(&fba[..half], true, false).unwrap();
    p.load_demo_sequence().unwrap();
    assert!(matches!(
        p.push_stream(&fba[half..], false, true),
        Err(WebError::NoStream)
    ));
    assert_eq!(p.frame_count(), demo_frames);
    // A new begin replaces a stream under way.
    p.push_stream(&fba[..half], true, false).unwrap();
    let mut decoded = p.push_stream(&fba, true, false).unwrap();
    decoded += p.push_stream(&[], false, true).unwrap();
    assert_eq!((decoded, p.frame_count()), (n, n));
}

#[test]
fn a_malformed_fba_file_leaves_the_sequence_as_it_was() {
    let (fba, _) = stream();
    let mut p = Player::demo();
    let (frames, duration) = (p.frame_count(), p.duration_s());
    let state = p.sequence_state(1.3);
    assert!(p.load_fba(&fba[..fba.len() / 2]).is_err());
    assert_eq!((p.frame_count(), p.duration_s()), (frames, duration));
    assert_eq!(p.sequence_state(1.3), state);
}
