//! fap-tracking's integration tests, one module per area.

mod arkit;
mod cli;
mod common;
mod pose;
mod readers;
mod source;
