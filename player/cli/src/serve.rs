//! `facekit serve`: the web player, a folder's face models and streams,
//! `POST /say` and the `/live` WebSocket, over facekit-server. Loopback
//! unless `--bind` says otherwise.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

use crate::fail::{self, Kind, Result};

/// `facekit serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// The folder of face models and .fap/.fba streams (with their .wav beside them).
    #[arg(default_value = ".")]
    pub folder: PathBuf,
    /// The port (0: a free one, printed on start).
    #[arg(long, default_value_t = 8480)]
    pub port: u16,
    /// Listen on ADDR instead of 127.0.0.1: e.g. 0.0.0.0 answers every machine that can
    /// reach this one. Only an explicit --bind leaves loopback.
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<IpAddr>,
    /// The web player's folder (player/web, with pkg/ built by its build.sh); by default
    /// the one of the source tree this facekit was built from, when it is there.
    #[arg(long, value_name = "DIR")]
    pub web: Option<PathBuf>,
    /// Streams (/say, /streams, /live) at once; the next gets 503.
    #[arg(long, default_value_t = 16)]
    pub max_streams: usize,
    /// Connections at once; the next gets 503.
    #[arg(long, default_value_t = 64)]
    pub max_connections: usize,
    /// Characters of text /say takes.
    #[arg(long, default_value_t = 4000)]
    pub max_text: usize,
    /// A plugin /live may start, by name (repeatable; default: fap-espeak).
    #[arg(long = "live-plugin", value_name = "NAME")]
    pub live_plugins: Vec<String>,
}

/// Runs the server until interrupted.
pub fn run(args: &ServeArgs) -> Result<()> {
    let ip = args.bind.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
    let mut config = facekit_server::Config::new(args.folder.clone());
    config.addr = SocketAddr::new(ip, args.port);
    config.limits.max_streams = args.max_streams;
    config.limits.max_connections = args.max_connections;
    config.limits.max_text_chars = args.max_text;
    if !args.live_plugins.is_empty() {
        if let Some(p) = args
            .live_plugins
            .iter()
            .find(|p| fap_plugin_host::is_path(p))
        {
            return Err(fail::usage(format!(
                "--live-plugin {p}: give a plugin name, not a path"
            )));
        }
        config.live_plugins = args.live_plugins.clone();
    }
    config.web_root = match &args.web {
        Some(w) => Some(w.clone()),
        None => {
            let built = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../web");
            built.join("demo").is_dir().then_some(built)
        }
    };
    let web_note = match &config.web_root {
        Some(w) if w.join("pkg/facekit.wasm").is_file() => String::new(),
        Some(w) => format!(
            " (no {}: run player/web/build.sh for the page)",
            w.join("pkg/facekit.wasm").display()
        ),
        None => " (no web player folder: give --web)".into(),
    };
    let server = facekit_server::Server::bind(config).map_err(|e| {
        let kind = match e {
            facekit_server::ServeError::Folder { .. }
            | facekit_server::ServeError::NotAFolder { .. } => Kind::Missing,
            facekit_server::ServeError::Limit(_) => Kind::Usage,
            _ => Kind::Runtime,
        };
        fail::Failure::new(kind, e)
    })?;
    let addr = server.local_addr();
    if !ip.is_loopback() {
        eprintln!(
            "warning: listening on {addr}, beyond loopback: anyone who reaches this address can use the server"
        );
    }
    say!(
        "facekit serve: {} on http://{addr}/ (page /demo/index.html{web_note}; Ctrl-C stops)",
        args.folder.display()
    );
    server.run().map_err(fail::runtime)
}
