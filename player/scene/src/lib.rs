//! Whole VRML97 scenes to glTF 2.0 binary (GLB), from `vrml-parser`'s typed
//! [`Scene`], without going through a face model.
//!
//! # Principal types and functions
//! - [`export_glb`]`(&Scene, &ExportOptions, &mut dyn TextureLoader) ->
//!   Result<`[`Export`]`, `[`ExportError`]`>`: the GLB bytes, a [`Summary`]
//!   (meshes, placed triangles, bounding box, ...) and the warnings (what was
//!   left out, and why).
//! - [`TextureLoader`]: how the exporter gets the bytes an `ImageTexture`
//!   url names. The library does no I/O; a caller gives it a confined reader
//!   (the `facekit` command uses `facekit_io::ReadPolicy`). [`NoTextures`]
//!   loads none; any `FnMut(&str) -> Result<Vec<u8>, String>` is a loader.
//! - [`ExportOptions`] with the [`Budgets`] that bound what hostile input can
//!   make (glTF nodes, vertices, bytes), each checked as the output grows.
//! - [`morph`]: morph targets as facekit writes them.
//!
//! # What becomes what
//! - Geometry: `IndexedFaceSet` (any polygon, through `fat`'s constrained
//!   Delaunay triangulator; `creaseAngle` normals; per-vertex and per-face
//!   colours and normals; texture coordinates, or the standard's default
//!   mapping; `ccw`; `solid FALSE` as a double-sided material), `Box`,
//!   `Sphere`, `Cylinder`, `Cone` (tessellated with [`ExportOptions::segments`]
//!   round, 16 by default as three.js's VRMLLoader does, and the standard's
//!   texture mapping: upright on each Box face, wrapped from the back
//!   counter-clockwise seen from above on the round ones), `ElevationGrid`,
//!   `Extrusion` (spine-aligned cross-section planes, `scale`, `orientation`,
//!   caps), `IndexedLineSet` (glTF lines) and `PointSet` (glTF points).
//!   `Text` drawn with the font [`ExportOptions::font`] gives (glyph
//!   outlines triangulated, `FontStyle` size, spacing and justification,
//!   `length` and `maxExtent`; the `text` module says what is
//!   approximated), a warning without one.
//! - Appearance ([`material`] documents the mapping): `Material` as
//!   metallic-roughness: `diffuseColor` the base colour, `transparency` its
//!   alpha (blended), `emissiveColor` emissive, `shininess` roughness
//!   `1 - 0.7 shininess` (the face writer's rule), `specularColor` through
//!   `KHR_materials_specular`; no `Material` is `KHR_materials_unlit` white,
//!   as VRML draws it; lines and points unlit in their emissive colour.
//!   `ImageTexture` (PNG and JPEG embedded as they are, BMP and GIF as PNG),
//!   `PixelTexture` (as PNG), `repeatS`/`repeatT` as the sampler's wrap
//!   modes, `TextureTransform` as `KHR_texture_transform`.
//! - Scene: every `Transform` a glTF node (two or three where `center` or
//!   `scaleOrientation` need them: glTF has no pivot), `Group`, `Anchor`,
//!   `Collision`, `Billboard` (its axis in `extras`) as nodes; `Switch` its
//!   `whichChoice`; `LOD` its finest level, or every level as `MSFT_lod`
//!   ([`LodLevels::All`]). A Shape placed many times by
//!   DEF/USE is one glTF mesh used by many nodes. `Viewpoint`s become
//!   cameras, lights `KHR_lights_punctual` lights, DEF names node names,
//!   `WorldInfo` the scene's name and `extras`.
//! - Animation: each `TimeSensor` whose `fraction_changed` reaches
//!   Position- and OrientationInterpolators that drive Transforms becomes a
//!   glTF animation (`cycleInterval` seconds long, the keys mapped to time;
//!   `loop` in its `extras`); a CoordinateInterpolator that drives the
//!   points of a mesh becomes one morph target per key and a weights
//!   channel that blends neighbouring keys exactly as VRML interpolates.
//!   Each target also carries the NORMAL deltas of its key frame (the
//!   creaseAngle normals of the moved points, so the lighting follows the
//!   surface); a NormalInterpolator on the mesh's `Normal` adds its normals
//!   to the same targets (sampled at the CoordinateInterpolator's keys
//!   where its own differ, with a warning), or makes NORMAL-only targets. A
//!   ColorInterpolator on a Material's `diffuseColor` or `emissiveColor`
//!   animates the glTF material's `baseColorFactor` (its alpha kept) or
//!   `emissiveFactor` through `KHR_animation_pointer`; VRML cannot route
//!   one to a `Color` node (SFColor to MFColor), so per-vertex colours
//!   never move. What a Script or a ScalarInterpolator drives is reported,
//!   not run.
//! - H-Anim (X3D's HAnim nodes): the humanoid, joints and sites as nodes
//!   (their interpolators as channels), segments as groups, displacers as
//!   morph targets named after them, and a humanoid whose joints weigh its
//!   `skinCoord` (`skinCoordIndex`/`skinCoordWeight`) as a glTF skin
//!   (the `skin` module says how the bind pose is kept).
//!
//! # Example
//! ```
//! let text = "#VRML V2.0 utf8\nDEF B Transform { translation 0 1 0 children DEF S Shape { geometry Box { } } }\nTransform { translation 3 0 0 children USE S }\n";
//! let scene = vrml_parser::parse(text, "boxes.wrl")?.scene()?;
//! let out = vrml_gltf::export_glb(&scene, &vrml_gltf::ExportOptions::default(), &mut vrml_gltf::NoTextures)?;
//! assert_eq!(&out.bytes[0..4], b"glTF");
//! assert_eq!(out.summary.meshes, 1, "the Shape used twice is one mesh");
//! assert_eq!(out.summary.placed_triangles, 24);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod animation;
mod fields;
mod geometry;
mod glb;
pub mod material;
mod mesh;
pub mod morph;
mod skin;
mod text;

use std::collections::HashMap;

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};
use vrml_parser::{NodeId, Scene};

use fields::*;
pub use mesh::{Mode, Prim};

/// Bounds on what one export may make, checked as the output grows: a file
/// that would pass one fails with [`ExportError::Budget`] at that point,
/// before the memory is spent.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Budgets {
    /// glTF nodes (a Transform placed many times by USE is a node each time).
    pub max_nodes: usize,
    /// Vertices of all meshes together, morph targets included.
    pub max_vertices: usize,
    /// Bytes of the binary chunk (vertex data, images, animations).
    pub max_bytes: usize,
    /// Nesting of grouping nodes.
    pub max_depth: usize,
}

impl Default for Budgets {
    fn default() -> Budgets {
        Budgets {
            // 2^18, as many Shapes as the face importer places: each glTF
            // node is built as a JSON value (over a kilobyte while the
            // document is made), so 2^22 let a 1.3 KB USE doubling chain
            // take 3.6 GB and a minute before the budget spoke.
            max_nodes: 1 << 18,
            max_vertices: 1 << 25,
            max_bytes: 2 << 30,
            max_depth: 512,
        }
    }
}

/// Which levels of a `LOD` node are exported.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LodLevels {
    /// The first (finest) level only: what every glTF viewer shows.
    #[default]
    Finest,
    /// Every level: the first as the LOD node's child, the others as the
    /// lower levels of `MSFT_lod` (nodes outside the scene tree, listed in
    /// the extension's `ids`; VRML's `range` in the node's `extras`).
    /// Viewers without `MSFT_lod` show the first level.
    All,
}

/// How to export.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExportOptions {
    /// Segments round a Sphere, Cylinder or Cone (rings of a Sphere too).
    pub segments: u32,
    /// The bounds.
    pub budgets: Budgets,
    /// Which LOD levels.
    pub lod: LodLevels,
    /// `Some(prefix)`: images are not embedded but named `prefix0.png`,
    /// `prefix1.jpg`, ... (the prefix made a safe file name,
    /// [`material::safe_file_prefix`]) and handed back in
    /// [`Export::images`] for the caller to write beside the GLB.
    pub external_images: Option<String>,
    /// A TrueType or OpenType font's bytes to draw `Text` with (every
    /// `family` and `style` alike); without one, Text is left out with a
    /// warning.
    pub font: Option<std::sync::Arc<[u8]>>,
}

impl Default for ExportOptions {
    fn default() -> ExportOptions {
        ExportOptions {
            segments: 16,
            budgets: Budgets::default(),
            lod: LodLevels::Finest,
            external_images: None,
            font: None,
        }
    }
}

/// An image for a file beside the GLB ([`ExportOptions::external_images`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExternalImage {
    /// Its file name, as the GLB's `images[i].uri` names it: a plain file
    /// name (no folder), letters, digits, `.`, `_` and `-` only.
    pub name: String,
    /// Its bytes (PNG or JPEG).
    pub bytes: Vec<u8>,
}

/// Why a scene could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The scene would make more than a budget allows.
    #[error("{at}: the scene would make more than {limit} {what} (ExportOptions::budgets)")]
    Budget {
        /// What ran over (`"glTF nodes"`, `"vertices"`, ...).
        what: &'static str,
        /// The budget.
        limit: usize,
        /// The node where it ran over.
        at: String,
    },
    /// The grouping nodes nest deeper than the budget (a USE inside its own DEF?).
    #[error("{at}: grouping nodes nested more than {limit} deep")]
    TooDeep {
        /// The budget.
        limit: usize,
        /// The node where it ran over.
        at: String,
    },
    /// GLB sizes are 32-bit.
    #[error("the GLB would be {0} bytes, more than the format's 4 GiB limit")]
    TooLarge(u64),
    /// Serialising the glTF JSON failed.
    #[error("could not serialise the glTF JSON")]
    Json(#[source] serde_json::Error),
}

/// Loads the bytes an `ImageTexture` url names.
pub trait TextureLoader {
    /// The file's bytes, or why it cannot be read (said in a warning; the
    /// surface then shows its material's colour).
    fn load(&mut self, url: &str) -> Result<Vec<u8>, String>;
}

impl<F: FnMut(&str) -> Result<Vec<u8>, String>> TextureLoader for F {
    fn load(&mut self, url: &str) -> Result<Vec<u8>, String> {
        self(url)
    }
}

/// A loader that loads nothing: image textures are left out with a warning.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTextures;

impl TextureLoader for NoTextures {
    fn load(&mut self, _url: &str) -> Result<Vec<u8>, String> {
        Err("no texture files are read in this export".into())
    }
}

/// What an export made.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// glTF meshes (a Shape used many times counts once).
    pub meshes: usize,
    /// glTF nodes.
    pub nodes: usize,
    /// Nodes that place a mesh.
    pub placed_meshes: usize,
    /// Triangles of the meshes, each counted once.
    pub triangles: usize,
    /// Triangles as drawn: each mesh's triangles times its placements.
    pub placed_triangles: usize,
    /// Line segments and points, as drawn.
    pub placed_lines: usize,
    /// Points as drawn.
    pub placed_points: usize,
    /// Vertices of the meshes, each counted once.
    pub vertices: usize,
    /// Materials.
    pub materials: usize,
    /// Embedded images.
    pub images: usize,
    /// Cameras (from Viewpoints).
    pub cameras: usize,
    /// Lights.
    pub lights: usize,
    /// Animations (one per TimeSensor that drives something exported).
    pub animations: usize,
    /// Morph targets over all meshes.
    pub morph_targets: usize,
    /// The bounding box of the placed triangle meshes in world space (each
    /// mesh's box, its 8 corners placed), `None` for a scene without any.
    pub bounds: Option<([f32; 3], [f32; 3])>,
}

/// The exported file and what it holds.
#[derive(Clone, Debug)]
pub struct Export {
    /// The GLB.
    pub bytes: Vec<u8>,
    /// What it holds.
    pub summary: Summary,
    /// What was left out or approximated, one line each.
    pub warnings: Vec<String>,
    /// The images to write beside the GLB (empty unless
    /// [`ExportOptions::external_images`] asks for them).
    pub images: Vec<ExternalImage>,
}

/// How messages name a scene node: its type and DEF name.
pub(crate) fn label(scene: &Scene, id: NodeId) -> String {
    let n = scene.node(id);
    match (&n.def, &n.proto) {
        (Some(d), Some(p)) => format!("{} {d} (PROTO {p})", n.type_name),
        (Some(d), None) => format!("{} {d}", n.type_name),
        (None, Some(p)) => format!("{} (PROTO {p})", n.type_name),
        (None, None) => format!("{} (node {})", n.type_name, id.0),
    }
}

/// A Transform as placed in glTF: the node that carries its translation
/// and rotation, the one that carries its scale, and the offset its
/// `center` adds to the translation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Placed {
    pub outer: usize,
    pub scale: usize,
    pub center: Vec3,
    /// The innermost node (its children's parent) and its world matrix
    /// as the file places it: a joint of a glTF skin.
    pub inner: usize,
    pub world: Mat4,
}

/// The accessors of one geometry node, written once however many Shapes use it.
#[derive(Clone, Debug)]
struct Written {
    attributes: Value,
    indices: usize,
    mode: Mode,
    double_sided: bool,
    has_colors: bool,
    triangles: usize,
    segments: usize,
    bounds: Option<(Vec3, Vec3)>,
    targets: Vec<Value>,
    target_names: Vec<String>,
    morph: Option<NodeId>,
    /// The skinned Coordinate (a humanoid's `skinCoord`) its points are.
    skin: Option<NodeId>,
}

pub(crate) struct Exporter<'a> {
    pub scene: &'a Scene,
    /// What [`export_glb_owned`] took out of the scene for the meshes.
    lent: Option<&'a geometry::Lent>,
    pub options: &'a ExportOptions,
    pub loader: &'a mut dyn TextureLoader,
    pub doc: glb::Doc,
    pub warnings: Vec<String>,
    pub summary: Summary,
    written: HashMap<(NodeId, bool), Option<Written>>,
    shape_meshes: HashMap<NodeId, Option<(usize, usize)>>,
    pub materials: HashMap<(Option<NodeId>, material::Variant), usize>,
    pub textures: HashMap<NodeId, Option<(usize, u8)>>,
    pub samplers: HashMap<(bool, bool), usize>,
    pub transforms: HashMap<NodeId, Vec<Placed>>,
    /// glTF mesh -> the nodes that place it.
    pub mesh_nodes: HashMap<usize, Vec<usize>>,
    /// glTF mesh -> (the CoordinateInterpolator its targets come from, how many).
    pub mesh_morphs: Vec<(usize, NodeId, usize)>,
    /// Coordinate node -> the CoordinateInterpolator that drives it.
    pub coord_interps: HashMap<NodeId, NodeId>,
    /// Normal node -> the NormalInterpolator that drives it.
    pub normal_interps: HashMap<NodeId, NodeId>,
    /// Interpolator -> the TimeSensor that drives it.
    pub clocks: HashMap<NodeId, NodeId>,
    /// The glTF materials made from VRML Materials.
    pub material_sources: Vec<material::MaterialSource>,
    /// The HAnimDisplacers that move each Coordinate node (a segment's `coord`, or the
    /// humanoid's `skinCoord` for the displacers of its joints).
    pub coord_displacers: HashMap<NodeId, Vec<NodeId>>,
    /// Skinned Coordinate node -> its joints and weights.
    pub(crate) skins: HashMap<NodeId, skin::SkinSource>,
    /// Skinned Coordinate node -> its glTF skin.
    pub skin_index: HashMap<NodeId, usize>,
    /// Nodes placed at the scene's root whatever their VRML parent (skinned meshes).
    pub extra_roots: Vec<usize>,
    /// Images for files beside the GLB, and their bytes.
    pub images: Vec<ExternalImage>,
    pub external_bytes: usize,
    vertices: usize,
    world_info: Option<NodeId>,
    reported: std::collections::HashSet<String>,
}

/// Exports `scene` as GLB (see the [crate docs](crate) for what becomes what).
pub fn export_glb(
    scene: &Scene,
    options: &ExportOptions,
    loader: &mut dyn TextureLoader,
) -> Result<Export, ExportError> {
    export(scene, options, loader, None)
}

/// Exports `scene` as GLB, the same GLB as [`export_glb`], taking the scene
/// for a caller that has no further use for it: the large arrays of an
/// IndexedFaceSet that nothing else refers to (its `coordIndex`, its
/// Coordinate's points) become the mesh's own buffers rather than being
/// copied, so a large mesh is not held twice while it is converted.
pub fn export_glb_owned(
    mut scene: Scene,
    options: &ExportOptions,
    loader: &mut dyn TextureLoader,
) -> Result<Export, ExportError> {
    let displaced = displacers(&scene);
    let lent = geometry::Lent::take(&mut scene, &displaced);
    export(&scene, options, loader, Some(&lent))
}

fn export(
    scene: &Scene,
    options: &ExportOptions,
    loader: &mut dyn TextureLoader,
    lent: Option<&geometry::Lent>,
) -> Result<Export, ExportError> {
    let mut ex = Exporter {
        scene,
        lent,
        options,
        loader,
        doc: glb::Doc {
            max_bytes: options.budgets.max_bytes,
            ..glb::Doc::default()
        },
        warnings: Vec::new(),
        summary: Summary::default(),
        written: HashMap::new(),
        shape_meshes: HashMap::new(),
        materials: HashMap::new(),
        textures: HashMap::new(),
        samplers: HashMap::new(),
        transforms: HashMap::new(),
        mesh_nodes: HashMap::new(),
        mesh_morphs: Vec::new(),
        coord_interps: animation::interpolators_into(
            scene,
            "CoordinateInterpolator",
            "Coordinate",
            "point",
        ),
        normal_interps: animation::interpolators_into(
            scene,
            "NormalInterpolator",
            "Normal",
            "vector",
        ),
        clocks: animation::clocks(scene),
        material_sources: Vec::new(),
        skins: HashMap::new(),
        skin_index: HashMap::new(),
        extra_roots: Vec::new(),
        images: Vec::new(),
        external_bytes: 0,
        coord_displacers: displacers(scene),
        vertices: 0,
        world_info: None,
        reported: Default::default(),
    };
    let mut skin_warnings = Vec::new();
    ex.skins = skin::sources(scene, &mut skin_warnings);
    for w in skin_warnings {
        ex.warn_once(w);
    }
    let mut roots = Vec::new();
    for &r in &scene.roots {
        if let Some(n) = ex.node(r, 0, Mat4::IDENTITY)? {
            roots.push(n);
        }
    }
    roots.append(&mut ex.extra_roots);
    animation::export(&mut ex)?;
    ex.finish(roots)
}

impl Exporter<'_> {
    pub(crate) fn warn_once(&mut self, text: String) {
        if self.reported.insert(text.clone()) {
            self.warnings.push(text);
        }
    }

    fn push_node(&mut self, node: Value, at: NodeId) -> Result<usize, ExportError> {
        if self.doc.nodes.len() >= self.options.budgets.max_nodes {
            return Err(ExportError::Budget {
                what: "glTF nodes",
                limit: self.options.budgets.max_nodes,
                at: label(self.scene, at),
            });
        }
        self.doc.nodes.push(node);
        Ok(self.doc.nodes.len() - 1)
    }

    fn add_children(&mut self, parent: usize, children: Vec<usize>) {
        if !children.is_empty() {
            self.doc.nodes[parent]["children"] = json!(children);
        }
    }

    fn named(&self, id: NodeId) -> Value {
        let n = self.scene.node(id);
        let mut v = json!({});
        if let Some(d) = &n.def {
            v["name"] = json!(d);
        } else if hanim(self.scene, id).is_some() {
            // H-Anim names joints, segments and sites by their `name` field (`l_knee`).
            if let Some(name) =
                string(&hanim_node(self.scene, id), "name").filter(|s| !s.is_empty())
            {
                v["name"] = json!(name);
            }
        }
        if let Some(p) = &n.proto {
            v["extras"] = json!({"proto": p});
        }
        v
    }

    fn children(
        &mut self,
        ids: &[NodeId],
        depth: usize,
        world: Mat4,
    ) -> Result<Vec<usize>, ExportError> {
        let mut out = Vec::new();
        for &c in ids {
            // The walk recurses once per nesting level (up to `max_depth`); a
            // deep but legal scene must not overflow a small thread stack, so
            // the stack grows on the heap as it is needed.
            let placed =
                stacker::maybe_grow(64 * 1024, 1024 * 1024, || self.node(c, depth + 1, world))?;
            if let Some(n) = placed {
                out.push(n);
            }
        }
        Ok(out)
    }

    /// One scene node as a glTF node (with its subtree), or `None` when it
    /// draws nothing glTF holds.
    fn node(
        &mut self,
        id: NodeId,
        depth: usize,
        world: Mat4,
    ) -> Result<Option<usize>, ExportError> {
        if depth > self.options.budgets.max_depth {
            return Err(ExportError::TooDeep {
                limit: self.options.budgets.max_depth,
                at: label(self.scene, id),
            });
        }
        let scene = self.scene;
        let n = scene.node(id);
        match n.type_name.as_str() {
            // H-Anim (ISO/IEC 19774, X3D's native nodes): the humanoid, its joints and
            // sites transform like a Transform (same fields), so the joint hierarchy
            // becomes glTF nodes; segments group their geometry; HAnimDisplacers are
            // morph targets of the meshes on the points they move (`displacer_targets`).
            // A skin weighed by its joints is a glTF skin (`skin`), at the scene's root.
            "Transform" | "HAnimHumanoid" | "HAnimJoint" | "HAnimSite" => {
                self.transform(id, depth, world).map(Some)
            }
            "Group" | "Anchor" | "Collision" | "Billboard" | "StaticGroup" | "HAnimSegment" => {
                let mut v = self.named(id);
                if n.type_name == "Billboard" {
                    let axis = vec3_or(n, "axisOfRotation", Vec3::Y);
                    v["extras"]["billboardAxisOfRotation"] = json!(axis.to_array());
                }
                if n.type_name == "Anchor" {
                    v["extras"]["anchorUrl"] = json!(strings(n, "url"));
                }
                let at = self.push_node(v, id)?;
                let kids = self.children(nodes(n, "children"), depth, world)?;
                self.add_children(at, kids);
                Ok(Some(at))
            }
            "Switch" => {
                let choice = if n.field("choice").is_some() {
                    nodes(n, "choice")
                } else {
                    nodes(n, "children")
                };
                let which = i32_or(n, "whichChoice", -1);
                let v = self.named(id);
                let at = self.push_node(v, id)?;
                if let Some(&c) = usize::try_from(which).ok().and_then(|w| choice.get(w)) {
                    let kids = self.children(&[c], depth, world)?;
                    self.add_children(at, kids);
                }
                Ok(Some(at))
            }
            "LOD" => {
                let levels = if n.field("level").is_some() {
                    nodes(n, "level")
                } else {
                    nodes(n, "children")
                };
                let mut v = self.named(id);
                let range = floats(n, "range");
                if !range.is_empty() {
                    v["extras"]["lodRange"] = json!(range);
                }
                let at = self.push_node(v, id)?;
                if let Some(&first) = levels.first() {
                    let kids = self.children(&[first], depth, world)?;
                    self.add_children(at, kids);
                }
                if self.options.lod == LodLevels::All && levels.len() > 1 {
                    // MSFT_lod: each lower level is a node of its own,
                    // outside the scene tree, that stands in for the LOD
                    // node (and so its first level) when the viewer picks it.
                    let mut ids = Vec::new();
                    for (k, &level) in levels.iter().enumerate().skip(1) {
                        let mut lv = json!({});
                        if let Some(d) = &n.def {
                            lv["name"] = json!(format!("{d}_level{k}"));
                        }
                        let alt = self.push_node(lv, id)?;
                        let kids = self.children(&[level], depth, world)?;
                        self.add_children(alt, kids);
                        ids.push(alt);
                    }
                    self.doc.nodes[at]["extensions"] = json!({"MSFT_lod": {"ids": ids}});
                    self.doc.extensions_used.insert("MSFT_lod");
                }
                Ok(Some(at))
            }
            "Shape" => self.shape(id, world),
            "Viewpoint" => {
                let mut v = self.named(id);
                if let Some(d) = string(n, "description").filter(|d| !d.is_empty()) {
                    v["name"] = json!(d);
                }
                v["translation"] = json!(vec3_or(n, "position", Vec3::new(0., 0., 10.)).to_array());
                v["rotation"] = json!(rotation_or_identity(n, "orientation").to_array());
                let fov = f32_or(n, "fieldOfView", std::f32::consts::FRAC_PI_4);
                let fov = if fov > 0.0 && fov < std::f32::consts::PI {
                    fov
                } else {
                    std::f32::consts::FRAC_PI_4
                };
                self.doc.cameras.push(json!({
                    "type": "perspective",
                    "perspective": {"yfov": fov, "znear": 0.1},
                }));
                v["camera"] = json!(self.doc.cameras.len() - 1);
                self.summary.cameras += 1;
                self.push_node(v, id).map(Some)
            }
            "DirectionalLight" | "PointLight" | "SpotLight" => self.light(id),
            "WorldInfo" => {
                self.world_info.get_or_insert(id);
                Ok(None)
            }
            // A resolved Inline (`Document::resolve`) holds its file's roots
            // in `children`: a group node, so the inlined part keeps its own
            // hierarchy and can be found by the url it came from.
            "Inline" => {
                if n.field("children").is_none() {
                    self.warn_once(format!(
                        "{}: Inline {:?} is left out (its file was not loaded)",
                        label(scene, id),
                        strings(n, "url")
                    ));
                    return Ok(None);
                }
                let mut v = self.named(id);
                v["extras"]["inlineUrl"] = json!(strings(n, "url"));
                let at = self.push_node(v, id)?;
                let kids = self.children(nodes(n, "children"), depth, world)?;
                self.add_children(at, kids);
                Ok(Some(at))
            }
            // Nodes that draw nothing glTF holds (their effect, if any, is
            // reported where it matters: interpolators in the animations).
            "TimeSensor"
            | "PositionInterpolator"
            | "OrientationInterpolator"
            | "ScalarInterpolator"
            | "CoordinateInterpolator"
            | "NormalInterpolator"
            | "ColorInterpolator"
            | "NavigationInfo"
            | "TouchSensor"
            | "ProximitySensor"
            | "VisibilitySensor"
            | "PlaneSensor"
            | "SphereSensor"
            | "CylinderSensor"
            | "Script"
            | "Sound"
            | "AudioClip"
            | "Background"
            | "Fog" => Ok(None),
            other => {
                self.warn_once(format!("{other}: this node type is not converted"));
                Ok(None)
            }
        }
    }

    fn transform(&mut self, id: NodeId, depth: usize, world: Mat4) -> Result<usize, ExportError> {
        let n = self.scene.node(id);
        let t = vec3_or(n, "translation", Vec3::ZERO);
        let r = rotation_or_identity(n, "rotation");
        let s = vec3_or(n, "scale", Vec3::ONE);
        let c = vec3_or(n, "center", Vec3::ZERO);
        let so = rotation_or_identity(n, "scaleOrientation");
        let has_so = so.angle_between(Quat::IDENTITY).abs() > 1e-7 && s != Vec3::ONE;
        let local = Mat4::from_translation(t + c)
            * Mat4::from_quat(r)
            * Mat4::from_quat(so)
            * Mat4::from_scale(s)
            * Mat4::from_quat(so.inverse())
            * Mat4::from_translation(-c);
        let mut v = self.named(id);
        v["translation"] = json!((t + c).to_array());
        v["rotation"] = json!(r.to_array());
        let outer = self.push_node(v, id)?;
        let mut inner = outer;
        let mut scale_node = outer;
        if has_so {
            scale_node = self.push_node(
                json!({"rotation": so.to_array(), "scale": s.to_array()}),
                id,
            )?;
            self.add_children(outer, vec![scale_node]);
            inner = scale_node;
        } else {
            self.doc.nodes[outer]["scale"] = json!(s.to_array());
        }
        if c != Vec3::ZERO || has_so {
            let back = so.inverse();
            let pivot = self.push_node(
                json!({"rotation": back.to_array(), "translation": (back * -c).to_array()}),
                id,
            )?;
            self.add_children(inner, vec![pivot]);
            inner = pivot;
        }
        self.transforms.entry(id).or_default().push(Placed {
            outer,
            scale: scale_node,
            center: c,
            inner,
            world: world * local,
        });
        let ids: Vec<NodeId> = if n.type_name == "HAnimHumanoid" {
            // The skeleton's joints, then the skin's Shapes (in the bind pose).
            nodes(n, "skeleton")
                .iter()
                .chain(nodes(n, "skin"))
                .copied()
                .collect()
        } else {
            nodes(n, "children").to_vec()
        };
        let kids = self.children(&ids, depth, world * local)?;
        self.add_children(inner, kids);
        Ok(outer)
    }

    fn light(&mut self, id: NodeId) -> Result<Option<usize>, ExportError> {
        let n = self.scene.node(id);
        if !bool_or(n, "on", true) {
            return Ok(None);
        }
        let color = vec3_or(n, "color", Vec3::ONE).clamp(Vec3::ZERO, Vec3::ONE);
        let intensity = f32_or(n, "intensity", 1.0).max(0.0);
        let mut light = json!({"color": color.to_array(), "intensity": intensity});
        let mut v = self.named(id);
        if let Some(name) = &n.def {
            light["name"] = json!(name);
        }
        let aim = |v: &mut Value, dir: Vec3| {
            let d = dir.normalize_or_zero();
            let q = if d == Vec3::ZERO {
                Quat::IDENTITY
            } else {
                Quat::from_rotation_arc(-Vec3::Z, d)
            };
            v["rotation"] = json!(q.normalize().to_array());
        };
        match n.type_name.as_str() {
            "DirectionalLight" => {
                light["type"] = json!("directional");
                aim(&mut v, vec3_or(n, "direction", -Vec3::Z));
            }
            "PointLight" => {
                light["type"] = json!("point");
                v["translation"] = json!(vec3_or(n, "location", Vec3::ZERO).to_array());
                let range = f32_or(n, "radius", 100.0);
                if range > 0.0 {
                    light["range"] = json!(range);
                }
            }
            _ => {
                light["type"] = json!("spot");
                v["translation"] = json!(vec3_or(n, "location", Vec3::ZERO).to_array());
                aim(&mut v, vec3_or(n, "direction", -Vec3::Z));
                let half = std::f32::consts::FRAC_PI_2;
                let outer = f32_or(n, "cutOffAngle", std::f32::consts::FRAC_PI_4).clamp(1e-4, half);
                let inner = f32_or(n, "beamWidth", half).clamp(0.0, outer * 0.999);
                light["spot"] = json!({"innerConeAngle": inner, "outerConeAngle": outer});
                let range = f32_or(n, "radius", 100.0);
                if range > 0.0 {
                    light["range"] = json!(range);
                }
            }
        }
        self.doc.lights.push(light);
        self.doc.extensions_used.insert("KHR_lights_punctual");
        v["extensions"] = json!({"KHR_lights_punctual": {"light": self.doc.lights.len() - 1}});
        self.summary.lights += 1;
        self.push_node(v, id).map(Some)
    }

    fn shape(&mut self, id: NodeId, world: Mat4) -> Result<Option<usize>, ExportError> {
        let mesh = match self.shape_meshes.get(&id) {
            Some(m) => *m,
            None => {
                let m = self.shape_mesh(id)?;
                self.shape_meshes.insert(id, m);
                m
            }
        };
        let Some((mesh, written_key)) = mesh else {
            return Ok(None);
        };
        let geometry = node(self.scene.node(id), "geometry");
        let skinned = geometry
            .and_then(|g| self.written.get(&(g, written_key == 1)).cloned().flatten())
            .and_then(|w| w.skin);
        let skin = match skinned {
            Some(coord) => self.skin_of(coord)?,
            None => None,
        };
        let mut v = self.named(id);
        v["mesh"] = json!(mesh);
        if let Some(s) = skin {
            v["skin"] = json!(s);
        }
        let at = self.push_node(v, id)?;
        self.mesh_nodes.entry(mesh).or_default().push(at);
        self.summary.placed_meshes += 1;
        if let Some(w) =
            geometry.and_then(|g| self.written.get(&(g, written_key == 1)).cloned().flatten())
        {
            self.summary.placed_triangles += w.triangles;
            match w.mode {
                Mode::Lines => self.summary.placed_lines += w.segments,
                Mode::Points => self.summary.placed_points += w.segments,
                Mode::Triangles => {}
            }
            if let (Some((lo, hi)), Mode::Triangles) = (w.bounds, w.mode) {
                let mut b = self
                    .summary
                    .bounds
                    .map(|(l, h)| (Vec3::from(l), Vec3::from(h)));
                for k in 0..8 {
                    let p = Vec3::new(
                        if k & 1 == 0 { lo.x } else { hi.x },
                        if k & 2 == 0 { lo.y } else { hi.y },
                        if k & 4 == 0 { lo.z } else { hi.z },
                    );
                    let q = world.transform_point3(p);
                    b = Some(match b {
                        Some((l, h)) => (l.min(q), h.max(q)),
                        None => (q, q),
                    });
                }
                self.summary.bounds = b.map(|(l, h)| (l.to_array(), h.to_array()));
            }
        }
        if skin.is_some() {
            // A skinned mesh's node is a root: glTF ignores its parents'
            // transforms (the inverse bind matrices hold the humanoid's).
            self.extra_roots.push(at);
            return Ok(None);
        }
        Ok(Some(at))
    }

    /// The glTF mesh of a Shape (written once), and whether its geometry was
    /// built textured (1) or not (0).
    fn shape_mesh(&mut self, id: NodeId) -> Result<Option<(usize, usize)>, ExportError> {
        let scene = self.scene;
        let n = scene.node(id);
        let Some(g) = node(n, "geometry") else {
            return Ok(None);
        };
        let appearance = node(n, "appearance");
        let texture = appearance.and_then(|a| node(scene.node(a), "texture"));
        let textured = texture.is_some_and(|t| {
            matches!(
                scene.node(t).type_name.as_str(),
                "ImageTexture" | "PixelTexture"
            )
        });
        let written = match self.written.get(&(g, textured)) {
            Some(w) => w.clone(),
            None => {
                let w = self.write_geometry(g, textured)?;
                self.written.insert((g, textured), w.clone());
                w
            }
        };
        let Some(w) = written else {
            return Ok(None);
        };
        let variant = material::Variant {
            mode: w.mode,
            colors: w.has_colors,
            double_sided: w.double_sided,
        };
        let material = self.material(appearance, variant)?;
        let mut prim = json!({
            "attributes": w.attributes,
            "indices": w.indices,
            "material": material,
            "mode": match w.mode { Mode::Points => 0, Mode::Lines => 1, Mode::Triangles => 4 },
        });
        let mut mesh = self.named(id);
        if !w.targets.is_empty() {
            prim["targets"] = json!(w.targets);
            mesh["weights"] = json!(vec![0.0; w.targets.len()]);
            mesh["extras"]["targetNames"] = json!(w.target_names);
        }
        mesh["primitives"] = json!([prim]);
        self.doc.meshes.push(mesh);
        let index = self.doc.meshes.len() - 1;
        if let Some(interp) = w.morph {
            self.mesh_morphs.push((index, interp, w.targets.len()));
        }
        self.summary.meshes += 1;
        self.summary.triangles += w.triangles;
        self.summary.morph_targets += w.targets.len();
        Ok(Some((index, usize::from(textured))))
    }

    fn write_geometry(
        &mut self,
        g: NodeId,
        textured: bool,
    ) -> Result<Option<Written>, ExportError> {
        let left = self
            .options
            .budgets
            .max_vertices
            .saturating_sub(self.vertices);
        let gn = self.scene.node(g);
        let animated = node(gn, "coord").is_some_and(|c| self.coord_interps.contains_key(&c))
            || node(gn, "normal").is_some_and(|c| self.normal_interps.contains_key(&c));
        let cx = geometry::GeometryCtx {
            scene: self.scene,
            textured,
            segments: self.options.segments,
            max_vertices: left,
            keep_mesh: animated,
            font: self.options.font.as_deref(),
            lent: self.lent,
        };
        let mut warnings = Vec::new();
        let built = geometry::build(&cx, g, &mut warnings);
        for w in warnings {
            self.warn_once(w);
        }
        let Some(prim) = built? else {
            return Ok(None);
        };
        if prim.indices.is_empty() || prim.positions.is_empty() {
            return Ok(None);
        }
        if !prim.positions.iter().all(|p| p.is_finite()) {
            self.warn_once(format!(
                "{}: left out: a coordinate is not a finite number",
                label(self.scene, g)
            ));
            return Ok(None);
        }
        self.count_vertices(prim.positions.len(), g)?;
        let d = &mut self.doc;
        let mut attributes =
            json!({"POSITION": d.vec3(&prim.positions, Some(glb::ARRAY_BUFFER), true)?});
        if prim.mode == Mode::Triangles {
            attributes["NORMAL"] = json!(d.vec3(&prim.normals, Some(glb::ARRAY_BUFFER), false)?);
        }
        if !prim.colors.is_empty() {
            let c: Vec<Vec3> = prim
                .colors
                .iter()
                .map(|c| c.clamp(Vec3::ZERO, Vec3::ONE))
                .collect();
            attributes["COLOR_0"] = json!(d.vec3(&c, Some(glb::ARRAY_BUFFER), false)?);
        }
        if !prim.uvs.is_empty() {
            attributes["TEXCOORD_0"] = json!(d.vec2(&prim.uvs, Some(glb::ARRAY_BUFFER))?);
        }
        let indices = d.indices(&prim.indices)?;
        let skinned = match node(self.scene.node(g), "coord") {
            Some(c) if prim.mode == Mode::Triangles => self
                .skin_attributes(c, &prim.source_point, &mut attributes)?
                .then_some(c),
            _ => None,
        };
        let (lo, hi) = glb::bounds3(&prim.positions);
        let mut w = Written {
            attributes,
            indices,
            mode: prim.mode,
            double_sided: prim.double_sided,
            has_colors: !prim.colors.is_empty(),
            triangles: prim.triangles(),
            segments: match prim.mode {
                Mode::Lines => prim.indices.len() / 2,
                Mode::Points => prim.indices.len(),
                Mode::Triangles => 0,
            },
            bounds: Some((Vec3::from(lo), Vec3::from(hi))),
            targets: Vec::new(),
            target_names: Vec::new(),
            morph: None,
            skin: skinned,
        };
        self.morph_targets(g, &prim, &mut w)?;
        Ok(Some(w))
    }

    fn count_vertices(&mut self, more: usize, at: NodeId) -> Result<(), ExportError> {
        self.vertices += more;
        if self.vertices > self.options.budgets.max_vertices {
            return Err(ExportError::Budget {
                what: "vertices",
                limit: self.options.budgets.max_vertices,
                at: label(self.scene, at),
            });
        }
        self.summary.vertices += more;
        Ok(())
    }

    /// One morph target per key of the interpolators that animate the
    /// geometry: a CoordinateInterpolator's points (POSITION deltas, and the
    /// NORMAL deltas of the normals each key frame has by the creaseAngle
    /// rule) and a NormalInterpolator's normals (NORMAL deltas). The first
    /// of them leads: its keys and TimeSensor are the targets'; the other,
    /// on a different TimeSensor, is left out with a warning, or, with other
    /// keys, sampled at the lead's keys. (A ColorInterpolator's SFColor
    /// cannot reach a Color node's MFColor, so per-vertex colours never
    /// move in VRML; a Material's colours do, `animation`.)
    fn morph_targets(
        &mut self,
        g: NodeId,
        prim: &Prim,
        w: &mut Written,
    ) -> Result<(), ExportError> {
        let scene = self.scene;
        let gn = scene.node(g);
        let coord = node(gn, "coord");
        let mut coord_i = coord.and_then(|c| self.coord_interps.get(&c).copied());
        let normal_node = node(gn, "normal");
        let mut normal_i = normal_node.and_then(|c| self.normal_interps.get(&c).copied());
        let Some(lead) = coord_i.or(normal_i) else {
            return match coord {
                Some(c) => self.displacer_targets(c, prim, w),
                None => Ok(()),
            };
        };
        // What each interpolator animates, how many values a key holds.
        let counts = [
            coord.map_or(0, |c| vec3s(scene.node(c), "point").len()),
            normal_node.map_or(0, |c| vec3s(scene.node(c), "vector").len()),
        ];
        let lead_keys = floats(scene.node(lead), "key").to_vec();
        let lead_clock = self.clocks.get(&lead).copied();
        let poly = prim.poly.is_some();
        for (slot, which) in [&mut coord_i, &mut normal_i].into_iter().enumerate() {
            let Some(interp) = *which else { continue };
            let i = scene.node(interp);
            let keys = floats(i, "key");
            let values = vec3s(i, "keyValue");
            let why =
                if keys.is_empty() || counts[slot] == 0 || values.len() < keys.len() * counts[slot]
                {
                    Some(format!(
                        "{} keys need {} keyValues for {} values, it has {}",
                        keys.len(),
                        keys.len() * counts[slot],
                        counts[slot],
                        values.len()
                    ))
                } else if interp != lead && self.clocks.get(&interp).copied() != lead_clock {
                    Some(format!(
                        "another TimeSensor than {}'s drives it",
                        label(scene, lead)
                    ))
                } else if slot > 0 && !poly {
                    Some(format!(
                        "{}: normals are animated on IndexedFaceSets only",
                        label(scene, g)
                    ))
                } else {
                    None
                };
            if let Some(why) = why {
                self.warn_once(format!("{}: not animated: {why}", label(scene, interp)));
                *which = None;
                continue;
            }
            if interp != lead && keys != lead_keys.as_slice() {
                self.warn_once(format!(
                    "{}: its keys differ from {}'s; sampled at those keys",
                    label(scene, interp),
                    label(scene, lead)
                ));
            }
        }
        let Some(lead) = coord_i.or(normal_i) else {
            return Ok(());
        };
        let keys = floats(scene.node(lead), "key").to_vec();
        let frame_of = |interp: Option<NodeId>, slot: usize, k: usize| -> Option<Vec<Vec3>> {
            let i = scene.node(interp?);
            let own = floats(i, "key");
            let values = vec3s(i, "keyValue");
            let count = counts[slot];
            if own == keys.as_slice() {
                Some(
                    values[k * count..(k + 1) * count]
                        .iter()
                        .map(|&p| Vec3::from(p))
                        .collect(),
                )
            } else {
                Some(animation::sample(own, values, count, keys[k]))
            }
        };
        self.count_vertices(keys.len() * prim.positions.len(), lead)?;
        let name = scene
            .node(lead)
            .def
            .clone()
            .unwrap_or_else(|| scene.node(lead).type_name.clone());
        let mut targets = Vec::with_capacity(keys.len());
        let mut rings = None;
        for k in 0..keys.len() {
            let points = frame_of(coord_i, 0, k);
            let normal_values = frame_of(normal_i, 1, k);
            let deltas = match &points {
                Some(frame) => morph::deltas(&prim.positions, frame, &prim.source_point),
                None => Vec::new(),
            };
            let normal_deltas = if prim.mode == Mode::Triangles {
                mesh::frame_normals(
                    prim,
                    points.as_deref(),
                    normal_values.as_deref(),
                    &mut rings,
                )
                .map(|normals| morph::vertex_deltas(&prim.normals, &normals))
                .unwrap_or_default()
            } else {
                Vec::new()
            };
            targets.push(morph::MorphTarget {
                name: format!("{name}@{k}"),
                deltas,
                normal_deltas,
            });
        }
        let which = morph::TargetAttributes {
            position: coord_i.is_some(),
            normal: targets.iter().any(|t| !t.normal_deltas.is_empty()),
        };
        if !(which.position || which.normal) {
            return Ok(());
        }
        for target in targets {
            w.targets.push(morph::write_target(
                &mut self.doc,
                prim.positions.len(),
                &target,
                which,
            )?);
            w.target_names.push(target.name);
        }
        w.morph = Some(lead);
        Ok(())
    }

    /// One morph target per HAnimDisplacer of the geometry's points (ISO/IEC 19774: the
    /// displacements of the points `coordIndex` names), named after the displacer (for
    /// faces the feature names, `l_eyebrow_raiser`...); weight 0 in the bind pose.
    fn displacer_targets(
        &mut self,
        coord: NodeId,
        prim: &Prim,
        w: &mut Written,
    ) -> Result<(), ExportError> {
        let scene = self.scene;
        let Some(list) = self.coord_displacers.get(&coord).cloned() else {
            return Ok(());
        };
        let points = vec3s(scene.node(coord), "point");
        self.count_vertices(list.len() * prim.positions.len(), coord)?;
        for d in list {
            let n = hanim_node(scene, d);
            let n = n.as_ref();
            let index = ints(n, "coordIndex");
            let moves = vec3s(n, "displacements");
            let mut frame: Vec<Vec3> = points.iter().map(|&p| Vec3::from(p)).collect();
            for (&i, &m) in index.iter().zip(moves) {
                if let Some(p) = usize::try_from(i).ok().and_then(|i| frame.get_mut(i)) {
                    *p += Vec3::from(m);
                }
            }
            if index.len() != moves.len() {
                self.warn_once(format!(
                    "{}: {} coordIndex entries but {} displacements; the extra ones are left out",
                    label(scene, d),
                    index.len(),
                    moves.len()
                ));
            }
            let name = string(n, "name")
                .filter(|s| !s.is_empty())
                .or_else(|| n.def.clone())
                .unwrap_or_else(|| format!("displacer{}", w.targets.len()));
            let target = morph::MorphTarget {
                name,
                deltas: morph::deltas(&prim.positions, &frame, &prim.source_point),
                normal_deltas: Vec::new(),
            };
            let which = morph::TargetAttributes {
                position: true,
                normal: false,
            };
            w.targets.push(morph::write_target(
                &mut self.doc,
                prim.positions.len(),
                &target,
                which,
            )?);
            w.target_names.push(target.name);
        }
        Ok(())
    }

    fn finish(mut self, roots: Vec<usize>) -> Result<Export, ExportError> {
        let no_nodes = roots.is_empty();
        let mut scene = json!({"nodes": roots});
        let mut asset = json!({"version": "2.0", "generator": concat!("facekit vrml-gltf ", env!("CARGO_PKG_VERSION"))});
        if let Some(w) = self.world_info {
            let n = self.scene.node(w);
            if let Some(t) = string(n, "title") {
                scene["name"] = json!(t);
                asset["extras"] = json!({"title": t});
            }
            let info = strings(n, "info");
            if !info.is_empty() {
                scene["extras"] = json!({"worldInfo": info});
            }
        }
        let d = &mut self.doc;
        // A scene without nodes is left out: glTF forbids an empty `nodes`,
        // and some readers (gltf-json) refuse a scene without one.
        let mut root = if no_nodes {
            json!({"asset": asset})
        } else {
            json!({"asset": asset, "scene": 0, "scenes": [scene]})
        };
        let arrays: [(&str, &mut Vec<Value>); 12] = [
            ("nodes", &mut d.nodes),
            ("meshes", &mut d.meshes),
            ("materials", &mut d.materials),
            ("textures", &mut d.textures),
            ("images", &mut d.images),
            ("samplers", &mut d.samplers),
            ("cameras", &mut d.cameras),
            ("animations", &mut d.animations),
            ("skins", &mut d.skins),
            ("accessors", &mut d.accessors),
            ("bufferViews", &mut d.buffer_views),
            ("lights", &mut d.lights),
        ];
        for (name, values) in arrays {
            if values.is_empty() {
                continue;
            }
            let values = std::mem::take(values);
            if name == "lights" {
                root["extensions"] = json!({"KHR_lights_punctual": {"lights": values}});
            } else {
                root[name] = Value::Array(values);
            }
        }
        if !d.bin.is_empty() {
            while !d.bin.len().is_multiple_of(4) {
                d.bin.push(0);
            }
            root["buffers"] = json!([{"byteLength": d.bin.len()}]);
        }
        if !d.extensions_used.is_empty() {
            root["extensionsUsed"] = json!(d.extensions_used.iter().collect::<Vec<_>>());
        }
        self.summary.nodes = root["nodes"].as_array().map_or(0, Vec::len);
        self.summary.materials = root["materials"].as_array().map_or(0, Vec::len);
        self.summary.images = root["images"].as_array().map_or(0, Vec::len);
        self.summary.animations = root["animations"].as_array().map_or(0, Vec::len);
        let bytes = self.doc.into_glb(root)?;
        Ok(Export {
            bytes,
            summary: self.summary,
            warnings: self.warnings,
            images: self.images,
        })
    }
}

/// The H-Anim role of a node (`"Humanoid"`, `"Joint"`, `"Segment"`, `"Site"`,
/// `"Displacer"`): X3D's HAnim node types, or an expanded instance of the VRML97-era
/// H-Anim PROTO of that name (H-Anim 1.1 / 2001, whose bodies are Transforms, Groups and
/// empty nodes carrying the data in their interface).
pub(crate) fn hanim(scene: &Scene, id: NodeId) -> Option<&'static str> {
    const ROLES: [&str; 5] = ["Humanoid", "Joint", "Segment", "Site", "Displacer"];
    let n = scene.node(id);
    let role = n.type_name.strip_prefix("HAnim").or(n.proto.as_deref())?;
    ROLES.into_iter().find(|r| *r == role)
}

/// An H-Anim node with its fields: for a PROTO instance, the body's node with the
/// instance's interface values it does not have itself (`Scene::interface`).
pub(crate) fn hanim_node(
    scene: &Scene,
    id: NodeId,
) -> std::borrow::Cow<'_, vrml_parser::SceneNode> {
    let n = scene.node(id);
    let extra = scene.interface(id);
    if extra.is_empty() {
        return std::borrow::Cow::Borrowed(n);
    }
    let mut m = n.clone();
    for (name, v) in extra {
        if m.field(name).is_none() {
            m.fields.push((name.clone(), v.clone()));
        }
    }
    std::borrow::Cow::Owned(m)
}

/// The HAnimDisplacers of a scene by the Coordinate node they move: a segment's
/// displacers move its `coord`; a joint's move the `skinCoord` of the humanoid.
fn displacers(scene: &Scene) -> HashMap<NodeId, Vec<NodeId>> {
    let mut map: HashMap<NodeId, Vec<NodeId>> = HashMap::new();
    for i in 0..scene.nodes.len() {
        let id = NodeId(i as u32);
        let role = hanim(scene, id);
        if !matches!(role, Some("Segment" | "Humanoid")) {
            continue;
        }
        let n = hanim_node(scene, id);
        let target = if role == Some("Segment") {
            node(&n, "coord")
        } else {
            node(&n, "skinCoord")
        };
        let Some(coord) = target else { continue };
        let mut found = nodes(&n, "displacers").to_vec();
        if role == Some("Humanoid") {
            for &j in nodes(&n, "joints") {
                found.extend(nodes(&hanim_node(scene, j), "displacers"));
            }
        }
        let entry = map.entry(coord).or_default();
        for d in found {
            if hanim(scene, d) == Some("Displacer") && !entry.contains(&d) {
                entry.push(d);
            }
        }
    }
    map
}
