//! The router and its small handlers: the page, the folder's files and
//! listings, file streams and `POST /say`. A stream's source is opened and
//! pulled on tokio's blocking pool (the sources block); its records come
//! to the answer's body through a bounded channel, one HTTP chunk each, as
//! they are produced.

use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};

use axum::Extension;
use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::{Request, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};
use mpeg4_fap::FapFrame;
use tokio::sync::{mpsc, oneshot};

use crate::error::{RequestError, quote};
use crate::files::{self, STREAM_EXTENSIONS};
use crate::http::Target;
use crate::stream::{self, AudioCoding, Format, StreamOptions};
use crate::{SAY_PLUGIN, Shared, Slot};

/// Pieces a stream's producer may run ahead of its client: enough to
/// keep the socket busy, few enough that a slow client holds little.
const STREAM_PIECES: usize = 16;

type AppState = State<Arc<Shared>>;

/// Every path the server answers; the rest is 404, a known path with
/// another method 405 (both JSON, as every error).
pub(crate) fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async {
                (
                    axum::http::StatusCode::FOUND,
                    [(header::LOCATION, "/demo/index.html")],
                )
            }),
        )
        .route("/faces", get(face_list))
        .route("/faces/{*rel}", get(face_file))
        .route("/streams", get(stream_list))
        .route("/streams/{*rel}", get(file_stream))
        .route("/say", post(say))
        .route("/live", get(crate::live::live))
        .route("/pkg/{*rel}", get(web_file))
        .route("/demo/{*rel}", get(web_file))
        .route("/js/{*rel}", get(web_file))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .with_state(shared)
}

async fn not_found(Extension(target): Extension<Target>) -> RequestError {
    RequestError::NotFound(quote(&target.path))
}

async fn method_not_allowed(
    Extension(target): Extension<Target>,
    method: axum::http::Method,
) -> RequestError {
    RequestError::MethodNotAllowed {
        method: quote(method.as_str()),
        path: quote(&target.path),
    }
}

/// Runs blocking work (the folder's files, a source) on the blocking pool.
async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, RequestError> + Send + 'static,
) -> Result<T, RequestError> {
    tokio::task::spawn_blocking(work)
        .await
        .unwrap_or_else(|e| Err(RequestError::Source(format!("the work failed: {e}"))))
}

/// The part of the target after `prefix` (a route's own prefix).
fn rest<'a>(target: &'a Target, prefix: &str) -> &'a str {
    target.path.strip_prefix(prefix).unwrap_or("")
}

fn file_answer(rel: &str, bytes: Vec<u8>) -> Response {
    ([(header::CONTENT_TYPE, files::content_type(rel))], bytes).into_response()
}

async fn face_list(State(shared): AppState) -> Result<Response, RequestError> {
    listing(shared, crate::MODEL_EXTENSIONS).await
}

async fn stream_list(State(shared): AppState) -> Result<Response, RequestError> {
    listing(shared, STREAM_EXTENSIONS).await
}

async fn listing(
    shared: Arc<Shared>,
    ext: &'static [&'static str],
) -> Result<Response, RequestError> {
    let list = blocking(move || Ok(shared.folder.list(ext))).await?;
    let list: Vec<serde_json::Value> = list
        .into_iter()
        .map(|(name, bytes)| serde_json::json!({ "name": name, "bytes": bytes }))
        .collect();
    let body = serde_json::Value::Array(list).to_string();
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

/// `GET /faces/PATH`: a file of the folder.
async fn face_file(
    State(shared): AppState,
    Extension(target): Extension<Target>,
) -> Result<Response, RequestError> {
    let rel = rest(&target, "/faces/").to_string();
    let bytes = {
        let rel = rel.clone();
        blocking(move || shared.folder.read(&rel)).await?
    };
    Ok(file_answer(&rel, bytes))
}

/// `GET /pkg/*`, `/demo/*`, `/js/*`: the web player, each folder confined
/// on its own.
async fn web_file(
    State(shared): AppState,
    Extension(target): Extension<Target>,
) -> Result<Response, RequestError> {
    let p = target.path.clone();
    let web = shared
        .web
        .clone()
        .ok_or_else(|| RequestError::NotFound(quote(&p)))?;
    let (dir, rel) = p[1..].split_once('/').unwrap_or((&p[1..], ""));
    let (dir, rel) = (dir.to_string(), rel.to_string());
    let max = shared.config.limits.max_file_bytes;
    let bytes = {
        let rel = rel.clone();
        blocking(move || {
            let folder = files::Folder::new(&web.join(&dir), max)
                .map_err(|_| RequestError::NotFound(quote(&p)))?;
            folder.read(&rel)
        })
        .await?
    };
    Ok(file_answer(&rel, bytes))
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

/// One piece of a stream's answer, from its producer.
enum Piece {
    Bytes(Bytes),
    /// The stream ended well: the answer's last chunk follows.
    End,
}

/// A stream's answer body: the producer's pieces as they come. A producer
/// that stops without [`Piece::End`] (the source failed, it panicked) cuts
/// the answer: no last chunk, so that a client sees it was cut.
struct StreamBody {
    pieces: mpsc::Receiver<Piece>,
    ended: bool,
    cut: bool,
}

impl http_body::Body for StreamBody {
    type Data = Bytes;
    type Error = io::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Bytes>, io::Error>>> {
        if self.ended {
            return Poll::Ready(None);
        }
        if self.cut {
            return Poll::Ready(Some(Err(io::Error::other("the stream failed"))));
        }
        match self.pieces.poll_recv(cx) {
            Poll::Pending => Poll::Pending,
            Poll::Ready(Some(Piece::Bytes(b))) => Poll::Ready(Some(Ok(http_body::Frame::data(b)))),
            Poll::Ready(Some(Piece::End)) => {
                self.ended = true;
                Poll::Ready(None)
            }
            Poll::Ready(None) => {
                // Pending once before the error, so that hyper writes out
                // what it holds (the X record) before it drops the
                // connection for the error.
                self.cut = true;
                cx.waker().wake_by_ref();
                Poll::Pending
            }
        }
    }
}

/// What a stream's producer opens on the blocking pool: its source and
/// the WAV beside it. An error here is the answer's status.
type Opened = (Box<dyn FapSource>, Option<Vec<u8>>);

/// A stream's answer: `open` and the pump run on the blocking pool, each
/// record a chunk of the answer as soon as it is coded; `slot` is the
/// stream's place, free before the answer's last chunk (so a client that
/// asks again at once is not refused).
async fn stream_answer(
    shared: &Shared,
    (format, audio): (Format, AudioCoding),
    slot: Slot,
    open: impl FnOnce() -> Result<Opened, RequestError> + Send + 'static,
) -> Result<Response, RequestError> {
    let options = StreamOptions {
        intra_period: shared.config.intra_period,
        max_frames: shared.config.limits.max_stream_frames,
        audio,
        stable_selects: shared.config.stable_selects,
        skip_within: shared.config.skip_within,
        ..StreamOptions::default()
    };
    let (ready_tx, ready_rx) = oneshot::channel();
    let (tx, rx) = mpsc::channel(STREAM_PIECES);
    tokio::task::spawn_blocking(move || {
        let (mut source, wav) = match open() {
            Ok(o) => o,
            Err(e) => {
                let _ = ready_tx.send(Err(e));
                return;
            }
        };
        if format == Format::Wav && wav.is_none() {
            let _ = ready_tx.send(Err(RequestError::NotFound(
                "this stream has no sound".into(),
            )));
            return;
        }
        if ready_tx.send(Ok(())).is_err() {
            return;
        }
        let mut send = |tag: u8, bytes: &[u8]| -> io::Result<()> {
            let piece = match format {
                Format::Records => stream::record(tag, bytes),
                _ if bytes.is_empty() => return Ok(()),
                _ => bytes.to_vec(),
            };
            // Blocks while the client is behind; fails once the answer is
            // dropped (the client left, a write stalled, the deadline).
            tx.blocking_send(Piece::Bytes(piece.into()))
                .map_err(|_| io::Error::new(io::ErrorKind::BrokenPipe, "the client went away"))
        };
        if stream::pump(&mut *source, wav, format, &options, &mut send).is_ok() {
            drop(slot);
            let _ = tx.blocking_send(Piece::End);
        }
        // Otherwise the records format sent its X record, and the sender
        // dropped here without End cuts the answer.
    });
    match ready_rx.await {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(e),
        Err(_) => return Err(RequestError::Source("the stream could not start".into())),
    }
    let body = StreamBody {
        pieces: rx,
        ended: false,
        cut: false,
    };
    Ok((
        [(header::CONTENT_TYPE, format.content_type())],
        Body::new(body),
    )
        .into_response())
}

fn stream_slot(shared: &Shared) -> Result<Slot, RequestError> {
    Slot::take(&shared.streams, shared.config.limits.max_streams).ok_or(RequestError::Busy {
        what: "streams",
        limit: shared.config.limits.max_streams,
    })
}

/// `GET /streams/PATH`: a .fap or .fba file of the folder, coded as FBA on
/// the fly, with `PATH`'s `.wav` beside it when there is one.
async fn file_stream(
    State(shared): AppState,
    Extension(target): Extension<Target>,
) -> Result<Response, RequestError> {
    let rel = rest(&target, "/streams/").to_string();
    let format = format_of(target.query("format"))?;
    let audio = audio_of(target.query("audio"))?;
    let lower = rel.to_ascii_lowercase();
    let is_fba = lower.ends_with(".fba");
    if !is_fba && !lower.ends_with(".fap") {
        return Err(RequestError::NotFound(format!(
            "{}: a stream is a .fap or .fba file",
            quote(&rel)
        )));
    }
    let (bytes, wav) = {
        let (shared, rel) = (shared.clone(), rel.clone());
        blocking(move || {
            let bytes = shared.folder.read(&rel)?;
            let wav_name = format!("{}.wav", &rel[..rel.len() - 4]);
            Ok((bytes, shared.folder.read(&wav_name).ok()))
        })
        .await?
    };
    // Decoded on the blocking pool too (a file of up to max_file_bytes),
    // before the slot: a file that does not decode is 400, not a stream.
    let source = blocking(move || FileFrames::new(bytes, is_fba, &rel)).await?;
    let slot = stream_slot(&shared)?;
    stream_answer(&shared, (format, audio), slot, move || {
        Ok((Box::new(source) as Box<dyn FapSource>, wav))
    })
    .await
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

fn parse_say(
    body: &[u8],
    content_type: Option<&str>,
    target: &Target,
    limits: &crate::Limits,
) -> Result<SayRequest, RequestError> {
    let body = std::str::from_utf8(body)
        .map_err(|_| RequestError::BadInput("the body is not UTF-8".into()))?;
    let is_json = content_type.is_some_and(|t| t.starts_with("application/json"));
    let mut format = format_of(target.query("format"))?;
    let mut audio_name = target.query("audio").map(str::to_owned);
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
async fn say(
    State(shared): AppState,
    Extension(target): Extension<Target>,
    req: Request,
) -> Result<Response, RequestError> {
    let limits = &shared.config.limits;
    let (parts, body) = req.into_parts();
    // The body has a deadline of its own, counted from the end of the head.
    let body = tokio::time::timeout(
        limits.head_timeout,
        axum::body::to_bytes(body, limits.max_body_bytes),
    )
    .await
    .map_err(|_| RequestError::Timeout(limits.head_timeout))?
    .map_err(|e| RequestError::Malformed(format!("reading the body failed: {e}")))?;
    let content_type = parts
        .headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok());
    let asked = parse_say(&body, content_type, &target, limits)?;
    let slot = stream_slot(&shared)?;
    let config = asked.config.to_string();
    let folder = shared.folder.clone();
    stream_answer(&shared, (asked.format, asked.audio), slot, move || {
        let mut source = fap_plugin_host::load(SAY_PLUGIN, &config).map_err(host_error)?;
        let wav = wav_of(&mut source, &folder);
        Ok((Box::new(source) as Box<dyn FapSource>, wav))
    })
    .await
}
