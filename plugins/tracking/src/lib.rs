//! The `fap-tracking` content-source plugin: MPEG-4 FAPs from what face
//! trackers write, through mapping files a user can read and edit.
//!
//! - [`arkit`]: ARKit's 52 blendshapes (Live Link Face, ARKit, MediaPipe)
//!   to FAPs and back ([`arkit::ArkitMapping`], `mappings/arkit.toml`).
//! - [`mapping`]: the mapping files' errors (file:line:column).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod arkit;
pub mod mapping;
