//! The page in a real browser: builds the package (`build.sh`), serves
//! player/web on loopback, drives the demo page in Debian's headless
//! Chromium through playwright-core (`tests/browser/run.mjs`), and compares a
//! frame of the page with facekit-render's picture of the same frame.

use crate::server::StaticServer;
use facekit_render::{Camera, RenderOptions, Renderer, Textures};
use facekit_web::Player;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The frame compared, in seconds of the demo sequence: mid-speech, with
/// the head turned and the mouth open.
const FRAME_TIME: f64 = 2.6;
/// The canvas side in pixels (small: SwiftShader renders on the CPU).
const SIZE: u32 = 256;
/// A pixel matches when no channel differs by more than this (of 255):
/// the page and facekit-render shade with the same formula, but the GPU
/// interpolates in its own precision and antialiases edges differently.
const CHANNEL_TOLERANCE: u8 = 24;
/// At least this share of the pixels must match...
const MIN_MATCHING: f64 = 0.97;
/// ... and the mean absolute difference over all channels stay below this.
const MAX_MEAN_DIFFERENCE: f64 = 3.0;

fn web_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("the screenshot"),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("a frame");
    let channels = info.color_type.samples();
    let rgb = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, rgb)
}

/// Compares the page's screenshot `shot` (drawn by the `path` renderer)
/// with facekit-render's `soft` within the stated tolerance; the number of
/// face pixels in `soft`.
fn compare_with_software(
    shot: &Path,
    soft: &facekit_render::Image,
    path: &str,
    out_dir: &Path,
) -> usize {
    let (w, h, page) = decode_png(shot);
    assert_eq!((w, h), (SIZE, SIZE), "the canvas screenshot's size");
    let diffs: Vec<u8> = page
        .chunks_exact(3)
        .zip(soft.rgb.chunks_exact(3))
        .map(|(a, b)| (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap())
        .collect();
    let matching =
        diffs.iter().filter(|&&d| d <= CHANNEL_TOLERANCE).count() as f64 / diffs.len() as f64;
    let mean = page
        .iter()
        .zip(&soft.rgb)
        .map(|(a, b)| f64::from(a.abs_diff(*b)))
        .sum::<f64>()
        / page.len() as f64;
    let face_pixels = soft
        .rgb
        .chunks_exact(3)
        .filter(|p| p != &[40, 44, 52])
        .count();
    facekit_test_support::note(&format!(
        "page ({path} path) vs facekit-render at {FRAME_TIME} s: {:.2}% of pixels within {CHANNEL_TOLERANCE}, mean |diff| {mean:.2}, face covers {face_pixels} px",
        matching * 100.0
    ));
    if matching < MIN_MATCHING || mean > MAX_MEAN_DIFFERENCE {
        let keep = out_dir.join("software.png");
        std::fs::write(&keep, soft.to_png().unwrap()).unwrap();
        panic!(
            "the page's frame ({path} path) differs from facekit-render's: {:.2}% within {CHANNEL_TOLERANCE} (need {}), mean {mean:.2} (max {MAX_MEAN_DIFFERENCE}); see {} and {}",
            matching * 100.0,
            MIN_MATCHING * 100.0,
            shot.display(),
            keep.display()
        );
    }
    face_pixels
}

/// facekit-render's picture of the demo face at `time_s`, with the page's
/// camera (the neutral face framed, 30 degrees, margin 0.08).
fn software_frame(time_s: f64) -> facekit_render::Image {
    let mut player = Player::demo();
    player.evaluate(time_s);
    let options = RenderOptions {
        width: SIZE,
        height: SIZE,
        supersampling: 2,
        ..RenderOptions::default()
    };
    let (min, max) = player.bounds();
    let camera = Camera::framing_box(min, max, &options);
    let renderer = Renderer::new(&facekit_demo::face(), &Textures::default());
    renderer.render(player.deformed(), &camera, &options)
}

#[test]
fn the_page_plays_the_demo_is_driven_from_js_and_draws_what_facekit_render_draws() {
    const TEST: &str =
        "the_page_plays_the_demo_is_driven_from_js_and_draws_what_facekit_render_draws";
    let Some(chromium) = facekit_test_support::web::browser(TEST) else {
        return;
    };
    let payload = facekit_test_support::web::build_package();
    facekit_test_support::note(&payload);

    let server = StaticServer::start(&web_dir());
    let out_dir = std::env::temp_dir().join(format!("facekit-web-test-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let measure = std::env::var_os("FACEKIT_WEB_MEASURE").is_some();
    let page_shot = std::env::var_os("FACEKIT_WEB_PAGE_SHOT");
    let phone_shot = std::env::var_os("FACEKIT_WEB_PHONE_SHOT");
    // The demo face as a GLB that facekit writes (FAT intervals as named
    // morph targets), for the page's GLB reader.
    let face = facekit_demo::face();
    let glb = facekit_gltf::write_glb(&face, &player::Engine::new(&face).unwrap(), None).unwrap();
    let glb_path = out_dir.join("demo-face.glb");
    std::fs::write(&glb_path, &glb.bytes).unwrap();
    // And compacted as `facekit convert --compact` writes it.
    let compact =
        facekit_gltf::compact::compact(&glb.bytes, facekit_gltf::compact::Compaction::ALL).unwrap();
    assert!(compact.summary.meshopt_views > 0 && compact.summary.quantized_meshes > 0);
    let compact_glb_path = out_dir.join("demo-face-compact.glb");
    std::fs::write(&compact_glb_path, &compact.bytes).unwrap();
    // An FBA bitstream of the demo's first second, and what the engine
    // plays from it natively at 0.6 s.
    let frames: Vec<fat::FapFrame> = (0..25).map(facekit_demo::DemoSequence::frame).collect();
    let fba = fap_codec::fba::Encoder::new(fap_codec::fba::EncoderConfig::default())
        .unwrap()
        .encode(&frames)
        .unwrap();
    let mut native = Player::demo();
    native.load_stream(&fba, "first-second.fba").unwrap();
    let fba_fap48 = native.sequence_state(0.6).fap(48);
    let options = serde_json::json!({
        "fba": fba,
        "fbaTime": 0.6,
        "frameTime": FRAME_TIME,
        "size": SIZE,
        "measure": measure,
        "pageShot": page_shot.as_ref().map(|p| p.to_string_lossy().into_owned()),
        "phoneShot": phone_shot.as_ref().map(|p| p.to_string_lossy().into_owned()),
        "glb": glb_path.to_string_lossy(),
        "compactGlb": compact_glb_path.to_string_lossy(),
    });
    let r = facekit_test_support::web::run_script(
        "run.mjs",
        &chromium,
        &[
            server.url().into(),
            out_dir.clone().into_os_string(),
            options.to_string().into(),
        ],
    );
    drop(server);
    facekit_test_support::note(&format!("browser: {r}"));
    assert_eq!(r["failure"], Value::Null, "{}", r["failure"]);
    assert_eq!(r["errors"], serde_json::json!([]), "page errors");
    assert_eq!(r["console"], serde_json::json!([]), "console errors");
    assert_eq!(r["loaded"], true);
    assert_eq!(r["webgl2"], true);
    assert_eq!(
        r["wasmImports"],
        serde_json::json!([]),
        "the wasm imports nothing"
    );

    // It played the demo sequence to its end, telling the page as it went.
    assert_eq!(r["duration"].as_f64(), Some(6.0));
    assert_eq!(r["ends"], 1);
    assert_eq!(r["endTime"].as_f64(), Some(6.0));
    assert_eq!(
        r["lastFrame"], 150,
        "the last frame event is the end time's"
    );
    let distinct = r["distinctFrames"].as_u64().unwrap();
    assert!(distinct >= 5, "frame events while playing: {distinct}");
    let visemes: Vec<u64> = r["visemes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_u64)
        .collect();
    assert!(visemes.len() >= 3, "viseme events: {visemes:?}");
    assert!(visemes.iter().all(|&v| v <= 14));

    // A FAP set from JavaScript reached the engine and the picture, and the
    // engine answered with the frame event of the new time.
    assert_eq!(r["jawAfter"].as_f64(), Some(900.0));
    assert_ne!(r["jawBefore"].as_f64(), Some(900.0));
    assert_eq!(r["jawChangedPicture"], true);
    assert_eq!(r["frameEventAfterSeek"], serde_json::json!([30]));

    // A malformed .fap is an error event and a rejected promise naming
    // where; a good one plays.
    assert_eq!(r["badFap"]["rejected"], true);
    let msg = r["badFap"]["message"].as_str().unwrap();
    let at = msg.split("stream.fap:").nth(1).unwrap_or("");
    assert!(
        at.starts_with(|c: char| c.is_ascii_digit()),
        "file:line:column in {msg}"
    );
    assert_eq!(r["badFap"]["events"][0].as_str(), Some(msg));
    assert!((r["fapStream"]["duration"].as_f64().unwrap() - 0.12).abs() < 1e-6);
    assert_eq!(r["fapStream"]["jawAtEnd"].as_f64(), Some(600.0));

    // In a phone-sized viewport with touch, a tap blinks and a drag turns
    // the head.
    // (The eyelid shuts at the tap and opens over 250 ms, so a slow machine
    // may read it open again; the blink itself is counted.)
    assert_eq!(
        r["touchTap"]["blinks"], 1,
        "a tap blinks: {}",
        r["touchTap"]
    );
    let yaw = r["touchDragFap49"].as_f64().unwrap();
    assert!(
        yaw > 1000.0,
        "a drag to the right turns the head: FAP 49 = {yaw}"
    );
    assert!(
        r["phoneCanvasWidth"].as_f64().unwrap() <= 412.0,
        "the canvas fits the phone"
    );

    // The FBA stream played in the page as it does natively.
    assert!(
        (r["fbaStream"]["duration"].as_f64().unwrap() - 1.0).abs() < 1e-6,
        "{}",
        r["fbaStream"]
    );
    let page_fap48 = r["fbaStream"]["fap48"].as_f64().unwrap();
    assert!(
        (page_fap48 - f64::from(fba_fap48)).abs() < 1e-2,
        "FAP 48: page {page_fap48}, native {fba_fap48}"
    );
    assert_ne!(fba_fap48, 0.0);

    // A GLB that facekit wrote loads by URL and shows the face: the demo
    // face's GLB draws as the demo face does (same meshes, same framing;
    // normals are recomputed from the GLB's split vertices, so edges may
    // differ), and its open_jaw morph targets move the picture.
    let g = &r["glb"];
    assert_eq!(g["kind"], "glb", "{g}");
    assert!(g["vertexCount"].as_u64().unwrap() > 1000, "{g}");
    let same = g["neutral"]["same"].as_f64().unwrap();
    assert!(same >= 0.95, "GLB vs demo face, pixels within 24: {g}");
    assert!(
        g["neutral"]["facePixels"].as_u64().unwrap() > 2000,
        "the face is drawn: {g}"
    );
    assert!(
        g["jaw"]["same"].as_f64().unwrap() < 0.999,
        "FAP 3 moves the GLB's face: {g}"
    );
    // The compact GLB (quantised, meshopt-compressed) draws as the plain
    // one, neutral and with the jaw open, and FAP 3 moves it.
    let c = &g["compact"];
    assert_eq!(c["kind"], "glb", "{c}");
    assert_eq!(c["vertexCount"], g["vertexCount"], "{c}");
    for k in ["neutral", "jaw"] {
        let same = c[k]["same"].as_f64().unwrap();
        assert!(
            same >= 0.99,
            "compact vs plain GLB, {k}, pixels within 24: {c}"
        );
    }
    assert!(
        c["moved"]["same"].as_f64().unwrap() < 0.999,
        "FAP 3 moves the compact GLB's face: {c}"
    );

    // A sound drives the frame time: the time advanced while it played,
    // stood still while its AudioContext was suspended (frames were drawn
    // all the same), went on after; the mark on the way was an event.
    let a = &r["audio"];
    assert_eq!(a["clockOn"], true, "{a}");
    let t = |k: &str| a[k].as_f64().unwrap();
    assert!(t("t1") > 0.1, "the time advanced with the sound: {a}");
    // (A suspended context may report one late render quantum's time; the
    // page drew at least 3 frames and waited 300 ms more between t2 and t3.)
    assert!(
        t("t3") - t("t2") < 0.2,
        "a suspended sound stops the time: {a}"
    );
    assert!(a["framesWhileSuspended"].as_u64().unwrap() >= 3, "{a}");
    assert!(t("t4") > t("t3"), "the time goes on with the sound: {a}");
    assert_eq!(a["marks"], serde_json::json!(["hello"]), "{a}");

    // The chosen frame matches facekit-render's, drawn by the GPU path (the
    // page's default: FAT mesh tables as morph targets in the vertex
    // shader) and by the CPU path (the engine deforms, vertices uploaded).
    let g = &r["gpuPath"];
    assert_eq!(
        g["before"], false,
        "the CPU path draws until the GPU path's module is there: {g}"
    );
    assert_eq!(g["drewBefore"], true, "{g}");
    assert_eq!(g["after"], true, "the page draws with the GPU path: {g}");
    let mut modules: Vec<&str> = g["modules"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    modules.sort_unstable();
    assert_eq!(
        modules,
        ["facekit-gpu.wasm", "gpu.js"],
        "the GPU path's module, fetched once: {g}"
    );
    assert_eq!(r["cpuPath"], true, "the page switches to the CPU path");
    assert_eq!(
        r["softwareGl"], true,
        "SwiftShader is known as a software rasteriser ('auto' draws with the CPU path there)"
    );
    let c = &r["contexts"];
    // (antialias as resolved, the context's antialias, its preserveDrawingBuffer)
    let made =
        |k: &str| ["chosen", "antialias", "preserveDrawingBuffer"].map(|a| c[k][a].as_bool());
    assert_eq!(
        made("page"),
        [Some(false); 3],
        "'auto' draws without multisampling on SwiftShader, and the drawing buffer is not kept unless asked: {c}"
    );
    assert_eq!(
        made("asked"),
        [Some(true); 3],
        "antialias: true and preserveDrawingBuffer: true are given to the context: {c}"
    );
    assert_eq!(c["off"]["antialias"], false, "antialias: false: {c}");
    let a = &r["phoneAntialias"];
    assert!(
        a["dpr"].as_f64().unwrap() >= 2.0 && a["chosen"] == false && a["context"] == false,
        "the phone page (DPR 2.625) draws without multisampling: {a}"
    );
    // A solid mesh's back faces are not drawn, by either path; the front
    // is the counter-clockwise side in the mesh's own coordinates, also
    // under a mirroring transform; both sides of a mesh that is not solid.
    let k = &r["culling"];
    assert_eq!(k["kind"], "compact", "{k}");
    for (path, gpu) in [("cpu", false), ("gpu", true)] {
        assert_eq!(
            k[path],
            serde_json::json!({
                "gpu": gpu, "front": true, "back": false, "twoSidedBack": true,
                "mirroredFront": true, "mirroredBack": false, "twoSidedFront": true,
            }),
            "the {path} path's culling: {k}"
        );
    }
    let soft = software_frame(FRAME_TIME);
    let mut face_pixels = 0;
    for (shot, path) in [("frame.png", "GPU"), ("frame-cpu.png", "CPU")] {
        face_pixels = compare_with_software(&out_dir.join(shot), &soft, path, &out_dir);
    }
    assert!(
        face_pixels > (SIZE * SIZE / 4) as usize,
        "the face fills the frame"
    );
    std::fs::remove_dir_all(&out_dir).unwrap();
}
