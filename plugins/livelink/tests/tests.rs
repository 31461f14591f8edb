//! fap-livelink's tests: the receiver on loopback (raw packets), the
//! source in process, the plugin through the host, the command.

mod cli;
mod common;
mod plugin;
mod receiver;
mod source;
