//! The CANDIDE-3 `.wfm` importer on any bytes: never a panic or a hang, and
//! the model it makes checks out (see `common::check_model`).
#![no_main]

#[path = "common.rs"]
mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match fat::import::candide3::import(data, "fuzz.wfm") {
        Ok(m) => common::check_model(&m),
        Err(e) => {
            let _ = (e.to_string(), e.line(), e.column());
        }
    }
});
