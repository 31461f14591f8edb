//! The page's ABI: `fk_*` functions over numbers, exported from the wasm.
//!
//! Players live in a table and the page holds their numbers (handles), so
//! no pointer to a Rust object ever crosses. Bytes come in through one input
//! buffer: the page asks `fk_input(len)` for its address, copies the bytes
//! into the wasm memory there, then calls the function that reads them.
//! Results that are arrays (positions, normals, indices, draws, bounds) are
//! returned as addresses into the player's own buffers, valid until the
//! next call that changes that player; the page makes its typed-array views
//! after each call, since memory growth detaches older ones. An error is a
//! negative return; `fk_error_ptr`/`fk_error_len` give its message (UTF-8).
//!
//! The exports need `#[unsafe(no_mangle)]` (their names are the ABI); no
//! other unsafe code is used.
#![allow(unsafe_code)]

use crate::{Player, WebError};
use std::cell::RefCell;

thread_local! {
    // wasm32 in a page is single-threaded, so thread-locals are the
    // module's globals.
    static PLAYERS: RefCell<Vec<Option<Player>>> = const { RefCell::new(Vec::new()) };
    static INPUT: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    static ERROR: RefCell<String> = const { RefCell::new(String::new()) };
    static SCRATCH: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

/// The most bytes one input may hold (a face file or a .fap file).
const MAX_INPUT: usize = 256 << 20;

fn fail(e: impl std::fmt::Display) -> i32 {
    ERROR.with(|m| *m.borrow_mut() = e.to_string());
    -1
}

fn with_player<R>(handle: u32, f: impl FnOnce(&mut Player) -> R) -> Option<R> {
    PLAYERS.with(|ps| {
        ps.borrow_mut()
            .get_mut(handle as usize)
            .and_then(Option::as_mut)
            .map(f)
    })
}

fn status(handle: u32, f: impl FnOnce(&mut Player) -> Result<(), WebError>) -> i32 {
    match with_player(handle, f) {
        Some(Ok(())) => 0,
        Some(Err(e)) => fail(e),
        None => fail(format!("no player {handle}")),
    }
}

fn add(p: Player) -> i32 {
    PLAYERS.with(|ps| {
        let mut ps = ps.borrow_mut();
        let slot = match ps.iter().position(Option::is_none) {
            Some(i) => i,
            None => {
                ps.push(None);
                ps.len() - 1
            }
        };
        ps[slot] = Some(p);
        slot as i32
    })
}

fn take_input() -> Vec<u8> {
    INPUT.with(|b| std::mem::take(&mut *b.borrow_mut()))
}

/// The address of an input buffer of `len` bytes for the next call, or 0
/// when `len` is beyond the limit.
#[unsafe(no_mangle)]
pub extern "C" fn fk_input(len: u32) -> *mut u8 {
    let len = len as usize;
    if len > MAX_INPUT {
        fail(format!("an input of {len} bytes is beyond {MAX_INPUT}"));
        return std::ptr::null_mut();
    }
    INPUT.with(|b| {
        let mut b = b.borrow_mut();
        b.clear();
        b.resize(len, 0);
        b.as_mut_ptr()
    })
}

/// The last error's message: its address.
#[unsafe(no_mangle)]
pub extern "C" fn fk_error_ptr() -> *const u8 {
    ERROR.with(|m| m.borrow().as_ptr())
}

/// The last error's message: its length in bytes.
#[unsafe(no_mangle)]
pub extern "C" fn fk_error_len() -> u32 {
    ERROR.with(|m| m.borrow().len() as u32)
}

/// A player of the face model file in the input buffer; its handle, or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_new_face() -> i32 {
    let bytes = take_input();
    #[cfg(feature = "face-file")]
    let player = Player::from_face_file(&bytes, "face.wrl");
    #[cfg(not(feature = "face-file"))]
    let player: Result<Player, WebError> = {
        let _ = bytes;
        Err(WebError::NoFaceFiles)
    };
    match player {
        Ok(p) => add(p),
        Err(e) => fail(e),
    }
}

/// A player of the compact face in the input buffer (`src/compact.rs`:
/// what facekit-vrml.wasm and the page's GLB reader write); its handle, or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_new_model() -> i32 {
    match Player::from_compact(&take_input()) {
        Ok(p) => add(p),
        Err(e) => fail(e),
    }
}

/// Frees a player.
#[unsafe(no_mangle)]
pub extern "C" fn fk_drop(handle: u32) {
    PLAYERS.with(|ps| {
        if let Some(slot) = ps.borrow_mut().get_mut(handle as usize) {
            *slot = None;
        }
    });
}

/// Plays the FAP stream in the input buffer (an FBA bitstream, or .fap
/// text); 0 or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_load_fap(handle: u32) -> i32 {
    let bytes = take_input();
    status(handle, |p| p.load_stream(&bytes, "stream.fap"))
}

/// Plays the built-in demo sequence; 0 or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_load_demo_sequence(handle: u32) -> i32 {
    status(handle, Player::load_demo_sequence)
}

/// The sequence's length in seconds.
#[unsafe(no_mangle)]
pub extern "C" fn fk_duration(handle: u32) -> f64 {
    with_player(handle, |p| p.duration_s()).unwrap_or(0.0)
}

/// The sequence's frame rate.
#[unsafe(no_mangle)]
pub extern "C" fn fk_fps(handle: u32) -> f64 {
    with_player(handle, |p| p.fps()).unwrap_or(25.0)
}

/// Evaluates the face at `time_s`; the frame number, or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_evaluate(handle: u32, time_s: f64) -> i32 {
    with_player(handle, |p| p.evaluate(time_s) as i32).unwrap_or_else(|| fail("no player"))
}

/// The dominant viseme of the last evaluated frame.
#[unsafe(no_mangle)]
pub extern "C" fn fk_viseme(handle: u32) -> u32 {
    with_player(handle, |p| p.viseme()).unwrap_or(0)
}

/// Low-level FAP `fap` (1..=68) of the last evaluated frame (1 and 2: the
/// dominant viseme and expression weights are not FAP values; 0 then).
#[unsafe(no_mangle)]
pub extern "C" fn fk_fap(handle: u32, fap: u32) -> f32 {
    with_player(handle, |p| p.state().fap(fap as usize)).unwrap_or(0.0)
}

/// Pushes low-level FAP `fap` at `value`; 0 or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_set_fap(handle: u32, fap: u32, value: f32) -> i32 {
    status(handle, |p| p.set_fap(fap as usize, value))
}

/// Pushes viseme `viseme` at `weight`; 0 or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_set_viseme(handle: u32, viseme: u32, weight: f32) -> i32 {
    status(handle, |p| p.set_viseme(viseme, weight))
}

/// Pushes expression `expression` at `intensity`; 0 or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_set_expression(handle: u32, expression: u32, intensity: f32) -> i32 {
    status(handle, |p| p.set_expression(expression, intensity))
}

/// Lets go of pushed FAP `fap` (0: all).
#[unsafe(no_mangle)]
pub extern "C" fn fk_clear_faps(handle: u32, fap: u32) {
    with_player(handle, |p| p.clear_faps(fap as usize));
}

/// The number of vertices.
#[unsafe(no_mangle)]
pub extern "C" fn fk_vertex_count(handle: u32) -> u32 {
    with_player(handle, |p| p.vertex_count() as u32).unwrap_or(0)
}

/// The positions' address (3 f32 a vertex).
#[unsafe(no_mangle)]
pub extern "C" fn fk_positions(handle: u32) -> *const f32 {
    with_player(handle, |p| p.positions().as_ptr()).unwrap_or(std::ptr::null())
}

/// The normals' address (3 f32 a vertex).
#[unsafe(no_mangle)]
pub extern "C" fn fk_normals(handle: u32) -> *const f32 {
    with_player(handle, |p| p.normals().as_ptr()).unwrap_or(std::ptr::null())
}

/// The number of indices.
#[unsafe(no_mangle)]
pub extern "C" fn fk_index_count(handle: u32) -> u32 {
    with_player(handle, |p| p.indices().len() as u32).unwrap_or(0)
}

/// The indices' address (u32).
#[unsafe(no_mangle)]
pub extern "C" fn fk_indices(handle: u32) -> *const u32 {
    with_player(handle, |p| p.indices().as_ptr()).unwrap_or(std::ptr::null())
}

/// The number of meshes (draws).
#[unsafe(no_mangle)]
pub extern "C" fn fk_draw_count(handle: u32) -> u32 {
    with_player(handle, |p| p.draws().len() as u32).unwrap_or(0)
}

/// Draw `i` as 14 f32s: first index, index count, diffuse rgb, specular
/// rgb, emissive rgb, ambient intensity, shininess, solid (1 or 0); then
/// the neutral bounds (min xyz, max xyz) as 6 more. An address valid until
/// the next call of this function.
#[unsafe(no_mangle)]
pub extern "C" fn fk_draw(handle: u32, i: u32) -> *const f32 {
    let v = with_player(handle, |p| {
        let (min, max) = p.bounds();
        let mut v = Vec::with_capacity(20);
        match p.draws().get(i as usize) {
            Some(d) => {
                v.extend([d.first_index as f32, d.index_count as f32]);
                v.extend(d.diffuse);
                v.extend(d.specular);
                v.extend(d.emissive);
                v.extend([d.ambient, d.shininess, f32::from(u8::from(d.solid))]);
            }
            None => v.extend([0.0; 14]),
        }
        v.extend(min.to_array());
        v.extend(max.to_array());
        v
    })
    .unwrap_or_else(|| vec![0.0; 20]);
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        *s = v;
        s.as_ptr()
    })
}

/// The GPU path's per-frame work: the state at `time_s`, the FAT mesh
/// tables' inputs and the meshes' matrices (`Player::evaluate_inputs`; the
/// page's gpu.js weights the morph targets from the inputs); the frame
/// number, or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_evaluate_inputs(handle: u32, time_s: f64) -> i32 {
    with_player(handle, |p| p.evaluate_inputs(time_s) as i32).unwrap_or_else(|| fail("no player"))
}

/// Per FAT, its mesh tables' variable and factor (2 f32), as
/// `fk_evaluate_inputs` set them: the address.
#[unsafe(no_mangle)]
pub extern "C" fn fk_table_inputs(handle: u32) -> *const f32 {
    with_player(handle, |p| p.table_inputs().as_ptr()).unwrap_or(std::ptr::null())
}

/// Per mesh, its world matrix (16 f32) and normal matrix (9 f32), both
/// column-major, as `fk_evaluate_inputs` set them.
#[unsafe(no_mangle)]
pub extern "C" fn fk_mesh_matrices(handle: u32) -> *const f32 {
    with_player(handle, |p| p.mesh_matrices().as_ptr()).unwrap_or(std::ptr::null())
}

/// Per mesh, a byte: 1 when the last evaluation left its world matrix
/// mirroring (`Player::mirrored`), so a solid mesh's front is its clockwise
/// side on screen. The address.
#[unsafe(no_mangle)]
pub extern "C" fn fk_mesh_mirrored(handle: u32) -> *const u8 {
    with_player(handle, |p| p.mirrored().as_ptr()).unwrap_or(std::ptr::null())
}

/// Appends the input buffer's bytes to the FBA stream that player `handle`
/// plays as it arrives (`Player::push_stream`): `flags` 1 begins a new
/// stream (replacing the sequence), 2 gives its last bytes. The number of
/// frames these bytes completed, or -1.
#[unsafe(no_mangle)]
pub extern "C" fn fk_stream_push(handle: u32, flags: u32) -> i32 {
    let bytes = take_input();
    match with_player(handle, |p| {
        p.push_stream(&bytes, flags & 1 != 0, flags & 2 != 0)
    }) {
        Some(Ok(n)) => n as i32,
        Some(Err(e)) => fail(e),
        None => fail(format!("no player {handle}")),
    }
}
