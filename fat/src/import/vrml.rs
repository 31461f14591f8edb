//! Plain VRML97 (and X3D classic) scenes: the Shapes of a modelling tool's
//! `.wrl` / `.wrl.gz` turned into meshes, for files that are not facekit face
//! models (no `FaceKitModel`, no MPEG-4 `FDP`).
//!
//! [`import`] parses bytes; [`import_document`] takes a parsed
//! [`vrml_parser::Document`]. The scene is walked through
//! [`Document::scene`], so PROTO instances are expanded and DEF/USE resolved:
//!
//! - every `Shape` whose geometry is an `IndexedFaceSet` becomes one
//!   [`Mesh`], once per path that reaches it (a USE'd Shape or a USE'd
//!   Transform above it gives one mesh per use). Names are the Shape's DEF
//!   name (else the IndexedFaceSet's, else `Shape<n>`), made unique with
//!   `_2`, `_3` ...; X3D's `IndexedTriangleSet`, `TriangleSet` and
//!   `IndexedQuadSet` are read the same way (their `index` cut into triangles
//!   or quads; an incomplete last one left out);
//! - **transforms are flattened**: each mesh's positions (and normals, and
//!   interpolator displacements) are in world coordinates, with the
//!   accumulated `Transform` matrices applied. [`crate::Transform`] is
//!   `T C R S -C` and has no `scaleOrientation`, and a USE'd Transform would
//!   need one copy per use; a plain scene has no FAT that moves a transform,
//!   so nothing is lost by baking them in. A transform with a negative
//!   determinant reverses the winding, which the importer undoes;
//! - `Switch` shows its `whichChoice` child (none for -1), `LOD` its first
//!   level; `Group`, `Anchor`, `Billboard`, `Collision` and X3D grouping nodes
//!   their children. `Inline` is not fetched (noted in the metadata);
//! - polygons are triangulated by [`triangulate`]: a
//!   constrained Delaunay triangulation in the polygon's own plane, kept to
//!   the inside of its outline, whatever `convex` says (files often claim
//!   convexity they do not have), for concave polygons, polygons of many
//!   thousand corners, and polygons that touch themselves; a triangle stays
//!   as written and a convex quad is cut from its first corner. `ccw FALSE`
//!   is turned into counter-clockwise. Polygons with fewer than three
//!   distinct corners, or of more corners and no area, are dropped and
//!   counted in the metadata, as are concave and self-crossing ones;
//! - normals are kept when given per vertex and they map one to one onto the
//!   coordinates (no `normalIndex`, or one that agrees at every shared
//!   coordinate); otherwise the mesh's normals stay empty and the engine
//!   computes them. `texCoord` with its own `texCoordIndex` gives
//!   `tex_coords` / `tex_triangles`;
//! - `Material` gives [`Material`]; `ImageTexture`'s first url the texture;
//! - a `CoordinateInterpolator` routed (`value_changed` -> `set_point`) to the
//!   `Coordinate` of a mesh is kept as one [`Deformation`] per key, of kind
//!   `coordinate interpolator key <k>`: the displacement of that keyframe
//!   from the Coordinate's own `point` (the neutral the mesh shows), only the
//!   vertices it moves;
//! - winding is made consistent with [`mesh_fix::orient`]`(Facing::AsWritten)`,
//!   which changes only triangles wound against their neighbours (noted in
//!   the metadata as `winding`).
//!
//! The model has no FDP, so no FAPU and no FATs. Errors carry the file, line
//! and column: the parser's for syntax, the offending field's for indices
//! out of range (found again in the document by its value).
//!
//! ```
//! let text = "#VRML V2.0 utf8\nDEF Quad Shape { geometry IndexedFaceSet {\n  coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] }\n  coordIndex [0 1 2 3 -1] } }\n";
//! let model = fat::import::vrml::import(text.as_bytes(), "quad.wrl").unwrap();
//! assert_eq!(model.meshes[0].name, "Quad");
//! assert_eq!(model.meshes[0].triangles, [[0, 1, 2], [0, 2, 3]]);
//!
//! let bad = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [0 0 0] }\n  coordIndex [0 1 2] } }\n";
//! let err = fat::import::vrml::import(bad.as_bytes(), "bad.wrl").unwrap_err();
//! assert_eq!(err.to_string(), "bad.wrl:4:14: coordinate 1 is out of range: there are 1");
//! ```

use std::collections::{BTreeMap, HashMap, HashSet};

use glam::{Mat3, Mat4, Quat, Vec2, Vec3};
use vrml_parser::{Document, FieldValue, NodeId, Scene, SceneNode};

use super::mesh_fix::{self, Facing};
use super::triangulate;
use super::{ImportError, ImportErrorKind, checked, file_stem};
use crate::model::{Deformation, FaceModel, Material, Mesh};

/// Most vertices all meshes together may have: a chain of USEs can multiply
/// a small file's geometry exponentially.
pub const MAX_VERTICES: usize = 1 << 25;

/// Deepest path through the scene graph (a USE inside its own DEF loops).
const MAX_DEPTH: usize = 4096;

/// Most nodes the walk may visit, counting each node once per path that
/// reaches it: USEs nested in USEs multiply a small file's paths
/// exponentially (`DEF B1 Group { children [ USE B0 USE B0 ] }` 24 deep is
/// 16 million paths in 1 KB), so the budget is checked as the walk grows
/// and such a file fails in well under a second.
pub const MAX_PLACED_NODES: usize = 1 << 22;

/// Most meshes (Shapes placed by every path that reaches them) a scene may
/// import into.
pub const MAX_MESHES: usize = 1 << 18;

/// Imports a plain VRML97 / X3D classic scene from its bytes (UTF-8, UTF-16
/// with a BOM, or gzip); `file` names it in errors.
pub fn import(bytes: &[u8], file: &str) -> Result<FaceModel, ImportError> {
    let doc = parse(bytes, file)?;
    import_document(&doc, file)
}

/// Parses bytes the way [`import`] does (the MPEG-4 face nodes admitted, as
/// [`crate::format::read`] does; leniently, as browsers read: what it reads
/// past is in [`Document::warnings`]), mapping the parser's error.
pub fn parse(bytes: &[u8], file: &str) -> Result<Document, ImportError> {
    let limits = vrml_parser::Limits {
        mpeg4_face_nodes: true,
        ..vrml_parser::Limits::lenient()
    };
    vrml_parser::parse_bytes(bytes, file, &limits).map_err(|e| parse_error(&e, file))
}

/// Whether a document is a face model [`crate::format::read`] reads (a
/// top-level `FaceKitModel`, or an MPEG-4 `FDP` node) rather than a plain scene.
pub fn is_face_model(doc: &Document) -> bool {
    doc.roots().any(|n| n.type_name() == "FaceKitModel") || crate::format::bifs::has_fdp(doc)
}

/// The parser's error as an import error at the same place.
pub fn parse_error(e: &vrml_parser::Error, file: &str) -> ImportError {
    use vrml_parser::Error as E;
    match e {
        E::Parse(p) => ImportError::at(
            &p.file,
            p.line,
            Some(p.column),
            ImportErrorKind::Expected {
                expected: p.expected.clone(),
                found: p.found.clone(),
            },
        ),
        E::Encoding {
            file, line, column, ..
        } => ImportError::at(
            file,
            *line,
            Some(*column),
            ImportErrorKind::Structure(
                e.to_string()
                    .split_once(": ")
                    .map_or(e.to_string(), |(_, m)| m.to_string()),
            ),
        ),
        _ => {
            let msg = e.to_string();
            let msg = msg
                .strip_prefix(&format!("{file}: "))
                .map_or(msg.clone(), str::to_string);
            ImportError::in_file(file, ImportErrorKind::Structure(msg))
        }
    }
}

/// Imports an already parsed scene (see the module docs).
pub fn import_document(doc: &Document, file: &str) -> Result<FaceModel, ImportError> {
    let scene = doc
        .scene()
        .map_err(|e| parse_error(&vrml_parser::Error::Parse(e), file))?;
    let mut w = Walker {
        doc,
        scene: &scene,
        file,
        meshes: Vec::new(),
        coords: Vec::new(),
        names: HashSet::new(),
        next_suffix: Default::default(),
        vertices: 0,
        shapes: 0,
        dropped_polygons: 0,
        concave: 0,
        crossing: 0,
        normals_dropped: 0,
        inlines: 0,
        empty_shapes: 0,
        other_geometry: BTreeMap::new(),
    };
    let mut stack: Vec<(NodeId, Mat4, usize)> = scene
        .roots
        .iter()
        .rev()
        .map(|&r| (r, Mat4::IDENTITY, 0))
        .collect();
    let mut placed = 0usize;
    while let Some((id, m, depth)) = stack.pop() {
        placed += 1;
        if placed > MAX_PLACED_NODES {
            return Err(ImportError::in_file(
                file,
                ImportErrorKind::Unsupported(format!(
                    "the scene places more than {MAX_PLACED_NODES} nodes once every USE is expanded (DEF/USE nested in each other)"
                )),
            ));
        }
        if depth > MAX_DEPTH {
            return Err(ImportError::in_file(
                file,
                ImportErrorKind::Structure(format!(
                    "the scene graph is more than {MAX_DEPTH} nodes deep (a USE inside its own DEF?)"
                )),
            ));
        }
        let node = scene.node(id);
        let ty = node.type_name.as_str();
        let children = |name: &str| match node.field(name) {
            Some(FieldValue::MFNode(ns)) => ns.clone(),
            _ => Vec::new(),
        };
        let push = |stack: &mut Vec<_>, ns: Vec<NodeId>, m: Mat4| {
            for n in ns.into_iter().rev() {
                stack.push((n, m, depth + 1));
            }
        };
        match ty {
            "Transform" => {
                let m = m * transform_matrix(node);
                push(&mut stack, children("children"), m);
            }
            "Shape" => w.shape(node, m)?,
            "Switch" => {
                let which = match node.field("whichChoice") {
                    Some(FieldValue::SFInt32(i)) => *i,
                    _ => -1,
                };
                let mut ns = children("choice");
                if ns.is_empty() {
                    ns = children("children");
                }
                if let Some(&n) = usize::try_from(which).ok().and_then(|i| ns.get(i)) {
                    push(&mut stack, vec![n], m);
                }
            }
            "LOD" => {
                let mut ns = children("level");
                if ns.is_empty() {
                    ns = children("children");
                }
                if let Some(&n) = ns.first() {
                    push(&mut stack, vec![n], m);
                }
            }
            // A resolved Inline (vrml_parser::Document::resolve) holds its file's roots.
            "Inline" => match children("children") {
                c if c.is_empty() => w.inlines += 1,
                c => push(&mut stack, c, m),
            },
            _ => push(&mut stack, children("children"), m),
        }
    }
    if w.meshes.is_empty() {
        return Err(ImportError::in_file(
            file,
            ImportErrorKind::Unsupported(
                "no Shape with an IndexedFaceSet (or X3D triangle or quad set) geometry: nothing to import".into(),
            ),
        ));
    }
    let deformations = w.interpolators()?;
    let mut model = FaceModel {
        name: file_stem(file),
        meshes: Vec::new(),
        extra_deformations: deformations,
        ..FaceModel::default()
    };
    let mut windings = Vec::new();
    for mut mesh in w.meshes.drain(..) {
        let o = mesh_fix::orient(&mut mesh, Facing::AsWritten);
        if let Some(note) = o.note() {
            windings.push(format!("{}: {note}", mesh.name));
        }
        model.meshes.push(mesh);
    }
    let md = &mut model.metadata;
    md.insert("importer".into(), "vrml97 scene".into());
    md.insert("source".into(), file.into());
    md.insert(
        "vrml.shapes".into(),
        format!(
            "{} meshes from {} Shapes with an IndexedFaceSet (or an X3D triangle or quad set; one mesh per use), transforms applied to the positions",
            model.meshes.len(),
            w.shapes
        ),
    );
    if !windings.is_empty() {
        md.insert("winding".into(), windings.join("; "));
    }
    if w.concave > 0 {
        md.insert(
            "vrml.concave_polygons".into(),
            format!(
                "{} polygons were concave and triangulated inside their outline (constrained Delaunay)",
                w.concave
            ),
        );
    }
    if w.crossing > 0 {
        md.insert(
            "vrml.self_crossing_polygons".into(),
            format!(
                "{} polygons cross themselves; their crossing edges were left out of the triangulation",
                w.crossing
            ),
        );
    }
    if w.dropped_polygons > 0 {
        md.insert(
            "vrml.dropped_polygons".into(),
            format!(
                "{} polygons with fewer than three distinct corners, or no area, dropped",
                w.dropped_polygons
            ),
        );
    }
    if w.normals_dropped > 0 {
        md.insert(
            "vrml.normals".into(),
            format!(
                "{} meshes had normals that are not one per coordinate (per face, or a normalIndex that disagrees); they are computed instead",
                w.normals_dropped
            ),
        );
    }
    if w.empty_shapes > 0 {
        md.insert(
            "vrml.empty_shapes".into(),
            format!(
                "{} IndexedFaceSets without a triangle left out",
                w.empty_shapes
            ),
        );
    }
    if w.inlines > 0 {
        md.insert(
            "vrml.inline".into(),
            format!("{} Inline nodes not fetched (fat does no I/O)", w.inlines),
        );
    }
    if !w.other_geometry.is_empty() {
        let list: Vec<String> = w
            .other_geometry
            .iter()
            .map(|(k, v)| format!("{v} {k}"))
            .collect();
        md.insert(
            "vrml.skipped_geometry".into(),
            format!(
                "Shapes whose geometry is not an IndexedFaceSet: {}",
                list.join(", ")
            ),
        );
    }
    if !model.extra_deformations.is_empty() {
        md.insert(
            "vrml.coordinate_interpolators".into(),
            format!(
                "{} keyframes of CoordinateInterpolators routed to mesh coordinates kept as deformations (displacement from the Coordinate's point)",
                model.extra_deformations.len()
            ),
        );
    }
    checked(model, file)
}

struct Walker<'a> {
    doc: &'a Document,
    scene: &'a Scene,
    file: &'a str,
    meshes: Vec<Mesh>,
    /// Per mesh: its Coordinate node and the world matrix it was placed with.
    coords: Vec<(NodeId, Mat4)>,
    names: HashSet<String>,
    /// Per base name, the next `_k` suffix to try: a DEF used 16,000 times
    /// would otherwise test `_2`, `_3` ... from the start for every use.
    next_suffix: std::collections::HashMap<String, usize>,
    vertices: usize,
    shapes: usize,
    dropped_polygons: usize,
    concave: usize,
    /// Polygons with a boundary edge crossing another (left out of the cut).
    crossing: usize,
    normals_dropped: usize,
    inlines: usize,
    empty_shapes: usize,
    other_geometry: BTreeMap<String, usize>,
}

fn sfnode(node: &SceneNode, name: &str) -> Option<NodeId> {
    match node.field(name) {
        Some(FieldValue::SFNode(Some(n))) => Some(*n),
        _ => None,
    }
}

fn vec3(node: &SceneNode, name: &str, default: [f32; 3]) -> Vec3 {
    match node.field(name) {
        Some(FieldValue::SFVec3f(v) | FieldValue::SFColor(v)) => Vec3::from(*v),
        _ => Vec3::from(default),
    }
}

fn float(node: &SceneNode, name: &str, default: f32) -> f32 {
    match node.field(name) {
        Some(FieldValue::SFFloat(v)) => *v,
        _ => default,
    }
}

fn boolean(node: &SceneNode, name: &str, default: bool) -> bool {
    match node.field(name) {
        Some(FieldValue::SFBool(v)) => *v,
        _ => default,
    }
}

fn ints<'n>(node: &'n SceneNode, name: &str) -> &'n [i32] {
    match node.field(name) {
        Some(FieldValue::MFInt32(v)) => v,
        _ => &[],
    }
}

fn rotation(node: &SceneNode, name: &str) -> Quat {
    let r = match node.field(name) {
        Some(FieldValue::SFRotation(r)) => *r,
        _ => [0.0, 0.0, 1.0, 0.0],
    };
    let axis = Vec3::new(r[0], r[1], r[2]);
    if axis.length_squared() == 0.0 || !r[3].is_finite() || !axis.is_finite() {
        Quat::IDENTITY
    } else {
        Quat::from_axis_angle(axis.normalize(), r[3])
    }
}

/// VRML97 §6.52: `T C R SR S -SR -C`.
fn transform_matrix(node: &SceneNode) -> Mat4 {
    let t = vec3(node, "translation", [0.0; 3]);
    let c = vec3(node, "center", [0.0; 3]);
    let r = rotation(node, "rotation");
    let s = vec3(node, "scale", [1.0; 3]);
    let sr = rotation(node, "scaleOrientation");
    Mat4::from_translation(t + c)
        * Mat4::from_quat(r)
        * Mat4::from_quat(sr)
        * Mat4::from_scale(s)
        * Mat4::from_quat(sr.inverse())
        * Mat4::from_translation(-c)
}

impl Walker<'_> {
    fn shape(&mut self, node: &SceneNode, m: Mat4) -> Result<(), ImportError> {
        let Some(g) = sfnode(node, "geometry") else {
            return Ok(());
        };
        let geom = self.scene.node(g);
        // X3D's triangle and quad sets are fixed-size polygons over the same fields.
        let (index_field, corners) = match geom.type_name.as_str() {
            "IndexedFaceSet" => ("coordIndex", 0),
            "IndexedTriangleSet" => ("index", 3),
            "IndexedQuadSet" => ("index", 4),
            "TriangleSet" => ("", 3),
            _ => ("", 0),
        };
        if index_field.is_empty() && corners == 0 {
            *self
                .other_geometry
                .entry(geom.type_name.clone())
                .or_default() += 1;
            return Ok(());
        }
        self.shapes += 1;
        if self.shapes > MAX_MESHES {
            return Err(ImportError::in_file(
                self.file,
                ImportErrorKind::Unsupported(format!(
                    "the scene places more than {MAX_MESHES} Shapes once every USE is expanded"
                )),
            ));
        }
        let base = node
            .def
            .clone()
            .or_else(|| geom.def.clone())
            .unwrap_or_else(|| format!("Shape{}", self.shapes));
        let mut name = base.clone();
        if self.names.contains(&name) {
            let k = self.next_suffix.entry(base.clone()).or_insert(2);
            loop {
                name = format!("{base}_{k}");
                *k += 1;
                if !self.names.contains(&name) {
                    break;
                }
            }
        }
        self.names.insert(name.clone());

        let coord = sfnode(geom, "coord");
        let points: &[[f32; 3]] = match coord.map(|c| self.scene.node(c).field("point")) {
            Some(Some(FieldValue::MFVec3f(p))) => p,
            _ => &[],
        };
        self.vertices += points.len();
        if self.vertices > MAX_VERTICES {
            return Err(ImportError::in_file(
                self.file,
                ImportErrorKind::Unsupported(format!(
                    "the scene has more than {MAX_VERTICES} vertices once every USE is placed"
                )),
            ));
        }
        let positions: Vec<Vec3> = points
            .iter()
            .map(|p| m.transform_point3(Vec3::from(*p)))
            .collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.field_error(
                "Coordinate",
                "point",
                coord.map(|c| self.scene.node(c)),
                ImportErrorKind::Inconsistent(format!(
                    "point {i} is not finite (after the transforms)"
                )),
            ));
        }
        let raw: Vec<i32> = match (index_field, corners) {
            ("", _) => (0..points.len().min(i32::MAX as usize) as i32).collect(),
            (f, _) => ints(geom, f).to_vec(),
        };
        // Check every index before triangulating (a set's own index has no -1).
        let lowest = if corners == 0 { -1 } else { 0 };
        if let Some(&bad) = raw
            .iter()
            .find(|&&i| i < lowest || (i >= 0 && i as usize >= points.len()))
        {
            return Err(self.field_error(
                &geom.type_name,
                index_field,
                Some(geom),
                ImportErrorKind::IndexOutOfRange {
                    what: "coordinate",
                    index: i64::from(bad),
                    count: points.len(),
                },
            ));
        }
        let owned: Vec<i32> = if corners == 0 {
            raw
        } else {
            raw.chunks_exact(corners)
                .flat_map(|c| c.iter().copied().chain([-1]))
                .collect()
        };
        let coord_index: &[i32] = &owned;
        let polygons = split(coord_index);
        let ccw = boolean(geom, "ccw", true) != (m.determinant() < 0.0);

        // Texture coordinates: their own index, or the coordinate index.
        let tc = sfnode(geom, "texCoord");
        let tex_points: Vec<Vec2> = match tc.map(|c| self.scene.node(c).field("point")) {
            Some(Some(FieldValue::MFVec2f(p))) => p.iter().map(|p| Vec2::from(*p)).collect(),
            _ => Vec::new(),
        };
        let tex_index = ints(geom, "texCoordIndex");
        let tex_polygons = if tex_points.is_empty() {
            None
        } else if tex_index.is_empty() {
            if points.len() > tex_points.len()
                && let Some(&bad) = coord_index
                    .iter()
                    .find(|&&i| i >= 0 && i as usize >= tex_points.len())
            {
                return Err(self.field_error(
                    &geom.type_name,
                    index_field,
                    Some(geom),
                    ImportErrorKind::IndexOutOfRange {
                        what: "texture coordinate (no texCoordIndex, so coordIndex indexes them)",
                        index: i64::from(bad),
                        count: tex_points.len(),
                    },
                ));
            }
            Some(polygons.clone())
        } else {
            if let Some(&bad) = tex_index
                .iter()
                .find(|&&i| i < -1 || (i >= 0 && i as usize >= tex_points.len()))
            {
                return Err(self.field_error(
                    &geom.type_name,
                    "texCoordIndex",
                    Some(geom),
                    ImportErrorKind::IndexOutOfRange {
                        what: "texture coordinate",
                        index: i64::from(bad),
                        count: tex_points.len(),
                    },
                ));
            }
            let tp = split(tex_index);
            if tp.len() != polygons.len()
                || tp.iter().zip(&polygons).any(|(a, b)| a.len() != b.len())
            {
                return Err(self.field_error(
                    &geom.type_name,
                    "texCoordIndex",
                    Some(geom),
                    ImportErrorKind::Inconsistent(format!(
                        "texCoordIndex has {} polygons where coordIndex has {} (or their corner counts differ)",
                        tp.len(),
                        polygons.len()
                    )),
                ));
            }
            Some(tp)
        };

        let mut triangles = Vec::new();
        let mut tex_triangles = Vec::new();
        for (p, poly) in polygons.iter().enumerate() {
            let corners = self.triangulate(poly, &positions);
            if corners.is_empty() {
                self.dropped_polygons += 1;
                continue;
            }
            for c in corners {
                let c = if ccw { c } else { [c[0], c[2], c[1]] };
                triangles.push(c.map(|k| poly[k]));
                if let Some(tp) = &tex_polygons {
                    tex_triangles.push(c.map(|k| tp[p][k]));
                }
            }
        }

        if triangles.is_empty() {
            // Nothing to draw (an empty or all-degenerate IndexedFaceSet).
            self.empty_shapes += 1;
            self.names.remove(&name);
            self.vertices -= points.len();
            return Ok(());
        }
        let normals = self.normals(geom, points.len(), coord_index, m);
        let material = self.material(node);
        let mesh = Mesh {
            name,
            positions,
            normals,
            tex_coords: if tex_polygons.is_some() {
                tex_points
            } else {
                Vec::new()
            },
            triangles,
            tex_triangles,
            material,
            parent: None,
            solid: boolean(geom, "solid", true),
        };
        if let Some(c) = coord {
            self.coords.push((c, m));
        } else {
            self.coords.push((NodeId(u32::MAX), m));
        }
        self.meshes.push(mesh);
        Ok(())
    }

    /// Triangles (as corner numbers of `poly`) covering the polygon; empty for
    /// one with fewer than three distinct corners, or more and no area.
    fn triangulate(&mut self, poly: &[u32], positions: &[Vec3]) -> Vec<[usize; 3]> {
        let distinct: HashSet<u32> = poly.iter().copied().collect();
        if distinct.len() < 3 {
            return Vec::new();
        }
        let p: Vec<Vec3> = poly.iter().map(|&i| positions[i as usize]).collect();
        // The positions were checked finite, so an error is not expected; a
        // polygon that still cannot be cut is dropped like a degenerate one.
        let Ok(t) = triangulate::triangulate(&p) else {
            return Vec::new();
        };
        self.concave += usize::from(t.concave);
        self.crossing += usize::from(t.crossing_edges > 0);
        t.triangles
    }

    /// Per-vertex normals when they map one to one onto the coordinates.
    fn normals(&mut self, geom: &SceneNode, n: usize, coord_index: &[i32], m: Mat4) -> Vec<Vec3> {
        let Some(nn) = sfnode(geom, "normal") else {
            return Vec::new();
        };
        let vectors: &[[f32; 3]] = match self.scene.node(nn).field("vector") {
            Some(FieldValue::MFVec3f(v)) => v,
            _ => &[],
        };
        let normal_matrix = Mat3::from_mat4(m).inverse().transpose();
        let per_vertex = boolean(geom, "normalPerVertex", true);
        let index = ints(geom, "normalIndex");
        let mut out: Vec<Option<Vec3>> = vec![None; n];
        let mut ok = per_vertex && normal_matrix.is_finite();
        if ok && index.is_empty() {
            ok = vectors.len() >= n;
            for (i, o) in out.iter_mut().enumerate() {
                *o = vectors.get(i).map(|v| Vec3::from(*v));
            }
        } else if ok {
            ok = index.len() == coord_index.len();
            for (&c, &k) in coord_index.iter().zip(index) {
                if !ok {
                    break;
                }
                if (c < 0) != (k < 0) {
                    ok = false;
                } else if c >= 0 {
                    let Some(v) = usize::try_from(k).ok().and_then(|k| vectors.get(k)) else {
                        ok = false;
                        break;
                    };
                    let v = Vec3::from(*v);
                    match out[c as usize] {
                        Some(w) if w != v => ok = false,
                        _ => out[c as usize] = Some(v),
                    }
                }
            }
        }
        let result: Option<Vec<Vec3>> = if ok {
            out.iter()
                .map(|v| {
                    // A coordinate no polygon uses gets any unit normal.
                    let v = v.unwrap_or(Vec3::Z);
                    let w = (normal_matrix * v).normalize_or_zero();
                    w.is_finite().then_some(w)
                })
                .collect()
        } else {
            None
        };
        match result {
            Some(v) => v,
            None => {
                self.normals_dropped += 1;
                Vec::new()
            }
        }
    }

    fn material(&self, shape: &SceneNode) -> Material {
        let mut out = Material::default();
        let Some(a) = sfnode(shape, "appearance") else {
            return out;
        };
        let a = self.scene.node(a);
        if let Some(mat) = sfnode(a, "material") {
            let mat = self.scene.node(mat);
            out.diffuse = vec3(mat, "diffuseColor", out.diffuse).to_array();
            out.specular = vec3(mat, "specularColor", out.specular).to_array();
            out.emissive = vec3(mat, "emissiveColor", out.emissive).to_array();
            out.ambient_intensity = float(mat, "ambientIntensity", out.ambient_intensity);
            out.shininess = float(mat, "shininess", out.shininess);
            out.transparency = float(mat, "transparency", out.transparency);
        }
        if let Some(t) = sfnode(a, "texture") {
            let t = self.scene.node(t);
            if t.type_name == "ImageTexture"
                && let Some(FieldValue::MFString(urls)) = t.field("url")
            {
                out.texture = urls.first().cloned();
            }
        }
        out
    }

    /// CoordinateInterpolators routed to a mesh's Coordinate, one deformation per key.
    fn interpolators(&self) -> Result<Vec<Deformation>, ImportError> {
        let mut out = Vec::new();
        let mut generated = HashMap::new();
        for r in &self.scene.routes {
            let from = self.scene.node(r.from);
            let to = self.scene.node(r.to);
            if from.type_name != "CoordinateInterpolator"
                || to.type_name != "Coordinate"
                || !matches!(r.to_field.as_str(), "set_point" | "point")
                || !matches!(r.from_field.as_str(), "value_changed" | "value")
            {
                continue;
            }
            let neutral: &[[f32; 3]] = match to.field("point") {
                Some(FieldValue::MFVec3f(p)) => p,
                _ => &[],
            };
            let keys: &[f32] = match from.field("key") {
                Some(FieldValue::MFFloat(k)) => k,
                _ => &[],
            };
            let values: &[[f32; 3]] = match from.field("keyValue") {
                Some(FieldValue::MFVec3f(v)) => v,
                _ => &[],
            };
            let n = neutral.len();
            if keys.is_empty() || n == 0 {
                continue;
            }
            if values.len() != keys.len() * n {
                return Err(self.field_error(
                    "CoordinateInterpolator",
                    "keyValue",
                    Some(from),
                    ImportErrorKind::Inconsistent(format!(
                        "{} keyValues for {} keys: a keyframe must have one value per point of the Coordinate it drives ({n})",
                        values.len(),
                        keys.len()
                    )),
                ));
            }
            let next = generated.len() + 1;
            let interp_name = from.def.clone().unwrap_or_else(|| {
                generated
                    .entry(r.from)
                    .or_insert_with(|| format!("CoordinateInterpolator{next}"))
                    .clone()
            });
            for (mesh, (c, m)) in self.coords.iter().enumerate() {
                if *c != r.to {
                    continue;
                }
                let linear = Mat3::from_mat4(*m);
                for (k, key) in keys.iter().enumerate() {
                    let mut vertices = Vec::new();
                    let mut displacements = Vec::new();
                    for (i, (v, p)) in values[k * n..(k + 1) * n].iter().zip(neutral).enumerate() {
                        let d = Vec3::from(*v) - Vec3::from(*p);
                        if d != Vec3::ZERO {
                            vertices.push(i as u32);
                            displacements.push(linear * d);
                        }
                    }
                    out.push(Deformation {
                        kind: format!("coordinate interpolator key {k}"),
                        name: format!("{interp_name} key {k} at {key}"),
                        mesh,
                        vertices,
                        displacements,
                    });
                }
            }
        }
        Ok(out)
    }

    /// An error at field `field` of the document node of type `ty` whose
    /// written value equals `node`'s (the scene keeps no positions); at the
    /// file as a whole when no such node is found (a value bound through IS).
    fn field_error(
        &self,
        ty: &str,
        field: &str,
        node: Option<&SceneNode>,
        kind: ImportErrorKind,
    ) -> ImportError {
        let want = node.and_then(|n| n.field(field));
        if let Some(want) = want {
            for n in self.doc.nodes().filter(|n| n.type_name() == ty) {
                if let Some(f) = n.fields().find(|f| f.name() == field)
                    && f.value().as_ref() == Some(want)
                {
                    let (line, column) =
                        vrml_parser::line_col(self.doc.text(), f.value_span().start);
                    return ImportError::at(self.file, line, Some(column), kind);
                }
            }
        }
        ImportError::in_file(self.file, kind)
    }
}

/// The polygons of a `-1`-separated index list (a last polygon without `-1` counts).
fn split(index: &[i32]) -> Vec<Vec<u32>> {
    index
        .split(|&i| i < 0)
        .filter(|p| !p.is_empty())
        .map(|p| p.iter().map(|&i| i as u32).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vrml_transform_order() {
        let node = SceneNode {
            type_name: "Transform".into(),
            def: None,
            fields: vec![
                ("translation".into(), FieldValue::SFVec3f([1.0, 0.0, 0.0])),
                ("scale".into(), FieldValue::SFVec3f([2.0, 2.0, 2.0])),
                ("center".into(), FieldValue::SFVec3f([0.0, 1.0, 0.0])),
            ],
            proto: None,
        };
        let m = transform_matrix(&node);
        // Scaling about (0,1,0) then moving by +x: (0,0,0) -> (0,-1,0) -> (1,-1,0).
        let p = m.transform_point3(Vec3::ZERO);
        assert!((p - Vec3::new(1.0, -1.0, 0.0)).length() < 1e-6, "{p}");
    }
}
