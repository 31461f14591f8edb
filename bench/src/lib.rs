//! Benchmarks against peer tools.

#![forbid(unsafe_code)]
