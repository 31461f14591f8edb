//! `FaceModel::validate`: valid models pass; each kind of fault is reported
//! with the table or part it is in.

use fat::{
    FaceAnimationTable, FaceModel, FatTarget, FeaturePoint, FeaturePointBinding, Mesh, MeshTable,
    ModelError, TableKind, TableProblem, Transform, TransformTable,
};
use glam::Vec3;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_models_are_valid(m in crate::strategies::model()) {
        prop_assert_eq!(m.validate(), Ok(()));
    }
}

fn base() -> FaceModel {
    let mut m = FaceModel::default();
    m.meshes.push(Mesh {
        name: "skin".into(),
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        ..Mesh::default()
    });
    m.transforms.push(Transform {
        name: "jaw".into(),
        ..Transform::default()
    });
    m.fats.push(FaceAnimationTable {
        target: FatTarget::LowLevel(3),
        meshes: vec![MeshTable {
            mesh: 0,
            borders: vec![0.0, 1024.0],
            vertices: vec![1, 3],
            displacements: vec![Vec3::ZERO, Vec3::ZERO, Vec3::NEG_Y, Vec3::NEG_Y],
        }],
        transforms: vec![TransformTable {
            transform: 0,
            borders: vec![-10.0, 0.0, 10.0],
            rotations: vec![
                [1.0, 0.0, 0.0, -0.1],
                [1.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.1],
            ],
            translations: vec![],
            scales: vec![],
        }],
    });
    m
}

fn table_problem(m: &FaceModel) -> (TableKind, TableProblem, String) {
    match m.validate() {
        Err(e @ ModelError::Table { .. }) => {
            let text = e.to_string();
            let ModelError::Table { table, problem } = e else {
                unreachable!()
            };
            (table.kind, problem, text)
        }
        other => panic!("expected a table error, got {other:?}"),
    }
}

#[test]
fn the_base_model_is_valid() {
    assert_eq!(base().validate(), Ok(()));
}

#[test]
fn table_faults_name_the_table() {
    let mut m = base();
    m.fats[0].meshes[0].borders = vec![0.0, 0.0];
    let (kind, p, text) = table_problem(&m);
    assert_eq!(
        (kind, p),
        (TableKind::Mesh, TableProblem::BordersNotIncreasing(1))
    );
    assert!(
        text.contains("FAP 3 open_jaw") && text.contains("mesh table 0") && text.contains("`skin`"),
        "{text}"
    );

    let mut m = base();
    m.fats[0].meshes[0].borders = vec![1.0, 1024.0];
    assert_eq!(table_problem(&m).1, TableProblem::NoZeroBorder);

    let mut m = base();
    m.fats[0].meshes[0].displacements[1] = Vec3::X;
    assert_eq!(
        table_problem(&m).1,
        TableProblem::NonZeroAtZero { vertex: 3 }
    );

    let mut m = base();
    m.fats[0].meshes[0].vertices = vec![1, 4];
    assert_eq!(
        table_problem(&m).1,
        TableProblem::VertexOutOfRange {
            vertex: 4,
            count: 4
        }
    );

    let mut m = base();
    m.fats[0].meshes[0].vertices = vec![3, 1];
    assert_eq!(table_problem(&m).1, TableProblem::VerticesNotAscending(1));

    let mut m = base();
    m.fats[0].meshes[0].displacements.pop();
    assert_eq!(
        table_problem(&m).1,
        TableProblem::Length {
            what: "displacement",
            expected: 4,
            found: 3
        }
    );

    let mut m = base();
    m.fats[0].meshes[0].mesh = 5;
    assert_eq!(table_problem(&m).1, TableProblem::NoSuchMesh(5));

    let mut m = base();
    m.fats[0].transforms[0].rotations[1][3] = 0.5;
    let (kind, p, text) = table_problem(&m);
    assert_eq!(
        (kind, p),
        (
            TableKind::Transform,
            TableProblem::NotNeutralAtZero { what: "rotation" }
        )
    );
    assert!(
        text.contains("transform table 0") && text.contains("`jaw`"),
        "{text}"
    );

    let mut m = base();
    m.fats[0].transforms[0].scales = vec![Vec3::ONE];
    assert_eq!(
        table_problem(&m).1,
        TableProblem::Length {
            what: "scale",
            expected: 3,
            found: 1
        }
    );

    let mut m = base();
    m.fats[0].transforms[0].borders[2] = f32::NAN;
    assert!(matches!(
        table_problem(&m).1,
        TableProblem::BorderNotFinite { index: 2, .. }
    ));
}

#[test]
fn other_faults() {
    let mut m = base();
    m.fats[0].target = FatTarget::Viseme(15);
    assert!(matches!(
        m.validate(),
        Err(ModelError::BadTarget { fat: 0, .. })
    ));

    let mut m = base();
    m.meshes[0].triangles.push([0, 1, 9]);
    assert!(matches!(
        m.validate(),
        Err(ModelError::Mesh { mesh: 0, .. })
    ));

    let mut m = base();
    m.transforms[0].parent = Some(0);
    assert!(matches!(
        m.validate(),
        Err(ModelError::Transform { transform: 0, .. })
    ));

    let mut m = base();
    m.meshes.push(Mesh {
        name: "skin".into(),
        ..Mesh::default()
    });
    assert!(matches!(
        m.validate(),
        Err(ModelError::DuplicateName { .. })
    ));

    let mut m = base();
    m.fdp.points.insert(
        FeaturePoint::new(2, 1),
        FeaturePointBinding::Vertex { mesh: 0, vertex: 4 },
    );
    assert!(matches!(m.validate(), Err(ModelError::FeaturePoint { .. })));

    let mut m = base();
    m.fapu_override = Some(fat::Fapu {
        irisd0: 0.0,
        es0: 1.0,
        ens0: 1.0,
        mns0: 1.0,
        mw0: 1.0,
    });
    assert!(matches!(m.validate(), Err(ModelError::Fapu(_))));
}
