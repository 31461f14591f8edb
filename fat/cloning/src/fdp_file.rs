//! FDPs as visage text `.fdp` files (the form `fat::import::visage_fdp`
//! reads): writing a face's feature points, and binding a parsed file onto
//! a face that has none.

use std::fmt::Write as _;

use fat::import::visage_fdp::VisageFdp;
use fat::import::{ImportError, ImportErrorKind};
use fat::{FaceModel, FeaturePointBinding};

/// The feature points of `model` as a visage text FDP: a header line, then
/// `<group>.<index> <x> <y> <z> <mesh>.<vertex>` per point bound to a vertex
/// (`<x> <y> <z>` only for a point at a fixed position). `name` goes in the
/// header.
pub fn fdp_text(model: &FaceModel, name: &str) -> String {
    let name: String = name
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    let mut s = format!(
        "1.0 {} 0 0 0 0 0 0\n",
        if name.is_empty() { "face" } else { &name }
    );
    for (fp, binding) in &model.fdp.points {
        let p = model.feature_point_position(*fp).and_then(Result::ok);
        let Some(p) = p else { continue };
        let _ = write!(s, "{fp} {} {} {}", p.x, p.y, p.z);
        if let FeaturePointBinding::Vertex { mesh, vertex } = binding {
            let _ = write!(s, " {mesh}.{vertex}");
        }
        s.push('\n');
    }
    s
}

/// Binds the points of a parsed visage FDP onto `model` (replacing its
/// FDP): `<mesh>.<vertex>` index the model's meshes and their positions; a
/// point without one stays at its position. A vertex that does not exist is
/// an error at the point's line.
pub fn apply_visage_fdp(
    model: &mut FaceModel,
    fdp: &VisageFdp,
    file: &str,
) -> Result<(), ImportError> {
    let mut points = std::collections::BTreeMap::new();
    for p in &fdp.points {
        let binding = match p.vertex {
            None => FeaturePointBinding::Position(p.position),
            Some((mesh, v)) => {
                let ok = model
                    .meshes
                    .get(mesh as usize)
                    .is_some_and(|m| (v as usize) < m.positions.len());
                if !ok {
                    let why = match model.meshes.get(mesh as usize) {
                        None => format!("the model has {} meshes", model.meshes.len()),
                        Some(m) => format!("mesh {mesh} has {} vertices", m.positions.len()),
                    };
                    return Err(ImportError::at(
                        file,
                        p.line,
                        None,
                        ImportErrorKind::Inconsistent(format!(
                            "{} is bound to {mesh}.{v}, but {why}",
                            p.point
                        )),
                    ));
                }
                FeaturePointBinding::Vertex {
                    mesh: mesh as usize,
                    vertex: v,
                }
            }
        };
        points.insert(p.point, binding);
    }
    model.fdp.points = points;
    model.metadata.insert("fdp.source".into(), file.into());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_fdp_reads_back_to_the_same_bindings() {
        let face = facekit_demo::face();
        let text = fdp_text(&face, "demo face");
        let parsed = fat::import::visage_fdp::parse_visage_fdp(text.as_bytes(), "d.fdp").unwrap();
        let mut bare = face.clone();
        bare.fdp.points.clear();
        apply_visage_fdp(&mut bare, &parsed, "d.fdp").unwrap();
        assert_eq!(bare.fdp, face.fdp);
    }

    #[test]
    fn a_vertex_beyond_the_mesh_is_an_error_at_its_line() {
        let mut face = facekit_demo::face();
        let parsed =
            fat::import::visage_fdp::parse_visage_fdp(b"1.0 x\n2.1 0 0 0 0.99999999\n", "x.fdp")
                .unwrap();
        let e = apply_visage_fdp(&mut face, &parsed, "x.fdp").unwrap_err();
        assert_eq!(e.line(), Some(2), "{e}");
    }
}
