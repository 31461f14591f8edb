//! ARKit's 52 blendshapes to MPEG-4 FAPs and back, through a mapping file.
//!
//! The mapping is data: [`ArkitMapping::default`] is the shipped
//! `mappings/arkit.toml` (embedded), and a user's edited copy is read with
//! [`ArkitMapping::from_toml`] or [`ArkitMapping::from_file`]. The file's
//! comments document its keys.
//!
//! ```
//! use fap_tracking::arkit::{ARKIT_BLENDSHAPES, ArkitMapping, index_of};
//!
//! let mapping = ArkitMapping::default();
//! let mut weights = [0.0f32; 52];
//! weights[index_of("jawOpen").unwrap()] = 0.5;
//! weights[index_of("EyeBlinkLeft").unwrap()] = 1.0; // Live Link Face's spelling
//! let frame = mapping.map(&weights, None, None);
//! assert_eq!(frame.get(3), Some(400.0)); // open_jaw, MNS
//! assert_eq!(frame.get(19), Some(940.0)); // close_t_l_eyelid, IRISD
//! assert_eq!(frame.get(48), None); // no head angles given: no head FAPs
//!
//! // And back: the shapes that made the frame are the strongest found.
//! let back = mapping.unmap(&frame);
//! assert!((back[index_of("jawOpen").unwrap()] - 0.5).abs() < 0.05);
//! assert!(back[index_of("eyeBlinkLeft").unwrap()] > 0.9);
//! assert_eq!(ARKIT_BLENDSHAPES.len(), 52);
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use fap_plugin::{FAP_COUNT, FapFrame, FapMask};
use serde::Deserialize;
use toml::Spanned;

use crate::mapping::{MappingError, check_fap, invalid, read_mapping, toml_syntax};

/// ARKit's blendshape names in ARKit's (`ARFaceAnchor.BlendShapeLocation`)
/// order, the order of every `[f32; 52]` weight array in this crate. It is
/// the order of `fat_compose::morph_sets::ARKIT`, which bakes the same
/// names into a GLB (a test keeps the two equal). Live Link Face CSV files
/// list them in another order (and PascalCase): readers find columns by
/// name with [`index_of`].
///
/// The names are written once, as the keys of the shipped mapping's
/// `[blendshapes]` table (`mappings/arkit.toml`), and read from it when
/// the crate is compiled.
pub const ARKIT_BLENDSHAPES: [&str; 52] = blendshape_keys(DEFAULT_ARKIT_TOML);

/// The keys of the `[blendshapes]` table of the shipped mapping, in order:
/// the lines `name = { ... }` after the line `[blendshapes]`. A compile
/// error if there are not exactly 52.
const fn blendshape_keys(toml: &str) -> [&str; 52] {
    let b = toml.as_bytes();
    let mut names = [""; 52];
    let mut count = 0;
    let mut in_table = false;
    let mut line = 0;
    while line < b.len() {
        let mut end = line;
        while end < b.len() && b[end] != b'\n' {
            end += 1;
        }
        if b[line] == b'[' {
            in_table = matches_at(b, line, b"[blendshapes]");
        } else if in_table && b[line].is_ascii_alphabetic() {
            let mut key = line;
            while key < end && b[key].is_ascii_alphanumeric() {
                key += 1;
            }
            assert!(count < 52, "arkit.toml: more than 52 blendshapes");
            let (head, _) = b.split_at(key);
            let (_, name) = head.split_at(line);
            names[count] = match core::str::from_utf8(name) {
                Ok(n) => n,
                Err(_) => panic!("arkit.toml: a name that is not UTF-8"),
            };
            count += 1;
        }
        line = end + 1;
    }
    assert!(count == 52, "arkit.toml: fewer than 52 blendshapes");
    names
}

/// Whether `b[at..]` starts with `what`.
const fn matches_at(b: &[u8], at: usize, what: &[u8]) -> bool {
    if b.len() - at < what.len() {
        return false;
    }
    let mut i = 0;
    while i < what.len() {
        if b[at + i] != what[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The index in [`ARKIT_BLENDSHAPES`] of `name`, compared without regard
/// to ASCII case (ARKit's `eyeBlinkLeft`, Live Link Face's `EyeBlinkLeft`).
pub fn index_of(name: &str) -> Option<usize> {
    ARKIT_BLENDSHAPES
        .iter()
        .position(|n| n.eq_ignore_ascii_case(name))
}

/// The shipped mapping, `mappings/arkit.toml`.
pub const DEFAULT_ARKIT_TOML: &str = include_str!("../mappings/arkit.toml");

/// One angle of a tracker (radians) as one FAP: `fap = angle * gain`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotation {
    /// The FAP driven (3..=68; 48-50 for the head, 23-26 for the eyes).
    pub fap: usize,
    /// FAP units per radian: 100000 is radians to AU (1e-5 rad), its sign
    /// the tracker's convention against the standard's.
    pub gain: f32,
}

/// The angles a frame may carry, in the order of [`ArkitMapping::rotations`]
/// and of the `[rotations]` keys of the mapping file.
pub const ROTATION_KEYS: [&str; 7] = [
    "head_yaw",
    "head_pitch",
    "head_roll",
    "left_eye_yaw",
    "left_eye_pitch",
    "right_eye_yaw",
    "right_eye_pitch",
];

/// The ARKit blendshapes (and head and eye angles) as FAPs: a mapping file
/// read into tables. See the [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct ArkitMapping {
    /// Per blendshape (in [`ARKIT_BLENDSHAPES`] order), the FAP values it
    /// drives at weight 1.
    pub shapes: Vec<Vec<(usize, f32)>>,
    /// Per angle (in [`ROTATION_KEYS`] order), its FAP, if the file maps it.
    pub rotations: [Option<Rotation>; 7],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArkit {
    #[serde(default)]
    rotations: BTreeMap<Spanned<String>, Spanned<Rotation>>,
    #[serde(default)]
    blendshapes: BTreeMap<Spanned<String>, BTreeMap<Spanned<String>, Spanned<f64>>>,
}

impl Default for ArkitMapping {
    /// The shipped `mappings/arkit.toml`.
    fn default() -> Self {
        // The embedded file is checked by the tests; it cannot fail here.
        ArkitMapping::from_toml_named(DEFAULT_ARKIT_TOML, "<default arkit.toml>")
            .expect("the shipped arkit.toml is valid")
    }
}

impl ArkitMapping {
    /// Reads a mapping from TOML text (errors name the file `<arkit
    /// mapping>`; [`ArkitMapping::from_toml_named`] gives it a name).
    pub fn from_toml(text: &str) -> Result<ArkitMapping, MappingError> {
        ArkitMapping::from_toml_named(text, "<arkit mapping>")
    }

    /// Reads a mapping file (a regular file of at most
    /// [`MAX_MAPPING_BYTES`](crate::mapping::MAX_MAPPING_BYTES)).
    pub fn from_file(path: &Path) -> Result<ArkitMapping, MappingError> {
        let text = read_mapping(path)?;
        ArkitMapping::from_toml_named(&text, &path.display().to_string())
    }

    /// Reads a mapping from TOML text; `file` names it in errors, which
    /// give the line and column of the offending key or value.
    pub fn from_toml_named(text: &str, file: &str) -> Result<ArkitMapping, MappingError> {
        let raw: RawArkit = toml::from_str(text).map_err(|e| toml_syntax(file, text, &e))?;
        let mut rotations = [None; 7];
        for (key, rotation) in &raw.rotations {
            let Some(i) = ROTATION_KEYS.iter().position(|k| *k == key.get_ref()) else {
                return Err(invalid(
                    file,
                    text,
                    key.span().start,
                    format!(
                        "unknown angle {:?}: expected one of {}",
                        key.get_ref(),
                        ROTATION_KEYS.join(", ")
                    ),
                ));
            };
            let r = *rotation.get_ref();
            check_fap(r.fap).map_err(|m| invalid(file, text, rotation.span().start, m))?;
            if !r.gain.is_finite() {
                return Err(invalid(
                    file,
                    text,
                    rotation.span().start,
                    "the gain is not a finite number".into(),
                ));
            }
            rotations[i] = Some(r);
        }
        let mut shapes = vec![Vec::new(); 52];
        for (name, faps) in &raw.blendshapes {
            let Some(i) = index_of(name.get_ref()) else {
                return Err(invalid(
                    file,
                    text,
                    name.span().start,
                    format!(
                        "{:?} is not one of ARKit's 52 blendshape names (eyeBlinkLeft ... tongueOut)",
                        name.get_ref()
                    ),
                ));
            };
            for (fap, value) in faps {
                let n = fap
                    .get_ref()
                    .parse::<usize>()
                    .map_err(|_| format!("{:?} is not a FAP number", fap.get_ref()))
                    .and_then(check_fap)
                    .map_err(|m| invalid(file, text, fap.span().start, m))?;
                let v = *value.get_ref();
                if !v.is_finite() || v.abs() > 1e7 {
                    return Err(invalid(
                        file,
                        text,
                        value.span().start,
                        "expected a finite FAP value (at most 1e7 units)".into(),
                    ));
                }
                shapes[i].push((n, v as f32));
            }
            // The file's order of FAPs is kept for reading; sorting makes
            // equal mappings compare equal.
            shapes[i].sort_by_key(|&(n, _)| n);
        }
        Ok(ArkitMapping { shapes, rotations })
    }

    /// Every FAP the blendshapes can drive.
    pub fn shape_mask(&self) -> FapMask {
        let mut mask = FapMask::default();
        for &(n, _) in self.shapes.iter().flatten() {
            mask.set(n, true);
        }
        mask
    }

    /// The FAP frame of one set of tracker values (its `time_us` is 0: the
    /// caller stamps it).
    ///
    /// - `weights`: the 52 blendshape weights in [`ARKIT_BLENDSHAPES`]
    ///   order (normally 0..=1; a non-finite weight counts as 0). Every FAP
    ///   a blendshape can drive is sent, 0 where no shape moves it, so a
    ///   face at rest returns to neutral.
    /// - `head`: `[yaw, pitch, roll]` in radians, if the tracker has them
    ///   (Live Link Face's `HeadYaw, HeadPitch, HeadRoll`).
    /// - `eyes`: `[left_yaw, left_pitch, right_yaw, right_pitch]` in
    ///   radians, if the tracker has them. Then these angles drive their
    ///   FAPs (23-26) and the blendshapes' terms on those FAPs are left
    ///   out, so the gaze is not counted twice (the eyeLook* shapes still
    ///   move the eyelids).
    pub fn map(
        &self,
        weights: &[f32; 52],
        head: Option<[f32; 3]>,
        eyes: Option<[f32; 4]>,
    ) -> FapFrame {
        let mut values = [0.0f32; FAP_COUNT];
        let mut mask = self.shape_mask();
        let mut angle_faps = FapMask::default();
        let mut angles = [None; 7];
        if let Some(h) = head {
            angles[..3].copy_from_slice(&h.map(Some));
        }
        if let Some(e) = eyes {
            angles[3..].copy_from_slice(&e.map(Some));
            for r in self.rotations[3..].iter().flatten() {
                angle_faps.set(r.fap, true);
            }
        }
        for (shape, &w) in self.shapes.iter().zip(weights) {
            if w == 0.0 || !w.is_finite() {
                continue;
            }
            for &(n, v) in shape {
                if !angle_faps.contains(n) {
                    values[n - 1] += w * v;
                }
            }
        }
        for (r, a) in self.rotations.iter().zip(angles) {
            if let (Some(r), Some(a)) = (r, a) {
                let a = if a.is_finite() { a } else { 0.0 };
                values[r.fap - 1] += a * r.gain;
                mask.set(r.fap, true);
            }
        }
        for n in 1..=FAP_COUNT {
            if !mask.contains(n) {
                values[n - 1] = 0.0;
            }
        }
        FapFrame {
            mask,
            values,
            ..FapFrame::default()
        }
    }

    /// The blendshape weights (0..=1, [`ARKIT_BLENDSHAPES`] order) whose
    /// [`map`](Self::map) comes nearest to `frame`'s FAPs: the inverse, for
    /// exporting a FAP stream to ARKit rigs.
    ///
    /// It is a least-squares fit with weights bounded to [0, 1] (projected
    /// coordinate descent, a fixed number of sweeps, deterministic), each
    /// FAP scaled by the largest value any blendshape gives it so that the
    /// eyeball angles (tens of thousands of AU) do not drown the lips (a
    /// few hundred MNS). A FAP the frame does not carry counts as 0. Shapes
    /// that several others can stand in for share the weight; the strongest
    /// shapes of a frame that came from [`map`](Self::map) come back.
    pub fn unmap(&self, frame: &FapFrame) -> [f32; 52] {
        let mut scale = [0.0f32; FAP_COUNT];
        for &(n, v) in self.shapes.iter().flatten() {
            scale[n - 1] = scale[n - 1].max(v.abs());
        }
        let target: Vec<f32> = (1..=FAP_COUNT)
            .map(|n| match frame.get(n) {
                Some(v) if scale[n - 1] > 0.0 && v.is_finite() => v / scale[n - 1],
                _ => 0.0,
            })
            .collect();
        // Columns of the design matrix, scaled, and their squared norms.
        let cols: Vec<Vec<(usize, f32)>> = self
            .shapes
            .iter()
            .map(|s| s.iter().map(|&(n, v)| (n - 1, v / scale[n - 1])).collect())
            .collect();
        let norms: Vec<f32> = cols
            .iter()
            .map(|c| c.iter().map(|&(_, v)| v * v).sum())
            .collect();
        let mut weights = [0.0f32; 52];
        let mut residual = target.clone();
        for _ in 0..UNMAP_SWEEPS {
            for (i, col) in cols.iter().enumerate() {
                if norms[i] == 0.0 {
                    continue;
                }
                let dot: f32 = col.iter().map(|&(k, v)| v * residual[k]).sum();
                let w = (weights[i] + dot / norms[i]).clamp(0.0, 1.0);
                let dw = w - weights[i];
                if dw != 0.0 {
                    for &(k, v) in col {
                        residual[k] -= dw * v;
                    }
                    weights[i] = w;
                }
            }
        }
        weights
    }

    /// The head `[yaw, pitch, roll]` and eye `[left_yaw, left_pitch,
    /// right_yaw, right_pitch]` angles (radians) of `frame`, through the
    /// `[rotations]` gains; an angle whose FAP the frame does not carry (or
    /// that the mapping does not map) is 0. The eye angles read FAPs 23-26,
    /// which the eyeLook* shapes of [`unmap`](Self::unmap) read too: an
    /// exporter writes one or the other.
    pub fn unmap_angles(&self, frame: &FapFrame) -> ([f32; 3], [f32; 4]) {
        let mut a = [0.0f32; 7];
        for (slot, r) in a.iter_mut().zip(&self.rotations) {
            if let Some(r) = r
                && r.gain != 0.0
                && let Some(v) = frame.get(r.fap)
            {
                *slot = v / r.gain;
            }
        }
        ([a[0], a[1], a[2]], [a[3], a[4], a[5], a[6]])
    }
}

/// Coordinate-descent sweeps of [`ArkitMapping::unmap`]: with 52 columns
/// and overlapping shapes, 200 sweeps bring the residual of a mapped frame
/// below 1% (measured by the round-trip test).
const UNMAP_SWEEPS: usize = 200;
