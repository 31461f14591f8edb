//! An example content-source plugin written in Rust.
