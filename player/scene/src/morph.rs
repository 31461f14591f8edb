//! Morph targets: the one way facekit writes them (position deltas from the
//! base mesh, sparse where few vertices move, names in
//! `mesh.extras.targetNames`, which three.js, Babylon.js and Blender read).
//! An animated mesh's targets also carry `NORMAL` deltas (the normals of
//! the key frame, so the lighting follows the moving surface); every
//! target of a primitive has the same attributes, as three.js needs.
//!
//! The face GLB writer (`facekit-gltf`) lays its FAT targets out the same
//! way (sparse VEC3 deltas over the primitive's vertices); this module is
//! the scene exporter's copy of that layout, written against plain
//! vertex/delta lists so that a writer of either kind can call it.

use glam::Vec3;
use serde_json::{Value, json};

use crate::ExportError;
use crate::glb::Doc;

/// One morph target of a primitive: a name and the vertices it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct MorphTarget {
    /// The target's name (`mesh.extras.targetNames`).
    pub name: String,
    /// (vertex, position delta), vertices increasing, zero deltas left out.
    pub deltas: Vec<(u32, Vec3)>,
    /// (vertex, normal delta), the same way; empty where normals do not change.
    pub normal_deltas: Vec<(u32, Vec3)>,
}

/// Which attributes every target of one primitive carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct TargetAttributes {
    pub position: bool,
    pub normal: bool,
}

/// The deltas that move `base` onto `frame` (vertex by vertex; `map[v]` is
/// the frame's point that vertex `v` shows), zero deltas left out.
pub fn deltas(base: &[Vec3], frame: &[Vec3], map: &[u32]) -> Vec<(u32, Vec3)> {
    map.iter()
        .enumerate()
        .filter_map(|(v, &p)| {
            let d = frame.get(p as usize).copied().unwrap_or(base[v]) - base[v];
            (d != Vec3::ZERO && d.is_finite()).then_some((v as u32, d))
        })
        .collect()
}

/// Writes one target over `count` vertices: each attribute of `which` as
/// its own accessor, sparse when at most half the vertices change (indices
/// and values only), dense otherwise. Returns the primitive's `targets[i]`
/// object.
pub(crate) fn write_target(
    doc: &mut Doc,
    count: usize,
    target: &MorphTarget,
    which: TargetAttributes,
) -> Result<Value, ExportError> {
    let mut out = json!({});
    if which.position {
        // POSITION targets need min/max, exactly those of the data.
        out["POSITION"] = json!(write_deltas(doc, count, &target.deltas, true)?);
    }
    if which.normal {
        out["NORMAL"] = json!(write_deltas(doc, count, &target.normal_deltas, false)?);
    }
    Ok(out)
}

fn write_deltas(
    doc: &mut Doc,
    count: usize,
    deltas: &[(u32, Vec3)],
    bounds: bool,
) -> Result<usize, ExportError> {
    let (mut lo, mut hi) = (Vec3::ZERO, Vec3::ZERO);
    for (_, d) in deltas {
        lo = lo.min(*d);
        hi = hi.max(*d);
    }
    if deltas.len() * 2 > count {
        let mut dense = vec![Vec3::ZERO; count];
        for &(v, d) in deltas {
            dense[v as usize] = d;
        }
        return doc.vec3(&dense, Some(crate::glb::ARRAY_BUFFER), bounds);
    }
    let mut entries = deltas.to_vec();
    if entries.is_empty() {
        // A sparse accessor needs one entry; a zero delta is harmless.
        entries.push((0, Vec3::ZERO));
    }
    let idx: Vec<u8> = entries.iter().flat_map(|e| e.0.to_le_bytes()).collect();
    let vals: Vec<u8> = entries
        .iter()
        .flat_map(|e| e.1.to_array())
        .flat_map(f32::to_le_bytes)
        .collect();
    let iv = doc.view(&idx, None)?;
    let vv = doc.view(&vals, None)?;
    let mut a = json!({
        "componentType": 5126, "count": count, "type": "VEC3",
        "sparse": {
            "count": entries.len(),
            "indices": {"bufferView": iv, "componentType": 5125},
            "values": {"bufferView": vv},
        },
    });
    if bounds {
        a["min"] = json!(lo.to_array());
        a["max"] = json!(hi.to_array());
    }
    doc.accessors.push(a);
    Ok(doc.accessors.len() - 1)
}

/// The deltas from `base` to `frame`, vertex by vertex (same length), zero
/// deltas left out.
pub(crate) fn vertex_deltas(base: &[Vec3], frame: &[Vec3]) -> Vec<(u32, Vec3)> {
    base.iter()
        .zip(frame)
        .enumerate()
        .filter_map(|(v, (&b, &f))| {
            let d = f - b;
            (d.abs().max_element() > 1e-7 && d.is_finite()).then_some((v as u32, d))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deltas_follow_the_vertex_map_and_leave_out_zeros() {
        let base = [Vec3::ZERO, Vec3::X, Vec3::ZERO];
        // Vertices 0 and 2 both show point 0 (a corner split by its normals).
        let frame = [Vec3::Y, Vec3::X];
        assert_eq!(
            deltas(&base, &frame, &[0, 1, 0]),
            [(0, Vec3::Y), (2, Vec3::Y)]
        );
    }
}
