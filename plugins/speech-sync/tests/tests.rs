//! fap-speech-sync: configuration, WAV input, and each mode end to end.

mod support;

mod config;
