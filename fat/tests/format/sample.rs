//! A small face built in code: the example of `docs/face-model-format.md`.

use std::collections::BTreeMap;

use fat::{
    FaceAnimationTable, FaceModel, FatTarget, Fdp, FeaturePoint, FeaturePointBinding, Material,
    Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
use glam::{Vec2, Vec3};

/// A lip-and-jaw patch of 6 vertices under a head transform, an eye, an FDP,
/// one FAP table per kind (mesh + transform), a viseme and an expression.
pub fn sample_face() -> FaceModel {
    let skin = Mesh {
        name: "skin".into(),
        positions: vec![
            Vec3::new(-0.25, 0.15, 0.2),
            Vec3::new(0.0, 0.2, 0.25),
            Vec3::new(0.25, 0.15, 0.2),
            Vec3::new(0.0, 0.1, 0.25),
            Vec3::new(0.0, -0.3, 0.2),
            Vec3::new(0.0, 0.5, 0.3),
        ],
        normals: vec![],
        tex_coords: vec![
            Vec2::new(0.0, 0.5),
            Vec2::new(0.5, 0.6),
            Vec2::new(1.0, 0.5),
            Vec2::new(0.5, 0.4),
            Vec2::new(0.5, 0.0),
            Vec2::new(0.5, 1.0),
        ],
        triangles: vec![
            [0, 3, 1],
            [1, 3, 2],
            [0, 4, 3],
            [3, 4, 2],
            [0, 1, 5],
            [1, 2, 5],
        ],
        tex_triangles: vec![],
        material: Material {
            diffuse: [0.9, 0.7, 0.6],
            texture: Some("skin.png".into()),
            ..Material::default()
        },
        parent: Some(0),
        // An open patch: both sides drawn (the file says solid FALSE).
        solid: false,
    };
    let eye = Mesh {
        name: "left_eye".into(),
        positions: vec![
            Vec3::new(0.3, 1.0, 0.1),
            Vec3::new(0.32, 1.0, 0.1),
            Vec3::new(0.3, 1.02, 0.1),
        ],
        triangles: vec![[0, 1, 2]],
        material: Material {
            diffuse: [0.2, 0.3, 0.8],
            shininess: 0.8,
            ..Material::default()
        },
        parent: Some(1),
        solid: true,
        ..Mesh::default()
    };
    let head = Transform {
        name: "head".into(),
        role: TransformRole::Head,
        center: Vec3::new(0.0, -0.6, -0.1),
        ..Transform::default()
    };
    let eye_t = Transform {
        name: "left_eye_pivot".into(),
        role: TransformRole::LeftEye,
        parent: Some(0),
        center: Vec3::new(0.3, 1.0, 0.0),
        ..Transform::default()
    };
    let mut points = BTreeMap::new();
    let v = |vertex| FeaturePointBinding::Vertex { mesh: 0, vertex };
    points.insert(FeaturePoint::new(2, 1), v(4));
    points.insert(FeaturePoint::new(2, 2), v(3));
    points.insert(FeaturePoint::new(8, 3), v(2));
    points.insert(FeaturePoint::new(8, 4), v(0));
    points.insert(FeaturePoint::new(9, 15), v(5));
    points.insert(
        FeaturePoint::new(3, 5),
        FeaturePointBinding::Vertex { mesh: 1, vertex: 0 },
    );
    points.insert(
        FeaturePoint::new(7, 1),
        FeaturePointBinding::Position(Vec3::new(0.0, -0.6, -0.1)),
    );
    let open_jaw = FaceAnimationTable {
        target: FatTarget::LowLevel(3),
        meshes: vec![MeshTable {
            mesh: 0,
            borders: vec![0.0, 512.0, 1024.0],
            vertices: vec![3, 4],
            displacements: vec![
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::new(0.0, -0.05, 0.0),
                Vec3::new(0.0, -0.1, 0.0),
                Vec3::new(0.0, -0.08, 0.0),
                Vec3::new(0.0, -0.18, -0.01),
            ],
        }],
        transforms: vec![],
    };
    let yaw = FaceAnimationTable {
        target: FatTarget::LowLevel(23),
        meshes: vec![],
        transforms: vec![TransformTable {
            transform: 1,
            borders: vec![-100_000.0, 0.0, 100_000.0],
            rotations: vec![
                [0.0, 1.0, 0.0, -1.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 1.0],
            ],
            translations: vec![],
            scales: vec![],
        }],
    };
    let pp = FaceAnimationTable {
        target: FatTarget::Viseme(1),
        meshes: vec![MeshTable {
            mesh: 0,
            borders: vec![0.0, 63.0],
            vertices: vec![1, 3],
            displacements: vec![
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::new(0.0, -0.02, 0.01),
                Vec3::new(0.0, 0.02, 0.01),
            ],
        }],
        transforms: vec![],
    };
    let joy = FaceAnimationTable {
        target: FatTarget::Expression(1),
        meshes: vec![MeshTable {
            mesh: 0,
            borders: vec![0.0, 63.0],
            vertices: vec![0, 2],
            displacements: vec![
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::new(-0.03, 0.02, 0.0),
                Vec3::new(0.03, 0.02, 0.0),
            ],
        }],
        transforms: vec![],
    };
    let mut metadata = BTreeMap::new();
    metadata.insert(
        "source".to_string(),
        "fat/tests/format/sample.rs".to_string(),
    );
    FaceModel {
        name: "sample".into(),
        meshes: vec![skin, eye],
        transforms: vec![head, eye_t],
        fdp: Fdp { points },
        fapu_override: None,
        fats: vec![open_jaw, yaw, pp, joy],
        extra_deformations: vec![],
        metadata,
    }
}
