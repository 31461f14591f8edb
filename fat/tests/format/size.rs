//! How big a face model file is: a face with tables for all 66 low-level
//! FAPs, 14 visemes and 6 expressions, against its neutral mesh alone; and
//! the tables' cost does not grow with the mesh, only with the vertices they
//! move. Run with `--nocapture` to see the figures.

use facekit_test_support::Lcg;
use fat::{
    FaceAnimationTable, FaceModel, FatTarget, Mesh, MeshTable, Transform, TransformRole,
    TransformTable,
};
use glam::{Vec2, Vec3};

/// A head-sized ellipsoid patch of `rows × cols` vertices with texture
/// coordinates, two transforms for the eyes, and `tables` FATs.
fn face(rows: usize, cols: usize, with_tables: bool) -> FaceModel {
    let mut rng = Lcg(42);
    let mut positions = Vec::with_capacity(rows * cols);
    let mut tex_coords = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            let (u, v) = (c as f32 / (cols - 1) as f32, r as f32 / (rows - 1) as f32);
            let (theta, phi) = ((u - 0.5) * 2.6, (v - 0.5) * 2.4);
            positions.push(Vec3::new(
                0.08 * theta.sin() * phi.cos(),
                0.11 * phi.sin(),
                0.09 * theta.cos() * phi.cos(),
            ));
            tex_coords.push(Vec2::new(u, v));
        }
    }
    let mut triangles = Vec::new();
    for r in 0..rows - 1 {
        for c in 0..cols - 1 {
            let i = (r * cols + c) as u32;
            let (right, down) = (i + 1, i + cols as u32);
            triangles.push([i, down, right]);
            triangles.push([right, down, down + 1]);
        }
    }
    let n = positions.len() as u32;
    let skin = Mesh {
        name: "skin".into(),
        positions,
        tex_coords,
        triangles,
        ..Mesh::default()
    };
    let eye = |name: &str, role, x: f32| Transform {
        name: name.into(),
        role,
        center: Vec3::new(x, 0.03, 0.06),
        ..Transform::default()
    };
    let mut m = FaceModel {
        name: "size-report".into(),
        meshes: vec![skin],
        transforms: vec![
            eye("eye_l", TransformRole::LeftEye, 0.03),
            eye("eye_r", TransformRole::RightEye, -0.03),
        ],
        ..FaceModel::default()
    };
    if !with_tables {
        return m;
    }
    // A table moving `count` vertices from `start`, with `borders`.
    let mut mesh_table = |start: u32, count: u32, borders: Vec<f32>| {
        let vertices: Vec<u32> = (0..count)
            .map(|k| (start + k * 3) % n)
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let zero = borders.iter().position(|&b| b == 0.0).unwrap();
        let mut displacements = Vec::with_capacity(borders.len() * vertices.len());
        for k in 0..borders.len() {
            for _ in &vertices {
                displacements.push(if k == zero {
                    Vec3::ZERO
                } else {
                    Vec3::new(
                        rng.range(-0.004, 0.004),
                        rng.range(-0.004, 0.004),
                        rng.range(-0.002, 0.002),
                    )
                });
            }
        }
        MeshTable {
            mesh: 0,
            borders,
            vertices,
            displacements,
        }
    };
    for fap in 3usize..=68 {
        let info = fat::fap::info(fap).unwrap();
        let target = FatTarget::LowLevel(fap);
        if (23..=26).contains(&fap) {
            // Eyeball rotations drive the eye transforms.
            let axis = if fap <= 24 {
                [0.0, 1.0, 0.0]
            } else {
                [1.0, 0.0, 0.0]
            };
            let transform = if fap % 2 == 1 { 0 } else { 1 };
            let rot = |a: f32| [axis[0], axis[1], axis[2], a];
            m.fats.push(FaceAnimationTable {
                target,
                meshes: vec![],
                transforms: vec![TransformTable {
                    transform,
                    borders: vec![-100_000.0, 0.0, 100_000.0],
                    rotations: vec![rot(-1.0), rot(0.0), rot(1.0)],
                    translations: vec![],
                    scales: vec![],
                }],
            });
            continue;
        }
        let (lo, hi) = info.default_intra_range();
        let borders = if lo < 0.0 {
            vec![lo / 2.0, 0.0, hi / 2.0]
        } else {
            vec![0.0, hi / 2.0]
        };
        // Each low-level FAP moves a region of 40 vertices.
        let table = mesh_table(fap as u32 * 97, 40, borders);
        m.fats.push(FaceAnimationTable {
            target,
            meshes: vec![table],
            transforms: vec![],
        });
    }
    for v in 1u8..=14 {
        // A viseme moves the mouth region, 250 vertices.
        let table = mesh_table(v as u32 * 31, 250, vec![0.0, 63.0]);
        m.fats.push(FaceAnimationTable {
            target: FatTarget::Viseme(v),
            meshes: vec![table],
            transforms: vec![],
        });
    }
    for e in 1u8..=6 {
        // An expression moves much of the face, 500 vertices.
        let table = mesh_table(e as u32 * 53, 500, vec![0.0, 63.0]);
        m.fats.push(FaceAnimationTable {
            target: FatTarget::Expression(e),
            meshes: vec![table],
            transforms: vec![],
        });
    }
    m
}

fn bytes(m: &FaceModel) -> usize {
    fat::format::write(m).unwrap().len()
}

fn moved(m: &FaceModel) -> (usize, usize) {
    let tables = m.fats.iter().flat_map(|f| &f.meshes);
    let vertices = tables.clone().map(|t| t.vertices.len()).sum();
    let values = tables.map(|t| t.displacements.len()).sum();
    (vertices, values)
}

#[test]
fn full_tables_against_the_neutral_mesh() {
    // 33 × 44 = 1452 vertices, the size of the Wild Magic morph faces.
    let neutral = face(33, 44, false);
    let full = face(33, 44, true);
    assert_eq!(full.fats.len(), 66 + 14 + 6);
    let (nb, fb) = (bytes(&neutral), bytes(&full));
    let (mv, vals) = moved(&full);
    println!(
        "size report: neutral mesh {} vertices: {nb} bytes; with 66 FAP + 14 viseme + 6 expression tables \
         ({mv} moved-vertex entries, {vals} stored displacements): {fb} bytes = {:.2} × neutral; \
         {:.1} bytes per stored displacement",
        neutral.meshes[0].positions.len(),
        fb as f64 / nb as f64,
        (fb - nb) as f64 / vals as f64
    );
    // The same tables stored for every vertex of the mesh (zeros for the
    // unmoved ones), as a whole-mesh morph target would.
    let mut dense = full.clone();
    let all: Vec<u32> = (0..full.meshes[0].positions.len() as u32).collect();
    for t in dense.fats.iter_mut().flat_map(|f| &mut f.meshes) {
        let mut d = vec![Vec3::ZERO; t.borders.len() * all.len()];
        for k in 0..t.borders.len() {
            for (m, &v) in t.vertices.iter().enumerate() {
                d[k * all.len() + v as usize] = t.displacements[k * t.vertices.len() + m];
            }
        }
        t.vertices = all.clone();
        t.displacements = d;
    }
    let db = bytes(&dense);
    println!(
        "size report: the same tables over every vertex: {db} bytes ({:.2} × the sparse file)",
        db as f64 / fb as f64
    );
    assert!(db > fb);
    // What the tables cost is about one short vector per stored
    // displacement (a zero vector at border 0 is "0 0 0,").
    assert!((fb - nb) as f64 / (vals as f64) < 40.0);
}

#[test]
fn table_bytes_grow_with_moved_vertices_not_with_the_mesh() {
    let table_bytes = |rows, cols| bytes(&face(rows, cols, true)) - bytes(&face(rows, cols, false));
    let small = table_bytes(33, 44);
    let big = table_bytes(66, 88); // four times the vertices, the same tables
    println!("table bytes: {small} on a 1452-vertex mesh, {big} on a 5808-vertex mesh");
    // Only the vertex indices get a digit longer; no table grows with the mesh.
    assert!((big as f64) < small as f64 * 1.05, "{small} -> {big}");
}
