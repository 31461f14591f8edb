//! fap-pocketsphinx against Debian's real PocketSphinx 5prealpha and its
//! en-us models (`apt-get install pocketsphinx-en-us libpocketsphinx-dev
//! libsphinxbase-dev`, as `scripts/install-test-deps` does), on the
//! LibriVox clip of `corpus/speech/pocketsphinx` and its reference outputs.

mod align;
mod common;
mod errors;
mod recognise;
