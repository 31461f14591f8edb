//! The fap-phonemes plugin: in process, through `fap-plugin-host`, and
//! through the `facekit` command.

mod cli;
mod common;
mod plugin;
