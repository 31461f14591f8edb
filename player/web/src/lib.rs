#![deny(unsafe_code)]
#![warn(missing_docs)]
//! facekit in a web page: the player engine behind a small ABI for
//! `wasm32-unknown-unknown`, which `js/facekit.js` (an ES module with its
//! own WebGL2 renderer) drives.
//!
//! Principal types:
//! - [`Player`]: one face and one FAP sequence. It evaluates the face at a
//!   time of the sequence, with the FAPs, viseme and expression the page
//!   pushed on top, into flat world-space position and normal arrays that
//!   the page uploads to WebGL each frame (the CPU path), or into the
//!   FAT mesh tables' inputs and the meshes' matrices, from which the page
//!   weights the morph targets that its vertex shader applies (the GPU
//!   path, [`morph`]).
//! - [`WebError`]: why a face or a FAP file could not be loaded.
//!
//! The ABI itself (`fk_*` exports, wasm32 only) is in the `abi` module; it
//! is a plain C-style ABI over numbers and a shared input buffer rather than
//! wasm-bindgen, so the package is one `.wasm`, a hand-written module and
//! its TypeScript declarations, with no generated glue and no
//! `wasm-bindgen-cli` to install (the reasons are in `player/web/README.md`).
//!
//! The same [`Player`] runs natively, which is how the tests compare the
//! page's frames with the software renderer's.
//!
//! # Example
//! ```
//! use facekit_web::Player;
//!
//! let mut player = Player::demo();
//! assert!(player.duration_s() > 5.0);
//! let frame = player.evaluate(1.0);
//! assert_eq!(frame, 25); // 25 fps
//! // Open the jaw on top of the sequence, as the page's `setFap(3, 400)` does.
//! player.set_fap(3, 400.0).unwrap();
//! player.evaluate(1.0);
//! assert_eq!(player.positions().len(), 3 * player.vertex_count());
//! ```

#[cfg(all(
    target_arch = "wasm32",
    not(any(
        feature = "vrml-module",
        feature = "demo-module",
        feature = "gpu-module",
        feature = "fap-module"
    ))
))]
mod abi;
pub mod compact;
#[cfg(all(
    target_arch = "wasm32",
    any(
        feature = "vrml-module",
        feature = "demo-module",
        feature = "gpu-module",
        feature = "fap-module"
    )
))]
mod face_module;
pub mod feed;
pub mod morph;
pub mod sequence;

use fap_source::{FapSource, Pull, SourceError, StreamInfo};
use fat::{FaceModel, FapFrame};
use glam::{Mat4, Vec3};
use player::{DeformedFace, Engine, FapState, Step, Timeline};

/// The longest sequence a player holds, in frames: an hour at 25 fps. A
/// state is 360 bytes, so this bounds a sequence's memory to about 32 MB.
pub const MAX_SEQUENCE_FRAMES: usize = 90_000;

/// Why a face or a FAP file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// The face model file is malformed (the message says file:line:column).
    #[cfg(feature = "face-file")]
    #[error("{0}")]
    Face(#[from] fat::format::FormatError),
    /// The compact face is malformed (the message says at which byte).
    #[error("{0}")]
    Compact(#[from] compact::CompactError),
    /// This build reads no face model files (feature `face-file`).
    #[error("this build of facekit-web reads no face model files (feature `face-file`)")]
    NoFaceFiles,
    /// The face model cannot be played.
    #[error("{0}")]
    Engine(#[from] player::EngineError),
    /// The .fap file is malformed (the message says file:line:column).
    #[cfg(feature = "fap-text")]
    #[error("{0}")]
    Fap(#[from] fap_codec::text::TextError),
    /// This build reads no .fap text (feature `fap-text`; the page's core
    /// has `facekit-fap.wasm` turn it into a compact sequence first).
    #[error("this build of facekit-web reads no .fap text (feature `fap-text`)")]
    NoFapText,
    /// The compact sequence is malformed (the message says at which byte).
    #[error("{0}")]
    Sequence(#[from] sequence::SequenceError),
    /// The FBA bitstream is malformed (the message says at which bit).
    #[error("stream.fba: {0}")]
    Fba(#[from] fap_codec::fba::FbaError),
    /// The FAP stream could not be played.
    #[error("{0}")]
    Timeline(#[from] player::TimelineError),
    /// The sequence has more frames than [`MAX_SEQUENCE_FRAMES`].
    #[error("the FAP sequence has more than {MAX_SEQUENCE_FRAMES} frames")]
    TooLong,
    /// Bytes pushed after no stream's first ones (or after the stream
    /// ended, failed, or another sequence replaced it).
    #[error("stream.fba: no stream begun (push its first bytes with begin)")]
    NoStream,
    /// A FAP number, viseme, expression or value pushed from the page is
    /// out of range.
    #[error("{0}")]
    Value(String),
}

/// What the page draws one mesh with: a range of [`Player::indices`] and
/// its material, as `facekit-render` shades it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshDraw {
    /// First index of the mesh's triangles in [`Player::indices`].
    pub first_index: u32,
    /// How many indices (3 per triangle).
    pub index_count: u32,
    /// Diffuse colour, linear 0..1.
    pub diffuse: [f32; 3],
    /// Specular colour.
    pub specular: [f32; 3],
    /// Emissive colour.
    pub emissive: [f32; 3],
    /// VRML `ambientIntensity`.
    pub ambient: f32,
    /// VRML `shininess` (0..1; the exponent is 128 times it).
    pub shininess: f32,
    /// The mesh is `solid`: its triangles seen from behind are not drawn
    /// (which side is the front this frame: [`Player::mirrored`]).
    pub solid: bool,
}

/// One face and one FAP sequence, evaluated for the page.
pub struct Player {
    engine: Engine,
    face: DeformedFace,
    /// The sequence's output frames: times in microseconds, strictly
    /// increasing (integers, so a frame's own time finds that frame exactly).
    times: Vec<i64>,
    states: Vec<FapState>,
    fps: f64,
    duration_s: f64,
    /// The FAPs pushed from the page; they override the sequence's.
    overlay: FapFrame,
    state: FapState,
    /// Where each mesh's vertices start in the flat arrays.
    vertex_offsets: Vec<usize>,
    positions: Vec<f32>,
    normals: Vec<f32>,
    indices: Vec<u32>,
    draws: Vec<MeshDraw>,
    /// The neutral face's world bounding box, which the camera frames.
    bounds: (Vec3, Vec3),
    /// Per FAT, its tables' variable and factor: what
    /// [`Player::evaluate_inputs`] last wrote.
    table_inputs: Vec<f32>,
    /// Per mesh, [`MESH_MATRIX_FLOATS`]: what [`Player::evaluate_inputs`]
    /// last wrote.
    mesh_matrices: Vec<f32>,
    /// Per mesh, 1 when its world matrix mirrors (a negative determinant):
    /// what the last evaluation left.
    mirrored: Vec<u8>,
    /// The stream arriving into the sequence ([`Player::push_stream`]),
    /// until it ends or another sequence replaces it.
    stream: Option<feed::FbaFeed>,
}

/// Floats per mesh in [`Player::mesh_matrices`]: the world matrix (16,
/// column-major) and the normal matrix (9, column-major).
pub const MESH_MATRIX_FLOATS: usize = 25;

impl Player {
    /// The built-in demo face playing the built-in demo sequence.
    pub fn demo() -> Player {
        let mut p = Player::new(&facekit_demo::face()).expect("the demo face is valid");
        p.load_source(facekit_demo::sequence())
            .expect("the demo sequence plays");
        p
    }

    /// A player for a facekit face model file (`.wrl`; `name` is what
    /// errors call it), with no sequence (the neutral face) until
    /// [`Player::load_fap`] or [`Player::load_demo_sequence`].
    #[cfg(feature = "face-file")]
    pub fn from_face_file(bytes: &[u8], name: &str) -> Result<Player, WebError> {
        let model = fat::format::read(bytes, name)?;
        Player::new(&model)
    }

    /// A player for a compact face ([`compact`]: what `facekit-vrml.wasm`
    /// and the page's GLB reader hand the core), with no sequence.
    pub fn from_compact(bytes: &[u8]) -> Result<Player, WebError> {
        Player::new(&compact::read(bytes)?)
    }

    /// A player for `model`, with no sequence.
    pub fn new(model: &FaceModel) -> Result<Player, WebError> {
        let engine = Engine::new(model)?;
        let mut face = engine.new_output();
        let state = FapState::default();
        engine.evaluate(&state, &mut face);
        let mut vertex_offsets = Vec::with_capacity(model.meshes.len());
        let mut indices = Vec::new();
        let mut draws = Vec::with_capacity(model.meshes.len());
        let mut total = 0usize;
        for m in &model.meshes {
            vertex_offsets.push(total);
            let first_index = indices.len() as u32;
            // Engine::new validated the indices, so each one is in range.
            indices.extend(m.triangles.iter().flatten().map(|&i| i + total as u32));
            let mat = &m.material;
            draws.push(MeshDraw {
                first_index,
                index_count: indices.len() as u32 - first_index,
                diffuse: mat.diffuse,
                specular: mat.specular,
                emissive: mat.emissive,
                ambient: mat.ambient_intensity,
                shininess: mat.shininess,
                solid: m.solid,
            });
            total += m.positions.len();
        }
        let mut p = Player {
            table_inputs: vec![0.0; model.fats.len() * 2],
            mesh_matrices: vec![0.0; model.meshes.len() * MESH_MATRIX_FLOATS],
            mirrored: vec![0; model.meshes.len()],
            engine,
            face,
            times: Vec::new(),
            states: Vec::new(),
            fps: 25.0,
            duration_s: 0.0,
            overlay: FapFrame::default(),
            state,
            vertex_offsets,
            positions: vec![0.0; total * 3],
            normals: vec![0.0; total * 3],
            indices,
            draws,
            bounds: (Vec3::ZERO, Vec3::ZERO),
            stream: None,
        };
        p.write_arrays();
        p.note_mirrors();
        p.bounds = bounds_of(&p.positions);
        Ok(p)
    }

    /// Plays the built-in demo sequence (on any face: it drives the
    /// standard FAPs, visemes and expressions).
    pub fn load_demo_sequence(&mut self) -> Result<(), WebError> {
        self.load_source(facekit_demo::sequence())
    }

    /// Plays a `.fap` text file (`name` is what errors call it).
    #[cfg(feature = "fap-text")]
    pub fn load_fap(&mut self, bytes: &[u8], name: &str) -> Result<(), WebError> {
        let (info, frames) = fap_text(bytes, name)?;
        self.load_frames(info, frames)
    }

    /// Plays a compact sequence ([`sequence`]: what `facekit-fap.wasm`
    /// makes of a `.fap` file for the page's core).
    pub fn load_compact_sequence(&mut self, bytes: &[u8]) -> Result<(), WebError> {
        let (info, frames) = sequence::read(bytes)?;
        self.load_frames(info, frames)
    }

    fn load_frames(&mut self, info: StreamInfo, frames: Vec<FapFrame>) -> Result<(), WebError> {
        self.load_source(Frames {
            info,
            frames: frames.into_iter(),
            more: false,
        })
    }

    /// Plays an MPEG-4 FBA bitstream (`.fba`, as `facekit encode` writes).
    /// (A stream all of whose bytes are here: the page's streams arrive
    /// through [`Player::push_stream`], whose decoding this shares.) A
    /// malformed stream leaves the sequence as it was.
    pub fn load_fba(&mut self, bytes: &[u8]) -> Result<(), WebError> {
        self.stream = None;
        let before = (
            std::mem::take(&mut self.times),
            std::mem::take(&mut self.states),
            self.fps,
            self.duration_s,
        );
        let done = feed::FbaFeed::default().push(self, bytes, true);
        if done.is_err() {
            (self.times, self.states, self.fps, self.duration_s) = before;
        }
        done.map(drop)
    }

    /// The next bytes of an FBA stream as they arrive (any cut: a record
    /// of `facekit serve`'s): only the frames they complete are decoded
    /// ([`feed::FbaFeed`]) and appended to the sequence. `begin`: the
    /// stream's first bytes, which replace the sequence; `end`: its last.
    /// Returns how many frames these bytes completed. After an error, or
    /// once another sequence is loaded, the stream is over
    /// ([`WebError::NoStream`] until a new one begins).
    pub fn push_stream(&mut self, bytes: &[u8], begin: bool, end: bool) -> Result<usize, WebError> {
        let mut feed = match self.stream.take() {
            _ if begin => feed::FbaFeed::default(),
            Some(f) => f,
            None => return Err(WebError::NoStream),
        };
        let done = feed.push(self, bytes, end);
        if done.is_ok() && !end {
            self.stream = Some(feed);
        }
        done
    }

    /// Plays a FAP stream given as bytes: an FBA bitstream when it opens
    /// with an MPEG-4 start code (`00 00 01`), otherwise a `.fap` text file.
    pub fn load_stream(&mut self, bytes: &[u8], name: &str) -> Result<(), WebError> {
        if bytes.starts_with(&[0, 0, 1]) {
            self.load_fba(bytes)
        } else if bytes.starts_with(sequence::MAGIC) {
            self.load_compact_sequence(bytes)
        } else {
            #[cfg(feature = "fap-text")]
            return self.load_fap(bytes, name);
            #[cfg(not(feature = "fap-text"))]
            {
                let _ = name;
                Err(WebError::NoFapText)
            }
        }
    }

    /// Plays `source` at its own rate: its output frames are held, so
    /// seeking and looping are exact.
    pub fn load_source(&mut self, source: impl FapSource) -> Result<(), WebError> {
        let mut timeline = Timeline::at_source_rate(source)?;
        let info = timeline.info().clone();
        let mut times = Vec::new();
        let mut states = Vec::new();
        // A page cannot wait for a live source here; an in-memory source is
        // never pending, and a pending one ends the sequence where it is.
        while let Step::Frame(f) = timeline.step()? {
            if states.len() >= MAX_SEQUENCE_FRAMES {
                return Err(WebError::TooLong);
            }
            times.push(f.time_us);
            states.push(f.state);
        }
        self.fps = info.fps();
        self.duration_s = info
            .duration_us
            .map(|d| d as f64 * 1e-6)
            .unwrap_or_else(|| {
                times
                    .last()
                    .map_or(0.0, |&t| t as f64 * 1e-6 + 1.0 / self.fps)
            });
        self.stream = None;
        self.times = times;
        self.states = states;
        Ok(())
    }

    /// The sequence's length in seconds (0 without one).
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The sequence's frame rate.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// How many frames the sequence holds.
    pub fn frame_count(&self) -> usize {
        self.states.len()
    }

    /// The sequence's state at `time_s` (linear between its frames, held
    /// before the first and after the last), neutral without a sequence.
    pub fn sequence_state(&self, time_s: f64) -> FapState {
        let t = (time_s * 1e6).round() as i64;
        let i = self.times.partition_point(|&x| x <= t);
        match (i.checked_sub(1), self.states.get(i)) {
            (None, Some(s)) => s.clone(),
            (None, None) => FapState::default(),
            (Some(a), None) => self.states[a].clone(),
            (Some(a), Some(b)) => {
                let (ta, tb) = (self.times[a], self.times[i]);
                FapState::lerp(&self.states[a], b, (t - ta) as f32 / (tb - ta) as f32)
            }
        }
    }

    /// The state at `time_s` with the pushed FAPs on top: what
    /// [`Player::evaluate`] draws.
    pub fn state_at(&self, time_s: f64) -> FapState {
        let mut s = self.sequence_state(time_s);
        s.apply(&self.overlay);
        s
    }

    /// Evaluates the face at `time_s` into [`Player::positions`] and
    /// [`Player::normals`]; returns the number of the sequence frame shown.
    pub fn evaluate(&mut self, time_s: f64) -> u32 {
        self.state = self.state_at(time_s);
        self.engine.evaluate(&self.state, &mut self.face);
        self.write_arrays();
        self.note_mirrors();
        (time_s.max(0.0) * self.fps + 1e-6).floor() as u32
    }

    /// Which meshes the transforms now mirror: their triangles wind the
    /// other way on screen, so the side a solid mesh culls turns too.
    fn note_mirrors(&mut self) {
        for (m, world) in self.mirrored.iter_mut().zip(&self.face.mesh_world) {
            *m = u8::from(world.determinant() < 0.0);
        }
    }

    /// Per mesh, 1 when the last [`Player::evaluate`] or
    /// [`Player::evaluate_inputs`] left its world matrix mirroring (a
    /// negative determinant, which turns its triangles' winding: a solid
    /// mesh's front is then the clockwise side), else 0.
    pub fn mirrored(&self) -> &[u8] {
        &self.mirrored
    }

    /// The GPU path's [`Player::evaluate`]: the state at `time_s`, the
    /// FAT mesh tables' inputs ([`Player::table_inputs`], from which
    /// [`morph::MorphSet::set_weights`] weights the morph targets) and each
    /// mesh's matrices ([`Player::mesh_matrices`]), without deforming
    /// anything on the CPU; returns the number of the sequence frame shown.
    /// [`Player::positions`] and [`Player::normals`] are left as they were.
    pub fn evaluate_inputs(&mut self, time_s: f64) -> u32 {
        self.state = self.state_at(time_s);
        for (input, out) in self
            .engine
            .table_inputs(&self.state)
            .zip(self.table_inputs.chunks_exact_mut(2))
        {
            out.copy_from_slice(&[input.variable, input.factor]);
        }
        self.engine.update_transforms(&self.state, &mut self.face);
        for (world, out) in self
            .face
            .mesh_world
            .iter()
            .zip(self.mesh_matrices.chunks_exact_mut(MESH_MATRIX_FLOATS))
        {
            out[..16].copy_from_slice(&world.to_cols_array());
            let n = glam::Mat3::from_mat4(normal_matrix(*world));
            out[16..].copy_from_slice(&n.to_cols_array());
        }
        self.note_mirrors();
        (time_s.max(0.0) * self.fps + 1e-6).floor() as u32
    }

    /// Per FAT (the model's order), the variable and the factor of its mesh
    /// tables ([`player::TableInput`]) that [`Player::evaluate_inputs`] last
    /// wrote: two floats a FAT.
    pub fn table_inputs(&self) -> &[f32] {
        &self.table_inputs
    }

    /// Per mesh, [`MESH_MATRIX_FLOATS`] floats: the world and normal
    /// matrices [`Player::evaluate_inputs`] last wrote.
    pub fn mesh_matrices(&self) -> &[f32] {
        &self.mesh_matrices
    }

    /// The face as [`Player::evaluate`] last left it (for a software render
    /// of the same frame).
    pub fn deformed(&self) -> &DeformedFace {
        &self.face
    }

    /// The state [`Player::evaluate`] last drew.
    pub fn state(&self) -> &FapState {
        &self.state
    }

    /// The viseme with the largest weight in the last evaluated state, 0
    /// (neutral) when none has any.
    pub fn viseme(&self) -> u32 {
        let mut best = (0, 0.0);
        for (v, &w) in self.state.visemes.iter().enumerate().skip(1) {
            if w > best.1 {
                best = (v as u32, w);
            }
        }
        best.0
    }

    /// Sets low-level FAP `fap` (3..=68) to `value` FAPU counts over the
    /// sequence until [`Player::clear_faps`].
    pub fn set_fap(&mut self, fap: usize, value: f32) -> Result<(), WebError> {
        if !value.is_finite() {
            return Err(WebError::Value(format!("FAP {fap}: {value} is not finite")));
        }
        self.overlay
            .set(fap, value)
            .map_err(|e| WebError::Value(e.to_string()))
    }

    /// Shows viseme `viseme` (0..=14) at `weight` (0..=1) instead of the
    /// sequence's, until [`Player::clear_faps`].
    pub fn set_viseme(&mut self, viseme: u32, weight: f32) -> Result<(), WebError> {
        if viseme > 14 || !(0.0..=1.0).contains(&weight) {
            return Err(WebError::Value(format!(
                "viseme {viseme} at {weight}: expected a viseme 0..=14 at a weight 0..=1"
            )));
        }
        self.overlay.viseme = fat::Viseme {
            select1: viseme as u8,
            select2: 0,
            blend: (weight * 63.0).round() as u8,
            def: false,
        };
        self.overlay.mask.set(1, true);
        Ok(())
    }

    /// Shows expression `expression` (0..=6) at `intensity` (0..=1) instead
    /// of the sequence's, until [`Player::clear_faps`].
    pub fn set_expression(&mut self, expression: u32, intensity: f32) -> Result<(), WebError> {
        if expression > 6 || !(0.0..=1.0).contains(&intensity) {
            return Err(WebError::Value(format!(
                "expression {expression} at {intensity}: expected an expression 0..=6 at an intensity 0..=1"
            )));
        }
        self.overlay.expression = fat::Expression {
            select1: expression as u8,
            intensity1: (intensity * 63.0).round() as u8,
            ..fat::Expression::default()
        };
        self.overlay.mask.set(2, true);
        Ok(())
    }

    /// Lets go of FAP `fap` (1 the viseme, 2 the expression, 3..=68), or of
    /// every pushed FAP when `fap` is 0.
    pub fn clear_faps(&mut self, fap: usize) {
        if fap == 0 {
            self.overlay = FapFrame::default();
        } else if fap <= fat::FAP_COUNT {
            self.overlay.mask.set(fap, false);
        }
    }

    /// How many vertices all meshes hold together.
    pub fn vertex_count(&self) -> usize {
        self.positions.len() / 3
    }

    /// How many vertices mesh `mesh` holds (0 for no such mesh); mesh `m`'s
    /// come after those of meshes `0..m` in the flat arrays.
    pub fn mesh_vertex_count(&self, mesh: usize) -> usize {
        let Some(&start) = self.vertex_offsets.get(mesh) else {
            return 0;
        };
        let end = self
            .vertex_offsets
            .get(mesh + 1)
            .copied()
            .unwrap_or(self.vertex_count());
        end.saturating_sub(start).min(self.vertex_count())
    }

    /// World-space positions, `x, y, z` per vertex, all meshes one after
    /// the other.
    pub fn positions(&self) -> &[f32] {
        &self.positions
    }

    /// World-space unit normals, as [`Player::positions`].
    pub fn normals(&self) -> &[f32] {
        &self.normals
    }

    /// Triangle indices into the flat arrays, mesh after mesh.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// One draw per mesh.
    pub fn draws(&self) -> &[MeshDraw] {
        &self.draws
    }

    /// The neutral face's world bounding box (min, max): the page's camera
    /// frames it as `facekit_render::Camera::framing` does.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    fn write_arrays(&mut self) {
        for (mi, mesh) in self.face.meshes.iter().enumerate() {
            let world = self.face.mesh_world[mi];
            let normal_m = normal_matrix(world);
            let base = self.vertex_offsets[mi] * 3;
            let n = mesh.positions.len() * 3;
            let (pos, nor) = (
                &mut self.positions[base..base + n],
                &mut self.normals[base..base + n],
            );
            for (k, (p, nv)) in mesh.positions.iter().zip(&mesh.normals).enumerate() {
                let p = world.transform_point3(*p);
                let nv = normal_m.transform_vector3(*nv).normalize_or_zero();
                pos[k * 3..k * 3 + 3].copy_from_slice(&p.to_array());
                nor[k * 3..k * 3 + 3].copy_from_slice(&nv.to_array());
            }
        }
    }
}

/// The frames of a `.fap` text file (`name` is what errors call it) and
/// the stream's rate and duration.
#[cfg(feature = "fap-text")]
pub fn fap_text(bytes: &[u8], name: &str) -> Result<(StreamInfo, Vec<FapFrame>), WebError> {
    let mut reader =
        fap_codec::text::FapFileReader::with_path(bytes, Some(std::path::PathBuf::from(name)))?;
    let fps = reader.header().fps;
    let declared = reader.header().frame_count;
    let mut frames = Vec::new();
    while let Some(f) = reader.next_numbered() {
        if frames.len() >= MAX_SEQUENCE_FRAMES {
            return Err(WebError::TooLong);
        }
        frames.push(f?.frame);
    }
    let (fps_num, fps_den) = StreamInfo::fps_fraction(fps).unwrap_or((25, 1));
    let duration_us = (declared > 0)
        .then(|| (declared as f64 * 1e6 * fps_den as f64 / fps_num as f64) as i64)
        .or_else(|| frames.last().map(|f| f.time_us));
    Ok((
        StreamInfo {
            fps_num,
            fps_den,
            duration_us,
        },
        frames,
    ))
}

fn normal_matrix(world: Mat4) -> Mat4 {
    world.inverse().transpose()
}

fn bounds_of(positions: &[f32]) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for p in positions.chunks_exact(3) {
        let p = Vec3::new(p[0], p[1], p[2]);
        min = min.min(p);
        max = max.max(p);
    }
    if min.x > max.x {
        (Vec3::splat(-1.0), Vec3::ONE)
    } else {
        (min, max)
    }
}

/// Frames read into memory, played as a source; `more`: more will come
/// (`Pending` after these: [`feed::FbaFeed`]).
struct Frames {
    info: StreamInfo,
    frames: std::vec::IntoIter<FapFrame>,
    more: bool,
}

impl FapSource for Frames {
    fn info(&self) -> StreamInfo {
        self.info.clone()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        let end = if self.more { Pull::Pending } else { Pull::End };
        Ok(self.frames.next().map_or(end, Pull::Frame))
    }
}
