//! Polygons of plain VRML scenes cut into triangles (`fat::import::triangulate`
//! through `fat::import::vrml`): concave, huge, self-touching, flat and
//! random outlines, and the corpus files with polygons of five or more corners.

use std::time::Instant;

use fat::import::triangulate::{triangulate, triangulate_polygon};
use fat::import::vrml;
use glam::{DVec2, DVec3, Quat, Vec3};
use proptest::prelude::*;

use super::fixture;

/// Signed area about +z of a triangle.
fn tri_area_z(p: &[Vec3], t: [usize; 3]) -> f64 {
    let [a, b, c] = t.map(|i| p[i].as_dvec3());
    (b - a).cross(c - a).z / 2.0
}

/// Area of a triangle in space.
fn tri_area(p: &[Vec3], t: [u32; 3]) -> f64 {
    let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
    (b - a).cross(c - a).length() / 2.0
}

/// Signed area about +z of a polygon (shoelace), in the xy plane.
fn shoelace(p: &[Vec3]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i].as_dvec3(), p[(i + 1) % n].as_dvec3());
            a.x * b.y - a.y * b.x
        })
        .sum::<f64>()
        / 2.0
}

/// Newell's vector area of a polygon in space (its area when planar).
fn newell(p: &[DVec3]) -> DVec3 {
    let n = p.len();
    let c = p.iter().sum::<DVec3>() / n as f64;
    (0..n)
        .map(|i| (p[i] - c).cross(p[(i + 1) % n] - c))
        .sum::<DVec3>()
        / 2.0
}

/// Even-odd test of a point against a polygon's outline in the xy plane.
fn inside(p: &[Vec3], q: DVec2) -> bool {
    let n = p.len();
    let mut c = false;
    for i in 0..n {
        let (a, b) = (p[i].as_dvec3(), p[(i + 1) % n].as_dvec3());
        if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            c = !c;
        }
    }
    c
}

fn centroid(p: &[Vec3], t: [usize; 3]) -> DVec2 {
    t.iter().map(|&i| p[i].truncate().as_dvec2()).sum::<DVec2>() / 3.0
}

/// Checks that `tris` tile the simple xy polygon `p`: `n - 2` triangles, all
/// counter-clockwise with their centroids inside, areas adding up to the
/// polygon's within `rel`.
fn assert_tiles(p: &[Vec3], tris: &[[usize; 3]], rel: f64) {
    assert_eq!(tris.len(), p.len() - 2);
    let want = shoelace(p);
    let got: f64 = tris.iter().map(|t| tri_area_z(p, *t)).sum();
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "area {got}, polygon {want}"
    );
    for t in tris {
        assert!(tri_area_z(p, *t) > 0.0, "{t:?} is wound clockwise or flat");
        assert!(inside(p, centroid(p, *t)), "{t:?} lies outside the polygon");
    }
}

/// A comb: `teeth` teeth (1 wide, 1 apart, 4 tall) on a base 1 high, `4 * teeth`
/// corners counter-clockwise, area `(2 teeth - 1) + 4 teeth`.
fn comb(teeth: usize) -> Vec<Vec3> {
    let right = (2 * teeth - 1) as f32;
    let mut p = vec![Vec3::ZERO, Vec3::new(right, 0.0, 0.0)];
    for k in (0..teeth).rev() {
        let x = 2.0 * k as f32;
        p.extend([Vec3::new(x + 1.0, 5.0, 0.0), Vec3::new(x, 5.0, 0.0)]);
        if k > 0 {
            p.extend([Vec3::new(x, 1.0, 0.0), Vec3::new(x - 1.0, 1.0, 0.0)]);
        }
    }
    p
}

/// A spiral strip `turns` times round, `n` corners in along its outer side
/// and `n` out along its inner side (counter-clockwise): deeply concave.
fn spiral(n: usize, turns: f64) -> Vec<Vec3> {
    let arm = |k: usize, width: f64| {
        let t = k as f64 / (n - 1) as f64 * turns * std::f64::consts::TAU;
        let r = 1.0 + t + width;
        Vec3::new((r * t.cos()) as f32, (r * t.sin()) as f32, 0.0)
    };
    let mut p: Vec<Vec3> = (0..n).map(|k| arm(k, 0.0)).collect();
    p.extend((0..n).rev().map(|k| arm(k, 3.0)));
    // Out along the inner side the outside is on the left: turn it round.
    p.reverse();
    p
}

/// A star of `points` points, radii 2 and 0.6.
fn star(points: usize) -> Vec<Vec3> {
    (0..2 * points)
        .map(|i| {
            let a = i as f64 * std::f64::consts::PI / points as f64;
            let r = if i % 2 == 0 { 2.0 } else { 0.6 };
            Vec3::new((r * a.cos()) as f32, (r * a.sin()) as f32, 0.0)
        })
        .collect()
}

/// A scene of one IndexedFaceSet polygon over `p`, its texture coordinates
/// numbered backwards (`texCoordIndex` corner k -> n - 1 - k).
fn one_polygon_scene(p: &[Vec3]) -> String {
    let n = p.len();
    let pts: Vec<String> = p
        .iter()
        .map(|v| format!("{} {} {}", v.x, v.y, v.z))
        .collect();
    let tex: Vec<String> = (0..n)
        .rev()
        .map(|k| format!("{} {}", p[k].x, p[k].y))
        .collect();
    let idx: Vec<String> = (0..n).map(|k| k.to_string()).collect();
    let tidx: Vec<String> = (0..n).map(|k| (n - 1 - k).to_string()).collect();
    format!(
        "#VRML V2.0 utf8\nDEF Big Shape {{ geometry IndexedFaceSet {{\n coord Coordinate {{ point [ {} ] }}\n coordIndex [ {} -1 ]\n texCoord TextureCoordinate {{ point [ {} ] }}\n texCoordIndex [ {} -1 ] }} }}\n",
        pts.join(", "),
        idx.join(" "),
        tex.join(", "),
        tidx.join(" ")
    )
}

#[test]
fn concave_outlines_are_cut_inside() {
    let m = vrml::import(&fixture("concave.wrl"), "concave.wrl").unwrap();
    let names: Vec<&str> = m.meshes.iter().map(|x| x.name.as_str()).collect();
    assert_eq!(
        names,
        ["Ell", "Star", "Comb", "Eight", "Runs", "Flat", "Mirrored"]
    );
    for mesh in &m.meshes[..3] {
        let tris: Vec<[usize; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| i as usize))
            .collect();
        assert_tiles(&mesh.positions, &tris, 1e-6);
    }
    assert!((shoelace(&m.meshes[0].positions) - 3.0).abs() < 1e-6);
    assert!((shoelace(&m.meshes[2].positions) - 23.0).abs() < 1e-6);
    // The star: 10 corners, 8 triangles; the comb's `convex TRUE` is not believed.
    assert_eq!(m.meshes[1].triangles.len(), 8);
    assert_eq!(m.meshes[2].triangles.len(), 14);
    // Ell, Star, Comb, Eight (its right turn into the second piece) and the
    // mirrored comb are concave; Runs only goes straight at its extra points.
    assert!(
        m.metadata["vrml.concave_polygons"].starts_with("5 polygons"),
        "{}",
        m.metadata["vrml.concave_polygons"]
    );
}

#[test]
fn corner_visited_twice_covers_both_pieces() {
    let m = vrml::import(&fixture("concave.wrl"), "concave.wrl").unwrap();
    let eight = &m.meshes[3];
    let area: f64 = eight
        .triangles
        .iter()
        .map(|t| tri_area_z(&eight.positions, t.map(|i| i as usize)))
        .sum();
    assert!((area - 2.0).abs() < 1e-6, "{area}");
    for t in &eight.triangles {
        assert!(tri_area_z(&eight.positions, t.map(|i| i as usize)) > 0.0);
    }
    // Coordinate 1 is in triangles of both pieces.
    let right = eight
        .triangles
        .iter()
        .filter(|t| t.contains(&1) && t.contains(&2))
        .count();
    let left = eight
        .triangles
        .iter()
        .filter(|t| t.contains(&1) && t.contains(&0))
        .count();
    assert!(right > 0 && left > 0, "{:?}", eight.triangles);
    assert!(!m.metadata.contains_key("vrml.self_crossing_polygons"));
}

#[test]
fn straight_runs_and_repeated_points() {
    let m = vrml::import(&fixture("concave.wrl"), "concave.wrl").unwrap();
    let runs = &m.meshes[4];
    // Eight distinct points on the outline of a 3 x 3 square: six triangles,
    // none flat, coordinate 8 (at the place of 1) not used.
    assert_eq!(runs.triangles.len(), 6);
    let area: f64 = runs
        .triangles
        .iter()
        .map(|t| tri_area_z(&runs.positions, t.map(|i| i as usize)))
        .sum();
    assert!((area - 9.0).abs() < 1e-6, "{area}");
    assert!(
        runs.triangles
            .iter()
            .all(|t| tri_area_z(&runs.positions, t.map(|i| i as usize)) > 0.0)
    );
    assert!(runs.triangles.iter().all(|t| !t.contains(&8)));
}

#[test]
fn flat_polygon_is_dropped_and_counted() {
    let m = vrml::import(&fixture("concave.wrl"), "concave.wrl").unwrap();
    assert_eq!(m.meshes[5].triangles, [[4, 5, 6]]);
    assert!(
        m.metadata["vrml.dropped_polygons"].starts_with("1 polygons"),
        "{}",
        m.metadata["vrml.dropped_polygons"]
    );
    // A file of only flat polygons has nothing to import.
    let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 1 1, 2 2 2, 3 3 3] } coordIndex [0 1 2 3 -1 3 2 1 0 1] } }\n";
    let e = vrml::import(text.as_bytes(), "flat.wrl").unwrap_err();
    assert!(
        matches!(e.kind, fat::import::ImportErrorKind::Unsupported(_)),
        "{e}"
    );
}

#[test]
fn mirrored_clockwise_comb_faces_its_front() {
    let m = vrml::import(&fixture("concave.wrl"), "concave.wrl").unwrap();
    let comb = &m.meshes[2];
    let mirrored = &m.meshes[6];
    assert_eq!(comb.positions.len(), mirrored.positions.len());
    assert_eq!(mirrored.triangles.len(), 14);
    // ccw FALSE: the front is -z in the file; the mirror in x keeps it, the
    // rotation about x turns it.
    let front = (Quat::from_axis_angle(Vec3::X, 1.0) * Vec3::NEG_Z).as_dvec3();
    let mut area = 0.0;
    for t in &mirrored.triangles {
        let [a, b, c] = t.map(|i| mirrored.positions[i as usize].as_dvec3());
        let n = (b - a).cross(c - a) / 2.0;
        assert!(n.dot(front) > 0.0, "{t:?} faces away from the front");
        area += n.length();
    }
    assert!((area - 23.0).abs() < 1e-4, "{area}");
    // In the file's own coordinates the triangles are wound as written
    // (counter-clockwise about +z): the mirror and `ccw FALSE` cancel out.
    let local = &comb.positions;
    assert!(
        mirrored
            .triangles
            .iter()
            .all(|t| tri_area_z(local, t.map(|i| i as usize)) > 0.0)
    );
}

/// A 5,200-corner comb through the importer, texture index following.
#[test]
fn huge_concave_polygon_imports_inside_its_outline() {
    let p = comb(1300);
    let n = p.len();
    let text = one_polygon_scene(&p);
    let t0 = Instant::now();
    let m = vrml::import(text.as_bytes(), "comb.wrl").unwrap();
    let took = t0.elapsed();
    let mesh = &m.meshes[0];
    assert_eq!(mesh.positions.len(), n);
    let tris: Vec<[usize; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| i as usize))
        .collect();
    assert_tiles(&mesh.positions, &tris, 1e-4);
    let want = (2.0 * 1300.0 - 1.0) + 4.0 * 1300.0;
    assert!((shoelace(&mesh.positions) - want).abs() < 1e-6 * want);
    // texCoordIndex numbers the corners backwards: the texture triangles are
    // the same triangles through that numbering.
    assert_eq!(mesh.tex_triangles.len(), mesh.triangles.len());
    for (t, tt) in mesh.triangles.iter().zip(&mesh.tex_triangles) {
        assert_eq!(*tt, t.map(|i| (n - 1) as u32 - i));
    }
    eprintln!("huge_concave_polygon_imports_inside_its_outline: {n} corners imported in {took:?}");
}

/// 10,000+ corners of a few shapes, timed (printed; no time is asserted).
#[test]
fn ten_thousand_corners_are_triangulated_quickly() {
    for (name, p) in [
        ("comb", comb(2500)),
        ("star", star(5000)),
        ("spiral", spiral(5000, 6.0)),
    ] {
        let t0 = Instant::now();
        let tris = triangulate_polygon(&p).unwrap();
        let took = t0.elapsed();
        eprintln!(
            "ten_thousand_corners_are_triangulated_quickly: {name} of {} corners: {} triangles in {took:?}",
            p.len(),
            tris.len()
        );
        // The area exactly (the centroid test over every triangle is quadratic:
        // the 5,200-corner import above does it).
        assert_eq!(tris.len(), p.len() - 2, "{name}");
        let want = shoelace(&p);
        let got: f64 = tris.iter().map(|t| tri_area_z(&p, *t)).sum();
        assert!((got - want).abs() <= 1e-4 * want, "{name}: {got} vs {want}");
        assert!(tris.iter().all(|t| tri_area_z(&p, *t) > 0.0), "{name}");
    }
}

#[test]
fn spiral_is_cut_inside() {
    let p = spiral(300, 3.0);
    let tris = triangulate_polygon(&p).unwrap();
    assert_tiles(&p, &tris, 1e-6);
}

/// Random star-shaped polygon: increasing angles, random radii (each step
/// less than half a turn, so the origin sees every edge).
fn star_shaped() -> impl Strategy<Value = Vec<Vec3>> {
    proptest::collection::vec((0.3f64..1.0, 0.1f64..10.0), 5..80).prop_map(|steps| {
        let total: f64 = steps.iter().map(|s| s.0).sum();
        let mut a = 0.0;
        steps
            .iter()
            .map(|&(d, r)| {
                a += d / total * std::f64::consts::TAU;
                Vec3::new((r * a.cos()) as f32, (r * a.sin()) as f32, 0.0)
            })
            .collect()
    })
}

/// Random x-monotone polygon: a lower and an upper chain of random heights
/// over the same increasing x (many reflex corners).
fn monotone() -> impl Strategy<Value = Vec<Vec3>> {
    proptest::collection::vec((1u8..20, -10.0f32..-0.5, 0.5f32..10.0), 2..60).prop_map(|cols| {
        let mut x = 0.0;
        let xs: Vec<f32> = cols
            .iter()
            .map(|c| {
                x += f32::from(c.0);
                x
            })
            .collect();
        let mut p: Vec<Vec3> = xs
            .iter()
            .zip(&cols)
            .map(|(&x, c)| Vec3::new(x, c.1, 0.0))
            .collect();
        p.extend(
            xs.iter()
                .zip(&cols)
                .rev()
                .map(|(&x, c)| Vec3::new(x, c.2, 0.0)),
        );
        p
    })
}

fn simple_polygon() -> impl Strategy<Value = Vec<Vec3>> {
    prop_oneof![star_shaped(), monotone()]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Random simple polygons are tiled: n - 2 triangles inside, wound like
    /// the polygon, their areas adding up to its area.
    #[test]
    fn random_simple_polygons_are_tiled(p in simple_polygon()) {
        let tris = triangulate_polygon(&p).unwrap();
        let want = shoelace(&p);
        let got: f64 = tris.iter().map(|t| tri_area_z(&p, *t)).sum();
        prop_assert!((got - want).abs() <= 1e-6 * want.abs(), "{} vs {}", got, want);
        prop_assert_eq!(tris.len(), p.len() - 2);
        for t in &tris {
            prop_assert!(tri_area_z(&p, *t) >= 0.0);
            prop_assert!(inside(&p, centroid(&p, *t)), "{:?} outside", t);
        }
    }

    /// The same polygons turned into any plane and moved: the same area.
    #[test]
    fn random_polygons_in_any_plane(p in simple_polygon(), axis in (-1.0f32..1.0, -1.0f32..1.0, 0.1f32..1.0), angle in 0.0f32..6.0, shift in -100.0f32..100.0) {
        let q = Quat::from_axis_angle(Vec3::from(axis).normalize(), angle);
        let moved: Vec<Vec3> = p.iter().map(|v| q * *v + Vec3::splat(shift)).collect();
        let tris = triangulate_polygon(&moved).unwrap();
        prop_assert_eq!(tris.len(), p.len() - 2);
        // The triangles as corners of the flat original.
        let want = shoelace(&p);
        let got: f64 = tris.iter().map(|t| tri_area_z(&p, *t)).sum();
        prop_assert!((got - want).abs() <= 1e-4 * want.abs(), "{} vs {}", got, want);
    }

    /// Anything (crossings, repeats, points on a small grid, off the plane,
    /// spread over all of f32) gives corner numbers in range and no panic.
    #[test]
    fn any_polygon_gives_valid_corners(p in any_polygon()) {
        let t = triangulate(&p).unwrap();
        prop_assert!(t.triangles.iter().flatten().all(|&k| k < p.len()));
        prop_assert!(t.triangles.iter().all(|&[a, b, c]| a != b && b != c && a != c));
    }
}

fn any_polygon() -> impl Strategy<Value = Vec<Vec3>> {
    let grid = proptest::collection::vec((-3i8..4, -3i8..4, 0i8..2), 0..40).prop_map(|p| {
        p.iter()
            .map(|&(x, y, z)| Vec3::new(x.into(), y.into(), f32::from(z) * 0.1))
            .collect()
    });
    let free = proptest::collection::vec(crate::strategies::vec3(), 0..120);
    prop_oneof![grid, free]
}

/// The corpus files whose IndexedFaceSets have polygons of five or more
/// corners: each mesh's triangles add up to the area of its polygons, each
/// measured by Newell's formula on the importer's world positions (polygons
/// of more than three corners that are not planar are left out: their
/// triangles' area is larger than Newell's). Meshes are matched to the
/// IndexedFaceSets written outside PROTOs, in file order, in files where
/// their numbers agree and no Shape is USE'd.
#[test]
fn corpus_polygons_keep_their_area() {
    let Some(dir) = crate::corpus::dir("corpus_polygons_keep_their_area") else {
        return;
    };
    let mut files = Vec::new();
    super::walk(&dir.join("vrml"), &mut files);
    let (mut checked_files, mut polygons, mut big, mut largest) = (0, 0usize, 0usize, 0usize);
    let mut concave = 0usize;
    let mut worst: f64 = 0.0;
    let t0 = Instant::now();
    for f in files {
        let bytes = std::fs::read(&f).unwrap();
        if !bytes.windows(14).any(|w| w == b"IndexedFaceSet") || bytes.len() > 4 << 20 {
            continue;
        }
        let name = f.display().to_string();
        let m = match vrml::import(&bytes, &name) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("corpus_polygons_keep_their_area: {name}: {e}");
                continue;
            }
        };
        let doc = vrml::parse(&bytes, &name).unwrap();
        let sets: Vec<Vec<Vec<usize>>> = doc
            .nodes()
            .filter(|n| n.type_name() == "IndexedFaceSet" && n.in_proto().is_none())
            .map(|n| match n.field("coordIndex") {
                Some(vrml_parser::FieldValue::MFInt32(ix)) => ix
                    .split(|&i| i < 0)
                    .filter(|p| !p.is_empty())
                    .map(|p| p.iter().map(|&i| i as usize).collect())
                    .collect(),
                _ => Vec::new(),
            })
            .collect();
        let max_corners = sets.iter().flatten().map(Vec::len).max().unwrap_or(0);
        if max_corners < 5 || sets.len() != m.meshes.len() {
            continue;
        }
        let mut compared = false;
        for (mesh, set) in m.meshes.iter().zip(&sets) {
            // Not this mesh's IndexedFaceSet (a USE'd Shape, a Switch's other
            // choice, a PROTO instance shifted the order).
            let used: std::collections::HashSet<usize> = set.iter().flatten().copied().collect();
            if used.iter().any(|&i| i >= mesh.positions.len())
                || !mesh
                    .triangles
                    .iter()
                    .flatten()
                    .all(|&i| used.contains(&(i as usize)))
            {
                continue;
            }
            let mut want = 0.0;
            let mut planar = true;
            for poly in set {
                let p: Vec<DVec3> = poly.iter().map(|&i| mesh.positions[i].as_dvec3()).collect();
                let a = newell(&p);
                let size = p.iter().map(|x| (*x - p[0]).length()).fold(0.0, f64::max);
                if p.len() > 3 && a.length() > 0.0 {
                    let w = a.normalize();
                    planar &= p.iter().all(|x| (*x - p[0]).dot(w).abs() <= 1e-4 * size);
                }
                want += if p.len() == 3 {
                    (p[1] - p[0]).cross(p[2] - p[0]).length() / 2.0
                } else {
                    a.length()
                };
                largest = largest.max(p.len());
                big += usize::from(p.len() >= 5);
                polygons += 1;
            }
            if !planar {
                continue;
            }
            let got: f64 = mesh
                .triangles
                .iter()
                .map(|t| tri_area(&mesh.positions, *t))
                .sum();
            let err = (got - want).abs() / want.max(1e-12);
            worst = worst.max(err);
            assert!(
                err < 1e-4,
                "{name} {}: triangles {got}, polygons {want}",
                mesh.name
            );
            compared = true;
        }
        if compared {
            // "<n> polygons were concave ...", as the importer counts them.
            concave += m
                .metadata
                .get("vrml.concave_polygons")
                .and_then(|s| s.split(' ').next()?.parse::<usize>().ok())
                .unwrap_or(0);
            eprintln!("corpus_polygons_keep_their_area: {name}: largest polygon {max_corners}");
            checked_files += 1;
        } else {
            eprintln!("corpus_polygons_keep_their_area: {name}: not compared");
        }
    }
    eprintln!(
        "corpus_polygons_keep_their_area: {checked_files} files, {polygons} polygons ({big} of 5+ corners, {concave} concave, the largest {largest}), worst relative area difference {worst:.2e}, {:?}",
        t0.elapsed()
    );
    assert!(checked_files >= 3, "checked {checked_files} files");
    assert!(big >= 4, "{big} polygons of five or more corners");
    assert!(concave >= 1, "{concave} concave polygons");
}
