//! The Live Link Face stream in the web player: `facekit serve
//! --live-plugin livelink` forwards the livelink plugin's receiver over the
//! `/live` WebSocket, the demo page plays it through the JS API
//! (`FaceStream.live('livelink', {port})`) in Debian's headless Chromium,
//! and this test stands in for the phone, sending Live Link Face packets
//! (fap-livelink's `Sender`, written from the wire format) to the plugin's
//! UDP port on loopback, bounded in packets and in time.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use facekit_test_support::web::web_dir;
use fap_tracking::arkit::ArkitMapping;
use livelink::Sender;
use serde_json::Value;

/// The package whose cdylib is the `livelink` plugin.
const PLUGIN_PACKAGE: &str = "fap-livelink-plugin";

/// Frames the page must hold before it stops the stream (2.5 s at 60 fps).
const FRAMES: u64 = 150;

/// The most packets the sender sends (5 minutes at 60 fps, longer than the
/// script's own bounds on the page and the stream): a bound against a hang.
const MAX_PACKETS: i32 = 18_000;

/// Packets per plateau of the jaw: it holds open for half a second, then
/// shut for half a second, so that the page sees both values whole.
const PLATEAU: i32 = 30;

/// The jaw's open weight and the head's yaw (Live Link Face's HeadYaw,
/// radians, positive to the face's right).
const JAW_OPEN: f32 = 0.8;
const HEAD_YAW: f32 = 0.2;

/// The livelink plugin built into the facekit binary's folder (where the
/// plugin search path looks).
fn plugin() {
    let lib = facekit_test_support::build::plugin(PLUGIN_PACKAGE, "livelink");
    assert!(lib.is_file(), "{} was not built", lib.display());
}

/// A UDP port that was free a moment ago (the plugin binds it in the
/// server's process, which cannot tell us the port it was given).
fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The packet values of frame `n`: the jaw on its plateaus, the head
/// turned.
fn values(n: i32) -> [f32; 61] {
    let mut v = [0.0; 61];
    v[livelink::packet::index_of("jawOpen").unwrap()] = if (n / PLATEAU) % 2 == 1 {
        JAW_OPEN
    } else {
        0.0
    };
    v[livelink::packet::index_of("HeadYaw").unwrap()] = HEAD_YAW;
    v
}

/// Sends 60 fps frames to `port` on loopback, on the wall clock's 60 fps
/// grid, until `stop` or [`MAX_PACKETS`]; returns how many it sent.
fn phone(port: u16, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<i32> {
    std::thread::spawn(move || {
        let mut s =
            Sender::new(([127, 0, 0, 1], port).into(), "test-phone", "iPhone", 60, 1).unwrap();
        let start = Instant::now();
        let mut n = 0;
        while n < MAX_PACKETS && !stop.load(Ordering::Relaxed) {
            // Nobody listening yet is not an error for UDP.
            let _ = s.send_frame(n, values(n));
            n += 1;
            let due = start + Duration::from_secs_f64(f64::from(n) / 60.0);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        n
    })
}

#[test]
fn the_page_plays_the_live_link_face_stream_from_facekit_serve() {
    const TEST: &str = "the_page_plays_the_live_link_face_stream_from_facekit_serve";
    let Some(chromium) = facekit_test_support::web::browser(TEST) else {
        return;
    };
    plugin();
    facekit_test_support::web::build_package();
    let dir = std::env::temp_dir().join(format!("facekit-serve-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    let mut attempt = 0;
    let (r, sent) = loop {
        let port = free_port();
        let stop = Arc::new(AtomicBool::new(false));
        let sender = phone(port, stop.clone());
        let (port_arg, frames_arg) = (port.to_string(), FRAMES.to_string());
        let r = facekit_test_support::web::run_script(
            "live.mjs",
            &chromium,
            &[
                env!("CARGO_BIN_EXE_facekit").as_ref(),
                dir.as_os_str(),
                web_dir().as_os_str(),
                port_arg.as_ref(),
                frames_arg.as_ref(),
            ],
        );
        stop.store(true, Ordering::Relaxed);
        let sent = sender.join().unwrap();
        // Another process took the port between free_port and the bind.
        let taken = r["live"]["events"].as_array().is_some_and(|e| {
            e.iter().any(|e| {
                e["name"] == "error"
                    && e["detail"]["message"]
                        .as_str()
                        .is_some_and(|m| m.contains("in use"))
            })
        });
        if taken && attempt < 5 {
            attempt += 1;
            continue;
        }
        break (r, sent);
    };
    let _ = std::fs::remove_dir_all(&dir);
    let mut shown = r.clone();
    shown["live"]["faps"] = Value::from(r["live"]["faps"].as_array().map_or(0, Vec::len));
    facekit_test_support::note(&format!(
        "live in the browser ({sent} packets sent): {shown}"
    ));
    assert_eq!(r["failure"], Value::Null, "{}", r["failure"]);
    assert_eq!(r["errors"], serde_json::json!([]), "page errors");
    let live = &r["live"];
    let events = live["events"].as_array().unwrap();
    let errors: Vec<&Value> = events.iter().filter(|e| e["name"] == "error").collect();
    assert!(
        errors.is_empty(),
        "stream errors: {errors:?}\n{}",
        r["serverErr"]
    );
    assert_eq!(
        live["stoppedEarly"],
        Value::Null,
        "the stream ended by itself: {}",
        live["stoppedEarly"]
    );
    // The stream said what it holds: 60 fps, no sound.
    let meta = events
        .iter()
        .find(|e| e["name"] == "meta")
        .expect("a meta record");
    assert_eq!(meta["detail"]["fps"], 60.0, "{meta}");
    assert_eq!(meta["detail"]["audio"], Value::Null);
    // The player held more and more of the stream as it came.
    let chunks: Vec<u64> = events
        .iter()
        .filter(|e| e["name"] == "chunk")
        .map(|e| e["detail"]["frames"].as_u64().unwrap())
        .collect();
    assert!(chunks.len() >= 3, "{chunks:?}");
    assert!(chunks.windows(2).all(|w| w[0] <= w[1]), "{chunks:?}");
    assert!(*chunks.last().unwrap() >= FRAMES, "{chunks:?}");
    assert!(
        i64::from(sent) >= live["held"].as_i64().unwrap(),
        "more frames than packets"
    );

    // What the face showed: the jaw on both plateaus, the head turned, as
    // the ARKit mapping turns the packets into FAPs (the FBA coding on the
    // wire rounds to the FAP's quantiser step).
    let mapping = ArkitMapping::default();
    let mut w = [0.0f32; 52];
    w[fap_tracking::arkit::index_of("jawOpen").unwrap()] = JAW_OPEN;
    let expected = mapping.map(&w, Some([HEAD_YAW, 0.0, 0.0]), None);
    let open_jaw = expected.get(3).unwrap();
    let head_yaw = expected.get(49).unwrap();
    assert!(open_jaw > 100.0 && head_yaw < 0.0, "{open_jaw} {head_yaw}");
    let faps = live["faps"].as_array().unwrap();
    assert!(
        faps.len() as u64 >= FRAMES,
        "the page held {} frames",
        faps.len()
    );
    let jaw: Vec<f64> = faps.iter().map(|f| f["jaw"].as_f64().unwrap()).collect();
    let yaw: Vec<f64> = faps.iter().map(|f| f["yaw"].as_f64().unwrap()).collect();
    let near =
        |x: f64, want: f32| (x - f64::from(want)).abs() <= 0.02 * f64::from(want).abs() + 2.0;
    // Every frame is on one of the jaw's plateaus, and both are there.
    assert!(
        jaw.iter().all(|&j| near(j, open_jaw) || near(j, 0.0)),
        "open_jaw {open_jaw}: {jaw:?}"
    );
    assert!(
        jaw.iter().any(|&j| near(j, open_jaw)),
        "the jaw never opened: {jaw:?}"
    );
    assert!(
        jaw.iter().any(|&j| near(j, 0.0)),
        "the jaw never shut: {jaw:?}"
    );
    // Every frame holds the head turned to the face's right.
    assert!(
        yaw.iter().all(|&y| near(y, head_yaw)),
        "head_yaw {head_yaw}: {yaw:?}"
    );
    // The face was playing while the stream came, not waiting at its start,
    // and played on to the end of what had come.
    assert!(
        live["timeAtHeld"].as_f64().unwrap() > 0.0,
        "{}",
        live["timeAtHeld"]
    );
    let (end, duration) = (
        live["endTime"].as_f64().unwrap(),
        live["duration"].as_f64().unwrap(),
    );
    assert!(
        end >= duration - 1.0 / 60.0,
        "stopped at {end} of {duration} s"
    );

    // The server stopped on SIGTERM; the plugin said where it listened and,
    // when the page closed the WebSocket, what it counted.
    let exit = &r["serverExit"];
    assert!(exit["code"] == 130 || exit["signal"] == "SIGTERM", "{exit}");
    let log = r["serverErr"].as_str().unwrap();
    assert!(
        log.contains("listening for Live Link Face on 127.0.0.1:"),
        "{log}"
    );
    let summary = log
        .lines()
        .find(|l| l.contains("frames from") && l.contains("datagrams"))
        .unwrap_or_else(|| panic!("no summary in {log}"));
    assert!(summary.contains("0 malformed"), "{summary}");
}
