//! Reading a scene node's fields with VRML97's defaults (the typed scene
//! holds only the fields a file wrote).

use glam::{Quat, Vec2, Vec3};
use vrml_parser::{FieldValue, NodeId, SceneNode};

// The single values below fall back to the default when the file's value
// is not finite (1e39 reads as infinity): a NaN in a light or camera would
// reach the JSON as `null`.

pub fn f32_or(n: &SceneNode, name: &str, default: f32) -> f32 {
    let v = f32_raw(n, name, default);
    if v.is_finite() { v } else { default }
}

fn f32_raw(n: &SceneNode, name: &str, default: f32) -> f32 {
    match n.field(name) {
        Some(FieldValue::SFFloat(v)) => *v,
        Some(FieldValue::SFDouble(v)) => *v as f32,
        Some(FieldValue::SFTime(v)) => *v as f32,
        _ => default,
    }
}

pub fn f64_or(n: &SceneNode, name: &str, default: f64) -> f64 {
    match n.field(name) {
        Some(FieldValue::SFTime(v) | FieldValue::SFDouble(v)) => *v,
        Some(FieldValue::SFFloat(v)) => f64::from(*v),
        _ => default,
    }
}

pub fn bool_or(n: &SceneNode, name: &str, default: bool) -> bool {
    match n.field(name) {
        Some(FieldValue::SFBool(v)) => *v,
        _ => default,
    }
}

pub fn i32_or(n: &SceneNode, name: &str, default: i32) -> i32 {
    match n.field(name) {
        Some(FieldValue::SFInt32(v)) => *v,
        _ => default,
    }
}

pub fn vec3_or(n: &SceneNode, name: &str, default: Vec3) -> Vec3 {
    let v = vec3_raw(n, name, default);
    if v.is_finite() { v } else { default }
}

fn vec3_raw(n: &SceneNode, name: &str, default: Vec3) -> Vec3 {
    match n.field(name) {
        Some(FieldValue::SFVec3f(v) | FieldValue::SFColor(v)) => Vec3::from(*v),
        Some(FieldValue::SFVec3d(v)) => Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32),
        _ => default,
    }
}

pub fn vec2_or(n: &SceneNode, name: &str, default: Vec2) -> Vec2 {
    match n.field(name) {
        Some(FieldValue::SFVec2f(v)) if v.iter().all(|c| c.is_finite()) => Vec2::from(*v),
        _ => default,
    }
}

/// An SFRotation (axis, angle) as a unit quaternion; a zero axis is no
/// rotation.
pub fn rotation(r: [f32; 4]) -> Quat {
    let axis = Vec3::new(r[0], r[1], r[2]);
    let len = axis.length();
    if !(len > 0.0 && len.is_finite() && r[3].is_finite()) {
        return Quat::IDENTITY;
    }
    Quat::from_axis_angle(axis / len, r[3]).normalize()
}

pub fn rotation_or_identity(n: &SceneNode, name: &str) -> Quat {
    match n.field(name) {
        Some(FieldValue::SFRotation(r)) => rotation(*r),
        _ => Quat::IDENTITY,
    }
}

pub fn string(n: &SceneNode, name: &str) -> Option<String> {
    match n.field(name) {
        Some(FieldValue::SFString(s)) => Some(s.clone()),
        _ => None,
    }
}

pub fn strings<'a>(n: &'a SceneNode, name: &str) -> &'a [String] {
    match n.field(name) {
        Some(FieldValue::MFString(s)) => s,
        _ => &[],
    }
}

pub fn vec3s<'a>(n: &'a SceneNode, name: &str) -> &'a [[f32; 3]] {
    match n.field(name) {
        Some(FieldValue::MFVec3f(v) | FieldValue::MFColor(v)) => v,
        _ => &[],
    }
}

pub fn vec2s<'a>(n: &'a SceneNode, name: &str) -> &'a [[f32; 2]] {
    match n.field(name) {
        Some(FieldValue::MFVec2f(v)) => v,
        _ => &[],
    }
}

pub fn floats<'a>(n: &'a SceneNode, name: &str) -> &'a [f32] {
    match n.field(name) {
        Some(FieldValue::MFFloat(v)) => v,
        _ => &[],
    }
}

pub fn ints<'a>(n: &'a SceneNode, name: &str) -> &'a [i32] {
    match n.field(name) {
        Some(FieldValue::MFInt32(v)) => v,
        _ => &[],
    }
}

pub fn rotations<'a>(n: &'a SceneNode, name: &str) -> &'a [[f32; 4]] {
    match n.field(name) {
        Some(FieldValue::MFRotation(v)) => v,
        _ => &[],
    }
}

pub fn node(n: &SceneNode, name: &str) -> Option<NodeId> {
    match n.field(name) {
        Some(FieldValue::SFNode(Some(id))) => Some(*id),
        _ => None,
    }
}

pub fn nodes<'a>(n: &'a SceneNode, name: &str) -> &'a [NodeId] {
    match n.field(name) {
        Some(FieldValue::MFNode(v)) => v,
        _ => &[],
    }
}

/// A colour field of a `Color` (VRML97) or `ColorRGBA` (X3D) node, RGB.
pub fn colors(n: &SceneNode) -> Vec<Vec3> {
    match n.field("color") {
        Some(FieldValue::MFColor(v)) => v.iter().map(|&c| Vec3::from(c)).collect(),
        Some(FieldValue::MFColorRGBA(v)) => v.iter().map(|c| Vec3::new(c[0], c[1], c[2])).collect(),
        _ => Vec::new(),
    }
}
