//! Integration tests of fap-codec: the .fap reader and writer, the FBA
//! bitstream, the corpus.

mod common;
mod fba;
mod fba_by_hand;
mod fba_messages;
mod fba_rate;
mod fuzz_regressions;
mod stream;
mod text;
