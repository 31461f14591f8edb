//! `GET /live?source=PLUGIN`: a WebSocket that forwards a live source.
//!
//! The client's first text message is the plugin's configuration (JSON);
//! the server then sends the stream's records ([`crate::stream`]) in real
//! time, one binary message each, and closes after the `E` (or `X`)
//! record. A client that closes stops the source. Only plugins named in
//! [`crate::Config::live_plugins`] start, by name (never a path).

use std::net::TcpStream;
use std::time::{Duration, Instant};

use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};

use tungstenite::protocol::{Role, WebSocketConfig};
use tungstenite::{Message, WebSocket};

use crate::error::{RequestError, quote};
use crate::http::Request;
use crate::stream::{self, Format, StreamOptions};
use crate::{Shared, Slot};

/// An intra frame every this many frames on `/live`: a short group keeps
/// the lag small (0.2 s at 25 fps).
const LIVE_INTRA_PERIOD: u32 = 5;

pub(crate) fn live(
    stream: &mut TcpStream,
    req: &Request,
    shared: &Shared,
) -> Result<(), RequestError> {
    let limits = &shared.config.limits;
    let upgrade = req
        .header("upgrade")
        .is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
    let key = req.header("sec-websocket-key");
    let (true, Some(key)) = (upgrade, key) else {
        return Err(RequestError::BadInput(
            "/live is a WebSocket: send Upgrade: websocket".into(),
        ));
    };
    if req.header("sec-websocket-version") != Some("13") {
        return Err(RequestError::BadInput("WebSocket version 13 only".into()));
    }
    let name = req.query("source").unwrap_or(crate::SAY_PLUGIN);
    if !shared.config.live_plugins.iter().any(|p| p == name) {
        return Err(RequestError::Forbidden(format!(
            "source {}: not one this server starts (allowed: {})",
            quote(name),
            shared.config.live_plugins.join(", ")
        )));
    }
    let _slot = Slot::take(&shared.streams, limits.max_streams).ok_or(RequestError::Busy {
        what: "streams",
        limit: limits.max_streams,
    })?;
    let accept = tungstenite::handshake::derive_accept_key(key.as_bytes());
    let head = format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: {accept}\r\n\r\n"
    );
    if std::io::Write::write_all(stream, head.as_bytes()).is_err() {
        return Ok(());
    }
    let mut ws_config = WebSocketConfig::default();
    ws_config.max_message_size = Some(limits.max_body_bytes);
    ws_config.max_frame_size = Some(limits.max_body_bytes);
    let Ok(socket) = stream.try_clone() else {
        return Ok(());
    };
    let mut ws =
        WebSocket::from_partially_read(socket, req.rest.clone(), Role::Server, Some(ws_config));
    let _ = run(&mut ws, name, shared);
    let _ = ws.close(None);
    let _ = ws.flush();
    Ok(())
}

/// Why a live stream ended early (told to the client in an `X` record).
fn fail(ws: &mut WebSocket<TcpStream>, message: &str) -> Result<(), tungstenite::Error> {
    let x = serde_json::json!({ "error": message }).to_string();
    ws.send(Message::Binary(
        stream::record(stream::TAG_ERROR, x.as_bytes()).into(),
    ))
}

fn run(
    ws: &mut WebSocket<TcpStream>,
    name: &str,
    shared: &Shared,
) -> Result<(), tungstenite::Error> {
    let limits = &shared.config.limits;
    // The configuration: the first text message, within the head timeout.
    let _ = ws.get_mut().set_read_timeout(Some(limits.head_timeout));
    let config = loop {
        match ws.read() {
            Ok(Message::Text(t)) => break t.to_string(),
            Ok(Message::Close(_)) => return Ok(()),
            Ok(_) => continue,
            Err(tungstenite::Error::Io(_)) => {
                return fail(ws, "no configuration arrived in time");
            }
            Err(e) => return Err(e),
        }
    };
    if serde_json::from_str::<serde_json::Value>(&config).map_or(true, |v| !v.is_object()) {
        return fail(
            ws,
            "the first message must be the source's configuration, a JSON object",
        );
    }
    let mut source = match fap_plugin_host::load(name, &config) {
        Ok(s) => s,
        Err(e) => return fail(ws, &crate::routes::host_error(e).to_string()),
    };
    let wav = crate::routes::wav_of(&mut source, &shared.folder);
    let mut source = OnePerPeriod::new(&mut source);
    let options = StreamOptions {
        intra_period: LIVE_INTRA_PERIOD,
        paced: true,
        max_frames: u64::MAX,
        ..StreamOptions::default()
    };
    // Between frames the socket is asked, briefly, whether the client
    // closed; writes block up to the write timeout.
    let _ = ws
        .get_mut()
        .set_read_timeout(Some(Duration::from_millis(1)));
    let started = Instant::now();
    let max = Duration::from_secs(limits.max_live_seconds);
    let mut closed = false;
    let mut send = |tag: u8, bytes: &[u8]| -> std::io::Result<()> {
        let gone = |e: tungstenite::Error| std::io::Error::other(e.to_string());
        if closed || started.elapsed() > max {
            return Err(std::io::Error::other("the live stream ended"));
        }
        match ws.read() {
            Ok(Message::Close(_)) | Err(tungstenite::Error::ConnectionClosed) => {
                closed = true;
                return Err(std::io::Error::other("the client closed"));
            }
            Ok(_) | Err(tungstenite::Error::Io(_)) => {}
            Err(e) => return Err(gone(e)),
        }
        ws.send(Message::Binary(stream::record(tag, bytes).into()))
            .map_err(gone)
    };
    match stream::pump(&mut source, wav, Format::Records, &options, &mut send) {
        Ok(_) => Ok(()),
        Err(stream::StreamError::Send(_)) => Ok(()),
        // pump sent the X record itself.
        Err(_) => Ok(()),
    }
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
