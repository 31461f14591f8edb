//! `/live` under load on loopback: N WebSocket sessions of the espeak-ng
//! plugin held at once, each paced in real time (as a live source is), so
//! that the first frames reach the client long before the stream ends. For
//! each session: the time from its configuration to the first frame a
//! player can show (the first decodable group of FBA frames) and to its
//! end record; nothing dropped (every session ends with `E`, its FBA
//! decodes to the frames `E` says were sent); and how many were open at
//! once. Bounded: at most 256 sessions, each failing after 60 s without a
//! message.
//!
//! ```text
//! cargo build --release -p fap-espeak-plugin
//! FACEKIT_PLUGIN_PATH=target/release cargo run --release -p facekit-server --example live_load -- [SESSIONS]
//! ```

use std::net::SocketAddr;
use std::time::Instant;

use facekit_server::stream::{TAG_END, TAG_ERROR, TAG_FBA, decodable_prefix, split_records};
use facekit_server::{Config, Server};

const TEXTS: &[&str] = &[
    "He was not an ill disposed young man, unless to be rather cold hearted.",
    "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background.",
    "It is easy to tell the depth of a well. These days a chicken leg is a rare dish.",
    "Rice is often served in round bowls. The juice of lemons makes fine punch.",
];

/// What one session measured, in seconds from the common start.
struct Session {
    configured: f64,
    first_frame: f64,
    end: f64,
    frames: u64,
    duration_s: f64,
}

fn session(addr: SocketAddr, i: usize, t0: Instant) -> Result<Session, String> {
    let url = format!("ws://{addr}/live?source=fap-espeak");
    let (mut ws, _) = tungstenite::connect(url).map_err(|e| e.to_string())?;
    // Bounded in time: a session that stalls fails instead of hanging.
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(std::time::Duration::from_secs(60)))
            .map_err(|e| e.to_string())?;
    }
    let config = serde_json::json!({ "text": TEXTS[i % TEXTS.len()], "seed": i as u64 });
    ws.send(tungstenite::Message::Text(config.to_string().into()))
        .map_err(|e| e.to_string())?;
    let configured = t0.elapsed().as_secs_f64();
    let mut fba = Vec::new();
    let mut first_frame = None;
    let mut end = None;
    loop {
        match ws.read() {
            Ok(tungstenite::Message::Binary(b)) => {
                let (records, rest) = split_records(&b);
                if records.len() != 1 || !rest.is_empty() {
                    return Err("a message that is not one record".into());
                }
                let (tag, payload) = records[0];
                match tag {
                    TAG_FBA => {
                        fba.extend_from_slice(payload);
                        if first_frame.is_none() && decodable_prefix(&fba).is_some() {
                            first_frame = Some(t0.elapsed().as_secs_f64());
                        }
                    }
                    TAG_END => {
                        end = Some((
                            t0.elapsed().as_secs_f64(),
                            serde_json::from_slice::<serde_json::Value>(payload)
                                .map_err(|e| e.to_string())?,
                        ));
                    }
                    TAG_ERROR => return Err(String::from_utf8_lossy(payload).into_owned()),
                    _ => {}
                }
            }
            Ok(tungstenite::Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    let (end, e) = end.ok_or("no end record (dropped)")?;
    let frames = fap_codec::fba::decode(&fba).map_err(|e| e.to_string())?;
    let sent = e["frames_sent"].as_u64().unwrap_or(0);
    if frames.len() as u64 != sent {
        return Err(format!("{} frames decoded, {sent} sent", frames.len()));
    }
    let want = e["frames"].as_u64().unwrap_or(0);
    Ok(Session {
        configured,
        first_frame: first_frame.unwrap_or(end),
        end,
        frames: want,
        duration_s: e["duration_s"].as_f64().unwrap_or(0.0),
    })
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("a number of sessions"))
        .unwrap_or(16);
    assert!((1..=256).contains(&n), "give 1..=256 sessions");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let mut config = Config::new(dir.path().to_path_buf());
    config.addr = "127.0.0.1:0".parse().unwrap();
    config.limits.max_streams = n;
    config.limits.max_connections = n + 8;
    let server = Server::bind(config).expect("the server binds");
    let addr = server.local_addr();
    let stop = server.stop_handle();
    let thread = std::thread::spawn(move || server.run());
    println!("live_load: {n} /live sessions (fap-espeak, paced in real time) at once on {addr}");
    let t0 = Instant::now();
    let handles: Vec<_> = (0..n)
        .map(|i| std::thread::spawn(move || session(addr, i, t0)))
        .collect();
    let results: Vec<Result<Session, String>> = handles
        .into_iter()
        .map(|h| h.join().unwrap_or_else(|_| Err("panicked".into())))
        .collect();
    let failed: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    let ok: Vec<&Session> = results.iter().filter_map(|r| r.as_ref().ok()).collect();
    if ok.is_empty() {
        println!("no session completed: {failed:?}");
    } else {
        let mut first: Vec<f64> = ok
            .iter()
            .map(|s| (s.first_frame - s.configured) * 1e3)
            .collect();
        let mut end: Vec<f64> = ok.iter().map(|s| (s.end - s.configured) * 1e3).collect();
        first.sort_by(f64::total_cmp);
        end.sort_by(f64::total_cmp);
        // Sessions open at once: the most intervals [configured, end] over
        // one instant.
        let mut events: Vec<(f64, i32)> = ok
            .iter()
            .flat_map(|s| [(s.configured, 1), (s.end, -1)])
            .collect();
        events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (mut open, mut most) = (0, 0);
        for (_, d) in events {
            open += d;
            most = most.max(open);
        }
        let frames: u64 = ok.iter().map(|s| s.frames).sum();
        let speech: f64 = ok.iter().map(|s| s.duration_s).sum();
        println!(
            "{} sessions, {frames} frames, {speech:.1} s of speech; held at once: {most}",
            ok.len()
        );
        println!(
            "first decodable frame after the configuration: p50 {:.0} ms, p95 {:.0} ms, p99 {:.0} ms, max {:.0} ms",
            percentile(&first, 0.5),
            percentile(&first, 0.95),
            percentile(&first, 0.99),
            first.last().unwrap()
        );
        println!(
            "end record after the configuration: p50 {:.0} ms, p95 {:.0} ms (the speech lasts {:.1}-{:.1} s)",
            percentile(&end, 0.5),
            percentile(&end, 0.95),
            ok.iter().map(|s| s.duration_s).fold(f64::MAX, f64::min),
            ok.iter().map(|s| s.duration_s).fold(0.0, f64::max),
        );
    }
    println!("dropped or failed: {} {failed:?}", failed.len());
    stop.stop();
    let _ = thread.join();
}
