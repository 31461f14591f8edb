//! facekit-server over real loopback sockets: files under the confined-path
//! rule, streams that decode, the limits, and `/say` and `/live` with the
//! real espeak-ng plugin.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use facekit_server::stream::{
    TAG_AUDIO, TAG_END, TAG_FBA, TAG_META, decodable_prefix, split_records,
};
use facekit_server::{Config, Limits, Server, StopHandle};
use mpeg4_fap::{FapFrame, Viseme};

/// Opus on the wire (tests/opus.rs).
mod opus;

/// Streams cut short (tests/cut.rs).
mod cut;

/// A running server of a temporary folder, stopped when dropped.
struct Running {
    addr: SocketAddr,
    stop: StopHandle,
    _dir: tempfile::TempDir,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop.stop();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn frames() -> Vec<FapFrame> {
    (0..60)
        .map(|k| {
            let mut f = FapFrame {
                time_us: k * 40_000,
                ..FapFrame::default()
            };
            f.set(3, (k * 37 % 400) as f32).unwrap();
            f.set(19, (k * 11 % 120) as f32).unwrap();
            f.mask.set(1, true);
            f.viseme = Viseme {
                select1: (k / 6 % 14 + 1) as u8,
                select2: 0,
                blend: 63,
                def: false,
            };
            f
        })
        .collect()
}

fn start(limits: Limits) -> Running {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("faces");
    std::fs::create_dir_all(root.join("sub")).unwrap();
    std::fs::write(root.join("face.wrl"), "#VRML V2.0 utf8\n").unwrap();
    std::fs::write(root.join("sub/other.glb"), b"glTF").unwrap();
    std::fs::write(dir.path().join("secret.txt"), "SECRET").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(dir.path().join("secret.txt"), root.join("link.wrl")).unwrap();
    let fba = fap_codec::fba::Encoder::new(fap_codec::fba::EncoderConfig::default())
        .unwrap()
        .encode(&frames())
        .unwrap();
    std::fs::write(root.join("talk.fba"), fba).unwrap();
    // A 200 Hz buzz in bursts of uneven length (an envelope to line up).
    let pcm: Vec<i16> = (0..16_000 * 2)
        .map(|i| {
            let on = (i / 800) % 3 != 1 && (i / 2_400) % 2 == 0 || i % 7_000 < 1_500;
            if on {
                ((i % 80) * 300 - 12_000) as i16
            } else {
                0
            }
        })
        .collect();
    std::fs::write(
        root.join("talk.wav"),
        facekit_io::video::wav_bytes(16_000, 1, &pcm),
    )
    .unwrap();
    let mut config = Config::new(root);
    config.addr = "127.0.0.1:0".parse().unwrap();
    config.limits = limits;
    config.intra_period = 10;
    let server = Server::bind(config).unwrap();
    let addr = server.local_addr();
    let stop = server.stop_handle();
    let thread = std::thread::spawn(move || server.run().unwrap());
    Running {
        addr,
        stop,
        _dir: dir,
        thread: Some(thread),
    }
}

/// Sends `raw`, reads the whole answer (the server closes after one).
fn exchange(addr: SocketAddr, raw: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    s.write_all(raw).unwrap();
    let mut all = Vec::new();
    let _ = s.read_to_end(&mut all);
    parse_answer(&all)
}

/// Status and body (chunks joined) of an HTTP answer.
fn parse_answer(all: &[u8]) -> (u16, Vec<u8>) {
    let text_end = all
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("an answer head");
    let head = String::from_utf8_lossy(&all[..text_end]).to_string();
    let status: u16 = head
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("a status");
    let mut body = all[text_end + 4..].to_vec();
    if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        let mut out = Vec::new();
        let mut at = 0;
        loop {
            let line_end = at + body[at..].windows(2).position(|w| w == b"\r\n").unwrap();
            let len = usize::from_str_radix(std::str::from_utf8(&body[at..line_end]).unwrap(), 16)
                .unwrap();
            if len == 0 {
                break;
            }
            out.extend_from_slice(&body[line_end + 2..line_end + 2 + len]);
            at = line_end + 2 + len + 2;
        }
        body = out;
    }
    (status, body)
}

fn get(addr: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    exchange(
        addr,
        format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n").as_bytes(),
    )
}

fn post(addr: SocketAddr, path: &str, content_type: &str, body: &str) -> (u16, Vec<u8>) {
    exchange(
        addr,
        format!(
            "POST {path} HTTP/1.1\r\nHost: localhost\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
        .as_bytes(),
    )
}

fn error_of(body: &[u8]) -> String {
    let v: serde_json::Value = serde_json::from_slice(body).expect("a JSON error");
    v["error"].as_str().unwrap().to_string()
}

#[test]
fn faces_are_listed_and_served() {
    let s = start(Limits::default());
    let (status, body) = get(s.addr, "/faces");
    assert_eq!(status, 200);
    let list: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    // The link is not listed (links are not followed).
    assert_eq!(names, vec!["face.wrl", "sub/other.glb"]);
    let (status, body) = get(s.addr, "/faces/sub/other.glb");
    assert_eq!((status, body.as_slice()), (200, &b"glTF"[..]));
    let (status, _) = get(s.addr, "/faces/missing.wrl");
    assert_eq!(status, 404);
}

#[test]
fn paths_never_leave_the_folder() {
    let s = start(Limits::default());
    for path in [
        "/faces/../secret.txt",
        "/faces/%2e%2e/secret.txt",
        "/faces/sub/%2E%2E/%2E%2E/secret.txt",
        "/faces//etc/passwd",
        "/faces/%2fetc%2fpasswd",
        "/faces/link.wrl",
        "/faces/..%5csecret.txt",
        "/faces/a%00b",
        "/streams/../secret.fap",
    ] {
        let (status, body) = get(s.addr, path);
        assert!(
            [400, 403, 404].contains(&status),
            "{path}: {status} {}",
            String::from_utf8_lossy(&body)
        );
        assert!(
            !String::from_utf8_lossy(&body).contains("SECRET"),
            "{path} leaked the file"
        );
    }
}

#[test]
fn malformed_and_oversize_requests_get_their_status() {
    let limits = Limits {
        max_head_bytes: 2048,
        max_body_bytes: 1000,
        max_text_chars: 50,
        ..Limits::default()
    };
    let s = start(limits);
    let cases: Vec<(Vec<u8>, u16)> = vec![
        (b"NOT HTTP AT ALL\r\n\r\n".to_vec(), 400),
        (b"GET / HTTP/2.0\r\n\r\n".to_vec(), 400),
        (b"GET http://x/ HTTP/1.1\r\n\r\n".to_vec(), 400),
        (b"GET /faces HTTP/1.1\r\nHost: evil.example\r\n\r\n".to_vec(), 403),
        (b"DELETE /faces HTTP/1.1\r\n\r\n".to_vec(), 405),
        (b"GET /nothing HTTP/1.1\r\n\r\n".to_vec(), 404),
        (
            format!("GET / HTTP/1.1\r\nX: {}\r\n\r\n", "a".repeat(5000)).into_bytes(),
            431,
        ),
        (
            b"POST /say HTTP/1.1\r\nContent-Length: 100000\r\n\r\n".to_vec(),
            413,
        ),
        (
            b"POST /say HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n0\r\n\r\n"
                .to_vec(),
            411,
        ),
        (
            b"POST /say HTTP/1.1\r\nContent-Length: abc\r\n\r\n".to_vec(),
            400,
        ),
        (
            b"POST /say HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 9\r\n\r\n{\"text\":1"
                .to_vec(),
            400,
        ),
        (
            format!(
                "POST /say HTTP/1.1\r\nContent-Length: 60\r\n\r\n{}",
                "a".repeat(60)
            )
            .into_bytes(),
            413,
        ),
        (
            b"POST /say HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 27\r\n\r\n{\"text\":\"hi\",\"voice\":\"../\"}"
                .to_vec(),
            400,
        ),
        (b"GET /live HTTP/1.1\r\n\r\n".to_vec(), 400),
        (b"GET /streams/talk.fba?format=ogg HTTP/1.1\r\n\r\n".to_vec(), 400),
        (b"GET /faces/%zz HTTP/1.1\r\n\r\n".to_vec(), 400),
    ];
    for (raw, want) in cases {
        let (status, body) = exchange(s.addr, &raw);
        let shown = String::from_utf8_lossy(&raw[..raw.len().min(60)]).to_string();
        assert_eq!(
            status,
            want,
            "{shown:?}: {}",
            String::from_utf8_lossy(&body)
        );
        assert!(!error_of(&body).is_empty());
    }
    // The server still serves after all of that.
    assert_eq!(get(s.addr, "/faces").0, 200);
}

#[test]
fn a_slow_request_is_cut_off_by_its_deadline() {
    let limits = Limits {
        head_timeout: Duration::from_millis(800),
        io_timeout: Duration::from_millis(300),
        ..Limits::default()
    };
    let s = start(limits);
    let mut c = TcpStream::connect(s.addr).unwrap();
    c.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let started = Instant::now();
    let mut got = Vec::new();
    // A byte now and then, never finishing the head.
    for b in b"GET /faces HTTP/1.1\r\nX-Slow: ".iter().cycle() {
        if c.write_all(&[*b]).is_err() {
            break;
        }
        let mut buf = [0u8; 512];
        match c.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
        // Against a hang only: the deadline is 0.8 s.
        assert!(started.elapsed() < Duration::from_secs(60), "never cut off");
    }
    let (status, body) = parse_answer(&got);
    assert_eq!(status, 408, "{}", String::from_utf8_lossy(&body));
}

#[test]
fn connections_beyond_the_limit_get_503() {
    let limits = Limits {
        max_connections: 2,
        head_timeout: Duration::from_secs(30),
        ..Limits::default()
    };
    let s = start(limits);
    // Two connections held open with half a request each.
    let hold = || {
        let mut c = TcpStream::connect(s.addr).unwrap();
        c.write_all(b"GET /faces HTTP/1.1\r\n").unwrap();
        c
    };
    let mut held = vec![hold(), hold()];
    // The server counts a connection once its thread runs, and threads run
    // in any order: a probe may take a place before a held connection does,
    // which is then the one answered 503. Such a held connection is replaced
    // until a probe finds both places taken.
    let started = Instant::now();
    loop {
        let (status, body) = get(s.addr, "/faces");
        if status == 503 {
            assert!(error_of(&body).contains("connections"));
            break;
        }
        assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
        for c in held.iter_mut() {
            if !still_open(c) {
                *c = hold();
            }
        }
        assert!(started.elapsed() < Duration::from_secs(60), "never busy");
        std::thread::sleep(Duration::from_millis(20));
    }
    for mut c in held {
        c.write_all(b"\r\n").unwrap();
        let mut all = Vec::new();
        let _ = c.read_to_end(&mut all);
        assert_eq!(parse_answer(&all).0, 200);
    }
    assert_eq!(get(s.addr, "/faces").0, 200);
}

/// Whether the server has neither answered nor closed `c`.
fn still_open(c: &TcpStream) -> bool {
    c.set_nonblocking(true).unwrap();
    let open = matches!(
        c.peek(&mut [0u8; 1]),
        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock
    );
    c.set_nonblocking(false).unwrap();
    open
}

/// The FBA bytes and the audio bytes of a records stream, checked in order.
fn records(
    body: &[u8],
) -> (
    serde_json::Value,
    Vec<u8>,
    Vec<u8>,
    serde_json::Value,
    usize,
) {
    let (records, rest) = split_records(body);
    assert!(
        rest.is_empty(),
        "{} bytes after the last record",
        rest.len()
    );
    assert_eq!(records.first().map(|r| r.0), Some(TAG_META));
    assert_eq!(records.last().map(|r| r.0), Some(TAG_END));
    let meta = serde_json::from_slice(records[0].1).unwrap();
    let end = serde_json::from_slice(records.last().unwrap().1).unwrap();
    let mut fba = Vec::new();
    let mut audio = Vec::new();
    let mut fba_records = 0;
    for (tag, payload) in &records[1..records.len() - 1] {
        match *tag {
            TAG_FBA => {
                fba.extend_from_slice(payload);
                fba_records += 1;
            }
            TAG_AUDIO => audio.extend_from_slice(payload),
            t => panic!("unexpected record {}", t as char),
        }
    }
    (meta, fba, audio, end, fba_records)
}

#[test]
fn a_file_stream_arrives_in_groups_that_decode_as_they_come() {
    let s = start(Limits::default());
    let (status, body) = get(s.addr, "/streams/talk.fba?audio=wav");
    assert_eq!(status, 200);
    let (meta, fba, audio, end, fba_records) = records(&body);
    assert_eq!(meta["audio"], "wav");
    assert_eq!(meta["sample_rate"], 16_000);
    assert_eq!(end["frames"], 60);
    // 60 frames in groups of 10: the bytes came in several pieces...
    assert!(fba_records >= 5, "{fba_records} FBA records");
    // ... every prefix at a group border decodes ...
    let decoded = fap_codec::fba::decode(&fba).unwrap();
    let want = frames();
    assert_eq!(decoded.len(), want.len());
    for (d, w) in decoded.iter().zip(&want) {
        assert_eq!(d.time_us, w.time_us);
        assert_eq!(d.viseme.select1, w.viseme.select1);
    }
    let half = decodable_prefix(&fba[..fba.len() / 2]).expect("a prefix that decodes");
    let early = fap_codec::fba::decode(&half).unwrap();
    assert!(!early.is_empty() && early.len() < want.len());
    assert_eq!(early[..], decoded[..early.len()]);
    // ... and the audio is the WAV beside it, whole.
    let wav = std::fs::read(s._dir.path().join("faces/talk.wav")).unwrap();
    assert_eq!(audio, wav);
    // The other formats: the bitstream alone, the sound alone.
    let (status, only_fba) = get(s.addr, "/streams/talk.fba?format=fba");
    assert_eq!((status, only_fba), (200, fba));
    let (status, only_wav) = get(s.addr, "/streams/talk.fba?format=wav");
    assert_eq!((status, only_wav), (200, wav));
}

/// Builds the `fap-espeak` cdylib next to this test binary (where the
/// plugin search path looks), once.
fn espeak_plugin() {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        use facekit_test_support::build;
        build::cargo_build_plugin(
            "fap-espeak-plugin",
            "fap-espeak",
            &["--lib"],
            &build::profile_dir(),
            Path::new(env!("CARGO_MANIFEST_DIR")),
        )
    });
}

#[test]
fn say_streams_visemes_and_sound() {
    espeak_plugin();
    let s = start(Limits::default());
    let (status, body) = post(
        s.addr,
        "/say?audio=wav",
        "application/json",
        r#"{"text": "Hello there, how are you today?", "voice": "en-us", "seed": 3}"#,
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    let (meta, fba, audio, end, _) = records(&body);
    assert_eq!(meta["audio"], "wav");
    assert_eq!(&audio[0..4], b"RIFF");
    assert!(audio.len() > 44 + 22_050, "{} audio bytes", audio.len());
    let decoded = fap_codec::fba::decode(&fba).unwrap();
    assert_eq!(end["frames"].as_u64(), Some(decoded.len() as u64));
    let visemes: std::collections::BTreeSet<u8> = decoded
        .iter()
        .filter(|f| f.mask.contains(1))
        .map(|f| f.viseme.select1)
        .collect();
    assert!(visemes.len() >= 4, "visemes {visemes:?}");
    // Plain text works too, and the text limit holds.
    let (status, body) = post(s.addr, "/say?format=fba", "text/plain", "Yes.");
    assert_eq!(status, 200);
    assert!(!fap_codec::fba::decode(&body).unwrap().is_empty());
    let long = "a".repeat(5000);
    let (status, _) = post(s.addr, "/say", "text/plain", &long);
    assert_eq!(status, 413);
}

#[test]
fn live_forwards_a_plugin_over_a_websocket() {
    espeak_plugin();
    let s = start(Limits::default());
    let url = format!("ws://{}/live?source=fap-espeak", s.addr);
    let (mut ws, _) = tungstenite::connect(url).expect("a WebSocket");
    ws.send(tungstenite::Message::Text(
        r#"{"text": "One two.", "blinks": false, "head_motion": false}"#.into(),
    ))
    .unwrap();
    let mut tags = Vec::new();
    let mut fba = Vec::new();
    loop {
        match ws.read() {
            Ok(tungstenite::Message::Binary(b)) => {
                let (recs, rest) = split_records(&b);
                assert!(rest.is_empty() && recs.len() == 1);
                tags.push(recs[0].0);
                if recs[0].0 == TAG_FBA {
                    fba.extend_from_slice(recs[0].1);
                }
            }
            Ok(tungstenite::Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    assert_eq!(tags.first(), Some(&TAG_META));
    assert_eq!(tags.last(), Some(&TAG_END), "{tags:?}");
    assert!(!fap_codec::fba::decode(&fba).unwrap().is_empty());
    // A plugin that is not allowed is refused before the upgrade.
    let refused = tungstenite::connect(format!("ws://{}/live?source=fap-file", s.addr));
    match refused {
        Err(tungstenite::Error::Http(r)) => assert_eq!(r.status().as_u16(), 403),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

/// Issue 15's rule "only regular files": a FIFO in the served folder (which
/// nobody writes to) is not found, at once; opening it would block the
/// request for ever.
#[cfg(unix)]
#[test]
fn a_fifo_in_the_folder_is_not_found_not_waited_on() {
    let s = start(Limits::default());
    let root = s._dir.path().join("faces");
    for name in ["pipe.wrl", "pipe.fap"] {
        let made = std::process::Command::new("mkfifo")
            .arg(root.join(name))
            .status()
            .expect("mkfifo (coreutils) runs");
        assert!(made.success());
    }
    for path in ["/faces/pipe.wrl", "/streams/pipe.fap"] {
        let (status, body) = get(s.addr, path);
        assert_eq!(status, 404, "{path}: {}", String::from_utf8_lossy(&body));
    }
}
