//! Benchmarks against peer tools.
