//! Reading a facekit face model file (and, through [`super::bifs`], the
//! MPEG-4 BIFS form) into a [`FaceModel`].

use std::collections::{BTreeMap, HashMap, HashSet};

use glam::{Vec2, Vec3};
use vrml_parser::{Document, FieldValue, NodeId, NodeView};

use mpeg4_fap::quote::quote;

use super::{FormatError, VERSION};
use crate::model::{
    Deformation, FaceAnimationTable, FaceModel, Fapu, FatTarget, Fdp, FeaturePoint,
    FeaturePointBinding, Material, Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
use crate::validate::{ModelError, TableKind};

/// Reads a face model file: the facekit form (a `FaceKitModel` node), or
/// the MPEG-4 BIFS form (an `FDP` node with `FaceDefTables`). `input` is the
/// file's bytes (UTF-8, UTF-16 with a BOM, or gzip); `file` names it in errors.
pub fn read(input: impl AsRef<[u8]>, file: &str) -> Result<FaceModel, FormatError> {
    let bytes = input.as_ref();
    // BIFS face nodes may appear undeclared; a file's own PROTO of the same name still wins.
    let limits = vrml_parser::Limits {
        mpeg4_face_nodes: true,
        ..vrml_parser::Limits::default()
    };
    let doc = vrml_parser::parse_bytes(bytes, file, &limits)
        .map_err(|e| FormatError::Parse(Box::new(e)))?;
    read_document(&doc, file)
}

/// Reads a face model from a parsed document (what [`read`] does after
/// parsing), so a caller that parsed the file to find out what it holds
/// (see [`crate::open`]) does not parse it twice.
pub fn read_document(doc: &Document, file: &str) -> Result<FaceModel, FormatError> {
    read_ctx(&Ctx { doc, file })
}

/// Where errors point: the document and the file name.
pub(crate) struct Ctx<'a> {
    pub doc: &'a Document,
    pub file: &'a str,
}

impl<'a> Ctx<'a> {
    pub(crate) fn err(&self, offset: usize, message: impl Into<String>) -> FormatError {
        let (line, column) = vrml_parser::line_col(self.doc.text(), offset);
        FormatError::At {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
            cause: None,
        }
    }

    /// [`Ctx::err`] with the typed error behind the message kept as its
    /// source.
    pub(crate) fn err_caused(
        &self,
        offset: usize,
        cause: impl std::error::Error + Send + Sync + 'static,
    ) -> FormatError {
        with_cause(self.err(offset, cause.to_string()), cause)
    }

    pub(crate) fn node_err(&self, n: NodeView<'_>, message: impl Into<String>) -> FormatError {
        self.err(
            n.span().start,
            format!("{}: {}", quote(n.type_name()), message.into()),
        )
    }

    /// An error at field `name` of `n` (or at the node when it is not written).
    pub(crate) fn field_err(
        &self,
        n: NodeView<'_>,
        name: &str,
        message: impl Into<String>,
    ) -> FormatError {
        let offset = n
            .fields()
            .find(|f| f.name() == name)
            .map_or(n.span().start, |f| f.name_span().start);
        self.err(
            offset,
            format!("{} {name}: {}", quote(n.type_name()), message.into()),
        )
    }
}

/// A field value that is not of the expected type, for a message: its
/// debug form (which holds the file's strings when it is an `MFString`)
/// bounded and escaped by [`quote`].
fn found(value: &FieldValue) -> String {
    quote(&format!("{value:?}"))
}

/// `e` with `cause` as its source (an `At` error; others are returned as
/// they are).
fn with_cause(
    e: FormatError,
    cause: impl std::error::Error + Send + Sync + 'static,
) -> FormatError {
    match e {
        FormatError::At {
            file,
            line,
            column,
            message,
            ..
        } => FormatError::At {
            file,
            line,
            column,
            message,
            cause: Some(Box::new(cause)),
        },
        other => other,
    }
}

/// Typed field access with positioned errors.
pub(crate) struct Fields<'a> {
    pub ctx: &'a Ctx<'a>,
    pub node: NodeView<'a>,
}

impl<'a> Fields<'a> {
    pub fn new(ctx: &'a Ctx<'a>, node: NodeView<'a>) -> Self {
        Fields { ctx, node }
    }

    fn value(&self, name: &str) -> Option<FieldValue> {
        self.node.field_or_default(name)
    }

    pub fn err(&self, name: &str, message: impl Into<String>) -> FormatError {
        self.ctx.field_err(self.node, name, message)
    }

    /// [`Fields::err`] with the typed error behind the message kept as its
    /// source.
    pub fn err_caused(
        &self,
        name: &str,
        cause: impl std::error::Error + Send + Sync + 'static,
    ) -> FormatError {
        with_cause(self.err(name, cause.to_string()), cause)
    }

    /// The floats of a number-typed field (its default when not written); the parser gives
    /// each f32 as the nearest to its text, so shortest spellings read back exactly.
    pub fn floats(&self, name: &str) -> Result<Vec<f32>, FormatError> {
        Ok(match self.value(name) {
            None => Vec::new(),
            Some(FieldValue::SFFloat(x)) => vec![x],
            Some(FieldValue::SFVec2f(v)) => v.to_vec(),
            Some(FieldValue::SFVec3f(v) | FieldValue::SFColor(v)) => v.to_vec(),
            Some(FieldValue::SFRotation(v)) => v.to_vec(),
            Some(FieldValue::MFFloat(v)) => v,
            Some(FieldValue::MFVec2f(v)) => v.into_iter().flatten().collect(),
            Some(FieldValue::MFVec3f(v) | FieldValue::MFColor(v)) => {
                v.into_iter().flatten().collect()
            }
            Some(FieldValue::MFRotation(v)) => v.into_iter().flatten().collect(),
            Some(FieldValue::MFInt32(v)) => v.into_iter().map(|x| x as f32).collect(),
            Some(FieldValue::SFInt32(x)) => vec![x as f32],
            Some(other) => {
                return Err(self.err(name, format!("expected numbers, found {}", found(&other))));
            }
        })
    }

    fn fixed<const N: usize>(
        &self,
        name: &str,
        default: [f32; N],
    ) -> Result<[f32; N], FormatError> {
        let v = self.floats(name)?;
        if v.is_empty() {
            return Ok(default);
        }
        v.try_into().map_err(|v: Vec<f32>| {
            self.err(name, format!("expected {N} numbers, found {}", v.len()))
        })
    }

    pub fn vec3(&self, name: &str, default: Vec3) -> Result<Vec3, FormatError> {
        self.fixed(name, default.to_array()).map(Vec3::from_array)
    }

    pub fn float(&self, name: &str, default: f32) -> Result<f32, FormatError> {
        self.fixed(name, [default]).map(|[x]| x)
    }

    pub fn rotation(&self, name: &str) -> Result<[f32; 4], FormatError> {
        self.fixed(name, [0.0, 0.0, 1.0, 0.0])
    }

    pub fn vec3s(&self, name: &str) -> Result<Vec<Vec3>, FormatError> {
        let v = self.floats(name)?;
        if v.len() % 3 != 0 {
            return Err(self.err(name, format!("{} numbers are not whole 3-vectors", v.len())));
        }
        Ok(v.chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    }

    pub fn vec2s(&self, name: &str) -> Result<Vec<Vec2>, FormatError> {
        let v = self.floats(name)?;
        if v.len() % 2 != 0 {
            return Err(self.err(name, format!("{} numbers are not whole 2-vectors", v.len())));
        }
        Ok(v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect())
    }

    pub fn rotations(&self, name: &str) -> Result<Vec<[f32; 4]>, FormatError> {
        let v = self.floats(name)?;
        if v.len() % 4 != 0 {
            return Err(self.err(name, format!("{} numbers are not whole rotations", v.len())));
        }
        Ok(v.chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect())
    }

    pub fn ints(&self, name: &str) -> Result<Vec<i32>, FormatError> {
        match self.value(name) {
            None => Ok(Vec::new()),
            Some(FieldValue::MFInt32(v)) => Ok(v),
            Some(FieldValue::SFInt32(x)) => Ok(vec![x]),
            Some(other) => {
                Err(self.err(name, format!("expected integers, found {}", found(&other))))
            }
        }
    }

    pub fn int(&self, name: &str) -> Result<i32, FormatError> {
        match self.value(name) {
            None => Ok(0),
            Some(FieldValue::SFInt32(x)) => Ok(x),
            Some(other) => Err(self.err(
                name,
                format!("expected an integer, found {}", found(&other)),
            )),
        }
    }

    /// Non-negative integers (vertex indices).
    pub fn indices(&self, name: &str) -> Result<Vec<u32>, FormatError> {
        self.ints(name)?
            .into_iter()
            .map(|i| {
                u32::try_from(i)
                    .map_err(|_| self.err(name, format!("expected indices ≥ 0, found {i}")))
            })
            .collect()
    }

    pub fn strings(&self, name: &str) -> Result<Vec<String>, FormatError> {
        match self.value(name) {
            None => Ok(Vec::new()),
            Some(FieldValue::MFString(v)) => Ok(v),
            Some(FieldValue::SFString(s)) => Ok(vec![s]),
            Some(other) => {
                Err(self.err(name, format!("expected strings, found {}", found(&other))))
            }
        }
    }

    pub fn string(&self, name: &str) -> Result<String, FormatError> {
        match self.value(name) {
            None => Ok(String::new()),
            Some(FieldValue::SFString(s)) => Ok(s),
            Some(other) => {
                Err(self.err(name, format!("expected a string, found {}", found(&other))))
            }
        }
    }

    pub fn boolean(&self, name: &str, default: bool) -> Result<bool, FormatError> {
        match self.value(name) {
            None => Ok(default),
            Some(FieldValue::SFBool(b)) => Ok(b),
            Some(other) => Err(self.err(
                name,
                format!("expected TRUE or FALSE, found {}", found(&other)),
            )),
        }
    }

    pub fn node(&self, name: &str) -> Result<Option<NodeView<'a>>, FormatError> {
        match self.value(name) {
            None | Some(FieldValue::SFNode(None)) => Ok(None),
            Some(FieldValue::SFNode(Some(id))) => Ok(Some(self.ctx.doc.node(id))),
            Some(other) => Err(self.err(name, format!("expected a node, found {}", found(&other)))),
        }
    }

    pub fn nodes(&self, name: &str) -> Result<Vec<NodeView<'a>>, FormatError> {
        let doc = self.ctx.doc;
        match self.value(name) {
            None | Some(FieldValue::SFNode(None)) => Ok(Vec::new()),
            Some(FieldValue::MFNode(ids)) => Ok(ids.into_iter().map(|id| doc.node(id)).collect()),
            Some(FieldValue::SFNode(Some(id))) => Ok(vec![doc.node(id)]),
            Some(other) => Err(self.err(name, format!("expected nodes, found {}", found(&other)))),
        }
    }
}

/// Splits `coordIndex`-style lists at -1 into polygons.
pub(crate) fn polygons(f: &Fields<'_>, name: &str) -> Result<Vec<Vec<u32>>, FormatError> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for i in f.ints(name)? {
        if i == -1 {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
        } else if i < 0 {
            return Err(f.err(name, format!("expected an index ≥ 0 or -1, found {i}")));
        } else {
            cur.push(i as u32);
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    Ok(out)
}

/// Fans a polygon into triangles (the writer writes triangles, which come
/// back unchanged).
pub(crate) fn fan(poly: &[u32]) -> impl Iterator<Item = [u32; 3]> + '_ {
    (1..poly.len().saturating_sub(1)).map(move |k| [poly[0], poly[k], poly[k + 1]])
}

/// A mesh from a `Shape` (or a bare `IndexedFaceSet`).
pub(crate) fn read_mesh<'a>(
    ctx: &'a Ctx<'a>,
    node: NodeView<'a>,
    name: String,
) -> Result<Mesh, FormatError> {
    let f = Fields::new(ctx, node);
    let (geometry, appearance) = match node.type_name() {
        "Shape" => (f.node("geometry")?, f.node("appearance")?),
        "IndexedFaceSet" => (Some(node), None),
        other => {
            return Err(ctx.node_err(
                node,
                format!(
                    "expected a Shape with an IndexedFaceSet, found {}",
                    quote(other)
                ),
            ));
        }
    };
    let mut material = Material::default();
    if let Some(app) = appearance {
        let a = Fields::new(ctx, app);
        if let Some(m) = a.node("material")? {
            let m = Fields::new(ctx, m);
            let d = Material::default();
            material.diffuse = m.fixed("diffuseColor", d.diffuse)?;
            material.specular = m.fixed("specularColor", d.specular)?;
            material.emissive = m.fixed("emissiveColor", d.emissive)?;
            material.ambient_intensity = m.float("ambientIntensity", d.ambient_intensity)?;
            material.shininess = m.float("shininess", d.shininess)?;
            material.transparency = m.float("transparency", d.transparency)?;
        }
        if let Some(t) = a.node("texture")?
            && t.type_name() == "ImageTexture"
        {
            material.texture = Fields::new(ctx, t).strings("url")?.into_iter().next();
        }
    }
    let Some(geometry) = geometry else {
        return Ok(Mesh {
            name,
            material,
            ..Mesh::default()
        });
    };
    if geometry.type_name() != "IndexedFaceSet" {
        return Err(ctx.node_err(geometry, "facekit meshes are IndexedFaceSets"));
    }
    let g = Fields::new(ctx, geometry);
    let positions = match g.node("coord")? {
        Some(c) => Fields::new(ctx, c).vec3s("point")?,
        None => Vec::new(),
    };
    let faces = polygons(&g, "coordIndex")?;
    let triangles: Vec<[u32; 3]> = faces.iter().flat_map(|p| fan(p)).collect();
    let mut normals = Vec::new();
    if let Some(n) = g.node("normal")? {
        // Only per-vertex normals indexed like the vertices map onto a Mesh;
        // other layouts are dropped and the normals computed.
        let per_vertex = g.boolean("normalPerVertex", true)? && g.ints("normalIndex")?.is_empty();
        let v = Fields::new(ctx, n).vec3s("vector")?;
        if per_vertex && v.len() == positions.len() {
            normals = v;
        }
    }
    let tex_coords = match g.node("texCoord")? {
        Some(t) => Fields::new(ctx, t).vec2s("point")?,
        None => Vec::new(),
    };
    let mut tex_triangles = Vec::new();
    let tex_faces = polygons(&g, "texCoordIndex")?;
    if !tex_faces.is_empty() {
        if tex_faces.len() != faces.len()
            || tex_faces
                .iter()
                .zip(&faces)
                .any(|(a, b)| a.len() != b.len())
        {
            return Err(g.err("texCoordIndex", "its polygons do not match coordIndex's"));
        }
        tex_triangles = tex_faces.iter().flat_map(|p| fan(p)).collect();
    }
    Ok(Mesh {
        name,
        positions,
        normals,
        tex_coords,
        triangles,
        tex_triangles,
        material,
        parent: None,
        // VRML97's default, as any VRML browser shows the file.
        solid: g.boolean("solid", true)?,
    })
}

pub(crate) fn read_transform<'a>(
    ctx: &'a Ctx<'a>,
    node: NodeView<'a>,
    name: String,
) -> Result<Transform, FormatError> {
    if node.type_name() != "Transform" {
        return Err(ctx.node_err(node, "expected a Transform"));
    }
    let f = Fields::new(ctx, node);
    let so = f.rotation("scaleOrientation")?;
    if so[3] != 0.0 {
        return Err(f.err(
            "scaleOrientation",
            "facekit transforms have no scaleOrientation; expected a zero angle",
        ));
    }
    Ok(Transform {
        name,
        role: TransformRole::Other,
        parent: None,
        translation: f.vec3("translation", Vec3::ZERO)?,
        rotation: f.rotation("rotation")?,
        scale: f.vec3("scale", Vec3::ONE)?,
        center: f.vec3("center", Vec3::ZERO)?,
    })
}

/// Walks the scene graph from the roots and gives each listed transform and
/// mesh its nearest listed ancestor transform (first occurrence wins).
pub(crate) fn assign_parents<'a>(
    starts: Vec<NodeView<'a>>,
    transform_ids: &[NodeId],
    mesh_ids: &[NodeId],
    transforms: &mut [Transform],
    meshes: &mut [Mesh],
    skip: &dyn Fn(NodeView<'_>) -> bool,
) {
    let t_index: HashMap<NodeId, usize> = transform_ids
        .iter()
        .enumerate()
        .map(|(i, &n)| (n, i))
        .collect();
    let m_index: HashMap<NodeId, usize> =
        mesh_ids.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let mut t_seen = vec![false; transforms.len()];
    let mut m_seen = vec![false; meshes.len()];
    let mut visited = HashSet::new();
    let mut stack: Vec<(NodeView<'a>, Option<usize>)> =
        starts.into_iter().rev().map(|n| (n, None)).collect();
    while let Some((node, parent)) = stack.pop() {
        if skip(node) || !visited.insert(node.id()) {
            continue;
        }
        let mut current = parent;
        if let Some(&t) = t_index.get(&node.id())
            && !t_seen[t]
        {
            t_seen[t] = true;
            transforms[t].parent = parent;
            current = Some(t);
        }
        if let Some(&m) = m_index.get(&node.id())
            && !m_seen[m]
        {
            m_seen[m] = true;
            meshes[m].parent = parent;
        }
        let children = node.child_nodes();
        for c in children.into_iter().rev() {
            stack.push((c, current));
        }
    }
}

fn role(s: &str) -> Option<TransformRole> {
    Some(match s {
        "Head" => TransformRole::Head,
        "LeftEye" => TransformRole::LeftEye,
        "RightEye" => TransformRole::RightEye,
        "Jaw" => TransformRole::Jaw,
        "UpperTeeth" => TransformRole::UpperTeeth,
        "LowerTeeth" => TransformRole::LowerTeeth,
        "Tongue" => TransformRole::Tongue,
        "Other" => TransformRole::Other,
        _ => return None,
    })
}

/// Positions of each table node, to point validation errors at.
pub(crate) struct TableSpans {
    pub fats: Vec<(usize, Vec<usize>, Vec<usize>)>,
    pub model: usize,
}

/// Validates a model read from `doc`, turning a [`ModelError`] into a
/// positioned [`FormatError`].
pub(crate) fn validate_at(
    ctx: &Ctx<'_>,
    model: FaceModel,
    spans: &TableSpans,
) -> Result<FaceModel, FormatError> {
    match model.validate() {
        Ok(()) => Ok(model),
        Err(e) => {
            let offset = match &e {
                ModelError::Table { table, .. } => {
                    spans
                        .fats
                        .get(table.fat)
                        .map_or(spans.model, |(fat, m, t)| {
                            let list = if table.kind == TableKind::Mesh { m } else { t };
                            list.get(table.index).copied().unwrap_or(*fat)
                        })
                }
                ModelError::BadTarget { fat, .. } => {
                    spans.fats.get(*fat).map_or(spans.model, |f| f.0)
                }
                _ => spans.model,
            };
            Err(ctx.err_caused(offset, quoted_names(e)))
        }
    }
}

/// `e` with the names it shows (the file's mesh, transform and deformation
/// names) bounded and escaped by [`quote`], as every message quotes input.
fn quoted_names(e: ModelError) -> ModelError {
    match e {
        ModelError::Mesh {
            mesh,
            name,
            problem,
        } => ModelError::Mesh {
            mesh,
            name: quote(&name),
            problem,
        },
        ModelError::Transform {
            transform,
            name,
            problem,
        } => ModelError::Transform {
            transform,
            name: quote(&name),
            problem,
        },
        ModelError::DuplicateName { what, name } => ModelError::DuplicateName {
            what,
            name: quote(&name),
        },
        ModelError::Deformation {
            index,
            name,
            problem,
        } => ModelError::Deformation {
            index,
            name: quote(&name),
            problem,
        },
        other => other,
    }
}

fn is_facekit(n: NodeView<'_>) -> bool {
    n.proto().is_some() && n.type_name().starts_with("FaceKit")
}

pub(crate) fn read_ctx<'a>(ctx: &'a Ctx<'a>) -> Result<FaceModel, FormatError> {
    let doc = ctx.doc;
    let models: Vec<NodeView<'_>> = doc
        .roots()
        .filter(|n| n.type_name() == "FaceKitModel")
        .collect();
    let model_node = match models.as_slice() {
        [one] => *one,
        [] => {
            if super::bifs::has_fdp(doc) {
                return super::bifs::read_bifs(ctx);
            }
            return Err(ctx.err(
                0,
                "expected a FaceKitModel node (a facekit face model) or an MPEG-4 FDP node",
            ));
        }
        [_, second, ..] => {
            return Err(ctx.node_err(*second, "a file holds one FaceKitModel; found another"));
        }
    };
    let mf = Fields::new(ctx, model_node);
    let version = mf.int("version")?;
    if version != VERSION {
        return Err(mf.err(
            "version",
            format!("this facekit reads format {VERSION}, found {version}"),
        ));
    }
    let mesh_nodes = mf.nodes("meshes")?;
    let transform_nodes = mf.nodes("transforms")?;
    let names_of = |field: &str, nodes: &[NodeView<'_>]| -> Result<Vec<String>, FormatError> {
        let names = mf.strings(field)?;
        if names.is_empty() {
            nodes
                .iter()
                .map(|n| {
                    n.def_name().map(str::to_string).ok_or_else(|| {
                        ctx.node_err(
                            *n,
                            "needs a DEF name or an entry in meshNames/transformNames",
                        )
                    })
                })
                .collect()
        } else if names.len() != nodes.len() {
            Err(mf.err(
                field,
                format!("{} names for {} nodes", names.len(), nodes.len()),
            ))
        } else {
            Ok(names)
        }
    };
    let mesh_names = names_of("meshNames", &mesh_nodes)?;
    let transform_names = names_of("transformNames", &transform_nodes)?;
    let mut meshes = Vec::with_capacity(mesh_nodes.len());
    for (n, name) in mesh_nodes.iter().zip(mesh_names) {
        meshes.push(read_mesh(ctx, *n, name)?);
    }
    let mut transforms = Vec::with_capacity(transform_nodes.len());
    for (n, name) in transform_nodes.iter().zip(transform_names) {
        transforms.push(read_transform(ctx, *n, name)?);
    }
    let roles = mf.strings("transformRoles")?;
    if !roles.is_empty() && roles.len() != transforms.len() {
        return Err(mf.err(
            "transformRoles",
            format!("{} roles for {} transforms", roles.len(), transforms.len()),
        ));
    }
    for (t, r) in transforms.iter_mut().zip(&roles) {
        t.role = role(r).ok_or_else(|| {
            mf.err("transformRoles", format!("expected Head, LeftEye, RightEye, Jaw, UpperTeeth, LowerTeeth, Tongue or Other, found \"{}\"", quote(r)))
        })?;
    }
    let mesh_ids: Vec<NodeId> = mesh_nodes.iter().map(|n| n.id()).collect();
    let transform_ids: Vec<NodeId> = transform_nodes.iter().map(|n| n.id()).collect();
    assign_parents(
        doc.roots().collect(),
        &transform_ids,
        &mesh_ids,
        &mut transforms,
        &mut meshes,
        &is_facekit,
    );

    let fapu = mf.floats("fapu")?;
    let fapu_override = match fapu.as_slice() {
        [] => None,
        &[irisd0, es0, ens0, mns0, mw0] => Some(Fapu {
            irisd0,
            es0,
            ens0,
            mns0,
            mw0,
        }),
        other => {
            return Err(mf.err(
                "fapu",
                format!(
                    "expected IRISD0 ES0 ENS0 MNS0 MW0 (5 numbers), found {}",
                    other.len()
                ),
            ));
        }
    };
    let meta = mf.strings("metadata")?;
    if meta.len() % 2 != 0 {
        return Err(mf.err(
            "metadata",
            "expected key value pairs, found an odd number of strings",
        ));
    }
    let metadata: BTreeMap<String, String> = meta
        .chunks_exact(2)
        .map(|c| (c[0].clone(), c[1].clone()))
        .collect();
    if metadata.len() * 2 != meta.len() {
        return Err(mf.err("metadata", "a key appears twice"));
    }
    let fdp = match mf.node("fdp")? {
        Some(n) => read_fdp(ctx, n, meshes.len())?,
        None => Fdp::default(),
    };

    let mesh_index: HashMap<NodeId, usize> =
        mesh_ids.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let transform_index: HashMap<NodeId, usize> = transform_ids
        .iter()
        .enumerate()
        .map(|(i, &n)| (n, i))
        .collect();
    let target_of = |f: &Fields<'_>,
                     index: &HashMap<NodeId, usize>,
                     what: &str|
     -> Result<usize, FormatError> {
        match f.node("target")? {
            Some(n) => index.get(&n.id()).copied().ok_or_else(|| {
                f.err(
                    "target",
                    format!(
                        "expected USE of a {what} listed in FaceKitModel, found {}",
                        n.def_name().unwrap_or(n.type_name())
                    ),
                )
            }),
            None => Err(f.err("target", format!("expected USE of a {what}, found NULL"))),
        }
    };

    let mut fats = Vec::new();
    let mut spans = TableSpans {
        fats: Vec::new(),
        model: model_node.span().start,
    };
    let mut extra_deformations = Vec::new();
    for node in doc.roots() {
        match node.type_name() {
            "FaceKitFAT" => {
                let f = Fields::new(ctx, node);
                let (fap, vis, exp) = (f.int("fap")?, f.int("viseme")?, f.int("expression")?);
                let target = match (fap, vis, exp) {
                    (n, 0, 0) if n != 0 => FatTarget::LowLevel(usize::try_from(n).unwrap_or(0)),
                    (0, n, 0) if n != 0 => FatTarget::Viseme(u8::try_from(n).unwrap_or(0)),
                    (0, 0, n) if n != 0 => FatTarget::Expression(u8::try_from(n).unwrap_or(0)),
                    _ => return Err(ctx.node_err(
                        node,
                        "expected exactly one of fap (3..68), viseme (1..14), expression (1..6)",
                    )),
                };
                if !target.is_valid() {
                    return Err(ctx.node_err(
                        node,
                        format!("{target} is not a FAP 3..68, viseme 1..14 or expression 1..6"),
                    ));
                }
                let mut fat = FaceAnimationTable {
                    target,
                    meshes: Vec::new(),
                    transforms: Vec::new(),
                };
                let (mut ms, mut ts) = (Vec::new(), Vec::new());
                for t in f.nodes("meshTables")? {
                    ms.push(t.span().start);
                    fat.meshes.push(read_mesh_table(ctx, t, &|f| {
                        target_of(f, &mesh_index, "mesh's Shape")
                    })?);
                }
                for t in f.nodes("transformTables")? {
                    ts.push(t.span().start);
                    fat.transforms.push(read_transform_table(ctx, t, &|f| {
                        target_of(f, &transform_index, "Transform")
                    })?);
                }
                spans.fats.push((node.span().start, ms, ts));
                fats.push(fat);
            }
            "FaceKitDeformation" => {
                let f = Fields::new(ctx, node);
                let vertices = f.indices("vertices")?;
                let displacements = f.vec3s("displacements")?;
                if vertices.len() != displacements.len() {
                    return Err(f.err(
                        "displacements",
                        format!(
                            "{} displacements for {} vertices",
                            displacements.len(),
                            vertices.len()
                        ),
                    ));
                }
                extra_deformations.push(Deformation {
                    kind: f.string("kind")?,
                    name: f.string("name")?,
                    mesh: target_of(&f, &mesh_index, "mesh's Shape")?,
                    vertices,
                    displacements,
                });
            }
            _ => {}
        }
    }
    let model = FaceModel {
        name: mf.string("name")?,
        meshes,
        transforms,
        fdp,
        fapu_override,
        fats,
        extra_deformations,
        metadata,
    };
    validate_at(ctx, model, &spans)
}

fn read_fdp<'a>(
    ctx: &'a Ctx<'a>,
    node: NodeView<'a>,
    mesh_count: usize,
) -> Result<Fdp, FormatError> {
    if node.type_name() != "FaceKitFDP" {
        return Err(ctx.node_err(node, "expected a FaceKitFDP"));
    }
    let f = Fields::new(ctx, node);
    let labels = f.strings("featurePoints")?;
    let meshes = f.ints("mesh")?;
    let vertices = f.indices("vertex")?;
    if meshes.len() != labels.len() || vertices.len() != labels.len() {
        return Err(f.err(
            "featurePoints",
            format!(
                "{} labels, {} mesh and {} vertex entries; expected as many of each",
                labels.len(),
                meshes.len(),
                vertices.len()
            ),
        ));
    }
    let plabels = f.strings("positionPoints")?;
    let positions = f.vec3s("positions")?;
    if plabels.len() != positions.len() {
        return Err(f.err(
            "positions",
            format!(
                "{} positions for {} positionPoints",
                positions.len(),
                plabels.len()
            ),
        ));
    }
    let mut points = BTreeMap::new();
    let mut add = |field: &str, label: &str, b: FeaturePointBinding| -> Result<(), FormatError> {
        let p: FeaturePoint =
            label
                .parse()
                .map_err(|e: crate::feature_points::ParseFeaturePointError| {
                    // The error's Display shows the label whole: bound and escape
                    // it first (a 10 MB label, a NUL byte).
                    f.err_caused(
                        field,
                        crate::feature_points::ParseFeaturePointError(quote(&e.0)),
                    )
                })?;
        crate::feature_points::check_known(p).map_err(|e| f.err_caused(field, e))?;
        if points.insert(p, b).is_some() {
            return Err(f.err(field, format!("feature point {p} is bound twice")));
        }
        Ok(())
    };
    for ((label, &mesh), &vertex) in labels.iter().zip(&meshes).zip(&vertices) {
        let mesh = usize::try_from(mesh)
            .ok()
            .filter(|&m| m < mesh_count)
            .ok_or_else(|| {
                f.err(
                    "mesh",
                    format!(
                        "expected an index into FaceKitModel.meshes (0..{mesh_count}), found {mesh}"
                    ),
                )
            })?;
        add(
            "featurePoints",
            label,
            FeaturePointBinding::Vertex { mesh, vertex },
        )?;
    }
    for (label, &p) in plabels.iter().zip(&positions) {
        add("positionPoints", label, FeaturePointBinding::Position(p))?;
    }
    Ok(Fdp { points })
}

type TargetFn<'x> = dyn Fn(&Fields<'_>) -> Result<usize, FormatError> + 'x;

fn read_mesh_table<'a>(
    ctx: &'a Ctx<'a>,
    node: NodeView<'a>,
    target: &TargetFn<'_>,
) -> Result<MeshTable, FormatError> {
    if node.type_name() != "FaceKitMeshTable" {
        return Err(ctx.node_err(node, "expected a FaceKitMeshTable"));
    }
    let f = Fields::new(ctx, node);
    let mesh = target(&f)?;
    let vertices = f.indices("vertices")?;
    let Some(interp) = f.node("interpolator")? else {
        return Err(f.err(
            "interpolator",
            "expected a CoordinateInterpolator, found NULL",
        ));
    };
    if interp.type_name() != "CoordinateInterpolator" {
        return Err(f.err(
            "interpolator",
            format!(
                "expected a CoordinateInterpolator, found {}",
                interp.type_name()
            ),
        ));
    }
    let i = Fields::new(ctx, interp);
    let borders = i.floats("key")?;
    let displacements = i.vec3s("keyValue")?;
    if displacements.len() != borders.len() * vertices.len() {
        return Err(i.err(
            "keyValue",
            format!(
                "{} values; {} keys × {} vertices expected",
                displacements.len(),
                borders.len(),
                vertices.len()
            ),
        ));
    }
    Ok(MeshTable {
        mesh,
        borders,
        vertices,
        displacements,
    })
}

fn read_transform_table<'a>(
    ctx: &'a Ctx<'a>,
    node: NodeView<'a>,
    target: &TargetFn<'_>,
) -> Result<TransformTable, FormatError> {
    if node.type_name() != "FaceKitTransformTable" {
        return Err(ctx.node_err(node, "expected a FaceKitTransformTable"));
    }
    let f = Fields::new(ctx, node);
    let transform = target(&f)?;
    let mut borders: Option<(Vec<f32>, &str)> = None;
    let mut part =
        |field: &'static str, kind: &str| -> Result<Option<(Fields<'a>, Vec<f32>)>, FormatError> {
            let Some(n) = f.node(field)? else {
                return Ok(None);
            };
            if n.type_name() != kind {
                return Err(f.err(
                    field,
                    format!("expected a {kind}, found {}", quote(n.type_name())),
                ));
            }
            let i = Fields::new(ctx, n);
            let key = i.floats("key")?;
            match &borders {
                Some((b, first)) if *b != key => {
                    return Err(i.err(
                    "key",
                    format!(
                        "differs from the key of {first}; a table's interpolators share their key"
                    ),
                ));
                }
                Some(_) => {}
                None => borders = Some((key.clone(), field)),
            }
            Ok(Some((i, key)))
        };
    let mut table = TransformTable {
        transform,
        borders: Vec::new(),
        rotations: Vec::new(),
        translations: Vec::new(),
        scales: Vec::new(),
    };
    if let Some((i, key)) = part("rotation", "OrientationInterpolator")? {
        table.rotations = i.rotations("keyValue")?;
        if table.rotations.len() != key.len() {
            return Err(i.err(
                "keyValue",
                format!("{} rotations for {} keys", table.rotations.len(), key.len()),
            ));
        }
    }
    if let Some((i, key)) = part("translation", "PositionInterpolator")? {
        table.translations = i.vec3s("keyValue")?;
        if table.translations.len() != key.len() {
            return Err(i.err(
                "keyValue",
                format!(
                    "{} translations for {} keys",
                    table.translations.len(),
                    key.len()
                ),
            ));
        }
    }
    if let Some((i, key)) = part("scale", "PositionInterpolator")? {
        table.scales = i.vec3s("keyValue")?;
        if table.scales.len() != key.len() {
            return Err(i.err(
                "keyValue",
                format!("{} scales for {} keys", table.scales.len(), key.len()),
            ));
        }
    }
    table.borders = match borders {
        Some((b, _)) => b,
        None => f.floats("key")?,
    };
    Ok(table)
}
