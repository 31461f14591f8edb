//! `facekit serve` in a real browser: `player/web/tests/browser/serve.mjs`
//! starts the server (this crate's binary) on a free loopback port, the
//! demo page plays a stream from it and a `say()` through the real
//! espeak-ng plugin, and the script stops the server.

use facekit_test_support::web::web_dir;
use serde_json::Value;

/// Builds the `fap-espeak` cdylib next to the facekit binary, once.
fn plugin() {
    facekit_test_support::build::plugin("fap-espeak-plugin", "fap-espeak");
}

/// Viseme numbers the page reported, in order, without the neutral 0.
fn visemes(seen: &Value) -> Vec<u64> {
    seen["visemes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v["viseme"].as_u64())
        .filter(|&v| v != 0)
        .collect()
}

fn event_ms(seen: &Value, name: &str) -> Vec<f64> {
    seen["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["name"] == name)
        .map(|e| e["ms"].as_f64().unwrap())
        .collect()
}

/// The frames the player held at each load: partial streams first, the
/// whole one last.
fn chunk_frames(seen: &Value) -> Vec<u64> {
    seen["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["name"] == "chunk")
        .map(|e| e["detail"]["frames"].as_u64().unwrap())
        .collect()
}

/// What every stream played in the page shows: no failure, the face
/// started on part of the stream before all of it had come, and moved
/// (viseme events).
fn check_played(what: &str, seen: &Value) {
    assert_eq!(seen["failure"], Value::Null, "{what}: {}", seen["failure"]);
    let first = event_ms(seen, "firstframe");
    let end = event_ms(seen, "end");
    assert_eq!((first.len(), end.len()), (1, 1), "{what}: {seen}");
    assert!(first[0] <= end[0], "{what}: the face started after the end");
    let chunks = chunk_frames(seen);
    assert!(
        chunks.len() >= 2 && chunks[0] < *chunks.last().unwrap(),
        "{what}: the player never had part of the stream: {chunks:?}"
    );
    // The face moved: FAP 1 visemes came back to the page as events.
    let shown = visemes(seen);
    assert!(!shown.is_empty(), "{what}: no viseme events");
}

#[test]
fn the_page_plays_a_stream_and_says_text_from_facekit_serve() {
    const TEST: &str = "the_page_plays_a_stream_and_says_text_from_facekit_serve";
    let Some(chromium) = facekit_test_support::web::browser(TEST) else {
        return;
    };
    plugin();
    facekit_test_support::web::build_package();
    // A folder with a face file and the demo's first four seconds as FBA.
    let dir = std::env::temp_dir().join(format!("facekit-serve-browser-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let frames: Vec<fat::FapFrame> = (0..100).map(facekit_demo::DemoSequence::frame).collect();
    let fba = fap_codec::fba::Encoder::new(fap_codec::fba::EncoderConfig::default())
        .unwrap()
        .encode(&frames)
        .unwrap();
    std::fs::write(dir.as_path().join("demo.fba"), fba).unwrap();
    std::fs::write(dir.as_path().join("face.wrl"), "#VRML V2.0 utf8\n").unwrap();

    let r = facekit_test_support::web::run_script(
        "serve.mjs",
        &chromium,
        &[
            env!("CARGO_BIN_EXE_facekit").as_ref(),
            dir.as_path().as_os_str(),
            web_dir().as_os_str(),
            "/streams/demo.fba".as_ref(),
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
    facekit_test_support::note(&format!("serve in the browser: {r}"));
    assert_eq!(r["failure"], Value::Null, "{}", r["failure"]);
    assert_eq!(r["errors"], serde_json::json!([]), "page errors");
    // The server was stopped by the script (SIGTERM: facekit exits 130).
    let exit = &r["serverExit"];
    assert!(
        exit["code"] == 130 || exit["signal"] == "SIGTERM",
        "the server did not stop: {exit}"
    );
    assert_eq!(r["faces"][0]["name"], "face.wrl");

    check_played("stream", &r["stream"]);
    assert_eq!(r["stream"]["summary"]["frames"], 100);
    assert!(visemes(&r["stream"]).len() >= 2, "{}", r["stream"]);

    let say = &r["say"];
    check_played("say", say);
    let v = visemes(say);
    let distinct: std::collections::BTreeSet<_> = v.iter().collect();
    assert!(
        distinct.len() >= 3,
        "say(): the page saw visemes {v:?} (FAP 1 events)"
    );
    assert!(say["summary"]["frames"].as_u64().unwrap() > 25, "{say}");
    assert!(say["audioBytes"].as_u64().unwrap() > 44 + 22_050, "{say}");
    assert_eq!(r["badSay"]["status"], 400, "{}", r["badSay"]);
    check_opus_say(&r["sayOpus"]);
}

/// The Opus `say()`: the browser's decoder decoded every packet, the
/// sounds were scheduled on one time line on the Web Audio clock, sound
/// played, and the face's time kept to the sound's within a frame while
/// the visemes came.
fn check_opus_say(o: &Value) {
    assert_eq!(o["failure"], Value::Null, "opus: {}", o["failure"]);
    assert_eq!(o["supported"], true, "Chromium's WebCodecs decodes Opus");
    assert_eq!(o["meta"]["audio"], "opus", "{}", o["meta"]);
    assert_eq!(o["wavBytes"], 0, "no WAV came");
    let packets = o["meta"]["packets"].as_u64().unwrap();
    assert!(packets > 50, "{packets} packets");
    assert_eq!(o["opusPackets"].as_u64(), Some(packets));
    assert_eq!(
        o["audioDecoded"].as_u64(),
        Some(packets),
        "every packet decoded"
    );
    let sound_s =
        o["meta"]["samples"].as_f64().unwrap() / o["meta"]["sample_rate"].as_f64().unwrap();
    let fps = o["meta"]["fps"].as_f64().unwrap();
    // Scheduled: the sound from its start to its end (a packet whose time
    // had passed may be dropped; the page is busy at the start), each at
    // its media time on one AudioContext time line.
    let scheduled = o["scheduled"].as_array().unwrap();
    assert!(
        scheduled.len() as u64 >= packets * 9 / 10,
        "{} of {packets} scheduled",
        scheduled.len()
    );
    let origin = |s: &Value| s["at"].as_f64().unwrap() - s["media"].as_f64().unwrap();
    let o0 = origin(&scheduled[0]);
    for s in scheduled {
        assert!(
            (origin(s) - o0).abs() < 1e-3,
            "a sound off the time line: {s}"
        );
    }
    let last = scheduled.last().unwrap();
    let heard = last["media"].as_f64().unwrap() + last["duration"].as_f64().unwrap();
    assert!(
        heard >= sound_s,
        "sound scheduled to {heard:.3} s of {sound_s:.3} s"
    );
    // Each frame the face drew while the sound played: its time was the
    // sound's, within two frames (80 ms; ITU-R BT.1359 finds 45 ms sound
    // first or 125 ms sound late detectable). The player draws the time of
    // its last frame plus the animation frame's interval, and under load
    // (swiftshader on a busy 2-core machine drew 2-4 frames a second) that
    // interval runs behind the sound's clock by the callback's lateness:
    // 15-40 ms measured there.
    let in_sync = 2.0 / fps;
    let frames: Vec<&Value> = o["frames"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["audio"].as_f64().unwrap() < sound_s)
        .collect();
    assert!(
        frames.len() >= 2,
        "{} frames drawn with the sound: {o}",
        frames.len()
    );
    for f in &frames {
        let (face, audio) = (f["face"].as_f64().unwrap(), f["audio"].as_f64().unwrap());
        assert!(
            (face - audio).abs() <= in_sync,
            "a frame of {face:.3} s drawn at sound {audio:.3} s"
        );
    }
    let samples = o["samples"].as_array().unwrap();
    // Sound came out while the speech played.
    let loud = samples
        .iter()
        .filter(|s| s["audio"].as_f64().unwrap() < sound_s && s["rms"].as_f64().unwrap() > 0.01)
        .count();
    assert!(loud >= 5, "{loud} clock samples with sound: {samples:?}");
    // The face moved (visemes), and those shown while the sound played
    // were in time with it.
    let v: Vec<&Value> = o["visemes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|v| v["viseme"].as_u64() != Some(0))
        .collect();
    let distinct: std::collections::BTreeSet<u64> =
        v.iter().filter_map(|v| v["viseme"].as_u64()).collect();
    // At least two visemes: on a loaded machine swiftshader draws one or
    // two frames a second, and the visemes between them are not drawn.
    assert!(distinct.len() >= 2, "opus: visemes {v:?}");
    let heard: Vec<&&Value> = v.iter().filter(|v| !v["audio"].is_null()).collect();
    assert!(!heard.is_empty(), "opus: visemes with the sound {v:?}");
    for e in heard {
        let (face, audio) = (e["face"].as_f64().unwrap(), e["audio"].as_f64().unwrap());
        assert!(
            (face - audio).abs() <= in_sync,
            "a viseme at face {face:.3} s, sound {audio:.3} s"
        );
    }
}
