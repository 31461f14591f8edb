//! Bit rates on the wire, next to the paper's Table 1 (FAPs 0.3 kbit/s
//! viseme-only, 2-6 kbit/s low-level; audio 13 kbit/s GSM 6.10).
//!
//! The server runs in this process on loopback; every figure is the bytes
//! it sent, read back off the socket and taken apart by record:
//! - every `.fap` file of the corpus (`FACEKIT_CORPUS`), as `GET
//!   /streams/NAME` (FBA coded on the fly, an intra frame a second);
//! - the corpus's espeak-ng sentence (`speech/espeak-ng`) beside a stream
//!   file, as Opus and as WAV;
//! - `POST /say` sentences through the espeak plugin, with and without
//!   blinks and head motion, as Opus and as WAV (the plugin is found on
//!   `FACEKIT_PLUGIN_PATH`: `cargo build --release -p fap-espeak --lib`
//!   and point it at `target/release`);
//! - the same sentences' frames, pulled from the plugin once, coded as the
//!   server codes a stream under each FBA setting (as given,
//!   `stable_selects`, `skip_within` 0 and 1, a longer intra period), with
//!   the face a linearly interpolating player shows against the stream
//!   coded as given.
//!
//! ```sh
//! cargo build --release -p fap-espeak --lib
//! FACEKIT_PLUGIN_PATH=target/release FACEKIT_CORPUS=../shared/corpus \
//!   cargo run --release -p facekit-server --example bitrates
//! ```

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::time::Duration;

use facekit_server::stream::{
    Format, StreamOptions, TAG_AUDIO, TAG_END, TAG_FBA, TAG_META, TAG_OPUS, pump, record,
    split_records,
};
use facekit_server::{Config, Server};
use fap_source::{FapSource, Pull, StreamInfo};

/// What one stream sent, by kind, in bytes on the wire (record heads in).
#[derive(Default)]
struct Wire {
    fba: usize,
    audio: usize,
    all: usize,
    audio_kind: String,
    frames: u64,
    /// Frames in the bitstream (the ones a player shows exactly, or within
    /// the tolerance asked, left out).
    sent: u64,
    /// The frames decoded.
    decoded: Vec<mpeg4_fap::FapFrame>,
    duration_s: f64,
    sound_s: f64,
    /// FAPs a frame carries, the most of any frame (2: visemes and
    /// expressions only).
    faps: usize,
}

fn exchange(addr: SocketAddr, request: &str) -> Vec<u8> {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut all = Vec::new();
    let _ = s.read_to_end(&mut all);
    all
}

/// The body of a chunked answer (the records), with the status checked.
fn body(answer: &[u8], what: &str) -> Vec<u8> {
    let head_end = answer
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("an HTTP answer");
    let head = String::from_utf8_lossy(&answer[..head_end]);
    assert!(head.starts_with("HTTP/1.1 200"), "{what}: {head}");
    let mut out = Vec::new();
    let mut at = head_end + 4;
    loop {
        let le = answer[at..].windows(2).position(|w| w == b"\r\n").unwrap();
        let len =
            usize::from_str_radix(std::str::from_utf8(&answer[at..at + le]).unwrap(), 16).unwrap();
        if len == 0 {
            return out;
        }
        out.extend_from_slice(&answer[at + le + 2..at + le + 2 + len]);
        at += le + 2 + len + 2;
    }
}

fn measure(records: &[u8], what: &str) -> Wire {
    let (records, rest) = split_records(records);
    assert!(rest.is_empty(), "{what}: a record cut short");
    let mut w = Wire {
        all: records.iter().map(|r| 5 + r.1.len()).sum(),
        ..Wire::default()
    };
    let mut fba = Vec::new();
    let (mut wav_payload, mut pcm_rate) = (0usize, 0.0);
    for (tag, p) in &records {
        match *tag {
            TAG_META => {
                let m: serde_json::Value = serde_json::from_slice(p).unwrap();
                w.audio_kind = m["audio"].as_str().unwrap_or("none").to_owned();
                if let (Some(n), Some(r)) = (m["samples"].as_f64(), m["sample_rate"].as_f64()) {
                    w.sound_s = n / r;
                }
                // WAV: bytes of 16-bit samples a second.
                pcm_rate = m["sample_rate"].as_f64().unwrap_or(0.0)
                    * m["channels"].as_f64().unwrap_or(1.0)
                    * 2.0;
            }
            TAG_FBA => {
                w.fba += 5 + p.len();
                fba.extend_from_slice(p);
            }
            TAG_AUDIO => {
                w.audio += 5 + p.len();
                wav_payload += p.len();
            }
            TAG_OPUS => w.audio += 5 + p.len(),
            TAG_END => {
                let e: serde_json::Value = serde_json::from_slice(p).unwrap();
                w.frames = e["frames"].as_u64().unwrap_or(0);
                w.sent = e["frames_sent"].as_u64().unwrap_or(0);
                w.duration_s = e["duration_s"].as_f64().unwrap_or(0.0);
            }
            t => panic!("{what}: record {}", t as char),
        }
    }
    if wav_payload > 44 && pcm_rate > 0.0 {
        w.sound_s = (wav_payload - 44) as f64 / pcm_rate;
    }
    let frames = fap_codec::fba::decode(&fba).expect("the FBA decodes");
    assert_eq!(
        frames.len() as u64,
        w.sent,
        "{what}: frames decoded and sent"
    );
    w.faps = frames
        .iter()
        .map(|f| f.mask.iter().count())
        .max()
        .unwrap_or(0);
    w.decoded = frames;
    w
}

/// What a player shows of frame `f`: the weight of each viseme (63rds)
/// and expression (63rds), then every low-level FAP (FAPU).
fn face(f: &mpeg4_fap::FapFrame) -> Vec<f64> {
    let mut out = vec![0.0; 15 + 7 + 66];
    let v = &f.viseme;
    let b = f64::from(v.blend.min(63));
    out[usize::from(v.select1.min(14))] += b;
    out[usize::from(v.select2.min(14))] += 63.0 - b;
    let e = &f.expression;
    out[15 + usize::from(e.select1.min(6))] += f64::from(e.intensity1.min(63));
    out[15 + usize::from(e.select2.min(6))] += f64::from(e.intensity2.min(63));
    for n in 3..=68 {
        out[15 + 7 + n - 3] = f64::from(f.get(n).unwrap_or(0.0));
    }
    out
}

/// The face a player interpolating linearly between the frames `sent`
/// shows at `time_us`, as facekit's timeline does (a FAP a frame leaves
/// out holds its value: these streams keep one mask).
fn shown(sent: &[mpeg4_fap::FapFrame], time_us: i64) -> Vec<f64> {
    let after = sent.partition_point(|f| f.time_us < time_us);
    match (after.checked_sub(1).map(|b| &sent[b]), sent.get(after)) {
        (_, Some(a)) if a.time_us == time_us => face(a),
        (Some(b), Some(a)) => {
            let t = (time_us - b.time_us) as f64 / (a.time_us - b.time_us) as f64;
            let (fb, fa) = (face(b), face(a));
            fb.iter()
                .zip(&fa)
                .map(|(x, y)| x * (1.0 - t) + y * t)
                .collect()
        }
        (Some(b), None) => face(b),
        (None, Some(a)) => face(a),
        (None, None) => vec![0.0; 15 + 7 + 66],
    }
}

/// The largest difference between what `sent` shows and what `given` (the
/// stream coded with every frame, as given) shows at each of its frames:
/// viseme and expression weights in 63rds, low-level FAPs in FAPU.
fn face_error(given: &[mpeg4_fap::FapFrame], sent: &[mpeg4_fap::FapFrame]) -> (f64, f64) {
    let (mut weights, mut low) = (0.0f64, 0.0f64);
    for g in given {
        let (want, got) = (face(g), shown(sent, g.time_us));
        for (k, (a, b)) in want.iter().zip(&got).enumerate() {
            if k < 22 {
                weights = weights.max((a - b).abs());
            } else {
                low = low.max((a - b).abs());
            }
        }
    }
    (weights, low)
}

fn kbit(bytes: usize, s: f64) -> f64 {
    if s > 0.0 {
        bytes as f64 * 8.0 / s / 1000.0
    } else {
        0.0
    }
}

fn row(name: &str, w: &Wire) {
    let sound = if w.sound_s > 0.0 {
        w.sound_s
    } else {
        w.duration_s
    };
    let audio = if w.audio > 0 {
        format!("{:.2} ({})", kbit(w.audio, sound), w.audio_kind)
    } else {
        "-".into()
    };
    println!(
        "| {name} | {} | {} | {:.2} | {} | {:.2} | {audio} | {:.2} |",
        w.frames,
        w.sent,
        w.duration_s,
        w.faps,
        kbit(w.fba, w.duration_s),
        kbit(w.all, w.duration_s)
    );
}

fn main() {
    let corpus = PathBuf::from(
        std::env::var_os("FACEKIT_CORPUS").unwrap_or_else(|| "../shared/corpus".into()),
    );
    let dir = tempfile::tempdir().unwrap();
    let faces = dir.path();
    let mut fap_names = Vec::new();
    for f in facekit_test_support::corpus::fap_files(&corpus) {
        let rel = f
            .strip_prefix(corpus.join("fap"))
            .unwrap()
            .to_string_lossy()
            .replace('/', "_");
        std::fs::copy(&f, faces.join(&rel)).unwrap();
        fap_names.push(rel);
    }
    // The corpus's espeak-ng sentence beside a stream of the same length
    // (its FAPs do not matter here; its sound does).
    let wav = std::fs::read(corpus.join("speech/espeak-ng/espeak_en-us_22050.wav")).unwrap();
    let pcm = facekit_opus::parse_wav(&wav).unwrap();
    let n = (pcm.duration_s() * 25.0).ceil() as i64;
    let frames: Vec<mpeg4_fap::FapFrame> = (0..n)
        .map(|k| {
            let mut f = mpeg4_fap::FapFrame {
                time_us: k * 40_000,
                ..Default::default()
            };
            f.set(3, (k * 37 % 300) as f32).unwrap();
            f
        })
        .collect();
    let fba = fap_codec::fba::Encoder::new(fap_codec::fba::EncoderConfig::default())
        .unwrap()
        .encode(&frames)
        .unwrap();
    std::fs::write(faces.join("espeak.fba"), fba).unwrap();
    std::fs::write(faces.join("espeak.wav"), &wav).unwrap();

    let (addr, stop, thread) = serve(faces, true, Some(0));
    let get = |path: &str| {
        let req = format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
        measure(&body(&exchange(addr, &req), path), path)
    };
    println!(
        "libopus: {}",
        facekit_opus::version().unwrap_or_else(|e| e.to_string())
    );
    println!();
    println!(
        "| stream | frames | sent | s | FAPs a frame (most) | FAPs kbit/s | audio kbit/s | all kbit/s |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for name in &fap_names {
        row(name, &get(&format!("/streams/{name}")));
    }
    row(
        "espeak.fba + corpus espeak-ng WAV, audio=opus",
        &get("/streams/espeak.fba?audio=opus"),
    );
    row(
        "espeak.fba + corpus espeak-ng WAV, audio=wav",
        &get("/streams/espeak.fba?audio=wav"),
    );
    let say = |addr: SocketAddr, text: &str, extra: &str, audio: &str| {
        let body_json = format!(r#"{{"text": "{text}", "voice": "en-us", "seed": 1{extra}}}"#);
        let req = format!(
            "POST /say?audio={audio} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body_json}",
            body_json.len()
        );
        let answer = exchange(addr, &req);
        if !answer.starts_with(b"HTTP/1.1 200") {
            eprintln!(
                "POST /say: {} (build fap-espeak and set FACEKIT_PLUGIN_PATH)",
                String::from_utf8_lossy(&answer[..answer.len().min(200)])
            );
            return None;
        }
        Some(measure(&body(&answer, "/say"), "/say"))
    };
    let kinds = [
        ("", "blinks, head motion"),
        (r#", "blinks": false, "head_motion": false"#, "mouth only"),
    ];
    for text in SENTENCES {
        for (extra, label) in kinds {
            for audio in ["opus", "wav"] {
                if let Some(w) = say(addr, text, extra, audio) {
                    row(&format!("say \"{text}\" ({label}), audio={audio}"), &w);
                }
            }
        }
    }
    stop.stop();
    let _ = thread.join();
    // The FAPs of /say under each coding the server can use, on the same
    // frames (the plugin's, pulled once: espeak-ng's timing differs a
    // little from one synthesis to the next), coded as the server codes a
    // stream (`stream::pump`, the records format), and the face shown
    // against the stream coded as given (every frame, the plugin's selects).
    println!();
    println!(
        "| say | coding | frames | sent | FAPs kbit/s | weights off (63rds, most) | low-level FAPs off (FAPU, most) |"
    );
    println!("|---|---|---|---|---|---|---|");
    let codings = [
        ("as given", false, None, 25),
        ("stable_selects", true, None, 25),
        (
            "stable_selects, skip_within 0 (the server's)",
            true,
            Some(0),
            25,
        ),
        ("stable_selects, skip_within 1", true, Some(1), 25),
        (
            "stable_selects, skip_within 0, intra every 250",
            true,
            Some(0),
            250,
        ),
    ];
    for text in SENTENCES {
        for (blinks, label) in [(true, "blinks, head motion"), (false, "mouth only")] {
            let config = serde_json::json!({
                "text": text, "voice": "en-us", "seed": 1, "fps": 25,
                "blinks": blinks, "head_motion": blinks,
            });
            let Some(frames) = plugin_frames(&config.to_string()) else {
                continue;
            };
            let mut given = None;
            for (coding, stable_selects, skip_within, intra_period) in codings {
                let options = StreamOptions {
                    intra_period,
                    stable_selects,
                    skip_within,
                    ..StreamOptions::default()
                };
                let mut source = Replay(frames.clone().into_iter());
                let mut records = Vec::new();
                pump(
                    &mut source,
                    None,
                    Format::Records,
                    &options,
                    &mut |tag, bytes| {
                        records.extend(record(tag, bytes));
                        Ok(())
                    },
                )
                .expect("the frames code");
                let w = measure(&records, text);
                let given = given.get_or_insert_with(|| w.decoded.clone());
                let (weights, low) = face_error(given, &w.decoded);
                println!(
                    "| \"{text}\" ({label}) | {coding} | {} | {} | {:.3} | {weights:.1} | {low:.1} |",
                    w.frames,
                    w.sent,
                    kbit(w.fba, w.duration_s),
                );
            }
        }
    }
}

/// The frames of the espeak plugin for `config`, or `None` (said why)
/// when it does not load.
fn plugin_frames(config: &str) -> Option<Vec<mpeg4_fap::FapFrame>> {
    let mut source = match fap_plugin_host::load(facekit_server::SAY_PLUGIN, config) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("the espeak plugin: {e} (build fap-espeak and set FACEKIT_PLUGIN_PATH)");
            return None;
        }
    };
    let mut frames = Vec::new();
    loop {
        match source.pull().expect("the plugin's frames") {
            Pull::Frame(f) => frames.push(f),
            Pull::Pending => std::thread::sleep(Duration::from_millis(2)),
            Pull::End => return Some(frames),
        }
    }
}

/// Frames pulled once, played again at 25 fps.
struct Replay(std::vec::IntoIter<mpeg4_fap::FapFrame>);

impl FapSource for Replay {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: 25,
            fps_den: 1,
            duration_us: None,
        }
    }
    fn pull(&mut self) -> Result<Pull, fap_source::SourceError> {
        Ok(self.0.next().map_or(Pull::End, Pull::Frame))
    }
}

const SENTENCES: [&str; 3] = [
    "Hello there. How are you today?",
    "The quick brown fox jumps over the lazy dog, and then it runs far away into the woods.",
    "He was not an ill disposed young man, unless to be rather cold hearted.",
];

/// A server of `faces` on a free loopback port, coding its FBA with
/// `stable_selects` and `skip_within`.
fn serve(
    faces: &std::path::Path,
    stable_selects: bool,
    skip_within: Option<u8>,
) -> (
    SocketAddr,
    facekit_server::StopHandle,
    std::thread::JoinHandle<()>,
) {
    let mut config = Config::new(faces.to_path_buf());
    config.addr = "127.0.0.1:0".parse().unwrap();
    config.stable_selects = stable_selects;
    config.skip_within = skip_within;
    let server = Server::bind(config).unwrap();
    let addr = server.local_addr();
    let stop = server.stop_handle();
    let thread = std::thread::spawn(move || server.run().unwrap());
    (addr, stop, thread)
}
