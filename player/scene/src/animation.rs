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

/// Target node -> the interpolator of type `interp` whose value reaches its
/// `field` (the first, if several do): Coordinate `point` from a
/// CoordinateInterpolator, Normal `vector` from a NormalInterpolator, Color
/// `color` from a ColorInterpolator.
pub(crate) fn interpolators_into(
    scene: &Scene,
    interp: &str,
    target: &str,
    field: &str,
) -> HashMap<NodeId, NodeId> {
    let mut out = HashMap::new();
    for r in &scene.routes {
        if scene.node(r.from).type_name == interp
            && bare(&r.from_field) == "value"
            && scene.node(r.to).type_name == target
            && bare(&r.to_field) == field
        {
            out.entry(r.to).or_insert(r.from);
        }
    }
    out
}

/// Interpolator -> the TimeSensor whose fraction drives it (the first ROUTE).
pub(crate) fn clocks(scene: &Scene) -> HashMap<NodeId, NodeId> {
    let mut clock: HashMap<NodeId, NodeId> = HashMap::new();
    for r in &scene.routes {
        if scene.node(r.from).type_name == "TimeSensor"
            && bare(&r.from_field) == "fraction"
            && bare(&r.to_field) == "fraction"
        {
            clock.entry(r.to).or_insert(r.from);
        }
    }
    clock
}

/// The value of a VEC3 interpolator (`count` values per key) at fraction
/// `at`, as VRML interpolates: linearly between the keys around it, the
/// first or last key's values outside them.
pub(crate) fn sample(keys: &[f32], values: &[[f32; 3]], count: usize, at: f32) -> Vec<Vec3> {
    let frame = |k: usize| &values[k * count..(k + 1) * count];
    let n = keys.len();
    let upper = keys.partition_point(|&k| k <= at);
    let (a, b, t) = if upper == 0 {
        (0, 0, 0.0)
    } else if upper >= n {
        (n - 1, n - 1, 0.0)
    } else {
        let (k0, k1) = (keys[upper - 1], keys[upper]);
        let t = if k1 > k0 { (at - k0) / (k1 - k0) } else { 0.0 };
        (upper - 1, upper, t)
    };
    frame(a)
        .iter()
        .zip(frame(b))
        .map(|(&p, &q)| Vec3::from(p).lerp(Vec3::from(q), t))
        .collect()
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
    let clock = clocks(scene);
    // TimeSensor -> its channels, in ROUTE order.
    let mut per_sensor: Vec<(NodeId, Vec<serde_json::Value>, Vec<serde_json::Value>)> = Vec::new();
    let mut sensor_slot: HashMap<NodeId, usize> = HashMap::new();
    let mut add = |ex: &mut Exporter<'_>,
                   sensor: NodeId,
                   input: Vec<f32>,
                   output: Vec<f32>,
                   width: usize,
                   kind: &str,
                   target: serde_json::Value|
     -> Result<(), ExportError> {
        // glTF allows one channel per node and path (or pointer) in an
        // animation: the first ROUTE wins, as the first event of a
        // timestamp does in VRML.
        if let Some(&slot) = sensor_slot.get(&sensor)
            && per_sensor[slot].2.iter().any(|c| c["target"] == target)
        {
            let what = match target["extensions"]["KHR_animation_pointer"]["pointer"].as_str() {
                Some(p) => p.to_string(),
                None => format!("node {} {}", target["node"], target["path"]),
            };
            ex.warn_once(format!(
                "{}: a second interpolator drives {what}; left out",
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
        channels.push(json!({"sampler": samplers.len() - 1, "target": target}));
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
                    add(ex, sensor, input.clone(), output, 3, "VEC3", json!({"node": node, "path": field}))?;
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
                    add(ex, sensor, input.clone(), output.clone(), 4, "VEC4", json!({"node": p.outer, "path": "rotation"}))?;
                }
            }
            // A mesh's morph targets come from the first of its
            // Coordinate-, Normal- and ColorInterpolators (the others share
            // its targets, `Exporter::morph_targets`), so only that one's
            // ROUTE finds the mesh here.
            ("CoordinateInterpolator", "Coordinate", "point")
            | ("NormalInterpolator", "Normal", "vector")
            | ("ColorInterpolator", "Color", "color") => {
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
                        add(ex, sensor, input.clone(), output.clone(), 1, "SCALAR", json!({"node": node, "path": "weights"}))?;
                    }
                }
            }
            ("ColorInterpolator", "Material", "diffuseColor" | "emissiveColor") => {
                let values = vec3s(from, "keyValue");
                let n = keys.len().min(values.len());
                if n == 0 {
                    continue;
                }
                let input = times(&keys[..n], cycle);
                let targets: Vec<(usize, f32, bool, bool)> = ex
                    .material_sources
                    .iter()
                    .filter(|m| m.material == r.to)
                    .map(|m| (m.index, m.alpha, m.diffuse_shown, m.lit))
                    .collect();
                if targets.is_empty() {
                    ex.warn_once(format!(
                        "{} drives {}.{}: no exported surface uses that Material",
                        label(scene, r.from),
                        label(scene, r.to),
                        r.to_field
                    ));
                }
                for (index, alpha, diffuse_shown, lit) in targets {
                    let color = |v: &[f32; 3]| Vec3::from(*v).clamp(Vec3::ZERO, Vec3::ONE);
                    let (pointer, output, width, kind) = if field == "diffuseColor" {
                        if !diffuse_shown {
                            // A Color node or an RGB texture replaces the
                            // diffuse colour (VRML's lighting rules): the
                            // animation would not show, as in VRML.
                            continue;
                        }
                        let out: Vec<f32> = values[..n]
                            .iter()
                            .flat_map(|v| {
                                let c = color(v);
                                [c.x, c.y, c.z, alpha]
                            })
                            .collect();
                        (format!("/materials/{index}/pbrMetallicRoughness/baseColorFactor"), out, 4, "VEC4")
                    } else if lit {
                        let out: Vec<f32> = values[..n].iter().flat_map(|v| color(v).to_array()).collect();
                        (format!("/materials/{index}/emissiveFactor"), out, 3, "VEC3")
                    } else {
                        // Lines and points are drawn unlit in the emissive
                        // colour (`material`), which is their base colour.
                        let out: Vec<f32> = values[..n]
                            .iter()
                            .flat_map(|v| {
                                let c = color(v);
                                [c.x, c.y, c.z, alpha]
                            })
                            .collect();
                        (format!("/materials/{index}/pbrMetallicRoughness/baseColorFactor"), out, 4, "VEC4")
                    };
                    ex.doc.extensions_used.insert("KHR_animation_pointer");
                    let target = json!({"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": pointer}}});
                    add(ex, sensor, input.clone(), output, width, kind, target)?;
                }
            }
            _ => ex.warn_once(format!(
                "{} drives {}.{}: not exported (glTF animates node translation, rotation, scale, morph weights and, through KHR_animation_pointer, material colours)",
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
