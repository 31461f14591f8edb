//! CANDIDE-3 (from the corpus, through `fat::import`) played with every
//! corpus `.fap` file (through `fap-codec`): the stream plays to the end and
//! the mouth region of the rendered frames moves where the FAPs say.

use std::path::{Path, PathBuf};

use facekit_render::{Camera, Image, RenderOptions, Renderer, Textures};
use fap_codec::text::read_fap_file;
use fat::{FaceModel, FapFrame, FeaturePoint};
use glam::Vec3;
use player::{DeformedFace, Engine, FapState, Step, Timeline};

use facekit_test_support::corpus::fap_files;

use crate::common::VecSource;

/// The corpus root with its `fap/` folder and CANDIDE-3 (skip or fail by
/// `facekit-test-support`'s rule; once found, a missing folder fails).
fn corpus(test: &str) -> Option<PathBuf> {
    let dir = facekit_test_support::corpus::root(test)?;
    facekit_test_support::corpus::folder(&dir, "fap");
    facekit_test_support::corpus::path(&dir, "faces/candide3/candide3-v3.1.6.wfm");
    Some(dir)
}

fn candide(dir: &Path) -> FaceModel {
    let rel = "faces/candide3/candide3-v3.1.6.wfm";
    let bytes = facekit_test_support::corpus::read(dir, rel);
    fat::import::candide3::import(&bytes, rel).unwrap()
}

/// Where feature point `g.i` is in `face` (world coordinates).
fn point(model: &FaceModel, face: &DeformedFace, g: u8, i: u8) -> Vec3 {
    match model.fdp.points[&FeaturePoint::new(g, i)] {
        fat::FeaturePointBinding::Vertex { mesh, vertex } => {
            face.mesh_world[mesh].transform_point3(face.meshes[mesh].positions[vertex as usize])
        }
        fat::FeaturePointBinding::Position(p) => p,
    }
}

fn source(path: &Path) -> (VecSource, u32) {
    let (header, frames): (_, Vec<FapFrame>) = read_fap_file(path).unwrap();
    let fps = header.fps.round().max(1.0) as u32;
    let n = frames.len() as i64;
    let duration = header.frame_time_us(n as u64);
    (VecSource::new(fps, Some(duration), frames), fps)
}

#[test]
fn candide3_plays_every_corpus_fap_file() {
    let Some(dir) = corpus("candide3_plays_every_corpus_fap_file") else {
        return;
    };
    let model = candide(&dir);
    let engine = Engine::new(&model).unwrap();
    let files = fap_files(&dir);
    let mut played = 0;
    for path in &files {
        let (src, fps) = source(path);
        let mut tl = Timeline::new(src, 10, 1).unwrap();
        let expected = tl.frame_count().unwrap();
        let mut out = engine.new_output();
        let mut frames = 0;
        let mut max_jaw = (0.0f32, FapState::default());
        loop {
            match tl.step().unwrap() {
                Step::Frame(f) => {
                    engine.evaluate(&f.state, &mut out);
                    assert!(
                        out.meshes[0].positions.iter().all(|p| p.is_finite()),
                        "{}: frame {} is not finite",
                        path.display(),
                        f.index
                    );
                    if f.state.fap(3) > max_jaw.0 {
                        max_jaw = (f.state.fap(3), f.state.clone());
                    }
                    frames += 1;
                }
                Step::Pending => unreachable!("a file source is never pending"),
                Step::End => break,
            }
        }
        assert_eq!(frames, expected, "{}", path.display());
        eprintln!(
            "{} at {fps} fps: {frames} frames, max open_jaw {}",
            path.display(),
            max_jaw.0
        );
        played += 1;
    }
    assert!(played >= 15, "only {played} .fap files were played");
}

/// The pixel box (x0, y0, x1, y1) that `points` project into, grown by
/// `grow` pixels.
fn pixel_box(
    camera: &Camera,
    o: &RenderOptions,
    points: &[Vec3],
    grow: f32,
) -> (u32, u32, u32, u32) {
    let tan = (camera.fov_y * 0.5).tan();
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for &p in points {
        let v = camera.view.transform_point3(p);
        let sx = (v.x / -v.z / (tan * camera.aspect) + 1.0) * 0.5 * o.width as f32;
        let sy = (1.0 - v.y / -v.z / tan) * 0.5 * o.height as f32;
        (x0, y0, x1, y1) = (x0.min(sx), y0.min(sy), x1.max(sx), y1.max(sy));
    }
    let clamp = |v: f32, n: u32| v.clamp(0.0, n as f32 - 1.0) as u32;
    (
        clamp(x0 - grow, o.width),
        clamp(y0 - grow, o.height),
        clamp(x1 + grow, o.width),
        clamp(y1 + grow, o.height),
    )
}

/// Mean absolute difference of the two images over a box.
fn box_diff(a: &Image, b: &Image, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> f32 {
    let mut sum = 0u64;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            sum += (0..3).map(|c| u64::from(p[c].abs_diff(q[c]))).sum::<u64>();
        }
    }
    sum as f32 / (((x1 - x0 + 1) * (y1 - y0 + 1) * 3) as f32)
}

#[test]
fn candide3_mouth_opens_where_open_jaw_says() {
    let Some(dir) = corpus("candide3_mouth_opens_where_open_jaw_says") else {
        return;
    };
    let model = candide(&dir);
    let engine = Engine::new(&model).unwrap();
    let renderer = Renderer::new(&model, &Textures::new());
    let o = RenderOptions {
        width: 160,
        height: 160,
        supersampling: 1,
        ..Default::default()
    };
    let neutral = engine.new_output();
    let camera = Camera::framing(&neutral, &o);
    let neutral_img = renderer.render(&neutral, &camera, &o);
    // The neutral frame from the stream's first frame of zeros renders the
    // same pixels as the neutral face (nothing moves by itself).
    assert_eq!(
        renderer.render(&engine.new_output(), &camera, &o),
        neutral_img
    );
    let mns = model.fapu().unwrap().mns0 / 1024.0;
    let mut checked = 0;
    for path in fap_files(&dir) {
        let (_, frames) = read_fap_file(&path).unwrap();
        // The source frame that opens the jaw most, with the state it leaves.
        let mut state = FapState::default();
        let mut best = (0.0f32, FapState::default());
        for f in &frames {
            state.apply(f);
            if state.fap(3) > best.0 {
                best = (state.fap(3), state.clone());
            }
        }
        if best.0 < 200.0 {
            continue;
        }
        let face = {
            let mut out = engine.new_output();
            engine.evaluate(&best.1, &mut out);
            out
        };
        // The chin (2.1) goes down with open_jaw, by its FAT: about the FAP
        // value in MNS.
        let drop = point(&model, &neutral, 2, 1).y - point(&model, &face, 2, 1).y;
        let img = renderer.render(&face, &camera, &o);
        let mouth: Vec<Vec3> = [(8, 1), (8, 2), (8, 3), (8, 4), (2, 1)]
            .iter()
            .flat_map(|&(g, i)| [point(&model, &neutral, g, i), point(&model, &face, g, i)])
            .collect();
        let forehead: Vec<Vec3> = [(11, 1), (4, 1), (4, 2)]
            .iter()
            .map(|&(g, i)| point(&model, &neutral, g, i))
            .collect();
        let m = box_diff(&neutral_img, &img, pixel_box(&camera, &o, &mouth, 2.0));
        let f = box_diff(&neutral_img, &img, pixel_box(&camera, &o, &forehead, 2.0));
        let name = path.display();
        let want = best.0 * mns;
        assert!(
            drop > 0.7 * want && drop < 1.3 * want,
            "{name}: open_jaw {} moves the chin down {drop}, expected about {want}",
            best.0
        );
        // In the image the mouth changes, far more than the forehead.
        assert!(
            m > 10.0 && m > 3.0 * f,
            "{name}: mouth region diff {m}, forehead {f}"
        );
        checked += 1;
    }
    assert!(checked >= 8, "only {checked} files open the jaw");
}
