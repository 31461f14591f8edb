//! The face model file reader (`fat::format::read`) and the any-model
//! opener (`fat::open::read`, which also takes BIFS faces and plain VRML97
//! scenes) on any bytes: never a panic or a hang, and what they read
//! validates or writes back exactly (see `common::check_model`).
#![no_main]

#[path = "common.rs"]
mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match fat::format::read(data, "fuzz.wrl") {
        Ok(m) => common::check_model(&m),
        Err(e) => {
            let _ = (e.to_string(), e.position());
        }
    }
    match fat::open::read(data, "fuzz.wrl") {
        Ok(o) => common::check_model(&o.model),
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
