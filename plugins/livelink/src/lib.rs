//! The `fap-livelink` content-source plugin: Epic's Live Link Face app
//! (iPhone ARKit face tracking) streamed over UDP, live, as MPEG-4 FAPs.
//!
//! - [`packet`]: the app's datagram (version 6), parsed with a typed
//!   [`PacketError`] per field and offset, and encoded.
//! - [`receiver`]: a non-blocking UDP [`Receiver`]: drops malformed, late
//!   (an older frame time than the last) and other-subject packets,
//!   counting each ([`Stats`]), and keeps at most a few packets (the newest
//!   win), so memory is bounded and the player is never blocked.
//! - [`source`]: [`LiveLinkSource`], the [`FapSource`] over a receiver:
//!   `Pending` between packets, each packet mapped to FAPs by
//!   fap-tracking's ARKit mapping ([`fap_tracking::arkit::ArkitMapping`],
//!   a file a user can edit and name in the configuration).
//! - [`sender`]: a [`Sender`] written from the packet layout (tests,
//!   benchmarks, a stand-in for the phone).
//! - [`export`]: the other way, ARKit frames written as a Live Link Face CSV
//!   take or ARKit-named JSON (`facekit convert-stream`).
//!
//! The plugin's configuration (JSON; every key optional):
//! ```json
//! {"port": 11111, "bind": "127.0.0.1", "subject": "iPhone", "fps": 60,
//!  "queue": 8, "mapping": "my-arkit.toml", "head": true, "eyes": true,
//!  "restart_after_s": 2.0}
//! ```
//! - `port` (11111, the app's default): the UDP port; 0 lets the system
//!   choose.
//! - `bind` (`"127.0.0.1"`): the address listened on. Only this machine
//!   can send unless it says otherwise: `"0.0.0.0"` (or `"::"`) listens on
//!   every interface, which a phone on the network needs.
//! - `subject`: take only this Live Link subject's packets.
//! - `fps` (60): the rate the stream reports (the frames carry their own
//!   times).
//! - `queue` (8, 1..=1024): packets held between two pulls; beyond, the
//!   oldest are dropped.
//! - `mapping`: an ARKit -> FAP mapping file (fap-tracking's
//!   `mappings/arkit.toml` is the default).
//! - `head`, `eyes` (true): whether the packet's head and eye angles drive
//!   FAPs 48-50 and 23-26.
//! - `restart_after_s` (2): a packet this much older than the last starts
//!   the stream again rather than being dropped as late.
//!
//! In process, without a network:
//! ```
//! use livelink::{Config, FapSource, Pull, Sender};
//!
//! let config: Config = serde_json::from_str(r#"{"port": 0}"#).unwrap();
//! let mut source = config.open().unwrap();
//! assert_eq!(source.pull().unwrap(), Pull::Pending); // nothing sent yet
//!
//! let mut phone = Sender::new(source.receiver().local_addr(), "my-phone", "iPhone", 60, 1).unwrap();
//! let mut values = [0.0; 61];
//! values[livelink::packet::index_of("jawOpen").unwrap()] = 0.5;
//! phone.send_frame(1000, values).unwrap();
//! let frame = loop {
//!     if let Pull::Frame(f) = source.pull().unwrap() {
//!         break f;
//!     }
//! };
//! assert!(frame.get(3).unwrap() > 0.0); // open_jaw
//! assert_eq!(source.stats().accepted, 1);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;

use fap_plugin::{SourceError, StreamInfo};
use fap_tracking::arkit::ArkitMapping;
use fap_tracking::mapping::MappingError;

pub mod export;
pub mod packet;
pub mod receiver;
pub mod sender;
pub mod source;

pub use packet::{FrameTime, Packet, PacketError};
pub use receiver::{Received, Receiver, ReceiverError, ReceiverOptions, Stats};
pub use sender::{SendError, Sender};
pub use source::{Angles, LiveLinkSource};
// The source's trait and its answers, so users need not name fap-plugin.
pub use fap_plugin::{FapFrame, FapSource, Pull};

/// The port Live Link Face sends to unless told otherwise.
pub const DEFAULT_PORT: u16 = 11111;

/// The most packets [`Config::queue`] may hold.
pub const MAX_QUEUE: usize = 1024;

fn default_port() -> u16 {
    DEFAULT_PORT
}

fn default_bind() -> String {
    "127.0.0.1".into()
}

fn default_fps() -> f64 {
    60.0
}

fn default_queue() -> usize {
    8
}

fn default_restart() -> f64 {
    2.0
}

fn yes() -> bool {
    true
}

/// The plugin's configuration (see the [crate docs](crate)).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The UDP port.
    #[serde(default = "default_port")]
    pub port: u16,
    /// The address listened on (an IP address).
    #[serde(default = "default_bind")]
    pub bind: String,
    /// Only this subject's packets.
    #[serde(default)]
    pub subject: Option<String>,
    /// The rate the stream reports.
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Packets held between pulls.
    #[serde(default = "default_queue")]
    pub queue: usize,
    /// An ARKit -> FAP mapping file.
    #[serde(default)]
    pub mapping: Option<PathBuf>,
    /// Head angles drive FAPs 48-50.
    #[serde(default = "yes")]
    pub head: bool,
    /// Eye angles drive FAPs 23-26.
    #[serde(default = "yes")]
    pub eyes: bool,
    /// Seconds back that start the stream again.
    #[serde(default = "default_restart")]
    pub restart_after_s: f64,
}

impl Config {
    /// The receiver's options, or why the configuration is wrong.
    pub fn receiver_options(&self) -> Result<ReceiverOptions, SourceError> {
        let bind: IpAddr = self.bind.parse().map_err(|_| {
            SourceError::InvalidConfig(format!(
                "\"bind\": {:?} is not an IP address (e.g. \"127.0.0.1\", or \"0.0.0.0\" for every interface)",
                self.bind
            ))
        })?;
        if !(1..=MAX_QUEUE).contains(&self.queue) {
            return Err(SourceError::InvalidConfig(format!(
                "\"queue\": {}; expected 1..={MAX_QUEUE}",
                self.queue
            )));
        }
        if !(self.restart_after_s.is_finite() && self.restart_after_s > 0.0) {
            return Err(SourceError::InvalidConfig(format!(
                "\"restart_after_s\": {}; expected a positive number of seconds",
                self.restart_after_s
            )));
        }
        Ok(ReceiverOptions {
            bind: SocketAddr::new(bind, self.port),
            queue: self.queue,
            subject: self.subject.clone(),
            restart_after_s: self.restart_after_s,
            ..ReceiverOptions::default()
        })
    }

    /// The mapping it names (or the default one).
    pub fn mapping(&self) -> Result<ArkitMapping, SourceError> {
        let Some(path) = &self.mapping else {
            return Ok(ArkitMapping::default());
        };
        ArkitMapping::from_file(path).map_err(|e| match e {
            MappingError::Io { file, source } => SourceError::Io(std::io::Error::new(
                source.kind(),
                format!("{file}: {source}"),
            )),
            e => SourceError::malformed(e),
        })
    }

    /// Binds the receiver and reads the mapping.
    pub fn open(&self) -> Result<LiveLinkSource, SourceError> {
        let fps = StreamInfo::fps_fraction(self.fps)
            .filter(|_| self.fps <= 1000.0)
            .ok_or_else(|| {
                SourceError::InvalidConfig(format!("\"fps\": {}; expected (0, 1000]", self.fps))
            })?;
        let options = self.receiver_options()?;
        let mapping = self.mapping()?;
        let receiver = Receiver::bind(options).map_err(|e| match e {
            ReceiverError::Bind { ref source, .. } => {
                SourceError::Io(std::io::Error::new(source.kind(), e.to_string()))
            }
            e => SourceError::failed(e),
        })?;
        Ok(LiveLinkSource::new(
            receiver,
            mapping,
            Angles {
                head: self.head,
                eyes: self.eyes,
            },
            fps,
        ))
    }
}

/// The exported plugin: a [`LiveLinkSource`] that reports its counters to
/// the host's log when it is destroyed.
#[derive(Debug)]
pub struct LiveLinkPlugin {
    source: LiveLinkSource,
}

impl LiveLinkPlugin {
    /// The source inside.
    pub fn source(&self) -> &LiveLinkSource {
        &self.source
    }
}

impl Drop for LiveLinkPlugin {
    fn drop(&mut self) {
        fap_plugin::log::info(&format!(
            "listened on {}: {}",
            self.source.receiver().local_addr(),
            self.source.summary()
        ));
    }
}

impl fap_plugin::Plugin for LiveLinkPlugin {
    const ID: &'static std::ffi::CStr = c"org.facekit.fap-livelink";
    const NAME: &'static std::ffi::CStr = c"Live Link Face (UDP, live)";
    const VERSION: &'static std::ffi::CStr = c"0.1.0";
    const DESCRIPTION: Option<&'static std::ffi::CStr> = Some(
        c"FAPs from Epic's Live Link Face iPhone app, live over UDP (ARKit's 52 blendshapes, head and eye angles, through an editable mapping file).",
    );
    const CONFIG_SCHEMA: Option<&'static std::ffi::CStr> = Some(
        cr#"{"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","additionalProperties":false,"properties":{"port":{"type":"integer","minimum":0,"maximum":65535,"default":11111},"bind":{"type":"string","default":"127.0.0.1","description":"IP address listened on; \"0.0.0.0\" for every interface"},"subject":{"type":"string","description":"only this Live Link subject"},"fps":{"type":"number","exclusiveMinimum":0,"maximum":1000,"default":60},"queue":{"type":"integer","minimum":1,"maximum":1024,"default":8},"mapping":{"type":"string","description":"an ARKit -> FAP mapping file (fap-tracking's arkit.toml format)"},"head":{"type":"boolean","default":true},"eyes":{"type":"boolean","default":true},"restart_after_s":{"type":"number","exclusiveMinimum":0,"default":2}}}"#,
    );

    fn new(config_json: &str) -> Result<Self, SourceError> {
        let config: Config = fap_plugin::parse_config(config_json)?;
        let source = config.open()?;
        fap_plugin::log::info(&format!(
            "listening for Live Link Face on {}",
            source.receiver().local_addr()
        ));
        Ok(LiveLinkPlugin { source })
    }
}

impl FapSource for LiveLinkPlugin {
    fn info(&self) -> StreamInfo {
        self.source.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.source.pull()
    }
}
