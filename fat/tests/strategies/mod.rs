//! proptest strategies for random face models.

use std::collections::BTreeMap;

use fat::{
    Deformation, FaceAnimationTable, FaceModel, Fapu, FatTarget, Fdp, FeaturePoint,
    FeaturePointBinding, Material, Mesh, MeshTable, Transform, TransformRole, TransformTable,
};
use glam::{Vec2, Vec3};
use proptest::collection::vec;
use proptest::prelude::*;

/// Any finite f32, weighted towards ordinary values.
pub fn float() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -100.0f32..100.0,
        1 => proptest::num::f32::NORMAL | proptest::num::f32::SUBNORMAL | proptest::num::f32::ZERO,
        1 => (-1000i32..1000).prop_map(|i| i as f32),
    ]
}

pub fn vec3() -> impl Strategy<Value = Vec3> {
    (float(), float(), float()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

pub fn vec2() -> impl Strategy<Value = Vec2> {
    (float(), float()).prop_map(|(x, y)| Vec2::new(x, y))
}

/// Strictly increasing borders with 1..=4 intervals, one of them 0. Integral
/// like BIFS borders most of the time, fractional sometimes.
pub fn borders() -> impl Strategy<Value = Vec<f32>> {
    (1usize..=4, any::<bool>()).prop_flat_map(|(intervals, fractional)| {
        vec(1u32..2000, intervals).prop_flat_map(move |steps| {
            let n = steps.len();
            (0..=n).prop_map(move |zero_at| {
                let scale = if fractional { 0.37 } else { 1.0 };
                // Borders at cumulative steps, shifted so entry `zero_at` is 0.
                let mut acc = 0.0f32;
                let mut b = vec![0.0f32];
                for s in &steps {
                    acc += *s as f32 * scale;
                    b.push(acc);
                }
                let shift = b[zero_at];
                let mut out: Vec<f32> = b.iter().map(|x| x - shift).collect();
                out[zero_at] = 0.0;
                out
            })
        })
    })
}

/// A vector with components in -1000..1000: evaluation tests need room
/// to interpolate and extrapolate without overflowing.
pub fn moderate_vec3() -> impl Strategy<Value = Vec3> {
    (-1000.0f32..1000.0, -1000.0f32..1000.0, -1000.0f32..1000.0)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

pub fn mesh_table(mesh: usize, vertex_count: usize) -> impl Strategy<Value = MeshTable> {
    mesh_table_of(mesh, vertex_count, vec3().boxed())
}

pub fn mesh_table_of(
    mesh: usize,
    vertex_count: usize,
    component: BoxedStrategy<Vec3>,
) -> impl Strategy<Value = MeshTable> {
    (
        borders(),
        proptest::sample::subsequence(
            (0..vertex_count as u32).collect::<Vec<_>>(),
            0..=vertex_count.min(12),
        ),
    )
        .prop_flat_map(move |(borders, vertices)| {
            let zero = borders.iter().position(|&b| b == 0.0).unwrap();
            let n = vertices.len();
            let nb = borders.len();
            vec(component.clone(), n * nb).prop_map(move |mut displacements| {
                for d in &mut displacements[zero * n..(zero + 1) * n] {
                    *d = Vec3::ZERO;
                }
                MeshTable {
                    mesh,
                    borders: borders.clone(),
                    vertices: vertices.clone(),
                    displacements,
                }
            })
        })
}

fn rotation() -> impl Strategy<Value = [f32; 4]> {
    (vec3(), float()).prop_map(|(a, angle)| {
        let a = if a == Vec3::ZERO { Vec3::Z } else { a };
        [a.x, a.y, a.z, angle]
    })
}

pub fn transform_table(transform: usize) -> impl Strategy<Value = TransformTable> {
    (borders(), any::<(bool, bool, bool)>()).prop_flat_map(move |(borders, (r, t, s))| {
        let nb = borders.len();
        let zero = borders.iter().position(|&b| b == 0.0).unwrap();
        (
            vec(rotation(), if r { nb } else { 0 }),
            vec(vec3(), if t { nb } else { 0 }),
            vec(vec3(), if s { nb } else { 0 }),
        )
            .prop_map(move |(mut rotations, mut translations, mut scales)| {
                if let Some(r) = rotations.get_mut(zero) {
                    r[3] = 0.0;
                }
                if let Some(t) = translations.get_mut(zero) {
                    *t = Vec3::ZERO;
                }
                if let Some(s) = scales.get_mut(zero) {
                    *s = Vec3::ONE;
                }
                TransformTable {
                    transform,
                    borders: borders.clone(),
                    rotations,
                    translations,
                    scales,
                }
            })
    })
}

/// A name: mostly a VRML identifier, sometimes anything (empty, dots,
/// spaces, quotes, non-ASCII), which the file must still carry.
pub fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => "[A-Za-z_][A-Za-z0-9_\\-]{0,8}",
        1 => ".{0,8}",
    ]
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![3 => "[ -~]{0,12}", 1 => ".{0,12}", 1 => Just("a \"quoted\" \\ back\nslash".to_string())]
}

fn material() -> impl Strategy<Value = Material> {
    (
        (vec3(), vec3(), vec3()),
        (float(), float(), float()),
        proptest::option::of(text()),
    )
        .prop_map(|((d, s, e), (a, sh, t), texture)| Material {
            diffuse: d.to_array(),
            specular: s.to_array(),
            emissive: e.to_array(),
            ambient_intensity: a,
            shininess: sh,
            transparency: t,
            texture,
        })
}

fn mesh(transform_count: usize) -> impl Strategy<Value = Mesh> {
    (3usize..20).prop_flat_map(move |nv| {
        let tri = vec([0..nv as u32, 0..nv as u32, 0..nv as u32], 0..12);
        (
            name(),
            vec(vec3(), nv),
            prop_oneof![Just(0usize), Just(nv)],
            prop_oneof![Just(0usize), Just(nv), Just(nv + 3)],
            tri,
            material(),
            proptest::option::of(0..transform_count.max(1)),
            any::<bool>(),
            any::<bool>(),
        )
            .prop_flat_map(
                move |(name, positions, nn, nt, triangles, material, parent, tex_tris, solid)| {
                    let ntri = triangles.len();
                    let tex_triangles = if nt > 0 && (tex_tris || nt < nv) {
                        vec([0..nt as u32, 0..nt as u32, 0..nt as u32], ntri).boxed()
                    } else {
                        Just(Vec::new()).boxed()
                    };
                    (vec(vec3(), nn), vec(vec2(), nt), tex_triangles).prop_map(
                        move |(normals, tex_coords, tex_triangles)| Mesh {
                            name: name.clone(),
                            positions: positions.clone(),
                            normals,
                            tex_coords,
                            triangles: triangles.clone(),
                            tex_triangles,
                            material: material.clone(),
                            parent: if transform_count == 0 { None } else { parent },
                            solid,
                        },
                    )
                },
            )
    })
}

fn role() -> impl Strategy<Value = TransformRole> {
    proptest::sample::select(vec![
        TransformRole::Head,
        TransformRole::LeftEye,
        TransformRole::RightEye,
        TransformRole::Jaw,
        TransformRole::UpperTeeth,
        TransformRole::LowerTeeth,
        TransformRole::Tongue,
        TransformRole::Other,
    ])
}

fn transforms() -> impl Strategy<Value = Vec<Transform>> {
    vec(
        (
            name(),
            role(),
            any::<prop::sample::Index>(),
            any::<bool>(),
            vec3(),
            rotation(),
            vec3(),
            vec3(),
        ),
        0..4,
    )
    .prop_map(|ts| {
        ts.into_iter()
            .enumerate()
            .map(
                |(i, (name, role, p, has_parent, translation, rotation, scale, center))| {
                    Transform {
                        name,
                        role,
                        parent: (i > 0 && has_parent).then(|| p.index(i)),
                        translation,
                        rotation,
                        scale,
                        center,
                    }
                },
            )
            .collect()
    })
}

fn target() -> impl Strategy<Value = FatTarget> {
    prop_oneof![
        (3usize..=68).prop_map(FatTarget::LowLevel),
        (1u8..=14).prop_map(FatTarget::Viseme),
        (1u8..=6).prop_map(FatTarget::Expression),
    ]
}

fn uniquify(names: impl Iterator<Item = String>) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    names
        .map(|n| {
            let mut n = n;
            while !seen.insert(n.clone()) {
                n.push('2');
            }
            n
        })
        .collect()
}

/// A random valid face model.
pub fn model() -> impl Strategy<Value = FaceModel> {
    transforms()
        .prop_flat_map(|transforms| {
            let nt = transforms.len();
            (Just(transforms), vec(mesh(nt), 1..3))
        })
        .prop_flat_map(|(mut transforms, mut meshes)| {
            let tnames = uniquify(transforms.iter().map(|t| t.name.clone()));
            for (t, n) in transforms.iter_mut().zip(tnames) {
                t.name = n;
            }
            let mnames = uniquify(meshes.iter().map(|m| m.name.clone()));
            for (m, n) in meshes.iter_mut().zip(mnames) {
                m.name = n;
            }
            let sizes: Vec<usize> = meshes.iter().map(|m| m.positions.len()).collect();
            let nt = transforms.len();
            let s2 = sizes.clone();
            let fat = (target(), 0..=2usize, 0..=2usize).prop_flat_map(move |(target, nm, ntt)| {
                let s = s2.clone();
                let mts = vec(any::<prop::sample::Index>(), nm).prop_flat_map(move |idx| {
                    idx.iter()
                        .map(|i| {
                            let m = i.index(s.len());
                            mesh_table(m, s[m])
                        })
                        .collect::<Vec<_>>()
                });
                let tts = if nt == 0 {
                    Just(Vec::new()).boxed()
                } else {
                    vec(any::<prop::sample::Index>(), ntt)
                        .prop_flat_map(move |idx| {
                            idx.iter()
                                .map(|i| transform_table(i.index(nt)))
                                .collect::<Vec<_>>()
                        })
                        .boxed()
                };
                (mts, tts).prop_map(move |(meshes, transforms)| FaceAnimationTable {
                    target,
                    meshes,
                    transforms,
                })
            });
            let s3 = sizes.clone();
            let fdp = vec(
                (
                    // Labels an FDP may carry: the standard's 84 and the
                    // non-standard groups 12..=14 (`check_known`).
                    prop::sample::select(
                        fat::feature_points::ALL
                            .iter()
                            .map(|i| (i.point.group, i.point.index))
                            .chain((12u8..=14).flat_map(|g| (1u8..=15).map(move |i| (g, i))))
                            .collect::<Vec<_>>(),
                    ),
                    prop_oneof![
                        any::<prop::sample::Index>().prop_map(Ok),
                        vec3().prop_map(Err),
                    ],
                ),
                0..6,
            )
            .prop_map(move |pts| {
                let mut points = BTreeMap::new();
                for ((g, i), b) in pts {
                    let binding = match b {
                        Ok(idx) => {
                            let mesh = idx.index(s3.len());
                            FeaturePointBinding::Vertex {
                                mesh,
                                vertex: idx.index(s3[mesh]) as u32,
                            }
                        }
                        Err(p) => FeaturePointBinding::Position(p),
                    };
                    points.insert(FeaturePoint::new(g, i), binding);
                }
                Fdp { points }
            });
            let s4 = sizes.clone();
            let deformation = (text(), text(), any::<prop::sample::Index>()).prop_flat_map(
                move |(kind, name, idx)| {
                    let mesh = idx.index(s4.len());
                    let nv = s4[mesh];
                    proptest::sample::subsequence((0..nv as u32).collect::<Vec<_>>(), 0..=nv.min(6))
                        .prop_flat_map(move |vertices| {
                            let (kind, name) = (kind.clone(), name.clone());
                            vec(vec3(), vertices.len()).prop_map(move |displacements| Deformation {
                                kind: kind.clone(),
                                name: name.clone(),
                                mesh,
                                vertices: vertices.clone(),
                                displacements,
                            })
                        })
                },
            );
            let fapu = proptest::option::of((
                0.001f32..10.0,
                0.001f32..10.0,
                0.001f32..10.0,
                0.001f32..10.0,
                0.001f32..10.0,
            ))
            .prop_map(|f| {
                f.map(|(irisd0, es0, ens0, mns0, mw0)| Fapu {
                    irisd0,
                    es0,
                    ens0,
                    mns0,
                    mw0,
                })
            });
            let metadata = proptest::collection::btree_map(text(), text(), 0..3);
            (
                text(),
                Just(meshes),
                Just(transforms),
                fdp,
                fapu,
                vec(fat, 0..4),
                vec(deformation, 0..2),
                metadata,
            )
        })
        .prop_map(
            |(name, meshes, transforms, fdp, fapu_override, fats, extra_deformations, metadata)| {
                FaceModel {
                    name,
                    meshes,
                    transforms,
                    fdp,
                    fapu_override,
                    fats,
                    extra_deformations,
                    metadata,
                }
            },
        )
}
