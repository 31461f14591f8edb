//! One connection: its request read and checked at the edge, then the
//! small handler of its path.

use std::io::Write;
use std::net::TcpStream;
use std::time::Duration;

use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::FapFrame;

use crate::error::{RequestError, quote};
use crate::files::{self, STREAM_EXTENSIONS};
use crate::http::{self, Chunked, Request};
use crate::stream::{self, AudioCoding, Format, StreamOptions};
use crate::{SAY_PLUGIN, Shared, Slot};

/// Serves one connection and closes it.
pub(crate) fn connection(mut stream: TcpStream, shared: &Shared) {
    let limits = &shared.config.limits;
    let _ = stream.set_write_timeout(Some(limits.io_timeout));
    let _ = stream.set_nodelay(true);
    let Some(_slot) = Slot::take(&shared.connections, limits.max_connections) else {
        let _ = stream.set_write_timeout(Some(Duration::from_secs(1)));
        let _ = http::respond_error(
            &mut stream,
            &RequestError::Busy {
                what: "connections",
                limit: limits.max_connections,
            },
        );
        lingering_close(stream);
        return;
    };
    let request = match http::read_request(&mut stream, limits) {
        Ok(Some(r)) => r,
        Ok(None) => return,
        Err(e) => {
            let _ = http::respond_error(&mut stream, &e);
            lingering_close(stream);
            return;
        }
    };
    if let Err(e) = route(&mut stream, request, shared) {
        let _ = http::respond_error(&mut stream, &e);
    }
}

/// Closes a connection whose request was not read to its end, after an
/// error answer: closing a socket with unread bytes makes the kernel send a
/// reset, which may reach the client before it has read the answer and
/// discard it (a 503 arrived as "connection reset" under load). So the
/// sending side is shut first and what the client still sends is read and
/// dropped, for at most half a second and 64 KiB.
fn lingering_close(mut stream: TcpStream) {
    use std::io::Read;
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let deadline = std::time::Instant::now() + Duration::from_millis(500);
    let mut sink = [0u8; 4096];
    let mut drained = 0usize;
    while drained < 64 * 1024 {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        if left.is_zero() || stream.set_read_timeout(Some(left)).is_err() {
            break;
        }
        match stream.read(&mut sink) {
            Ok(0) | Err(_) => break,
            Ok(n) => drained += n,
        }
    }
}

fn route(stream: &mut TcpStream, req: Request, shared: &Shared) -> Result<(), RequestError> {
    check_host(&req, shared)?;
    let method = req.method.as_str();
    let path = req.path.clone();
    let only = |m: &str| {
        if method == m {
            Ok(())
        } else {
            Err(RequestError::MethodNotAllowed {
                method: quote(method),
                path: quote(&path),
            })
        }
    };
    let sent = |r: std::io::Result<()>| {
        // The client went away: nothing more to say to it.
        let _ = r;
        Ok(())
    };
    match path.as_str() {
        "/" => {
            only("GET")?;
            sent(http::respond(
                stream,
                302,
                "text/plain",
                &[("Location", "/demo/index.html")],
                b"",
            ))
        }
        "/faces" => {
            only("GET")?;
            sent(listing(stream, shared, crate::MODEL_EXTENSIONS))
        }
        "/streams" => {
            only("GET")?;
            sent(listing(stream, shared, STREAM_EXTENSIONS))
        }
        "/say" => {
            only("POST")?;
            say(stream, &req, shared)
        }
        "/live" => {
            only("GET")?;
            crate::live::live(stream, &req, shared)
        }
        p if p.starts_with("/faces/") => {
            only("GET")?;
            let rel = &p["/faces/".len()..];
            let bytes = shared.folder.read(rel)?;
            sent(http::respond(
                stream,
                200,
                files::content_type(rel),
                &[],
                &bytes,
            ))
        }
        p if p.starts_with("/streams/") => {
            only("GET")?;
            file_stream(stream, &req, &p["/streams/".len()..], shared)
        }
        p if ["/pkg/", "/demo/", "/js/"].iter().any(|x| p.starts_with(x)) => {
            only("GET")?;
            let web = shared
                .web
                .as_ref()
                .ok_or_else(|| RequestError::NotFound(quote(p)))?;
            let (dir, rel) = p[1..].split_once('/').unwrap_or((&p[1..], ""));
            let folder = files::Folder::new(&web.join(dir), shared.config.limits.max_file_bytes)
                .map_err(|_| RequestError::NotFound(quote(p)))?;
            let bytes = folder.read(rel)?;
            sent(http::respond(
                stream,
                200,
                files::content_type(rel),
                &[],
                &bytes,
            ))
        }
        p => Err(RequestError::NotFound(quote(p))),
    }
}

/// On a loopback address, only loopback names may be the `Host`: a page
/// elsewhere whose name resolves to 127.0.0.1 (DNS rebinding) is refused.
fn check_host(req: &Request, shared: &Shared) -> Result<(), RequestError> {
    if !crate::is_loopback(&shared.addr) {
        return Ok(());
    }
    let Some(host) = req.header("host") else {
        // HTTP/1.0 clients send none; they reach loopback from this machine.
        return Ok(());
    };
    let name = match host.strip_prefix('[') {
        Some(v6) => v6.split(']').next().unwrap_or(""),
        None => host.rsplit_once(':').map_or(host, |(n, _)| n),
    };
    let name = name.to_ascii_lowercase();
    let loopback = name == "localhost"
        || name.ends_with(".localhost")
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback());
    if loopback {
        Ok(())
    } else {
        Err(RequestError::Forbidden(format!(
            "Host {} is not this loopback server",
            quote(host)
        )))
    }
}

fn listing(stream: &mut TcpStream, shared: &Shared, ext: &[&str]) -> std::io::Result<()> {
    let list: Vec<serde_json::Value> = shared
        .folder
        .list(ext)
        .into_iter()
        .map(|(name, bytes)| serde_json::json!({ "name": name, "bytes": bytes }))
        .collect();
    let body = serde_json::Value::Array(list).to_string();
    http::respond(stream, 200, "application/json", &[], body.as_bytes())
}

fn format_of(name: Option<&str>) -> Result<Format, RequestError> {
    match name {
        None => Ok(Format::Records),
        Some(n) => Format::parse(n).ok_or_else(|| {
            RequestError::BadInput(format!("format {}: give records, fba or wav", quote(n)))
        }),
    }
}

/// The `audio` parameter: `opus` or `wav`; without it Opus when libopus
/// is here (the page asks `wav` when it has no WebCodecs decoder).
fn audio_of(name: Option<&str>) -> Result<AudioCoding, RequestError> {
    let opus_here = || facekit_opus::available().is_ok();
    match name {
        None if opus_here() => Ok(AudioCoding::Opus),
        None => Ok(AudioCoding::Wav),
        Some(n) => match AudioCoding::parse(n) {
            Some(AudioCoding::Opus) if !opus_here() => Err(RequestError::Unavailable(
                "Opus is not available on this server (libopus0 is not installed): ask audio=wav"
                    .into(),
            )),
            Some(a) => Ok(a),
            None => Err(RequestError::BadInput(format!(
                "audio {}: give opus or wav",
                quote(n)
            ))),
        },
    }
}

/// Streams `source` as `format` on a chunked answer.
fn send_stream(
    stream: &mut TcpStream,
    source: &mut dyn FapSource,
    wav: Option<Vec<u8>>,
    (format, audio): (Format, AudioCoding),
    shared: &Shared,
    slot: Slot<'_>,
) -> Result<(), RequestError> {
    if format == Format::Wav && wav.is_none() {
        return Err(RequestError::NotFound("this stream has no sound".into()));
    }
    let options = StreamOptions {
        intra_period: shared.config.intra_period,
        max_frames: shared.config.limits.max_stream_frames,
        audio,
        ..StreamOptions::default()
    };
    let mut out = match Chunked::start(stream, format.content_type(), &[]) {
        Ok(c) => c,
        Err(_) => return Ok(()),
    };
    let mut send = |tag: u8, bytes: &[u8]| match format {
        Format::Records => out.send(&stream::record(tag, bytes)),
        _ => out.send(bytes),
    };
    match stream::pump(source, wav, format, &options, &mut send) {
        // Ended in-band (an X record) or the client left: the answer is
        // closed without its last chunk, so a client sees it was cut.
        Err(_) => Ok(()),
        Ok(_) => {
            // The stream's place is free before the client reads the end,
            // so a client that asks again at once is not refused.
            drop(slot);
            let _ = out.finish();
            Ok(())
        }
    }
}

fn stream_slot(shared: &Shared) -> Result<Slot<'_>, RequestError> {
    Slot::take(&shared.streams, shared.config.limits.max_streams).ok_or(RequestError::Busy {
        what: "streams",
        limit: shared.config.limits.max_streams,
    })
}

/// `GET /streams/PATH`: a .fap or .fba file of the folder, coded as FBA on
/// the fly, with `PATH`'s `.wav` beside it when there is one.
fn file_stream(
    stream: &mut TcpStream,
    req: &Request,
    rel: &str,
    shared: &Shared,
) -> Result<(), RequestError> {
    let format = format_of(req.query("format"))?;
    let audio = audio_of(req.query("audio"))?;
    let lower = rel.to_ascii_lowercase();
    let is_fba = lower.ends_with(".fba");
    if !is_fba && !lower.ends_with(".fap") {
        return Err(RequestError::NotFound(format!(
            "{}: a stream is a .fap or .fba file",
            quote(rel)
        )));
    }
    let bytes = shared.folder.read(rel)?;
    let wav_name = format!("{}.wav", &rel[..rel.len() - 4]);
    let wav = shared.folder.read(&wav_name).ok();
    let mut source = FileFrames::new(bytes, is_fba, rel)?;
    let slot = stream_slot(shared)?;
    send_stream(stream, &mut source, wav, (format, audio), shared, slot)
}

/// The frames of a .fap or .fba file held in memory, as a source (the
/// file was read through the confined-path rule, so the path-opening
/// `FapFileSource` is not used).
struct FileFrames {
    frames: std::vec::IntoIter<FapFrame>,
    fps: (u32, u32),
    duration_us: Option<i64>,
}

impl FileFrames {
    fn new(bytes: Vec<u8>, is_fba: bool, name: &str) -> Result<FileFrames, RequestError> {
        let bad =
            |e: &dyn std::fmt::Display| RequestError::BadInput(format!("{}: {e}", quote(name)));
        let (frames, fps) = if is_fba {
            let mut d = fap_codec::fba::Decoder::new(bytes.as_slice()).map_err(|e| bad(&e))?;
            let mut frames = Vec::new();
            while let Some(f) = d.next_frame().map_err(|e| bad(&e))? {
                frames.push(f);
            }
            let fps = d
                .params()
                .map(|p| (p.fps_num, p.fps_den))
                .unwrap_or((25, 1));
            (frames, fps)
        } else {
            let mut r = fap_codec::text::FapFileReader::new(std::io::Cursor::new(bytes))
                .map_err(|e| bad(&e))?;
            let fps = StreamInfo::fps_fraction(r.header().fps).unwrap_or((25, 1));
            let mut frames = Vec::new();
            for f in r.by_ref() {
                frames.push(f.map_err(|e| bad(&e))?);
            }
            (frames, fps)
        };
        let duration_us = frames.last().map(|f| f.time_us);
        Ok(FileFrames {
            frames: frames.into_iter(),
            fps,
            duration_us,
        })
    }
}

impl FapSource for FileFrames {
    fn info(&self) -> StreamInfo {
        StreamInfo {
            fps_num: self.fps.0,
            fps_den: self.fps.1,
            duration_us: self.duration_us,
        }
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        Ok(self.frames.next().map_or(Pull::End, Pull::Frame))
    }
}

/// What `POST /say` asks.
struct SayRequest {
    config: serde_json::Value,
    format: Format,
    audio: AudioCoding,
}

fn parse_say(req: &Request, shared: &Shared) -> Result<SayRequest, RequestError> {
    let limits = &shared.config.limits;
    let body = std::str::from_utf8(&req.body)
        .map_err(|_| RequestError::BadInput("the body is not UTF-8".into()))?;
    let is_json = req
        .header("content-type")
        .is_some_and(|t| t.starts_with("application/json"));
    let mut format = format_of(req.query("format"))?;
    let mut audio_name = req.query("audio").map(str::to_owned);
    let mut config = serde_json::Map::new();
    let text_key;
    if is_json {
        let v: serde_json::Value = serde_json::from_str(body).map_err(|e| {
            RequestError::BadInput(format!(
                "the body is not valid JSON: {e} (line {}, column {})",
                e.line(),
                e.column()
            ))
        })?;
        let obj = v
            .as_object()
            .ok_or_else(|| RequestError::BadInput("the body must be a JSON object".into()))?;
        text_key = match (obj.get("text"), obj.get("ssml")) {
            (Some(_), None) => "text",
            (None, Some(_)) => "ssml",
            _ => {
                return Err(RequestError::BadInput(
                    "give one of \"text\" and \"ssml\"".into(),
                ));
            }
        };
        for (k, v) in obj {
            match k.as_str() {
                "text" | "ssml" => {
                    let s = v.as_str().ok_or_else(|| {
                        RequestError::BadInput(format!("\"{k}\" must be a string"))
                    })?;
                    config.insert(k.clone(), s.into());
                }
                "voice" => {
                    let s = v.as_str().unwrap_or("");
                    let fine = !s.is_empty()
                        && s.len() <= 40
                        && s.chars()
                            .all(|c| c.is_ascii_alphanumeric() || "-_+".contains(c));
                    if !fine {
                        return Err(RequestError::BadInput(format!(
                            "voice {}: a name of letters, digits, - _ +",
                            quote(&v.to_string())
                        )));
                    }
                    config.insert(k.clone(), s.into());
                }
                "rate" | "pitch" | "seed" => {
                    if !v.is_u64() {
                        return Err(RequestError::BadInput(format!(
                            "\"{k}\" must be a whole number"
                        )));
                    }
                    config.insert(k.clone(), v.clone());
                }
                "coarticulation" | "blinks" | "head_motion" => {
                    if !v.is_boolean() {
                        return Err(RequestError::BadInput(format!(
                            "\"{k}\" must be true or false"
                        )));
                    }
                    config.insert(k.clone(), v.clone());
                }
                "format" => {
                    format = format_of(v.as_str().or(Some("?")))?;
                }
                "audio" => {
                    audio_name = Some(v.as_str().unwrap_or("?").to_owned());
                }
                other => {
                    return Err(RequestError::BadInput(format!(
                        "unknown key {}: give text or ssml, voice, rate, pitch, seed, coarticulation, blinks, head_motion, format, audio",
                        quote(other)
                    )));
                }
            }
        }
    } else {
        text_key = "text";
        config.insert("text".into(), body.into());
    }
    let text = config[text_key].as_str().unwrap_or("");
    let chars = text.chars().count();
    if chars > limits.max_text_chars {
        return Err(RequestError::TextTooLong {
            chars,
            limit: limits.max_text_chars,
        });
    }
    if text.trim().is_empty() {
        return Err(RequestError::BadInput("the text is empty".into()));
    }
    // FBA codes at most 255 frames a second; the player's rate.
    config.insert("fps".into(), 25.into());
    Ok(SayRequest {
        config: serde_json::Value::Object(config),
        format,
        audio: audio_of(audio_name.as_deref())?,
    })
}

/// A plugin host error as a request error: not installed is 503, a
/// configuration it refuses 400, the rest 500.
pub(crate) fn host_error(e: fap_plugin_host::HostError) -> RequestError {
    use fap_plugin_host::HostError as H;
    match e {
        H::NotFound { name, .. } => {
            RequestError::Unavailable(format!("the {} plugin is not installed here", quote(&name)))
        }
        H::ConfigSyntax { .. } | H::InvalidConfig { .. } => {
            RequestError::BadInput(mpeg4_fap::quote::quote_limited(&e.to_string(), 300))
        }
        e => RequestError::Source(mpeg4_fap::quote::quote_limited(&e.to_string(), 300)),
    }
}

/// The sound of a plugin's stream as a WAV file.
pub(crate) fn wav_of(source: &mut dyn FapSource, folder: &crate::files::Folder) -> Option<Vec<u8>> {
    match source.audio() {
        Ok(Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        })) => Some(facekit_io::video::wav_bytes(
            sample_rate,
            channels,
            &samples,
        )),
        // A plugin naming a file: served only from the folder's own tree.
        Ok(Some(Audio::WavPath(p))) => p
            .strip_prefix(folder.root())
            .ok()
            .and_then(|rel| folder.read(&rel.to_string_lossy()).ok()),
        _ => None,
    }
}

/// `POST /say`: the text through the espeak plugin, streamed back.
fn say(stream: &mut TcpStream, req: &Request, shared: &Shared) -> Result<(), RequestError> {
    let asked = parse_say(req, shared)?;
    let slot = stream_slot(shared)?;
    let mut source =
        fap_plugin_host::load(SAY_PLUGIN, &asked.config.to_string()).map_err(host_error)?;
    let wav = wav_of(&mut source, &shared.folder);
    send_stream(
        stream,
        &mut source,
        wav,
        (asked.format, asked.audio),
        shared,
        slot,
    )?;
    let _ = stream.flush();
    Ok(())
}
