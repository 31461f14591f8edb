//! `facekit serve` under load on loopback: N concurrent `POST /say`
//! streams held at once, for a few rounds; the latency to the first frame
//! a player can show (the first decodable group of FBA frames) and to the
//! end, nothing dropped (every stream complete, its FBA decoding to the
//! frames its end record counts, its sound whole: the WAV as long as its
//! header says, or every Opus packet the metadata counts), and the bitrates on the
//! wire next to the paper's Table 1 (audio about 13 kbit/s GSM 6.10; FAPs
//! 0.3 kbit/s viseme-only, 2-6 kbit/s low-level).
//!
//! Then the limits: STREAMS `/live` sessions (paced in real time, so they
//! hold their places for seconds) and STREAMS `POST /say` past them, each
//! of which must be refused with 503 while the sessions last; and
//! `max_connections` idle connections and as many again past them, each
//! answered 503 at its accept.
//!
//! Bounded: at most 64 streams, 20 rounds and 600 s. The server runs in
//! this process (facekit-server); the espeak plugin is loaded as `facekit`
//! loads it, so build it first:
//!
//! ```text
//! cargo build --release -p fap-espeak-plugin
//! FACEKIT_PLUGIN_PATH=target/release cargo run --release -p facekit-server --example say_load -- [STREAMS] [ROUNDS] [opus|wav]
//! ```

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use facekit_server::stream::{
    TAG_AUDIO, TAG_END, TAG_ERROR, TAG_FBA, TAG_META, TAG_OPUS, decodable_prefix, split_records,
};

const TEXTS: &[&str] = &[
    "He was not an ill disposed young man, unless to be rather cold hearted.",
    "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background.",
    "It is easy to tell the depth of a well. These days a chicken leg is a rare dish.",
    "Rice is often served in round bowls. The juice of lemons makes fine punch.",
];

/// What one stream measured.
struct Measured {
    /// When the request went out, from the load's start.
    started: Duration,
    first_frame: Duration,
    end: Duration,
    wire_bytes: u64,
    fba_bytes: u64,
    audio_bytes: u64,
    frames: u64,
    duration_s: f64,
}

fn say(addr: SocketAddr, body: &str, t0: Instant) -> Result<Measured> {
    let started = Instant::now();
    let mut s = TcpStream::connect(addr)?;
    s.set_read_timeout(Some(Duration::from_secs(120)))?;
    write!(
        s,
        "POST /say HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )?;
    let mut raw = Vec::new();
    let mut chunk = [0u8; 16 * 1024];
    let mut head_end = None;
    // Chunked-transfer parsing as the bytes come.
    let mut at = 0;
    let mut payload = Vec::new();
    let mut records_at = 0;
    let (mut fba, mut audio) = (Vec::new(), Vec::new());
    let mut first_frame = None;
    let mut end = None;
    let mut meta = serde_json::Value::Null;
    let mut opus_packets = 0u64;
    let mut done = false;
    while !done {
        let n = s.read(&mut chunk)?;
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&chunk[..n]);
        if head_end.is_none() {
            if let Some(p) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
                let head = String::from_utf8_lossy(&raw[..p]).to_string();
                if !head.starts_with("HTTP/1.1 200") {
                    bail!("{}", head.lines().next().unwrap_or(""));
                }
                head_end = Some(p + 4);
                at = p + 4;
            } else {
                continue;
            }
        }
        while let Some(le) = raw[at..].windows(2).position(|w| w == b"\r\n") {
            let len = usize::from_str_radix(std::str::from_utf8(&raw[at..at + le])?, 16)?;
            if len == 0 {
                done = true;
                break;
            }
            if raw.len() < at + le + 2 + len + 2 {
                break;
            }
            payload.extend_from_slice(&raw[at + le + 2..at + le + 2 + len]);
            at += le + 2 + len + 2;
        }
        let (records, rest) = split_records(&payload[records_at..]);
        let used = payload.len() - records_at - rest.len();
        for (tag, p) in records {
            match tag {
                TAG_META => meta = serde_json::from_slice(p)?,
                TAG_AUDIO => audio.extend_from_slice(p),
                TAG_OPUS => {
                    let (first, packets) = facekit_server::audio::opus_packets(p)
                        .context("a malformed Opus record")?;
                    if u64::from(first) != opus_packets {
                        bail!("Opus packet {first} after {opus_packets}");
                    }
                    opus_packets += packets.len() as u64;
                    audio.extend_from_slice(p);
                }
                TAG_FBA => {
                    fba.extend_from_slice(p);
                    if first_frame.is_none() && decodable_prefix(&fba).is_some() {
                        first_frame = Some(started.elapsed());
                    }
                }
                TAG_END => end = Some(serde_json::from_slice::<serde_json::Value>(p)?),
                TAG_ERROR => bail!("the stream failed: {}", String::from_utf8_lossy(p)),
                t => bail!("unknown record {t}"),
            }
        }
        records_at += used;
    }
    let elapsed = started.elapsed();
    let end = end.context("the stream has no end record (dropped)")?;
    let frames = fap_codec::fba::decode(&fba).context("the FBA does not decode")?;
    let sent = end["frames_sent"].as_u64().unwrap_or(0);
    if frames.len() as u64 != sent {
        bail!("{} frames decoded, {sent} sent", frames.len());
    }
    let want = end["frames"].as_u64().unwrap_or(0);
    if meta["audio"] == "opus" {
        if Some(opus_packets) != meta["packets"].as_u64() {
            bail!("{opus_packets} Opus packets came of {}", meta["packets"]);
        }
    } else if audio.len() < 44 || &audio[0..4] != b"RIFF" {
        bail!("no WAV");
    } else if audio.len() != 44 + u32::from_le_bytes(audio[40..44].try_into()?) as usize {
        let declared = u32::from_le_bytes(audio[40..44].try_into()?) as usize;
        bail!(
            "the WAV is {} bytes, its header says {}",
            audio.len(),
            44 + declared
        );
    }
    Ok(Measured {
        started: started.duration_since(t0),
        // A stream shorter than two groups is decodable only at its end.
        first_frame: first_frame.unwrap_or(elapsed),
        end: elapsed,
        wire_bytes: raw.len() as u64,
        fba_bytes: fba.len() as u64,
        audio_bytes: audio.len() as u64,
        frames: want,
        duration_s: end["duration_s"].as_f64().unwrap_or(0.0),
    })
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn run_round(
    addr: SocketAddr,
    n: usize,
    round: usize,
    still: bool,
    audio: &'static str,
    t0: Instant,
) -> Vec<Result<Measured>> {
    let handles: Vec<_> = (0..n)
        .map(|i| {
            let text = TEXTS[(i + round) % TEXTS.len()];
            let body = serde_json::json!({
                "text": text, "seed": (round * n + i) as u64,
                "blinks": !still, "head_motion": !still, "audio": audio,
            })
            .to_string();
            std::thread::spawn(move || say(addr, &body, t0))
        })
        .collect();
    handles
        .into_iter()
        .map(|h| {
            h.join()
                .unwrap_or_else(|_| Err(anyhow::anyhow!("panicked")))
        })
        .collect()
}

/// The most streams open at one instant: intervals [request, end].
fn held_at_once(results: &[Measured]) -> i32 {
    let mut events: Vec<(Duration, i32)> = results
        .iter()
        .flat_map(|m| [(m.started, 1), (m.started + m.end, -1)])
        .collect();
    events.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.cmp(&b.1)));
    let (mut open, mut most) = (0, 0);
    for (_, d) in events {
        open += d;
        most = most.max(open);
    }
    most
}

fn report(label: &str, results: &[Measured], audio_kind: &str) {
    if results.is_empty() {
        println!("{label}: no stream completed");
        return;
    }
    let mut first: Vec<f64> = results
        .iter()
        .map(|m| m.first_frame.as_secs_f64() * 1e3)
        .collect();
    let mut end: Vec<f64> = results.iter().map(|m| m.end.as_secs_f64() * 1e3).collect();
    first.sort_by(f64::total_cmp);
    end.sort_by(f64::total_cmp);
    let seconds: f64 = results.iter().map(|m| m.duration_s).sum();
    let kbit = |bytes: u64| bytes as f64 * 8.0 / seconds / 1000.0;
    let fba: u64 = results.iter().map(|m| m.fba_bytes).sum();
    let audio: u64 = results.iter().map(|m| m.audio_bytes).sum();
    let wire: u64 = results.iter().map(|m| m.wire_bytes).sum();
    let frames: u64 = results.iter().map(|m| m.frames).sum();
    println!(
        "{label}: {} streams, {frames} frames, {seconds:.1} s of speech, {} held at once at most",
        results.len(),
        held_at_once(results),
    );
    println!(
        "{label}: first decodable frame p50 {:.0} ms, p95 {:.0} ms, p99 {:.0} ms; whole stream p50 {:.0} ms, p95 {:.0} ms, p99 {:.0} ms",
        percentile(&first, 0.5),
        percentile(&first, 0.95),
        percentile(&first, 0.99),
        percentile(&end, 0.5),
        percentile(&end, 0.95),
        percentile(&end, 0.99),
    );
    println!(
        "{label}: on the wire FAPs (FBA) {:.2} kbit/s, audio ({audio_kind}) {:.1} kbit/s, all bytes (HTTP, records) {:.1} kbit/s; the paper's Table 1: FAPs 0.3 (visemes) / 2-6 (low-level) kbit/s, audio 13 kbit/s (GSM 6.10)",
        kbit(fba),
        kbit(audio),
        kbit(wire),
    );
}

/// A `/live` session of the espeak plugin, read to its end: whether it
/// ended with its `E` record.
fn live_session(addr: SocketAddr, text: &str) -> Result<bool> {
    let url = format!("ws://{addr}/live?source=fap-espeak");
    let (mut ws, _) = tungstenite::connect(url).context("a /live session")?;
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(60)))?;
    }
    let config = serde_json::json!({ "text": text });
    ws.send(tungstenite::Message::Text(config.to_string().into()))?;
    let mut ended = false;
    loop {
        match ws.read() {
            Ok(tungstenite::Message::Binary(b)) => {
                if b.first() == Some(&TAG_END) {
                    ended = true;
                }
            }
            Ok(tungstenite::Message::Close(_)) | Err(_) => return Ok(ended),
            Ok(_) => {}
        }
    }
}

/// The status of a whole answer read off `s` (0: none came), and whether
/// it carried `Retry-After`.
fn status_of(mut s: TcpStream) -> (u16, bool) {
    let _ = s.set_read_timeout(Some(Duration::from_secs(30)));
    let mut all = Vec::new();
    let _ = s.read_to_end(&mut all);
    let head = String::from_utf8_lossy(&all).to_ascii_lowercase();
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (status, head.contains("\r\nretry-after: 1\r\n"))
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(8);
    let rounds: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(3);
    let audio: &'static str = match args.next().as_deref() {
        None | Some("opus") => "opus",
        Some("wav") => "wav",
        Some(other) => bail!("audio {other}: give opus or wav"),
    };
    if n == 0 || n > 64 || rounds == 0 || rounds > 20 {
        bail!("give 1..=64 streams and 1..=20 rounds");
    }
    let dir = std::env::temp_dir().join(format!("facekit-serve-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let mut config = facekit_server::Config::new(dir.clone());
    config.addr = "127.0.0.1:0".parse()?;
    config.limits.max_streams = n;
    // Room for the streams and the limit checks' own connections.
    let max_connections = n + 8;
    config.limits.max_connections = max_connections;
    let server = facekit_server::Server::bind(config)?;
    let addr = server.local_addr();
    let stop = server.stop_handle();
    let thread = std::thread::spawn(move || server.run());
    println!("say_load: {n} concurrent POST /say streams x {rounds} rounds on {addr}");
    let t0 = Instant::now();
    let deadline = Instant::now() + Duration::from_secs(600);
    for (label, still) in [("say", false), ("say, mouth only", true)] {
        let mut ok = Vec::new();
        let mut failed = Vec::new();
        for round in 0..rounds {
            if Instant::now() > deadline {
                println!("{label}: stopped at the time bound after {round} rounds");
                break;
            }
            for r in run_round(addr, n, round, still, audio, t0) {
                match r {
                    Ok(m) => ok.push(m),
                    Err(e) => failed.push(e.to_string()),
                }
            }
        }
        let kind = if audio == "opus" {
            "Opus records, 16 kHz mono, 12 kbit/s asked"
        } else {
            "16-bit PCM WAV"
        };
        report(label, &ok, kind);
        println!("{label}: dropped or failed: {} {failed:?}", failed.len());
    }
    // Streams past the limit: N /live sessions hold every place (paced in
    // real time, about 4 s each), and N POST /say past them are refused.
    let lives: Vec<_> = (0..n)
        .map(|i| {
            let text = TEXTS[i % TEXTS.len()];
            std::thread::spawn(move || live_session(addr, text))
        })
        .collect();
    // Until every session holds its place (a session takes it before its
    // upgrade is answered).
    let held_from = Instant::now();
    let refused_by = |body: &str| -> Result<(u16, bool)> {
        let mut s = TcpStream::connect(addr)?;
        write!(
            s,
            "POST /say HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )?;
        Ok(status_of(s))
    };
    std::thread::sleep(Duration::from_millis(500));
    let extra: Vec<(u16, bool)> = (0..n)
        .map(|_| refused_by(r#"{"text": "one more"}"#).unwrap_or((0, false)))
        .collect();
    let refused_streams = extra.iter().filter(|(s, r)| *s == 503 && *r).count();
    let asked_in = held_from.elapsed();
    let lives_ended = lives
        .into_iter()
        .map(|h| h.join().map(|r| r.unwrap_or(false)).unwrap_or(false))
        .filter(|ok| *ok)
        .count();
    let after = say(addr, r#"{"text": "And now?"}"#, t0).is_ok();
    println!(
        "limit: {n} /live sessions held, {n} POST /say past them (the last answered {:.2} s after the sessions opened): {refused_streams} answered 503 with Retry-After (statuses {:?}); the sessions ended with E: {lives_ended}/{n}; a /say after them: {}",
        asked_in.as_secs_f64(),
        extra.iter().map(|e| e.0).collect::<Vec<_>>(),
        if after { "served" } else { "FAILED" }
    );
    // Connections past the limit: max_connections idle ones (no request
    // yet: each holds its place until its head deadline), then as many
    // again, each answered 503 at its accept.
    let idle: Vec<TcpStream> = (0..max_connections)
        .filter_map(|_| TcpStream::connect(addr).ok())
        .collect();
    std::thread::sleep(Duration::from_millis(200));
    let past: Vec<_> = (0..max_connections)
        .filter_map(|_| TcpStream::connect(addr).ok())
        .map(|s| std::thread::spawn(move || status_of(s)))
        .collect();
    let past: Vec<(u16, bool)> = past
        .into_iter()
        .map(|h| h.join().unwrap_or((0, false)))
        .collect();
    let refused_connections = past.iter().filter(|(s, r)| *s == 503 && *r).count();
    println!(
        "limit: {} idle connections held, {} past them: {refused_connections} answered 503 with Retry-After, {} otherwise",
        idle.len(),
        past.len(),
        past.len() - refused_connections
    );
    drop(idle);
    stop.stop();
    let _ = thread.join();
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
