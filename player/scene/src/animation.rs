//! TimeSensor -> interpolator -> target ROUTE chains as glTF animations.
//!
//! A TimeSensor's `fraction_changed` runs 0 to 1 over `cycleInterval`
//! seconds, so an interpolator key `k` is the time `k * cycleInterval` of
//! the animation (keys clamped to 0..1, the only fractions a TimeSensor
//! sends). glTF needs strictly increasing times: a repeated key (VRML's way
//! to jump) becomes the next float up, a jump as sudden as glTF draws.

use std::collections::HashMap;

use glam::{Quat, Vec3};
use serde_json::json;
use vrml_parser::{NodeId, Scene};

use crate::fields::*;
use crate::{ExportError, Exporter, label};

/// A field name as a ROUTE may write it (`set_translation`,
/// `translation_changed`, `translation`), bare.
fn bare(field: &str) -> &str {
    let f = field.strip_prefix("set_").unwrap_or(field);
    f.strip_suffix("_changed").unwrap_or(f)
}

/// Coordinate node -> the CoordinateInterpolator whose value reaches its
/// `point` (the first, if several do).
pub(crate) fn coordinate_interpolators(scene: &Scene) -> HashMap<NodeId, NodeId> {
    let mut out = HashMap::new();
    for r in &scene.routes {
        if scene.node(r.from).type_name == "CoordinateInterpolator"
            && bare(&r.from_field) == "value"
            && scene.node(r.to).type_name == "Coordinate"
            && bare(&r.to_field) == "point"
        {
            out.entry(r.to).or_insert(r.from);
        }
    }
    out
}

/// The animation times of `keys` over `cycle` seconds: clamped to 0..1,
/// strictly increasing.
fn times(keys: &[f32], cycle: f32) -> Vec<f32> {
    let mut out: Vec<f32> = Vec::with_capacity(keys.len());
    for &k in keys {
        let mut t = if k.is_finite() {
            k.clamp(0.0, 1.0) * cycle
        } else {
            0.0
        };
        if let Some(&prev) = out.last()
            && t <= prev
        {
            t = f32::from_bits(prev.to_bits() + 1);
        }
        out.push(t);
    }
    out
}

pub(crate) fn export(ex: &mut Exporter<'_>) -> Result<(), ExportError> {
    let scene = ex.scene;
    // Interpolator -> the TimeSensor whose fraction drives it.
    let mut clock: HashMap<NodeId, NodeId> = HashMap::new();
    for r in &scene.routes {
        if scene.node(r.from).type_name == "TimeSensor"
            && bare(&r.from_field) == "fraction"
            && bare(&r.to_field) == "fraction"
        {
            clock.entry(r.to).or_insert(r.from);
        }
    }
    // TimeSensor -> its channels, in ROUTE order.
    let mut per_sensor: Vec<(NodeId, Vec<serde_json::Value>, Vec<serde_json::Value>)> = Vec::new();
    let mut sensor_slot: HashMap<NodeId, usize> = HashMap::new();
    let mut add = |ex: &mut Exporter<'_>,
                   sensor: NodeId,
                   input: Vec<f32>,
                   output: Vec<f32>,
                   width: usize,
                   kind: &str,
                   node: usize,
                   path: &str|
     -> Result<(), ExportError> {
        // glTF allows one channel per node and path in an animation: the
        // first ROUTE wins, as the first event of a timestamp does in VRML.
        if let Some(&slot) = sensor_slot.get(&sensor)
            && per_sensor[slot]
                .2
                .iter()
                .any(|c| c["target"]["node"] == node && c["target"]["path"] == path)
        {
            ex.warn_once(format!(
                "{}: a second interpolator drives node {node} {path}; left out",
                label(ex.scene, sensor)
            ));
            return Ok(());
        }
        let i = ex.doc.floats(&input, "SCALAR", 1, true)?;
        let o = ex.doc.floats(&output, kind, width, false)?;
        let slot = *sensor_slot.entry(sensor).or_insert_with(|| {
            per_sensor.push((sensor, Vec::new(), Vec::new()));
            per_sensor.len() - 1
        });
        let (_, samplers, channels) = &mut per_sensor[slot];
        samplers.push(json!({"input": i, "output": o, "interpolation": "LINEAR"}));
        channels
            .push(json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": path}}));
        Ok(())
    };
    for r in &scene.routes {
        let from = scene.node(r.from);
        let to = scene.node(r.to);
        if from.type_name == "Script" {
            ex.warn_once(format!(
                "{}: Scripts are not run; what it drives ({}.{}) is not animated",
                label(scene, r.from),
                label(scene, r.to),
                r.to_field
            ));
            continue;
        }
        let interp = from.type_name.as_str();
        if !interp.ends_with("Interpolator") || bare(&r.from_field) != "value" {
            continue;
        }
        let Some(&sensor) = clock.get(&r.from) else {
            continue;
        };
        let cycle = f64_or(scene.node(sensor), "cycleInterval", 1.0) as f32;
        let cycle = if cycle > 0.0 && cycle.is_finite() {
            cycle
        } else {
            1.0
        };
        let keys = floats(from, "key");
        let field = bare(&r.to_field);
        // H-Anim joints (and the humanoid, sites) are placed like Transforms.
        let target = match to.type_name.as_str() {
            "HAnimHumanoid" | "HAnimJoint" | "HAnimSite" => "Transform",
            other => other,
        };
        match (interp, target, field) {
            ("PositionInterpolator", "Transform", "translation" | "scale") => {
                let values = vec3s(from, "keyValue");
                let n = keys.len().min(values.len());
                if n == 0 {
                    continue;
                }
                let input = times(&keys[..n], cycle);
                for p in ex.transforms.get(&r.to).cloned().unwrap_or_default() {
                    let (node, offset) = if field == "translation" {
                        (p.outer, p.center)
                    } else {
                        (p.scale, Vec3::ZERO)
                    };
                    let output: Vec<f32> = values[..n]
                        .iter()
                        .flat_map(|&v| (Vec3::from(v) + offset).to_array())
                        .collect();
                    add(ex, sensor, input.clone(), output, 3, "VEC3", node, field)?;
                }
            }
            ("OrientationInterpolator", "Transform", "rotation") => {
                let values = rotations(from, "keyValue");
                let n = keys.len().min(values.len());
                if n == 0 {
                    continue;
                }
                let input = times(&keys[..n], cycle);
                let mut prev = Quat::IDENTITY;
                let mut output = Vec::with_capacity(4 * n);
                for &v in &values[..n] {
                    let mut q = rotation(v);
                    if q.dot(prev) < 0.0 {
                        q = -q;
                    }
                    prev = q;
                    output.extend(q.to_array());
                }
                for p in ex.transforms.get(&r.to).cloned().unwrap_or_default() {
                    add(ex, sensor, input.clone(), output.clone(), 4, "VEC4", p.outer, "rotation")?;
                }
            }
            ("CoordinateInterpolator", "Coordinate", "point") => {
                let morphs: Vec<(usize, usize)> = ex
                    .mesh_morphs
                    .iter()
                    .filter(|m| m.1 == r.from)
                    .map(|m| (m.0, m.2))
                    .collect();
                for (mesh, k) in morphs {
                    let input = times(&keys[..k.min(keys.len())], cycle);
                    // One target per key: at key i only target i is on, and
                    // between keys the weights hand over linearly, as VRML
                    // interpolates the points.
                    let mut output = vec![0.0f32; input.len() * k];
                    for i in 0..input.len() {
                        output[i * k + i] = 1.0;
                    }
                    for &node in ex.mesh_nodes.get(&mesh).cloned().unwrap_or_default().iter() {
                        add(ex, sensor, input.clone(), output.clone(), 1, "SCALAR", node, "weights")?;
                    }
                }
            }
            _ => ex.warn_once(format!(
                "{} drives {}.{}: not exported (glTF animates node translation, rotation, scale and morph weights)",
                label(scene, r.from),
                label(scene, r.to),
                r.to_field
            )),
        }
    }
    for (sensor, samplers, channels) in per_sensor {
        if channels.is_empty() {
            continue;
        }
        let n = scene.node(sensor);
        let mut a = json!({
            "samplers": samplers,
            "channels": channels,
            "extras": {
                "loop": bool_or(n, "loop", false),
                "cycleInterval": f64_or(n, "cycleInterval", 1.0),
            },
        });
        if let Some(d) = &n.def {
            a["name"] = json!(d);
        }
        ex.doc.animations.push(a);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_become_strictly_increasing_times() {
        let t = times(&[0.0, 0.5, 0.5, 1.0, 2.0], 4.0);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[1], 2.0);
        assert!(t[2] > 2.0 && t[2] < 2.001);
        assert_eq!(t[3], 4.0);
        assert!(t[4] > 4.0);
        assert!(t.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn route_field_names_are_compared_bare() {
        assert_eq!(bare("set_translation"), "translation");
        assert_eq!(bare("value_changed"), "value");
        assert_eq!(bare("point"), "point");
    }
}
