//! The compact face: a [`FaceModel`] as little-endian binary, which is how
//! a face reaches the page's core wasm from elsewhere.
//!
//! The core wasm carries no VRML parser (it is about half of the code), so
//! a facekit face model file (`.wrl`) is parsed by a second wasm module,
//! `facekit-vrml.wasm`, that the page loads only when it is given one; that
//! module hands the face over in this form. The page's GLB reader
//! (`js/facekit.js`) writes the same form from a GLB's meshes, nodes and
//! morph targets. So the core reads one format, with bounds checks on every
//! count, and the model is validated by [`player::Engine::new`] after.
//!
//! Layout (`u32`/`i32`/`f32` little-endian; a string is a `u32` byte length
//! and UTF-8 bytes; `parent` is -1 for none):
//! ```text
//! "FKF2"
//! name: str
//! meshes: u32, each: name str, positions u32 n + 3n f32, normals u32 n + 3n f32,
//!     triangles u32 n + 3n u32, diffuse 3 f32, specular 3 f32, emissive 3 f32,
//!     ambient f32, shininess f32, transparency f32, parent i32, solid u8 (0 or 1)
//! transforms: u32, each: name str, role u8 (0 Head, 1 LeftEye, 2 RightEye, 3 Jaw,
//!     4 UpperTeeth, 5 LowerTeeth, 6 Tongue, 7 Other), parent i32,
//!     translation 3 f32, rotation 4 f32, scale 3 f32, center 3 f32
//! feature points: u32, each: group u8, index u8, kind u8 (0 vertex: mesh u32,
//!     vertex u32; 1 position: 3 f32)
//! fapu: u8 (0 none, 1: irisd0 es0 ens0 mns0 mw0 as 5 f32)
//! fats: u32, each: target kind u8 (0 FAP, 1 viseme, 2 expression, 3 by name:
//!     a str naming a FAP, viseme or expression as in the standard; a table
//!     of another name is read and left out), number u32
//!     (kinds 0-2), mesh tables u32, each: mesh u32, borders u32 n + n f32,
//!     vertices u32 m + m u32, n*m*3 f32 displacements (border-major);
//!     transform tables u32, each: transform u32, borders u32 n + n f32,
//!     fields u8 (bit 0 rotations, 1 translations, 2 scales), then 4n, 3n, 3n f32
//! ```
//! Texture coordinates, extra deformations and metadata are not carried: the
//! page draws no textures yet. "FKF1", the layout before meshes said whether
//! they are solid, is still read (its meshes are not solid: both sides drawn).

use fat::{
    FaceAnimationTable, FaceModel, Fapu, FatTarget, FeaturePoint, FeaturePointBinding, Material,
    Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
use glam::Vec3;

/// The first four bytes of a compact face.
pub const MAGIC: &[u8; 4] = b"FKF2";

/// The first four bytes of the first layout, which had no `solid` byte.
pub const MAGIC_V1: &[u8; 4] = b"FKF1";

/// Why a compact face could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CompactError {
    /// The bytes do not start with [`MAGIC`] (or [`MAGIC_V1`]).
    #[error("face.fkf: not a compact face (expected \"FKF2\" or \"FKF1\" at byte 0)")]
    Magic,
    /// The bytes end inside a field.
    #[error("face.fkf: the data ends at byte {at}, inside {what}")]
    Truncated {
        /// Where the field starts.
        at: usize,
        /// Which field.
        what: &'static str,
    },
    /// A field holds a value it may not.
    #[error("face.fkf: byte {at}: {what}")]
    Invalid {
        /// Where the field starts.
        at: usize,
        /// What was expected.
        what: &'static str,
    },
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], CompactError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or(CompactError::Truncated { at: self.at, what })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self, what: &'static str) -> Result<u8, CompactError> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &'static str) -> Result<u32, CompactError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn f32(&mut self, what: &'static str) -> Result<f32, CompactError> {
        Ok(f32::from_bits(self.u32(what)?))
    }
    fn vec3(&mut self, what: &'static str) -> Result<Vec3, CompactError> {
        Ok(Vec3::new(self.f32(what)?, self.f32(what)?, self.f32(what)?))
    }
    fn f3(&mut self, what: &'static str) -> Result<[f32; 3], CompactError> {
        Ok(self.vec3(what)?.to_array())
    }
    /// A count of items of at least `item` bytes each: bounded by the bytes
    /// left, so a hostile count allocates nothing it cannot fill.
    fn count(&mut self, item: usize, what: &'static str) -> Result<usize, CompactError> {
        let at = self.at;
        let n = self.u32(what)? as usize;
        if n.saturating_mul(item) > self.bytes.len() - self.at {
            return Err(CompactError::Truncated { at, what });
        }
        Ok(n)
    }
    fn str(&mut self, what: &'static str) -> Result<String, CompactError> {
        let n = self.count(1, what)?;
        let at = self.at;
        let b = self.take(n, what)?;
        String::from_utf8(b.to_vec()).map_err(|_| CompactError::Invalid {
            at,
            what: "expected UTF-8 text",
        })
    }
    fn parent(&mut self, what: &'static str) -> Result<Option<usize>, CompactError> {
        let v = self.u32(what)? as i32;
        Ok((v >= 0).then_some(v as usize))
    }
    fn vec3s(&mut self, what: &'static str) -> Result<Vec<Vec3>, CompactError> {
        let n = self.count(12, what)?;
        (0..n).map(|_| self.vec3(what)).collect()
    }
    fn f32s(&mut self, what: &'static str) -> Result<Vec<f32>, CompactError> {
        let n = self.count(4, what)?;
        (0..n).map(|_| self.f32(what)).collect()
    }
}

const ROLES: [TransformRole; 8] = [
    TransformRole::Head,
    TransformRole::LeftEye,
    TransformRole::RightEye,
    TransformRole::Jaw,
    TransformRole::UpperTeeth,
    TransformRole::LowerTeeth,
    TransformRole::Tongue,
    TransformRole::Other,
];

/// The FAT target a standard name stands for: a FAP (`open_jaw`), a viseme
/// (`viseme_aa`, `viseme_PP`) or an expression (`joy`).
pub fn target_by_name(name: &str) -> Option<FatTarget> {
    if let Some(i) = fat::fap::by_name(name) {
        return Some(FatTarget::LowLevel(i.number));
    }
    if let Some(v) = fat::viseme::by_name(name).filter(|v| v.number > 0) {
        return Some(FatTarget::Viseme(v.number));
    }
    fat::expression::by_name(name)
        .filter(|e| e.number > 0)
        .map(|e| FatTarget::Expression(e.number))
}

/// Reads a compact face.
pub fn read(bytes: &[u8]) -> Result<FaceModel, CompactError> {
    let has_solid = if bytes.starts_with(MAGIC) {
        true
    } else if bytes.starts_with(MAGIC_V1) {
        false
    } else {
        return Err(CompactError::Magic);
    };
    let mut r = Reader { bytes, at: 4 };
    let mut m = FaceModel {
        name: r.str("the name")?,
        ..FaceModel::default()
    };
    for _ in 0..r.count(40, "the mesh count")? {
        let name = r.str("a mesh name")?;
        let positions = r.vec3s("a mesh's positions")?;
        let normals = r.vec3s("a mesh's normals")?;
        let nt = r.count(12, "a mesh's triangle count")?;
        let mut triangles = Vec::with_capacity(nt);
        for _ in 0..nt {
            let w = "a triangle";
            triangles.push([r.u32(w)?, r.u32(w)?, r.u32(w)?]);
        }
        let w = "a material";
        let material = Material {
            diffuse: r.f3(w)?,
            specular: r.f3(w)?,
            emissive: r.f3(w)?,
            ambient_intensity: r.f32(w)?,
            shininess: r.f32(w)?,
            transparency: r.f32(w)?,
            texture: None,
        };
        let parent = r.parent("a mesh's parent")?;
        let at = r.at;
        let solid = match has_solid.then(|| r.u8("a mesh's solid flag")).transpose()? {
            None | Some(0) => false,
            Some(1) => true,
            Some(_) => {
                return Err(CompactError::Invalid {
                    at,
                    what: "expected a solid flag 0 or 1",
                });
            }
        };
        m.meshes.push(Mesh {
            name,
            positions,
            normals,
            triangles,
            material,
            parent,
            solid,
            ..Mesh::default()
        });
    }
    for _ in 0..r.count(60, "the transform count")? {
        let name = r.str("a transform name")?;
        let at = r.at;
        let role = *ROLES
            .get(r.u8("a transform role")? as usize)
            .ok_or(CompactError::Invalid {
                at,
                what: "expected a transform role 0..=7",
            })?;
        let w = "a transform";
        m.transforms.push(Transform {
            name,
            role,
            parent: r.parent(w)?,
            translation: r.vec3(w)?,
            rotation: [r.f32(w)?, r.f32(w)?, r.f32(w)?, r.f32(w)?],
            scale: r.vec3(w)?,
            center: r.vec3(w)?,
        });
    }
    for _ in 0..r.count(11, "the feature point count")? {
        let w = "a feature point";
        let point = FeaturePoint::new(r.u8(w)?, r.u8(w)?);
        let at = r.at;
        let binding = match r.u8(w)? {
            0 => FeaturePointBinding::Vertex {
                mesh: r.u32(w)? as usize,
                vertex: r.u32(w)?,
            },
            1 => FeaturePointBinding::Position(r.vec3(w)?),
            _ => {
                return Err(CompactError::Invalid {
                    at,
                    what: "expected a feature point kind 0 or 1",
                });
            }
        };
        m.fdp.points.insert(point, binding);
    }
    if r.u8("the FAPU flag")? != 0 {
        let w = "the FAPU";
        m.fapu_override = Some(Fapu {
            irisd0: r.f32(w)?,
            es0: r.f32(w)?,
            ens0: r.f32(w)?,
            mns0: r.f32(w)?,
            mw0: r.f32(w)?,
        });
    }
    for _ in 0..r.count(9, "the FAT count")? {
        let at = r.at;
        let kind = r.u8("a FAT's target")?;
        let target = match kind {
            // A GLB may carry morph targets of other sets (ARKit's
            // `jawOpen`): read, then left out, as the table's target is
            // none the engine plays.
            3 => target_by_name(&r.str("a FAT's target name")?),
            0..=2 => {
                let n = r.u32("a FAT's target")?;
                Some(match (kind, u8::try_from(n)) {
                    (0, _) => FatTarget::LowLevel(n as usize),
                    (1, Ok(v)) => FatTarget::Viseme(v),
                    (2, Ok(e)) => FatTarget::Expression(e),
                    _ => {
                        return Err(CompactError::Invalid {
                            at,
                            what: "expected a viseme or expression number below 256",
                        });
                    }
                })
            }
            _ => {
                return Err(CompactError::Invalid {
                    at,
                    what: "expected a FAT target kind 0..=3",
                });
            }
        };
        let mut fat = FaceAnimationTable {
            target: target.unwrap_or(FatTarget::LowLevel(0)),
            meshes: Vec::new(),
            transforms: Vec::new(),
        };
        for _ in 0..r.count(12, "a FAT's mesh table count")? {
            let mesh = r.u32("a mesh table")? as usize;
            let borders = r.f32s("a mesh table's borders")?;
            let nv = r.count(4, "a mesh table's vertex count")?;
            let vertices = (0..nv)
                .map(|_| r.u32("a mesh table's vertices"))
                .collect::<Result<Vec<_>, _>>()?;
            let nd = borders.len().saturating_mul(nv);
            if nd.saturating_mul(12) > bytes.len() - r.at {
                return Err(CompactError::Truncated {
                    at: r.at,
                    what: "a mesh table's displacements",
                });
            }
            let displacements = (0..nd)
                .map(|_| r.vec3("a mesh table's displacements"))
                .collect::<Result<Vec<_>, _>>()?;
            fat.meshes.push(MeshTable {
                mesh,
                borders,
                vertices,
                displacements,
            });
        }
        for _ in 0..r.count(9, "a FAT's transform table count")? {
            let transform = r.u32("a transform table")? as usize;
            let borders = r.f32s("a transform table's borders")?;
            let fields = r.u8("a transform table's fields")?;
            let n = borders.len();
            let w = "a transform table's values";
            let mut t = TransformTable {
                transform,
                borders,
                rotations: Vec::new(),
                translations: Vec::new(),
                scales: Vec::new(),
            };
            if fields & 1 != 0 {
                t.rotations = (0..n)
                    .map(|_| Ok([r.f32(w)?, r.f32(w)?, r.f32(w)?, r.f32(w)?]))
                    .collect::<Result<_, CompactError>>()?;
            }
            if fields & 2 != 0 {
                t.translations = (0..n).map(|_| r.vec3(w)).collect::<Result<_, _>>()?;
            }
            if fields & 4 != 0 {
                t.scales = (0..n).map(|_| r.vec3(w)).collect::<Result<_, _>>()?;
            }
            fat.transforms.push(t);
        }
        if target.is_some() {
            m.fats.push(fat);
        }
    }
    Ok(m)
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }
    fn fs(&mut self, v: &[f32]) {
        for &x in v {
            self.f32(x);
        }
    }
    fn str(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn parent(&mut self, p: Option<usize>) {
        self.u32(p.map_or(-1, |p| p as i32) as u32);
    }
    fn vec3s(&mut self, v: &[Vec3]) {
        self.u32(v.len() as u32);
        for p in v {
            self.fs(&p.to_array());
        }
    }
}

/// Writes `model` as a compact face (what `facekit-vrml.wasm` hands the
/// core). Texture coordinates, extra deformations and metadata are left out.
pub fn write(model: &FaceModel) -> Vec<u8> {
    let mut w = Writer(MAGIC.to_vec());
    w.str(&model.name);
    w.u32(model.meshes.len() as u32);
    for m in &model.meshes {
        w.str(&m.name);
        w.vec3s(&m.positions);
        w.vec3s(&m.normals);
        w.u32(m.triangles.len() as u32);
        for t in &m.triangles {
            t.iter().for_each(|&i| w.u32(i));
        }
        let mat = &m.material;
        w.fs(&mat.diffuse);
        w.fs(&mat.specular);
        w.fs(&mat.emissive);
        w.fs(&[mat.ambient_intensity, mat.shininess, mat.transparency]);
        w.parent(m.parent);
        w.u8(u8::from(m.solid));
    }
    w.u32(model.transforms.len() as u32);
    for t in &model.transforms {
        w.str(&t.name);
        w.u8(ROLES.iter().position(|&r| r == t.role).unwrap_or(7) as u8);
        w.parent(t.parent);
        w.fs(&t.translation.to_array());
        w.fs(&t.rotation);
        w.fs(&t.scale.to_array());
        w.fs(&t.center.to_array());
    }
    w.u32(model.fdp.points.len() as u32);
    for (p, b) in &model.fdp.points {
        w.u8(p.group);
        w.u8(p.index);
        match *b {
            FeaturePointBinding::Vertex { mesh, vertex } => {
                w.u8(0);
                w.u32(mesh as u32);
                w.u32(vertex);
            }
            FeaturePointBinding::Position(v) => {
                w.u8(1);
                w.fs(&v.to_array());
            }
        }
    }
    match model.fapu_override {
        None => w.u8(0),
        Some(f) => {
            w.u8(1);
            w.fs(&[f.irisd0, f.es0, f.ens0, f.mns0, f.mw0]);
        }
    }
    w.u32(model.fats.len() as u32);
    for fat in &model.fats {
        let (kind, n) = match fat.target {
            FatTarget::LowLevel(n) => (0, n as u32),
            FatTarget::Viseme(v) => (1, v.into()),
            FatTarget::Expression(e) => (2, e.into()),
        };
        w.u8(kind);
        w.u32(n);
        w.u32(fat.meshes.len() as u32);
        for t in &fat.meshes {
            w.u32(t.mesh as u32);
            w.u32(t.borders.len() as u32);
            w.fs(&t.borders);
            w.u32(t.vertices.len() as u32);
            t.vertices.iter().for_each(|&v| w.u32(v));
            for d in &t.displacements {
                w.fs(&d.to_array());
            }
        }
        w.u32(fat.transforms.len() as u32);
        for t in &fat.transforms {
            w.u32(t.transform as u32);
            w.u32(t.borders.len() as u32);
            w.fs(&t.borders);
            let fields = u8::from(!t.rotations.is_empty())
                | u8::from(!t.translations.is_empty()) << 1
                | u8::from(!t.scales.is_empty()) << 2;
            w.u8(fields);
            t.rotations.iter().for_each(|r| w.fs(r));
            t.translations.iter().for_each(|v| w.fs(&v.to_array()));
            t.scales.iter().for_each(|v| w.fs(&v.to_array()));
        }
    }
    w.0
}
