//! Morph targets: the one way facekit writes them (position deltas from the
//! base mesh, sparse where few vertices move, names in
//! `mesh.extras.targetNames`, which three.js, Babylon.js and Blender read).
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

/// Writes one target's POSITION accessor over `count` vertices: sparse when
/// at most half the vertices move (indices and values only), dense
/// otherwise. Returns the primitive's `targets[i]` object.
pub(crate) fn write_target(
    doc: &mut Doc,
    count: usize,
    target: &MorphTarget,
) -> Result<Value, ExportError> {
    let (mut lo, mut hi) = (Vec3::ZERO, Vec3::ZERO);
    for (_, d) in &target.deltas {
        lo = lo.min(*d);
        hi = hi.max(*d);
    }
    if target.deltas.len() * 2 > count {
        let mut dense = vec![Vec3::ZERO; count];
        for &(v, d) in &target.deltas {
            dense[v as usize] = d;
        }
        // POSITION targets need min/max, exactly those of the data.
        let a = doc.vec3(&dense, Some(crate::glb::ARRAY_BUFFER), true)?;
        return Ok(json!({"POSITION": a}));
    }
    let mut entries = target.deltas.clone();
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
    doc.accessors.push(json!({
        "componentType": 5126, "count": count, "type": "VEC3",
        "min": lo.to_array(), "max": hi.to_array(),
        "sparse": {
            "count": entries.len(),
            "indices": {"bufferView": iv, "componentType": 5125},
            "values": {"bufferView": vv},
        },
    }));
    Ok(json!({"POSITION": doc.accessors.len() - 1}))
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
