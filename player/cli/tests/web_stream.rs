//! A stream from `facekit serve` decoded as it arrives in the web player,
//! and the face kept on the sound heard: `player/web/tests/browser/stream.mjs`
//! starts the server (this crate's binary) on a free loopback port, plays an
//! FBA stream with its WAV beside it into the demo page over a throttled
//! network (CDP) so that its records come one by one while the face plays,
//! and says text with Opus sound through the real espeak-ng plugin.

use facekit_test_support::web::web_dir;
use serde_json::Value;

/// Frames of the demo sequence in the stream (6 s at 25 fps).
const FRAMES: u32 = 150;

/// The face's time at a frame against the sound heard then, at most one
/// frame at 25 fps (40 ms; ITU-R BT.1359 finds sound 45 ms early or 125 ms
/// late detectable). The face's clock is the heard sound's
/// (`FaceStream.heardTime`: the Web Audio clock less the output latency)
/// read when the frame starts; the frame event comes after the frame's
/// evaluation and draw calls, so the sound heard at the event is later by
/// that work (on SwiftShader at 128 px under load, a few ms to tens).
const IN_SYNC_S: f64 = 0.040;

/// The face's time against the sound heard at the moment the frame's time
/// was taken from the clock (the frame event's `at`): the two clocks are
/// one, so they may differ only by how the audio output timestamp moved
/// between two readings, up to a render quantum (128 samples, 2.7 ms at
/// 48 kHz; measured 0.8-2.8 ms), so three quanta. A face 10 ms off fails
/// this (tried), as does a latency left out (`outputLatency`, 10-40 ms
/// on phones).
const SAME_CLOCK_S: f64 = 0.008;

#[test]
fn the_page_decodes_a_served_stream_once_as_it_arrives_and_keeps_the_face_on_the_heard_sound() {
    const TEST: &str =
        "the_page_decodes_a_served_stream_once_as_it_arrives_and_keeps_the_face_on_the_heard_sound";
    let Some(chromium) = facekit_test_support::web::browser(TEST) else {
        return;
    };
    facekit_test_support::build::plugin("fap-espeak-plugin", "fap-espeak");
    facekit_test_support::web::build_package();
    let dir = std::env::temp_dir().join(format!("facekit-web-stream-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let frames: Vec<fat::FapFrame> = (0..FRAMES).map(facekit_demo::DemoSequence::frame).collect();
    let fba = fap_codec::fba::Encoder::new(fap_codec::fba::EncoderConfig::default())
        .unwrap()
        .encode(&frames)
        .unwrap();
    std::fs::write(dir.join("demo.fba"), &fba).unwrap();
    write_wav(&dir.join("demo.wav"), f64::from(FRAMES) / 25.0);

    let r = facekit_test_support::web::run_script(
        "stream.mjs",
        &chromium,
        &[
            env!("CARGO_BIN_EXE_facekit").as_ref(),
            dir.as_os_str(),
            web_dir().as_os_str(),
            "/streams/demo.fba".as_ref(),
            "Hello there. How are you today? The weather is fine.".as_ref(),
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
    facekit_test_support::note(&format!("web stream: {r}"));
    assert_eq!(r["failure"], Value::Null, "{}", r["failure"]);
    assert_eq!(r["errors"], serde_json::json!([]), "page errors");
    let served: Vec<u8> = serde_json::from_value(r["servedFba"].clone())
        .unwrap_or_else(|e| panic!("the served FBA ({e}): {}", r["servedFba"]));
    check_decoded_once(&r["stream"], &served, &frames);
    check_sync(&r["sync"]);
}

/// `seconds` of a quiet 440 Hz tone, 8 kHz 16-bit mono: sound beside the
/// stream, whose records (16 KB a second, each second's before its
/// frames) spread the FBA records over the throttled download.
fn write_wav(path: &std::path::Path, seconds: f64) {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 8000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for i in 0..(seconds * 8000.0) as u32 {
        let t = f64::from(i) / 8000.0;
        w.write_sample((2000.0 * (t * 440.0 * std::f64::consts::TAU).sin()) as i16)
            .unwrap();
    }
    w.finalize().unwrap();
}

/// Every frame decoded exactly once, from records that came one by one
/// while the face played, and the page holds what the engine plays from
/// the whole stream (`fba`: the server's coding of it, `?format=fba`).
fn check_decoded_once(s: &Value, fba: &[u8], frames: &[fat::FapFrame]) {
    assert_eq!(s["failure"], Value::Null, "stream: {}", s["failure"]);
    assert_eq!(s["summary"]["frames"], FRAMES, "{}", s["summary"]);
    let stats = &s["stats"];
    // The bytes handed to the decoder are the stream's, once each, in one
    // call a record (and one for its end).
    assert_eq!(stats["streamBytes"].as_u64(), Some(fba.len() as u64), "{s}");
    assert_eq!(s["summary"]["fba_bytes"].as_u64(), Some(fba.len() as u64));
    let records = s["fbaRecords"].as_u64().unwrap();
    assert_eq!(stats["streamPushes"].as_u64(), Some(records), "{stats}");
    // Frames decoded: each of the bitstream's once (loading the stream so
    // far again at each record decodes far more). The server leaves out the
    // frames a linearly interpolating player shows exactly (`frames_sent`).
    let decoded = fap_codec::fba::decode(fba).unwrap();
    assert_eq!(
        s["summary"]["frames_sent"].as_u64(),
        Some(decoded.len() as u64),
        "{}",
        s["summary"]
    );
    assert_eq!(
        stats["streamFrames"].as_u64(),
        Some(decoded.len() as u64),
        "frames decoded by {records} pushes: {stats}"
    );
    // The records came in pieces while the face played: several chunk
    // events with growing frame counts, frames drawn before the end. Each
    // also counts the frames decoded so far: growing, at most one more than
    // the frames covered (the time covered counts the intervals between
    // frames: the first group's 25 frames cover 24; measured [0, 25, 50, 75,
    // 99, 124, 124, 149] against [0, 24, 49, 74, 99, 124, 124, 150]), all of
    // them by the end.
    let (chunks, decoded_so_far): (Vec<u64>, Vec<u64>) = s["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["name"] == "chunk")
        .map(|e| {
            let d = &e["detail"];
            (
                d["frames"].as_u64().unwrap(),
                d["decoded"].as_u64().unwrap(),
            )
        })
        .unzip();
    assert!(chunks.len() >= 3, "records: {chunks:?}");
    assert!(
        decoded_so_far.windows(2).all(|w| w[0] <= w[1])
            && decoded_so_far.iter().zip(&chunks).all(|(d, f)| *d <= f + 1)
            && decoded_so_far.last() == Some(&(decoded.len() as u64)),
        "frames decoded at each chunk {decoded_so_far:?} against frames covered {chunks:?}, {} decoded in all",
        decoded.len()
    );
    assert!(
        chunks.windows(2).all(|w| w[0] <= w[1]) && chunks[0] < *chunks.last().unwrap(),
        "frames held as the records came: {chunks:?}"
    );
    assert!(
        s["framesWhileArriving"].as_u64().unwrap() >= 2,
        "the face moved while the stream came: {s}"
    );
    // It played to the end of the stream.
    let duration = s["duration"].as_f64().unwrap();
    assert!((duration - f64::from(FRAMES) / 25.0).abs() < 1e-6, "{s}");
    assert_eq!(s["endTime"].as_f64(), Some(duration));
    // What the page holds at each frame is the whole stream's decoding (a
    // FAP a frame leaves out holds its value; a frame left out of the
    // bitstream is the line between the frames either side of it).
    let faps = s["faps"].as_array().unwrap();
    assert_eq!(faps.len(), frames.len());
    let mut held = Vec::with_capacity(decoded.len());
    let mut value = [0.0f32; 2];
    for d in &decoded {
        for (i, fap) in [3, 48].into_iter().enumerate() {
            if d.mask.contains(fap) {
                value[i] = d.values[fap - 1];
            }
        }
        held.push((d.time_us, value));
    }
    for (k, f) in faps.iter().enumerate() {
        let t = k as i64 * 40_000;
        let after = held.partition_point(|&(time, _)| time < t);
        let want = match held.get(after) {
            Some(&(time, v)) if time == t => v,
            Some(&(t1, v1)) if after > 0 => {
                let (t0, v0) = held[after - 1];
                let a = (t - t0) as f32 / (t1 - t0) as f32;
                [v0[0] + a * (v1[0] - v0[0]), v0[1] + a * (v1[1] - v0[1])]
            }
            _ => panic!("frame {k} at {t} us: not inside the decoded stream"),
        };
        for (i, fap) in [3, 48].into_iter().enumerate() {
            let page = f[i].as_f64().unwrap();
            assert!(
                (page - f64::from(want[i])).abs() < 1e-3,
                "frame {k}, FAP {fap}: page {page}, engine {}",
                want[i]
            );
        }
    }
}

/// The face's time at each frame the page drew while the Opus sound
/// played, against the sound heard then.
fn check_sync(o: &Value) {
    assert_eq!(o["failure"], Value::Null, "sync: {}", o["failure"]);
    assert_eq!(o["meta"]["audio"], "opus", "{}", o["meta"]);
    let sound_s =
        o["meta"]["samples"].as_f64().unwrap() / o["meta"]["sample_rate"].as_f64().unwrap();
    // While both play: the sound heard, the face short of its last frame's
    // end (where it holds while the sound's tail plays on).
    let duration = o["duration"].as_f64().unwrap();
    // (face, heard at the event, heard when the time was taken, the raw Web Audio clock)
    let frames: Vec<(f64, f64, f64, f64)> = o["frames"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| {
            let heard = f["heard"].as_f64()?;
            let at_time = f["heardAtTime"].as_f64()?;
            let face = f["face"].as_f64().unwrap();
            (heard > 0.0 && heard < sound_s && face < duration - 1e-6)
                .then(|| (face, heard, at_time, f["clock"].as_f64().unwrap()))
        })
        .collect();
    assert!(
        frames.len() >= 3,
        "{} frames with the sound: {o}",
        frames.len()
    );
    let worst = |k: fn(&(f64, f64, f64, f64)) -> f64| {
        frames
            .iter()
            .map(|f| (f.0 - k(f)).abs())
            .fold(0.0, f64::max)
    };
    facekit_test_support::note(&format!(
        "face vs heard sound over {} frames: worst {:.1} ms at the frame event, {:.2} ms when the frame's time was taken; the raw Web Audio clock {:.1} ms",
        frames.len(),
        worst(|f| f.1) * 1000.0,
        worst(|f| f.2) * 1000.0,
        worst(|f| f.3) * 1000.0,
    ));
    for (face, heard, at_time, clock) in &frames {
        assert!(
            (face - heard).abs() <= IN_SYNC_S,
            "a frame of {face:.3} s drawn as {heard:.3} s was heard (Web Audio clock {clock:.3} s)"
        );
        assert!(
            (face - at_time).abs() <= SAME_CLOCK_S,
            "a frame of {face:.3} s taken from the clock as {at_time:.4} s was heard (Web Audio clock {clock:.3} s)"
        );
    }
}
