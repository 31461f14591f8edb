//! The face model: meshes, the transforms of the face's scene graph, the FDP,
//! FAPU and the Facial Animation Tables.
//!
//! Coordinates follow MPEG-4 FBA: right-handed, y up, the face looks along +z,
//! +x is the face's own left.

pub use mpeg4_fap::FeaturePoint;
use std::collections::BTreeMap;

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A face ready to animate.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FaceModel {
    /// A human name for the model (file stem, or the importer's choice).
    pub name: String,
    /// The deformable surfaces (skin, lips, teeth, eyes ...).
    pub meshes: Vec<Mesh>,
    /// The transforms of the face's scene graph (head, eyes, jaw, teeth,
    /// tongue), parents before children.
    pub transforms: Vec<Transform>,
    /// The feature points of the neutral face.
    pub fdp: Fdp,
    /// FAPU given explicitly; when `None`, FAPU are computed from the FDP.
    pub fapu_override: Option<Fapu>,
    /// What each FAP, viseme and expression does to the meshes and
    /// transforms. Several tables for the same target add up.
    pub fats: Vec<FaceAnimationTable>,
    /// Deformations a source format carried that are not MPEG-4 FATs (for
    /// example CANDIDE-3 action and shape units), kept so nothing is lost.
    pub extra_deformations: Vec<Deformation>,
    /// Free-form provenance: importer, source file, licence notes.
    pub metadata: BTreeMap<String, String>,
}

/// A triangle mesh in the neutral position.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    /// The DEF name in the source file, or a generated one; unique in a model.
    pub name: String,
    /// Vertex positions of the neutral face, in model units.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals; empty means "compute them".
    pub normals: Vec<Vec3>,
    /// Texture coordinates; empty when untextured.
    pub tex_coords: Vec<Vec2>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, indices into `tex_coords`; empty means the same as `triangles`.
    pub tex_triangles: Vec<[u32; 3]>,
    /// How the surface looks.
    pub material: Material,
    /// The transform this mesh hangs under (index into `FaceModel::transforms`).
    pub parent: Option<usize>,
    /// VRML97's `solid`: the surface is only ever seen from outside (the
    /// side its triangles wind counter-clockwise on), so a renderer may
    /// leave out the triangles it sees from behind; facekit's renderers do
    /// (glTF: `doubleSided` false). `false`, the default for meshes built in
    /// code and for formats without the notion, draws both sides, each lit:
    /// nothing is hidden. VRML's IndexedFaceSet defaults to `TRUE`.
    #[serde(default)]
    pub solid: bool,
}

/// VRML97-style material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Diffuse colour, RGB in 0..=1.
    pub diffuse: [f32; 3],
    /// Colour of the highlights, RGB in 0..=1.
    pub specular: [f32; 3],
    /// Colour the surface gives off without light, RGB in 0..=1.
    pub emissive: [f32; 3],
    /// How much of the ambient light the surface reflects, 0..=1.
    pub ambient_intensity: f32,
    /// Sharpness of the highlights, 0..=1 (VRML scales it by 128).
    pub shininess: f32,
    /// 0 opaque ..= 1 clear.
    pub transparency: f32,
    /// Image file of the texture, as written in the source (relative paths
    /// stay relative to the model file).
    pub texture: Option<String>,
}

impl Default for Material {
    /// The VRML97 Material defaults.
    fn default() -> Self {
        Material {
            diffuse: [0.8, 0.8, 0.8],
            specular: [0.0, 0.0, 0.0],
            emissive: [0.0, 0.0, 0.0],
            ambient_intensity: 0.2,
            shininess: 0.2,
            transparency: 0.0,
            texture: None,
        }
    }
}

/// What a transform of the face's scene graph is for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TransformRole {
    /// Rotated by FAPs 48-50 about feature point 7.1.
    Head,
    /// Rotated by FAPs 23/25, moved by 27, about its pivot.
    LeftEye,
    /// Rotated by FAPs 24/26, moved by 28, about its pivot.
    RightEye,
    /// The jaw; moved only by the model's FATs (no standard motion).
    Jaw,
    /// The upper teeth; moved only by the model's FATs.
    UpperTeeth,
    /// The lower teeth; moved only by the model's FATs.
    LowerTeeth,
    /// The tongue; moved only by the model's FATs.
    Tongue,
    /// Any other part of the scene graph.
    #[default]
    Other,
}

/// A VRML-style Transform: `T * C * R * S * -C`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// The DEF name; unique in a model.
    pub name: String,
    /// What the transform is for, which decides the standard motions it
    /// gets (head rotation, eyeballs) when no FAT drives them.
    pub role: TransformRole,
    /// Index of the parent transform, which comes earlier in the list.
    pub parent: Option<usize>,
    /// Translation in the parent's coordinates (VRML `translation`).
    pub translation: Vec3,
    /// Axis (x, y, z) and angle in radians, as VRML writes it.
    pub rotation: [f32; 4],
    /// Scale factor per axis (VRML `scale`).
    pub scale: Vec3,
    /// The pivot (VRML `center`) that rotation and scale act about.
    pub center: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            name: String::new(),
            role: TransformRole::Other,
            parent: None,
            translation: Vec3::ZERO,
            rotation: [0.0, 0.0, 1.0, 0.0],
            scale: Vec3::ONE,
            center: Vec3::ZERO,
        }
    }
}

/// Where a feature point is on the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum FeaturePointBinding {
    /// On a vertex of a mesh: it follows the vertex when the face moves.
    Vertex {
        /// Index into `FaceModel::meshes`.
        mesh: usize,
        /// Index into that mesh's `positions`.
        vertex: u32,
    },
    /// At a fixed position in model coordinates (e.g. 7.1, the top of the spine).
    Position(Vec3),
}

/// Facial Definition Parameters: the feature points of the neutral face.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fdp {
    /// Where each feature point the model defines is (`2.1` ...); the
    /// standard has 84, a model may define fewer or others.
    pub points: BTreeMap<FeaturePoint, FeaturePointBinding>,
}

/// The neutral-face distances that define the FAPU. Each unit is the distance
/// divided by 1024 (IRISD = IRISD0 / 1024 ...); the angle unit AU is 1e-5 rad.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fapu {
    /// Iris diameter: 3.1.y - 3.3.y.
    pub irisd0: f32,
    /// Eye separation: 3.5.x - 3.6.x.
    pub es0: f32,
    /// Eye-nose separation: 3.5.y - 9.15.y.
    pub ens0: f32,
    /// Mouth-nose separation: 9.15.y - 2.2.y.
    pub mns0: f32,
    /// Mouth width: 8.3.x - 8.4.x.
    pub mw0: f32,
}

/// What a Facial Animation Table animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum FatTarget {
    /// A low-level FAP, 3..=68. The table's variable is the FAP value in FAPU counts.
    LowLevel(usize),
    /// A viseme, 1..=14. The table's variable is its weight in 0..=63.
    Viseme(u8),
    /// An expression, 1..=6. The table's variable is its intensity in 0..=63.
    Expression(u8),
}

/// A Facial Animation Table: what one target does to meshes and transforms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceAnimationTable {
    /// The FAP, viseme or expression whose value the tables are read at.
    pub target: FatTarget,
    /// What it does to mesh vertices, per mesh.
    pub meshes: Vec<MeshTable>,
    /// What it does to transforms, per transform.
    pub transforms: Vec<TransformTable>,
}

/// A piecewise-linear table of vertex displacements.
///
/// `borders` are the interval borders: strictly increasing values of the
/// table's variable, including 0. The displacement of vertex `vertices[m]` at
/// `borders[k]` is `displacements[k * vertices.len() + m]`, in model units, and
/// it is zero at the border 0. Between borders the displacement is linear;
/// past the outermost border it goes on with the last interval's slope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshTable {
    /// Index into `FaceModel::meshes`.
    pub mesh: usize,
    /// The interval borders (see above).
    pub borders: Vec<f32>,
    /// The vertices this table moves, ascending and unique.
    pub vertices: Vec<u32>,
    /// Border-major: `borders.len() * vertices.len()` displacements.
    pub displacements: Vec<Vec3>,
}

/// A piecewise-linear table of transform values over interval borders, like
/// [`MeshTable`]. Each of `rotations`, `translations`, `scales` is either
/// empty (that field is not driven) or holds one value per border: the
/// rotation (axis, angle in radians), translation offset and scale factor
/// applied on top of the neutral transform at that value of the variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransformTable {
    /// Index into `FaceModel::transforms`.
    pub transform: usize,
    /// The interval borders, as in [`MeshTable::borders`].
    pub borders: Vec<f32>,
    /// Rotation (axis x, y, z, angle in radians) at each border, or empty.
    pub rotations: Vec<[f32; 4]>,
    /// Translation offset at each border, or empty.
    pub translations: Vec<Vec3>,
    /// Scale factor per axis at each border, or empty.
    pub scales: Vec<Vec3>,
}

/// A named per-vertex deformation that is not an MPEG-4 FAT, kept from the
/// source format (CANDIDE-3 action units and shape units, for example).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deformation {
    /// What kind of deformation, in the source format's words (e.g. "action unit").
    pub kind: String,
    /// Its name as the source format gives it (for CANDIDE-3, the unit's
    /// first comment).
    pub name: String,
    /// Index into `FaceModel::meshes`.
    pub mesh: usize,
    /// The vertices it moves.
    pub vertices: Vec<u32>,
    /// One displacement per entry of `vertices`, at unit weight.
    pub displacements: Vec<Vec3>,
}
