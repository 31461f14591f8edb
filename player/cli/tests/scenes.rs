//! `facekit convert`, `info` and `import` of whole scenes made of several
//! files (Inline) and of other encodings: what is loaded, what is left out
//! with a warning, and the GLB under the Khronos validator.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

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

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("facekit-scenes-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    dir
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

/// The JSON chunk of a GLB.
fn glb_json(path: &Path) -> Value {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..4], b"glTF");
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&b[20..20 + len]).unwrap()
}

/// The validator finds no error and no warning in a scene GLB.
fn validate(file: &Path) {
    if let Some(checks) = facekit_test_support::node::GltfChecks::find("scenes") {
        let report = checks.validate(file);
        assert_eq!(report["errors"], 0, "{report}");
        assert_eq!(report["warnings"], 0, "{report}");
    }
}

/// A world whose Inlines name a part inside its folder (loaded), a file
/// outside it, and a missing file (both warnings, left out).
fn inline_world(dir: &Path) -> PathBuf {
    write(
        dir,
        "secret.wrl",
        "#VRML V2.0 utf8\nShape { geometry Sphere { } }\n",
    );
    write(
        &dir.join("world"),
        "parts/box.wrl",
        "#VRML V2.0 utf8\nDEF Part Transform { translation 1 0 0 children Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } coordIndex [0 1 2 3 -1] } } }\n",
    );
    write(
        &dir.join("world"),
        "main.wrl",
        "#VRML V2.0 utf8\n\
         Transform { translation 0 2 0 children Inline { url \"parts/box.wrl\" } }\n\
         Inline { url \"../secret.wrl\" }\n\
         Inline { url \"missing.wrl\" }\n",
    )
}

#[test]
fn convert_loads_inlines_inside_the_model_folder_only() {
    let dir = scratch("inline-convert");
    let main = inline_world(&dir);
    let glb = dir.join("world.glb");
    let o = facekit(&["convert", &s(&main), &s(&glb)]);
    ok(&o);
    // The quad of parts/box.wrl is converted; the Sphere outside is not.
    assert!(
        stdout(&o).contains("1 meshes placed 1 times, 2 triangles drawn"),
        "{}",
        stdout(&o)
    );
    let err = stderr(&o);
    assert!(err.contains("../secret.wrl"), "{err}");
    assert!(err.contains("missing.wrl"), "{err}");
    assert!(err.contains("main.wrl:3:"), "{err}");
    assert!(err.contains("main.wrl:4:"), "{err}");
    let json = glb_json(&glb);
    let nodes = json["nodes"].as_array().unwrap();
    // Transform > Inline > the inlined file's DEF Part Transform > the Shape.
    let inline = nodes
        .iter()
        .position(|n| n["extras"]["inlineUrl"][0] == "parts/box.wrl")
        .expect("the Inline is a node");
    let part = nodes[inline]["children"][0].as_u64().unwrap() as usize;
    assert_eq!(nodes[part]["name"], "Part");
    assert_eq!(
        nodes[part]["translation"],
        serde_json::json!([1.0, 0.0, 0.0])
    );
    assert_eq!(json["meshes"].as_array().unwrap().len(), 1);
    validate(&glb);

    // --quiet hides the warnings of loading.
    let o = facekit(&["--quiet", "convert", &s(&main), &s(&glb)]);
    ok(&o);
    assert!(!stderr(&o).contains("missing.wrl"), "{}", stderr(&o));
}

#[test]
fn import_and_info_load_inlines_too() {
    let dir = scratch("inline-import");
    let main = inline_world(&dir);
    let out = dir.join("model.wrl");
    let o = facekit(&["import", "vrml", &s(&main), "--out", &s(&out)]);
    ok(&o);
    assert!(stdout(&o).contains("(1 meshes, 0 FATs)"), "{}", stdout(&o));
    assert!(stderr(&o).contains("missing.wrl"), "{}", stderr(&o));
    let o = facekit(&["info", &s(&main)]);
    ok(&o);
    assert!(stdout(&o).contains("meshes: 1"), "{}", stdout(&o));
    assert!(stderr(&o).contains("../secret.wrl"), "{}", stderr(&o));
}

#[test]
fn batch_loads_inlines_and_counts_their_warnings() {
    let dir = scratch("inline-batch");
    inline_world(&dir);
    let out = dir.join("out");
    let o = facekit(&["convert", "--batch", &s(&dir.join("world")), &s(&out)]);
    ok(&o);
    // main.wrl (with its part) and parts/box.wrl on its own.
    assert!(out.join("main.glb").is_file());
    assert!(out.join("parts/box.glb").is_file());
    let json = glb_json(&out.join("main.glb"));
    assert_eq!(json["meshes"].as_array().unwrap().len(), 1);
    assert!(stdout(&o).contains("(2 warnings)"), "{}", stdout(&o));
}

const X3D_WORLD: &str = "<?xml version='1.0' encoding='UTF-8'?>
<X3D profile='Interchange' version='3.3'>
  <Scene>
    <Transform DEF='T' translation='0 1 0'>
      <Shape DEF='S'>
        <Appearance><Material diffuseColor='0 0.5 1'/></Appearance>
        <IndexedFaceSet coordIndex='0 1 2 3 -1'>
          <Coordinate point='0 0 0, 1 0 0, 1 1 0, 0 1 0'/>
        </IndexedFaceSet>
      </Shape>
    </Transform>
    <Transform translation='2 0 0'><Shape USE='S'/></Transform>
    <TimeSensor DEF='Clock' cycleInterval='2' loop='true'/>
    <PositionInterpolator DEF='Path' key='0 1' keyValue='0 1 0, 0 2 0'/>
    <ROUTE fromNode='Clock' fromField='fraction_changed' toNode='Path' toField='set_fraction'/>
    <ROUTE fromNode='Path' fromField='value_changed' toNode='T' toField='set_translation'/>
  </Scene>
</X3D>
";

#[test]
fn x3d_xml_and_x3dz_convert_info_and_check() {
    let dir = scratch("x3d-xml");
    let x3d = write(&dir, "world.x3d", X3D_WORLD);
    let glb = dir.join("world.glb");
    let o = facekit(&["convert", &s(&x3d), &s(&glb)]);
    ok(&o);
    assert!(
        stdout(&o).contains("1 meshes placed 2 times, 4 triangles drawn")
            && stdout(&o).contains("1 animations"),
        "{}",
        stdout(&o)
    );
    validate(&glb);
    // Gzipped (.x3dz): the same GLB.
    let x3dz = dir.join("world.x3dz");
    std::fs::write(&x3dz, gzip(X3D_WORLD.as_bytes())).unwrap();
    let glb2 = dir.join("world2.glb");
    ok(&facekit(&["convert", &s(&x3dz), &s(&glb2)]));
    assert_eq!(std::fs::read(&glb).unwrap(), std::fs::read(&glb2).unwrap());
    let o = facekit(&["info", &s(&x3d)]);
    ok(&o);
    assert!(stdout(&o).contains("meshes: 2"), "{}", stdout(&o));
    // check: a bad value is reported at the XML's line and column, quoting the XML line.
    let bad = write(
        &dir,
        "bad.x3d",
        &X3D_WORLD.replace("translation='2 0 0'", "translation='2 0'"),
    );
    let o = facekit(&["check", "--strict", &s(&bad)]);
    assert_ne!(o.status.code(), Some(0));
    let out = stdout(&o);
    assert!(out.contains("bad.x3d:12:29: error"), "{out}");
    assert!(out.contains("<Transform translation='2 0'>"), "{out}");
    // Leniently the same place is a warning, and the file loads.
    let o = facekit(&["check", &s(&bad)]);
    ok(&o);
    assert!(
        stdout(&o).contains("bad.x3d:12:29: warning"),
        "{}",
        stdout(&o)
    );
}

/// gzip through the system's `gzip` (the test crate has no compressor).
fn gzip(data: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut child = Command::new("gzip")
        .arg("-c")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("gzip runs");
    child.stdin.take().unwrap().write_all(data).unwrap();
    child.wait_with_output().unwrap().stdout
}

/// `convert --lod all --external-textures --font`: the LOD's lower level
/// as MSFT_lod, the PixelTexture as a PNG file beside the GLB (named after
/// the GLB, the space made safe), the Text drawn; without `--font` the Text
/// is a warning. The validator passes.
#[test]
fn convert_options_for_lod_textures_and_text() {
    let font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
    if !Path::new(font).exists() {
        facekit_test_support::skip_or_fail(
            "convert_options_for_lod_textures_and_text",
            &format!("{font} is missing (run scripts/install-test-deps)"),
            facekit_test_support::in_ci(),
        );
        return;
    }
    let dir = scratch("options");
    let world = write(
        &dir,
        "world.wrl",
        "#VRML V2.0 utf8\n\
         LOD { range [ 5 ] level [ Shape { geometry Box { } } Shape { geometry Sphere { } } ] }\n\
         Transform { translation 3 0 0 children Shape { appearance Appearance { texture PixelTexture { image 2 1 3 0xFF0000 0x00FF00 } } geometry Box { } } }\n\
         Transform { translation 0 3 0 children Shape { geometry Text { string \"Hi\" } } }\n",
    );
    let out = dir.join("out/my world.glb");
    let o = facekit(&[
        "convert",
        &s(&world),
        &s(&out),
        "--parents",
        "--lod",
        "all",
        "--external-textures",
        "--font",
        font,
    ]);
    ok(&o);
    assert!(!stderr(&o).contains("Text is left out"), "{}", stderr(&o));
    let json = glb_json(&out);
    assert!(
        json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n["extensions"]["MSFT_lod"]["ids"].is_array())
    );
    assert_eq!(json["images"][0]["uri"], "my_world_0.png");
    let png = std::fs::read(dir.join("out/my_world_0.png")).expect("the image beside the GLB");
    assert_eq!(&png[1..4], b"PNG");
    // Box, Sphere (the lower level), textured Box, Text.
    assert_eq!(json["meshes"].as_array().unwrap().len(), 4);
    validate(&out);
    let plain = dir.join("plain.glb");
    let o = facekit(&["convert", &s(&world), &s(&plain)]);
    ok(&o);
    assert!(stderr(&o).contains("Text is left out"), "{}", stderr(&o));
    let json = glb_json(&plain);
    assert!(json["images"][0]["bufferView"].is_u64());
    assert_eq!(json["meshes"].as_array().unwrap().len(), 2);
}
