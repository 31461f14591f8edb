//! Long and hostile FAP streams through the command (issue 15): frames
//! stream from source to output (PNG folders, contact sheets and encoding
//! take any length; a GLB is bounded by --max-frames), and one rule for
//! pauses (`fap_codec::MAX_FRAME_GAP_US`, one hour) gives the same verdict
//! in play, encode and decode.

use super::*;

/// A .fap file at 25 fps with FAP 3 (open_jaw) in every frame, at the frame
/// numbers given.
fn fap_file(path: &Path, numbers: &[u64]) {
    let mask: Vec<&str> = (1..=68).map(|f| if f == 3 { "1" } else { "0" }).collect();
    let mask = mask.join(" ");
    let mut text = format!("2.1 long 25 {}\n", numbers.len());
    for (k, n) in numbers.iter().enumerate() {
        text += &format!("{mask}\n{n} {}\n", (k * 37) % 400);
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_jump_to_frame_one_billion_gets_one_verdict_in_play_and_encode() {
    let dir = scratch("jump");
    let fap = dir.join("jump.fap");
    fap_file(&fap, &[0, 1, 1_000_000_000]);
    let glb = dir.join("jump.glb");
    let frames = dir.join("frames");
    let sheet = dir.join("sheet.png");
    let fba = dir.join("jump.fba");
    for args in [
        vec!["play", "demo", "--source", &s(&fap), "--out", &s(&glb)],
        vec![
            "play",
            "demo",
            "--source",
            &s(&fap),
            "--out",
            &format!("{}/", s(&frames)),
            "--size",
            "16",
        ],
        vec![
            "play",
            "demo",
            "--source",
            &s(&fap),
            "--out",
            &s(&sheet),
            "--size",
            "16",
        ],
        vec!["encode", &s(&fap), &s(&fba)],
    ] {
        let o = facekit(&args);
        assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(&format!("{}:7:1:", s(&fap))), "{args:?}: {e}");
        assert!(e.contains("at most 3600 s apart"), "{args:?}: {e}");
    }
    for out in [&glb, &frames, &sheet, &fba] {
        assert!(!out.exists(), "{} was written", out.display());
    }
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    // An hour's pause exactly is taken by both.
    fap_file(&fap, &[0, 1, 90_001]);
    ok(&facekit(&["encode", &s(&fap), &s(&fba)]));
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &s(&sheet),
        "--size",
        "16",
    ]);
    ok(&o);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn decode_and_play_refuse_an_fba_stream_that_pauses_longer_than_an_hour() {
    use fap_codec::fba::{Encoder, EncoderConfig};
    let dir = scratch("fba-jump");
    // Intra frames at 0 and 50 min with time codes; the second's hours are
    // then set to 3 by hand (3:50:00, 230 minutes after the first).
    let frames: Vec<fat::FapFrame> = (0..2)
        .map(|i| {
            let mut f = fat::FapFrame::default();
            f.set(3, 100.0).unwrap();
            f.time_us = i * 3_000_000_000;
            f
        })
        .collect();
    let mut bytes = Encoder::new(EncoderConfig {
        intra_period: 1,
        ..EncoderConfig::default()
    })
    .unwrap()
    .encode(&frames)
    .unwrap();
    let second = bytes
        .windows(4)
        .enumerate()
        .filter(|(_, w)| *w == [0, 0, 1, 0xBB])
        .nth(1)
        .unwrap()
        .0;
    let hours_bit = (second + 4) * 8 + 18;
    for (k, bit) in [0u8, 0, 0, 1, 1].into_iter().enumerate() {
        let (byte, shift) = ((hours_bit + k) / 8, 7 - (hours_bit + k) % 8);
        bytes[byte] = (bytes[byte] & !(1 << shift)) | (bit << shift);
    }
    let fba = dir.join("jump.fba");
    std::fs::write(&fba, &bytes).unwrap();
    let fap = dir.join("jump.fap");
    let o = facekit(&["decode", &s(&fba), &s(&fap)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("at most 3600 s apart"),
        "{}",
        stderr(&o)
    );
    assert!(!fap.exists());
    let glb = dir.join("jump.glb");
    let o = facekit(&["play", "demo", "--source", &s(&fba), "--out", &s(&glb)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("at most 3600 s apart"),
        "{}",
        stderr(&o)
    );
    assert!(!glb.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_glb_animation_longer_than_max_frames_is_an_error_that_says_so() {
    let dir = scratch("max-frames");
    let fap = dir.join("long.fap");
    fap_file(&fap, &(0..200).collect::<Vec<_>>());
    let glb = dir.join("long.glb");
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &s(&glb),
        "--max-frames",
        "150",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("200 frames") && e.contains("--max-frames 150"),
        "{e}"
    );
    assert!(!glb.exists());
    // Within the bound it plays; --duration brings it within.
    ok(&facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &s(&glb),
        "--max-frames",
        "200",
    ]));
    ok(&facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &s(&glb),
        "--max-frames",
        "150",
        "--duration",
        "4",
    ]));
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &s(&glb),
        "--max-frames",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frames_and_sheets_stream_a_play_longer_than_a_batch() {
    let dir = scratch("stream-frames");
    let fap = dir.join("long.fap");
    // 150 frames: more than two render batches, and a pause inside.
    let numbers: Vec<u64> = (0..140).chain(200..210).collect();
    fap_file(&fap, &numbers);
    let frames = dir.join("frames");
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &format!("{}/", s(&frames)),
        "--size",
        "16",
    ]);
    ok(&o);
    // The header's 150 frames at 25 fps: 6 s, 150 output frames (the last
    // ten interpolate towards frame 200).
    assert!(
        stdout(&o).contains("wrote 150 PNG frames"),
        "{}",
        stdout(&o)
    );
    let mut names: Vec<String> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 150);
    assert_eq!(names[0], "frame-00000.png");
    assert_eq!(names[149], "frame-00149.png");
    // Frames in a batch and across batches differ as the jaw moves.
    let a = std::fs::read(frames.join("frame-00001.png")).unwrap();
    let b = std::fs::read(frames.join("frame-00100.png")).unwrap();
    assert_ne!(a, b);
    let sheet = dir.join("sheet.png");
    let o = facekit(&[
        "play",
        "demo",
        "--source",
        &s(&fap),
        "--out",
        &s(&sheet),
        "--size",
        "16",
        "--sheet-frames",
        "9",
    ]);
    ok(&o);
    assert!(
        stdout(&o).contains("contact sheet of 9 of 150 frames"),
        "{}",
        stdout(&o)
    );
    assert!(sheet.is_file());
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}
