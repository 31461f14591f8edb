//! Through the `facekit` command: `play demo --source livelink`, the
//! plugin found by name, a sender on loopback, `--duration` ending the
//! live stream.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use crate::common::{PATIENCE, free_port, plugin_library, stream_to};

/// The facekit binary, built by the cargo running these tests into the same
/// target directory, once.
fn facekit_binary() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(facekit_test_support::build::facekit_binary)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn facekit_plays_a_live_link_stream_for_the_duration_asked_and_reports_the_counters() {
    let plugin_dir = plugin_library().parent().unwrap().to_owned();
    let exe = facekit_binary();
    let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fap-livelink-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut attempt = 0;
    let output = loop {
        let port = free_port();
        let stop = Arc::new(AtomicBool::new(false));
        // 60 fps frames, one every 2 ms of wall time: faster than real time,
        // so the queue's newest-wins rule is exercised while frames render.
        let sender = stream_to(port, Duration::from_millis(2), 200_000, stop.clone());
        let config = format!(r#"{{"port": {port}}}"#);
        let output = Command::new(exe)
            .args(["play", "demo", "--source", "livelink", "--config", &config])
            .args(["--duration", "0.5", "--size", "48", "--supersampling", "1"])
            .arg("--out")
            .arg(format!("{}/", out.display()))
            .env("FACEKIT_PLUGIN_PATH", &plugin_dir)
            .output()
            .unwrap();
        stop.store(true, Ordering::Relaxed);
        let sent = sender.join().unwrap();
        let stderr = text(&output.stderr);
        // Another process took the port between free_port and the bind.
        if !output.status.success() && stderr.contains("in use") && attempt < 5 {
            attempt += 1;
            continue;
        }
        assert!(sent > 0);
        break output;
    };
    let stderr = text(&output.stderr);
    assert!(
        output.status.success(),
        "{}\n{stderr}",
        text(&output.stdout)
    );
    // --duration 0.5 at the source's 60 fps: frames at 0, 1/60, ... < 0.5 s.
    let mut pngs: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 30, "{stderr}");
    // The jaw swings, so the frames differ.
    let first = std::fs::read(&pngs[0]).unwrap();
    assert!(pngs.iter().any(|p| std::fs::read(p).unwrap() != first));
    // The plugin says where it listened and, at the end, what it counted.
    assert!(
        stderr.contains("listening for Live Link Face on 127.0.0.1:"),
        "{stderr}"
    );
    let summary = stderr
        .lines()
        .find(|l| l.contains("frames from") && l.contains("datagrams"))
        .unwrap_or_else(|| panic!("no summary in {stderr}"));
    assert!(summary.contains("0 malformed"), "{summary}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = PATIENCE;
}
