//! The `fap-livelink` content-source plugin: Epic's Live Link Face app
//! (iPhone ARKit face tracking) streamed over UDP, live, as MPEG-4 FAPs.
//!
//! Work in progress: the packet format, the receiver and the sender.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod packet;
pub mod receiver;
pub mod sender;

pub use packet::{FrameTime, Packet, PacketError};
pub use receiver::{Received, Receiver, ReceiverError, ReceiverOptions, Stats};
pub use sender::{SendError, Sender};

/// The port Live Link Face sends to unless told otherwise.
pub const DEFAULT_PORT: u16 = 11111;
