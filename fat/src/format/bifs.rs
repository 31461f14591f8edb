//! Reading the MPEG-4 BIFS form of a face model: `FDP { featurePointsCoord
//! faceDefTables [FaceDefTables {...}] faceSceneGraph [...] }` with
//! `FaceDefMesh` and `FaceDefTransform` tables (`reference/mpeg4-fba.md` §6).
//!
//! BIFS nodes are not VRML97 node types. A file may declare them by PROTO
//! or use them without declaration: [`super::read`] parses with
//! `vrml_parser::Limits::mpeg4_face_nodes`, so the parser types undeclared
//! ones by its MPEG-4 catalogue (the same fields as [`declaration`]) in any
//! encoding it reads (UTF-8, UTF-16, gzip), and errors point into the file as
//! written.
//!
//! What the BIFS tables mean (⚠ from the reference, not the ISO text):
//! - `featurePointsCoord` lists the 84 feature points in ascending label
//!   order; each is bound to a mesh vertex lying within 1e-4 of the face's
//!   size of it, or else kept as a fixed position. FAPU are measured on these
//!   points and stored as the model's `fapu_override`, because they are the
//!   units the slopes were given in.
//! - `FaceDefMesh.displacements` are slopes per interval, vertex-major, in
//!   model units per FAPU count ([`crate::MeshTable::from_slopes`]); for
//!   visemes and expressions (fapID 1 and 2) the unit is 1.
//! - `FaceDefTransform.fieldId` 1 drives rotation, 2 scale, 3 translation.

use std::collections::{BTreeMap, HashMap};

use glam::Vec3;
use vrml_parser::{NodeId, NodeView};

use super::FormatError;
use super::read::{
    Ctx, Fields, TableSpans, assign_parents, read_mesh, read_transform, validate_at,
};
use crate::eval::TransformField;
use crate::model::{
    FaceAnimationTable, FaceModel, Fapu, FatTarget, Fdp, FeaturePointBinding, MeshTable, Transform,
};

/// The BIFS face node types, which the reader declares when a file uses
/// them without a PROTO.
pub const BIFS_NODES: [&str; 9] = [
    "Face",
    "FDP",
    "FaceDefTables",
    "FaceDefMesh",
    "FaceDefTransform",
    "FAP",
    "Viseme",
    "Expression",
    "FIT",
];

/// Whether `name` is one of [`BIFS_NODES`].
pub fn is_bifs_node_name(name: &str) -> bool {
    BIFS_NODES.contains(&name)
}

/// PROTO declarations of the BIFS face nodes with their BIFS fields (GPAC's
/// templates), one per entry of [`BIFS_NODES`]. Node-typed BIFS fields
/// (`SFFDPNode`, `MFFaceDefTablesNode` ...) are SFNode / MFNode.
pub fn declaration(name: &str) -> Option<String> {
    let body = match name {
        "Face" => "exposedField SFNode fap NULL exposedField SFNode fdp NULL exposedField SFNode fit NULL \
                   exposedField SFNode ttsSource NULL exposedField MFNode renderedFace []"
            .to_string(),
        "FDP" => "exposedField SFNode featurePointsCoord NULL exposedField SFNode textureCoord NULL \
                  exposedField MFNode faceDefTables [] exposedField MFNode faceSceneGraph [] \
                  field SFBool useOrthoTexture FALSE"
            .to_string(),
        "FaceDefTables" => "field SFInt32 fapID 1 field SFInt32 highLevelSelect 1 \
                            exposedField MFNode faceDefMesh [] exposedField MFNode faceDefTransform []"
            .to_string(),
        "FaceDefMesh" => "field SFNode faceSceneGraphNode NULL field MFInt32 intervalBorders [] \
                          field MFInt32 coordIndex [] field MFVec3f displacements []"
            .to_string(),
        "FaceDefTransform" => "field SFNode faceSceneGraphNode NULL field SFInt32 fieldId 1 \
                               field SFRotation rotationDef 0 0 1 0 field SFVec3f scaleDef 1 1 1 \
                               field SFVec3f translationDef 0 0 0"
            .to_string(),
        "FAP" => {
            let mut s = "exposedField SFNode viseme NULL exposedField SFNode expression NULL".to_string();
            for f in &crate::fap::FAPS[2..] {
                s.push_str(" exposedField SFInt32 ");
                s.push_str(f.bifs_name);
                s.push_str(" 0");
            }
            s
        }
        "Viseme" => "exposedField SFInt32 viseme_select1 0 exposedField SFInt32 viseme_select2 0 \
                     exposedField SFInt32 viseme_blend 0 exposedField SFBool viseme_def FALSE"
            .to_string(),
        "Expression" => "exposedField SFInt32 expression_select1 0 exposedField SFInt32 expression_intensity1 0 \
                         exposedField SFInt32 expression_select2 0 exposedField SFInt32 expression_intensity2 0 \
                         exposedField SFBool init_face FALSE exposedField SFBool expression_def FALSE"
            .to_string(),
        "FIT" => "exposedField MFInt32 FAPs [] exposedField MFInt32 Graph [] exposedField MFInt32 numeratorExp [] \
                  exposedField MFInt32 denominatorExp [] exposedField MFInt32 numeratorImpulse [] \
                  exposedField MFInt32 numeratorTerms [] exposedField MFInt32 denominatorTerms [] \
                  exposedField MFFloat numeratorCoefs [] exposedField MFFloat denominatorCoefs []"
            .to_string(),
        _ => return None,
    };
    Some(format!("PROTO {name} [ {body} ] {{ Group {{}} }}"))
}

/// All of [`BIFS_NODES`]' declarations on one line.
pub fn declarations_line(skip: &dyn Fn(&str) -> bool) -> String {
    BIFS_NODES
        .iter()
        .filter(|n| !skip(n))
        .filter_map(|n| declaration(n))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Whether the document holds an `FDP` node (outside PROTO bodies).
pub(crate) fn has_fdp(doc: &vrml_parser::Document) -> bool {
    doc.nodes()
        .any(|n| n.type_name() == "FDP" && n.in_proto().is_none())
}

/// The Shapes and Transforms of a face scene graph, depth first, each once.
fn collect<'a>(
    ctx: &'a Ctx<'a>,
    starts: &[NodeView<'a>],
) -> (Vec<NodeView<'a>>, Vec<NodeView<'a>>) {
    let (mut shapes, mut transforms) = (Vec::new(), Vec::new());
    let mut seen = std::collections::HashSet::new();
    let mut stack: Vec<NodeView<'a>> = starts.iter().rev().copied().collect();
    while let Some(n) = stack.pop() {
        if !seen.insert(n.id()) || is_bifs_node_name(n.type_name()) {
            continue;
        }
        match n.type_name() {
            "Shape" => {
                let geometry = Fields::new(ctx, n).node("geometry").ok().flatten();
                if geometry.is_some_and(|g| g.type_name() == "IndexedFaceSet") {
                    shapes.push(n);
                }
                continue;
            }
            "Transform" => transforms.push(n),
            _ => {}
        }
        for c in n.child_nodes().into_iter().rev() {
            stack.push(c);
        }
    }
    (shapes, transforms)
}

fn unique_names(nodes: &[NodeView<'_>], prefix: &str) -> Vec<String> {
    let mut used = std::collections::HashSet::new();
    nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let mut name = n
                .def_name()
                .map_or_else(|| format!("{prefix}_{i}"), str::to_string);
            while !used.insert(name.clone()) {
                name.push('_');
            }
            name
        })
        .collect()
}

pub(crate) fn read_bifs<'a>(ctx: &'a Ctx<'a>) -> Result<FaceModel, FormatError> {
    let doc = ctx.doc;
    let fdps: Vec<NodeView<'_>> = doc
        .nodes()
        .filter(|n| n.type_name() == "FDP" && n.in_proto().is_none())
        .collect();
    let fdp_node = match fdps.as_slice() {
        [one] => *one,
        [_, second, ..] => {
            return Err(ctx.node_err(*second, "a file holds one face; found a second FDP"));
        }
        [] => return Err(ctx.err(0, "expected an FDP node")),
    };
    let f = Fields::new(ctx, fdp_node);
    let graph = f.nodes("faceSceneGraph")?;
    let (shapes, transform_nodes) = collect(ctx, &graph);
    let mut meshes = Vec::with_capacity(shapes.len());
    for (n, name) in shapes.iter().zip(unique_names(&shapes, "mesh")) {
        meshes.push(read_mesh(ctx, *n, name)?);
    }
    let mut transforms: Vec<Transform> = Vec::with_capacity(transform_nodes.len());
    for (n, name) in transform_nodes
        .iter()
        .zip(unique_names(&transform_nodes, "transform"))
    {
        transforms.push(read_transform(ctx, *n, name)?);
    }
    let shape_ids: Vec<NodeId> = shapes.iter().map(|n| n.id()).collect();
    let transform_ids: Vec<NodeId> = transform_nodes.iter().map(|n| n.id()).collect();
    // Parents within the face scene graph, walked from its roots.
    assign_parents(
        graph.clone(),
        &transform_ids,
        &shape_ids,
        &mut transforms,
        &mut meshes,
        &|n| is_bifs_node_name(n.type_name()),
    );

    // Feature points.
    let points = match f.node("featurePointsCoord")? {
        Some(c) => Fields::new(ctx, c).vec3s("point")?,
        None => Vec::new(),
    };
    let all = &crate::feature_points::ALL;
    if !points.is_empty() && points.len() != all.len() {
        return Err(f.err(
            "featurePointsCoord",
            format!(
                "expected the {} feature points in label order (2.1 ... 11.6), found {}",
                all.len(),
                points.len()
            ),
        ));
    }
    let (lo, hi) = meshes.iter().flat_map(|m| &m.positions).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let tolerance = if lo.x <= hi.x {
        (hi - lo).length() * 1e-4
    } else {
        0.0
    };
    let mut fdp = Fdp::default();
    for (info, &p) in all.iter().zip(&points) {
        let mut best: Option<(f32, usize, u32)> = None;
        for (mi, m) in meshes.iter().enumerate() {
            for (vi, v) in m.positions.iter().enumerate() {
                let d = v.distance(p);
                if d <= tolerance && best.is_none_or(|b| d < b.0) {
                    best = Some((d, mi, vi as u32));
                }
            }
        }
        let binding = match best {
            Some((_, mesh, vertex)) => FeaturePointBinding::Vertex { mesh, vertex },
            None => FeaturePointBinding::Position(p),
        };
        fdp.points.insert(info.point, binding);
    }
    let fapu: Option<Fapu> = if points.is_empty() {
        None
    } else {
        let positions = Fdp {
            points: all
                .iter()
                .zip(&points)
                .map(|(i, &p)| (i.point, FeaturePointBinding::Position(p)))
                .collect(),
        };
        Fapu::from_fdp(&positions, &[]).ok()
    };

    // Tables.
    let mut mesh_index: HashMap<NodeId, usize> = HashMap::new();
    for (i, s) in shapes.iter().enumerate() {
        mesh_index.insert(s.id(), i);
        if let Ok(Some(g)) = Fields::new(ctx, *s).node("geometry") {
            mesh_index.insert(g.id(), i);
        }
    }
    let transform_index: HashMap<NodeId, usize> = transform_ids
        .iter()
        .enumerate()
        .map(|(i, &n)| (n, i))
        .collect();
    let mut fats = Vec::new();
    let mut spans = TableSpans {
        fats: Vec::new(),
        model: fdp_node.span().start,
    };
    for t in f.nodes("faceDefTables")? {
        if t.type_name() != "FaceDefTables" {
            return Err(ctx.node_err(t, "expected FaceDefTables"));
        }
        let tf = Fields::new(ctx, t);
        let fap_id = tf.int("fapID")?;
        let select = tf.int("highLevelSelect")?;
        let target = match fap_id {
            1 => FatTarget::Viseme(u8::try_from(select).unwrap_or(0)),
            2 => FatTarget::Expression(u8::try_from(select).unwrap_or(0)),
            3..=68 => FatTarget::LowLevel(fap_id as usize),
            _ => return Err(tf.err("fapID", format!("expected 1..68, found {fap_id}"))),
        };
        if !target.is_valid() {
            return Err(tf.err(
                "highLevelSelect",
                format!("expected viseme 1..14 or expression 1..6, found {select}"),
            ));
        }
        let unit = match target {
            FatTarget::LowLevel(n) => {
                let kind = crate::fap::FAPS[n - 1]
                    .unit
                    .expect("low-level FAPs have a unit");
                if kind.is_angle() {
                    crate::fap::AU_RADIANS
                } else {
                    match &fapu {
                        Some(fu) => fu.unit(kind),
                        None => {
                            return Err(tf.err(
                                "fapID",
                                format!("FAP {n} counts in {}, but the FDP's featurePointsCoord gives no FAPU", kind.name()),
                            ));
                        }
                    }
                }
            }
            _ => 1.0,
        };
        let mut fat = FaceAnimationTable {
            target,
            meshes: Vec::new(),
            transforms: Vec::new(),
        };
        let (mut ms, mut ts) = (Vec::new(), Vec::new());
        for m in tf.nodes("faceDefMesh")? {
            ms.push(m.span().start);
            let mf = Fields::new(ctx, m);
            let target = mf.node("faceSceneGraphNode")?;
            let mesh = target
                .and_then(|n| mesh_index.get(&n.id()).copied())
                .ok_or_else(|| {
                    mf.err(
                        "faceSceneGraphNode",
                        "expected USE of an IndexedFaceSet (or Shape) of the FDP's faceSceneGraph",
                    )
                })?;
            let borders = mf.floats("intervalBorders")?;
            let vertices = mf.indices("coordIndex")?;
            let slopes = mf.vec3s("displacements")?;
            let intervals = borders.len().saturating_sub(1);
            if slopes.len() != vertices.len() * intervals {
                return Err(mf.err(
                    "displacements",
                    format!(
                        "{} values; {} vertices × {} intervals expected",
                        slopes.len(),
                        vertices.len(),
                        intervals
                    ),
                ));
            }
            // facekit keeps vertices ascending: sort them with their slopes.
            let mut order: Vec<usize> = (0..vertices.len()).collect();
            order.sort_by_key(|&k| vertices[k]);
            if let Some(w) = order.windows(2).find(|w| vertices[w[0]] == vertices[w[1]]) {
                return Err(mf.err(
                    "coordIndex",
                    format!("vertex {} appears twice", vertices[w[0]]),
                ));
            }
            let sorted: Vec<u32> = order.iter().map(|&k| vertices[k]).collect();
            let sorted_slopes: Vec<Vec3> = order
                .iter()
                .flat_map(|&k| slopes[k * intervals..(k + 1) * intervals].iter().copied())
                .collect();
            let table = MeshTable::from_slopes(mesh, borders, sorted, &sorted_slopes, unit)
                .map_err(|e| mf.err_caused("intervalBorders", e))?;
            fat.meshes.push(table);
        }
        for d in tf.nodes("faceDefTransform")? {
            ts.push(d.span().start);
            let df = Fields::new(ctx, d);
            let target = df.node("faceSceneGraphNode")?;
            let transform = target
                .and_then(|n| transform_index.get(&n.id()).copied())
                .ok_or_else(|| {
                    df.err(
                        "faceSceneGraphNode",
                        "expected USE of a Transform of the FDP's faceSceneGraph",
                    )
                })?;
            let id = df.int("fieldId")?;
            let field = TransformField::from_field_id(id).ok_or_else(|| {
                df.err(
                    "fieldId",
                    format!("expected 1 (rotation), 2 (scale) or 3 (translation), found {id}"),
                )
            })?;
            fat.transforms.push(crate::model::TransformTable::from_bifs(
                transform,
                field,
                df.rotation("rotationDef")?,
                df.vec3("scaleDef", Vec3::ONE)?,
                df.vec3("translationDef", Vec3::ZERO)?,
                unit,
            ));
        }
        spans.fats.push((t.span().start, ms, ts));
        fats.push(fat);
    }
    let name = ctx
        .file
        .rsplit(['/', '\\'])
        .next()
        .map(|f| f.split('.').next().unwrap_or(f))
        .unwrap_or_default()
        .to_string();
    let mut metadata = BTreeMap::new();
    metadata.insert("format".to_string(), "MPEG-4 BIFS FDP".to_string());
    let model = FaceModel {
        name,
        meshes,
        transforms,
        fdp,
        fapu_override: fapu,
        fats,
        extra_deformations: Vec::new(),
        metadata,
    };
    validate_at(ctx, model, &spans)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_parse_and_fap_fields_are_unique() {
        let text = format!("#VRML V2.0 utf8\n{}\n", declarations_line(&|_| false));
        let doc = vrml_parser::parse(&text, "decl.wrl").unwrap();
        assert_eq!(doc.protos().count(), BIFS_NODES.len());
        let mut names: Vec<&str> = crate::fap::FAPS[2..].iter().map(|f| f.bifs_name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 66);
    }

    /// The parser's built-in BIFS catalogue (used for undeclared nodes) and these PROTO
    /// declarations (for writing declared files) give every node the same fields.
    #[test]
    fn parser_catalogue_matches_the_declarations() {
        let text = format!("#VRML V2.0 utf8\n{}\n", declarations_line(&|_| false));
        let doc = vrml_parser::parse(&text, "decl.wrl").unwrap();
        let cat = vrml_parser::catalogue::mpeg4_face_nodes();
        assert_eq!(cat.len(), BIFS_NODES.len());
        for p in doc.protos() {
            let spec = vrml_parser::catalogue::mpeg4_face_node(p.name())
                .unwrap_or_else(|| panic!("{} not in the parser's catalogue", p.name()));
            let ours: Vec<_> = p
                .interface()
                .map(|f| (f.name().to_string(), f.access(), f.field_type()))
                .collect();
            let theirs: Vec<_> = spec
                .fields
                .iter()
                .map(|f| (f.name.to_string(), f.access, f.ty))
                .collect();
            assert_eq!(ours, theirs, "{}", p.name());
        }
    }
}
