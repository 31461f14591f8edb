//! Streams cut short: a source that fails after the answer started ends
//! with its `X` record and no last chunk (a client sees it was cut), and a
//! client that stops reading loses its stream after the write timeout,
//! which frees the stream's place.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use facekit_server::Limits;
use facekit_server::stream::{TAG_ERROR, TAG_META, split_records};

use super::{get, start};

/// The payload of a chunked answer's body as far as it came, and whether
/// its last chunk (`0\r\n\r\n`) came.
fn chunks(body: &[u8]) -> (Vec<u8>, bool) {
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(line) = body[at..].windows(2).position(|w| w == b"\r\n") {
        let size = std::str::from_utf8(&body[at..at + line]).expect("a chunk size");
        let len = usize::from_str_radix(size, 16).expect("a hex chunk size");
        if len == 0 {
            return (out, true);
        }
        let start = at + line + 2;
        if body.len() < start + len {
            out.extend_from_slice(&body[start..]);
            break;
        }
        out.extend_from_slice(&body[start..start + len]);
        at = start + len + 2;
        if at > body.len() {
            break;
        }
    }
    (out, false)
}

/// Reads from `s` until the answer's head is in, returning its status and
/// the body bytes that came with it.
fn head_of(s: &mut TcpStream) -> (u16, Vec<u8>) {
    let mut got = Vec::new();
    let mut buf = [0u8; 256];
    loop {
        if let Some(end) = got.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&got[..end]).to_string();
            let status = head.split(' ').nth(1).and_then(|s| s.parse().ok());
            return (status.expect("a status"), got[end + 4..].to_vec());
        }
        let n = s.read(&mut buf).expect("the answer's head");
        assert!(n > 0, "closed before the head");
        got.extend_from_slice(&buf[..n]);
    }
}

#[test]
fn a_stream_failing_after_its_start_ends_with_x_and_no_last_chunk() {
    // talk.fba has 60 frames: the 21st is over this limit, after the
    // first groups went out.
    let s = start(Limits {
        max_stream_frames: 20,
        ..Limits::default()
    });
    let mut c = TcpStream::connect(s.addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    c.write_all(b"GET /streams/talk.fba?audio=wav HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .unwrap();
    let (status, mut body) = head_of(&mut c);
    assert_eq!(status, 200);
    let _ = c.read_to_end(&mut body);
    let (payload, last_chunk) = chunks(&body);
    assert!(!last_chunk, "a failed stream must not end like a whole one");
    let (records, rest) = split_records(&payload);
    assert!(rest.is_empty(), "{} bytes past the last record", rest.len());
    assert_eq!(records.first().map(|r| r.0), Some(TAG_META));
    let (tag, x) = *records.last().unwrap();
    assert_eq!(tag, TAG_ERROR, "the last record is the error");
    let x: serde_json::Value = serde_json::from_slice(x).unwrap();
    assert!(
        x["error"].as_str().unwrap().contains("limit of 20 frames"),
        "{x}"
    );
}

#[test]
fn a_client_that_stops_reading_is_cut_off_and_frees_its_stream() {
    let s = start(Limits {
        max_streams: 1,
        io_timeout: Duration::from_millis(500),
        ..Limits::default()
    });
    let root = s._dir.path().join("faces");
    // 19 MB of sound (10 minutes at 16 kHz): more than loopback's socket
    // buffers and the server's channel hold together (a few MB).
    let pcm = vec![1000i16; 16_000 * 600];
    let wav = facekit_io::video::wav_bytes(16_000, 1, &pcm);
    std::fs::write(root.join("big.wav"), &wav).unwrap();
    std::fs::copy(root.join("talk.fba"), root.join("big.fba")).unwrap();
    let mut stalled = TcpStream::connect(s.addr).unwrap();
    stalled
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    stalled
        .write_all(b"GET /streams/big.fba?format=wav HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .unwrap();
    // The stream has its place once its head came; then this client reads
    // nothing more for a while.
    let (status, mut body) = head_of(&mut stalled);
    assert_eq!(status, 200);
    let started = Instant::now();
    loop {
        let (status, answer) = get(s.addr, "/streams/talk.fba?format=fba");
        if status == 200 {
            break;
        }
        assert_eq!(status, 503, "{}", String::from_utf8_lossy(&answer));
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the stalled stream kept its place"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // What the stalled client gets now is what was on its way: not all.
    let _ = stalled.read_to_end(&mut body);
    let (payload, last_chunk) = chunks(&body);
    assert!(!last_chunk);
    assert!(
        payload.len() < wav.len(),
        "{} of {} bytes",
        payload.len(),
        wav.len()
    );
}
