//! `facekit serve` as a library: a small HTTP/1.1 server for facekit's web
//! player, the face models of a folder, and animation streams.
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
//! off), read/write timeouts, at most so many connections and streams at
//! once (503 beyond), files only from the folder. Bound to loopback unless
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
mod error;
mod files;
mod http;
mod live;
mod routes;
pub mod stream;

use std::net::{SocketAddr, TcpListener, TcpStream};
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
    /// The longest a single read or write may block.
    pub io_timeout: Duration,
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
}

impl Config {
    /// Serves `folder` on 127.0.0.1 at port 8480 with the default limits,
    /// no page, `/live` allowing the espeak plugin.
    pub fn new(folder: PathBuf) -> Config {
        Config {
            folder,
            web_root: None,
            addr: SocketAddr::from(([127, 0, 0, 1], 8480)),
            limits: Limits::default(),
            live_plugins: vec![SAY_PLUGIN.to_string()],
            intra_period: 25,
        }
    }
}

/// What every connection's thread shares.
pub(crate) struct Shared {
    pub config: Config,
    pub folder: files::Folder,
    pub web: Option<PathBuf>,
    pub addr: SocketAddr,
    pub connections: AtomicUsize,
    pub streams: AtomicUsize,
    pub stop: AtomicBool,
}

/// A count held while a connection or stream lives.
pub(crate) struct Slot<'a>(&'a AtomicUsize);

impl<'a> Slot<'a> {
    /// Takes one of `limit` places, or `None` when all are taken.
    pub fn take(count: &'a AtomicUsize, limit: usize) -> Option<Slot<'a>> {
        count
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                (n < limit).then_some(n + 1)
            })
            .ok()
            .map(|_| Slot(count))
    }
}

impl Drop for Slot<'_> {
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
    /// Asks the server to stop accepting; streams in progress finish.
    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        // Wake the accept loop so that it sees the flag.
        let _ = TcpStream::connect_timeout(&self.shared.addr, Duration::from_secs(1));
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
        if l.head_timeout.is_zero() || l.io_timeout.is_zero() {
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
        let listener = TcpListener::bind(config.addr).map_err(|source| ServeError::Bind {
            addr: config.addr,
            source,
        })?;
        let addr = listener.local_addr().map_err(|source| ServeError::Bind {
            addr: config.addr,
            source,
        })?;
        Ok(Server {
            listener,
            shared: Arc::new(Shared {
                config,
                folder,
                web,
                addr,
                connections: AtomicUsize::new(0),
                streams: AtomicUsize::new(0),
                stop: AtomicBool::new(false),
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

    /// Accepts connections until stopped: one thread per connection, at
    /// most `max_connections` of them.
    pub fn run(self) -> Result<(), ServeError> {
        let mut failures = 0u32;
        for conn in self.listener.incoming() {
            if self.shared.stop.load(Ordering::SeqCst) {
                break;
            }
            let stream = match conn {
                Ok(s) => {
                    failures = 0;
                    s
                }
                // Out of file descriptors, a connection reset before accept:
                // wait and go on; only a long run of failures stops us.
                Err(e) => {
                    failures += 1;
                    if failures > 1000 {
                        return Err(ServeError::Accept(e));
                    }
                    std::thread::sleep(Duration::from_millis(10));
                    continue;
                }
            };
            let shared = self.shared.clone();
            let spawned = std::thread::Builder::new()
                .name("facekit-serve".into())
                .spawn(move || routes::connection(stream, &shared));
            if let Err(e) = spawned {
                eprintln!("facekit serve: cannot start a thread: {e}");
            }
        }
        Ok(())
    }
}

/// Whether `addr` is a loopback address.
pub fn is_loopback(addr: &SocketAddr) -> bool {
    addr.ip().is_loopback()
}
