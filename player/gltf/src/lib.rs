//! glTF 2.0 / GLB export of a face, its Facial Animation Tables as morph
//! targets, and a FAP stream baked into an animation.
//!
//! Layout of the file:
//! - one node per model [`fat::Transform`] (named as the transform, in its
//!   hierarchy: head, eyes, jaw, teeth, tongue ...), each model mesh a child
//!   node of its parent transform (or a root node), one glTF mesh with one
//!   triangle primitive per model mesh;
//! - per model mesh, one morph target per interval of every FAT
//!   [`fat::MeshTable`] on it (sparse accessors: only the vertices the table
//!   moves), named after the target and the interval: `open_jaw+0`,
//!   `open_jaw+1` ... for the intervals above 0 (counted outward from 0),
//!   `raise_l_i_eyebrow-0` ... for those below, `viseme_aa+0`, `joy+0`. The
//!   names are in `mesh.extras.targetNames`, which three.js, Babylon.js and
//!   Blender read. Each target also carries the change of the vertex
//!   normals across its interval (the table acting alone), so lighting
//!   follows the deformation in glTF viewers; positions are exact, normals a
//!   first-order approximation (normals of a sum are not the sum of normals);
//! - optionally ([`write_glb_with_options`]), named morph targets given by
//!   the caller ([`NamedTarget`]: ARKit blendshapes, Oculus visemes), after
//!   the FAT ones or instead of them, on every mesh, at weight 0 in an
//!   animation;
//! - materials as metallic-roughness from the VRML material, with the
//!   texture embedded when [`write_glb_with_images`] is given its bytes
//!   (PNG or JPEG); `doubleSided` unless the mesh is `solid`;
//! - an animation (when given samples): a `weights` channel per mesh node
//!   and `translation` / `rotation` / `scale` channels for every node whose
//!   transform moves, with linear interpolation between the samples.
//!
//! # Why the baking is exact
//! A FAT's displacement is piecewise linear in its variable `x` over the
//! borders `b_0 < ... < b_n` (with `D(0) = 0`). Write it as a sum over the
//! intervals: for an interval above zero, `[b_k, b_k+1]`, the target holds
//! `D(b_k+1) - D(b_k)` and its weight is the fraction of the interval `x`
//! has covered, `clamp((x - b_k) / (b_k+1 - b_k), 0, 1)`; for an interval
//! below zero the target holds `D(b_k) - D(b_k+1)` and the weight is
//! `clamp((b_k+1 - x) / (b_k+1 - b_k), 0, 1)`. The outermost intervals are
//! not clamped on their outer side, which continues their slope exactly as
//! the table does past its outermost borders. The engine's rule for visemes
//! and expressions (`D(63 w)`, halved when both kinds are active) becomes a
//! factor on the weights, read from [`Engine::table_inputs`] so that the
//! rule has one copy. So at every sample time the morphed mesh, placed
//! by the animated nodes, is the engine's mesh up to float rounding.
//!
//! ```
//! use player::Engine;
//! let face = facekit_demo::face();
//! let engine = Engine::new(&face)?;
//! let glb = facekit_gltf::write_glb(&face, &engine, None)?;
//! assert_eq!(&glb.bytes[0..4], b"glTF");
//! assert!(glb.summary.morph_targets > 66);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::borrow::Cow;
use std::collections::BTreeMap;

use fat::{FaceModel, FatTarget, MeshTable};
use glam::{Mat4, Quat, Vec3};
use gltf::json::{self, Index, validation::Checked::Valid, validation::USize64};
use serde_json::json;

use player::{Engine, Recording};

pub mod compact;
pub mod vrm;

/// Why a GLB could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GltfError {
    /// GLB sizes are 32-bit.
    #[error("the GLB would be {0} bytes, more than the format's 4 GiB limit")]
    TooLarge(u64),
    /// The engine was built from another model.
    #[error("the engine does not match the model: {0}")]
    EngineMismatch(String),
    /// Serialising the glTF JSON failed.
    #[error("could not serialise the glTF JSON")]
    Json(#[from] serde_json::Error),
    /// Assembling the GLB container failed.
    #[error("could not assemble the GLB")]
    Glb(#[from] gltf::Error),
}

/// A FAP stream sampled for baking: a name and the recorded states (whose
/// times [`Recording`] keeps strictly increasing).
#[derive(Clone, Debug, Default)]
pub struct Animation {
    /// The glTF animation's name.
    pub name: String,
    /// The states and their times.
    pub recording: Recording,
    /// The sound that goes with the animation: a file name (relative to the
    /// GLB, e.g. `talk.wav` beside `talk.glb`), written in the glTF
    /// animation's extras as `{"sound": "talk.wav"}`, since glTF has no
    /// audio of its own.
    pub sound: Option<String>,
}

/// What a written GLB holds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GlbSummary {
    /// glTF meshes: one per model mesh.
    pub meshes: usize,
    /// glTF vertices over all meshes (a model vertex with several texture
    /// coordinates becomes several).
    pub vertices: usize,
    /// Triangles over all meshes.
    pub triangles: usize,
    /// Morph targets over all meshes: one per interval between borders of
    /// each FAT table that moves a mesh.
    pub morph_targets: usize,
    /// glTF nodes: the model's transforms and one per mesh.
    pub nodes: usize,
    /// Samples of the animation, 0 without one.
    pub animation_samples: usize,
    /// Animated node properties (translation, rotation, scale, morph
    /// weights), 0 without an animation.
    pub animation_channels: usize,
}

/// A morph target named by the caller rather than baked from a FAT
/// interval: an ARKit blendshape (`jawOpen`), an Oculus viseme
/// (`viseme_aa`) ... given as plain displacements (e.g. from
/// `fat_compose::morph_sets`), so this crate needs no baker of its own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NamedTarget {
    /// The name engines know it by, written in `mesh.extras.targetNames`.
    pub name: String,
    /// Per mesh, the vertices it moves; a mesh not listed is not moved
    /// (it still gets the target, zero, so every mesh has the whole set).
    pub meshes: Vec<NamedMeshTarget>,
}

/// A [`NamedTarget`]'s displacements on one model mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NamedMeshTarget {
    /// Index into `FaceModel::meshes`.
    pub mesh: usize,
    /// Model vertices it moves (indices into `Mesh::positions`).
    pub vertices: Vec<u32>,
    /// One displacement per entry of `vertices`, in the mesh's own
    /// coordinates, at weight 1.
    pub displacements: Vec<Vec3>,
}

/// Which morph targets a GLB carries.
#[derive(Clone, Debug, PartialEq)]
pub struct GlbOptions {
    /// The MPEG-4 targets, one per FAT interval (the default, and what the
    /// animation's weights drive).
    pub fat_targets: bool,
    /// Named targets, after the FAT ones, on every mesh with vertices. An
    /// animation holds them at weight 0 (they are not FAP-driven).
    pub named_targets: Vec<NamedTarget>,
}

impl Default for GlbOptions {
    fn default() -> Self {
        GlbOptions {
            fat_targets: true,
            named_targets: Vec::new(),
        }
    }
}

/// A GLB file in memory.
#[derive(Clone, Debug)]
pub struct Glb {
    /// The whole binary glTF file, header and chunks.
    pub bytes: Vec<u8>,
    /// What `bytes` holds.
    pub summary: GlbSummary,
}

/// The name of a FAT's target as used in morph target names: the FAP's
/// standard name, the viseme's (`viseme_aa`) or the expression's (`joy`).
pub fn target_name(target: FatTarget) -> String {
    match target {
        FatTarget::LowLevel(n) => {
            fat::fap::info(n).map_or_else(|| format!("fap{n}"), |i| i.name.to_string())
        }
        FatTarget::Viseme(v) => fat::viseme::info(usize::from(v))
            .map_or_else(|| format!("viseme{v}"), |i| i.name.to_string()),
        FatTarget::Expression(e) => fat::expression::info(usize::from(e))
            .map_or_else(|| format!("expression{e}"), |i| i.name.to_string()),
    }
}

/// Index of the border 0 in `borders`, if the table is usable (at least
/// two borders, one of them 0).
fn zero_border(borders: &[f32]) -> Option<usize> {
    if borders.len() < 2 {
        return None;
    }
    borders.iter().position(|&b| b == 0.0)
}

/// The weight of each interval of `borders` at variable `x` (see the module
/// documentation): `weights[k]` multiplies interval `k`'s target.
pub fn interval_weights(borders: &[f32], x: f32) -> Vec<f32> {
    let Some(zero) = zero_border(borders) else {
        return Vec::new();
    };
    let last = borders.len() - 2;
    (0..=last)
        .map(|k| {
            let (lo, hi) = (borders[k], borders[k + 1]);
            let span = hi - lo;
            // Fraction toward the interval's far side from zero.
            let f = if k >= zero {
                (x - lo) / span
            } else {
                (hi - x) / span
            };
            // Which ends may run past [0, 1]: the outer side of the first
            // and the last interval.
            let (mut min, mut max) = (0.0f32, 1.0f32);
            if k == 0 {
                if k >= zero {
                    min = f32::NEG_INFINITY
                } else {
                    max = f32::INFINITY
                }
            }
            if k == last {
                if k >= zero {
                    max = f32::INFINITY
                } else {
                    min = f32::NEG_INFINITY
                }
            }
            f.clamp(min, max)
        })
        .collect()
}

/// One morph target of a mesh: which table interval it is.
struct TargetRef<'a> {
    name: String,
    /// Index of the table's FAT in the model's `fats`.
    fat: usize,
    table: &'a MeshTable,
    interval: usize,
}

fn mesh_targets(model: &FaceModel, mesh: usize) -> Vec<TargetRef<'_>> {
    let mut out: Vec<TargetRef<'_>> = Vec::new();
    let mut used: BTreeMap<String, usize> = BTreeMap::new();
    for (fi, fat) in model.fats.iter().enumerate() {
        for table in fat.meshes.iter().filter(|t| t.mesh == mesh) {
            let Some(zero) = zero_border(&table.borders) else {
                continue;
            };
            if table.vertices.is_empty() {
                continue;
            }
            let base = target_name(fat.target);
            for k in 0..table.borders.len() - 1 {
                let mut name = if k >= zero {
                    format!("{base}+{}", k - zero)
                } else {
                    format!("{base}-{}", zero - 1 - k)
                };
                let n = used.entry(name.clone()).or_insert(0);
                *n += 1;
                if *n > 1 {
                    name = format!("{name}#{n}");
                }
                out.push(TargetRef {
                    name,
                    fat: fi,
                    table,
                    interval: k,
                });
            }
        }
    }
    out
}

/// The binary chunk, 4-byte aligned views.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
}

impl Bin {
    fn view(
        &mut self,
        root: &mut json::Root,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> Index<json::buffer::View> {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }
}

fn f32_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

fn accessor(
    view: Option<Index<json::buffer::View>>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    min_max: Option<(Vec<f32>, Vec<f32>)>,
) -> json::Accessor {
    let (min, max) = match min_max {
        Some((a, b)) => (Some(json!(a)), Some(json!(b))),
        None => (None, None),
    };
    json::Accessor {
        buffer_view: view,
        byte_offset: view.map(|_| USize64(0)),
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(type_),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
    }
}

fn bounds3(values: impl IntoIterator<Item = Vec3>) -> (Vec<f32>, Vec<f32>) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

fn vec3_bytes(values: &[Vec3]) -> Vec<u8> {
    f32_bytes(values.iter().flat_map(|v| v.to_array()))
}

/// A sparse VEC3 float accessor of `count` elements, zero but for
/// `entries` (glTF vertex, value); `bounds` adds min/max (POSITION needs them).
fn sparse_vec3(
    root: &mut json::Root,
    bin: &mut Bin,
    count: usize,
    mut entries: Vec<(u32, Vec3)>,
    bounds: bool,
) -> Index<json::Accessor> {
    use json::accessor::{ComponentType as C, Type as T};
    entries.sort_by_key(|e| e.0);
    if entries.is_empty() {
        // A sparse accessor needs one entry; a zero delta is harmless.
        entries.push((0, Vec3::ZERO));
    }
    let deltas: Vec<Vec3> = entries.iter().map(|e| e.1).collect();
    let min_max = bounds.then(|| {
        let (mut lo, mut hi) = bounds3(deltas.iter().copied());
        if entries.len() < count {
            for c in 0..3 {
                lo[c] = lo[c].min(0.0);
                hi[c] = hi[c].max(0.0);
            }
        }
        (lo, hi)
    });
    let idx: Vec<u8> = entries.iter().flat_map(|e| e.0.to_le_bytes()).collect();
    let idx_view = bin.view(root, &idx, None);
    let val_view = bin.view(root, &vec3_bytes(&deltas), None);
    let mut a = accessor(None, count, C::F32, T::Vec3, min_max);
    a.sparse = Some(json::accessor::sparse::Sparse {
        count: USize64::from(entries.len()),
        indices: json::accessor::sparse::Indices {
            buffer_view: idx_view,
            byte_offset: USize64(0),
            component_type: Valid(json::accessor::IndexComponentType(C::U32)),
            extensions: None,
            extras: Default::default(),
        },
        values: json::accessor::sparse::Values {
            buffer_view: val_view,
            byte_offset: USize64(0),
            extensions: None,
            extras: Default::default(),
        },
        extensions: None,
        extras: Default::default(),
    });
    root.push(a)
}

/// A node's local transform as glTF's translation, rotation, scale.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Trs {
    t: Vec3,
    r: Quat,
    s: Vec3,
}

impl Trs {
    fn of(m: Mat4) -> Trs {
        let (s, r, t) = m.to_scale_rotation_translation();
        Trs {
            t,
            r: r.normalize(),
            s,
        }
    }
}

/// Writes `model` as GLB: meshes with morph targets from its FATs, nodes
/// for its transforms, and, when `animation` is given, the FAP stream baked
/// into weights and node channels. `engine` must be built from `model`: it
/// gives the neutral normals and, for every sample, the transforms.
pub fn write_glb(
    model: &FaceModel,
    engine: &Engine,
    animation: Option<&Animation>,
) -> Result<Glb, GltfError> {
    write_glb_with_images(model, engine, animation, &Images::new())
}

/// Texture images by the name a material gives (`Material::texture`): the
/// file's bytes, PNG or JPEG (the formats glTF carries).
pub type Images = BTreeMap<String, Vec<u8>>;

/// The image format of `bytes`, by its signature.
fn image_mime(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else {
        None
    }
}

/// [`write_glb`], embedding the textures the materials name from `images`.
/// A texture that is not in `images`, or is neither PNG nor JPEG, is left
/// out (the surface keeps its colour), and so is any texture on a mesh
/// without texture coordinates.
pub fn write_glb_with_images(
    model: &FaceModel,
    engine: &Engine,
    animation: Option<&Animation>,
    images: &Images,
) -> Result<Glb, GltfError> {
    write_glb_with_options(model, engine, animation, images, &GlbOptions::default())
}

/// [`write_glb_with_images`] with the morph targets `options` chooses: the
/// FAT ones, named ones (ARKit, Oculus visemes), or both. Without FAT
/// targets an animation still moves the nodes but no morph weights.
pub fn write_glb_with_options(
    model: &FaceModel,
    engine: &Engine,
    animation: Option<&Animation>,
    images: &Images,
    options: &GlbOptions,
) -> Result<Glb, GltfError> {
    use json::accessor::{ComponentType as C, Type as T};

    let mut out = engine.new_output();
    if out.meshes.len() != model.meshes.len()
        || out.transforms.len() != model.transforms.len()
        || engine.fat_count() != model.fats.len()
    {
        return Err(GltfError::EngineMismatch(format!(
            "the engine has {} meshes, {} transforms and {} FATs, the model {}, {} and {}",
            out.meshes.len(),
            out.transforms.len(),
            engine.fat_count(),
            model.meshes.len(),
            model.transforms.len(),
            model.fats.len()
        )));
    }
    let neutral = out.clone();
    let mut root = json::Root {
        asset: json::Asset {
            copyright: None,
            extensions: None,
            extras: Default::default(),
            generator: Some(format!("facekit {}", env!("CARGO_PKG_VERSION"))),
            min_version: None,
            version: "2.0".to_string(),
        },
        ..Default::default()
    };
    let mut bin = Bin::default();
    let mut summary = GlbSummary::default();

    // Nodes: transforms first (their index is the transform's), then meshes.
    let transform_local = |face: &player::DeformedFace, i: usize| -> Mat4 {
        let parent = model.transforms[i]
            .parent
            .map_or(Mat4::IDENTITY, |p| face.transforms[p]);
        parent.inverse() * face.transforms[i]
    };
    let root_mesh_local = |face: &player::DeformedFace, m: usize| face.mesh_world[m];
    let mut node_trs: Vec<Trs> = Vec::new();
    for (i, t) in model.transforms.iter().enumerate() {
        let trs = Trs::of(transform_local(&neutral, i));
        node_trs.push(trs);
        root.push(json::Node {
            name: Some(t.name.clone()),
            translation: Some(trs.t.to_array()),
            rotation: Some(json::scene::UnitQuaternion(trs.r.to_array())),
            scale: Some(trs.s.to_array()),
            ..Default::default()
        });
    }
    let mut children: Vec<Vec<Index<json::Node>>> = vec![Vec::new(); model.transforms.len()];
    let mut roots: Vec<Index<json::Node>> = Vec::new();
    for (i, t) in model.transforms.iter().enumerate() {
        match t.parent {
            Some(p) => children[p].push(Index::new(i as u32)),
            None => roots.push(Index::new(i as u32)),
        }
    }

    // Meshes.
    let mut texture_of: BTreeMap<String, Index<json::Texture>> = BTreeMap::new();
    let mut sampler: Option<Index<json::texture::Sampler>> = None;
    let mut mesh_nodes: Vec<(usize, Index<json::Node>, Vec<TargetRef<'_>>)> = Vec::new();
    // Named targets per mesh node, after its FAT ones: weight 0 in an animation.
    let mut named_counts: Vec<usize> = Vec::new();
    for (m, mesh) in model.meshes.iter().enumerate() {
        // glTF vertices: one per (position, texture coordinate) corner.
        let textured = !mesh.tex_coords.is_empty()
            && (mesh.tex_triangles.len() == mesh.triangles.len()
                || (mesh.tex_triangles.is_empty()
                    && mesh.tex_coords.len() == mesh.positions.len()));
        let mut corner_index: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut src: Vec<(u32, u32)> = Vec::new();
        let mut indices: Vec<u32> = Vec::with_capacity(mesh.triangles.len() * 3);
        if textured && !mesh.tex_triangles.is_empty() {
            for (tri, ttri) in mesh.triangles.iter().zip(&mesh.tex_triangles) {
                for k in 0..3 {
                    let key = (tri[k], ttri[k]);
                    let next = src.len() as u32;
                    let v = *corner_index.entry(key).or_insert_with(|| {
                        src.push(key);
                        next
                    });
                    indices.push(v);
                }
            }
        } else {
            src = (0..mesh.positions.len() as u32).map(|i| (i, i)).collect();
            indices = mesh.triangles.iter().flatten().copied().collect();
        }
        let positions: Vec<Vec3> = src
            .iter()
            .map(|&(p, _)| mesh.positions[p as usize])
            .collect();
        let normals: Vec<Vec3> = src
            .iter()
            .map(|&(p, _)| {
                neutral.meshes[m].normals[p as usize]
                    .try_normalize()
                    .unwrap_or(Vec3::Z)
            })
            .collect();
        // glTF vertices of each model vertex, for the sparse targets.
        let mut of_position: Vec<Vec<u32>> = vec![Vec::new(); mesh.positions.len()];
        for (g, &(p, _)) in src.iter().enumerate() {
            of_position[p as usize].push(g as u32);
        }

        let mut attributes = BTreeMap::new();
        let count = positions.len();
        if count > 0 {
            let view = bin.view(
                &mut root,
                &vec3_bytes(&positions),
                Some(json::buffer::Target::ArrayBuffer),
            );
            let acc = root.push(accessor(
                Some(view),
                count,
                C::F32,
                T::Vec3,
                Some(bounds3(positions.iter().copied())),
            ));
            attributes.insert(Valid(json::mesh::Semantic::Positions), acc);
            let view = bin.view(
                &mut root,
                &vec3_bytes(&normals),
                Some(json::buffer::Target::ArrayBuffer),
            );
            let acc = root.push(accessor(Some(view), count, C::F32, T::Vec3, None));
            attributes.insert(Valid(json::mesh::Semantic::Normals), acc);
            if textured {
                let uv: Vec<u8> = f32_bytes(src.iter().flat_map(|&(_, t)| {
                    let c = mesh.tex_coords.get(t as usize).copied().unwrap_or_default();
                    // glTF's v runs down the image, VRML's up.
                    [c.x, 1.0 - c.y]
                }));
                let view = bin.view(&mut root, &uv, Some(json::buffer::Target::ArrayBuffer));
                let acc = root.push(accessor(Some(view), count, C::F32, T::Vec2, None));
                attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), acc);
            }
        }
        let index_acc = if indices.is_empty() {
            None
        } else {
            let bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
            let view = bin.view(
                &mut root,
                &bytes,
                Some(json::buffer::Target::ElementArrayBuffer),
            );
            let mut a = accessor(Some(view), indices.len(), C::U32, T::Scalar, None);
            a.component_type = Valid(json::accessor::GenericComponentType(C::U32));
            Some(root.push(a))
        };

        // Morph targets.
        let targets = if count > 0 && options.fat_targets {
            mesh_targets(model, m)
        } else {
            Vec::new()
        };
        let mut morphs = Vec::with_capacity(targets.len());
        // Vertex normals of the mesh at each border of the table in hand.
        let mut border_normals: Option<(&MeshTable, Vec<Vec<Vec3>>)> = None;
        for t in &targets {
            let tb = t.table;
            let n = tb.vertices.len();
            let zero = zero_border(&tb.borders).unwrap_or(0);
            let k = t.interval;
            let sign = if k >= zero { 1.0 } else { -1.0 };
            let mut entries: Vec<(u32, Vec3)> = Vec::new();
            for (j, &v) in tb.vertices.iter().enumerate() {
                let d = (tb.displacements[(k + 1) * n + j] - tb.displacements[k * n + j]) * sign;
                if let Some(gs) = of_position.get(v as usize) {
                    entries.extend(gs.iter().map(|&g| (g, d)));
                }
            }
            let positions = sparse_vec3(&mut root, &mut bin, count, entries, true);
            // Normals: the change of the engine's vertex normals across the
            // interval, the table acting alone, so at every border of a table
            // acting alone the morphed normal is the engine's exactly. Normals
            // do not add up linearly (nor along an interval), so in between
            // and where several tables act it is a first-order approximation;
            // the positions are exact.
            if border_normals
                .as_ref()
                .is_none_or(|b| !std::ptr::eq(b.0, tb))
            {
                let per_border = (0..tb.borders.len())
                    .map(|b| {
                        let mut p = mesh.positions.clone();
                        for (j, &v) in tb.vertices.iter().enumerate() {
                            if let Some(q) = p.get_mut(v as usize) {
                                *q += tb.displacements[b * n + j];
                            }
                        }
                        engine.normals_of(m, &p).ok_or_else(|| {
                            GltfError::EngineMismatch(format!(
                                "mesh {m} has {} vertices in the model, {} in the engine",
                                mesh.positions.len(),
                                engine.vertex_count(m)
                            ))
                        })
                    })
                    .collect::<Result<_, _>>()?;
                border_normals = Some((tb, per_border));
            }
            let normals_at = &border_normals.as_ref().expect("computed").1;
            let mut entries: Vec<(u32, Vec3)> = Vec::new();
            for (v, gs) in of_position.iter().enumerate() {
                let d = (normals_at[k + 1][v] - normals_at[k][v]) * sign;
                if d.length_squared() > 1e-8 {
                    entries.extend(gs.iter().map(|&g| (g, d)));
                }
            }
            let normals = sparse_vec3(&mut root, &mut bin, count, entries, false);
            morphs.push(json::mesh::MorphTarget {
                positions: Some(positions),
                normals: Some(normals),
                tangents: None,
            });
        }
        let named: &[NamedTarget] = if count > 0 {
            &options.named_targets
        } else {
            &[]
        };
        let mesh_normals = |p: &[Vec3]| {
            engine.normals_of(m, p).ok_or_else(|| {
                GltfError::EngineMismatch(format!(
                    "mesh {m} has {} vertices in the model, {} in the engine",
                    mesh.positions.len(),
                    engine.vertex_count(m)
                ))
            })
        };
        let rest_normals = if named.is_empty() {
            Vec::new()
        } else {
            mesh_normals(&mesh.positions)?
        };
        for t in named {
            let mut entries: Vec<(u32, Vec3)> = Vec::new();
            let mut normal_entries: Vec<(u32, Vec3)> = Vec::new();
            if let Some(mt) = t.meshes.iter().find(|mt| mt.mesh == m) {
                let mut p = mesh.positions.clone();
                for (&v, &d) in mt.vertices.iter().zip(&mt.displacements) {
                    if let (Some(q), Some(gs)) =
                        (p.get_mut(v as usize), of_position.get(v as usize))
                    {
                        *q += d;
                        entries.extend(gs.iter().map(|&g| (g, d)));
                    }
                }
                // As for the FAT targets: the change of the engine's vertex
                // normals, exact at weight 1.
                let moved = mesh_normals(&p)?;
                for (v, gs) in of_position.iter().enumerate() {
                    let d = moved[v] - rest_normals[v];
                    if d.length_squared() > 1e-8 {
                        normal_entries.extend(gs.iter().map(|&g| (g, d)));
                    }
                }
            }
            let positions = sparse_vec3(&mut root, &mut bin, count, entries, true);
            let normals = sparse_vec3(&mut root, &mut bin, count, normal_entries, false);
            morphs.push(json::mesh::MorphTarget {
                positions: Some(positions),
                normals: Some(normals),
                tangents: None,
            });
        }

        let mut look = material(&mesh.material, &mesh.name);
        // glTF culls back faces unless told otherwise; VRML's solid FALSE
        // (and a mesh that never said) shows both sides.
        look.double_sided = !mesh.solid;
        if textured
            && let Some(name) = &mesh.material.texture
            && let Some(bytes) = images.get(name)
            && let Some(mime) = image_mime(bytes)
        {
            let index = match texture_of.get(name) {
                Some(&i) => i,
                None => {
                    let view = bin.view(&mut root, bytes, None);
                    let image = root.push(json::Image {
                        buffer_view: Some(view),
                        mime_type: Some(json::image::MimeType(mime.to_string())),
                        name: Some(name.clone()),
                        uri: None,
                        extensions: None,
                        extras: Default::default(),
                    });
                    let sampler = *sampler.get_or_insert_with(|| {
                        use json::texture::{MagFilter, MinFilter, WrappingMode};
                        root.push(json::texture::Sampler {
                            mag_filter: Some(Valid(MagFilter::Linear)),
                            min_filter: Some(Valid(MinFilter::LinearMipmapLinear)),
                            name: None,
                            wrap_s: Valid(WrappingMode::Repeat),
                            wrap_t: Valid(WrappingMode::Repeat),
                            extensions: None,
                            extras: Default::default(),
                        })
                    });
                    let t = root.push(json::Texture {
                        name: Some(name.clone()),
                        sampler: Some(sampler),
                        source: image,
                        extensions: None,
                        extras: Default::default(),
                    });
                    texture_of.insert(name.clone(), t);
                    t
                }
            };
            look.pbr_metallic_roughness.base_color_texture = Some(json::texture::Info {
                index,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            });
            // The texture carries the colour; VRML multiplies it by nothing.
            look.pbr_metallic_roughness.base_color_factor.0 = [
                1.0,
                1.0,
                1.0,
                look.pbr_metallic_roughness.base_color_factor.0[3],
            ];
        }
        let material = root.push(look);
        let names: Vec<&str> = targets
            .iter()
            .map(|t| t.name.as_str())
            .chain(named.iter().map(|t| t.name.as_str()))
            .collect();
        let extras = if names.is_empty() {
            Default::default()
        } else {
            Some(serde_json::value::to_raw_value(
                &json!({ "targetNames": names }),
            )?)
        };
        let gmesh = root.push(json::Mesh {
            extensions: None,
            extras,
            name: Some(mesh.name.clone()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: index_acc,
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: if morphs.is_empty() {
                    None
                } else {
                    Some(morphs)
                },
            }],
            weights: if names.is_empty() {
                None
            } else {
                Some(vec![0.0; names.len()])
            },
        });
        summary.vertices += count;
        summary.triangles += indices.len() / 3;
        summary.morph_targets += names.len();
        let trs = if mesh.parent.is_none() {
            Some(Trs::of(root_mesh_local(&neutral, m)))
        } else {
            None
        };
        let node = root.push(json::Node {
            name: Some(mesh.name.clone()),
            mesh: Some(gmesh),
            translation: trs.map(|t| t.t.to_array()),
            rotation: trs.map(|t| json::scene::UnitQuaternion(t.r.to_array())),
            scale: trs.map(|t| t.s.to_array()),
            ..Default::default()
        });
        match mesh.parent {
            Some(p) if p < children.len() => children[p].push(node),
            _ => roots.push(node),
        }
        named_counts.push(named.len());
        mesh_nodes.push((m, node, targets));
    }
    for (i, c) in children.into_iter().enumerate() {
        if !c.is_empty() {
            root.nodes[i].children = Some(c);
        }
    }
    summary.meshes = model.meshes.len();
    summary.nodes = root.nodes.len();
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(model.name.clone()),
        nodes: roots,
    });
    root.scene = Some(scene);

    // The animation.
    if let Some(anim) = animation.filter(|a| !a.recording.is_empty()) {
        let frames = anim.recording.len();
        let mut node_tracks: Vec<Vec<Trs>> =
            vec![Vec::with_capacity(frames); model.transforms.len()];
        let mut root_mesh_tracks: BTreeMap<usize, Vec<Trs>> = BTreeMap::new();
        let mut weights: Vec<Vec<f32>> = mesh_nodes
            .iter()
            .zip(&named_counts)
            .map(|((_, _, t), n)| Vec::with_capacity((t.len() + n) * frames))
            .collect();
        for state in anim.recording.states() {
            engine.evaluate(state, &mut out);
            let inputs: Vec<player::TableInput> = engine.table_inputs(state).collect();
            for (i, track) in node_tracks.iter_mut().enumerate() {
                let mut trs = Trs::of(transform_local(&out, i));
                if let Some(prev) = track.last()
                    && prev.r.dot(trs.r) < 0.0
                {
                    trs.r = -trs.r;
                }
                track.push(trs);
            }
            for (m, mesh) in model.meshes.iter().enumerate() {
                if mesh.parent.is_none() {
                    let track = root_mesh_tracks.entry(m).or_default();
                    let mut trs = Trs::of(root_mesh_local(&out, m));
                    if let Some(prev) = track.last()
                        && prev.r.dot(trs.r) < 0.0
                    {
                        trs.r = -trs.r;
                    }
                    track.push(trs);
                }
            }
            for ((_, _, targets), w) in mesh_nodes.iter().zip(weights.iter_mut()) {
                let mut cache: Option<(&MeshTable, Vec<f32>)> = None;
                for t in targets {
                    let key = t.table;
                    if cache.as_ref().is_none_or(|c| !std::ptr::eq(c.0, key)) {
                        let input = inputs[t.fat];
                        let ws = interval_weights(&t.table.borders, input.variable)
                            .into_iter()
                            .map(|w| w * input.factor)
                            .collect();
                        cache = Some((key, ws));
                    }
                    let ws = &cache.as_ref().expect("cached").1;
                    w.push(ws[t.interval]);
                }
            }
            for (((_, _, targets), w), &n) in
                mesh_nodes.iter().zip(weights.iter_mut()).zip(&named_counts)
            {
                if !targets.is_empty() {
                    w.extend(std::iter::repeat_n(0.0, n));
                }
            }
        }

        let times_view = bin.view(&mut root, &f32_bytes(anim.recording.times()), None);
        let t0 = anim.recording.samples()[0].time_s;
        let t1 = anim.recording.samples()[frames - 1].time_s;
        let input = root.push(accessor(
            Some(times_view),
            frames,
            C::F32,
            T::Scalar,
            Some((vec![t0], vec![t1])),
        ));
        let mut channels = Vec::new();
        let mut samplers = Vec::new();
        let mut add = |root: &mut json::Root,
                       bin: &mut Bin,
                       node: Index<json::Node>,
                       path,
                       data: Vec<u8>,
                       count: usize,
                       ty| {
            let view = bin.view(root, &data, None);
            let output = root.push(accessor(Some(view), count, C::F32, ty, None));
            let sampler = Index::new(samplers.len() as u32);
            samplers.push(json::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(json::animation::Interpolation::Linear),
                output,
            });
            channels.push(json::animation::Channel {
                sampler,
                target: json::animation::Target {
                    extensions: None,
                    extras: Default::default(),
                    node,
                    path: Valid(path),
                },
                extensions: None,
                extras: Default::default(),
            });
        };
        let mut trs_channels =
            |root: &mut json::Root, bin: &mut Bin, node: Index<json::Node>, track: &[Trs]| {
                use json::animation::Property as P;
                let first = track[0];
                if track
                    .iter()
                    .any(|x| (x.t - first.t).abs().max_element() > 1e-7)
                {
                    add(
                        root,
                        bin,
                        node,
                        P::Translation,
                        f32_bytes(track.iter().flat_map(|x| x.t.to_array())),
                        frames,
                        T::Vec3,
                    );
                }
                if track
                    .iter()
                    .any(|x| x.r.dot(first.r).abs() < 1.0 - 1e-9 || (x.r - first.r).length() > 1e-7)
                {
                    add(
                        root,
                        bin,
                        node,
                        P::Rotation,
                        f32_bytes(track.iter().flat_map(|x| x.r.to_array())),
                        frames,
                        T::Vec4,
                    );
                }
                if track
                    .iter()
                    .any(|x| (x.s - first.s).abs().max_element() > 1e-7)
                {
                    add(
                        root,
                        bin,
                        node,
                        P::Scale,
                        f32_bytes(track.iter().flat_map(|x| x.s.to_array())),
                        frames,
                        T::Vec3,
                    );
                }
            };
        for (i, track) in node_tracks.iter().enumerate() {
            trs_channels(&mut root, &mut bin, Index::new(i as u32), track);
        }
        for (m, track) in &root_mesh_tracks {
            let node = mesh_nodes
                .iter()
                .find(|(mm, _, _)| mm == m)
                .expect("mesh node")
                .1;
            trs_channels(&mut root, &mut bin, node, track);
        }
        for ((_, node, targets), w) in mesh_nodes.iter().zip(weights) {
            if targets.is_empty() {
                continue;
            }
            let n = w.len();
            add(
                &mut root,
                &mut bin,
                *node,
                json::animation::Property::MorphTargetWeights,
                f32_bytes(w),
                n,
                T::Scalar,
            );
        }
        summary.animation_samples = frames;
        summary.animation_channels = channels.len();
        if !channels.is_empty() {
            let extras = match &anim.sound {
                Some(sound) => Some(serde_json::value::to_raw_value(&json!({ "sound": sound }))?),
                None => Default::default(),
            };
            root.push(json::Animation {
                extensions: None,
                extras,
                channels,
                name: Some(anim.name.clone()),
                samplers,
            });
        }
    }

    while !bin.data.len().is_multiple_of(4) {
        bin.data.push(0);
    }
    if !bin.data.is_empty() {
        root.push(json::Buffer {
            byte_length: USize64::from(bin.data.len()),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
    }
    let json_bytes = json::serialize::to_vec(&root)?;
    let total = 12 + 8 + json_bytes.len() as u64 + 8 + bin.data.len() as u64 + 8;
    if total > u64::from(u32::MAX) {
        return Err(GltfError::TooLarge(total));
    }
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: Cow::Owned(json_bytes),
        bin: if bin.data.is_empty() {
            None
        } else {
            Some(Cow::Owned(bin.data))
        },
    };
    let bytes = glb.to_vec()?;
    Ok(Glb { bytes, summary })
}

/// A VRML97 material as glTF metallic-roughness: the diffuse colour as base
/// colour, no metal, shinier surfaces smoother.
fn material(m: &fat::Material, name: &str) -> json::Material {
    let alpha = (1.0 - m.transparency).clamp(0.0, 1.0);
    json::Material {
        name: Some(name.to_string()),
        alpha_mode: Valid(if alpha < 1.0 {
            json::material::AlphaMode::Blend
        } else {
            json::material::AlphaMode::Opaque
        }),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([
                m.diffuse[0].clamp(0.0, 1.0),
                m.diffuse[1].clamp(0.0, 1.0),
                m.diffuse[2].clamp(0.0, 1.0),
                alpha,
            ]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(
                (1.0 - 0.7 * m.shininess).clamp(0.05, 1.0),
            ),
            ..Default::default()
        },
        emissive_factor: json::material::EmissiveFactor(m.emissive.map(|c| c.clamp(0.0, 1.0))),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interval weights rebuild a piecewise-linear table exactly,
    /// inside and beyond its borders.
    #[test]
    fn interval_weights_rebuild_the_table() {
        let borders = [-300.0f32, -100.0, 0.0, 200.0, 500.0];
        let values = [-7.0f32, -2.0, 0.0, 3.0, 4.0];
        let table = |x: f32| {
            let above = borders.partition_point(|&b| b <= x);
            let i = above.saturating_sub(1).min(borders.len() - 2);
            let s = (x - borders[i]) / (borders[i + 1] - borders[i]);
            values[i] * (1.0 - s) + values[i + 1] * s
        };
        let zero = 2;
        for x in [
            -900.0f32, -300.0, -150.0, -100.0, -1.0, 0.0, 50.0, 200.0, 350.0, 500.0, 1200.0,
        ] {
            let w = interval_weights(&borders, x);
            let rebuilt: f32 = (0..4)
                .map(|k| {
                    let delta = values[k + 1] - values[k];
                    w[k] * if k >= zero { delta } else { -delta }
                })
                .sum();
            assert!(
                (rebuilt - table(x)).abs() < 1e-5,
                "x = {x}: {rebuilt} vs {}",
                table(x)
            );
        }
    }

    #[test]
    fn one_interval_tables_extrapolate_both_ways() {
        assert_eq!(interval_weights(&[0.0, 1000.0], -500.0), vec![-0.5]);
        assert_eq!(interval_weights(&[0.0, 1000.0], 2000.0), vec![2.0]);
        assert_eq!(interval_weights(&[-10.0, 0.0], 5.0), vec![-0.5]);
        assert!(
            interval_weights(&[1.0, 2.0], 1.5).is_empty(),
            "no border 0: not a FAT"
        );
    }

    #[test]
    fn target_names_are_the_standards() {
        assert_eq!(target_name(FatTarget::LowLevel(3)), "open_jaw");
        assert_eq!(target_name(FatTarget::Viseme(10)), "viseme_aa");
        assert_eq!(target_name(FatTarget::Expression(1)), "joy");
    }
}
