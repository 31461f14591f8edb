//! facekit-render's integration tests. The software renderer:
//! deterministic, z-buffered, follows the mesh.

use facekit_render::{Camera, Image, RenderOptions, Renderer, Texture, Textures, contact_sheet};
use fat::{FaceAnimationTable, FaceModel, FatTarget, Material, Mesh, MeshTable};
use glam::{Vec2, Vec3};
use player::{DeformedFace, Engine, FapState};

fn eval(engine: &Engine, state: &FapState) -> DeformedFace {
    let mut out = engine.new_output();
    engine.evaluate(state, &mut out);
    out
}

/// A triangle near the middle of a framing quad far behind it; FAP 3 at
/// 100 moves the triangle 1 unit to the right.
fn scene() -> fat::FaceModel {
    let triangle = Mesh {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        triangles: vec![[0, 1, 2]],
        material: Material {
            diffuse: [1.0, 0.2, 0.2],
            ..Default::default()
        },
        ..Default::default()
    };
    // The grey back quad frames the camera (-4..4).
    let quad = Mesh {
        name: "backdrop".into(),
        positions: vec![
            Vec3::new(-4.0, -4.0, -1.0),
            Vec3::new(4.0, -4.0, -1.0),
            Vec3::new(4.0, 4.0, -1.0),
            Vec3::new(-4.0, 4.0, -1.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    };
    // open_jaw over 0..100 moves the three corners by +x, linearly.
    let right = FaceAnimationTable {
        target: FatTarget::LowLevel(3),
        meshes: vec![MeshTable {
            mesh: 0,
            borders: vec![0.0, 100.0],
            vertices: vec![0, 1, 2],
            displacements: [[Vec3::ZERO; 3], [Vec3::X; 3]].concat(),
        }],
        transforms: vec![],
    };
    FaceModel {
        name: "test".into(),
        meshes: vec![triangle, quad],
        fats: vec![right],
        ..Default::default()
    }
}

fn options() -> RenderOptions {
    RenderOptions {
        width: 80,
        height: 80,
        supersampling: 2,
        ..Default::default()
    }
}

fn render(engine: &Engine, renderer: &Renderer, camera: &Camera, fap3: f32) -> Image {
    let mut s = FapState::default();
    s.set_fap(3, fap3).unwrap();
    renderer.render(&eval(engine, &s), camera, &options())
}

fn is_red([r, g, _]: [u8; 3]) -> bool {
    u32::from(r) > 2 * u32::from(g).max(1) && r > 60
}

/// Mean x of the pixels that are redder than the back quad.
fn red_centroid(img: &Image) -> f32 {
    let (mut sum, mut n) = (0.0, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            if is_red(img.pixel(x, y)) {
                sum += x as f32;
                n += 1.0;
            }
        }
    }
    assert!(n > 20.0, "the triangle is visible ({n} pixels)");
    sum / n
}

#[test]
fn rendering_is_deterministic() {
    let m = scene();
    let e = Engine::new(&m).unwrap();
    let r = Renderer::new(&m, &Textures::new());
    let cam = Camera::framing(&e.new_output(), &options());
    let a = render(&e, &r, &cam, 37.0);
    let b = render(&e, &r, &cam, 37.0);
    assert_eq!(a, b);
    assert_eq!(a.to_png().unwrap(), b.to_png().unwrap());
}

#[test]
fn a_moved_triangle_moves_in_the_image() {
    let m = scene();
    let e = Engine::new(&m).unwrap();
    let r = Renderer::new(&m, &Textures::new());
    let cam = Camera::framing(&e.new_output(), &options());
    let still = red_centroid(&render(&e, &r, &cam, 0.0));
    let moved = red_centroid(&render(&e, &r, &cam, 100.0));
    // The quad spans 8 units over roughly 80 pixels: 1 unit is about 9 px.
    assert!((39.0..41.0).contains(&still), "centred: {still}");
    assert!(
        moved - still > 7.0 && moved - still < 11.0,
        "{still} -> {moved}"
    );
}

/// Red pixels of `m` (the scene's triangle) framed by its own neutral face.
fn red_pixels(m: &FaceModel) -> usize {
    let e = Engine::new(m).unwrap();
    let r = Renderer::new(m, &Textures::new());
    let cam = Camera::framing(&e.new_output(), &options());
    let img = render(&e, &r, &cam, 0.0);
    (0..img.height)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .filter(|&(x, y)| is_red(img.pixel(x, y)))
        .count()
}

/// VRML's `solid TRUE`: a triangle seen from behind is not drawn; a mesh
/// that is not solid shows both sides; under a mirroring transform the
/// front is still the side the triangle winds counter-clockwise on in the
/// mesh's own coordinates (glTF: a negative determinant flips the winding).
#[test]
fn a_solid_mesh_hides_the_triangles_it_shows_from_behind() {
    let with = |solid: bool, reversed: bool, mirrored: bool| {
        let mut m = scene();
        m.meshes[0].solid = solid;
        if reversed {
            m.meshes[0].triangles = vec![[0, 2, 1]];
        }
        if mirrored {
            m.transforms.push(fat::Transform {
                name: "mirror".into(),
                scale: Vec3::new(-1.0, 1.0, 1.0),
                ..Default::default()
            });
            m.meshes[0].parent = Some(0);
        }
        red_pixels(&m)
    };
    let front = with(true, false, false);
    assert!(front > 100, "the front face is drawn: {front} pixels");
    assert_eq!(
        with(true, true, false),
        0,
        "a solid mesh's back face is not drawn"
    );
    assert_eq!(
        with(false, true, false),
        front,
        "both sides of a mesh that is not solid"
    );
    assert_eq!(with(false, false, false), front);
    // Mirrored, the written winding is clockwise on screen yet faces out
    // (visibility is decided in the mesh's own coordinates).
    assert_eq!(
        with(true, false, true),
        front,
        "a mirrored front face is drawn"
    );
    assert_eq!(with(true, true, true), 0, "a mirrored back face is not");
}

#[test]
fn the_nearer_surface_wins_whatever_the_order() {
    // The triangle is drawn before the quad behind it, yet stays visible;
    // pushing it behind the quad (z = -2) hides it.
    let mut m = scene();
    let e = Engine::new(&m).unwrap();
    let r = Renderer::new(&m, &Textures::new());
    let cam = Camera::framing(&e.new_output(), &options());
    let front = render(&e, &r, &cam, 0.0);
    assert!(is_red(front.pixel(40, 42)), "{:?}", front.pixel(40, 42));
    for p in &mut m.meshes[0].positions {
        p.z = -2.0;
    }
    let e = Engine::new(&m).unwrap();
    let back = r.render(&eval(&e, &FapState::default()), &cam, &options());
    assert!(
        !is_red(back.pixel(40, 42)),
        "hidden behind the quad: {:?}",
        back.pixel(40, 42)
    );
}

#[test]
fn shading_follows_the_normals() {
    // A patch facing the camera is brighter than the same patch turned
    // away to grazing light.
    let m = scene();
    let e = Engine::new(&m).unwrap();
    let r = Renderer::new(&m, &Textures::new());
    let cam = Camera::framing(&e.new_output(), &options());
    let mut face = eval(&e, &FapState::default());
    let lit = r.render(&face, &cam, &options()).pixel(40, 42);
    for n in &mut face.meshes[0].normals {
        *n = Vec3::new(1.0, 0.0, 0.05).normalize();
    }
    let grazing = r.render(&face, &cam, &options()).pixel(40, 42);
    assert!(lit[0] > grazing[0] + 40, "{lit:?} vs {grazing:?}");
}

fn png_bytes(w: u32, h: u32, rgb: &[u8]) -> Vec<u8> {
    Image {
        width: w,
        height: h,
        rgb: rgb.to_vec(),
    }
    .to_png()
    .unwrap()
}

#[test]
fn textures_are_sampled() {
    // A 2 x 1 texture: green on the left, blue on the right. The triangle's
    // texture coordinates all sit in the blue half.
    let mut m = scene();
    for mesh in &mut m.meshes {
        mesh.material = Material {
            diffuse: [1.0; 3],
            texture: Some("skin.png".into()),
            ..Default::default()
        };
        mesh.tex_coords = vec![Vec2::new(0.25, 0.5), Vec2::new(0.75, 0.5)];
    }
    m.meshes[0].tex_triangles = vec![[1, 1, 1]];
    m.meshes[1].tex_triangles = vec![[0, 0, 0], [0, 0, 0]];
    let tex = Texture::decode("skin.png", &png_bytes(2, 1, &[0, 255, 0, 0, 0, 255])).unwrap();
    assert_eq!(tex.rgba, [0, 255, 0, 255, 0, 0, 255, 255]);
    let textures = Textures::from([("skin.png".to_string(), tex)]);
    let e = Engine::new(&m).unwrap();
    let r = Renderer::new(&m, &textures);
    assert!(r.missing_textures().is_empty());
    let img = r.render(
        &e.new_output(),
        &Camera::framing(&e.new_output(), &options()),
        &options(),
    );
    let [r0, g0, b0] = img.pixel(40, 42);
    assert!(
        b0 > 100 && g0 < 30 && r0 < 30,
        "blue triangle: {:?}",
        [r0, g0, b0]
    );
    let [r1, g1, b1] = img.pixel(5, 5);
    assert!(
        g1 > 60 && b1 < 30 && r1 < 30,
        "green quad: {:?}",
        [r1, g1, b1]
    );
    // Without the texture the material's white shows, and the name is reported.
    let r = Renderer::new(&m, &Textures::new());
    assert_eq!(r.missing_textures(), ["skin.png"]);
}

#[test]
fn bad_texture_bytes_are_an_error() {
    let err = Texture::decode("eye.png", b"not a png")
        .unwrap_err()
        .to_string();
    assert!(err.contains("eye.png"), "{err}");
}

#[test]
fn contact_sheets_lay_frames_in_a_grid() {
    let frames: Vec<Image> = (0..5)
        .map(|i| Image::filled(4, 3, [i * 40, 0, 0]))
        .collect();
    let sheet = contact_sheet(&frames, 2, 1, [9, 9, 9]).unwrap();
    assert_eq!((sheet.width, sheet.height), (2 * 4 + 3, 3 * 3 + 4));
    assert_eq!(sheet.pixel(0, 0), [9, 9, 9]);
    assert_eq!(sheet.pixel(1, 1), [0, 0, 0]);
    assert_eq!(sheet.pixel(6, 1), [40, 0, 0]);
    assert_eq!(sheet.pixel(1, 5), [80, 0, 0]);
    assert_eq!(sheet.pixel(1, 9), [160, 0, 0]);
    assert_eq!(sheet.pixel(6, 9), [9, 9, 9], "the sixth cell stays empty");
    let odd = vec![Image::filled(4, 3, [0; 3]), Image::filled(3, 3, [0; 3])];
    assert!(contact_sheet(&odd, 2, 1, [0; 3]).is_err());
    assert!(contact_sheet(&[], 2, 1, [0; 3]).is_err());
}

#[test]
fn oversized_requests_are_clamped() {
    let m = scene();
    let e = Engine::new(&m).unwrap();
    let r = Renderer::new(&m, &Textures::new());
    let o = RenderOptions {
        width: 100_000,
        height: 0,
        supersampling: 9,
        ..Default::default()
    };
    let face = e.new_output();
    let img = r.render(&face, &Camera::framing(&face, &o), &o);
    assert_eq!((img.width, img.height), (facekit_render::MAX_IMAGE_SIDE, 1));
    assert_eq!(img.rgb.len(), img.width as usize * 3);
}

/// The renderer takes models that were never validated: a triangle that
/// points past its mesh's vertices is skipped, never indexed.
#[test]
fn an_unvalidated_model_with_bad_indices_renders_without_panicking() {
    let model = fat::FaceModel {
        meshes: vec![fat::Mesh {
            positions: vec![
                glam::Vec3::new(-1.0, -1.0, 0.0),
                glam::Vec3::new(1.0, -1.0, 0.0),
                glam::Vec3::new(0.0, 1.0, 0.0),
            ],
            // One good triangle, one past the end, texture indices past the end.
            triangles: vec![[0, 1, 2], [0, 1, 99]],
            tex_triangles: vec![[0, 1, 7], [0, 0, 0]],
            ..Default::default()
        }],
        ..Default::default()
    };
    assert!(model.validate().is_err(), "the model is broken on purpose");
    // The engine refuses it, so build the deformed face by hand.
    let mut mesh = player::DeformedMesh::default();
    mesh.positions = model.meshes[0].positions.clone();
    mesh.normals = vec![glam::Vec3::Z; 3];
    let face = player::DeformedFace {
        meshes: vec![mesh],
        transforms: vec![],
        mesh_world: vec![glam::Mat4::IDENTITY],
        head: glam::Mat4::IDENTITY,
    };
    let renderer = facekit_render::Renderer::new(&model, &Default::default());
    let options = facekit_render::RenderOptions {
        width: 32,
        height: 32,
        ..Default::default()
    };
    let camera = facekit_render::Camera::framing(&face, &options);
    let image = renderer.render(&face, &camera, &options);
    let background = options.background;
    let drawn = image
        .rgb
        .chunks_exact(3)
        .filter(|p| *p != background)
        .count();
    assert!(drawn > 0, "the good triangle is drawn");
}

/// Textures come through the `image` crate: JPEG, BMP and GIF decode like PNG.
#[test]
fn jpeg_bmp_and_gif_textures_decode() {
    let img = image::RgbImage::from_fn(8, 4, |x, _| image::Rgb([x as u8 * 30, 200, 10]));
    for format in [
        image::ImageFormat::Png,
        image::ImageFormat::Jpeg,
        image::ImageFormat::Bmp,
        image::ImageFormat::Gif,
    ] {
        let mut bytes = Vec::new();
        image::DynamicImage::ImageRgb8(img.clone())
            .write_to(&mut std::io::Cursor::new(&mut bytes), format)
            .unwrap();
        let t = Texture::decode("t", &bytes).unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert_eq!(
            (t.width, t.height, t.rgba.len()),
            (8, 4, 8 * 4 * 4),
            "{format:?}"
        );
        // The green channel survives every codec (JPEG within its loss).
        assert!(
            t.rgba.chunks_exact(4).all(|p| p[1].abs_diff(200) < 24),
            "{format:?}"
        );
    }
    assert!(Texture::decode("t", b"not an image").is_err());
}
