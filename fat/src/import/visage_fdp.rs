//! The visage-style text FDP (`.fdp`) that goes with a mesh
//! (`reference/mpeg4-fba.md` §4.3):
//!
//! ```text
//! 1.0 candide3.fdp 0 0 0 0 0 0
//! 2.1 0.000 -0.852 0.063 0.10
//! 2.2 0.000 -0.461 0.124 0.87
//! ```
//!
//! A header line (version, name, then numbers kept as metadata), then one
//! line per feature point: `<group>.<index> <x> <y> <z> <mesh>.<vertex>`.
//! `<mesh>` is the index of the mesh (for an OBJ, of its object or group in
//! file order) and `<vertex>` the vertex number (for an OBJ, its own 0-based
//! number, see [`super::obj`]). A line with only the label and `x y z` binds
//! the point to that position. Blank lines and lines starting with `#` are
//! skipped. Points of the non-standard groups 12..=14 (visage's candide3.fdp
//! has groups 12 and 14) are kept; a label that names no point (`2.99`,
//! `99.99`) is an error with its line and column
//! ([`crate::feature_points::check_known`]).

use glam::Vec3;

use super::error::{ImportError, ImportErrorKind};
use super::obj::parse_obj_mesh;
use super::text::{Token, decode_latin1_or_utf8, numbered_lines, parse_f32, show, tokens};
use crate::model::{FaceModel, FeaturePoint, FeaturePointBinding};

/// A visage FDP file as written.
#[derive(Clone, Debug, PartialEq)]
pub struct VisageFdp {
    /// The first word of the header line (`1.0`).
    pub version: String,
    /// The second word of the header line, the name the file gives itself.
    pub name: String,
    /// The numbers after the name on the header line.
    pub header_values: Vec<f32>,
    /// The feature point lines, in file order.
    pub points: Vec<VisagePoint>,
}

/// One feature point line.
#[derive(Clone, Debug, PartialEq)]
pub struct VisagePoint {
    /// The feature point's label (`2.1`).
    pub point: FeaturePoint,
    /// The position the line gives, in model units.
    pub position: Vec3,
    /// `(mesh, vertex)` when the line binds the point to a vertex.
    pub vertex: Option<(u32, u32)>,
    /// 1-based line of the point in the file.
    pub line: usize,
}

/// Parses a visage FDP file.
pub fn parse_visage_fdp(bytes: &[u8], file: &str) -> Result<VisageFdp, ImportError> {
    let text = decode_latin1_or_utf8(bytes);
    let mut header: Option<VisageFdp> = None;
    let mut seen = std::collections::BTreeMap::new();
    for (line, raw) in numbered_lines(&text) {
        let toks = tokens(raw);
        if toks.is_empty() || toks[0].text.starts_with('#') {
            continue;
        }
        let Some(fdp) = header.as_mut() else {
            if toks.len() < 2 || toks[0].text.parse::<f32>().is_err() {
                return Err(ImportError::at(
                    file,
                    line,
                    Some(toks[0].column),
                    ImportErrorKind::Expected {
                        expected: "the header: <version> <name> [numbers]".into(),
                        found: show(raw.trim()),
                    },
                ));
            }
            let header_values = toks[2..]
                .iter()
                .map(|&t| parse_f32(file, line, t, "a header number"))
                .collect::<Result<_, _>>()?;
            header = Some(VisageFdp {
                version: toks[0].text.to_owned(),
                name: toks[1].text.to_owned(),
                header_values,
                points: Vec::new(),
            });
            continue;
        };
        if toks.len() != 4 && toks.len() != 5 {
            return Err(ImportError::at(
                file,
                line,
                toks.get(5).or(toks.last()).map(|t| t.column),
                ImportErrorKind::Expected {
                    expected: "<group>.<index> <x> <y> <z> [<mesh>.<vertex>]".into(),
                    found: format!("{} values", toks.len()),
                },
            ));
        }
        let point: FeaturePoint = toks[0].text.parse().map_err(|_| {
            ImportError::at(
                file,
                line,
                Some(toks[0].column),
                ImportErrorKind::Expected {
                    expected: "a feature point label like 2.1".into(),
                    found: show(toks[0].text),
                },
            )
        })?;
        crate::feature_points::check_known(point).map_err(|e| {
            ImportError::at(
                file,
                line,
                Some(toks[0].column),
                ImportErrorKind::UnknownFeaturePoint(e),
            )
        })?;
        if let Some(first) = seen.insert(point, line) {
            return Err(ImportError::at(
                file,
                line,
                Some(toks[0].column),
                ImportErrorKind::Inconsistent(format!(
                    "feature point {point} is given twice (first on line {first})"
                )),
            ));
        }
        let position = Vec3::new(
            parse_f32(file, line, toks[1], "x")?,
            parse_f32(file, line, toks[2], "y")?,
            parse_f32(file, line, toks[3], "z")?,
        );
        let vertex = toks
            .get(4)
            .map(|&t| mesh_vertex(file, line, t))
            .transpose()?;
        fdp.points.push(VisagePoint {
            point,
            position,
            vertex,
            line,
        });
    }
    header.ok_or_else(|| {
        ImportError::at(
            file,
            1,
            None,
            ImportErrorKind::UnexpectedEof {
                expected: "the header: <version> <name> [numbers]".into(),
            },
        )
    })
}

fn mesh_vertex(file: &str, line: usize, tok: Token<'_>) -> Result<(u32, u32), ImportError> {
    tok.text
        .split_once('.')
        .and_then(|(m, v)| Some((m.parse().ok()?, v.parse().ok()?)))
        .ok_or_else(|| {
            ImportError::at(
                file,
                line,
                Some(tok.column),
                ImportErrorKind::Expected {
                    expected: "<mesh>.<vertex>, two whole numbers".into(),
                    found: show(tok.text),
                },
            )
        })
}

/// Binds the points of `fdp` on `meshes` (vertex numbers index the meshes'
/// positions directly) into `model`.
fn bind(fdp: &VisageFdp, file: &str, model: &mut FaceModel) -> Result<(), ImportError> {
    let mut off = 0usize;
    for p in &fdp.points {
        let binding = match p.vertex {
            None => FeaturePointBinding::Position(p.position),
            Some((mesh, v)) => {
                let at = model
                    .meshes
                    .get(mesh as usize)
                    .and_then(|m| m.positions.get(v as usize))
                    .ok_or_else(|| {
                        let why = match model.meshes.get(mesh as usize) {
                            None => format!("there are {} meshes", model.meshes.len()),
                            Some(m) => format!("mesh {mesh} has {} vertices", m.positions.len()),
                        };
                        ImportError::at(
                            file,
                            p.line,
                            None,
                            ImportErrorKind::Inconsistent(format!(
                                "{} is bound to {mesh}.{v}, but {why}",
                                p.point
                            )),
                        )
                    })?;
                if (*at - p.position).length() > 1e-3 * (1.0 + at.length()) {
                    off += 1;
                }
                FeaturePointBinding::Vertex {
                    mesh: mesh as usize,
                    vertex: v,
                }
            }
        };
        model.fdp.points.insert(p.point, binding);
    }
    model.metadata.insert("fdp.source".into(), file.into());
    model
        .metadata
        .insert("fdp.header".into(), format!("{} {}", fdp.version, fdp.name));
    if off > 0 {
        // The vertex is what the point follows; the file's copy of its position is only noted.
        model.metadata.insert(
            "fdp.position_mismatches".into(),
            format!("{off} points list a position that is not their vertex's"),
        );
    }
    Ok(())
}

/// Imports meshes in OBJ with their visage FDP: the meshes and the feature
/// points (FAPU then follow from the FDP; the format carries no FATs).
///
/// `objs[k]` is `(file name, bytes)` of mesh `k` of the FDP's `<mesh>.<vertex>`;
/// each OBJ becomes one mesh whose vertex `v` is the OBJ's vertex `v + 1`
/// ([`parse_obj_mesh`]). `mtl` holds the `.mtl` files they name.
pub fn import_obj(
    objs: &[(&str, &[u8])],
    mtl: &[(&str, &[u8])],
    fdp: &[u8],
    fdp_file: &str,
) -> Result<FaceModel, ImportError> {
    let parsed = parse_visage_fdp(fdp, fdp_file)?;
    let mut model = FaceModel {
        name: super::file_stem(fdp_file),
        ..FaceModel::default()
    };
    let mut missing = Vec::new();
    for (name, bytes) in objs {
        let (mesh, miss) = parse_obj_mesh(bytes, name, mtl, &super::file_stem(name))?;
        model.meshes.push(mesh);
        missing.extend(miss);
    }
    if model.meshes.is_empty() {
        return Err(ImportError::in_file(
            fdp_file,
            ImportErrorKind::Unsupported("no mesh was given for the FDP".into()),
        ));
    }
    bind(&parsed, fdp_file, &mut model)?;
    model
        .metadata
        .insert("importer".into(), "fat::import::visage_fdp".into());
    model.metadata.insert(
        "source".into(),
        objs.iter().map(|o| o.0).collect::<Vec<_>>().join("\n"),
    );
    if !missing.is_empty() {
        model
            .metadata
            .insert("obj.missing_mtl".into(), missing.join("\n"));
    }
    super::mesh_fix::orient_all(&mut model);
    super::checked(model, fdp_file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_points_and_bindings() {
        let f = parse_visage_fdp(
            b"1.0 candide3.fdp 0 0 0 0 0 0\n\n2.1 0 -0.85 0.06 0.10\n7.1 0 -1 -0.5\n",
            "c.fdp",
        )
        .unwrap();
        assert_eq!(
            (f.version.as_str(), f.name.as_str(), f.header_values.len()),
            ("1.0", "candide3.fdp", 6)
        );
        assert_eq!(f.points.len(), 2);
        assert_eq!(f.points[0].vertex, Some((0, 10)));
        assert_eq!(f.points[1].vertex, None);
        assert_eq!(f.points[1].point, FeaturePoint::new(7, 1));
    }

    #[test]
    fn non_standard_groups_are_kept() {
        // visage's candide3.fdp carries groups 12 and 14.
        let f = parse_visage_fdp(b"1.0 c.fdp\n12.1 0 0 0 0.3\n14.2 0 0 0 0.4\n", "c.fdp").unwrap();
        let points: Vec<FeaturePoint> = f.points.iter().map(|p| p.point).collect();
        assert_eq!(points, [FeaturePoint::new(12, 1), FeaturePoint::new(14, 2)]);
        assert!(!crate::feature_points::is_standard(points[0]));
    }

    #[test]
    fn malformed_lines_name_line_and_column() {
        let e = parse_visage_fdp(b"1.0 x\n2.1 0 0 0 0-10\n", "c.fdp").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(2), Some(11)), "{e}");
        let e = parse_visage_fdp(b"1.0 x\n2.x 0 0 0 0.1\n", "c.fdp").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(2), Some(1)), "{e}");
        let e = parse_visage_fdp(b"1.0 x\n2.1 0 0 0 0.1\n2.1 0 0 0 0.2\n", "c.fdp").unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        let e = parse_visage_fdp(b"candide\n", "c.fdp").unwrap_err();
        assert_eq!(e.line(), Some(1), "{e}");
        assert!(parse_visage_fdp(b"", "c.fdp").is_err());
    }
}
