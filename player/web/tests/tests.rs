//! facekit-web's tests: the player natively, and the page in headless
//! Chromium against facekit-render.

#[path = "tests/browser.rs"]
mod browser;
#[path = "tests/compact.rs"]
mod compact;
#[path = "tests/feed.rs"]
mod feed;
#[path = "tests/morph.rs"]
mod morph;
#[path = "tests/player.rs"]
mod player;
#[path = "tests/sequence.rs"]
mod sequence;
#[path = "tests/server.rs"]
mod server;
