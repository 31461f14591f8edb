//! facekit-server over real loopback sockets: files under the confined-path
//! rule, streams that decode, the limits, and `/say` and `/live` with the
//! real espeak-ng plugin.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use facekit_server::stream::{
    Format, StreamOptions, TAG_AUDIO, TAG_END, TAG_FBA, TAG_META, decodable_prefix, pump,
    split_records,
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

/// The face a frame shows: the weight of each viseme (in 63rds, from FAP
/// 1's selects and blend) and the low-level FAPs 3..=68 (FAPU).
fn face(f: &FapFrame) -> ([f64; 15], [f64; 66]) {
    let mut w = [0.0; 15];
    let v = &f.viseme;
    let b = f64::from(v.blend.min(63));
    w[usize::from(v.select1.min(14))] += b;
    w[usize::from(v.select2.min(14))] += 63.0 - b;
    let low = std::array::from_fn(|k| f64::from(f.get(k + 3).unwrap_or(0.0)));
    (w, low)
}

/// The face a player interpolating linearly between the frames `sent`
/// shows at `time_us` (as facekit's timeline does).
fn shown(sent: &[FapFrame], time_us: i64) -> ([f64; 15], [f64; 66]) {
    let after = sent.partition_point(|f| f.time_us < time_us);
    match (after.checked_sub(1).map(|b| &sent[b]), sent.get(after)) {
        (_, Some(a)) if a.time_us == time_us => face(a),
        (Some(b), Some(a)) => {
            let t = (time_us - b.time_us) as f64 / (a.time_us - b.time_us) as f64;
            let ((wb, lb), (wa, la)) = (face(b), face(a));
            (
                std::array::from_fn(|k| wb[k] * (1.0 - t) + wa[k] * t),
                std::array::from_fn(|k| lb[k] * (1.0 - t) + la[k] * t),
            )
        }
        (Some(b), None) => face(b),
        (None, Some(a)) => face(a),
        (None, None) => ([0.0; 15], [0.0; 66]),
    }
}

fn start(limits: Limits) -> Running {
    start_with(limits, 10)
}

/// [`start`] with an intra frame every `intra_period` frames.
fn start_with(limits: Limits, intra_period: u32) -> Running {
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
    config.intra_period = intra_period;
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
    // ... every prefix at a group border decodes, to the frames sent (the
    // stream leaves out those a player interpolating shows exactly) ...
    let decoded = fap_codec::fba::decode(&fba).unwrap();
    assert_eq!(end["frames_sent"].as_u64(), Some(decoded.len() as u64));
    // ... and the face they show is the file's at each of its frames.
    let file = std::fs::read(s._dir.path().join("faces/talk.fba")).unwrap();
    let want = fap_codec::fba::decode(&file).unwrap();
    assert_eq!(want.len(), 60);
    assert_eq!(decoded.first().map(|f| f.time_us), Some(0));
    assert_eq!(decoded.last().map(|f| f.time_us), Some(59 * 40_000));
    for w in &want {
        let (visemes, low) = shown(&decoded, w.time_us);
        let (want_visemes, want_low) = face(w);
        for v in 0..15 {
            assert!(
                (visemes[v] - want_visemes[v]).abs() < 1e-9,
                "at {} µs viseme {v}: {} shown, {} in the file",
                w.time_us,
                visemes[v],
                want_visemes[v]
            );
        }
        for (fap, (a, b)) in (3..).zip(low.iter().zip(&want_low)) {
            assert!(
                (a - b).abs() < 1e-3,
                "at {} µs FAP {fap}: {a} shown, {b} in the file",
                w.time_us
            );
        }
    }
    let half = decodable_prefix(&fba[..fba.len() / 2]).expect("a prefix that decodes");
    let early = fap_codec::fba::decode(&half).unwrap();
    assert!(!early.is_empty() && early.len() < decoded.len());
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
    assert_eq!(end["frames_sent"].as_u64(), Some(decoded.len() as u64));
    assert!(end["frames"].as_u64().unwrap() >= decoded.len() as u64);
    // The viseme each frame shows most (the selects may name a frame's two
    // visemes either way round).
    let visemes: std::collections::BTreeSet<u8> = decoded
        .iter()
        .filter(|f| f.mask.contains(1))
        .map(|f| {
            let v = &f.viseme;
            if v.blend >= 32 { v.select1 } else { v.select2 }
        })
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

/// The FBA of a viseme-only `/say` for a fixed sentence, in bytes: the
/// server codes FAP 1 with stable selects and leaves out the frames a
/// player shows exactly, which espeak-ng's track coded as given does not
/// fit in.
#[test]
fn a_mouth_only_say_fits_its_byte_bound() {
    espeak_plugin();
    // The server's own intra period (a group a second).
    let s = start_with(Limits::default(), Config::new(PathBuf::new()).intra_period);
    let (status, fba) = post(
        s.addr,
        "/say?format=fba",
        "application/json",
        r#"{"text": "Hello there. How are you today?", "voice": "en-us", "seed": 1, "blinks": false, "head_motion": false}"#,
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&fba));
    let frames = fap_codec::fba::decode(&fba).unwrap();
    let last = frames.last().expect("frames").time_us;
    facekit_test_support::note(&format!(
        "say, mouth only: {} FBA bytes, {} frames sent to {:.2} s",
        fba.len(),
        frames.len(),
        last as f64 / 1e6
    ));
    // 56 frames over 2.24 s.
    assert!(
        (2_100_000..2_400_000).contains(&last),
        "the last frame at {last} µs"
    );
    assert!(
        frames.len() < 56,
        "{} frames sent: none left out",
        frames.len()
    );
    assert!(fba.len() <= BOUND, "{} FBA bytes, over {BOUND}", fba.len());
}

/// The espeak plugin's frames for `config`, pulled to the end.
fn plugin_frames(config: &str) -> Vec<FapFrame> {
    use fap_source::FapSource as _;
    let mut source = fap_plugin_host::load(facekit_server::SAY_PLUGIN, config).unwrap();
    let mut frames = Vec::new();
    loop {
        match source.pull().unwrap() {
            fap_source::Pull::Frame(f) => frames.push(f),
            fap_source::Pull::Pending => std::thread::sleep(Duration::from_millis(2)),
            fap_source::Pull::End => return frames,
        }
    }
}

/// Frames pulled once, played again at 25 fps.
struct Replay<'a>(std::slice::Iter<'a, FapFrame>);

impl fap_source::FapSource for Replay<'_> {
    fn info(&self) -> fap_source::StreamInfo {
        fap_source::StreamInfo {
            fps_num: 25,
            fps_den: 1,
            duration_us: None,
        }
    }
    fn pull(&mut self) -> Result<fap_source::Pull, fap_source::SourceError> {
        Ok(self
            .0
            .next()
            .map_or(fap_source::Pull::End, |f| fap_source::Pull::Frame(*f)))
    }
}

/// `frames` coded as a server stream with `options`: the FBA bytes and
/// the end record.
fn coded(frames: &[FapFrame], options: &StreamOptions) -> (Vec<u8>, serde_json::Value) {
    let mut fba = Vec::new();
    let mut end = serde_json::Value::Null;
    let mut source = Replay(frames.iter());
    pump(
        &mut source,
        None,
        Format::Records,
        options,
        &mut |tag, bytes| {
            match tag {
                TAG_FBA => fba.extend_from_slice(bytes),
                TAG_END => end = serde_json::from_slice(bytes).unwrap(),
                _ => {}
            }
            Ok(())
        },
    )
    .unwrap();
    (fba, end)
}

/// The server's FBA coding (stable selects, frames shown exactly left out)
/// against the same frames coded as given: fewer bytes, fewer frames, the
/// same face at every frame of the stream.
#[test]
fn the_servers_coding_shows_the_same_face_in_fewer_bytes() {
    espeak_plugin();
    for blinks in [false, true] {
        let config = serde_json::json!({
            "text": "The quick brown fox jumps over the lazy dog.", "voice": "en-us",
            "seed": 2, "fps": 25, "blinks": blinks, "head_motion": blinks,
        });
        let frames = plugin_frames(&config.to_string());
        let as_given = StreamOptions {
            stable_selects: false,
            skip_within: None,
            ..StreamOptions::default()
        };
        let (given, given_end) = coded(&frames, &as_given);
        let (ours, end) = coded(&frames, &StreamOptions::default());
        let given = fap_codec::fba::decode(&given).unwrap();
        let sent = fap_codec::fba::decode(&ours).unwrap();
        facekit_test_support::note(&format!(
            "blinks {blinks}: {} frames, FBA as given {} bytes, the server's {} bytes in {} frames",
            frames.len(),
            given_end["fba_bytes"],
            end["fba_bytes"],
            sent.len()
        ));
        assert_eq!(end["frames"].as_u64(), Some(frames.len() as u64));
        assert_eq!(end["frames_sent"].as_u64(), Some(sent.len() as u64));
        assert_eq!(given.len(), frames.len());
        assert!(
            end["fba_bytes"].as_u64() < given_end["fba_bytes"].as_u64(),
            "blinks {blinks}: {} bytes, as given {}",
            end["fba_bytes"],
            given_end["fba_bytes"]
        );
        for g in &given {
            let ((want_v, want_low), (v, low)) = (face(g), shown(&sent, g.time_us));
            let off = v.iter().zip(&want_v).map(|(a, b)| (a - b).abs());
            assert!(
                off.fold(0.0, f64::max) < 1e-9,
                "blinks {blinks}: at {} µs visemes {v:?} shown, {want_v:?} as given",
                g.time_us
            );
            for (fap, (a, b)) in (3..).zip(low.iter().zip(&want_low)) {
                assert!(
                    (a - b).abs() < 1e-3,
                    "blinks {blinks}: at {} µs FAP {fap}: {a} shown, {b} as given",
                    g.time_us
                );
            }
        }
    }
}

/// What the FBA of the mouth-only "Hello there. How are you today?" may
/// take at the server's intra period: 175 bytes measured (0.64 kbit/s;
/// the first utterance of a process, later ones differ a little as
/// espeak-ng's state carries over: 170 in the bitrates example), 196 for
/// the same frames coded as given.
const BOUND: usize = 190;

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
