//! SDK for writing facekit content-source plugins in Rust.
