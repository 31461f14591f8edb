//! vrml-gltf: the project's fixtures and the shared corpus, each GLB checked
//! by the Khronos glTF-Validator, and against three.js's VRMLLoader where it
//! reads the file.

use std::path::Path;

use facekit_test_support as support;
use glam::{Mat4, Vec3};
use serde_json::Value;
use vrml_gltf::{Budgets, ExportError, ExportOptions, NoTextures, export_glb, export_glb_owned};

mod common;
use common::*;

mod fixtures {
    use super::*;

    #[test]
    fn the_fixtures_convert_and_are_valid_gltf() {
        let dir = out_dir("fixtures");
        let mut pairs = Vec::new();
        for name in ["primitives.wrl", "faces.wrl", "scene.wrl"] {
            let done = export_file(&data(name)).unwrap();
            let glb = dir.join(name.replace(".wrl", ".glb"));
            std::fs::write(&glb, &done.bytes).unwrap();
            pairs.push((glb, Some(data(name))));
        }
        let Some(reports) = check("the_fixtures_convert_and_are_valid_gltf", &pairs) else {
            return;
        };
        for r in &reports {
            assert_eq!(r["errors"], 0, "{r}");
            assert_eq!(r["warnings"], 0, "{r}");
        }
        // primitives.wrl: three.js draws the same triangles in the same box.
        let three = &reports[0]["three"];
        let done = export_file(&data("primitives.wrl")).unwrap();
        // three.js ignores Cylinder.top FALSE and draws that cap's 16 triangles.
        assert_eq!(
            three["triangles"],
            done.summary.placed_triangles as u64 + 16,
            "{three}"
        );
        let (lo, hi) = done.summary.bounds.unwrap();
        let near = |a: &Value, b: f32| (a.as_f64().unwrap() - f64::from(b)).abs() < 1e-3;
        // three.js ignores scaleOrientation: its Cone is scaled along Y, VRML's
        // along an axis turned 0.7 rad in XY, so only the X minimum and the Z
        // range (which the Cone does not reach or shares) must agree.
        assert!(near(&three["bounds"][0][0], lo[0]), "{three} {lo:?}");
        assert!(
            near(&three["bounds"][0][2], lo[2]) && near(&three["bounds"][1][2], hi[2]),
            "{three} {hi:?}"
        );
        assert!(
            three["bounds"][1][0].as_f64().unwrap() < f64::from(hi[0]) - 0.5,
            "{three} {hi:?}"
        );
    }

    #[test]
    fn primitives_keep_their_appearance_and_viewpoint() {
        let done = export_file(&data("primitives.wrl")).unwrap();
        let s = &done.summary;
        assert_eq!(
            (s.meshes, s.placed_meshes, s.cameras, s.lights),
            (4, 4, 1, 1)
        );
        assert_eq!(s.placed_triangles, 12 + 480 + (32 + 16) + (16 + 16));
        let json = glb_json(&done.bytes);
        assert_eq!(json["scenes"][0]["name"], "primitives");
        let used: Vec<&str> = json["extensionsUsed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        for e in [
            "KHR_texture_transform",
            "KHR_materials_specular",
            "KHR_materials_unlit",
            "KHR_lights_punctual",
        ] {
            assert!(used.contains(&e), "{e} in {used:?}");
        }
        // The transparent sphere blends; the PixelTexture is a PNG, clamped in S.
        assert!(
            json["materials"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| m["alphaMode"] == "BLEND")
        );
        assert_eq!(json["images"][0]["mimeType"], "image/png");
        assert_eq!(json["samplers"][0]["wrapS"], 33071);
        assert_eq!(json["samplers"][0]["wrapT"], 10497);
        // The Transform with a center is a node with its pivot child; the one
        // with a scaleOrientation, three nodes.
        let names: Vec<&Value> = json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|n| n["name"] == "BOX")
            .collect();
        assert_eq!(names.len(), 1);
        // Viewpoint, light, 2 plain Transforms with their Shapes, the one with
        // a center (2 nodes + Shape), the one with a scaleOrientation (3 + Shape).
        assert_eq!(
            json["nodes"].as_array().unwrap().len(),
            1 + 1 + 2 * 2 + 3 + 4
        );
    }

    #[test]
    fn faces_lines_points_and_text() {
        let done = export_file(&data("faces.wrl")).unwrap();
        let s = &done.summary;
        // The concave hexagon: 4 triangles, the quad 2, the out-of-range face left out.
        assert!(
            done.warnings.iter().any(|w| w.contains("1 faces left out")),
            "{:?}",
            done.warnings
        );
        assert!(
            done.warnings.iter().any(|w| w.contains("Text is left out")),
            "{:?}",
            done.warnings
        );
        assert_eq!((s.placed_lines, s.placed_points), (2, 2));
        let json = glb_json(&done.bytes);
        let modes: Vec<u64> = json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["primitives"][0]["mode"].as_u64().unwrap())
            .collect();
        assert_eq!(modes, [4, 4, 4, 4, 1, 0]);
        // solid FALSE: double-sided; per-face colours: COLOR_0 under a white base.
        let m0 = &json["materials"][json["meshes"][0]["primitives"][0]["material"]
            .as_u64()
            .unwrap() as usize];
        assert_eq!(m0["doubleSided"], true);
        assert_eq!(
            m0["pbrMetallicRoughness"]["baseColorFactor"],
            serde_json::json!([1.0, 1.0, 1.0, 1.0])
        );
        assert!(json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"].is_u64());
        // A one-channel PixelTexture modulates the diffuse colour (0.8).
        let m1 = &json["materials"][json["meshes"][1]["primitives"][0]["material"]
            .as_u64()
            .unwrap() as usize];
        assert!(
            (m1["pbrMetallicRoughness"]["baseColorFactor"][0]
                .as_f64()
                .unwrap()
                - 0.8)
                .abs()
                < 1e-6
        );
        // IFS 4 + 2, IFS 2 * 2, grid 3 * 2 * 2, extrusion 3 segments * 4 sides * 2 + 2 caps * 2.
        assert_eq!(s.placed_triangles, 4 + 2 + 2 * 2 + 12 + 3 * 4 * 2 + 2 * 2);
    }

    #[test]
    fn shared_shapes_switch_lod_and_animations() {
        let done = export_file(&data("scene.wrl")).unwrap();
        let s = &done.summary;
        let json = glb_json(&done.bytes);
        // The Box Shape used three times: one mesh, three nodes.
        let shared: Vec<usize> = json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|n| n["name"] == "SHARED")
            .map(|n| n["mesh"].as_u64().unwrap() as usize)
            .collect();
        assert_eq!(shared.len(), 3);
        assert!(shared.iter().all(|&m| m == shared[0]));
        // Switch shows its second choice (a Cone: 32 triangles), LOD its first level (a Box).
        // Boxes: 3 shared + LOD + Billboard + MOVER = 6; Cone 32; Pillar cylinder 64; cloth 2.
        assert_eq!(s.placed_triangles, 6 * 12 + 32 + 64 + 2);
        assert_eq!((s.cameras, s.lights), (1, 2));
        assert_eq!(s.animations, 2);
        assert_eq!(s.morph_targets, 3);
        let anims = json["animations"].as_array().unwrap();
        let clock = anims.iter().find(|a| a["name"] == "CLOCK").unwrap();
        assert_eq!(clock["extras"]["loop"], true);
        assert_eq!(clock["channels"].as_array().unwrap().len(), 2);
        assert!(
            done.warnings
                .iter()
                .any(|w| w.contains("a second interpolator drives")),
            "{:?}",
            done.warnings
        );
        let wave = anims.iter().find(|a| a["name"] == "WAVE").unwrap();
        assert_eq!(wave["channels"][0]["target"]["path"], "weights");
        assert!(
            done.warnings
                .iter()
                .any(|w| w.contains("ScalarInterpolator S")),
            "{:?}",
            done.warnings
        );
        // The PROTO instance is expanded and named after its PROTO.
        assert!(
            json["nodes"]
                .as_array()
                .unwrap()
                .iter()
                .any(|n| n["extras"]["proto"] == "Pillar")
        );
        // The morph targets hold key 1's displacement of point 2.
        let names = &json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["extras"]["targetNames"].is_array())
            .unwrap()["extras"]["targetNames"];
        assert_eq!(names[1], "MORPH@1");
    }

    /// Issue 15's rule "expansion bounded by a budget checked as it grows,
    /// within a few hundred MB": a 1.3 KB USE doubling chain (2^19 Shapes)
    /// meets the default node budget, which once let it make 2^22 nodes.
    #[test]
    fn the_default_node_budget_stops_a_use_doubling_chain() {
        let mut text = String::from(
            "#VRML V2.0 utf8\nDEF L0 Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }\n",
        );
        for i in 1..=19 {
            text += &format!(
                "DEF L{i} Group {{ children [ USE L{} USE L{} ] }}\n",
                i - 1,
                i - 1
            );
        }
        let scene = vrml_parser::parse(&text, "chain.wrl")
            .unwrap()
            .scene()
            .unwrap();
        let err = export_glb(&scene, &ExportOptions::default(), &mut NoTextures).unwrap_err();
        assert!(
            matches!(
                err,
                ExportError::Budget {
                    what: "glTF nodes",
                    limit: 262_144,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn budgets_stop_hostile_scenes_as_they_grow() {
        // A USE doubling chain: 2^20 Shapes from a few lines.
        let mut text =
            String::from("#VRML V2.0 utf8\nDEF L0 Group { children Shape { geometry Box { } } }\n");
        for i in 1..=20 {
            text += &format!(
                "DEF L{i} Group {{ children [ USE L{} USE L{} ] }}\n",
                i - 1,
                i - 1
            );
        }
        let scene = vrml_parser::parse(&text, "chain.wrl")
            .unwrap()
            .scene()
            .unwrap();
        let options = ExportOptions {
            budgets: Budgets {
                max_nodes: 100_000,
                ..Budgets::default()
            },
            ..ExportOptions::default()
        };
        let t = std::time::Instant::now();
        let err = export_glb(&scene, &options, &mut NoTextures).unwrap_err();
        assert!(
            matches!(
                err,
                ExportError::Budget {
                    what: "glTF nodes",
                    limit: 100_000,
                    ..
                }
            ),
            "{err}"
        );
        assert!(t.elapsed().as_secs() < 30);
        // A grid too large for the vertex budget fails before it is made.
        let grid = "#VRML V2.0 utf8\nShape { geometry ElevationGrid { xDimension 100000 zDimension 100000 } }\n";
        let scene = vrml_parser::parse(grid, "grid.wrl")
            .unwrap()
            .scene()
            .unwrap();
        let err = export_glb(&scene, &ExportOptions::default(), &mut NoTextures).unwrap_err();
        assert!(err.to_string().contains("ElevationGrid"), "{err}");
        assert!(
            matches!(
                err,
                ExportError::Budget {
                    what: "vertices",
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn numbers_too_large_for_f32_never_reach_the_gltf() {
        // 1e39 reads as infinity: the IndexedFaceSet is left out, the light
        // and the Transform fall back to their defaults, the GLB validates.
        let text = "#VRML V2.0 utf8\nPointLight { location 1e39 0 0 intensity 1e39 }\n\
            Transform { translation 0 1e39 0 children [\n\
            Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1e39 0 0, 0 1 0] } coordIndex [0 1 2] } }\n\
            Shape { geometry Sphere { radius 1e39 } } ] }\n";
        let scene = vrml_parser::parse(text, "inf.wrl")
            .unwrap()
            .scene()
            .unwrap();
        let done = export_glb(&scene, &ExportOptions::default(), &mut NoTextures).unwrap();
        assert!(
            done.warnings
                .iter()
                .any(|w| w.contains("not a finite number")),
            "{:?}",
            done.warnings
        );
        assert_eq!(
            done.summary.placed_triangles, 480,
            "the Sphere at its default radius"
        );
        let json = glb_json(&done.bytes);
        assert!(
            !serde_json::to_string(&json).unwrap().contains("null"),
            "{json}"
        );
        if let Some(r) = validate_one(
            "numbers_too_large_for_f32_never_reach_the_gltf",
            "inf.glb",
            &done.bytes,
        ) {
            assert_eq!(r["errors"], 0, "{r}");
        }
    }

    #[test]
    fn textures_come_through_the_loader_only() {
        let text = "#VRML V2.0 utf8\nShape { appearance Appearance { texture ImageTexture { url [\"missing.png\" \"skin.png\"] } } geometry Box { } }\n";
        let scene = vrml_parser::parse(text, "t.wrl").unwrap().scene().unwrap();
        let mut png = Vec::new();
        image::DynamicImage::ImageRgb8(image::RgbImage::new(2, 2))
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let mut asked = Vec::new();
        let mut loader = |url: &str| {
            asked.push(url.to_string());
            if url == "skin.png" {
                Ok(png.clone())
            } else {
                Err("not there".to_string())
            }
        };
        let done = export_glb(&scene, &ExportOptions::default(), &mut loader).unwrap();
        assert_eq!(asked, ["missing.png", "skin.png"], "urls tried in order");
        assert_eq!(done.summary.images, 1);
        let none = export_glb(&scene, &ExportOptions::default(), &mut NoTextures).unwrap();
        assert_eq!(none.summary.images, 0);
        assert!(
            none.warnings
                .iter()
                .any(|w| w.contains("shows its colour only"))
        );
    }
}

mod corpus {
    use super::*;

    /// Every corpus file the parser accepts converts (to the same bytes
    /// when the exporter takes the scene, `export_glb_owned`), and every GLB
    /// passes the validator with 0 errors; where three.js's VRMLLoader reads the
    /// file and draws what facekit draws (no Switch, LOD, Billboard or
    /// Inline, which three.js leaves out), the triangle counts agree within
    /// 1 % and the bounding boxes within 1 % of the scene's size.
    #[test]
    fn corpus_scenes_convert_validate_and_match_three_js() {
        let test = "corpus_scenes_convert_validate_and_match_three_js";
        let Some(root) = support::corpus::root(test) else {
            return;
        };
        let files = support::corpus::files(
            &root.join("vrml"),
            &[".wrl", ".wrl.gz", ".x3dv", ".WRL", ".x3d"],
        );
        let dir = out_dir("corpus");
        let (mut parsed, mut converted, mut failed) = (0, 0, Vec::new());
        let mut pairs = Vec::new();
        let mut summaries = Vec::new();
        for (i, f) in files.iter().enumerate() {
            let Ok(doc) =
                fat::import::vrml::parse(&std::fs::read(f).unwrap(), &f.display().to_string())
            else {
                continue;
            };
            let Ok(scene) = doc.scene() else { continue };
            parsed += 1;
            let owned = export_glb_owned(scene.clone(), &ExportOptions::default(), &mut NoTextures);
            match export_glb(&scene, &ExportOptions::default(), &mut NoTextures) {
                Ok(done) => {
                    // Taking the scene (the meshes made in its arrays) changes nothing.
                    match owned {
                        Ok(o) if o.bytes == done.bytes => {}
                        _ => failed.push(format!("{}: export_glb_owned differs", f.display())),
                    }
                    converted += 1;
                    let glb = dir.join(format!("{i}.glb"));
                    std::fs::write(&glb, &done.bytes).unwrap();
                    let text = String::from_utf8_lossy(&std::fs::read(f).unwrap()).to_string();
                    let comparable = f.extension().is_some_and(|e| e == "wrl")
                        && text.starts_with("#VRML V2.0")
                        // three.js leaves out Switch, LOD, Billboard, Inline and
                        // Text, draws Cylinder/Cone caps and sides that are
                        // switched off, and lays ElevationGrids out transposed
                        // (x from the row index): such files are not compared.
                        && !["Switch", "LOD", "Billboard", "Inline", "PROTO", "Text", "ElevationGrid", "top FALSE", "bottom FALSE", "side FALSE"]
                            .iter()
                            .any(|n| text.contains(n));
                    pairs.push((glb, comparable.then(|| f.clone())));
                    summaries.push((f.clone(), done.summary));
                }
                Err(e) => failed.push(format!("{}: {e}", f.display())),
            }
        }
        support::note(&format!(
            "{test}: {} files, {parsed} parsed, {converted} converted ({:.1} % of all, {:.1} % of parsed)",
            files.len(),
            100.0 * converted as f64 / files.len() as f64,
            100.0 * converted as f64 / parsed.max(1) as f64
        ));
        assert!(files.len() >= 600, "only {} corpus VRML files", files.len());
        assert!(failed.is_empty(), "parsed but not converted: {failed:#?}");
        assert!(converted >= 500, "only {converted} converted");
        let Some(reports) = check(test, &pairs) else {
            return;
        };
        let invalid: Vec<&Value> = reports.iter().filter(|r| r["errors"] != 0).collect();
        assert!(
            invalid.is_empty(),
            "{} GLBs with validator errors: {invalid:#?}",
            invalid.len()
        );
        let (mut compared, mut agree) = (0, 0);
        let mut disagree = Vec::new();
        for (r, (file, s)) in reports.iter().zip(&summaries) {
            let Some(three) = r.get("three").filter(|t| t["triangles"].is_u64()) else {
                continue;
            };
            compared += 1;
            let t3 = three["triangles"].as_u64().unwrap() as f64;
            let ours = s.placed_triangles as f64;
            let tris_ok = (t3 - ours).abs() <= 0.01 * t3.max(ours);
            let box_ok = match (s.bounds, three["bounds"].as_array()) {
                (Some((lo, hi)), Some(b)) => {
                    let size = (0..3)
                        .map(|k| hi[k] - lo[k])
                        .fold(0.0f32, f32::max)
                        .max(1e-6);
                    (0..3).all(|k| {
                        (b[0][k].as_f64().unwrap_or(f64::NAN) - f64::from(lo[k])).abs()
                            <= 0.01 * f64::from(size)
                            && (b[1][k].as_f64().unwrap_or(f64::NAN) - f64::from(hi[k])).abs()
                                <= 0.01 * f64::from(size)
                    })
                }
                (None, None) => true,
                _ => false,
            };
            if tris_ok && box_ok {
                agree += 1;
            } else {
                disagree.push(format!(
                    "{}: ours {} {:?}, three.js {three}",
                    file.display(),
                    s.placed_triangles,
                    s.bounds
                ));
            }
        }
        support::note(&format!(
            "{test}: three.js comparison: {agree} of {compared} agree"
        ));
        for d in &disagree {
            support::note(&format!("  differs: {d}"));
        }
        assert!(
            compared >= 50,
            "only {compared} files compared with three.js"
        );
        assert!(
            agree * 100 >= compared * 90,
            "{agree} of {compared} agree with three.js: {disagree:#?}"
        );
    }
}

mod x3d_xml {
    use super::*;

    /// The X3D XML encoding converts like the classic one: the same scene
    /// (`world.x3dv` is `world.x3d` in the classic encoding) gives the same
    /// GLB, which the validator passes.
    #[test]
    fn xml_and_classic_encodings_convert_alike() {
        let xml = export_file(&data("world.x3d")).unwrap();
        let classic = export_file(&data("world.x3dv")).unwrap();
        assert_eq!(xml.bytes, classic.bytes);
        let s = &xml.summary;
        // Box + IndexedFaceSet under Mover, the Box again (USE: one mesh
        // placed twice), the Switch's Cylinder, two Ball instances' Spheres;
        // one camera, one animation.
        assert_eq!(
            (s.meshes, s.placed_meshes, s.cameras, s.animations),
            (5, 6, 1, 1),
            "{s:?}"
        );
        if let Some(r) = validate_one("x3d_xml", "world.glb", &xml.bytes) {
            assert_eq!(r["errors"], 0, "{r}");
        }
    }
}

mod hanim {
    use super::*;

    /// An X3D humanoid: its joints become glTF nodes named after the
    /// joints, the segments' geometry hangs from them, and a joint's
    /// OrientationInterpolator is a rotation channel, a segment's displacer a
    /// morph target; the validator passes.
    #[test]
    fn joints_become_nodes_and_their_animation_channels() {
        let done = export_file(&data("humanoid.x3d")).unwrap();
        let s = &done.summary;
        assert_eq!((s.placed_meshes, s.animations), (2, 1), "{s:?}");
        let len = u32::from_le_bytes(done.bytes[12..16].try_into().unwrap()) as usize;
        let json: Value = serde_json::from_slice(&done.bytes[20..20 + len]).unwrap();
        let nodes = json["nodes"].as_array().unwrap();
        let names: Vec<&str> = nodes.iter().filter_map(|n| n["name"].as_str()).collect();
        for n in [
            "Hu",
            "hu_humanoid_root",
            "hu_skullbase",
            "pelvis",
            "skull",
            "nose_tip",
        ] {
            assert!(names.contains(&n), "{n} in {names:?}");
        }
        let skull = nodes
            .iter()
            .position(|n| n["name"] == "hu_skullbase")
            .unwrap();
        let channel = &json["animations"][0]["channels"][0]["target"];
        assert_eq!(channel["path"], "rotation");
        assert_eq!(channel["node"], skull);
        // The segment's HAnimDisplacer is a morph target named after it.
        let mesh = json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["extras"]["targetNames"].is_array())
            .expect("a mesh with targets");
        assert_eq!(
            mesh["extras"]["targetNames"],
            serde_json::json!(["raise_corner"])
        );
        assert_eq!(s.morph_targets, 1);
        // It moves the one corner by its displacement, (0, 0.5, 0).
        let target = mesh["primitives"][0]["targets"][0]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        let acc = &json["accessors"][target];
        assert_eq!(acc["max"], serde_json::json!([0.0, 0.5, 0.0]), "{acc}");
        assert_eq!(acc["min"], serde_json::json!([0.0, 0.0, 0.0]), "{acc}");
        // The joints listed in `joints` (USEs) are not placed a second time.
        assert_eq!(names.iter().filter(|n| **n == "hu_skullbase").count(), 1);
        if let Some(r) = validate_one("hanim", "humanoid.glb", &done.bytes) {
            assert_eq!(r["errors"], 0, "{r}");
        }
    }
}

mod animated_attributes {
    use super::*;

    fn close(a: &[f32], b: &[f32]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5)
    }

    /// A folding square's targets carry the NORMAL deltas of its key
    /// frames; a NormalInterpolator and a ColorInterpolator on one
    /// IndexedFaceSet share targets (NORMAL and COLOR_0, the second sampled
    /// at the first's keys); a ColorInterpolator on a Material animates its
    /// baseColorFactor through KHR_animation_pointer; the validator passes.
    #[test]
    fn normals_and_colours_animate_with_the_morphs() {
        let done = export_file(&data("animated.wrl")).unwrap();
        let json = glb_json(&done.bytes);
        let bin = glb_bin(&done.bytes);
        assert_eq!(done.summary.animations, 1, "{:?}", done.warnings);
        let meshes = json["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 2);
        // The fold: two keys, POSITION and NORMAL in each target.
        let fold = &meshes[0]["primitives"][0];
        let targets = fold["targets"].as_array().unwrap();
        assert_eq!(targets.len(), 2);
        assert!(
            targets
                .iter()
                .all(|t| t["POSITION"].is_u64() && t["NORMAL"].is_u64())
        );
        assert!(targets.iter().all(|t| t.get("COLOR_0").is_none()));
        let base = read_floats(
            &json,
            bin,
            fold["attributes"]["NORMAL"].as_u64().unwrap() as usize,
            3,
        );
        let delta = read_floats(
            &json,
            bin,
            targets[1]["NORMAL"].as_u64().unwrap() as usize,
            3,
        );
        let h = std::f32::consts::FRAC_1_SQRT_2;
        for (b, d) in base.iter().zip(&delta) {
            let n: Vec<f32> = b.iter().zip(d).map(|(b, d)| b + d).collect();
            assert!(
                close(&n, &[h, 0.0, h]),
                "key 1's normal is the tilted face's: {n:?}"
            );
        }
        // The triangle: the CoordinateInterpolator leads (2 keys), the
        // NormalInterpolator (3 keys) is sampled at them.
        let tri = &meshes[1]["primitives"][0];
        let targets = tri["targets"].as_array().unwrap();
        assert_eq!(targets.len(), 2);
        assert!(
            targets
                .iter()
                .all(|t| t["POSITION"].is_u64() && t["NORMAL"].is_u64())
        );
        let p1 = read_floats(
            &json,
            bin,
            targets[1]["POSITION"].as_u64().unwrap() as usize,
            3,
        );
        assert_eq!(p1, [vec![0.0; 3], vec![0.0; 3], vec![0.0, 1.0, 0.0]]);
        let n1 = read_floats(
            &json,
            bin,
            targets[1]["NORMAL"].as_u64().unwrap() as usize,
            3,
        );
        assert!(n1.iter().all(|d| close(d, &[1.0, 0.0, -1.0])), "{n1:?}");
        assert!(
            done.warnings
                .iter()
                .any(|w| w.contains("TURN") && w.contains("keys differ")),
            "{:?}",
            done.warnings
        );
        // The Material's pulse: a pointer channel on its baseColorFactor,
        // alpha kept at 1 - transparency.
        let anim = &json["animations"][0];
        let pointer = anim["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["target"]["path"] == "pointer")
            .expect("a KHR_animation_pointer channel");
        let material = fold["material"].as_u64().unwrap();
        assert_eq!(
            pointer["target"]["extensions"]["KHR_animation_pointer"]["pointer"],
            format!("/materials/{material}/pbrMetallicRoughness/baseColorFactor")
        );
        let sampler = &anim["samplers"][pointer["sampler"].as_u64().unwrap() as usize];
        let out = read_floats(&json, bin, sampler["output"].as_u64().unwrap() as usize, 4);
        assert_eq!(out, [vec![1.0, 0.0, 0.0, 0.75], vec![0.0, 1.0, 0.0, 0.75]]);
        assert!(
            json["extensionsUsed"]
                .as_array()
                .unwrap()
                .contains(&Value::from("KHR_animation_pointer"))
        );
        // Both morphing meshes have a weights channel.
        let weights = anim["channels"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["target"]["path"] == "weights")
            .count();
        assert_eq!(weights, 2);
        assert_valid_without_warnings("animated_attributes", "animated.glb", &done.bytes);
    }
}

mod options {
    use super::*;
    use vrml_gltf::LodLevels;

    fn scene_of(path: &Path) -> vrml_parser::Scene {
        let doc = fat::import::vrml::parse(&std::fs::read(path).unwrap(), "scene.wrl").unwrap();
        doc.scene().unwrap()
    }

    /// `LodLevels::All`: the LOD node keeps its first level as its child
    /// and lists a node per lower level in MSFT_lod, outside the scene
    /// tree; the validator passes.
    #[test]
    fn lod_all_lists_the_lower_levels_in_msft_lod() {
        let scene = scene_of(&data("scene.wrl"));
        let options = ExportOptions {
            lod: LodLevels::All,
            ..ExportOptions::default()
        };
        let done = export_glb(&scene, &options, &mut NoTextures).unwrap();
        let finest = export_glb(&scene, &ExportOptions::default(), &mut NoTextures).unwrap();
        let json = glb_json(&done.bytes);
        let nodes = json["nodes"].as_array().unwrap();
        let lod = nodes
            .iter()
            .find(|n| n["extensions"]["MSFT_lod"].is_object())
            .expect("a node with MSFT_lod");
        assert_eq!(lod["extras"]["lodRange"], serde_json::json!([10.0]));
        let ids = lod["extensions"]["MSFT_lod"]["ids"].as_array().unwrap();
        assert_eq!(ids.len(), 1);
        let alt = ids[0].as_u64().unwrap() as usize;
        // The lower level holds the second level's Sphere (radius 1).
        let shape = nodes[alt]["children"][0].as_u64().unwrap() as usize;
        let mesh = nodes[shape]["mesh"].as_u64().unwrap() as usize;
        let position = json["meshes"][mesh]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        let (lo, hi) = (
            &json["accessors"][position]["min"],
            &json["accessors"][position]["max"],
        );
        assert_eq!(lo[1], -1.0, "a unit Sphere: {lo} {hi}");
        assert_eq!(hi[1], 1.0, "a unit Sphere: {lo} {hi}");
        // Outside the scene tree: no node lists it as a child, no scene as a root.
        assert!(nodes.iter().all(|n| {
            n["children"]
                .as_array()
                .is_none_or(|c| !c.contains(&ids[0]))
        }));
        assert!(
            !json["scenes"][0]["nodes"]
                .as_array()
                .unwrap()
                .contains(&ids[0])
        );
        assert!(
            json["extensionsUsed"]
                .as_array()
                .unwrap()
                .contains(&Value::from("MSFT_lod"))
        );
        // Without the option, the Sphere is not there at all.
        assert_eq!(
            glb_json(&finest.bytes)["meshes"].as_array().unwrap().len() + 1,
            json["meshes"].as_array().unwrap().len()
        );
        assert_valid_without_warnings("lod_all", "scene.glb", &done.bytes);
    }

    /// `external_images`: each image once, as a file name the exporter made
    /// (the prefix's unsafe characters replaced), the GLB naming it by
    /// `uri` with no bufferView; the validator reads the files and passes.
    #[test]
    fn external_images_are_named_safely_and_validate() {
        let text = "#VRML V2.0 utf8\n\
            DEF A Shape { appearance Appearance { texture DEF T ImageTexture { url \"../skin.png\" } } geometry Box { } }\n\
            Transform { translation 3 0 0 children Shape { appearance Appearance { texture USE T } geometry Sphere { } } }\n\
            Transform { translation 6 0 0 children Shape { appearance Appearance { texture ImageTexture { url \"photo.jpg\" } } geometry Cone { } } }\n";
        let scene = vrml_parser::parse(text, "t.wrl").unwrap().scene().unwrap();
        let image = image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(4, 4, |x, y| {
            image::Rgb([x as u8 * 60, y as u8 * 60, 128])
        }));
        let mut png = Vec::new();
        image
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let mut jpeg = Vec::new();
        image
            .write_to(
                &mut std::io::Cursor::new(&mut jpeg),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        let mut loader = |url: &str| match url {
            "../skin.png" => Ok(png.clone()),
            "photo.jpg" => Ok(jpeg.clone()),
            _ => Err("not there".to_string()),
        };
        let options = ExportOptions {
            external_images: Some("../my world/".into()),
            ..ExportOptions::default()
        };
        let done = export_glb(&scene, &options, &mut loader).unwrap();
        let names: Vec<&str> = done.images.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(names, ["_._my_world_0.png", "_._my_world_1.jpg"]);
        assert_eq!(done.images[0].bytes, png);
        let json = glb_json(&done.bytes);
        let images = json["images"].as_array().unwrap();
        assert_eq!(images.len(), 2);
        assert_eq!(images[0]["uri"], "_._my_world_0.png");
        assert_eq!(images[1]["mimeType"], "image/jpeg");
        assert!(images.iter().all(|i| i.get("bufferView").is_none()));
        let embedded = export_glb(&scene, &ExportOptions::default(), &mut loader).unwrap();
        assert!(embedded.images.is_empty());
        assert!(done.bytes.len() + png.len() <= embedded.bytes.len());
        let dir = out_dir("external_images");
        let glb = dir.join("world.glb");
        std::fs::write(&glb, &done.bytes).unwrap();
        for i in &done.images {
            std::fs::write(dir.join(&i.name), &i.bytes).unwrap();
        }
        let Some(reports) = check("external_images", &[(glb, None)]) else {
            return;
        };
        let r = &reports[0];
        assert_eq!(
            (r["errors"].as_u64(), r["warnings"].as_u64()),
            (Some(0), Some(0)),
            "{r}"
        );
        // The validator read both files and saw the images in them.
        let resources = r["resources"].as_array().unwrap();
        assert_eq!(resources.len(), 2, "{r}");
        assert!(resources.iter().all(|x| x["image"]["width"] == 4), "{r}");
    }
}

mod text {
    use super::*;

    /// DejaVu Sans from Debian's fonts-dejavu-core (scripts/install-test-deps).
    fn dejavu(test: &str) -> Option<std::sync::Arc<[u8]>> {
        let path = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
        match std::fs::read(path) {
            Ok(b) => Some(b.into()),
            Err(e) => {
                support::skip_or_fail(
                    test,
                    &format!("{path}: {e} (run scripts/install-test-deps)"),
                    support::in_ci(),
                );
                None
            }
        }
    }

    /// Text drawn with a real font: triangles, laid out by FontStyle (size,
    /// spacing, justify MIDDLE MIDDLE: centred on the origin), textured by
    /// the standard's rule, and the validator passes.
    #[test]
    fn text_is_drawn_with_the_font_given() {
        let Some(font) = dejavu("text_is_drawn_with_the_font_given") else {
            return;
        };
        let text = "#VRML V2.0 utf8\n\
            Shape { appearance Appearance { material Material { } texture PixelTexture { image 1 1 3 0xFF0000 } }\n\
              geometry Text { string [ \"Hello\" \"VRML 97\" ] fontStyle FontStyle { size 2 spacing 1.5 justify [ \"MIDDLE\" \"MIDDLE\" ] } } }\n\
            Transform { translation 0 -5 0 children Shape { geometry Text { string \"wide\" maxExtent 1 } } }\n";
        let scene = vrml_parser::parse(text, "text.wrl")
            .unwrap()
            .scene()
            .unwrap();
        let options = ExportOptions {
            font: Some(font),
            ..ExportOptions::default()
        };
        let done = export_glb(&scene, &options, &mut NoTextures).unwrap();
        assert!(
            !done.warnings.iter().any(|w| w.contains("Text")),
            "{:?}",
            done.warnings
        );
        assert_eq!(done.summary.meshes, 2);
        assert!(done.summary.triangles > 200, "{:?}", done.summary);
        let json = glb_json(&done.bytes);
        let bounds = |mesh: usize| {
            let p = json["meshes"][mesh]["primitives"][0]["attributes"]["POSITION"]
                .as_u64()
                .unwrap() as usize;
            let a = &json["accessors"][p];
            let v = |k: &str, i: usize| a[k][i].as_f64().unwrap();
            (
                [v("min", 0), v("min", 1), v("min", 2)],
                [v("max", 0), v("max", 1), v("max", 2)],
            )
        };
        let (lo, hi) = bounds(0);
        // Centred: in x by the lines' advance widths (side bearings in, so
        // the ink is off by less than a bearing); in y by the line boxes
        // (ascent to descent, 2 high at size 2): the block is 3 + 2 high,
        // so the second line's baseline is at -2.5, where "VRML 97" (no
        // descenders) stands. Flat at z = 0.
        assert!((lo[0] + hi[0]).abs() < 0.2, "{lo:?} {hi:?}");
        assert!((lo[1] + 2.5).abs() < 0.05, "{lo:?} {hi:?}");
        assert!(hi[1] > 1.5 && hi[1] < 2.1, "{lo:?} {hi:?}");
        assert_eq!((lo[2], hi[2]), (0.0, 0.0));
        // "VRML 97" at size 2 is wider than 6.
        assert!(hi[0] - lo[0] > 6.0, "{lo:?} {hi:?}");
        assert!(json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"].is_u64());
        // maxExtent 1 squeezes "wide" (about 2.3 wide at size 1) to 1.
        let (lo, hi) = bounds(1);
        assert!(
            hi[0] - lo[0] <= 1.0 + 1e-4 && hi[0] - lo[0] > 0.9,
            "{lo:?} {hi:?}"
        );
        assert_valid_without_warnings("text", "text.glb", &done.bytes);
    }
}

mod skinning {
    use super::*;

    /// A humanoid with skinned coordinates becomes a glTF skin: the
    /// humanoid and its joints as joints, JOINTS_0/WEIGHTS_0 from the
    /// joints' skinCoordIndex/skinCoordWeight (each vertex's weights sum to
    /// 1), inverse bind matrices that put the bind pose where the humanoid
    /// places it, the skinned node at the scene root; the validator passes.
    #[test]
    fn humanoid_skin_becomes_a_gltf_skin() {
        let done = export_file(&data("skinned.x3d")).unwrap();
        let json = glb_json(&done.bytes);
        let bin = glb_bin(&done.bytes);
        let skins = json["skins"].as_array().expect("a skin");
        assert_eq!(skins.len(), 1);
        let skin = &skins[0];
        let joints: Vec<usize> = skin["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(joints.len(), 3, "the humanoid, the shoulder, the elbow");
        let nodes = json["nodes"].as_array().unwrap();
        let skinned = nodes
            .iter()
            .position(|n| n["skin"] == 0)
            .expect("a node with the skin");
        assert!(
            json["scenes"][0]["nodes"]
                .as_array()
                .unwrap()
                .contains(&Value::from(skinned)),
            "the skinned node is a root"
        );
        let prim =
            &json["meshes"][nodes[skinned]["mesh"].as_u64().unwrap() as usize]["primitives"][0];
        let positions = read_floats(
            &json,
            bin,
            prim["attributes"]["POSITION"].as_u64().unwrap() as usize,
            3,
        );
        let weights = read_floats(
            &json,
            bin,
            prim["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize,
            4,
        );
        let acc = &json["accessors"][prim["attributes"]["JOINTS_0"].as_u64().unwrap() as usize];
        assert_eq!(acc["componentType"], 5123);
        let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let off = view["byteOffset"].as_u64().unwrap() as usize;
        let slots: Vec<u16> = bin[off..off + 8 * positions.len()]
            .chunks(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        for (v, p) in positions.iter().enumerate() {
            let w = &weights[v];
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6, "{w:?}");
            let s = &slots[v * 4..v * 4 + 4];
            // Row y = 0: the shoulder (slot 1) alone; y = 1: half each; y = 2: the elbow (slot 2).
            match p[1] as i32 {
                0 => assert_eq!((s[0], w[0]), (1, 1.0)),
                1 => {
                    assert_eq!((w[0], w[1]), (0.5, 0.5));
                    assert_eq!([s[0].min(s[1]), s[0].max(s[1])], [1, 2]);
                }
                _ => assert_eq!((s[0], w[0]), (2, 1.0)),
            }
        }
        // The elbow sits at the humanoid's translation plus its own: its
        // inverse bind matrix takes it back to the humanoid's space.
        let ibm = read_floats(
            &json,
            bin,
            skin["inverseBindMatrices"].as_u64().unwrap() as usize,
            16,
        );
        assert_eq!(ibm[0], Mat4::IDENTITY.to_cols_array().to_vec());
        assert_eq!(ibm[1], Mat4::IDENTITY.to_cols_array().to_vec());
        assert_eq!(
            ibm[2],
            Mat4::from_translation(Vec3::new(0.0, 0.0, -1.0))
                .to_cols_array()
                .to_vec()
        );
        // The elbow's rotation channel drives the joint node's ancestor.
        let channel = &json["animations"][0]["channels"][0]["target"];
        assert_eq!(channel["path"], "rotation");
        let elbow = nodes.iter().position(|n| n["name"] == "arm_elbow").unwrap();
        assert_eq!(channel["node"], elbow);
        assert_valid_without_warnings("skinning", "skinned.glb", &done.bytes);
    }
}

mod hanim_protos {
    use super::*;

    /// A VRML97 H-Anim file (the Humanoid/Joint/Segment/Displacer PROTOs):
    /// its displacers are morph targets named after them (a segment's on
    /// its coord, a joint's on the skin), its joints' skinCoordIndex a glTF
    /// skin, a segment named by its `name`; the validator passes.
    #[test]
    fn vrml97_hanim_protos_convert_like_x3d_hanim() {
        let done = export_file(&data("hanim97.wrl")).unwrap();
        let json = glb_json(&done.bytes);
        let mut names: Vec<Value> = json["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|m| m["extras"]["targetNames"].as_array().cloned())
            .flatten()
            .collect();
        names.sort_by_key(|n| n.to_string());
        assert_eq!(
            names,
            [Value::from("raise_brow"), Value::from("smile")],
            "{:?}",
            done.warnings
        );
        assert_eq!(done.summary.morph_targets, 2);
        let skin = &json["skins"][0];
        assert_eq!(skin["joints"].as_array().unwrap().len(), 3, "{json}");
        let nodes = json["nodes"].as_array().unwrap();
        assert!(nodes.iter().any(|n| n["name"] == "skull"));
        assert!(
            nodes
                .iter()
                .any(|n| n["name"] == "neck" && n["extras"]["proto"] == "Joint")
        );
        assert_eq!(done.summary.animations, 1);
        assert_valid_without_warnings("hanim_protos", "hanim97.glb", &done.bytes);
    }
}

mod skinning_hostile {
    use super::*;

    /// A joint scaled to nothing has no inverse bind matrix: the skin keeps
    /// finite matrices (identity for it) and says so.
    #[test]
    fn a_joint_without_an_inverse_keeps_the_skin_finite() {
        let text = std::fs::read_to_string(data("skinned.x3d"))
            .unwrap()
            .replace("translation='0 0 1'", "translation='0 0 1' scale='0 0 0'");
        let doc = fat::import::vrml::parse(text.as_bytes(), "zero.x3d").unwrap();
        let scene = doc.scene().unwrap();
        let done = export_glb(&scene, &ExportOptions::default(), &mut NoTextures).unwrap();
        let json = glb_json(&done.bytes);
        let bin = glb_bin(&done.bytes);
        let ibm = read_floats(
            &json,
            bin,
            json["skins"][0]["inverseBindMatrices"].as_u64().unwrap() as usize,
            16,
        );
        assert!(ibm.iter().flatten().all(|v| v.is_finite()), "{ibm:?}");
        assert!(
            done.warnings.iter().any(|w| w.contains("has no inverse")),
            "{:?}",
            done.warnings
        );
    }
}
