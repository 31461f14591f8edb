//! Through fap-plugin-host: the plugin loaded by path with a
//! configuration, streamed to on loopback.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use fap_plugin::{FapSource, Pull};

use crate::common::{PATIENCE, free_port, plugin_library, stream_to};

#[test]
fn through_the_host_the_plugin_is_pending_then_streams_mapped_frames() {
    let lib = plugin_library().to_str().unwrap();
    let mut tries = 0;
    let (mut source, port) = loop {
        let port = free_port();
        match fap_plugin_host::load(lib, &format!(r#"{{"port": {port}}}"#)) {
            Ok(s) => break (s, port),
            // Another process took the port in between: take another.
            Err(e) if tries < 5 => {
                tries += 1;
                eprintln!("retrying: {e}");
            }
            Err(e) => panic!("{e}"),
        }
    };
    assert_eq!(source.plugin_info().id, "org.facekit.fap-livelink");
    assert_eq!(source.info().duration_us, None);
    assert_eq!(source.pull().unwrap(), Pull::Pending);
    let stop = Arc::new(AtomicBool::new(false));
    let sender = stream_to(port, Duration::from_millis(1), 10_000, stop.clone());
    let start = Instant::now();
    let mut frames = Vec::new();
    while frames.len() < 20 {
        match source.pull().unwrap() {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => std::thread::sleep(Duration::from_millis(1)),
            Pull::End => panic!("a live source never ends"),
        }
        assert!(
            start.elapsed() < PATIENCE,
            "{} frames in {PATIENCE:?}",
            frames.len()
        );
    }
    stop.store(true, Ordering::Relaxed);
    sender.join().unwrap();
    assert!(frames.windows(2).all(|w| w[0].time_us < w[1].time_us));
    let jaws: Vec<f32> = frames.iter().map(|f| f.get(3).unwrap()).collect();
    assert!(jaws.iter().any(|&j| j > 0.0), "{jaws:?}");
    assert!(
        jaws.windows(2).any(|w| w[0] != w[1]),
        "the jaw moves: {jaws:?}"
    );
    // A configuration the plugin refuses is refused through the host too.
    let e = fap_plugin_host::load(lib, r#"{"queue": 0}"#).unwrap_err();
    assert!(e.to_string().contains("\"queue\""), "{e}");
}
