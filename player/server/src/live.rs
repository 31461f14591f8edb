//! `GET /live?source=PLUGIN`: a WebSocket that forwards a live source.
//!
//! The client's first text message is the plugin's configuration (JSON);
//! the server then sends the stream's records ([`crate::stream`]) in real
//! time, one binary message each, and closes after the `E` (or `X`)
//! record. A client that closes stops the source. Only plugins named in
//! [`crate::Config::live_plugins`] start, by name (never a path).
//!
//! The socket is axum's (tokio-tungstenite); the plugin is loaded and
//! pulled on tokio's blocking pool, its records brought to the socket's
//! task through a bounded channel, which also watches for the client's
//! close.

use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::ws::{
    Message, WebSocket, WebSocketUpgrade, rejection::WebSocketUpgradeRejection,
};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};
use tokio::sync::mpsc;

use crate::conn::ConnectionSlot;
use crate::error::{RequestError, quote};
use crate::http::Target;
use crate::stream::{self, Format, StreamOptions};
use crate::{Shared, Slot};

/// An intra frame every this many frames on `/live`: a short group keeps
/// the lag small (0.2 s at 25 fps).
const LIVE_INTRA_PERIOD: u32 = 5;

/// Records a live source may run ahead of its socket.
const LIVE_PIECES: usize = 16;

pub(crate) async fn live(
    State(shared): State<Arc<Shared>>,
    Extension(target): Extension<Target>,
    Extension(connection): Extension<ConnectionSlot>,
    headers: HeaderMap,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, RequestError> {
    let limits = &shared.config.limits;
    let header = |name: &str| headers.get(name).and_then(|v| v.to_str().ok());
    let is_upgrade = header("upgrade").is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
    if !is_upgrade || header("sec-websocket-key").is_none() {
        return Err(RequestError::BadInput(
            "/live is a WebSocket: send Upgrade: websocket".into(),
        ));
    }
    if header("sec-websocket-version") != Some("13") {
        return Err(RequestError::BadInput("WebSocket version 13 only".into()));
    }
    let name = target
        .query("source")
        .unwrap_or(crate::SAY_PLUGIN)
        .to_string();
    if !shared.config.live_plugins.contains(&name) {
        return Err(RequestError::Forbidden(format!(
            "source {}: not one this server starts (allowed: {})",
            quote(&name),
            shared.config.live_plugins.join(", ")
        )));
    }
    let upgrade =
        upgrade.map_err(|r| RequestError::BadInput(format!("/live: {}", r.body_text())))?;
    let slot = Slot::take(&shared.streams, limits.max_streams).ok_or(RequestError::Busy {
        what: "streams",
        limit: limits.max_streams,
    })?;
    let shared = shared.clone();
    Ok(upgrade
        .max_message_size(limits.max_body_bytes)
        .max_frame_size(limits.max_body_bytes)
        .on_upgrade(move |socket| async move {
            // The session keeps the connection's place as well as the
            // stream's, though hyper has let go of the socket.
            let _connection = connection;
            session(socket, name, shared, slot).await;
        })
        .into_response())
}

/// An `X` record: why a live stream ended early.
fn error_record(message: &str) -> Bytes {
    let x = serde_json::json!({ "error": message }).to_string();
    stream::record(stream::TAG_ERROR, x.as_bytes()).into()
}

/// Sends `message` within the write timeout; `false` when the client is gone.
async fn send(socket: &mut WebSocket, message: Message, timeout: Duration) -> bool {
    matches!(
        tokio::time::timeout(timeout, socket.send(message)).await,
        Ok(Ok(()))
    )
}

async fn session(mut socket: WebSocket, name: String, shared: Arc<Shared>, slot: Slot) {
    let limits = shared.config.limits.clone();
    // The configuration: the first text message, within the head timeout.
    let deadline = tokio::time::Instant::now() + limits.head_timeout;
    let config = loop {
        match tokio::time::timeout_at(deadline, socket.recv()).await {
            Err(_) => {
                let x = error_record("no configuration arrived in time");
                send(&mut socket, Message::Binary(x), limits.io_timeout).await;
                let _ = send(&mut socket, Message::Close(None), limits.io_timeout).await;
                return;
            }
            Ok(Some(Ok(Message::Text(t)))) => break t.to_string(),
            Ok(Some(Ok(Message::Close(_))) | Some(Err(_)) | None) => return,
            Ok(Some(Ok(_))) => continue,
        }
    };
    let (tx, mut rx) = mpsc::channel::<Bytes>(LIVE_PIECES);
    let max = Duration::from_secs(limits.max_live_seconds);
    let folder = shared.folder.clone();
    let (stable_selects, skip_within) = (shared.config.stable_selects, shared.config.skip_within);
    tokio::task::spawn_blocking(move || {
        let _slot = slot;
        let give = |record: Bytes| {
            tx.blocking_send(record)
                .map_err(|_| std::io::Error::other("the client closed"))
        };
        if serde_json::from_str::<serde_json::Value>(&config).map_or(true, |v| !v.is_object()) {
            let _ = give(error_record(
                "the first message must be the source's configuration, a JSON object",
            ));
            return;
        }
        let mut source = match fap_plugin_host::load(&name, &config) {
            Ok(s) => s,
            Err(e) => {
                let _ = give(error_record(&crate::routes::host_error(e).to_string()));
                return;
            }
        };
        let wav = crate::routes::wav_of(&mut source, &folder);
        let mut source = OnePerPeriod::new(&mut source);
        let options = StreamOptions {
            intra_period: LIVE_INTRA_PERIOD,
            paced: true,
            max_frames: u64::MAX,
            stable_selects,
            skip_within,
            ..StreamOptions::default()
        };
        let started = Instant::now();
        let mut send = |tag: u8, bytes: &[u8]| -> std::io::Result<()> {
            if started.elapsed() > max {
                return Err(std::io::Error::other("the live stream ended"));
            }
            give(stream::record(tag, bytes).into())
        };
        // A failure after the start is told in the X record pump sends; a
        // client that left is nobody to tell.
        let _ = stream::pump(&mut source, wav, Format::Records, &options, &mut send);
    });
    let end = tokio::time::Instant::now() + max;
    loop {
        tokio::select! {
            record = rx.recv() => match record {
                Some(r) => {
                    if !send(&mut socket, Message::Binary(r), limits.io_timeout).await {
                        return;
                    }
                }
                // The producer is done: its E or X record went out.
                None => break,
            },
            message = socket.recv() => match message {
                // The client closed: dropping the channel stops the source
                // at its next record.
                Some(Ok(Message::Close(_)) | Err(_)) | None => return,
                Some(Ok(_)) => {}
            },
            _ = tokio::time::sleep_until(end) => break,
        }
    }
    let _ = send(&mut socket, Message::Close(None), limits.io_timeout).await;
}

/// A live source's frames, at most one on each frame of its stream's grid
/// (the nearest frame number at its fps, as the FBA encoder counts them): a
/// phone sending faster than the configured fps would otherwise put two
/// frames on one frame of the bitstream, which the encoder refuses, ending
/// the stream. The first frame on each grid frame is kept and the others
/// dropped, because waiting to see whether a newer one arrives would add a
/// frame of lag to a live stream.
struct OnePerPeriod<'a> {
    source: &'a mut dyn FapSource,
    fps: f64,
    last: Option<i64>,
}

impl<'a> OnePerPeriod<'a> {
    fn new(source: &'a mut dyn FapSource) -> OnePerPeriod<'a> {
        let fps = source.info().fps();
        OnePerPeriod {
            source,
            fps,
            last: None,
        }
    }
}

impl FapSource for OnePerPeriod<'_> {
    fn info(&self) -> StreamInfo {
        self.source.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        loop {
            match self.source.pull()? {
                Pull::Frame(f) => {
                    let number = (f.time_us as f64 * self.fps / 1e6).round() as i64;
                    if self.last.is_some_and(|last| number <= last) {
                        continue;
                    }
                    self.last = Some(number);
                    return Ok(Pull::Frame(f));
                }
                other => return Ok(other),
            }
        }
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        self.source.audio()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpeg4_fap::FapFrame;

    /// Frames at `times` (µs) from a 60 fps source, then the end.
    struct Times(Vec<i64>);

    impl FapSource for Times {
        fn info(&self) -> StreamInfo {
            StreamInfo {
                fps_num: 60,
                fps_den: 1,
                duration_us: None,
            }
        }
        fn pull(&mut self) -> Result<Pull, SourceError> {
            if self.0.is_empty() {
                return Ok(Pull::End);
            }
            Ok(Pull::Frame(FapFrame {
                time_us: self.0.remove(0),
                ..FapFrame::default()
            }))
        }
    }

    #[test]
    fn a_source_faster_than_its_fps_gives_one_frame_per_grid_frame() {
        // A phone at 120 fps into a 60 fps stream: every second packet is
        // on a grid frame already taken; a late (earlier) one is dropped too.
        let times: Vec<i64> = (0..12)
            .map(|k| k * 1_000_000 / 120)
            .chain([10_000])
            .collect();
        let mut inner = Times(times);
        let mut source = OnePerPeriod::new(&mut inner);
        let mut kept = Vec::new();
        while let Pull::Frame(f) = source.pull().unwrap() {
            kept.push(f.time_us);
        }
        let numbers: Vec<i64> = kept
            .iter()
            .map(|&t| (t as f64 * 60.0 / 1e6).round() as i64)
            .collect();
        assert!(numbers.windows(2).all(|w| w[0] < w[1]), "{kept:?}");
        assert_eq!(numbers, vec![0, 1, 2, 3, 4, 5], "{kept:?}");
    }
}
