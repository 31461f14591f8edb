//! A plain VRML97 neutral face's Transforms, restored.
//!
//! `fat`'s plain-scene importer applies every Transform to the positions and
//! keeps none, which is right for a scene but leaves a neutral face with no
//! eyes, jaw or tongue to turn. [`restore_transforms`] reads the scene again
//! and puts the Transforms back: one [`fat::Transform`] per `Transform` node
//! on the path to a mesh (named by its `DEF`, else `Transform<k>`; parents
//! before children), each mesh hung under its innermost one with its
//! positions, normals and interpolator displacements taken back into that
//! transform's coordinates. A transform's role comes from its name
//! (`LeftEye`, `left_eye`, `eye_L` -> [`TransformRole::LeftEye`]; `Jaw`;
//! `UpperTeeth`, `teeth_upper`; `LowerTeeth`; `Tongue`; `Head`), so an eye
//! then turns with FAPs 23-26 (the player's standard motion) even without
//! a target, and the compositor matches the targets' `DEF`'d Transforms to
//! them by name.
//!
//! Meshes are found by the name the importer gave them (the Shape's `DEF`,
//! else its geometry's). The scene is left flattened (nothing restored)
//! when a Transform or named Shape is reached by more than one path (USE),
//! when a Transform has a `scaleOrientation` (which [`fat::Transform`]
//! cannot hold), or when a mesh cannot be found by its name.

use std::collections::HashMap;

use fat::eval::rotation_vector;
use fat::import::vrml;
use fat::{FaceModel, Transform, TransformRole};
use glam::{Mat4, Quat, Vec3};
use vrml_parser::{FieldValue, NodeId, Scene};

use crate::error::ComposeError;

/// The role a transform's name says (see the module docs).
pub fn role_from_name(name: &str) -> TransformRole {
    let n: String = name
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect();
    match n.as_str() {
        "lefteye" | "eyeleft" | "eyel" | "leye" | "lefteyeball" | "eyeballleft" | "eyeballl" => {
            TransformRole::LeftEye
        }
        "righteye" | "eyeright" | "eyer" | "reye" | "righteyeball" | "eyeballright"
        | "eyeballr" => TransformRole::RightEye,
        "jaw" | "lowerjaw" | "jawbone" => TransformRole::Jaw,
        "upperteeth" | "teethupper" | "topteeth" | "teethtop" => TransformRole::UpperTeeth,
        "lowerteeth" | "teethlower" | "bottomteeth" | "teethbottom" => TransformRole::LowerTeeth,
        "tongue" => TransformRole::Tongue,
        "head" => TransformRole::Head,
        _ => TransformRole::Other,
    }
}

fn vec3(scene: &Scene, id: NodeId, field: &str, default: Vec3) -> Vec3 {
    match scene.node(id).field(field) {
        Some(FieldValue::SFVec3f(v)) => Vec3::from(*v),
        _ => default,
    }
}

fn local_matrix(t: &Transform) -> Mat4 {
    Mat4::from_translation(t.translation + t.center)
        * Mat4::from_quat(Quat::from_scaled_axis(rotation_vector(t.rotation)))
        * Mat4::from_scale(t.scale)
        * Mat4::from_translation(-t.center)
}

/// Restores the Transforms of the plain VRML97 scene `bytes` (named `file`)
/// into `model`, which [`fat::import::vrml`] made from the same bytes (see
/// the module docs). Returns how many transforms it restored (0 when it
/// left the model as it was).
pub fn restore_transforms(
    model: &mut FaceModel,
    bytes: &[u8],
    file: &str,
) -> Result<usize, ComposeError> {
    if !model.transforms.is_empty() {
        return Ok(0);
    }
    let doc = vrml::parse(bytes, file)?;
    let scene = doc
        .scene()
        .map_err(|e| vrml::parse_error(&vrml_parser::Error::Parse(e), file))?;

    // Walk the scene as the importer does; a path is the Transforms above.
    let mut shapes: HashMap<String, (usize, Vec<NodeId>)> = HashMap::new();
    let mut parents: HashMap<NodeId, Option<NodeId>> = HashMap::new();
    let mut stack: Vec<(NodeId, Vec<NodeId>)> =
        scene.roots.iter().rev().map(|&r| (r, Vec::new())).collect();
    let mut placed = 0usize;
    while let Some((id, path)) = stack.pop() {
        placed += 1;
        // The importer has walked the same scene within its budgets; this
        // walk visits what it visited.
        if placed > vrml::MAX_PLACED_NODES {
            return Ok(0);
        }
        let node = scene.node(id);
        let kids = |name: &str| match node.field(name) {
            Some(FieldValue::MFNode(ns)) => ns.clone(),
            _ => Vec::new(),
        };
        let mut next = |ns: Vec<NodeId>, path: &Vec<NodeId>| {
            for n in ns.into_iter().rev() {
                stack.push((n, path.clone()));
            }
        };
        match node.type_name.as_str() {
            "Transform" => {
                let parent = path.last().copied();
                if parents.insert(id, parent).is_some_and(|p| p != parent) {
                    return Ok(0);
                }
                match node.field("scaleOrientation") {
                    Some(FieldValue::SFRotation(r)) if r[3] != 0.0 => return Ok(0),
                    _ => {}
                }
                let mut p = path.clone();
                p.push(id);
                next(kids("children"), &p);
            }
            "Shape" => {
                let geometry = match node.field("geometry") {
                    Some(FieldValue::SFNode(Some(g))) => Some(*g),
                    _ => None,
                };
                let name = node
                    .def
                    .clone()
                    .or_else(|| geometry.and_then(|g| scene.node(g).def.clone()));
                if let Some(name) = name {
                    let e = shapes.entry(name).or_insert((0, path.clone()));
                    e.0 += 1;
                }
            }
            "Switch" => {
                let which = match node.field("whichChoice") {
                    Some(FieldValue::SFInt32(i)) => *i,
                    _ => -1,
                };
                let mut ns = kids("choice");
                if ns.is_empty() {
                    ns = kids("children");
                }
                if let Some(&n) = usize::try_from(which).ok().and_then(|i| ns.get(i)) {
                    next(vec![n], &path);
                }
            }
            "LOD" => {
                let mut ns = kids("level");
                if ns.is_empty() {
                    ns = kids("children");
                }
                if let Some(&n) = ns.first() {
                    next(vec![n], &path);
                }
            }
            _ => next(kids("children"), &path),
        }
    }

    // Every mesh must be found once by its name.
    let mut mesh_paths = Vec::with_capacity(model.meshes.len());
    for mesh in &model.meshes {
        match shapes.get(&mesh.name) {
            Some((1, path)) => mesh_paths.push(path.clone()),
            _ => return Ok(0),
        }
    }
    // One fat::Transform per Transform node on those paths, parents first.
    let mut index: HashMap<NodeId, usize> = HashMap::new();
    let mut transforms: Vec<Transform> = Vec::new();
    let mut taken: std::collections::HashSet<String> = std::collections::HashSet::new();
    for path in &mesh_paths {
        for (k, &id) in path.iter().enumerate() {
            if index.contains_key(&id) {
                continue;
            }
            let node = scene.node(id);
            let mut name = node
                .def
                .clone()
                .unwrap_or_else(|| format!("Transform{}", transforms.len()));
            while !taken.insert(name.clone()) {
                name = format!("{name}_{}", transforms.len());
            }
            let rotation = match node.field("rotation") {
                Some(FieldValue::SFRotation(r)) => *r,
                _ => [0.0, 0.0, 1.0, 0.0],
            };
            index.insert(id, transforms.len());
            transforms.push(Transform {
                role: role_from_name(&name),
                name,
                parent: k.checked_sub(1).map(|p| index[&path[p]]),
                translation: vec3(&scene, id, "translation", Vec3::ZERO),
                rotation,
                scale: vec3(&scene, id, "scale", Vec3::ONE),
                center: vec3(&scene, id, "center", Vec3::ZERO),
            });
        }
    }
    if transforms.is_empty() {
        return Ok(0);
    }
    let mut world: Vec<Mat4> = Vec::with_capacity(transforms.len());
    for t in &transforms {
        let w = t.parent.map_or(Mat4::IDENTITY, |p| world[p]) * local_matrix(t);
        world.push(w);
    }
    let mut restored = model.clone();
    for (m, path) in mesh_paths.iter().enumerate() {
        let Some(&last) = path.last() else { continue };
        let t = index[&last];
        let inv = world[t].inverse();
        if !inv.is_finite() {
            return Ok(0);
        }
        let mesh = &mut restored.meshes[m];
        mesh.parent = Some(t);
        for p in &mut mesh.positions {
            *p = inv.transform_point3(*p);
        }
        for n in &mut mesh.normals {
            *n = inv
                .transpose()
                .inverse()
                .transform_vector3(*n)
                .normalize_or_zero();
        }
        for d in restored
            .extra_deformations
            .iter_mut()
            .filter(|d| d.mesh == m)
        {
            for v in &mut d.displacements {
                *v = inv.transform_vector3(*v);
            }
        }
    }
    restored.transforms = transforms;
    if restored.validate().is_err() {
        return Ok(0);
    }
    let n = restored.transforms.len();
    restored.metadata.insert(
        "compose.transforms".into(),
        format!("{n} Transforms of the scene restored, the meshes in their coordinates"),
    );
    *model = restored;
    Ok(n)
}
