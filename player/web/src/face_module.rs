//! The ABI of the page's lazily loaded face modules, which hand a face to
//! the core `facekit.wasm` as a compact face (`crate::compact`, read by the
//! core's `fk_new_model`):
//! - `facekit-vrml.wasm` (feature `vrml-module`) reads a facekit face model
//!   file (`.wrl`), with the VRML parser that the core leaves out;
//! - `facekit-demo.wasm` (feature `demo-module`) builds the demo face, whose
//!   procedural builder is a third of the code the core would otherwise
//!   carry (and far smaller than the face's data);
//! - `facekit-fap.wasm` (feature `fap-module`) reads a `.fap` text file
//!   into a compact sequence (`crate::sequence`), with the text reader and
//!   number parsing that the core leaves out;
//! - `facekit-gpu.wasm` (feature `gpu-module`) goes the other way: a
//!   compact face in, its FAT mesh tables as the GPU path's morph targets
//!   out (`crate::morph::MorphSet::to_bytes`), so the core carries no
//!   morph target code for the pages that draw with the CPU path.
//!
//! Bytes in and out as in the core's ABI (`abi.rs`): `fkm_input(len)` gives
//! the address to copy the file to, `fkm_convert()` the compact face's
//! length (or -1, with the message at `fkm_error_ptr`/`fkm_error_len`),
//! `fkm_output()` its address. The exports need `#[unsafe(no_mangle)]`; no
//! other unsafe code is used.
#![allow(unsafe_code)]

use std::cell::RefCell;

thread_local! {
    // wasm32 in a page is single-threaded: thread-locals are the globals.
    static INPUT: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    static OUTPUT: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    static ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// The most bytes a face model file may hold here.
const MAX_INPUT: usize = 256 << 20;

/// The address of an input buffer of `len` bytes, or 0 beyond the limit.
#[unsafe(no_mangle)]
pub extern "C" fn fkm_input(len: u32) -> *mut u8 {
    let len = len as usize;
    if len > MAX_INPUT {
        ERROR.with(|m| *m.borrow_mut() = format!("an input of {len} bytes is beyond {MAX_INPUT}"));
        return std::ptr::null_mut();
    }
    INPUT.with(|b| {
        let mut b = b.borrow_mut();
        b.clear();
        b.resize(len, 0);
        b.as_mut_ptr()
    })
}

/// Reads the face in the input buffer (`name_len` bytes of its name first,
/// then the file; the demo module reads nothing): the compact face's
/// length (the GPU module's: the morph targets'), or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fkm_convert(name_len: u32) -> i32 {
    let input = INPUT.with(|b| std::mem::take(&mut *b.borrow_mut()));
    let split = (name_len as usize).min(input.len());
    let (name, file) = input.split_at(split);
    match convert(file, &String::from_utf8_lossy(name)) {
        Ok(bytes) => {
            let n = bytes.len() as i32;
            OUTPUT.with(|o| *o.borrow_mut() = bytes);
            n
        }
        Err(e) => {
            ERROR.with(|m| *m.borrow_mut() = e.to_string());
            -1
        }
    }
}

#[cfg(feature = "vrml-module")]
fn convert(file: &[u8], name: &str) -> Result<Vec<u8>, fat::format::FormatError> {
    Ok(crate::compact::write(&fat::format::read(file, name)?))
}

#[cfg(all(feature = "demo-module", not(feature = "vrml-module")))]
fn convert(_: &[u8], _: &str) -> Result<Vec<u8>, std::convert::Infallible> {
    Ok(crate::compact::write(&facekit_demo::face()))
}

#[cfg(all(
    feature = "fap-module",
    not(any(
        feature = "vrml-module",
        feature = "demo-module",
        feature = "gpu-module"
    ))
))]
fn convert(file: &[u8], name: &str) -> Result<Vec<u8>, crate::WebError> {
    let (info, frames) = crate::fap_text(file, name)?;
    Ok(crate::sequence::write(&info, &frames))
}

#[cfg(all(
    feature = "gpu-module",
    not(any(feature = "vrml-module", feature = "demo-module"))
))]
fn convert(file: &[u8], _: &str) -> Result<Vec<u8>, crate::WebError> {
    let model = crate::compact::read(file)?;
    Ok(crate::morph::MorphSet::of_model(&model)?.to_bytes(model.fats.len()))
}

/// The compact face of the last `fkm_convert`: its address.
#[unsafe(no_mangle)]
pub extern "C" fn fkm_output() -> *const u8 {
    OUTPUT.with(|o| o.borrow().as_ptr())
}

/// The last error's message: its address.
#[unsafe(no_mangle)]
pub extern "C" fn fkm_error_ptr() -> *const u8 {
    ERROR.with(|m| m.borrow().as_ptr())
}

/// The last error's message: its length in bytes.
#[unsafe(no_mangle)]
pub extern "C" fn fkm_error_len() -> u32 {
    ERROR.with(|m| m.borrow().len() as u32)
}
