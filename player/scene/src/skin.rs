//! H-Anim skinning (ISO/IEC 19774-1: a humanoid's `skinCoord` points moved
//! by the joints whose `skinCoordIndex`/`skinCoordWeight` name them) as a
//! glTF skin.
//!
//! glTF ignores the transform of a skinned mesh's node and draws its
//! vertices as `sum(w_j * world(joint_j) * inverseBind_j) * v`. H-Anim's
//! skin points are in the humanoid's space, in the bind pose the file
//! writes, so `inverseBind_j = world(joint_j)^-1 * world(humanoid)`: at the
//! bind pose every vertex lands where the humanoid places it, and a joint's
//! rotation (its OrientationInterpolator channel) moves the points it
//! weighs. The skinned mesh's node is a scene root (glTF's rule: parent
//! transforms do not reach a skinned mesh). The humanoid itself is joint 0,
//! holding the points no joint weighs. A point keeps its four heaviest
//! joints (glTF's JOINTS_0/WEIGHTS_0), their weights scaled to sum to 1.

use std::collections::HashMap;

use glam::Mat4;
use serde_json::{Value, json};
use vrml_parser::{NodeId, Scene};

use crate::fields::*;
use crate::{ExportError, Exporter, label};

/// The skinning of one humanoid's `skinCoord`.
#[derive(Clone, Debug)]
pub(crate) struct SkinSource {
    /// The HAnimHumanoid.
    pub humanoid: NodeId,
    /// The joints, in the order JOINTS_0 counts them after the humanoid (slot 0).
    pub joints: Vec<NodeId>,
    /// Per skin point, four (slot, weight) pairs.
    pub weights: Vec<[(u16, f32); 4]>,
}

/// The skinned Coordinate nodes of a scene: each humanoid's `skinCoord`
/// whose joints weigh some of its points.
pub(crate) fn sources(scene: &Scene, warnings: &mut Vec<String>) -> HashMap<NodeId, SkinSource> {
    let mut out = HashMap::new();
    for i in 0..scene.nodes.len() {
        let humanoid = NodeId(i as u32);
        if crate::hanim(scene, humanoid) != Some("Humanoid") {
            continue;
        }
        let n = crate::hanim_node(scene, humanoid);
        let Some(coord) = node(&n, "skinCoord") else {
            continue;
        };
        let points = vec3s(scene.node(coord), "point").len();
        let mut joints = Vec::new();
        for &j in nodes(&n, "joints") {
            let jn = crate::hanim_node(scene, j);
            if crate::hanim(scene, j) == Some("Joint")
                && !ints(&jn, "skinCoordIndex").is_empty()
                && !joints.contains(&j)
                && joints.len() < usize::from(u16::MAX) - 1
            {
                joints.push(j);
            }
        }
        if joints.is_empty() || points == 0 {
            continue;
        }
        let mut per_point: Vec<Vec<(u16, f32)>> = vec![Vec::new(); points];
        let mut out_of_range = 0usize;
        for (k, &j) in joints.iter().enumerate() {
            let jn = crate::hanim_node(scene, j);
            let index = ints(&jn, "skinCoordIndex");
            let weight = floats(&jn, "skinCoordWeight");
            for (m, &p) in index.iter().enumerate() {
                // A missing weight is a full one (the joint alone moves the point).
                let w = weight.get(m).copied().unwrap_or(1.0);
                match usize::try_from(p).ok().filter(|&p| p < points) {
                    Some(p) if w.is_finite() && w > 0.0 => per_point[p].push((k as u16 + 1, w)),
                    Some(_) => {}
                    None => out_of_range += 1,
                }
            }
        }
        if out_of_range > 0 {
            warnings.push(format!(
                "{}: {out_of_range} skinCoordIndex entries name no skin point; left out",
                label(scene, humanoid)
            ));
        }
        let mut dropped = 0usize;
        let weights = per_point
            .into_iter()
            .map(|mut list| {
                list.sort_by(|a, b| b.1.total_cmp(&a.1));
                if list.len() > 4 {
                    dropped += 1;
                    list.truncate(4);
                }
                let sum: f32 = list.iter().map(|e| e.1).sum();
                let mut four = [(0u16, 0.0f32); 4];
                if list.is_empty() || sum <= 0.0 {
                    four[0] = (0, 1.0);
                } else {
                    for (slot, e) in four.iter_mut().zip(&list) {
                        *slot = (e.0, e.1 / sum);
                    }
                    // Exactly 1 in f32, as glTF wants: the rounding goes to the heaviest.
                    let rest: f32 = four[1..].iter().map(|e| e.1).sum();
                    four[0].1 = 1.0 - rest;
                }
                four
            })
            .collect();
        if dropped > 0 {
            warnings.push(format!(
                "{}: {dropped} skin points weighed by more than 4 joints keep their 4 heaviest",
                label(scene, humanoid)
            ));
        }
        out.entry(coord).or_insert(SkinSource {
            humanoid,
            joints,
            weights,
        });
    }
    out
}

impl Exporter<'_> {
    /// JOINTS_0 and WEIGHTS_0 of a primitive over skin points (`source_point`).
    pub(crate) fn skin_attributes(
        &mut self,
        coord: NodeId,
        source_point: &[u32],
        attributes: &mut Value,
    ) -> Result<bool, ExportError> {
        let Some(src) = self.skins.get(&coord) else {
            return Ok(false);
        };
        let mut joints = Vec::with_capacity(source_point.len() * 8);
        let mut weights = Vec::with_capacity(source_point.len() * 16);
        for &p in source_point {
            let four = src.weights.get(p as usize).copied().unwrap_or([
                (0, 1.0),
                (0, 0.0),
                (0, 0.0),
                (0, 0.0),
            ]);
            for (j, w) in four {
                joints.extend(j.to_le_bytes());
                weights.extend(w.to_le_bytes());
            }
        }
        let d = &mut self.doc;
        let jv = d.view(&joints, Some(crate::glb::ARRAY_BUFFER))?;
        d.accessors.push(json!({"bufferView": jv, "byteOffset": 0, "componentType": 5123, "count": source_point.len(), "type": "VEC4"}));
        attributes["JOINTS_0"] = json!(d.accessors.len() - 1);
        let wv = d.view(&weights, Some(crate::glb::ARRAY_BUFFER))?;
        d.accessors.push(json!({"bufferView": wv, "byteOffset": 0, "componentType": 5126, "count": source_point.len(), "type": "VEC4"}));
        attributes["WEIGHTS_0"] = json!(d.accessors.len() - 1);
        Ok(true)
    }

    /// The glTF skin of a skinned Coordinate, written once its humanoid's
    /// joints are placed; `None` when the humanoid was not placed.
    pub(crate) fn skin_of(&mut self, coord: NodeId) -> Result<Option<usize>, ExportError> {
        if let Some(&s) = self.skin_index.get(&coord) {
            return Ok(Some(s));
        }
        let Some(src) = self.skins.get(&coord).cloned() else {
            return Ok(None);
        };
        let Some(body) = self
            .transforms
            .get(&src.humanoid)
            .and_then(|p| p.first())
            .copied()
        else {
            return Ok(None);
        };
        let mut nodes = vec![body.inner];
        let mut matrices: Vec<f32> = Mat4::IDENTITY.to_cols_array().to_vec();
        let mut unplaced = 0usize;
        for &j in &src.joints {
            match self.transforms.get(&j).and_then(|p| p.first()).copied() {
                Some(p) if !nodes.contains(&p.inner) => {
                    nodes.push(p.inner);
                    let ibm = p.world.inverse() * body.world;
                    if ibm.is_finite() {
                        matrices.extend(ibm.to_cols_array());
                    } else {
                        // A joint scaled to nothing has no inverse: its
                        // points are drawn where the joint puts them.
                        self.warn_once(format!(
                            "{}: its placement has no inverse (a zero scale?); its skin points are not kept in the bind pose",
                            label(self.scene, j)
                        ));
                        matrices.extend(Mat4::IDENTITY.to_cols_array());
                    }
                }
                _ => {
                    // A joint outside the skeleton (or listed twice) holds its
                    // points still: an extra node at the humanoid's place.
                    unplaced += 1;
                    let still = self.push_node(json!({}), j)?;
                    let kids = self.doc.nodes[body.inner]["children"]
                        .as_array()
                        .cloned()
                        .unwrap_or_default();
                    let mut kids = kids;
                    kids.push(json!(still));
                    self.doc.nodes[body.inner]["children"] = json!(kids);
                    nodes.push(still);
                    matrices.extend(Mat4::IDENTITY.to_cols_array());
                }
            }
        }
        if unplaced > 0 {
            self.warn_once(format!(
                "{}: {unplaced} skinning joints are not in its skeleton; their points stay in the bind pose",
                label(self.scene, src.humanoid)
            ));
        }
        let ibm = self.doc.floats(&matrices, "MAT4", 16, false)?;
        let mut skin = json!({"joints": nodes, "inverseBindMatrices": ibm, "skeleton": body.inner});
        if let Some(d) = &self.scene.node(src.humanoid).def {
            skin["name"] = json!(d);
        }
        self.doc.skins.push(skin);
        let index = self.doc.skins.len() - 1;
        self.skin_index.insert(coord, index);
        Ok(Some(index))
    }
}
