//! The renderer's cost is bounded whatever the model (issue 15), and the
//! faster rasteriser (per-row spans, early depth test, each sample shaded
//! once) draws the same pixels as the renderer before it, kept in
//! `reference/` as it was.

mod reference;

use facekit_render::{
    Camera, DEFAULT_MAX_WORK, RenderError, RenderOptions, Renderer, Texture, Textures,
};
use fat::{FaceModel, Material, Mesh};
use glam::{Vec2, Vec3};
use player::{Engine, FapState};

/// A small linear congruential generator, so the random scenes are the same
/// on every run.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
}

fn mesh(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>, diffuse: [f32; 3]) -> Mesh {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    Mesh {
        // Mesh names are unique in a model.
        name: format!("mesh{n}"),
        positions,
        triangles,
        material: Material {
            diffuse,
            specular: [0.5, 0.5, 0.5],
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Renders `model`'s neutral face with the new renderer and the reference,
/// and asserts the two images are the same to the byte.
fn assert_same_as_before(model: &FaceModel, textures: &Textures, options: &RenderOptions) {
    let engine = Engine::new(model).unwrap();
    let face = engine.new_output();
    assert_same_as_before_with(model, textures, options, &Camera::framing(&face, options));
}

/// [`assert_same_as_before`] with a given camera.
fn assert_same_as_before_with(
    model: &FaceModel,
    textures: &Textures,
    options: &RenderOptions,
    camera: &Camera,
) {
    let engine = Engine::new(model).unwrap();
    let face = engine.new_output();
    let camera = *camera;
    let new = Renderer::new(model, textures).render(&face, &camera, options);
    let old = reference::render(model, textures, &face, &camera, options);
    assert_eq!((new.width, new.height), (old.width, old.height));
    let differ = new
        .rgb
        .chunks(3)
        .zip(old.rgb.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ from the old renderer's");
}

/// Overlapping quads at several depths, drawn in every order (nearest
/// first, last, in the middle), two of them crossing, with shared edges
/// and a textured one: every sample is covered several times.
fn overlapping_scene() -> FaceModel {
    let quad = |cx: f32, cy: f32, r: f32, z0: f32, z1: f32| {
        vec![
            Vec3::new(cx - r, cy - r, z0),
            Vec3::new(cx + r, cy - r, z0),
            Vec3::new(cx + r, cy + r, z1),
            Vec3::new(cx - r, cy + r, z1),
        ]
    };
    let quad_tris = vec![[0, 1, 2], [0, 2, 3]];
    let mut meshes = vec![
        mesh(
            quad(0.0, 0.0, 1.0, 0.5, 0.5),
            quad_tris.clone(),
            [0.9, 0.2, 0.2],
        ),
        mesh(
            quad(0.3, 0.2, 1.2, 0.0, 0.0),
            quad_tris.clone(),
            [0.2, 0.9, 0.2],
        ),
        // Tilted: crosses the two quads above.
        mesh(
            quad(-0.2, 0.1, 1.1, -0.4, 1.0),
            quad_tris.clone(),
            [0.2, 0.2, 0.9],
        ),
        mesh(
            quad(0.1, -0.1, 0.6, 0.8, 0.8),
            quad_tris.clone(),
            [0.9, 0.9, 0.2],
        ),
        mesh(
            quad(0.0, 0.0, 2.0, -1.0, -1.0),
            quad_tris.clone(),
            [0.5, 0.5, 0.5],
        ),
    ];
    let mut textured = mesh(quad(-0.5, -0.4, 0.5, 0.6, 0.6), quad_tris, [1.0, 1.0, 1.0]);
    textured.tex_coords = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(2.0, 0.0),
        Vec2::new(2.0, 2.0),
        Vec2::new(0.0, 2.0),
    ];
    textured.material.texture = Some("checker.png".into());
    meshes.push(textured);
    FaceModel {
        meshes,
        ..Default::default()
    }
}

fn checker() -> Textures {
    let mut rgba = Vec::new();
    for y in 0..4u8 {
        for x in 0..4u8 {
            let v = if (x + y) % 2 == 0 { 230 } else { 30 };
            rgba.extend([v, 255 - v, x * 60, 255]);
        }
    }
    Textures::from([(
        "checker.png".to_string(),
        Texture {
            width: 4,
            height: 4,
            rgba,
        },
    )])
}

#[test]
fn early_depth_shading_gives_the_old_pixels_on_overlapping_triangles() {
    let model = overlapping_scene();
    for ss in 1..=3 {
        for (w, h) in [(64, 64), (97, 61)] {
            let options = RenderOptions {
                width: w,
                height: h,
                supersampling: ss,
                ..Default::default()
            };
            assert_same_as_before(&model, &checker(), &options);
        }
    }
}

/// Random triangles of every kind: large ones across the view, slivers,
/// triangles smaller than a sample, near-degenerate ones, ones reaching far
/// outside the view, in both windings.
fn random_scene(seed: u64, n: usize) -> FaceModel {
    let mut rng = Lcg(seed);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..n {
        let v = positions.len() as u32;
        let c = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let size = match i % 4 {
            0 => 1e-3,
            1 => 0.05,
            2 => 0.5,
            _ => 3.0,
        };
        let mut p = [0; 3].map(|_| {
            c + Vec3::new(
                rng.range(-size, size),
                rng.range(-size, size),
                rng.range(-0.2, 0.2),
            )
        });
        if i % 7 == 3 {
            // A corner close to the camera (about 5 in front of the box):
            // screen coordinates tens of times the view's size.
            p[0].z = rng.range(4.0, 4.98);
        }
        if i % 5 == 0 {
            // A sliver: the third corner almost on the line of the others.
            p[2] = p[0].lerp(p[1], rng.next()) + Vec3::splat(rng.range(-1e-3, 1e-3));
        }
        positions.extend(p);
        triangles.push(if i % 2 == 0 {
            [v, v + 1, v + 2]
        } else {
            [v, v + 2, v + 1]
        });
    }
    FaceModel {
        meshes: vec![mesh(positions, triangles, [0.8, 0.6, 0.5])],
        ..Default::default()
    }
}

#[test]
fn random_triangles_give_the_old_pixels() {
    for seed in 1..=8 {
        let model = random_scene(seed, 300);
        for ss in [1, 2] {
            let options = RenderOptions {
                width: 80,
                height: 72,
                supersampling: ss,
                ..Default::default()
            };
            // The camera frames the -1..1 box, whatever the corners near it.
            let camera = Camera::framing_box(Vec3::splat(-1.0), Vec3::ONE, &options);
            assert_same_as_before_with(&model, &Textures::new(), &options, &camera);
        }
    }
}

/// The demo face at the command's size and margin, FNV-1a of its pixels,
/// as the renderer drew it before the budget and the deferred shading
/// (commit a5f7661, `facekit_demo::face()` of that commit). If only this
/// assertion fails, the demo face or the engine changed, not the renderer
/// (the comparison with the reference above it passed): re-pin.
///
/// Two values: `facekit_demo::face()` itself gives other vertex bits in a
/// debug build than in a release build (seen at a5f7661), so its pixels
/// differ by profile too.
const DEMO_384_FNV: u64 = if cfg!(debug_assertions) {
    0x17ab_0176_b3d1_7d62
} else {
    0x342f_1522_4ef2_cfc9
};

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

#[test]
fn the_demo_face_renders_as_before() {
    let model = facekit_demo::face();
    let options = RenderOptions {
        width: 384,
        height: 384,
        margin: 0.12,
        ..Default::default()
    };
    let engine = Engine::new(&model).unwrap();
    let neutral = engine.new_output();
    let camera = Camera::framing(&neutral, &options);
    let renderer = Renderer::new(&model, &Textures::new());
    let (image, stats) = renderer.render_with_stats(&neutral, &camera, &options);
    assert!(stats.complete && stats.supersampling == 2, "{stats:?}");
    let old = reference::render(&model, &Textures::new(), &neutral, &camera, &options);
    assert!(image == old, "the demo face's pixels changed");
    assert_eq!(
        fnv1a(&image.rgb),
        DEMO_384_FNV,
        "the neutral demo face no longer renders as pinned"
    );
    // Expressions and visemes too, with the neutral face's camera, at other
    // sizes and supersampling.
    for (i, ss) in [(1usize, 1u32), (3, 3), (5, 2)] {
        let mut state = FapState::default();
        state.expressions[i] = 1.0;
        state.visemes[i + 2] = 0.7;
        state.set_fap(3, 300.0).unwrap();
        state.set_fap(48, 20_000.0).unwrap();
        let mut face = engine.new_output();
        engine.evaluate(&state, &mut face);
        let options = RenderOptions {
            width: 150,
            height: 170,
            supersampling: ss,
            ..options.clone()
        };
        let camera = Camera::framing(&neutral, &options);
        let new = renderer.render(&face, &camera, &options);
        let old = reference::render(&model, &Textures::new(), &face, &camera, &options);
        assert!(new == old, "expression {i} at supersampling {ss} changed");
    }
}

/// `n` copies of a quad as large as the view, nearest last, so that the
/// old renderer shaded every sample again for every layer.
fn stack(n: u32) -> FaceModel {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..n {
        let z = i as f32 / n as f32;
        let v = positions.len() as u32;
        positions.extend([
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(-1.0, 1.0, z),
        ]);
        triangles.extend([[v, v + 1, v + 2], [v, v + 2, v + 3]]);
    }
    FaceModel {
        meshes: vec![mesh(positions, triangles, [0.7, 0.7, 0.7])],
        ..Default::default()
    }
}

#[test]
fn a_model_beyond_the_budget_degrades_then_fails_with_a_typed_error() {
    // 64 x 64 pixels, supersampling 2: 16,384 samples a layer.
    let options = |max_work| RenderOptions {
        width: 64,
        height: 64,
        supersampling: 2,
        max_work,
        ..Default::default()
    };
    let model = stack(40);
    let engine = Engine::new(&model).unwrap();
    let face = engine.new_output();
    let renderer = Renderer::new(&model, &Textures::new());
    let camera = Camera::framing(&face, &options(DEFAULT_MAX_WORK));

    // Within the default budget: drawn whole, as asked.
    let (full, stats) = renderer.render_with_stats(&face, &camera, &options(DEFAULT_MAX_WORK));
    // (At supersampling 2 this costs about 465,000 units, at 1 about
    // 120,000.)
    assert!(stats.complete && stats.supersampling == 2 && stats.passes == 1);
    // Each covered sample is shaded once, not once for each of 80 layers.
    assert!(stats.shaded <= 128 * 128, "{stats:?}");
    let old = reference::render(
        &model,
        &Textures::new(),
        &face,
        &camera,
        &options(DEFAULT_MAX_WORK),
    );
    assert!(full == old);

    // 80 layers x 16,384 samples do not fit 300,000 units; at one sample a
    // pixel (4,096 a layer) they do: the render lowers the supersampling.
    let (low, stats) = renderer.render_with_stats(&face, &camera, &options(300_000));
    assert!(stats.complete, "{stats:?}");
    assert_eq!(stats.supersampling, 1);
    assert!(stats.work <= u64::from(stats.passes) * 300_000, "{stats:?}");
    let one = RenderOptions {
        supersampling: 1,
        ..options(DEFAULT_MAX_WORK)
    };
    assert!(
        low == renderer.render(&face, &camera, &one),
        "the same as asking for 1"
    );

    // 60,000 units do not hold it even at one sample a pixel: try_render
    // fails with the typed error, render leaves out the layers past the
    // budget, and neither did more than the budget at each level tried.
    let tight = options(60_000);
    match renderer.try_render(&face, &camera, &tight) {
        Err(RenderError::WorkBudget { max_work, work }) => {
            assert_eq!(max_work, 60_000);
            assert!(work <= 2 * 60_000, "{work}");
        }
        other => panic!("expected RenderError::WorkBudget, got {other:?}"),
    }
    let (partial, stats) = renderer.render_with_stats(&face, &camera, &tight);
    assert!(!stats.complete && stats.supersampling == 1, "{stats:?}");
    assert!(stats.work <= u64::from(stats.passes) * 60_000, "{stats:?}");
    assert!(stats.passes <= 2, "{stats:?}");
    assert_eq!((partial.width, partial.height), (64, 64));
}

/// A grid of `n` x `n` quads over the unit square, gently curved.
fn grid(n: u32) -> FaceModel {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                i as f32 / n as f32 * 2.0 - 1.0,
                j as f32 / n as f32 * 2.0 - 1.0,
            );
            positions.push(Vec3::new(x, y, 0.3 * (1.0 - x * x) * (1.0 - y * y)));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let v = j * (n + 1) + i;
            triangles.push([v, v + 1, v + n + 2]);
            triangles.push([v, v + n + 2, v + n + 1]);
        }
    }
    FaceModel {
        meshes: vec![mesh(positions, triangles, [0.8, 0.7, 0.6])],
        ..Default::default()
    }
}

#[test]
fn a_dense_grid_over_the_view_renders_whole_within_the_budget() {
    // 180,000 triangles over 384 x 384 pixels at supersampling 2: most are
    // smaller than a sample.
    let model = grid(300);
    let engine = Engine::new(&model).unwrap();
    let face = engine.new_output();
    let options = RenderOptions {
        width: 384,
        height: 384,
        margin: 0.12,
        ..Default::default()
    };
    let camera = Camera::framing(&face, &options);
    let renderer = Renderer::new(&model, &Textures::new());
    let (image, stats) = renderer.render_with_stats(&face, &camera, &options);
    assert!(
        stats.complete && stats.supersampling == 2 && stats.passes == 1,
        "{stats:?}"
    );
    assert_eq!(stats.triangles, 180_000);
    // A step a triangle, and about one a sample plus a row's: the work
    // follows the triangles and the samples, not the triangles' boxes.
    let samples = 768 * 768;
    assert!(stats.work <= stats.triangles + 4 * samples, "{stats:?}");
    assert!(stats.shaded <= samples, "{stats:?}");
    let old = reference::render(&model, &Textures::new(), &face, &camera, &options);
    assert!(image == old);
}

#[test]
fn triangles_that_cover_no_sample_centre_cost_one_step() {
    // 10,000 triangles each inside one sample, between the centres: at 32 x
    // 32 pixels and supersampling 1 a sample is 2/32 of the view.
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let step = 2.0 / 32.0;
    for i in 0..10_000u32 {
        let (col, row) = (i % 30 + 1, i / 30 % 30 + 1);
        // Sample (col, row) spans x in -1 + col * step .. + step; keep to
        // its first quarter, away from its centre.
        let x = -1.0 + col as f32 * step + 0.05 * step;
        let y = 1.0 - row as f32 * step - 0.05 * step;
        let v = positions.len() as u32;
        positions.extend([
            Vec3::new(x, y, 0.0),
            Vec3::new(x + 0.2 * step, y, 0.0),
            Vec3::new(x, y - 0.2 * step, 0.0),
        ]);
        triangles.push([v, v + 1, v + 2]);
    }
    let mut model = FaceModel {
        meshes: vec![mesh(positions, triangles, [0.9, 0.9, 0.9])],
        ..Default::default()
    };
    // Two invisible corners pin the framing to exactly -1..1.
    model.meshes.push(mesh(
        vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0)],
        vec![],
        [0.0; 3],
    ));
    let engine = Engine::new(&model).unwrap();
    let face = engine.new_output();
    let options = RenderOptions {
        width: 32,
        height: 32,
        supersampling: 1,
        margin: 0.0,
        ..Default::default()
    };
    let camera = Camera::framing(&face, &options);
    let renderer = Renderer::new(&model, &Textures::new());
    let (image, stats) = renderer.render_with_stats(&face, &camera, &options);
    assert!(stats.complete, "{stats:?}");
    assert_eq!(stats.rasterised, 0, "{stats:?}");
    assert_eq!(stats.work, 10_000, "one step a triangle: {stats:?}");
    assert_eq!(stats.shaded, 0);
    assert!(image.rgb.chunks(3).all(|p| p == options.background));
}

#[test]
fn animations_stop_at_the_first_frame_beyond_the_budget() {
    let model = stack(40);
    let engine = Engine::new(&model).unwrap();
    let renderer = Renderer::new(&model, &Textures::new());
    let options = RenderOptions {
        width: 32,
        height: 32,
        ..Default::default()
    };
    let camera = Camera::framing(&engine.new_output(), &options);
    let states = vec![FapState::default(); 3];
    // Within the budget, try_render_states hands out what render gives.
    let mut frames = Vec::new();
    renderer
        .try_render_states(&engine, &states, &camera, &options, &mut |i, img| {
            frames.push((i, img));
            Ok::<_, RenderError>(())
        })
        .unwrap();
    let one = renderer.render(&engine.new_output(), &camera, &options);
    assert_eq!(frames.len(), 3);
    assert!(
        frames
            .iter()
            .enumerate()
            .all(|(n, (i, img))| *i == n && *img == one)
    );
    // Beyond it, the first frame fails with the typed error.
    let tight = RenderOptions {
        max_work: 1_000,
        ..options
    };
    let mut handed = 0;
    let err = renderer
        .try_render_states(&engine, &states, &camera, &tight, &mut |_, _| {
            handed += 1;
            Ok::<_, RenderError>(())
        })
        .unwrap_err();
    assert!(
        matches!(
            err,
            RenderError::WorkBudget {
                max_work: 1_000,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(handed, 0);
}
