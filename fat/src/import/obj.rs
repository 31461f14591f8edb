//! Wavefront OBJ meshes, read through the `tobj` crate.
//!
//! [`parse_obj`] returns an [`ObjScene`]: one [`Mesh`] per OBJ object or
//! group (as `tobj` splits them, also at a change of material), triangulated
//! as a fan from each face's first corner.
//!
//! **Vertex numbers.** The FDP files that come with OBJ meshes ([`super::visage_fdp`],
//! [`super::xface_fdp`]) name vertices by the OBJ's own numbers: the `v` lines in
//! file order, counted from 0 (the numbers `f` statements use, minus one).
//! That is also how Xface's own OBJ loader numbers them: every group keeps the
//! whole file's vertex list. A [`Mesh`] here holds only the vertices its
//! faces use, in ascending OBJ order, so for the usual one-object face its
//! local numbers are the OBJ numbers; [`ObjScene::obj_vertices`] maps them.
//!
//! **Errors.** `tobj` reports what was wrong but not where, so every line is
//! first checked here (statement by statement, with the column of the bad
//! token): `v` needs 3 numbers (then a non-zero `w` or an `r g b`), `vt` 2 or
//! 3, `vn` 3, `f` three or more corners `v`, `v/t`, `v//n` or `v/t/n` whose
//! indices (negative ones count back from the last) name elements defined
//! before. Should `tobj` still refuse the file, the first line it refuses is
//! found by reading ever longer prefixes.
//!
//! **Winding.** [`parse_obj`] and [`parse_obj_mesh`] keep the file's
//! triangles as written; [`import`] (and the FDP importers) then make their
//! winding agree across shared edges, on the side the file's normals give or
//! else the one most of its triangles face ([`super::mesh_fix`]), and note
//! any flipped triangle in the metadata key `winding`.
//!
//! **Materials.** `fat` reads no files, so the caller passes the `.mtl` files
//! named by `mtllib` as `(name, bytes)` pairs; a `.mtl` not passed leaves the
//! VRML default material (noted in the mesh scene's `missing_mtl`).

use std::collections::BTreeSet;

use glam::{Vec2, Vec3};

use super::error::{ImportError, ImportErrorKind};
use super::text::{Token, decode_latin1_or_utf8, numbered_lines, parse_f32, show, tokens};
use crate::model::{FaceModel, Material, Mesh};

/// An OBJ file as meshes, with the OBJ vertex number of each mesh vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjScene {
    /// One mesh per OBJ object or group (split again at a material change),
    /// in file order.
    pub meshes: Vec<Mesh>,
    /// `obj_vertices[m][k]` is the 0-based OBJ vertex number of vertex `k` of
    /// mesh `m` (ascending).
    pub obj_vertices: Vec<Vec<u32>>,
    /// The number of `v` lines in the file.
    pub vertex_count: usize,
    /// `mtllib` files the file names that the caller did not pass.
    pub missing_mtl: Vec<String>,
}

impl ObjScene {
    /// The local index in mesh `mesh` of OBJ vertex `obj_vertex` (0-based),
    /// if that mesh uses it.
    pub fn local_vertex(&self, mesh: usize, obj_vertex: u32) -> Option<u32> {
        let list = self.obj_vertices.get(mesh)?;
        list.binary_search(&obj_vertex).ok().map(|k| k as u32)
    }

    /// The first mesh that uses OBJ vertex `obj_vertex`, and its local index there.
    pub fn find_vertex(&self, obj_vertex: u32) -> Option<(usize, u32)> {
        (0..self.meshes.len()).find_map(|m| self.local_vertex(m, obj_vertex).map(|v| (m, v)))
    }
}

struct ScanFace {
    line: usize,
    /// 0-based OBJ vertex numbers of the corners.
    corners: Vec<u32>,
}

struct Scan {
    positions: Vec<Vec3>,
    faces: Vec<ScanFace>,
}

fn err(file: &str, line: usize, tok: Option<Token<'_>>, kind: ImportErrorKind) -> ImportError {
    ImportError::at(file, line, tok.map(|t| t.column), kind)
}

fn numbers(
    file: &str,
    line: usize,
    toks: &[Token<'_>],
    what: &str,
) -> Result<Vec<f32>, ImportError> {
    toks.iter()
        .map(|&t| parse_f32(file, line, t, what))
        .collect()
}

/// Resolves one index of a face corner (1-based, or negative counting back).
fn resolve(
    file: &str,
    line: usize,
    tok: Token<'_>,
    text: &str,
    defined: usize,
    what: &'static str,
) -> Result<u32, ImportError> {
    let bad = |expected: String| {
        err(
            file,
            line,
            Some(tok),
            ImportErrorKind::Expected {
                expected,
                found: show(tok.text),
            },
        )
    };
    let n: i64 = text
        .parse()
        .map_err(|_| bad(format!("a {what} index (a non-zero whole number)")))?;
    let resolved = if n > 0 {
        n - 1
    } else if n < 0 {
        defined as i64 + n
    } else {
        return Err(bad(format!(
            "a {what} index: OBJ counts from 1, 0 names nothing"
        )));
    };
    if resolved < 0 || resolved >= defined as i64 {
        return Err(err(
            file,
            line,
            Some(tok),
            ImportErrorKind::IndexOutOfRange {
                what,
                index: n,
                count: defined,
            },
        ));
    }
    Ok(resolved as u32)
}

fn scan(file: &str, text: &str) -> Result<Scan, ImportError> {
    let mut positions = Vec::new();
    let (mut n_vt, mut n_vn) = (0usize, 0usize);
    let mut faces = Vec::new();
    for (line, raw) in numbered_lines(text) {
        let toks = tokens(raw);
        let Some(&head) = toks.first() else { continue };
        let args = &toks[1..];
        let expected = |expected: &str| {
            err(
                file,
                line,
                args.first().copied().or(Some(head)),
                ImportErrorKind::Expected {
                    expected: expected.to_owned(),
                    found: format!("{} values", args.len()),
                },
            )
        };
        match head.text {
            "v" => {
                let n = numbers(file, line, args, "a vertex coordinate")?;
                let p = match n.len() {
                    3 | 6 => Vec3::new(n[0], n[1], n[2]),
                    4 if n[3] != 0.0 => Vec3::new(n[0], n[1], n[2]) / n[3],
                    4 => {
                        return Err(err(
                            file,
                            line,
                            Some(args[3]),
                            ImportErrorKind::Expected {
                                expected: "a non-zero w".into(),
                                found: show(args[3].text),
                            },
                        ));
                    }
                    _ => return Err(expected("a vertex: x y z, x y z w or x y z r g b")),
                };
                positions.push(p);
            }
            "vt" => {
                numbers(file, line, args, "a texture coordinate")?;
                if !(2..=3).contains(&args.len()) {
                    return Err(expected("a texture coordinate: u v or u v w"));
                }
                n_vt += 1;
            }
            "vn" => {
                numbers(file, line, args, "a normal component")?;
                if args.len() != 3 {
                    return Err(expected("a normal: x y z"));
                }
                n_vn += 1;
            }
            "f" | "l" | "p" => {
                let mut corners = Vec::with_capacity(args.len());
                for &tok in args {
                    let parts: Vec<&str> = tok.text.split('/').collect();
                    if parts.len() > 3 || parts[0].is_empty() {
                        return Err(err(
                            file,
                            line,
                            Some(tok),
                            ImportErrorKind::Expected {
                                expected: "a corner: v, v/t, v//n or v/t/n".into(),
                                found: show(tok.text),
                            },
                        ));
                    }
                    corners.push(resolve(
                        file,
                        line,
                        tok,
                        parts[0],
                        positions.len(),
                        "vertex",
                    )?);
                    if let Some(t) = parts.get(1).filter(|t| !t.is_empty()) {
                        resolve(file, line, tok, t, n_vt, "texture coordinate")?;
                    }
                    if let Some(n) = parts.get(2) {
                        resolve(file, line, tok, n, n_vn, "normal")?;
                    }
                }
                if head.text == "f" {
                    if corners.len() < 3 {
                        return Err(expected("a face with three or more corners"));
                    }
                    faces.push(ScanFace { line, corners });
                }
            }
            _ => {}
        }
    }
    Ok(Scan { positions, faces })
}

fn tobj_load(
    text: &str,
    mtl: &[(&str, &[u8])],
    missing: &mut BTreeSet<String>,
) -> tobj::LoadResult {
    // tobj takes an `Fn` loader, so the names of missing files go through a RefCell.
    let missed = std::cell::RefCell::new(BTreeSet::new());
    // tobj's `merging`/`reordering` features add fields, and another crate may
    // turn them on (features unify), so keep the struct update.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mut reader = text.as_bytes();
    let result = tobj::load_obj_buf(&mut reader, &options, |path| {
        let name = path.to_string_lossy();
        match mtl.iter().find(|(n, _)| *n == name) {
            Some((_, bytes)) => {
                let text = decode_latin1_or_utf8(bytes);
                tobj::load_mtl_buf(&mut text.as_bytes())
            }
            None => {
                missed.borrow_mut().insert(name.into_owned());
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    });
    missing.extend(missed.into_inner());
    result
}

/// The file read by tobj and checked against the validator's reading.
struct Loaded {
    scan: Scan,
    models: Vec<tobj::Model>,
    materials: Vec<tobj::Material>,
    /// Our fan triangulation in file order (OBJ vertex numbers), which
    /// tobj's models' triangles follow in order.
    triangles: Vec<[u32; 3]>,
    missing: BTreeSet<String>,
}

fn load(bytes: &[u8], file: &str, mtl: &[(&str, &[u8])]) -> Result<Loaded, ImportError> {
    let text = decode_latin1_or_utf8(bytes);
    let scan = scan(file, &text)?;
    let mut missing = BTreeSet::new();
    let (models, materials) = match tobj_load(&text, mtl, &mut missing) {
        Ok(r) => r,
        Err(e) => return Err(locate_tobj_error(file, &text, e)),
    };
    // A .mtl that failed to parse is an error; one that was not passed is noted.
    let materials = match materials {
        Ok(m) => m,
        Err(_) if mtl.is_empty() || !missing.is_empty() => Vec::new(),
        Err(e) => {
            return Err(ImportError::in_file(
                file,
                ImportErrorKind::Structure(format!(
                    "a material library it names does not parse: {e}"
                )),
            ));
        }
    };
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut lines: Vec<usize> = Vec::new();
    for f in &scan.faces {
        for i in 1..f.corners.len() - 1 {
            triangles.push([f.corners[0], f.corners[i], f.corners[i + 1]]);
            lines.push(f.line);
        }
    }
    let total: usize = models.iter().map(|m| m.mesh.indices.len()).sum();
    if total != 3 * triangles.len() {
        return Err(ImportError::in_file(
            file,
            ImportErrorKind::Inconsistent(format!(
                "tobj made {} triangles of the faces, the validator {}",
                total / 3,
                triangles.len()
            )),
        ));
    }
    // tobj numbers each model's vertices in order of first use: check that
    // every corner it made is the vertex we read there.
    let mut corner = 0;
    for model in &models {
        let m = &model.mesh;
        for &local in &m.indices {
            let global = triangles[corner / 3][corner % 3];
            let l = local as usize;
            let theirs = m
                .positions
                .get(3 * l..3 * l + 3)
                .map(|p| Vec3::new(p[0], p[1], p[2]));
            if theirs != Some(scan.positions[global as usize]) {
                return Err(ImportError::at(
                    file,
                    lines[corner / 3],
                    None,
                    ImportErrorKind::Inconsistent(format!(
                        "tobj and the validator read different vertices for this face (OBJ vertex {})",
                        global + 1
                    )),
                ));
            }
            corner += 1;
        }
    }
    if triangles.is_empty() {
        return Err(ImportError::in_file(
            file,
            ImportErrorKind::Unsupported("the file has no faces".into()),
        ));
    }
    Ok(Loaded {
        scan,
        models,
        materials,
        triangles,
        missing,
    })
}

fn unique_name(names: &mut BTreeSet<String>, name: &str) -> String {
    let name = if name.is_empty() { "mesh" } else { name };
    if names.insert(name.to_owned()) {
        return name.to_owned();
    }
    let mut k = 2;
    while !names.insert(format!("{name}#{k}")) {
        k += 1;
    }
    format!("{name}#{k}")
}

/// Parses an OBJ file (UTF-8 or ISO-8859-1) into one mesh per object or
/// group, given the `.mtl` files it names (`(name as written after mtllib, bytes)`).
pub fn parse_obj(bytes: &[u8], file: &str, mtl: &[(&str, &[u8])]) -> Result<ObjScene, ImportError> {
    let l = load(bytes, file, mtl)?;
    let mut meshes = Vec::with_capacity(l.models.len());
    let mut obj_vertices = Vec::with_capacity(l.models.len());
    let mut names = BTreeSet::new();
    let mut offset = 0;
    for model in &l.models {
        let m = &model.mesh;
        let count = m.indices.len() / 3;
        let ours = &l.triangles[offset..offset + count];
        let used: Vec<u32> = ours
            .iter()
            .flatten()
            .copied()
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let local_of = |g: u32| {
            used.binary_search(&g)
                .expect("collected from these triangles") as u32
        };
        let (tex_coords, tex_triangles) = tex_of(m);
        let mut normals = vec![None; used.len()];
        let normals = if fill_normals(m, ours, |g| local_of(g) as usize, &mut normals) {
            normals
                .into_iter()
                .map(|n| n.unwrap_or(Vec3::ZERO))
                .collect()
        } else {
            Vec::new()
        };
        meshes.push(Mesh {
            name: unique_name(&mut names, &model.name),
            positions: used.iter().map(|&g| l.scan.positions[g as usize]).collect(),
            normals,
            tex_coords,
            triangles: ours.iter().map(|t| t.map(local_of)).collect(),
            tex_triangles,
            material: m
                .material_id
                .and_then(|id| l.materials.get(id))
                .map(material_of)
                .unwrap_or_default(),
            parent: None,
            // OBJ has no notion of sides: both are drawn.
            solid: false,
        });
        obj_vertices.push(used);
        offset += count;
    }
    Ok(ObjScene {
        meshes,
        obj_vertices,
        vertex_count: l.scan.positions.len(),
        missing_mtl: l.missing.into_iter().collect(),
    })
}

/// Parses an OBJ file into a single mesh named `name` whose vertices are
/// all the file's `v` lines in order, so that vertex `k` of the mesh is OBJ
/// vertex `k + 1`: the numbering FDP files use. Objects and groups are
/// merged (the first one's material is kept); texture coordinates are kept
/// when every face has them.
pub fn parse_obj_mesh(
    bytes: &[u8],
    file: &str,
    mtl: &[(&str, &[u8])],
    name: &str,
) -> Result<(Mesh, Vec<String>), ImportError> {
    let l = load(bytes, file, mtl)?;
    let n = l.scan.positions.len();
    let mut normals = vec![None; n];
    let mut normals_ok = true;
    let mut tex_coords = Vec::new();
    let mut tex_triangles = Vec::new();
    let mut tex_ok = true;
    let mut offset = 0;
    for model in &l.models {
        let m = &model.mesh;
        let count = m.indices.len() / 3;
        let ours = &l.triangles[offset..offset + count];
        normals_ok &= fill_normals(m, ours, |g| g as usize, &mut normals);
        let (tc, tt) = tex_of(m);
        if tt.len() == count && tex_ok {
            let base = tex_coords.len() as u32;
            tex_coords.extend(tc);
            tex_triangles.extend(tt.into_iter().map(|t| t.map(|i| i + base)));
        } else {
            tex_ok = false;
        }
        offset += count;
    }
    if !tex_ok {
        tex_coords.clear();
        tex_triangles.clear();
    }
    let material = l
        .models
        .first()
        .and_then(|m| m.mesh.material_id)
        .and_then(|id| l.materials.get(id))
        .map(material_of)
        .unwrap_or_default();
    let mesh = Mesh {
        name: name.to_owned(),
        positions: l.scan.positions,
        normals: if normals_ok {
            normals
                .into_iter()
                .map(|n| n.unwrap_or(Vec3::ZERO))
                .collect()
        } else {
            Vec::new()
        },
        tex_coords,
        triangles: l.triangles,
        tex_triangles,
        material,
        parent: None,
        // OBJ has no notion of sides: both are drawn.
        solid: false,
    };
    Ok((mesh, l.missing.into_iter().collect()))
}

fn tex_of(m: &tobj::Mesh) -> (Vec<Vec2>, Vec<[u32; 3]>) {
    if m.texcoord_indices.is_empty() || m.texcoord_indices.len() != m.indices.len() {
        return (Vec::new(), Vec::new());
    }
    let tc = m
        .texcoords
        .chunks_exact(2)
        .map(|c| Vec2::new(c[0], c[1]))
        .collect();
    let tt = m
        .texcoord_indices
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (tc, tt)
}

/// Sets `out[slot(v)]` to each corner's normal; false when the file gives
/// no normals for every corner, or two different normals for one vertex
/// (then the player computes them).
fn fill_normals(
    m: &tobj::Mesh,
    ours: &[[u32; 3]],
    slot: impl Fn(u32) -> usize,
    out: &mut [Option<Vec3>],
) -> bool {
    if m.normal_indices.len() != m.indices.len() || m.normals.is_empty() {
        return false;
    }
    for (corner, &g) in ours.iter().flatten().enumerate() {
        let n = m.normal_indices[corner] as usize;
        let Some(c) = m.normals.get(3 * n..3 * n + 3) else {
            return false;
        };
        let n = Vec3::new(c[0], c[1], c[2]);
        let k = slot(g);
        match out[k] {
            None => out[k] = Some(n),
            Some(prev) if (prev - n).length() <= 1e-6 => {}
            Some(_) => return false,
        }
    }
    true
}

fn material_of(m: &tobj::Material) -> Material {
    let d = Material::default();
    Material {
        diffuse: m.diffuse.unwrap_or(d.diffuse),
        specular: m.specular.unwrap_or(d.specular),
        emissive: d.emissive,
        ambient_intensity: m
            .ambient
            .map_or(d.ambient_intensity, |a| (a[0] + a[1] + a[2]) / 3.0),
        // OBJ's Ns is a Phong exponent 0..1000; VRML's shininess is that / 128.
        shininess: m
            .shininess
            .map_or(d.shininess, |s| (s / 128.0).clamp(0.0, 1.0)),
        transparency: m
            .dissolve
            .map_or(d.transparency, |a| (1.0 - a).clamp(0.0, 1.0)),
        texture: m.diffuse_texture.clone(),
    }
}

/// Finds the first line tobj refuses, by reading prefixes of the file.
fn locate_tobj_error(file: &str, text: &str, e: tobj::LoadError) -> ImportError {
    let lines = numbered_lines(text);
    let prefix_fails = |n: usize| {
        let mut prefix = String::new();
        for (_, l) in &lines[..n] {
            prefix.push_str(l);
            prefix.push('\n');
        }
        tobj_load(&prefix, &[], &mut BTreeSet::new()).is_err()
    };
    let (mut lo, mut hi) = (0, lines.len());
    if !prefix_fails(hi) {
        return ImportError::in_file(
            file,
            ImportErrorKind::Structure(format!("tobj refuses the file: {e}")),
        );
    }
    while lo + 1 < hi {
        let mid = (lo + hi) / 2;
        if prefix_fails(mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    let line = lines.get(hi - 1).map_or(1, |l| l.0);
    ImportError::at(
        file,
        line,
        None,
        ImportErrorKind::Structure(format!("tobj refuses this line: {e}")),
    )
}

/// Imports an OBJ mesh as a face model without feature points or FATs (see
/// [`super::visage_fdp`] and [`super::xface_fdp`] for OBJ with an FDP).
pub fn import(bytes: &[u8], file: &str, mtl: &[(&str, &[u8])]) -> Result<FaceModel, ImportError> {
    let scene = parse_obj(bytes, file, mtl)?;
    let mut model = scene_model(scene, file, "fat::import::obj");
    super::mesh_fix::orient_all(&mut model);
    super::checked(model, file)
}

/// A face model holding a scene's meshes, with provenance metadata.
pub(crate) fn scene_model(scene: ObjScene, file: &str, importer: &str) -> FaceModel {
    let mut model = FaceModel {
        name: super::file_stem(file),
        meshes: scene.meshes,
        ..FaceModel::default()
    };
    model.metadata.insert("importer".into(), importer.into());
    model.metadata.insert("source".into(), file.into());
    if !scene.missing_mtl.is_empty() {
        model
            .metadata
            .insert("obj.missing_mtl".into(), scene.missing_mtl.join("\n"));
    }
    model
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "# a quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
                        o face\nf 1/1 2/2 3/3 4/4\nf -5/1 -3/3 -2/4\n";

    #[test]
    fn quads_are_fanned_and_unused_vertices_left_out() {
        let s = parse_obj(QUAD.as_bytes(), "q.obj", &[]).unwrap();
        assert_eq!(s.meshes.len(), 1);
        let m = &s.meshes[0];
        assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(s.obj_vertices[0], [0, 1, 2, 3]);
        assert_eq!(s.vertex_count, 5);
        assert_eq!(m.tex_triangles.len(), 3);
        assert_eq!(s.local_vertex(0, 4), None);
        assert_eq!(s.find_vertex(3), Some((0, 3)));
    }

    #[test]
    fn one_mesh_keeps_the_obj_numbering() {
        let (m, missing) = parse_obj_mesh(QUAD.as_bytes(), "q.obj", &[], "face").unwrap();
        assert_eq!(m.positions.len(), 5);
        assert_eq!(m.positions[4], Vec3::splat(5.0));
        assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert!(missing.is_empty());
    }

    #[test]
    fn what_only_tobj_refuses_is_found_by_line() {
        // `usemtl` without a name: the validator lets it pass, tobj does not.
        let e = parse_obj(
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl\nf 1 2 3\n",
            "m.obj",
            &[],
        )
        .unwrap_err();
        assert_eq!(e.line(), Some(4), "{e}");
        assert!(
            e.to_string()
                .contains("tobj refuses this line: material parse error"),
            "{e}"
        );
    }

    #[test]
    fn bad_lines_are_reported_with_their_column() {
        let e = parse_obj(b"v 0 0 0\nv 1 x 0\n", "b.obj", &[]).unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(2), Some(5)), "{e}");
        let e = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "b.obj", &[]).unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(4), Some(7)), "{e}");
        assert!(matches!(
            e.kind,
            ImportErrorKind::IndexOutOfRange {
                index: 4,
                count: 3,
                ..
            }
        ));
        let e = parse_obj(b"v 0 0 0\nf 1 1\n", "b.obj", &[]).unwrap_err();
        assert!(e.to_string().contains("three or more"), "{e}");
        let e = parse_obj(b"v 0 0 0\nf 0 1 1\n", "b.obj", &[]).unwrap_err();
        assert!(e.to_string().contains("counts from 1"), "{e}");
        let e = parse_obj(b"v 0 0 0 0\n", "b.obj", &[]).unwrap_err();
        assert!(e.to_string().contains("non-zero w"), "{e}");
    }
}

/// The material libraries an OBJ names with `mtllib` (file names relative to
/// the OBJ, in the order written), for a caller that reads them.
pub fn mtllib_names(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(bytes);
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("mtllib"))
        .filter(|rest| rest.starts_with(char::is_whitespace))
        .flat_map(|rest| {
            rest.split_whitespace()
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .collect()
}

#[cfg(test)]
mod mtllib_tests {
    #[test]
    fn mtllib_names_lists_every_library_and_ignores_lookalikes() {
        let obj = b"# mtllib not.mtl\nmtllib a.mtl b.mtl\nv 0 0 0\n  mtllib c.mtl\nmtllibx d.mtl\n";
        assert_eq!(super::mtllib_names(obj), ["a.mtl", "b.mtl", "c.mtl"]);
    }
}
