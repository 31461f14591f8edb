//! fap-tracking's integration tests, one module per area.

mod arkit;
mod cli;
mod common;
mod readers;
mod source;
