//! The `facekit` command, run as a program: what it writes, what it prints,
//! how it fails (exit codes, messages with file:line:column, no partial
//! outputs).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn facekit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("facekit runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "facekit failed ({:?}):\n{}{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("facekit-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    dir
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// The shared corpus (`FACEKIT_CORPUS`), or `None` after saying the test
/// skipped; with `FACEKIT_CORPUS` or `CI` set a missing corpus fails the
/// test instead (`facekit-test-support`'s rule).
fn corpus(test: &str) -> Option<PathBuf> {
    facekit_test_support::corpus::root(test)
}

/// Files in `dir` whose names start with `.` (temporary files left behind).
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

mod node {
    //! The Khronos glTF-Validator and three.js GLTFLoader, through the
    //! player's Node scripts (`facekit-test-support`).
    use std::path::Path;

    use facekit_test_support::node::GltfChecks;

    /// Validates a GLB the command wrote: zero validator errors and
    /// warnings, and three.js sees the vertex and morph-target counts the
    /// validator reports. Skips (or fails under `CI`) without Node.
    pub fn check_glb(file: &Path) {
        if let Some(checks) = GltfChecks::find(&format!("check_glb {}", file.display())) {
            checks.assert_valid_glb(file);
        }
    }

    /// The morph-target count three.js loads.
    pub fn morph_targets(file: &Path) -> Option<u64> {
        let checks = GltfChecks::find(&format!("morph_targets {}", file.display()))?;
        checks.three_load(file)["morphTargets"].as_u64()
    }
}

mod demo {
    use super::*;

    #[test]
    fn writes_a_glb_frames_and_a_contact_sheet() {
        let dir = scratch("demo");
        let out = dir.join("out");
        let o = facekit(&["demo", "--out", &s(&out), "--size", "48"]);
        ok(&o);
        let text = stdout(&o);
        for what in ["demo.glb", "frames", "contact-sheet.png", "150 PNG frames"] {
            assert!(text.contains(what), "the report names {what}:\n{text}");
        }
        let frames = std::fs::read_dir(out.join("frames"))
            .expect("frames")
            .count();
        assert_eq!(frames, 150);
        let sheet = std::fs::read(out.join("contact-sheet.png")).expect("sheet");
        assert_eq!(&sheet[1..4], b"PNG");
        node::check_glb(&out.join("demo.glb"));
        assert!(
            leftovers(&out).is_empty(),
            "temporary files left: {:?}",
            leftovers(&out)
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod info {
    use super::*;

    #[test]
    fn describes_the_demo_face() {
        let o = facekit(&["info", "demo"]);
        ok(&o);
        let text = stdout(&o);
        for what in [
            "66 of 66 low-level FAPs",
            "14 of 14 visemes",
            "6 of 6 expressions",
            "FAPU",
            "LeftEye",
            "Jaw",
        ] {
            assert!(text.contains(what), "info says {what}:\n{text}");
        }
    }

    #[test]
    fn help_documents_the_exit_codes() {
        let o = facekit(&["--help"]);
        ok(&o);
        let text = stdout(&o);
        for code in [
            "0  success",
            "2  usage error",
            "3  an input file is malformed",
            "4  an input file",
        ] {
            assert!(text.contains(code), "--help lists {code}:\n{text}");
        }
    }
}

mod convert {
    use super::*;

    #[test]
    fn the_demo_face_as_glb_and_as_a_face_model_file() {
        let dir = scratch("convert");
        let glb = dir.join("demo.glb");
        ok(&facekit(&["convert", "demo", &s(&glb)]));
        node::check_glb(&glb);
        if let Some(n) = node::morph_targets(&glb) {
            // The count `info` reports for the demo face (436 since the neck follows the head).
            let info = stdout(&facekit(&["info", "demo"]));
            let intervals: u64 = info
                .lines()
                .find_map(|l| {
                    l.trim()
                        .strip_suffix(" mesh-table intervals (= GLB morph targets)")
                })
                .and_then(|n| n.parse().ok())
                .expect("info reports the intervals");
            assert_eq!(intervals, 436);
            assert_eq!(
                n, intervals,
                "one morph target per FAT interval of the demo face"
            );
        }
        // The face model file reads back with the same tables.
        let wrl = dir.join("demo.wrl.gz");
        ok(&facekit(&["convert", "demo", &s(&wrl)]));
        let o = facekit(&["info", &s(&wrl)]);
        ok(&o);
        assert!(
            stdout(&o).contains("66 of 66 low-level FAPs, 14 of 14 visemes, 6 of 6 expressions"),
            "{}",
            stdout(&o)
        );
        assert!(leftovers(&dir).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod codec {
    use super::*;

    #[test]
    fn encode_then_decode_gives_the_frames_back() {
        let dir = scratch("codec");
        let fba = dir.join("smile.fba");
        let fap = dir.join("smile.fap");
        let o = facekit(&["encode", &data("smile.fap"), &s(&fba), "--quant", "0"]);
        ok(&o);
        let text = stdout(&o);
        assert!(
            text.contains("8 frames") && text.contains("kbit/s"),
            "{text}"
        );
        assert!(
            text.contains("RMS 0.000 FAPU, max 0.000 FAPU"),
            "fap_quant 0 is lossless: {text}"
        );
        let o = facekit(&["decode", &s(&fba), &s(&fap)]);
        ok(&o);
        assert!(stdout(&o).contains("8 frames"), "{}", stdout(&o));
        let (_, original) = fap_codec::text::read_fap_file(data("smile.fap")).expect("fixture");
        let (_, back) = fap_codec::text::read_fap_file(&fap).expect("decoded file");
        assert_eq!(back.len(), original.len());
        for (a, b) in original.iter().zip(&back) {
            assert_eq!(a.mask, b.mask);
            assert_eq!(a.values, b.values);
            assert_eq!(a.time_us, b.time_us);
        }
        // The bitstream plays directly, in-process.
        let glb = dir.join("smile.glb");
        let o = facekit(&["play", "demo", "--source", &s(&fba), "--out", &s(&glb)]);
        ok(&o);
        assert!(
            stdout(&o).contains("animation of 8 samples"),
            "{}",
            stdout(&o)
        );
        // A truncated bitstream is a malformed input, and nothing is written.
        let bytes = std::fs::read(&fba).unwrap();
        let cut = dir.join("cut.fba");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let cut_out = dir.join("cut.fap");
        let o = facekit(&["decode", &s(&cut), &s(&cut_out)]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("cut.fba"), "{}", stderr(&o));
        // Issue 15: the message says so in that word.
        assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
        assert!(!cut_out.exists());
        // A coarser quantiser costs fewer bits and reports its error.
        let coarse = dir.join("coarse.fba");
        let o = facekit(&["encode", &data("smile.fap"), &s(&coarse), "--quant", "8"]);
        ok(&o);
        assert!(
            std::fs::metadata(&coarse).unwrap().len() <= std::fs::metadata(&fba).unwrap().len()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod play {
    use super::*;

    #[test]
    fn a_fap_file_on_the_demo_face_to_frames_sheet_and_glb() {
        let dir = scratch("play");
        let frames = dir.join("frames/");
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            &data("smile.fap"),
            "--out",
            &format!("{}/", s(&frames)),
            "--size",
            "32",
        ]);
        ok(&o);
        assert_eq!(std::fs::read_dir(&frames).expect("frames").count(), 8);
        let sheet = dir.join("sheet.png");
        ok(&facekit(&[
            "play",
            "demo",
            "--source",
            "demo",
            "--out",
            &s(&sheet),
            "--size",
            "32",
            "--sheet-frames",
            "4",
        ]));
        assert!(sheet.is_file());
        let glb = dir.join("smile.glb");
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            &data("smile.fap"),
            "--fps",
            "50",
            "--out",
            &s(&glb),
        ]);
        ok(&o);
        assert!(
            stdout(&o).contains("animation of 16 samples"),
            "0.32 s (8 frames at 25 fps) at 50 fps: {}",
            stdout(&o)
        );
        node::check_glb(&glb);
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The importers through the command: CANDIDE-3 and MorphFaces from the
    /// corpus to face model files that read back.
    #[test]
    fn corpus_imports_read_back() {
        let Some(corpus) = corpus("corpus_imports_read_back") else {
            return;
        };
        let dir = scratch("import");
        let mut imported = 0;
        for (kind, input) in [
            (
                "candide3",
                corpus.join("faces/candide3/candide3-v3.1.6.wfm"),
            ),
            (
                "candide3",
                corpus.join("faces/candide3/candide3-hunger720-variant.wfm"),
            ),
            ("morphfaces", corpus.join("faces/wildmagic-morphfaces")),
        ] {
            let out = dir.join(format!("{imported}.wrl.gz"));
            let o = facekit(&["import", kind, &s(&input), "--out", &s(&out)]);
            ok(&o);
            let o = facekit(&["info", &s(&out)]);
            ok(&o);
            assert!(stdout(&o).contains("FATs:"), "{}", stdout(&o));
            imported += 1;
        }
        assert!(imported >= 3, "imported {imported} corpus faces");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// CANDIDE-3 played with a real .fap file, as GLB (validated).
    #[test]
    fn corpus_candide3_with_a_corpus_fap_file() {
        let Some(corpus) = corpus("corpus_candide3_with_a_corpus_fap_file") else {
            return;
        };
        let wfm = corpus.join("faces/candide3/candide3-v3.1.6.wfm");
        let faps: Vec<PathBuf> = ["fap/xface/anger.fap", "fap/vreng/joy.fap"]
            .iter()
            .map(|f| corpus.join(f))
            .collect();
        let dir = scratch("corpus");
        let mut checked = 0;
        for fap in &faps {
            let glb = dir.join(format!(
                "{}.glb",
                fap.file_stem().unwrap().to_string_lossy()
            ));
            let o = facekit(&["play", &s(&wfm), "--source", &s(fap), "--out", &s(&glb)]);
            ok(&o);
            node::check_glb(&glb);
            checked += 1;
        }
        assert!(checked >= 2, "checked {checked} corpus streams");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod errors {
    use super::*;

    #[test]
    fn a_missing_file_exits_with_4_and_names_it() {
        let o = facekit(&["info", "/no/such/face.wrl"]);
        assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
        assert!(stderr(&o).contains("/no/such/face.wrl"), "{}", stderr(&o));
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            "/no/such/stream.fap",
            "--out",
            "x.glb",
        ]);
        assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            "no-such-plugin",
            "--out",
            "x.glb",
        ]);
        assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
        assert!(stderr(&o).contains("no-such-plugin"), "{}", stderr(&o));
    }

    #[test]
    fn a_malformed_fap_file_exits_with_3_at_its_line_and_column_and_writes_nothing() {
        let dir = scratch("bad-fap");
        let out = dir.join("out.fba");
        let o = facekit(&["encode", &data("short-line.fap"), &s(&out)]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("short-line.fap:5:8:"),
            "line:column in {}",
            stderr(&o)
        );
        assert!(!out.exists(), "no output for a failed encode");
        let glb = dir.join("out.glb");
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            &data("short-line.fap"),
            "--out",
            &s(&glb),
        ]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("short-line.fap:5:8:"), "{}", stderr(&o));
        assert!(!glb.exists());
        assert!(leftovers(&dir).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_malformed_model_file_exits_with_3_at_its_line_and_column() {
        let o = facekit(&["info", &data("bad-model.wrl")]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("bad-model.wrl:7:1:"), "{}", stderr(&o));
    }

    #[test]
    fn usage_errors_exit_with_2() {
        let o = facekit(&["play", "demo", "--source", "demo", "--out", "frames.txt"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("frames.txt"), "{}", stderr(&o));
        assert_eq!(facekit(&["no-such-command"]).status.code(), Some(2));
        assert_eq!(
            facekit(&["encode", &data("smile.fap"), "x.fba", "--quant", "40"])
                .status
                .code(),
            Some(2)
        );
        assert_eq!(
            facekit(&["render", "demo", "--fap", "99=1", "--out", "x.png"])
                .status
                .code(),
            Some(2)
        );
    }

    #[test]
    fn plugins_list_runs_without_plugins() {
        let o = facekit(&["plugins", "list"]);
        ok(&o);
        assert!(stdout(&o).contains("search path"), "{}", stdout(&o));
    }
}

mod plugins {
    use super::*;

    /// The example Rust plugin, built next to the facekit binary (where the
    /// plugin search path looks). `cargo test --workspace` does not build a
    /// `cdylib` that no test links, so build it here, once per test process,
    /// into the same target directory.
    fn build_example_plugin() {
        static BUILT: std::sync::OnceLock<()> = std::sync::OnceLock::new();
        let exe = PathBuf::from(env!("CARGO_BIN_EXE_facekit"));
        let profile_dir = exe.parent().expect("bin dir").to_path_buf();
        let lib = profile_dir.join(format!(
            "{}example_rust_plugin{}",
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_SUFFIX
        ));
        BUILT.get_or_init(|| {
            let target_dir = profile_dir.parent().expect("target dir");
            let mut cargo = std::process::Command::new(env!("CARGO"));
            cargo
                .args(["build", "--quiet", "-p", "example-rust-plugin"])
                .env("CARGO_TARGET_DIR", target_dir)
                .current_dir(env!("CARGO_MANIFEST_DIR"));
            let profile = profile_dir.file_name().and_then(|p| p.to_str());
            if let Some(profile) = profile.filter(|p| *p != "debug") {
                cargo.args(["--profile", profile]);
            }
            let status = cargo.status().expect("cannot run cargo");
            assert!(
                status.success(),
                "cargo build -p example-rust-plugin failed: {status}"
            );
        });
        assert!(lib.is_file(), "{} was not built", lib.display());
    }

    #[test]
    fn a_plugin_is_listed_and_plays_by_name() {
        build_example_plugin();
        let o = facekit(&["plugins", "list"]);
        ok(&o);
        assert!(
            stdout(&o).contains("org.facekit.example.procedural"),
            "{}",
            stdout(&o)
        );
        let dir = scratch("plugin");
        let glb = dir.join("procedural.glb");
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            "example-rust-plugin",
            "--config",
            r#"{"fps": 10, "duration_s": 0.5}"#,
            "--out",
            &s(&glb),
        ]);
        ok(&o);
        assert!(
            stdout(&o).contains("animation of 5 samples"),
            "{}",
            stdout(&o)
        );
        node::check_glb(&glb);
        // A configuration the plugin refuses is a usage error naming it.
        let o = facekit(&[
            "play",
            "demo",
            "--source",
            "example-rust-plugin",
            "--config",
            r#"{"fps": "#,
            "--out",
            &s(&glb),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("example"), "{}", stderr(&o));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod import {
    use super::*;

    /// An OBJ with a textured material: the GLB embeds the PNG the .mtl
    /// names (found beside the OBJ).
    #[test]
    fn a_textured_obj_to_glb_embeds_its_texture() {
        let dir = scratch("import-obj");
        let glb = dir.join("quad.glb");
        let o = facekit(&["import", "obj", &data("quad.obj"), "--out", &s(&glb)]);
        ok(&o);
        assert!(stdout(&o).contains("4 vertices"), "{}", stdout(&o));
        let bytes = std::fs::read(&glb).unwrap();
        let png_at = bytes.windows(8).position(|w| w == b"\x89PNG\r\n\x1a\n");
        assert!(png_at.is_some(), "the PNG is inside the GLB");
        node::check_glb(&glb);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod render {
    use super::*;
    use facekit_render::{Camera, RenderOptions, Renderer, Texture, Textures};
    use fat::{FaceModel, FeaturePoint, FeaturePointBinding};
    use glam::Vec3;
    use player::{DeformedFace, Engine, FapState};

    const SIZE: u32 = 128;

    /// A PNG the command wrote, as RGB rows.
    fn pixels(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
        let t = Texture::decode(&s(path), &std::fs::read(path).unwrap()).unwrap();
        let rgb = t.rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect();
        (t.width, t.height, rgb)
    }

    /// Feature point `g.i` of `face` in world coordinates.
    fn point(model: &FaceModel, face: &DeformedFace, g: u8, i: u8) -> Vec3 {
        match model.fdp.points.get(&FeaturePoint::new(g, i)) {
            Some(FeaturePointBinding::Vertex { mesh, vertex }) => face.mesh_world[*mesh]
                .transform_point3(face.meshes[*mesh].positions[*vertex as usize]),
            Some(FeaturePointBinding::Position(p)) => *p,
            None => panic!("the demo face binds no feature point {g}.{i}"),
        }
    }

    /// Where `p` lands in a `SIZE` x `SIZE` image seen by `camera`.
    fn project(camera: &Camera, p: Vec3) -> (f32, f32) {
        let tan = (camera.fov_y * 0.5).tan();
        let v = camera.view.transform_point3(p);
        let x = (v.x / -v.z / (tan * camera.aspect) + 1.0) * 0.5 * SIZE as f32;
        let y = (1.0 - v.y / -v.z / tan) * 0.5 * SIZE as f32;
        (x, y)
    }

    /// The pixel box around the projections of `points`, grown by `grow`.
    fn pixel_box(camera: &Camera, points: &[Vec3], grow: f32) -> (u32, u32, u32, u32) {
        let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for &p in points {
            let (x, y) = project(camera, p);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        let clamp = |v: f32| v.clamp(0.0, SIZE as f32 - 1.0) as u32;
        (
            clamp(x0 - grow),
            clamp(y0 - grow),
            clamp(x1 + grow),
            clamp(y1 + grow),
        )
    }

    fn changed(a: &[[u8; 3]], b: &[[u8; 3]], (x0, y0, x1, y1): (u32, u32, u32, u32)) -> usize {
        let mut n = 0;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let k = (y * SIZE + x) as usize;
                n += usize::from(a[k] != b[k]);
            }
        }
        n
    }

    fn luma(img: &[[u8; 3]], (x0, y0, x1, y1): (u32, u32, u32, u32)) -> f32 {
        let mut sum = 0.0;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let [r, g, b] = img[(y * SIZE + x) as usize];
                sum += 0.299 * f32::from(r) + 0.587 * f32::from(g) + 0.114 * f32::from(b);
            }
        }
        sum / ((x1 - x0 + 1) * (y1 - y0 + 1)) as f32
    }

    /// `facekit render demo --fap open_jaw=800` against the neutral render:
    /// the pixels change around the mouth (feature points 2.2, 2.3 and the
    /// corners 8.3, 8.4, projected with the camera the command frames on
    /// the neutral face), not on the forehead above the eyebrows (11.1,
    /// 4.1-4.6), and between the parted lips they turn dark: the mouth
    /// cavity shows.
    #[test]
    fn an_open_jaw_shows_the_mouth() {
        let dir = scratch("render");
        let closed = dir.join("closed.png");
        let open = dir.join("open.png");
        let size = SIZE.to_string();
        ok(&facekit(&[
            "render",
            "demo",
            "--out",
            &s(&closed),
            "--size",
            &size,
        ]));
        ok(&facekit(&[
            "render",
            "demo",
            "--fap",
            "open_jaw=800",
            "--out",
            &s(&open),
            "--size",
            &size,
        ]));
        let (w, h, a) = pixels(&closed);
        let (_, _, b) = pixels(&open);
        assert_eq!((w, h), (SIZE, SIZE));

        // The command's camera: the neutral demo face framed with a 12%
        // margin. Rendering it here gives the command's neutral picture,
        // so the boxes below are where the command drew the points.
        let model = facekit_demo::face();
        let engine = Engine::new(&model).unwrap();
        let options = RenderOptions {
            width: SIZE,
            height: SIZE,
            margin: 0.12,
            ..Default::default()
        };
        let neutral = engine.new_output();
        let camera = Camera::framing(&neutral, &options);
        let here = Renderer::new(&model, &Textures::new()).render(&neutral, &camera, &options);
        let here: Vec<[u8; 3]> = here
            .rgb
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        assert!(
            here == a,
            "the command's neutral render is not the library's with this camera"
        );
        let mut state = FapState::default();
        state.set_fap(3, 800.0).unwrap();
        let mut opened = engine.new_output();
        engine.evaluate(&state, &mut opened);

        let at = |face: &DeformedFace, g, i| point(&model, face, g, i);
        let mouth_points: Vec<Vec3> = [(2, 2), (2, 3), (8, 3), (8, 4)]
            .iter()
            .flat_map(|&(g, i)| [at(&neutral, g, i), at(&opened, g, i)])
            .collect();
        let mouth = pixel_box(&camera, &mouth_points, 1.0);
        // The forehead: from the hairline (11.1) down to just above the
        // highest eyebrow point (4.1-4.6), as wide as the eyebrows.
        let brows: Vec<(f32, f32)> = (1..=6)
            .flat_map(|i| [at(&neutral, 4, i), at(&opened, 4, i)])
            .map(|p| project(&camera, p))
            .collect();
        let hairline = project(&camera, at(&neutral, 11, 1)).1;
        let brow_top = brows.iter().map(|b| b.1).fold(f32::MAX, f32::min);
        let brow_x = |f: fn(f32, f32) -> f32, init| brows.iter().map(|b| b.0).fold(init, f);
        let forehead = (
            brow_x(f32::min, f32::MAX) as u32,
            hairline.max(0.0) as u32,
            brow_x(f32::max, f32::MIN) as u32,
            (brow_top - 2.0) as u32,
        );
        assert!(forehead.3 > forehead.1 + 2, "a forehead box {forehead:?}");
        assert!(
            forehead.3 < mouth.1,
            "the forehead {forehead:?} is above the mouth {mouth:?}"
        );

        let in_mouth = changed(&a, &b, mouth);
        let area = ((mouth.2 - mouth.0 + 1) * (mouth.3 - mouth.1 + 1)) as usize;
        assert!(
            in_mouth * 4 > area,
            "only {in_mouth} of {area} pixels change in the mouth box {mouth:?}"
        );
        assert_eq!(
            changed(&a, &b, forehead),
            0,
            "pixels change on the forehead {forehead:?}"
        );

        // Between the lips of the open mouth (the middle third of the gap
        // from 2.2 to 2.3), the cavity is darker than the closed lips were.
        let (ux, uy) = project(&camera, at(&opened, 2, 2));
        let (lx, ly) = project(&camera, at(&opened, 2, 3));
        assert!(ly - uy > 6.0, "the lips part by {} px", ly - uy);
        let x = (0.5 * (ux + lx)) as u32;
        let gap = (
            x - 2,
            (uy + (ly - uy) / 3.0) as u32,
            x + 2,
            (ly - (ly - uy) / 3.0) as u32,
        );
        let (closed_luma, open_luma) = (luma(&a, gap), luma(&b, gap));
        eprintln!(
            "mouth {mouth:?}: {in_mouth} of {area} changed; forehead {forehead:?}; \
             between the lips {gap:?}: luma {closed_luma} closed, {open_luma} open"
        );
        assert!(
            open_luma < 0.7 * closed_luma,
            "between the lips {gap:?}: {open_luma} open, {closed_luma} closed"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

mod vrml_scene {
    //! Plain VRML97 scenes (no FaceKitModel, no FDP): `info`, `render` and
    //! `import vrml` through `fat::import::vrml`, `convert` to GLB through
    //! the scene exporter (`vrml-gltf`).
    use super::*;

    /// The validator finds no error and no warning in a scene GLB (three.js
    /// counts placed meshes where the validator counts shared ones once, so
    /// `node::check_glb`'s comparison does not apply).
    fn check_scene_glb(file: &Path) {
        if let Some(checks) = facekit_test_support::node::GltfChecks::find("check_scene_glb") {
            let report = checks.validate(file);
            assert_eq!(report["errors"], 0, "{report}");
            assert_eq!(report["warnings"], 0, "{report}");
        }
    }

    #[test]
    fn info_reads_a_plain_scene_and_says_so() {
        let o = facekit(&["info", &data("plain-scene.wrl")]);
        ok(&o);
        assert!(
            stderr(&o)
                .contains("not a facekit face model; imported as a plain VRML97 scene: 2 meshes"),
            "{}",
            stderr(&o)
        );
        let out = stdout(&o);
        assert!(out.contains("meshes: 2 (8 vertices, 4 triangles)"), "{out}");
        assert!(out.contains("Card_2"), "{out}");
        assert!(out.contains("no FDP, no FAPU"), "{out}");
        assert!(out.contains("other deformations: 4"), "{out}");
    }

    #[test]
    fn convert_and_import_a_plain_scene() {
        let dir = scratch("vrml-scene");
        let glb = dir.join("scene.glb");
        let o = facekit(&["convert", &data("plain-scene.wrl"), &s(&glb)]);
        ok(&o);
        // The Card Shape USE'd twice is one mesh placed twice.
        assert!(
            stdout(&o).contains("1 meshes placed 2 times, 4 triangles drawn"),
            "{}",
            stdout(&o)
        );
        check_scene_glb(&glb);
        let wrl = dir.join("scene-model.wrl");
        let o = facekit(&[
            "import",
            "vrml",
            &data("plain-scene.wrl"),
            "--out",
            &s(&wrl),
        ]);
        ok(&o);
        // The written file is a facekit face model now: read without the fallback.
        let o = facekit(&["info", &s(&wrl)]);
        ok(&o);
        assert!(
            !stderr(&o).contains("not a facekit face model"),
            "{}",
            stderr(&o)
        );
        assert!(stdout(&o).contains("meshes: 2 (8 vertices, 4 triangles)"));
        assert!(leftovers(&dir).is_empty());
    }

    #[test]
    fn render_draws_a_plain_scene() {
        let dir = scratch("vrml-render");
        let png = dir.join("scene.png");
        let o = facekit(&["render", &data("plain-scene.wrl"), "--out", &s(&png)]);
        ok(&o);
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.starts_with(&[0x89, b'P', b'N', b'G']));
        assert!(leftovers(&dir).is_empty());
    }

    #[test]
    fn a_bad_index_is_malformed_input_with_its_position() {
        let dir = scratch("vrml-bad");
        let bad = dir.join("bad.wrl");
        std::fs::write(
            &bad,
            "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [0 0 0] }\n  coordIndex [0 1 2] } }\n",
        )
        .unwrap();
        // The scene exporter leaves the face out with a warning, as browsers do.
        let glb = dir.join("bad.glb");
        let o = facekit(&["convert", &s(&bad), &s(&glb)]);
        ok(&o);
        assert!(stderr(&o).contains("1 faces left out"), "{}", stderr(&o));
        // The face-model importer refuses it, saying where.
        let out = dir.join("bad-model.wrl");
        let o = facekit(&["import", "vrml", &s(&bad), "--out", &s(&out)]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("bad.wrl:4:14: coordinate 1 is out of range"),
            "{}",
            stderr(&o)
        );
        assert!(!out.exists());
    }

    #[test]
    fn batch_converts_a_tree_and_one_bad_file_does_not_stop_it() {
        let dir = scratch("vrml-batch");
        let input = dir.join("in");
        std::fs::create_dir_all(input.join("sub")).unwrap();
        std::fs::write(
            input.join("box.wrl"),
            "#VRML V2.0 utf8\nShape { geometry Box { } }\n",
        )
        .unwrap();
        std::fs::write(
            input.join("sub/cone.wrl"),
            "#VRML V2.0 utf8\nShape { geometry Cone { } }\nShape { geometry Text { string \"x\" } }\n",
        )
        .unwrap();
        std::fs::write(
            input.join("sub/bad.wrl"),
            "#VRML V2.0 utf8\nShape { geometry [ }\n",
        )
        .unwrap();
        let out = dir.join("out");
        let o = facekit(&["convert", "--batch", &s(&input), &s(&out)]);
        // Some file failed: exit 3 after the whole tree, with the table.
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        let table = stdout(&o);
        let row = |label: &str| -> u64 {
            let line = table
                .lines()
                .find(|l| l.trim_start().starts_with(label))
                .unwrap_or_else(|| panic!("no {label} row: {table}"));
            let rest = line.trim_start()[label.len()..].split_whitespace().next();
            rest.and_then(|n| n.parse().ok())
                .unwrap_or_else(|| panic!("{line}"))
        };
        assert_eq!(row("files"), 3, "{table}");
        assert_eq!(row("converted"), 2, "{table}");
        assert_eq!(row("of which with warnings"), 1, "{table}");
        assert_eq!(row("failed"), 1, "{table}");
        assert!(table.contains("sub/bad.wrl: "), "{table}");
        check_scene_glb(&out.join("box.glb"));
        check_scene_glb(&out.join("sub/cone.glb"));
        assert!(!out.join("sub/bad.glb").exists());
    }

    #[test]
    fn corpus_wuson_converts_to_a_valid_glb() {
        let Some(corpus) = corpus("corpus_wuson_converts_to_a_valid_glb") else {
            return;
        };
        let dir = scratch("vrml-wuson");
        let glb = dir.join("wuson.glb");
        let wuson = corpus.join("vrml/assimp-wrl/WRL/Wuson.wrl");
        let o = facekit(&["convert", &s(&wuson), &s(&glb)]);
        ok(&o);
        // creaseAngle 0 (the default): faceted, three vertices a triangle.
        assert!(
            stdout(&o).contains("1 meshes placed 1 times, 3732 triangles drawn, 11196 vertices"),
            "{}",
            stdout(&o)
        );
        check_scene_glb(&glb);
    }
}

mod bmp_textures {
    //! BMP textures (MorphFaces' Eye.bmp) are converted to PNG in the GLB.
    use super::*;

    fn glb_json(path: &Path) -> serde_json::Value {
        let b = std::fs::read(path).unwrap();
        let n = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&b[20..20 + n]).unwrap()
    }

    #[test]
    fn corpus_morphfaces_bmp_texture_is_embedded_as_png() {
        let Some(corpus) = corpus("corpus_morphfaces_bmp_texture_is_embedded_as_png") else {
            return;
        };
        let dir = scratch("bmp");
        let glb = dir.join("mf.glb");
        let input = corpus.join("faces/wildmagic-morphfaces");
        let o = facekit(&["import", "morphfaces", &s(&input), "--out", &s(&glb)]);
        ok(&o);
        let json = glb_json(&glb);
        let images = json["images"].as_array().expect("an image");
        assert_eq!(images.len(), 1, "{json}");
        assert_eq!(images[0]["name"], "Eye.bmp");
        assert_eq!(images[0]["mimeType"], "image/png");
        node::check_glb(&glb);
    }
}

mod compose;
mod hostile;
mod streams;
