//! The fap-file plugin: in process and loaded through `fap-plugin-host`,
//! it streams the frames the fap-codec library reads.

mod common;
mod plugin;
