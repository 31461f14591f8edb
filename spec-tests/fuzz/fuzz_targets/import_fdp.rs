//! The visage text FDP and the Xface XML FDP on any bytes, through their
//! parse functions and through their importers with a fixed small OBJ
//! (fat's test face): never a panic or a hang, and the models check out
//! (see `common::check_model`).
#![no_main]

#[path = "common.rs"]
mod common;

use fat::import::{visage_fdp, xface_fdp};
use libfuzzer_sys::fuzz_target;

const OBJ: &[u8] = include_bytes!("../../../fat/tests/data/import/face-small.obj");

fuzz_target!(|data: &[u8]| {
    if let Err(e) = visage_fdp::parse_visage_fdp(data, "fuzz.fdp") {
        let _ = e.to_string();
    }
    if let Err(e) = xface_fdp::parse_xface_fdp(data, "fuzz.fdp") {
        let _ = e.to_string();
    }
    match visage_fdp::import_obj(&[("face-small.obj", OBJ)], &[], data, "fuzz.fdp") {
        Ok(m) => common::check_model(&m),
        Err(e) => {
            let _ = e.to_string();
        }
    }
    match xface_fdp::import_obj(data, "fuzz.fdp", &[("face-small.wrl_0", OBJ)], &[]) {
        Ok(m) => common::check_model(&m),
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
