//! fap-speech-sync: configuration, WAV input, and each mode end to end.
//! espeak-ng is real (Debian's libespeak-ng, installed by
//! scripts/install-test-deps); it keeps one global state, which fap-espeak
//! locks, and each test asserts only what holds when others speak between.

mod support;

mod align;
mod config;
mod energy;
mod outputs;
mod wav;
