//! The VRML97 geometry nodes as primitives (ISO/IEC 14772-1 6.x; texture
//! mappings as the standard gives them for each node).

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::f32::consts::{PI, TAU};

use glam::{Quat, Vec2, Vec3};
use vrml_parser::{FieldValue, NodeId, Scene, SceneNode};

use crate::fields::*;
use crate::mesh::{Attr, Mode, PolyMesh, Prim, default_uvs, triangles};
use crate::{ExportError, label};

/// What building one geometry node needs to know from around it.
pub(crate) struct GeometryCtx<'a> {
    pub scene: &'a Scene,
    /// The Shape's appearance has a texture (so default texture
    /// coordinates are made where the node gives none).
    pub textured: bool,
    /// Segments around a Sphere, Cylinder or Cone.
    pub segments: u32,
    /// Most vertices one node may make.
    pub max_vertices: usize,
    /// Keep the polygons beside the triangles (an interpolator animates the
    /// node's points or normals).
    pub keep_mesh: bool,
    /// The font Text is drawn with, if one was given.
    pub font: Option<&'a [u8]>,
    /// Arrays taken out of an owned scene for the meshes to be made in.
    pub lent: Option<&'a Lent>,
}

/// The large arrays of the IndexedFaceSets that nothing else in a scene
/// refers to (the node's `coordIndex`, its Coordinate's `point`), taken out
/// of a scene the exporter owns ([`crate::export_glb_owned`]) so that a
/// node's mesh is made in them instead of beside a copy: the corners are
/// compacted in the index list's own buffer, and the points become the
/// mesh's points. For a 250,000-point grid (gen_big_wrl grid 500) the peak
/// RSS of `facekit convert` went from 50 MB to 37 MB.
#[derive(Default)]
pub(crate) struct Lent(RefCell<HashMap<NodeId, LentFaces>>);

struct LentFaces {
    coord_index: Vec<i32>,
    points: Vec<[f32; 3]>,
}

impl Lent {
    /// Takes the arrays of every IndexedFaceSet that is written once in
    /// the scene (one parent field, no ROUTE), whose Coordinate is too and
    /// is not one that `keep` names (deformed by displacers). Shared or
    /// animated nodes keep theirs: another reader looks at them again.
    pub(crate) fn take(scene: &mut Scene, keep: &HashMap<NodeId, Vec<NodeId>>) -> Lent {
        let mut refs = vec![0u32; scene.nodes.len()];
        let mut count = |v: &FieldValue| match v {
            FieldValue::SFNode(Some(id)) => refs[id.0 as usize] += 1,
            FieldValue::MFNode(ids) => ids.iter().for_each(|id| refs[id.0 as usize] += 1),
            _ => {}
        };
        scene
            .nodes
            .iter()
            .flat_map(|n| &n.fields)
            .for_each(|(_, v)| count(v));
        scene
            .interfaces
            .values()
            .flatten()
            .for_each(|(_, v)| count(v));
        for id in scene
            .roots
            .iter()
            .chain(scene.routes.iter().flat_map(|r| [&r.from, &r.to]))
        {
            // A ROUTE end is read by the animation export: never lent.
            refs[id.0 as usize] += 2;
        }
        let once = |id: NodeId| refs[id.0 as usize] == 1;
        let mut lent = HashMap::new();
        for i in 0..scene.nodes.len() {
            let id = NodeId(i as u32);
            let n = &scene.nodes[i];
            if n.type_name != "IndexedFaceSet" || !once(id) {
                continue;
            }
            let Some(c) = node(n, "coord").filter(|&c| once(c) && !keep.contains_key(&c)) else {
                continue;
            };
            if scene.nodes[c.0 as usize].type_name != "Coordinate" {
                continue;
            }
            let Some(coord_index) = take_field(&mut scene.nodes[i], "coordIndex", |v| match v {
                FieldValue::MFInt32(v) => Some(std::mem::take(v)),
                _ => None,
            }) else {
                continue;
            };
            let points = take_field(&mut scene.nodes[c.0 as usize], "point", |v| match v {
                FieldValue::MFVec3f(v) => Some(std::mem::take(v)),
                _ => None,
            })
            .unwrap_or_default();
            lent.insert(
                id,
                LentFaces {
                    coord_index,
                    points,
                },
            );
        }
        Lent(RefCell::new(lent))
    }
}

fn take_field<T>(
    n: &mut SceneNode,
    name: &str,
    take: impl FnOnce(&mut FieldValue) -> Option<T>,
) -> Option<T> {
    n.fields
        .iter_mut()
        .find(|(f, _)| f == name)
        .and_then(|(_, v)| take(v))
}

impl GeometryCtx<'_> {
    /// The arrays lent for IndexedFaceSet `id`, once.
    fn take_lent(&self, id: NodeId) -> Option<LentFaces> {
        self.lent.and_then(|l| l.0.borrow_mut().remove(&id))
    }

    pub(crate) fn budget(&self, id: NodeId, wanted: u128) -> Result<(), ExportError> {
        if wanted > self.max_vertices as u128 {
            return Err(ExportError::Budget {
                what: "vertices",
                limit: self.max_vertices,
                at: label(self.scene, id),
            });
        }
        Ok(())
    }
}

/// The primitive of one geometry node; `None` for a node type without
/// geometry to export (said in `warnings`).
pub(crate) fn build(
    cx: &GeometryCtx<'_>,
    id: NodeId,
    warnings: &mut Vec<String>,
) -> Result<Option<Prim>, ExportError> {
    let n = cx.scene.node(id);
    let prim = match n.type_name.as_str() {
        "IndexedFaceSet" => indexed_face_set(cx, id, n)?,
        "IndexedLineSet" => indexed_line_set(cx, n),
        "PointSet" => point_set(cx, n),
        "ElevationGrid" => elevation_grid(cx, id, n)?,
        "Extrusion" => extrusion(cx, id, n)?,
        "Box" => box_(n),
        "Sphere" => sphere(cx, n),
        "Cylinder" => cylinder(cx, n),
        "Cone" => cone(cx, n),
        "Text" => match cx.font {
            Some(font) => match crate::text::text(cx, id, n, font, warnings)? {
                Some(p) => p,
                None => return Ok(None),
            },
            None => {
                warnings.push(format!(
                    "{}: Text is left out (no font given to draw it with: ExportOptions::font, facekit convert --font)",
                    label(cx.scene, id)
                ));
                return Ok(None);
            }
        },
        other => {
            warnings.push(format!(
                "{}: the geometry node {other} is not converted",
                label(cx.scene, id)
            ));
            return Ok(None);
        }
    };
    if prim.skipped_faces > 0 {
        warnings.push(format!(
            "{}: {} faces left out (an index out of range, or fewer than 3 corners)",
            label(cx.scene, id),
            prim.skipped_faces
        ));
    }
    Ok(Some(prim))
}

fn points_of(scene: &Scene, n: &SceneNode, field: &str) -> Vec<Vec3> {
    node(n, field)
        .map(|c| {
            vec3s(scene.node(c), "point")
                .iter()
                .map(|&p| Vec3::from(p))
                .collect()
        })
        .unwrap_or_default()
}

/// The faces of a `coordIndex` list of `len` entries (`at` reads one):
/// `face(Some((start, end)))` for each run between -1s with at least three
/// corners, all below `np`; `face(None)` for a face left out (fewer corners,
/// an index out of range, or an empty run before a -1).
fn face_runs(
    len: usize,
    at: impl Fn(usize) -> i32,
    np: usize,
    mut face: impl FnMut(Option<(usize, usize)>),
) {
    let mut start = 0usize;
    for end in 0..=len {
        if end < len && at(end) >= 0 {
            continue;
        }
        if end > start || end < len {
            let ok = end - start >= 3 && (start..end).all(|k| (at(k) as usize) < np);
            face(ok.then_some((start, end)));
        }
        start = end + 1;
    }
}

/// Which value a corner takes: per vertex (parallel index list, or the
/// coordinate index) or per face (index list by face, or the face number).
fn corner_index(per_vertex: bool, index: &[i32], pos: usize, point: u32, face: usize) -> u32 {
    let raw = if per_vertex {
        if index.is_empty() {
            point as i64
        } else {
            index.get(pos).map_or(-1, |&i| i as i64)
        }
    } else if index.is_empty() {
        face as i64
    } else {
        index.get(face).map_or(-1, |&i| i as i64)
    };
    u32::try_from(raw).unwrap_or(u32::MAX)
}

fn indexed_face_set(cx: &GeometryCtx<'_>, id: NodeId, n: &SceneNode) -> Result<Prim, ExportError> {
    let scene = cx.scene;
    let lent = cx.take_lent(id);
    let (points, mut own_index) = match lent {
        // The same layout ([f32; 3] and Vec3 are 12 bytes, aligned to 4),
        // so collected in place, in the array's own buffer.
        Some(l) => (
            l.points.into_iter().map(Vec3::from).collect(),
            Some(l.coord_index),
        ),
        None => (points_of(scene, n, "coord"), None),
    };
    let index_len = own_index
        .as_ref()
        .map_or_else(|| ints(n, "coordIndex").len(), Vec::len);
    cx.budget(id, index_len as u128)?;
    let mut mesh = PolyMesh::new(points);
    mesh.ccw = bool_or(n, "ccw", true);
    mesh.solid = bool_or(n, "solid", true);
    mesh.crease_angle = f32_or(n, "creaseAngle", 0.0);

    let colors = node(n, "color").map(|c| colors(scene.node(c)));
    let color_pv = bool_or(n, "colorPerVertex", true);
    let color_index = ints(n, "colorIndex");
    let normals: Option<Vec<Vec3>> = node(n, "normal").map(|c| {
        vec3s(scene.node(c), "vector")
            .iter()
            .map(|&v| Vec3::from(v))
            .collect()
    });
    let normal_pv = bool_or(n, "normalPerVertex", true);
    let normal_index = ints(n, "normalIndex");
    let uvs: Option<Vec<Vec2>> = node(n, "texCoord").map(|c| {
        vec2s(scene.node(c), "point")
            .iter()
            .map(|&v| Vec2::from(v))
            .collect()
    });
    let tex_index = ints(n, "texCoordIndex");

    let np = mesh.points.len();
    let mut face = 0u32;
    // Where each corner was written and which face it is, for the index
    // lists of colours, normals and texture coordinates: only kept when the
    // node has one (for a 2M-triangle grid without, they were 96 MB).
    let per_corner = colors.is_some() || normals.is_some() || uvs.is_some();
    let mut corner_pos: Vec<u32> = Vec::new();
    let mut corner_face: Vec<u32> = Vec::new();
    let mut written = |run: Option<(usize, usize)>, mesh: &mut PolyMesh| {
        match run {
            // In range: `cx.budget` bounds the index count.
            Some((start, end)) if per_corner => {
                corner_pos.extend(start as u32..end as u32);
                corner_face.extend(std::iter::repeat_n(face, end - start));
            }
            Some(_) => {}
            None => mesh.skipped_faces += 1,
        }
        face += 1;
    };
    match own_index.take() {
        Some(mut index) => {
            // Each face's corners moved down over the -1s and the faces
            // left out (a face never starts past where it was written),
            // then the list is the corner list.
            let cells = Cell::from_mut(&mut index[..]).as_slice_of_cells();
            let mut w = 0usize;
            face_runs(
                cells.len(),
                |k| cells[k].get(),
                np,
                |run| {
                    if let Some((start, end)) = run {
                        for k in start..end {
                            cells[w].set(cells[k].get());
                            w += 1;
                        }
                        mesh.face_starts.push(w as u32);
                    }
                    written(run, &mut mesh);
                },
            );
            index.truncate(w);
            mesh.corners = index.into_iter().map(|i| i as u32).collect();
            mesh.corners.shrink_to_fit();
        }
        None => {
            let coord_index = ints(n, "coordIndex");
            mesh.corners.reserve(coord_index.len());
            face_runs(
                coord_index.len(),
                |k| coord_index[k],
                np,
                |run| {
                    if let Some((start, end)) = run {
                        mesh.face(coord_index[start..end].iter().map(|&i| i as u32));
                    }
                    written(run, &mut mesh);
                },
            );
        }
    }
    let which = |per_vertex: bool, index: &[i32]| -> Vec<u32> {
        (0..mesh.corners.len())
            .map(|c| {
                corner_index(
                    per_vertex,
                    index,
                    corner_pos[c] as usize,
                    mesh.corners[c],
                    corner_face[c] as usize,
                )
            })
            .collect()
    };
    let colors_attr = colors.map(|values| Attr {
        values,
        index: which(color_pv, color_index),
    });
    let normals_attr = normals.map(|values| Attr {
        values,
        index: which(normal_pv, normal_index),
    });
    let uvs_attr = match uvs {
        Some(values) => Some(Attr {
            values,
            index: which(true, tex_index),
        }),
        None if cx.textured => Some(Attr {
            values: default_uvs(&mesh.points),
            index: mesh.corners.clone(),
        }),
        None => None,
    };
    if let Some(a) = colors_attr {
        mesh.colors = a;
    }
    if let Some(a) = normals_attr {
        mesh.normals = a;
    }
    if let Some(a) = uvs_attr {
        mesh.uvs = a;
    }
    let mut prim = if cx.keep_mesh {
        crate::mesh::animated_triangles(&mesh)
    } else {
        triangles(&mesh)
    };
    if cx.keep_mesh {
        prim.poly = Some(Box::new(mesh));
    }
    Ok(prim)
}

fn indexed_line_set(cx: &GeometryCtx<'_>, n: &SceneNode) -> Prim {
    let scene = cx.scene;
    let points = points_of(scene, n, "coord");
    let coord_index = ints(n, "coordIndex");
    let colors = node(n, "color").map(|c| colors(scene.node(c)));
    let per_vertex = bool_or(n, "colorPerVertex", true);
    let color_index = ints(n, "colorIndex");
    let mut prim = Prim::empty(Mode::Lines);
    let mut seen = std::collections::HashMap::new();
    let mut line = 0usize;
    let mut prev: Option<u32> = None;
    for (pos, &i) in coord_index.iter().enumerate() {
        if i < 0 {
            line += 1;
            prev = None;
            continue;
        }
        if i as usize >= points.len() {
            prim.skipped_faces += 1;
            prev = None;
            continue;
        }
        let col = colors
            .as_ref()
            .map(|_| corner_index(per_vertex, color_index, pos, i as u32, line));
        let key = (i as u32, col.unwrap_or(u32::MAX));
        let next = prim.positions.len() as u32;
        let v = *seen.entry(key).or_insert(next);
        if v == next {
            prim.positions.push(points[i as usize]);
            prim.source_point.push(i as u32);
            if let (Some(cs), Some(c)) = (&colors, col) {
                prim.colors
                    .push(cs.get(c as usize).copied().unwrap_or(Vec3::ONE));
            }
        }
        if let Some(p) = prev {
            prim.indices.extend([p, v]);
        }
        prev = Some(v);
    }
    prim
}

fn point_set(cx: &GeometryCtx<'_>, n: &SceneNode) -> Prim {
    let points = points_of(cx.scene, n, "coord");
    let colors = node(n, "color").map(|c| colors(cx.scene.node(c)));
    let mut prim = Prim::empty(Mode::Points);
    prim.indices = (0..points.len() as u32).collect();
    prim.source_point = prim.indices.clone();
    if let Some(cs) = colors {
        prim.colors = (0..points.len())
            .map(|i| cs.get(i).copied().unwrap_or(Vec3::ONE))
            .collect();
    }
    prim.positions = points;
    prim
}

fn elevation_grid(cx: &GeometryCtx<'_>, id: NodeId, n: &SceneNode) -> Result<Prim, ExportError> {
    let scene = cx.scene;
    let xd = i32_or(n, "xDimension", 0).max(0) as usize;
    let zd = i32_or(n, "zDimension", 0).max(0) as usize;
    cx.budget(id, xd as u128 * zd as u128)?;
    let dx = f32_or(n, "xSpacing", 1.0);
    let dz = f32_or(n, "zSpacing", 1.0);
    let height = floats(n, "height");
    let mut points = Vec::with_capacity(xd * zd);
    for j in 0..zd {
        for i in 0..xd {
            let h = height.get(i + j * xd).copied().unwrap_or(0.0);
            points.push(Vec3::new(i as f32 * dx, h, j as f32 * dz));
        }
    }
    let mut mesh = PolyMesh::new(points);
    mesh.ccw = bool_or(n, "ccw", true);
    mesh.solid = bool_or(n, "solid", true);
    mesh.crease_angle = f32_or(n, "creaseAngle", 0.0);
    let at = |i: usize, j: usize| (i + j * xd) as u32;
    for j in 0..zd.saturating_sub(1) {
        for i in 0..xd.saturating_sub(1) {
            mesh.face([at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    let faces = mesh.faces();
    let per = |per_vertex: bool| -> Vec<u32> {
        if per_vertex {
            mesh.corners.clone()
        } else {
            (0..faces).flat_map(|f| [f as u32; 4]).collect()
        }
    };
    if let Some(c) = node(n, "color") {
        mesh.colors = Attr {
            values: colors(scene.node(c)),
            index: per(bool_or(n, "colorPerVertex", true)),
        };
    }
    if let Some(c) = node(n, "normal") {
        mesh.normals = Attr {
            values: vec3s(scene.node(c), "vector")
                .iter()
                .map(|&v| Vec3::from(v))
                .collect(),
            index: per(bool_or(n, "normalPerVertex", true)),
        };
    }
    let given_uvs = node(n, "texCoord").map(|c| {
        vec2s(scene.node(c), "point")
            .iter()
            .map(|&v| Vec2::from(v))
            .collect()
    });
    let uvs = match given_uvs {
        Some(v) => Some(v),
        None if cx.textured => {
            let s = |i: usize, d: usize| {
                if d > 1 {
                    i as f32 / (d - 1) as f32
                } else {
                    0.0
                }
            };
            Some(
                (0..zd)
                    .flat_map(|j| (0..xd).map(move |i| Vec2::new(s(i, xd), s(j, zd))))
                    .collect(),
            )
        }
        None => None,
    };
    if let Some(values) = uvs {
        mesh.uvs = Attr {
            values,
            index: mesh.corners.clone(),
        };
    }
    Ok(triangles(&mesh))
}

/// The spine-aligned cross-section planes of an Extrusion (ISO/IEC 14772-1
/// 6.18.3): per spine point, the rotation taking the cross-section's XZ
/// plane into place.
fn scp_frames(spine: &[Vec3]) -> Vec<Quat> {
    let n = spine.len();
    let closed = n > 2 && spine[0].distance(spine[n - 1]) < 1e-6;
    let mut ys = Vec::with_capacity(n);
    let mut zs: Vec<Option<Vec3>> = Vec::with_capacity(n);
    for i in 0..n {
        let (prev, next) = if closed && (i == 0 || i == n - 1) {
            (spine[n - 2], spine[1])
        } else {
            (spine[i.saturating_sub(1)], spine[(i + 1).min(n - 1)])
        };
        ys.push((next - prev).normalize_or_zero());
        let z = if closed && (i == 0 || i == n - 1) {
            (spine[1] - spine[0]).cross(spine[n - 2] - spine[0])
        } else if i == 0 || i == n - 1 {
            Vec3::ZERO
        } else {
            (spine[i + 1] - spine[i]).cross(spine[i - 1] - spine[i])
        };
        zs.push((z.length_squared() > 1e-12).then(|| z.normalize()));
    }
    // The open ends take their neighbours' Z; a collinear point the last one.
    if !closed && n > 2 {
        zs[0] = zs[1];
        zs[n - 1] = zs[n - 2];
    }
    let mut out = Vec::with_capacity(n);
    let mut last_z: Option<Vec3> = None;
    // The first Y that is not zero (a spine of repeated points has none).
    let y_any = ys
        .iter()
        .copied()
        .find(|y| *y != Vec3::ZERO)
        .unwrap_or(Vec3::Y);
    for i in 0..n {
        let y = if ys[i] == Vec3::ZERO { y_any } else { ys[i] };
        let z = match zs[i].or(last_z) {
            Some(mut z) => {
                if let Some(l) = last_z
                    && z.dot(l) < 0.0
                {
                    z = -z;
                }
                Some(z)
            }
            None => None,
        };
        let q = match z {
            // Straight spine: the plane turned from +Y onto the spine's direction.
            None => Quat::from_rotation_arc(Vec3::Y, y),
            Some(z) => {
                let z = (z - y * z.dot(y)).normalize_or_zero();
                if z == Vec3::ZERO {
                    Quat::from_rotation_arc(Vec3::Y, y)
                } else {
                    let x = y.cross(z);
                    Quat::from_mat3(&glam::Mat3::from_cols(x, y, z)).normalize()
                }
            }
        };
        last_z = z;
        out.push(q);
    }
    out
}

fn extrusion(cx: &GeometryCtx<'_>, id: NodeId, n: &SceneNode) -> Result<Prim, ExportError> {
    let default_cross = [
        [1.0, 1.0],
        [1.0, -1.0],
        [-1.0, -1.0],
        [-1.0, 1.0],
        [1.0, 1.0],
    ];
    let default_spine = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let cross: Vec<Vec2> = match n.field("crossSection") {
        Some(_) => vec2s(n, "crossSection")
            .iter()
            .map(|&p| Vec2::from(p))
            .collect(),
        None => default_cross.iter().map(|&p| Vec2::from(p)).collect(),
    };
    let spine: Vec<Vec3> = match n.field("spine") {
        Some(_) => vec3s(n, "spine").iter().map(|&p| Vec3::from(p)).collect(),
        None => default_spine.iter().map(|&p| Vec3::from(p)).collect(),
    };
    let scale: Vec<Vec2> = match n.field("scale") {
        Some(_) => vec2s(n, "scale").iter().map(|&p| Vec2::from(p)).collect(),
        None => vec![Vec2::ONE],
    };
    let orientation: Vec<Quat> = match n.field("orientation") {
        Some(_) => rotations(n, "orientation")
            .iter()
            .map(|&r| rotation(r))
            .collect(),
        None => vec![Quat::IDENTITY],
    };
    let (ns, nc) = (spine.len(), cross.len());
    cx.budget(id, ns as u128 * nc as u128 + 2 * nc as u128)?;
    let mut mesh = PolyMesh::new(Vec::with_capacity(ns * nc));
    mesh.ccw = bool_or(n, "ccw", true);
    mesh.solid = bool_or(n, "solid", true);
    mesh.crease_angle = f32_or(n, "creaseAngle", 0.0);
    if ns < 2 || nc < 2 {
        return Ok(triangles(&mesh));
    }
    let frames = scp_frames(&spine);
    for (i, &s) in spine.iter().enumerate() {
        let k = scale.get(i).or(scale.last()).copied().unwrap_or(Vec2::ONE);
        let o = orientation
            .get(i)
            .or(orientation.last())
            .copied()
            .unwrap_or(Quat::IDENTITY);
        for c in &cross {
            let local = Vec3::new(c.x * k.x, 0.0, c.y * k.y);
            mesh.points.push(s + frames[i] * (o * local));
        }
    }
    // Texture coordinates: s along the cross-section, t along the spine, by
    // length; the caps by the cross-section's bounding box.
    let along = |pts: &[f32]| -> Vec<f32> {
        let total: f32 = pts.iter().sum();
        let mut acc = 0.0;
        std::iter::once(0.0)
            .chain(pts.iter().map(|d| {
                acc += d;
                if total > 0.0 { acc / total } else { 0.0 }
            }))
            .collect()
    };
    let s_of = along(
        &cross
            .windows(2)
            .map(|w| w[0].distance(w[1]))
            .collect::<Vec<_>>(),
    );
    let t_of = along(
        &spine
            .windows(2)
            .map(|w| w[0].distance(w[1]))
            .collect::<Vec<_>>(),
    );
    let mut uv_values: Vec<Vec2> = Vec::new();
    let mut uv_index: Vec<u32> = Vec::new();
    let at = |i: usize, j: usize| (i * nc + j) as u32;
    for i in 0..ns - 1 {
        for j in 0..nc - 1 {
            mesh.face([at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
            for (a, b) in [(i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)] {
                uv_index.push(uv_values.len() as u32);
                uv_values.push(Vec2::new(s_of[b], t_of[a]));
            }
        }
    }
    let closed_cross = cross[0].distance(cross[nc - 1]) < 1e-6;
    let cap_n = if closed_cross { nc - 1 } else { nc };
    let (lo, hi) = cross.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    let big = (hi - lo).max_element();
    let big = if big > 0.0 { big } else { 1.0 };
    let cap_uv = |j: usize| (cross[j] - lo) / big;
    if cap_n >= 3 {
        if bool_or(n, "beginCap", true) {
            // Facing back along the spine: the cross-section reversed.
            mesh.face((0..cap_n).rev().map(|j| at(0, j)));
            for j in (0..cap_n).rev() {
                uv_index.push(uv_values.len() as u32);
                let uv = cap_uv(j);
                uv_values.push(Vec2::new(1.0 - uv.x, uv.y));
            }
        }
        if bool_or(n, "endCap", true) {
            mesh.face((0..cap_n).map(|j| at(ns - 1, j)));
            for j in 0..cap_n {
                uv_index.push(uv_values.len() as u32);
                uv_values.push(cap_uv(j));
            }
        }
    }
    if cx.textured {
        mesh.uvs = Attr {
            values: uv_values,
            index: uv_index,
        };
    }
    Ok(triangles(&mesh))
}

/// A face with a normal and texture coordinates per corner.
fn explicit_face(mesh: &mut PolyMesh, corners: &[(Vec3, Vec3, Vec2)]) {
    let base = mesh.points.len() as u32;
    for (k, &(p, n, uv)) in corners.iter().enumerate() {
        mesh.points.push(p);
        mesh.normals.index.push(mesh.normals.values.len() as u32);
        mesh.normals.values.push(n);
        mesh.uvs.index.push(mesh.uvs.values.len() as u32);
        mesh.uvs.values.push(uv);
        let _ = k;
    }
    mesh.face(base..base + corners.len() as u32);
}

fn box_(n: &SceneNode) -> Prim {
    let h = vec3_or(n, "size", Vec3::splat(2.0)) / 2.0;
    let mut mesh = PolyMesh::new(Vec::new());
    let uv = [
        Vec2::new(0., 0.),
        Vec2::new(1., 0.),
        Vec2::new(1., 1.),
        Vec2::new(0., 1.),
    ];
    // Each face from outside, +Y up (top: -Z up, bottom: +Z up), its
    // corners bottom-left, bottom-right, top-right, top-left: the texture
    // upright on every side as the standard maps it.
    let faces: [(Vec3, [[f32; 3]; 4]); 6] = [
        (
            Vec3::Z,
            [[-1., -1., 1.], [1., -1., 1.], [1., 1., 1.], [-1., 1., 1.]],
        ),
        (
            -Vec3::Z,
            [
                [1., -1., -1.],
                [-1., -1., -1.],
                [-1., 1., -1.],
                [1., 1., -1.],
            ],
        ),
        (
            Vec3::X,
            [[1., -1., 1.], [1., -1., -1.], [1., 1., -1.], [1., 1., 1.]],
        ),
        (
            -Vec3::X,
            [
                [-1., -1., -1.],
                [-1., -1., 1.],
                [-1., 1., 1.],
                [-1., 1., -1.],
            ],
        ),
        (
            Vec3::Y,
            [[-1., 1., 1.], [1., 1., 1.], [1., 1., -1.], [-1., 1., -1.]],
        ),
        (
            -Vec3::Y,
            [
                [-1., -1., -1.],
                [1., -1., -1.],
                [1., -1., 1.],
                [-1., -1., 1.],
            ],
        ),
    ];
    for (normal, corners) in faces {
        let c: Vec<_> = corners
            .iter()
            .zip(uv)
            .map(|(p, t)| (Vec3::from(*p) * h, normal, t))
            .collect();
        explicit_face(&mut mesh, &c);
    }
    triangles(&mesh)
}

/// A point of the unit circle at `s` of the way round: from the back (-Z)
/// towards -X, as the standard wraps textures round a Sphere, Cylinder and
/// Cone (counter-clockwise seen from above, the seam at the back).
fn round(s: f32) -> (f32, f32) {
    let a = s * TAU;
    (-a.sin(), -a.cos())
}

fn sphere(cx: &GeometryCtx<'_>, n: &SceneNode) -> Prim {
    let r = f32_or(n, "radius", 1.0);
    let segs = cx.segments.max(3) as usize;
    let rings = segs;
    let mut mesh = PolyMesh::new(Vec::new());
    let corner = |i: usize, j: usize| {
        let th = PI * i as f32 / rings as f32;
        let s = j as f32 / segs as f32;
        let (x, z) = round(s);
        let dir = Vec3::new(th.sin() * x, th.cos(), th.sin() * z);
        (dir * r, dir, Vec2::new(s, 1.0 - i as f32 / rings as f32))
    };
    for i in 0..rings {
        for j in 0..segs {
            if i == 0 {
                explicit_face(&mut mesh, &[corner(0, j), corner(1, j), corner(1, j + 1)]);
            } else if i == rings - 1 {
                explicit_face(
                    &mut mesh,
                    &[corner(i, j), corner(i + 1, j), corner(i, j + 1)],
                );
            } else {
                explicit_face(
                    &mut mesh,
                    &[
                        corner(i, j),
                        corner(i + 1, j),
                        corner(i + 1, j + 1),
                        corner(i, j + 1),
                    ],
                );
            }
        }
    }
    triangles(&mesh)
}

/// A cap of a Cylinder or Cone: a fan round its centre; the texture seen
/// from above with -Z up (top) or from below with +Z up (bottom).
fn cap(mesh: &mut PolyMesh, r: f32, y: f32, segs: usize, top: bool) {
    let normal = if top { Vec3::Y } else { -Vec3::Y };
    let at = |s: f32| {
        let (x, z) = round(s);
        let t = if top { 0.5 - z / 2.0 } else { 0.5 + z / 2.0 };
        (
            Vec3::new(x * r, y, z * r),
            normal,
            Vec2::new(0.5 + x / 2.0, t),
        )
    };
    let centre = (Vec3::new(0.0, y, 0.0), normal, Vec2::splat(0.5));
    for j in 0..segs {
        let (a, b) = (at(j as f32 / segs as f32), at((j + 1) as f32 / segs as f32));
        if top {
            explicit_face(mesh, &[centre, a, b]);
        } else {
            explicit_face(mesh, &[centre, b, a]);
        }
    }
}

fn cylinder(cx: &GeometryCtx<'_>, n: &SceneNode) -> Prim {
    let r = f32_or(n, "radius", 1.0);
    let h = f32_or(n, "height", 2.0) / 2.0;
    let segs = cx.segments.max(3) as usize;
    let mut mesh = PolyMesh::new(Vec::new());
    if bool_or(n, "side", true) {
        let at = |j: usize, top: bool| {
            let s = j as f32 / segs as f32;
            let (x, z) = round(s);
            let y = if top { h } else { -h };
            (
                Vec3::new(x * r, y, z * r),
                Vec3::new(x, 0.0, z),
                Vec2::new(s, if top { 1.0 } else { 0.0 }),
            )
        };
        for j in 0..segs {
            explicit_face(
                &mut mesh,
                &[at(j, true), at(j, false), at(j + 1, false), at(j + 1, true)],
            );
        }
    }
    if bool_or(n, "top", true) {
        cap(&mut mesh, r, h, segs, true);
    }
    if bool_or(n, "bottom", true) {
        cap(&mut mesh, r, -h, segs, false);
    }
    triangles(&mesh)
}

fn cone(cx: &GeometryCtx<'_>, n: &SceneNode) -> Prim {
    let r = f32_or(n, "bottomRadius", 1.0);
    let h = f32_or(n, "height", 2.0);
    let segs = cx.segments.max(3) as usize;
    let mut mesh = PolyMesh::new(Vec::new());
    if bool_or(n, "side", true) {
        let normal = |s: f32| {
            let (x, z) = round(s);
            Vec3::new(x * h, r, z * h).normalize_or_zero()
        };
        for j in 0..segs {
            let (s0, s1) = (j as f32 / segs as f32, (j + 1) as f32 / segs as f32);
            let mid = (s0 + s1) / 2.0;
            let base = |s: f32| {
                let (x, z) = round(s);
                (
                    Vec3::new(x * r, -h / 2.0, z * r),
                    normal(s),
                    Vec2::new(s, 0.0),
                )
            };
            let apex = (
                Vec3::new(0.0, h / 2.0, 0.0),
                normal(mid),
                Vec2::new(mid, 1.0),
            );
            explicit_face(&mut mesh, &[apex, base(s0), base(s1)]);
        }
    }
    if bool_or(n, "bottom", true) {
        cap(&mut mesh, r, -h / 2.0, segs, false);
    }
    triangles(&mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_of(text: &str) -> Scene {
        vrml_parser::parse(text, "t.wrl").unwrap().scene().unwrap()
    }

    fn prim_of(text: &str, textured: bool) -> Prim {
        let scene = scene_of(&format!("#VRML V2.0 utf8\nShape {{ geometry {text} }}\n"));
        let cx = GeometryCtx {
            scene: &scene,
            textured,
            segments: 16,
            max_vertices: 1 << 20,
            keep_mesh: false,
            font: None,
            lent: None,
        };
        let mut w = Vec::new();
        let g = node(scene.node(scene.roots[0]), "geometry").unwrap();
        build(&cx, g, &mut w).unwrap().unwrap()
    }

    fn by_def(scene: &Scene, def: &str) -> NodeId {
        let i = scene
            .nodes
            .iter()
            .position(|n| n.def.as_deref() == Some(def));
        NodeId(i.unwrap() as u32)
    }

    /// An owned scene lends the arrays of a face set written once, not those
    /// of one written twice (USE), of a shared Coordinate or of a routed
    /// one; and the mesh made in lent arrays is the mesh made from the
    /// scene, faces left out, per-face colours and texture coordinates
    /// included.
    #[test]
    fn lent_arrays_make_the_same_mesh_and_only_where_nothing_else_reads_them() {
        let text = "#VRML V2.0 utf8
Shape { appearance Appearance { texture PixelTexture { image 1 1 1 0xFF } }
  geometry DEF ONCE IndexedFaceSet {
  coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0, 2 0 0, 2 1 0.5] }
  coordIndex [0 1 2 3 -1, -1, 0 1 -1, 0 1 9 -1, 1 4 5 2 -1, 3 2 1]
  color Color { color [1 0 0, 0 1 0] } colorPerVertex FALSE colorIndex [1 0 1 0 1 0]
  creaseAngle 0.5 } }
Shape { geometry IndexedFaceSet { coord DEF SHARED Coordinate { point [0 0 0, 1 0 0, 1 1 0] }
  coordIndex [0 1 2] } }
Shape { geometry IndexedFaceSet { coord USE SHARED coordIndex [2 1 0] } }
Shape { geometry DEF TWICE IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 1 1 0] }
  coordIndex [0 1 2] } }
Shape { geometry USE TWICE }
Shape { geometry DEF MOVED_FACES IndexedFaceSet {
  coord DEF MOVED Coordinate { point [0 0 0, 1 0 0, 1 1 0] } coordIndex [0 1 2] } }
DEF CI CoordinateInterpolator { key [0 1] keyValue [0 0 0, 1 0 0, 1 1 0, 0 0 0, 1 0 0, 1 1 1] }
ROUTE CI.value_changed TO MOVED.set_point
";
        let scene = scene_of(text);
        let mut owned = scene.clone();
        let lent = Lent::take(&mut owned, &HashMap::new());
        let once = by_def(&scene, "ONCE");
        assert_eq!(
            lent.0.borrow().keys().copied().collect::<Vec<_>>(),
            vec![once]
        );
        // Taken out of the owned scene, left in the other.
        assert!(ints(owned.node(once), "coordIndex").is_empty());
        assert_eq!(ints(scene.node(once), "coordIndex").len(), 21);
        for shared in ["SHARED", "TWICE", "MOVED"] {
            let id = by_def(&owned, shared);
            assert_eq!(owned.node(id), scene.node(id), "{shared} was changed");
        }
        let cx = |scene, lent| GeometryCtx {
            scene,
            textured: true,
            segments: 16,
            max_vertices: 1 << 20,
            keep_mesh: false,
            font: None,
            lent,
        };
        let mut w = Vec::new();
        let from_scene = build(&cx(&scene, None), once, &mut w).unwrap().unwrap();
        let from_lent = build(&cx(&owned, Some(&lent)), once, &mut w)
            .unwrap()
            .unwrap();
        assert_eq!(from_scene.skipped_faces, 3);
        assert!(!from_scene.colors.is_empty() && !from_scene.uvs.is_empty());
        assert_eq!(from_lent, from_scene);
        // Lent once: the arrays now belong to the mesh that was made.
        assert!(lent.0.borrow().is_empty());
    }

    fn bounds(p: &Prim) -> (Vec3, Vec3) {
        p.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(l, h), v| (l.min(*v), h.max(*v)),
        )
    }

    /// Every triangle's winding agrees with its vertices' normals: the
    /// outside is the front.
    fn fronts_outside(p: &Prim) {
        for t in p.indices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let g = (p.positions[b] - p.positions[a]).cross(p.positions[c] - p.positions[a]);
            let n = p.normals[a] + p.normals[b] + p.normals[c];
            assert!(g.dot(n) >= 0.0, "triangle {t:?} faces in");
        }
    }

    #[test]
    fn primitives_have_three_js_counts_their_size_and_outward_fronts() {
        for (text, tris, hi) in [
            ("Box { size 2 4 6 }", 12, Vec3::new(1., 2., 3.)),
            ("Sphere { radius 2 }", 480, Vec3::splat(2.)),
            ("Cylinder { radius 1 height 4 }", 64, Vec3::new(1., 2., 1.)),
            (
                "Cone { bottomRadius 1 height 2 }",
                32,
                Vec3::new(1., 1., 1.),
            ),
        ] {
            let p = prim_of(text, true);
            assert_eq!(p.triangles(), tris, "{text}");
            let (lo, h) = bounds(&p);
            assert!((h - hi).abs().max_element() < 1e-5, "{text}: {h}");
            assert!((lo + hi).abs().max_element() < 1e-5, "{text}: {lo}");
            fronts_outside(&p);
            assert_eq!(p.uvs.len(), p.positions.len());
        }
    }

    #[test]
    fn a_sphere_seam_is_at_the_back_and_its_front_shows_the_texture_centre() {
        let p = sphere(
            &GeometryCtx {
                scene: &Scene::default(),
                textured: true,
                segments: 16,
                max_vertices: 1 << 20,
                keep_mesh: false,
                font: None,
                lent: None,
            },
            &SceneNode {
                type_name: "Sphere".into(),
                def: None,
                fields: vec![],
                proto: None,
            },
        );
        let front = p
            .positions
            .iter()
            .position(|v| (*v - Vec3::Z).length() < 1e-5)
            .unwrap();
        assert!((p.uvs[front] - Vec2::new(0.5, 0.5)).length() < 1e-5);
        let left = p
            .positions
            .iter()
            .position(|v| (*v + Vec3::X).length() < 1e-5)
            .unwrap();
        assert!((p.uvs[left].x - 0.25).abs() < 1e-5);
    }

    #[test]
    fn elevation_grid_faces_up_with_its_heights() {
        let p = prim_of(
            "ElevationGrid { xDimension 3 zDimension 2 xSpacing 2 zSpacing 1 height [0 1 2 3 4 5] }",
            false,
        );
        assert_eq!(p.triangles(), 4);
        let (lo, hi) = bounds(&p);
        assert_eq!((lo, hi), (Vec3::ZERO, Vec3::new(4., 5., 1.)));
        assert!(p.normals.iter().all(|n| n.y > 0.0));
    }

    #[test]
    fn default_extrusion_is_an_open_ended_box_with_caps_facing_out() {
        let p = prim_of("Extrusion { }", false);
        // 4 sides and 2 caps of two triangles each.
        assert_eq!(p.triangles(), 12);
        let (lo, hi) = bounds(&p);
        assert_eq!((lo, hi), (Vec3::new(-1., 0., -1.), Vec3::new(1., 1., 1.)));
        fronts_outside(&p);
        // A bent spine: the cross-section follows it.
        let bent = prim_of(
            "Extrusion { spine [0 0 0, 0 1 0, 1 1 0] crossSection [0.1 0.1, 0.1 -0.1, -0.1 -0.1, -0.1 0.1, 0.1 0.1] beginCap FALSE endCap FALSE }",
            false,
        );
        let (_, hi) = bounds(&bent);
        assert!(hi.x > 0.99 && hi.y < 1.2, "{hi}");
    }

    #[test]
    fn per_face_colours_and_out_of_range_faces() {
        let p = prim_of(
            "IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] }
               coordIndex [0 1 2 -1, 0 2 3 -1, 0 9 2 -1]
               color Color { color [1 0 0, 0 1 0] } colorPerVertex FALSE }",
            false,
        );
        assert_eq!(p.triangles(), 2);
        assert_eq!(p.skipped_faces, 1);
        assert!(p.colors.contains(&Vec3::X) && p.colors.contains(&Vec3::Y));
    }

    #[test]
    fn line_sets_and_point_sets() {
        let l = prim_of(
            "IndexedLineSet { coord Coordinate { point [0 0 0, 1 0 0, 1 1 0] } coordIndex [0 1 2 -1, 2 0] }",
            false,
        );
        assert_eq!(l.mode, Mode::Lines);
        assert_eq!(l.indices.len(), 6);
        let p = prim_of(
            "PointSet { coord Coordinate { point [0 0 0, 1 0 0] } }",
            false,
        );
        assert_eq!((p.mode, p.indices.len()), (Mode::Points, 2));
    }
}
