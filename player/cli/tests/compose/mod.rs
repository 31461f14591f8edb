//! `facekit compose`: targets made by deforming the demo face through the
//! engine, composed onto it, written, read back and played.

use std::fmt::Write as _;
use std::path::Path;

use fat::FatTarget;
use player::{Engine, FapState};

use super::*;

/// The demo face at `state` as an OBJ (world positions, one object per mesh).
fn demo_obj(engine: &Engine, face: &fat::FaceModel, state: &FapState) -> String {
    let mut out = engine.new_output();
    engine.evaluate(state, &mut out);
    let mut text = String::new();
    let mut base = 1;
    for (m, mesh) in face.meshes.iter().enumerate() {
        writeln!(text, "o {}", mesh.name).unwrap();
        for p in out.world_positions(m) {
            writeln!(text, "v {} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in &mesh.triangles {
            writeln!(text, "f {} {} {}", t[0] + base, t[1] + base, t[2] + base).unwrap();
        }
        base += mesh.positions.len() as u32;
    }
    text
}

/// Writes `file` in `dir`: the demo face showing `target` at `value`.
fn write_target(dir: &Path, file: &str, target: FatTarget, value: f32) -> String {
    let face = facekit_demo::face();
    let engine = Engine::new(&face).unwrap();
    let mut state = FapState::default();
    match target {
        FatTarget::LowLevel(n) => state.set_fap(n, value).unwrap(),
        FatTarget::Viseme(v) => state.visemes[v as usize] = value / 63.0,
        FatTarget::Expression(e) => state.expressions[e as usize] = value / 63.0,
    }
    let path = dir.join(file);
    std::fs::write(&path, demo_obj(&engine, &face, &state)).unwrap();
    s(&path)
}

/// The demo face without FATs, as a face model file: an artist's neutral.
fn write_neutral(dir: &Path) -> String {
    let face = fat::FaceModel {
        fats: Vec::new(),
        ..facekit_demo::face()
    };
    let path = dir.join("neutral.wrl");
    std::fs::write(&path, fat::format::write(&face).unwrap()).unwrap();
    s(&path)
}

#[test]
fn targets_by_name_and_by_manifest_compose_into_a_face_that_reads_back_and_plays() {
    let dir = scratch("compose");
    let neutral = write_neutral(&dir);
    let jaw = FatTarget::LowLevel(3);
    let half = write_target(&dir, "open_jaw@400.obj", jaw, 400.0);
    let full = write_target(&dir, "open_jaw@1024.obj", jaw, 1024.0);
    let smile = write_target(&dir, "joy.obj", FatTarget::Expression(1), 63.0);
    // Files named otherwise, with a manifest.
    write_target(&dir, "ah.obj", FatTarget::Viseme(10), 63.0);
    write_target(&dir, "brow.obj", FatTarget::LowLevel(31), 200.0);
    let manifest = dir.join("targets.toml");
    std::fs::write(
        &manifest,
        "[targets]\n\"ah.obj\" = \"viseme_aa\"\n\"brow.obj\" = { target = \"raise_l_i_eyebrow\", value = 200 }\n",
    )
    .unwrap();
    let out = dir.join("face.wrl");
    let o = facekit(&[
        "compose",
        &neutral,
        &half,
        &full,
        &smile,
        "--manifest",
        &s(&manifest),
        "--out",
        &s(&out),
    ]);
    ok(&o);
    let said = stdout(&o);
    assert!(said.contains("open_jaw: borders [0, 400, 1024]"), "{said}");
    assert!(said.contains("viseme_aa: borders [0, 63]"), "{said}");
    assert!(
        said.contains("raise_l_i_eyebrow: borders [0, 200]"),
        "{said}"
    );
    assert!(said.contains("with 4 FATs from 5 target files"), "{said}");

    let text = std::fs::read_to_string(&out).unwrap();
    let face = fat::format::read(&text, "face.wrl").unwrap_or_else(|e| panic!("{e}"));
    face.validate().unwrap();
    let targets: Vec<FatTarget> = face.fats.iter().map(|f| f.target).collect();
    assert_eq!(
        targets,
        [
            jaw,
            FatTarget::LowLevel(31),
            FatTarget::Viseme(10),
            FatTarget::Expression(1)
        ]
    );
    let info = facekit(&["info", &s(&out)]);
    ok(&info);

    let sheet = dir.join("sheet.png");
    ok(&facekit(&[
        "play",
        &s(&out),
        "--source",
        "demo",
        "--out",
        &s(&sheet),
        "--size",
        "96",
        "--sheet-frames",
        "8",
    ]));
    let png = std::fs::read(&sheet).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn a_bad_target_fails_with_its_file_named_and_writes_nothing() {
    let dir = scratch("compose-errors");
    let out = dir.join("face.wrl");
    let jaw = FatTarget::LowLevel(3);
    // An unknown name: a usage error (2) with a suggestion.
    let typo = write_target(&dir, "open_jow@400.obj", jaw, 400.0);
    let o = facekit(&["compose", "demo", &typo, "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "{typo}: `open_jow` is not a target: did you mean open_jaw?"
        )),
        "{}",
        stderr(&o)
    );
    // The neutral face itself as a target moves nothing: malformed (3).
    let same = write_target(&dir, "joy.obj", jaw, 0.0);
    let o = facekit(&["compose", "demo", &same, "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("{same}: the target moves nothing")),
        "{}",
        stderr(&o)
    );
    // Another topology: malformed (3).
    let other = dir.join("open_jaw.obj");
    std::fs::write(&other, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let o = facekit(&["compose", "demo", &s(&other), "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("{}: ", s(&other))),
        "{}",
        stderr(&o)
    );
    // A wrong sign: usage (2).
    let neg = write_target(&dir, "open_jaw@-100.obj", jaw, 100.0);
    let o = facekit(&["compose", "demo", &neg, "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("unidirectional"), "{}", stderr(&o));
    // A missing target: 4.
    let gone = dir.join("open_jaw@300.obj");
    let o = facekit(&["compose", "demo", &s(&gone), "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    // No targets at all: usage.
    let o = facekit(&["compose", "demo", "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists(), "nothing written after a failure");
    assert!(leftovers(&dir).is_empty());
}

#[test]
fn a_plain_vrml_neutral_and_target_compose_with_the_eye_as_a_transform() {
    let dir = scratch("compose-plain");
    let scene = |rotation: &str| {
        format!(
            "#VRML V2.0 utf8
DEF Skin Shape {{ geometry IndexedFaceSet {{
  coord Coordinate {{ point [-1 0 0, 1 0 0, 1 2 0, -1 2 0] }} coordIndex [0 1 2 3 -1] }} }}
DEF LeftEye Transform {{ translation 0.4 1.5 0 {rotation} children [
  DEF LeftEyeball Shape {{ geometry IndexedFaceSet {{
    coord Coordinate {{ point [-0.1 0 0, 0.1 0 0, 0 0.1 0.1] }} coordIndex [0 1 2 -1] }} }} ] }}
"
        )
    };
    let neutral = dir.join("neutral.wrl");
    std::fs::write(&neutral, scene("")).unwrap();
    let target = dir.join("yaw_l_eyeball.wrl");
    std::fs::write(&target, scene("rotation 0 1 0 0.2")).unwrap();
    let out = dir.join("face.wrl");
    let o = facekit(&["compose", &s(&neutral), &s(&target), "--out", &s(&out)]);
    ok(&o);
    assert!(
        stdout(&o).contains("1 Transforms restored"),
        "{}",
        stdout(&o)
    );
    assert!(
        stdout(&o).contains("yaw_l_eyeball: borders [0, 20000], 0 vertices, transforms LeftEye"),
        "{}",
        stdout(&o)
    );
    let face = fat::format::read(std::fs::read_to_string(&out).unwrap(), "face.wrl").unwrap();
    assert_eq!(face.transforms[0].role, fat::TransformRole::LeftEye);
    assert_eq!(face.fats[0].transforms.len(), 1);
}
