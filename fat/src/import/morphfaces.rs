//! The Wild Magic 5 "MorphFaces" sample (Geometric Tools, D. Eberly; Boost
//! licence): a neutral face and absolute morph targets sharing one topology.
//!
//! Files (as the sample's `MorphFaces.cpp` reads them):
//! `SharedTexTri.txt` holds `N`, `N` lines `u v`, then four sub-meshes, each
//! `T` then `T` lines of three vertex indices (0 skin, 1 eyes and teeth
//! textured with `Eye.bmp`, 2 hair, 3 mouth); `M<k><Name>PosNor.txt` holds `N`
//! lines `x y z nx ny nz`, the whole face in that target's shape;
//! `M<k><Name>Weights.txt` a cubic key-frame track of the target's weight
//! (`K`, then `K` times, `K` values and two rows of `K` tangents). The sample
//! draws `Σ w_k · target_k` with the neutral weight `1 − Σ w_k`.
//!
//! **Axes.** The sample's camera looks along +y with +z up, so the face looks
//! along −y with +x on its left. MPEG-4 wants +y up and the face looking
//! along +z: `(x, y, z)` becomes `(x, z, −y)`, a rotation, which keeps the
//! triangles' counter-clockwise winding.
//!
//! **What each target becomes** ([`TARGETS`]), chosen by measuring the lips
//! (upper and lower lip on the midline, mouth corners) against the neutral
//! face, whose mouth is slightly open (lip gap 6.9 units, width 30.5):
//! - `Viseam01`: both lips rise about 2 units with the gap kept, the mouth
//!   narrows by 1.6 and the lips push forward: teeth close and lips
//!   protruded, MPEG-4 viseme 6 (`CH`: tS, dZ, S).
//! - `Viseam02`: the lower lip drops 3.2 units (gap 12.3, the widest opening
//!   of the set), width almost kept (−3%), no protrusion: viseme 10 (`aa`).
//! - `Viseam03a`: the lower lip rises 4 units to the upper teeth (gap halves)
//!   with width kept: viseme 2 (`FF`: f, v). `Viseam03b` is byte-for-byte
//!   the same shape (the sample drives it with a second weight track); a
//!   second table would double it, so a target equal to an earlier one is
//!   only noted (metadata `morphfaces.duplicates`).
//! - `Smile` (corners up 3.7 units, lips closed): expression 1 (joy);
//!   `Anger` (brows down, corners down 2, lips tight): expression 3 (anger).
//! - The head turns `FullRight`, `HalfRight`, `HalfLeft`, `FullLeft` become
//!   one table of FAP 49 `head_yaw`, and `UpNotUsed`, `DownNotUsed` one of
//!   FAP 48 `head_pitch`: the artist turned the head but kept the neck (a
//!   rigid fit leaves errors of up to 85 units), so no rotation of a Head
//!   transform reproduces them, while a piecewise table whose borders are
//!   the measured angles (in AU) gives each target exactly at its angle and
//!   blends linearly in between. The angle is the least-squares rotation of
//!   the moved vertices about the vertical (yaw) or side (pitch) axis; a
//!   positive yaw turns the face to its left (+x), a positive pitch down, as
//!   in the standard.
//! - `TheNoLook` (the mouth wide open, a shout) matches no viseme or
//!   expression of the standard: it is kept as a [`Deformation`] of kind
//!   [`MORPH_TARGET`], as is any target not in [`TARGETS`].
//!
//! Displacements smaller than the files' rounding ([`ROUNDING`]) are dropped,
//! so a table holds the vertices its target moves.
//!
//! The set has no feature points, so the model has no FDP and no FAPU;
//! viseme, expression and head-rotation tables need none. Texture
//! coordinates are kept on the eyes-and-teeth mesh, the only one the sample
//! textures; the materials are the sample's (`MorphFaces.cpp`).

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};

use super::error::{ImportError, ImportErrorKind};
use super::text::{
    Token, decode_latin1_or_utf8, numbered_lines, parse_f32, parse_u32, show, tokens,
};
use crate::fap::AU_RADIANS;
use crate::model::{
    Deformation, FaceAnimationTable, FaceModel, FatTarget, Material, Mesh, MeshTable,
};

/// [`Deformation::kind`] of a morph target that is not a viseme, an
/// expression or a head turn.
pub const MORPH_TARGET: &str = "morph target";

/// What a target of the set becomes, by the name in its file name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TargetRole {
    /// The MPEG-4 viseme of this number (1..=14): a table of FAP 1.
    Viseme(u8),
    /// The MPEG-4 expression of this number (1 joy ..= 6 surprise): a table
    /// of FAP 2.
    Expression(u8),
    /// Part of the FAP 49 `head_yaw` table.
    HeadYaw,
    /// Part of the FAP 48 `head_pitch` table.
    HeadPitch,
    /// Kept as a [`Deformation`].
    Other,
}

/// The roles of the sample's targets (see the module documentation for why).
pub const TARGETS: [(&str, TargetRole); 13] = [
    ("Viseam01", TargetRole::Viseme(6)),
    ("Viseam02", TargetRole::Viseme(10)),
    ("Viseam03a", TargetRole::Viseme(2)),
    ("Viseam03b", TargetRole::Viseme(2)),
    ("Smile", TargetRole::Expression(1)),
    ("Anger", TargetRole::Expression(3)),
    ("FullRight", TargetRole::HeadYaw),
    ("HalfRight", TargetRole::HeadYaw),
    ("HalfLeft", TargetRole::HeadYaw),
    ("FullLeft", TargetRole::HeadYaw),
    ("UpNotUsed", TargetRole::HeadPitch),
    ("DownNotUsed", TargetRole::HeadPitch),
    ("TheNoLook", TargetRole::Other),
];

/// The sub-meshes of `SharedTexTri.txt`: name and diffuse colour (from
/// `MorphFaces.cpp`; the eyes are textured instead).
pub const SUBMESHES: [(&str, [f32; 3]); 4] = [
    ("skin", [0.694_118, 0.607_843, 0.545_098]),
    ("eyes", [1.0, 1.0, 1.0]),
    ("hair", [0.388_235, 0.282_353, 0.168_627]),
    ("mouth", [0.364_706, 0.0, 0.0]),
];

/// Displacements within this on every axis are dropped as rounding: the
/// neutral file prints 4 decimals and the targets 6, and vertices a target
/// does not move still differ from the neutral by up to 5e-4 (in the head
/// turns, which move 1318 vertices, nothing lies between 5e-4 and 1e-2).
/// Keeping them would put every vertex in every table.
pub const ROUNDING: f32 = 5e-4;

fn is_motion(d: Vec3) -> bool {
    d.abs().max_element() > ROUNDING
}

/// The image the eyes-and-teeth mesh is textured with.
pub const TEXTURE: &str = "Eye.bmp";

/// A weight track as written: key times (s), values, and the two tangent rows.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightTrack {
    /// Key times in seconds, not decreasing.
    pub times: Vec<f32>,
    /// The weight at each key.
    pub values: Vec<f32>,
    /// The two rows of tangents after the values, one per key each, in
    /// file order.
    pub tangents: [Vec<f32>; 2],
}

/// The imported set: the model and the sample's weight tracks by target name.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphFaces {
    /// The face: the neutral mesh and a FAT per target (see [`TARGETS`]).
    pub model: FaceModel,
    /// The sample's weight track of each target, by the target's name
    /// (`Smile`).
    pub tracks: BTreeMap<String, WeightTrack>,
    /// The measured angle (radians) of each head-turn target.
    pub head_angles: BTreeMap<String, f32>,
}

struct Shared {
    uv: Vec<Vec2>,
    submeshes: Vec<Vec<[u32; 3]>>,
}

/// A cursor over whitespace-separated numbers that knows their lines.
struct Numbers<'a> {
    file: &'a str,
    toks: Vec<(usize, Token<'a>)>,
    pos: usize,
    last_line: usize,
}

impl<'a> Numbers<'a> {
    fn new(file: &'a str, text: &'a str) -> Self {
        let mut toks = Vec::new();
        let mut last_line = 1;
        for (line, raw) in numbered_lines(text) {
            last_line = line;
            toks.extend(tokens(raw).into_iter().map(|t| (line, t)));
        }
        Numbers {
            file,
            toks,
            pos: 0,
            last_line,
        }
    }

    fn next(&mut self, what: &str) -> Result<(usize, Token<'a>), ImportError> {
        let t = self.toks.get(self.pos).copied().ok_or_else(|| {
            ImportError::at(
                self.file,
                self.last_line,
                None,
                ImportErrorKind::UnexpectedEof {
                    expected: what.to_owned(),
                },
            )
        })?;
        self.pos += 1;
        Ok(t)
    }

    fn f32(&mut self, what: &str) -> Result<f32, ImportError> {
        let (line, t) = self.next(what)?;
        parse_f32(self.file, line, t, what)
    }

    fn count(&mut self, what: &str) -> Result<usize, ImportError> {
        let (line, t) = self.next(what)?;
        let n = parse_u32(self.file, line, t, what)? as usize;
        if n > self.toks.len() - self.pos {
            return Err(ImportError::at(
                self.file,
                line,
                Some(t.column),
                ImportErrorKind::Structure(format!(
                    "{n} declared, but only {} numbers follow",
                    self.toks.len() - self.pos
                )),
            ));
        }
        Ok(n)
    }

    fn end(&self) -> Result<(), ImportError> {
        match self.toks.get(self.pos) {
            None => Ok(()),
            Some(&(line, t)) => Err(ImportError::at(
                self.file,
                line,
                Some(t.column),
                ImportErrorKind::Expected {
                    expected: "the end of the file".into(),
                    found: show(t.text),
                },
            )),
        }
    }
}

fn parse_shared(bytes: &[u8], file: &str) -> Result<Shared, ImportError> {
    let text = decode_latin1_or_utf8(bytes);
    let mut c = Numbers::new(file, &text);
    let n = c.count("the number of vertices")?;
    let mut uv = Vec::with_capacity(n);
    for _ in 0..n {
        uv.push(Vec2::new(c.f32("u")?, c.f32("v")?));
    }
    let mut submeshes = Vec::new();
    for k in 0..SUBMESHES.len() {
        let t = c.count(&format!("the number of triangles of sub-mesh {k}"))?;
        let mut tris = Vec::with_capacity(t);
        for _ in 0..t {
            let mut tri = [0u32; 3];
            for corner in &mut tri {
                let (line, tok) = c.next("a vertex index")?;
                let v = parse_u32(file, line, tok, "a vertex index")?;
                if v as usize >= n {
                    return Err(ImportError::at(
                        file,
                        line,
                        Some(tok.column),
                        ImportErrorKind::IndexOutOfRange {
                            what: "vertex",
                            index: i64::from(v),
                            count: n,
                        },
                    ));
                }
                *corner = v;
            }
            tris.push(tri);
        }
        submeshes.push(tris);
    }
    c.end()?;
    Ok(Shared { uv, submeshes })
}

/// The sample's axes to MPEG-4's.
fn to_mpeg4(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.z, -v.y)
}

/// Reads a `PosNor` file: `n` lines of six numbers.
fn parse_pos_nor(
    bytes: &[u8],
    file: &str,
    n: usize,
) -> Result<(Vec<Vec3>, Vec<Vec3>), ImportError> {
    let text = decode_latin1_or_utf8(bytes);
    let mut positions = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    let mut last = 0;
    for (line, raw) in numbered_lines(&text) {
        last = line;
        let t = tokens(raw);
        if t.is_empty() {
            continue;
        }
        if t.len() != 6 {
            return Err(ImportError::at(
                file,
                line,
                t.get(6).or(t.last()).map(|t| t.column),
                ImportErrorKind::Expected {
                    expected: "x y z nx ny nz".into(),
                    found: format!("{} values", t.len()),
                },
            ));
        }
        if positions.len() == n {
            return Err(ImportError::at(
                file,
                line,
                Some(1),
                ImportErrorKind::Inconsistent(format!(
                    "more than the {n} vertices of SharedTexTri.txt"
                )),
            ));
        }
        let v: Vec<f32> = t
            .iter()
            .map(|&tok| parse_f32(file, line, tok, "a coordinate"))
            .collect::<Result<_, _>>()?;
        positions.push(to_mpeg4(Vec3::new(v[0], v[1], v[2])));
        normals.push(to_mpeg4(Vec3::new(v[3], v[4], v[5])));
    }
    if positions.len() != n {
        return Err(ImportError::at(
            file,
            last.max(1),
            None,
            ImportErrorKind::UnexpectedEof {
                expected: format!(
                    "{} more vertices (SharedTexTri.txt has {n})",
                    n - positions.len()
                ),
            },
        ));
    }
    Ok((positions, normals))
}

/// Reads a weight track file.
pub fn parse_weights(bytes: &[u8], file: &str) -> Result<WeightTrack, ImportError> {
    let text = decode_latin1_or_utf8(bytes);
    let mut c = Numbers::new(file, &text);
    let k = c.count("the number of keys")?;
    let mut rows: [Vec<f32>; 4] = Default::default();
    for (row, what) in rows
        .iter_mut()
        .zip(["a key time", "a key value", "a tangent", "a tangent"])
    {
        for _ in 0..k {
            row.push(c.f32(what)?);
        }
    }
    c.end()?;
    let [times, values, t0, t1] = rows;
    if let Some(w) = times.windows(2).position(|w| w[1] < w[0]) {
        return Err(ImportError::at(
            file,
            2,
            None,
            ImportErrorKind::Inconsistent(format!("key times go back in time after key {}", w + 1)),
        ));
    }
    Ok(WeightTrack {
        times,
        values,
        tangents: [t0, t1],
    })
}

/// Splits `M<k><Name>PosNor.txt` / `M<k><Name>Weights.txt` into (k, Name, is_weights).
fn target_file(name: &str) -> Option<(u32, &str, bool)> {
    let base = name.rsplit(['/', '\\']).next()?;
    let rest = base.strip_prefix('M')?;
    let digits = rest.chars().take_while(char::is_ascii_digit).count();
    let k = rest[..digits].parse().ok()?;
    let rest = &rest[digits..];
    if let Some(n) = rest.strip_suffix("PosNor.txt") {
        Some((k, n, false))
    } else {
        rest.strip_suffix("Weights.txt").map(|n| (k, n, true))
    }
}

/// The least-squares angle of the rotation taking `from` to `to` about the
/// axis `axis` (0 = x: pitch, 1 = y: yaw), over the vertices that moved.
fn rotation_angle(from: &[Vec3], to: &[Vec3], axis: usize) -> f32 {
    let moved: Vec<usize> = (0..from.len())
        .filter(|&i| (to[i] - from[i]).length() > 1e-4)
        .collect();
    if moved.is_empty() {
        return 0.0;
    }
    let mean = |p: &[Vec3]| moved.iter().map(|&i| p[i]).sum::<Vec3>() / moved.len() as f32;
    let (c0, c1) = (mean(from), mean(to));
    // In the plane the rotation acts on, with (a, b) = (z, x) for yaw and
    // (y, z) for pitch, a positive angle is counter-clockwise.
    let plane = |v: Vec3| if axis == 1 { (v.z, v.x) } else { (v.y, v.z) };
    let (mut cross, mut dot) = (0.0f64, 0.0f64);
    for &i in &moved {
        let (a0, b0) = plane(from[i] - c0);
        let (a1, b1) = plane(to[i] - c1);
        cross += f64::from(a0 * b1 - b0 * a1);
        dot += f64::from(a0 * a1 + b0 * b1);
    }
    cross.atan2(dot) as f32
}

/// Imports the set from its files, given as `(file name, bytes)`; the names
/// matter (`SharedTexTri.txt`, `M0BasePosNor.txt`, `M<k><Name>PosNor.txt`,
/// `M<k><Name>Weights.txt`), other files are ignored.
pub fn import(files: &[(&str, &[u8])]) -> Result<MorphFaces, ImportError> {
    let find = |want: &str| {
        files
            .iter()
            .find(|(n, _)| n.rsplit(['/', '\\']).next() == Some(want))
            .map(|(n, b)| (*n, *b))
    };
    let missing = |want: &str| {
        ImportError::in_file(
            want,
            ImportErrorKind::Unsupported("this file of the set was not given".into()),
        )
    };
    let (shared_name, shared_bytes) =
        find("SharedTexTri.txt").ok_or_else(|| missing("SharedTexTri.txt"))?;
    let shared = parse_shared(shared_bytes, shared_name)?;
    let n = shared.uv.len();
    let (base_name, base_bytes) =
        find("M0BasePosNor.txt").ok_or_else(|| missing("M0BasePosNor.txt"))?;
    let (base, normals) = parse_pos_nor(base_bytes, base_name, n)?;

    // Targets in the order of their number, then name.
    let mut targets: Vec<(u32, &str, &str, &[u8])> = files
        .iter()
        .filter_map(|(f, b)| {
            target_file(f)
                .filter(|t| !t.2 && t.0 > 0)
                .map(|t| (t.0, t.1, *f, *b))
        })
        .collect();
    targets.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)));
    let mut tracks = BTreeMap::new();
    for (f, b) in files {
        if let Some((_, name, true)) = target_file(f) {
            tracks.insert(name.to_owned(), parse_weights(b, f)?);
        }
    }

    // One mesh per sub-mesh, with the vertices it uses (ascending).
    let mut meshes = Vec::new();
    let mut locals: Vec<Vec<u32>> = Vec::new();
    for (k, tris) in shared.submeshes.iter().enumerate() {
        let mut used: Vec<u32> = tris.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let local = |g: u32| used.binary_search(&g).expect("from these triangles") as u32;
        let (name, diffuse) = SUBMESHES[k];
        let textured = name == "eyes";
        meshes.push(Mesh {
            name: name.to_owned(),
            positions: used.iter().map(|&g| base[g as usize]).collect(),
            normals: used.iter().map(|&g| normals[g as usize]).collect(),
            tex_coords: if textured {
                used.iter().map(|&g| shared.uv[g as usize]).collect()
            } else {
                Vec::new()
            },
            triangles: tris.iter().map(|t| t.map(local)).collect(),
            tex_triangles: Vec::new(),
            material: Material {
                diffuse,
                specular: [0.9, 0.9, 0.9],
                shininess: 10.0 / 128.0,
                texture: textured.then(|| TEXTURE.to_owned()),
                ..Material::default()
            },
            parent: None,
            // The morph faces carry no notion of sides: both are drawn.
            solid: false,
        });
        locals.push(used);
    }
    // Per mesh, the displacement (target − neutral) of its moved vertices.
    let split = |delta: &[Vec3]| -> Vec<(usize, Vec<u32>, Vec<Vec3>)> {
        let mut out = Vec::new();
        for (m, used) in locals.iter().enumerate() {
            let (mut vs, mut ds) = (Vec::new(), Vec::new());
            for (l, &g) in used.iter().enumerate() {
                let d = delta[g as usize];
                if is_motion(d) {
                    vs.push(l as u32);
                    ds.push(d);
                }
            }
            if !vs.is_empty() {
                out.push((m, vs, ds));
            }
        }
        out
    };

    let mut fats = Vec::new();
    let mut extra = Vec::new();
    let mut duplicates = Vec::new();
    let mut head: BTreeMap<usize, Vec<(f32, String, Vec<Vec3>)>> = BTreeMap::new();
    let mut head_angles = BTreeMap::new();
    let mut seen: Vec<(String, Vec<Vec3>)> = Vec::new();
    for (_, name, file, bytes) in &targets {
        let (shape, _) = parse_pos_nor(bytes, file, n)?;
        if let Some((first, _)) = seen.iter().find(|(_, s)| *s == shape) {
            duplicates.push(format!(
                "{name} is the same shape as {first}; not tabulated twice"
            ));
            continue;
        }
        seen.push(((*name).to_owned(), shape.clone()));
        let delta: Vec<Vec3> = shape
            .iter()
            .zip(&base)
            .map(|(t, b)| {
                if is_motion(*t - *b) {
                    *t - *b
                } else {
                    Vec3::ZERO
                }
            })
            .collect();
        let role = TARGETS
            .iter()
            .find(|(t, _)| t == name)
            .map_or(TargetRole::Other, |t| t.1);
        match role {
            TargetRole::Viseme(_) | TargetRole::Expression(_) => {
                let target = match role {
                    TargetRole::Viseme(v) => FatTarget::Viseme(v),
                    TargetRole::Expression(e) => FatTarget::Expression(e),
                    _ => unreachable!(),
                };
                // The variable is the weight 0..=63; the sample's weight 1 is 63.
                let meshes = split(&delta)
                    .into_iter()
                    .map(|(mesh, vertices, ds)| {
                        let mut displacements = vec![Vec3::ZERO; ds.len()];
                        displacements.extend(ds);
                        MeshTable {
                            mesh,
                            borders: vec![0.0, 63.0],
                            vertices,
                            displacements,
                        }
                    })
                    .collect();
                fats.push(FaceAnimationTable {
                    target,
                    meshes,
                    transforms: Vec::new(),
                });
            }
            TargetRole::HeadYaw | TargetRole::HeadPitch => {
                let (fap, axis) = if role == TargetRole::HeadYaw {
                    (49, 1)
                } else {
                    (48, 0)
                };
                let angle = rotation_angle(&base, &shape, axis);
                head_angles.insert((*name).to_owned(), angle);
                head.entry(fap)
                    .or_default()
                    .push((angle, (*name).to_owned(), delta));
            }
            TargetRole::Other => {
                for (mesh, vertices, displacements) in split(&delta) {
                    extra.push(Deformation {
                        kind: MORPH_TARGET.to_owned(),
                        name: (*name).to_owned(),
                        mesh,
                        vertices,
                        displacements,
                    });
                }
            }
        }
    }
    for (fap, mut turns) in head {
        turns.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut borders: Vec<f32> = turns.iter().map(|t| (t.0 / AU_RADIANS).round()).collect();
        let at_zero = borders.partition_point(|&b| b < 0.0);
        borders.insert(at_zero, 0.0);
        if borders.windows(2).any(|w| w[0] >= w[1]) {
            let names: Vec<String> = turns
                .iter()
                .map(|t| format!("{} {:.1}°", t.1, t.0.to_degrees()))
                .collect();
            return Err(ImportError::in_file(
                base_name,
                ImportErrorKind::Inconsistent(format!(
                    "head turns must have distinct non-zero angles to make FAP {fap}'s table: {}",
                    names.join(", ")
                )),
            ));
        }
        let mut rows: Vec<Vec<Vec3>> = turns.iter().map(|t| t.2.clone()).collect();
        rows.insert(at_zero, vec![Vec3::ZERO; n]);
        let mut tables = Vec::new();
        for (m, used) in locals.iter().enumerate() {
            let vertices: Vec<u32> = (0..used.len() as u32)
                .filter(|&l| {
                    rows.iter()
                        .any(|r| r[used[l as usize] as usize] != Vec3::ZERO)
                })
                .collect();
            if vertices.is_empty() {
                continue;
            }
            let mut displacements = Vec::with_capacity(rows.len() * vertices.len());
            for r in &rows {
                displacements.extend(vertices.iter().map(|&l| r[used[l as usize] as usize]));
            }
            tables.push(MeshTable {
                mesh: m,
                borders: borders.clone(),
                vertices,
                displacements,
            });
        }
        fats.push(FaceAnimationTable {
            target: FatTarget::LowLevel(fap),
            meshes: tables,
            transforms: Vec::new(),
        });
    }

    let mut model = FaceModel {
        name: "wildmagic-morphfaces".to_owned(),
        meshes,
        fats,
        extra_deformations: extra,
        ..FaceModel::default()
    };
    let md = &mut model.metadata;
    md.insert("importer".into(), "fat::import::morphfaces".into());
    md.insert("source".into(), shared_name.into());
    md.insert(
        "licence".into(),
        "Geometric Tools (Wild Magic 5) sample data, Boost Software License 1.0".into(),
    );
    md.insert(
        "morphfaces.axes".into(),
        "(x, y, z) of the sample -> (x, z, -y)".into(),
    );
    if !duplicates.is_empty() {
        md.insert("morphfaces.duplicates".into(), duplicates.join("\n"));
    }
    let angles: Vec<String> = head_angles
        .iter()
        .map(|(k, a)| format!("{k} {:.2}°", a.to_degrees()))
        .collect();
    if !angles.is_empty() {
        md.insert("morphfaces.head_angles".into(), angles.join("\n"));
    }
    super::mesh_fix::orient_all(&mut model);
    let model = super::checked(model, shared_name)?;
    Ok(MorphFaces {
        model,
        tracks,
        head_angles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_file_names() {
        assert_eq!(
            target_file("x/M3Viseam03bPosNor.txt"),
            Some((3, "Viseam03b", false))
        );
        assert_eq!(
            target_file("M10FullLeftWeights.txt"),
            Some((10, "FullLeft", true))
        );
        assert_eq!(target_file("SharedTexTri.txt"), None);
    }

    #[test]
    fn rotation_angles_have_the_standards_signs() {
        let from: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i % 2) as f32, (i / 2 % 2) as f32, (i / 4) as f32 + 1.0))
            .collect();
        let yaw = glam::Quat::from_rotation_y(0.3);
        let to: Vec<Vec3> = from.iter().map(|p| yaw * *p).collect();
        assert!((rotation_angle(&from, &to, 1) - 0.3).abs() < 1e-5);
        // A positive yaw moves the front (+z) to the face's left (+x).
        assert!((yaw * Vec3::Z).x > 0.0);
        let pitch = glam::Quat::from_rotation_x(-0.2);
        let to: Vec<Vec3> = from.iter().map(|p| pitch * *p).collect();
        assert!((rotation_angle(&from, &to, 0) + 0.2).abs() < 1e-5);
    }

    #[test]
    fn weight_tracks_parse_and_check_their_times() {
        let t = parse_weights(b"2\n0 1.5\n0 1\n0 0\n0 0\n", "w.txt").unwrap();
        assert_eq!((t.times, t.values), (vec![0.0, 1.5], vec![0.0, 1.0]));
        assert!(parse_weights(b"2\n1 0\n0 1\n0 0\n0 0\n", "w.txt").is_err());
        let e = parse_weights(b"3\n0 1\n", "w.txt").unwrap_err();
        assert!(matches!(e.kind, ImportErrorKind::Structure(_)), "{e}");
    }
}
