//! fap-lipsync's integration tests: one binary, a module per area.

mod common;
mod onsets;
mod properties;
mod readers;
mod tables;
mod track;
