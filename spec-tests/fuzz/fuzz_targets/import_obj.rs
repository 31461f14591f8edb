//! The OBJ importer (no .mtl given) on any bytes: never a panic or a hang,
//! and the model it makes checks out (see `common::check_model`).
#![no_main]

#[path = "common.rs"]
mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fat::import::obj::mtllib_names(data);
    match fat::import::obj::import(data, "fuzz.obj", &[]) {
        Ok(m) => common::check_model(&m),
        Err(e) => {
            let _ = (e.to_string(), e.line(), e.column());
        }
    }
});
