//! fap-livelink's tests: the receiver on loopback (raw packets), the
//! source and the plugin through the host, the command.

mod common;
mod receiver;
