//! `facekit serve` as a library: a small HTTP/1.1 server for facekit's web
//! player, the face models of a folder, and animation streams, on hyper and
//! axum over a tokio runtime of its own ([`Server::run`] blocks; an async
//! caller awaits [`Server::serve`] instead).
//!
//! - `GET /` (to the demo page), `/pkg/*`, `/demo/*`, `/js/*`: the web
//!   player (`player/web`: the wasm package, its demo page, the page's
//!   modules), when [`Config::web_root`] is given.
//! - `GET /faces`: the face model files of the folder (JSON); `GET
//!   /faces/PATH`: one of them (any file of the folder, in fact: textures
//!   too).
//! - `GET /streams`: the `.fap` / `.fba` files of the folder; `GET
//!   /streams/PATH?format=records|fba|wav`: one of them coded as FBA and
//!   sent as it is produced (chunked), with the WAV file of the same name
//!   beside it alongside ([`stream`] describes the records).
//! - `POST /say` (JSON `{"text" or "ssml", "voice", "format", "rate",
//!   "pitch", "seed"}` or a plain-text body): the text spoken by the
//!   `fap-espeak` plugin (loaded at run time, never linked), its frames as
//!   FBA and its sound as Opus packets (or WAV: `?audio=wav`), streamed
//!   back ([`audio`]).
//! - `GET /live?source=PLUGIN` (WebSocket): a plugin the server allows,
//!   configured by the client's first text message (JSON), its frames sent
//!   in real time as binary messages, each one record.
//!
//! Limits ([`Limits`]): request heads and bodies bounded, the text to say
//! bounded, a deadline on each request's arrival (a slow client is cut
//! off), a write that stalls past a timeout ends the connection, a
//! deadline on the whole exchange, at most so many connections and streams
//! at once (503 beyond), files only from the folder. The sources block
//! (espeak-ng synthesis, the plugin ABI), so every stream is pulled on
//! tokio's blocking pool and its records reach the connection through a
//! bounded channel, each as it is produced. Bound to loopback unless
//! the caller binds elsewhere ([`Config::addr`]); on loopback a request
//! whose `Host` is not a loopback name is refused (DNS rebinding).
//!
//! ```no_run
//! use facekit_server::{Config, Server};
//! let server = Server::bind(Config::new("faces".into()))?;
//! println!("serving on http://{}", server.local_addr());
//! server.run()?;
//! # Ok::<(), facekit_server::ServeError>(())
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod audio;
mod conn;
mod error;
mod files;
mod http;
mod live;
mod routes;
pub mod stream;

use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

pub use error::{RequestError, ServeError};
pub use files::{MODEL_EXTENSIONS, STREAM_EXTENSIONS};

/// The plugin `POST /say` speaks through.
pub const SAY_PLUGIN: &str = "fap-espeak";

/// What the server holds to: sizes, counts and times.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Connections open at once; the next one is answered 503 and closed.
    pub max_connections: usize,
    /// Streams (`/say`, `/streams/*`, `/live`) at once; beyond, 503.
    pub max_streams: usize,
    /// Bytes of a request line and headers.
    pub max_head_bytes: usize,
    /// Bytes of a request body (by its Content-Length).
    pub max_body_bytes: usize,
    /// Characters of the text `/say` speaks.
    pub max_text_chars: usize,
    /// Bytes of a file served.
    pub max_file_bytes: u64,
    /// The time a request's head may take to arrive (and its body again).
    pub head_timeout: Duration,
    /// The longest a write may stall (a client that stops reading is cut
    /// off after this), and the grace a stopped server gives the
    /// connections still open.
    pub io_timeout: Duration,
    /// The longest one HTTP exchange may last, its answer included (a
    /// client reading a byte now and then is cut off after this). `/live`
    /// sessions have `max_live_seconds` instead.
    pub connection_timeout: Duration,
    /// Frames a stream may send (`/say`, `/streams/*`).
    pub max_stream_frames: u64,
    /// Seconds a `/live` connection may last.
    pub max_live_seconds: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_connections: 64,
            max_streams: 16,
            max_head_bytes: 16 * 1024,
            max_body_bytes: 64 * 1024,
            max_text_chars: 4000,
            max_file_bytes: 64 << 20,
            head_timeout: Duration::from_secs(10),
            io_timeout: Duration::from_secs(10),
            // The longest stream (22,500 frames) at a client reading at
            // real-time speed, and a minute more.
            connection_timeout: Duration::from_secs(960),
            max_stream_frames: 25 * 900,
            max_live_seconds: 900,
        }
    }
}

/// What to serve, where.
#[derive(Clone, Debug)]
pub struct Config {
    /// The folder of face models and streams.
    pub folder: PathBuf,
    /// `player/web` (with its `pkg/` built by `build.sh`, `demo/`, `js/`),
    /// or nothing to serve no page.
    pub web_root: Option<PathBuf>,
    /// Where to listen; loopback unless the caller says otherwise.
    pub addr: SocketAddr,
    /// Sizes, counts and times.
    pub limits: Limits,
    /// Plugins `/live` may start (by name; never a path).
    pub live_plugins: Vec<String>,
    /// An intra frame at least every this many frames in `/say` and
    /// `/streams` (what a player lags behind the producer).
    pub intra_period: u32,
    /// FAP 1 and 2 coded in the equivalent form nearest the frame before
    /// ([`stream::StreamOptions::stable_selects`]; the face is the same).
    pub stable_selects: bool,
    /// Frames a player interpolating linearly shows within this many
    /// quantiser steps are left out of the bitstream
    /// ([`stream::StreamOptions::skip_within`]; `Some(0)`: those it shows
    /// exactly, `None`: every frame sent).
    pub skip_within: Option<u8>,
}

impl Config {
    /// Serves `folder` on 127.0.0.1 at port 8480 with the default limits,
    /// no page, `/live` allowing the espeak plugin, the FBA coded with
    /// stable selects and the frames a player shows exactly left out.
    pub fn new(folder: PathBuf) -> Config {
        Config {
            folder,
            web_root: None,
            addr: SocketAddr::from(([127, 0, 0, 1], 8480)),
            limits: Limits::default(),
            live_plugins: vec![SAY_PLUGIN.to_string()],
            intra_period: 25,
            stable_selects: true,
            skip_within: Some(0),
        }
    }
}

/// What every connection's task shares.
pub(crate) struct Shared {
    pub config: Config,
    pub folder: files::Folder,
    pub web: Option<PathBuf>,
    pub addr: SocketAddr,
    pub connections: Arc<AtomicUsize>,
    pub streams: Arc<AtomicUsize>,
    /// Connections being answered 503 (each lingers up to 1.5 s).
    pub rejecting: Arc<AtomicUsize>,
    pub stop: AtomicBool,
    pub stopped: tokio::sync::Notify,
}

/// A count held while a connection or stream lives (it moves between
/// tasks and the blocking pool, so it owns its counter).
pub(crate) struct Slot(Arc<AtomicUsize>);

impl Slot {
    /// Takes one of `limit` places, or `None` when all are taken.
    pub fn take(count: &Arc<AtomicUsize>, limit: usize) -> Option<Slot> {
        count
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                (n < limit).then_some(n + 1)
            })
            .ok()
            .map(|_| Slot(count.clone()))
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A server bound to its address, not yet accepting.
pub struct Server {
    listener: TcpListener,
    shared: Arc<Shared>,
}

/// Stops a running [`Server`] from another thread.
#[derive(Clone)]
pub struct StopHandle {
    shared: Arc<Shared>,
}

impl StopHandle {
    /// Asks the server to stop accepting; the connections open get
    /// [`Limits::io_timeout`] to finish, then [`Server::run`] returns.
    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        // A permit kept for the accept loop, should it not wait yet.
        self.shared.stopped.notify_one();
    }
}

impl Server {
    /// Binds `config.addr` (port 0: a free port) and checks the folders.
    pub fn bind(config: Config) -> Result<Server, ServeError> {
        let l = &config.limits;
        if l.max_connections == 0 || l.max_streams == 0 {
            return Err(ServeError::Limit(
                "connections and streams must be at least 1",
            ));
        }
        if l.head_timeout.is_zero() || l.io_timeout.is_zero() || l.connection_timeout.is_zero() {
            return Err(ServeError::Limit("timeouts must be longer than zero"));
        }
        if config.intra_period == 0 {
            return Err(ServeError::Limit(
                "the intra period must be at least 1 frame",
            ));
        }
        let folder_error = |path: &PathBuf| {
            let path = path.clone();
            move |source| ServeError::Folder { path, source }
        };
        let meta = std::fs::metadata(&config.folder).map_err(folder_error(&config.folder))?;
        if !meta.is_dir() {
            return Err(ServeError::NotAFolder {
                path: config.folder.clone(),
            });
        }
        let folder = files::Folder::new(&config.folder, l.max_file_bytes)
            .map_err(folder_error(&config.folder))?;
        let web = match &config.web_root {
            Some(w) => Some(w.canonicalize().map_err(folder_error(w))?),
            None => None,
        };
        let bind_error = |source| ServeError::Bind {
            addr: config.addr,
            source,
        };
        // Bound here, without a runtime, so that the caller knows the port
        // (and a port in use fails) before anything runs.
        let listener = TcpListener::bind(config.addr).map_err(bind_error)?;
        let addr = listener.local_addr().map_err(bind_error)?;
        listener.set_nonblocking(true).map_err(bind_error)?;
        Ok(Server {
            listener,
            shared: Arc::new(Shared {
                config,
                folder,
                web,
                addr,
                connections: Arc::new(AtomicUsize::new(0)),
                streams: Arc::new(AtomicUsize::new(0)),
                rejecting: Arc::new(AtomicUsize::new(0)),
                stop: AtomicBool::new(false),
                stopped: tokio::sync::Notify::new(),
            }),
        })
    }

    /// The address it listens on (with the port the system chose for 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.shared.addr
    }

    /// A handle that stops [`Server::run`] from elsewhere.
    pub fn stop_handle(&self) -> StopHandle {
        StopHandle {
            shared: self.shared.clone(),
        }
    }

    /// Accepts connections until stopped, on a multi-threaded tokio
    /// runtime of its own (as many workers as cores; the sources run on
    /// its blocking pool). Streams still running after the stop's grace
    /// are cut.
    pub fn run(self) -> Result<(), ServeError> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .enable_io()
            .enable_time()
            .thread_name("facekit-serve")
            .build()
            .map_err(ServeError::Runtime)?;
        let result = runtime.block_on(self.serve());
        // Blocking work still under way (a synthesis) ends on its own
        // thread; nothing waits for it.
        runtime.shutdown_background();
        result
    }

    /// [`Server::run`] on the caller's tokio runtime (multi-threaded, with
    /// IO and time enabled).
    pub async fn serve(self) -> Result<(), ServeError> {
        conn::accept_loop(self.listener, self.shared).await
    }
}

/// Whether `addr` is a loopback address.
pub fn is_loopback(addr: &SocketAddr) -> bool {
    addr.ip().is_loopback()
}
