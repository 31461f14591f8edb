//! A headless, deterministic software renderer for frames and contact sheets.
//!
//! A z-buffered triangle rasteriser with per-pixel (Phong-interpolated)
//! shading from the deformed normals, perspective-correct texture
//! coordinates and bilinear texture filtering. Everything runs on one
//! thread in a fixed order, so the same frame gives the same pixels, and
//! the PNG bytes are the same too. Surfaces are lit from both sides (a
//! triangle seen from behind shows its lit back) and drawn opaque: material
//! transparency is not rendered.
//!
//! The renderer does no file I/O: textures come in as bytes (decode them
//! with [`Texture::decode`]), and [`Image::to_png`] returns the encoded
//! bytes. Writing files, atomically, is the caller's job (the `facekit`
//! command does it).
//!
//! ```
//! use fat::{FaceModel, Mesh};
//! use glam::Vec3;
//! use facekit_render::{Camera, RenderOptions, Renderer};
//! use player::{Engine, FapState};
//!
//! let model = FaceModel {
//!     meshes: vec![Mesh {
//!         positions: vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
//!         triangles: vec![[0, 1, 2]],
//!         ..Default::default()
//!     }],
//!     ..Default::default()
//! };
//! let engine = Engine::new(&model)?;
//! let face = engine.new_output();
//! let renderer = Renderer::new(&model, &Default::default());
//! let options = RenderOptions { width: 64, height: 64, ..Default::default() };
//! let camera = Camera::framing(&face, &options);
//! let image = renderer.render(&face, &camera, &options);
//! let png = image.to_png()?;
//! assert_eq!(&png[1..4], b"PNG");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::collections::BTreeMap;

use fat::FaceModel;
use glam::{Mat4, Vec2, Vec3};

use player::{DeformedFace, Engine, FapState, Threads};

/// Why an image could not be decoded, encoded or assembled.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A texture's bytes could not be decoded.
    #[error("texture {name:?} is not an image we can read (PNG, JPEG, BMP, GIF)")]
    Texture {
        /// The texture.
        name: String,
        /// The decoder's error.
        #[source]
        source: Box<image::ImageError>,
    },
    /// A texture's size is zero or beyond 16,384 pixels a side.
    #[error("texture {name:?} is {width} x {height} pixels, not a usable size")]
    TextureSize {
        /// The texture.
        name: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// Encoding a PNG failed.
    #[error("PNG encoding failed")]
    Encode(#[from] png::EncodingError),
    /// The frames of a contact sheet differ in size, or there are none.
    #[error("contact sheet: {0}")]
    ContactSheet(String),
}

/// A decoded texture: 8-bit RGBA, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels of four bytes (red, green, blue, alpha).
    pub rgba: Vec<u8>,
}

/// Largest texture side accepted, so a hostile PNG header cannot make us
/// allocate without bound (the png crate also caps its own allocations).
const MAX_TEXTURE_SIDE: u32 = 16_384;

impl Texture {
    /// Decodes an image file's bytes (PNG, JPEG, BMP or GIF, told apart by
    /// their signature; any colour type and depth) into RGBA8. `name` is what
    /// errors call the texture.
    pub fn decode(name: &str, bytes: &[u8]) -> Result<Texture, RenderError> {
        let err = |source: image::ImageError| RenderError::Texture {
            name: name.to_string(),
            source: Box::new(source),
        };
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| err(image::ImageError::IoError(e)))?;
        let (w, h) = reader.into_dimensions().map_err(err)?;
        if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
            return Err(RenderError::TextureSize {
                name: name.to_string(),
                width: w,
                height: h,
            });
        }
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| err(image::ImageError::IoError(e)))?;
        // The header was checked above; the limit keeps a lying header from
        // allocating more than the largest texture we take.
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        reader.limits(limits);
        let rgba = reader.decode().map_err(err)?.into_rgba8();
        Ok(Texture {
            width: rgba.width(),
            height: rgba.height(),
            rgba: rgba.into_raw(),
        })
    }

    /// Bilinear sample at VRML texture coordinates (origin bottom-left,
    /// repeating), as linear 0..1 RGB.
    fn sample(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as f32, self.height as f32);
        let x = uv.x.rem_euclid(1.0) * w - 0.5;
        let y = (1.0 - uv.y.rem_euclid(1.0)) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |v: f32, n: u32| (v as i64).rem_euclid(i64::from(n)) as usize;
        let texel = |xi: f32, yi: f32| {
            let i = (wrap(yi, self.height) * self.width as usize + wrap(xi, self.width)) * 4;
            Vec3::new(
                f32::from(self.rgba[i]),
                f32::from(self.rgba[i + 1]),
                f32::from(self.rgba[i + 2]),
            ) / 255.0
        };
        let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1.0, y0) * fx;
        let bottom = texel(x0, y0 + 1.0) * (1.0 - fx) + texel(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// Textures by the name a material gives (`Material::texture`).
pub type Textures = BTreeMap<String, Texture>;

/// An 8-bit RGB image, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels of three bytes (red, green, blue).
    pub rgb: Vec<u8>,
}

impl Image {
    /// An image filled with one colour.
    pub fn filled(width: u32, height: u32, rgb: [u8; 3]) -> Image {
        Image {
            width,
            height,
            rgb: rgb.repeat((width * height) as usize),
        }
    }

    /// The pixel at (`x`, `y`), `y` down from the top.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The image as PNG bytes (8-bit RGB, no metadata, so the bytes depend
    /// on the pixels only).
    pub fn to_png(&self) -> Result<Vec<u8>, RenderError> {
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(RenderError::Encode)?;
            w.write_image_data(&self.rgb).map_err(RenderError::Encode)?;
            w.finish().map_err(RenderError::Encode)?;
        }
        Ok(bytes)
    }
}

/// Largest image side rendered; larger requests are clamped to it, so a
/// typo in a size cannot ask for unbounded memory.
pub const MAX_IMAGE_SIDE: u32 = 8_192;

/// Most samples one render holds (16 bytes each): supersampling is lowered
/// for images so large that it would need more.
const MAX_SAMPLES: u64 = 1 << 26;

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image size in pixels, 1 ..= [`MAX_IMAGE_SIDE`] each (clamped).
    pub width: u32,
    /// Image height in pixels (see `width`).
    pub height: u32,
    /// RGB colour of the pixels no triangle covers.
    pub background: [u8; 3],
    /// Vertical field of view in radians.
    pub fov_y: f32,
    /// Extra room around the framed bounding box, as a fraction of its size.
    pub margin: f32,
    /// Samples per pixel along each axis, 1 ..= 4 (2 = 4 samples a pixel);
    /// the samples are averaged, which smooths edges. Lowered for images
    /// too large to hold that many samples.
    pub supersampling: u32,
    /// Direction toward the key light, in camera space (+z toward the
    /// viewer); a dimmer fill light comes from the camera.
    pub light: Vec3,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 512,
            height: 512,
            background: [40, 44, 52],
            fov_y: 30f32.to_radians(),
            margin: 0.08,
            supersampling: 2,
            light: Vec3::new(-0.4, 0.5, 1.0),
        }
    }
}

/// A perspective camera looking along -z (at the face, which looks along +z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World to camera.
    pub view: Mat4,
    /// Vertical field of view in radians.
    pub fov_y: f32,
    /// Width / height.
    pub aspect: f32,
}

impl Camera {
    /// A camera in front of the face that frames the bounding box of `face`
    /// (world coordinates) with `options.margin` to spare. Frame a whole
    /// animation with the neutral face (or [`Camera::framing_box`] over all
    /// frames) so the camera does not move from frame to frame.
    pub fn framing(face: &DeformedFace, options: &RenderOptions) -> Camera {
        let (min, max) = bounding_box(face);
        Camera::framing_box(min, max, options)
    }

    /// A front camera framing the box `min`..`max`.
    pub fn framing_box(min: Vec3, max: Vec3, options: &RenderOptions) -> Camera {
        let aspect = options.width.clamp(1, MAX_IMAGE_SIDE) as f32
            / options.height.clamp(1, MAX_IMAGE_SIDE) as f32;
        let (min, max) = if min.x <= max.x {
            (min, max)
        } else {
            (Vec3::splat(-1.0), Vec3::ONE)
        };
        let centre = (min + max) * 0.5;
        let size = (max - min).max(Vec3::splat(1e-6));
        let half_h = (size.y * 0.5).max(size.x * 0.5 / aspect) * (1.0 + options.margin);
        let distance = half_h / (options.fov_y * 0.5).tan();
        let eye = Vec3::new(centre.x, centre.y, max.z + distance);
        Camera {
            // Straight down -z with +y up: the view is a translation.
            view: Mat4::from_translation(-eye),
            fov_y: options.fov_y,
            aspect,
        }
    }
}

/// The world-space bounding box of every mesh of `face`.
pub fn bounding_box(face: &DeformedFace) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for (i, m) in face.meshes.iter().enumerate() {
        let w = face.mesh_world[i];
        for &p in &m.positions {
            let p = w.transform_point3(p);
            min = min.min(p);
            max = max.max(p);
        }
    }
    (min, max)
}

struct MeshLook {
    triangles: Vec<[u32; 3]>,
    tex_triangles: Vec<[u32; 3]>,
    tex_coords: Vec<Vec2>,
    diffuse: Vec3,
    specular: Vec3,
    emissive: Vec3,
    ambient: f32,
    shininess: f32,
    texture: Option<usize>,
}

/// Renders [`DeformedFace`]s of one model.
pub struct Renderer {
    meshes: Vec<MeshLook>,
    textures: Vec<Texture>,
    missing: Vec<String>,
}

impl Renderer {
    /// A renderer for `model`, with the decoded textures its materials
    /// name. A material whose texture is not in `textures` renders in its
    /// diffuse colour (see [`Renderer::missing_textures`]).
    pub fn new(model: &FaceModel, textures: &Textures) -> Renderer {
        let mut used: Vec<Texture> = Vec::new();
        let mut index: BTreeMap<&str, usize> = BTreeMap::new();
        let mut missing = Vec::new();
        let meshes = model
            .meshes
            .iter()
            .map(|m| {
                let mat = &m.material;
                let texture = mat.texture.as_deref().and_then(|name| {
                    if let Some(&i) = index.get(name) {
                        return Some(i);
                    }
                    match textures.get(name) {
                        Some(t) if !m.tex_coords.is_empty() => {
                            used.push(t.clone());
                            index.insert(name, used.len() - 1);
                            Some(used.len() - 1)
                        }
                        Some(_) => None,
                        None => {
                            if !missing.iter().any(|n| n == name) {
                                missing.push(name.to_string());
                            }
                            None
                        }
                    }
                });
                let n_uv = m.tex_coords.len() as u32;
                let tex_triangles = if m.tex_triangles.len() == m.triangles.len() {
                    m.tex_triangles.clone()
                } else {
                    m.triangles.clone()
                };
                // Coordinates that point past the list would be a broken
                // model; such triangles are drawn untextured.
                let tex_triangles = tex_triangles
                    .into_iter()
                    .map(|t| {
                        if t.iter().all(|&i| i < n_uv) {
                            t
                        } else {
                            [u32::MAX; 3]
                        }
                    })
                    .collect();
                MeshLook {
                    triangles: m.triangles.clone(),
                    tex_triangles,
                    tex_coords: m.tex_coords.clone(),
                    diffuse: Vec3::from(mat.diffuse),
                    specular: Vec3::from(mat.specular),
                    emissive: Vec3::from(mat.emissive),
                    ambient: mat.ambient_intensity,
                    shininess: mat.shininess,
                    texture,
                }
            })
            .collect();
        Renderer {
            meshes,
            textures: used,
            missing,
        }
    }

    /// Renders the face at each of `states`, on every core when the
    /// `parallel` feature is on (the default), and hands the images to `done`
    /// in order. Each image is the one [`Renderer::render`] gives for that
    /// state (same pixels on one thread or many); at most a few batches of
    /// images are held at once, so memory does not grow with the animation.
    pub fn render_states<E>(
        &self,
        engine: &Engine,
        states: &[FapState],
        camera: &Camera,
        options: &RenderOptions,
        done: &mut dyn FnMut(usize, Image) -> Result<(), E>,
    ) -> Result<(), E> {
        let image = |out: &mut DeformedFace, state: &FapState| {
            engine.evaluate_with(state, out, Threads::Single);
            self.render(out, camera, options)
        };
        #[cfg(feature = "parallel")]
        let batch = rayon::current_num_threads().clamp(1, 64) * 2;
        #[cfg(not(feature = "parallel"))]
        let batch = 1;
        for (b, chunk) in states.chunks(batch).enumerate() {
            #[cfg(feature = "parallel")]
            let images: Vec<Image> = {
                use rayon::prelude::*;
                chunk
                    .par_iter()
                    .map_init(|| engine.new_output(), |out, st| image(out, st))
                    .collect()
            };
            #[cfg(not(feature = "parallel"))]
            let images: Vec<Image> = {
                let mut out = engine.new_output();
                chunk.iter().map(|st| image(&mut out, st)).collect()
            };
            for (i, img) in images.into_iter().enumerate() {
                done(b * batch + i, img)?;
            }
        }
        Ok(())
    }

    /// Texture names the model's materials use that were not given.
    pub fn missing_textures(&self) -> &[String] {
        &self.missing
    }

    /// Renders `face` seen by `camera`.
    pub fn render(&self, face: &DeformedFace, camera: &Camera, options: &RenderOptions) -> Image {
        let (iw, ih) = (
            options.width.clamp(1, MAX_IMAGE_SIDE),
            options.height.clamp(1, MAX_IMAGE_SIDE),
        );
        let mut ss = options.supersampling.clamp(1, 4);
        while ss > 1 && u64::from(iw * ss) * u64::from(ih * ss) > MAX_SAMPLES {
            ss -= 1;
        }
        let (w, h) = (iw * ss, ih * ss);
        let mut target = Target {
            width: w,
            height: h,
            depth: vec![0.0; (w * h) as usize],
            colour: vec![Vec3::from(options.background.map(f32::from)) / 255.0; (w * h) as usize],
        };
        let tan = (camera.fov_y * 0.5).tan();
        let key = options.light.normalize_or(Vec3::Z);
        for (mi, look) in self.meshes.iter().enumerate() {
            let (Some(mesh), Some(world)) = (face.meshes.get(mi), face.mesh_world.get(mi)) else {
                continue;
            };
            let model_view = camera.view * *world;
            let normal_m = model_view.inverse().transpose();
            let verts: Vec<ScreenVertex> = mesh
                .positions
                .iter()
                .zip(mesh.normals.iter().chain(std::iter::repeat(&Vec3::Z)))
                .map(|(&p, &n)| {
                    let v = model_view.transform_point3(p);
                    let inv_w = if v.z < -1e-6 { 1.0 / -v.z } else { 0.0 };
                    let sx = (v.x * inv_w / (tan * camera.aspect) + 1.0) * 0.5 * w as f32;
                    let sy = (1.0 - v.y * inv_w / tan) * 0.5 * h as f32;
                    ScreenVertex {
                        screen: Vec2::new(sx, sy),
                        inv_w,
                        view: v,
                        normal: normal_m.transform_vector3(n),
                    }
                })
                .collect();
            let texture = look.texture.map(|i| &self.textures[i]);
            for (ti, tri) in look.triangles.iter().enumerate() {
                // The model need not be validated: a triangle that points
                // past its mesh's vertices is skipped, never indexed.
                let (Some(a), Some(b), Some(c)) = (
                    verts.get(tri[0] as usize),
                    verts.get(tri[1] as usize),
                    verts.get(tri[2] as usize),
                ) else {
                    continue;
                };
                let v = [a, b, c];
                if v.iter().any(|v| v.inv_w == 0.0) {
                    // Behind the camera: the framing cameras never need clipping.
                    continue;
                }
                let uv = match (texture, look.tex_triangles.get(ti)) {
                    (Some(_), Some(t)) if t[0] != u32::MAX => {
                        t.map(|i| look.tex_coords[i as usize])
                    }
                    _ => [Vec2::ZERO; 3],
                };
                let shade = |n: Vec3, pos: Vec3, uv: Vec2| {
                    let mut n = n.normalize_or(Vec3::Z);
                    let to_eye = (-pos).normalize_or(Vec3::Z);
                    // Two-sided: light the side we see.
                    if n.dot(to_eye) < 0.0 {
                        n = -n;
                    }
                    let base = match texture {
                        Some(t) => look.diffuse * t.sample(uv),
                        None => look.diffuse,
                    };
                    let lambert = 0.8 * n.dot(key).max(0.0) + 0.35 * n.dot(to_eye).max(0.0);
                    let half = (key + to_eye).normalize_or(Vec3::Z);
                    let power = (look.shininess * 128.0).max(1.0);
                    let spec = look.specular * n.dot(half).max(0.0).powf(power);
                    base * (look.ambient * 0.5 + lambert) + spec + look.emissive
                };
                target.triangle(&v, uv, shade);
            }
        }
        target.resolve(ss, options)
    }
}

struct ScreenVertex {
    screen: Vec2,
    inv_w: f32,
    view: Vec3,
    normal: Vec3,
}

struct Target {
    width: u32,
    height: u32,
    /// 1 / distance of the nearest surface so far (0 = nothing).
    depth: Vec<f32>,
    colour: Vec<Vec3>,
}

impl Target {
    fn triangle(
        &mut self,
        v: &[&ScreenVertex; 3],
        uv: [Vec2; 3],
        shade: impl Fn(Vec3, Vec3, Vec2) -> Vec3,
    ) {
        let [a, b, c] = [v[0].screen, v[1].screen, v[2].screen];
        let area = edge(a, b, c);
        if area == 0.0 || !area.is_finite() {
            return;
        }
        let min = a.min(b).min(c).floor().max(Vec2::ZERO);
        let max = a
            .max(b)
            .max(c)
            .ceil()
            .min(Vec2::new(self.width as f32, self.height as f32));
        if min.x >= max.x || min.y >= max.y {
            return;
        }
        let (x0, x1, y0, y1) = (min.x as u32, max.x as u32, min.y as u32, max.y as u32);
        // Perspective-correct attributes: interpolate attribute / w and 1 / w.
        let iw = Vec3::new(v[0].inv_w, v[1].inv_w, v[2].inv_w);
        for y in y0..y1 {
            for x in x0..x1 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let mut l = Vec3::new(edge(b, c, p), edge(c, a, p), edge(a, b, p)) / area;
                if l.x < 0.0 || l.y < 0.0 || l.z < 0.0 {
                    continue;
                }
                // Top-left rule: a pixel centre exactly on a shared edge
                // belongs to one triangle only.
                if (l.x == 0.0 && !owns(b, c, area))
                    || (l.y == 0.0 && !owns(c, a, area))
                    || (l.z == 0.0 && !owns(a, b, area))
                {
                    continue;
                }
                let inv_w = l.dot(iw);
                let i = (y * self.width + x) as usize;
                if inv_w <= self.depth[i] {
                    continue;
                }
                self.depth[i] = inv_w;
                l = l * iw / inv_w;
                let n = v[0].normal * l.x + v[1].normal * l.y + v[2].normal * l.z;
                let pos = v[0].view * l.x + v[1].view * l.y + v[2].view * l.z;
                let t = uv[0] * l.x + uv[1] * l.y + uv[2] * l.z;
                self.colour[i] = shade(n, pos, t);
            }
        }
    }

    fn resolve(&self, ss: u32, options: &RenderOptions) -> Image {
        let (w, h) = (
            options.width.clamp(1, MAX_IMAGE_SIDE),
            options.height.clamp(1, MAX_IMAGE_SIDE),
        );
        let mut rgb = Vec::with_capacity((w * h * 3) as usize);
        let n = (ss * ss) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut sum = Vec3::ZERO;
                for sy in 0..ss {
                    for sx in 0..ss {
                        let i = ((y * ss + sy) * self.width + x * ss + sx) as usize;
                        sum += self.colour[i].clamp(Vec3::ZERO, Vec3::ONE);
                    }
                }
                let c = sum / n;
                rgb.extend(c.to_array().map(|v| (v * 255.0 + 0.5) as u8));
            }
        }
        Image {
            width: w,
            height: h,
            rgb,
        }
    }
}

/// Twice the signed area of (a, b, p); its sign says which side of a->b p is on.
fn edge(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

/// Whether pixel centres exactly on edge a->b belong to the triangle
/// (top and left edges do), for either winding.
fn owns(a: Vec2, b: Vec2, area: f32) -> bool {
    let d = if area > 0.0 { b - a } else { a - b };
    // In y-down screen space: a top edge is horizontal going right (for the
    // positive winding), a left edge goes up.
    (d.y == 0.0 && d.x > 0.0) || d.y < 0.0
}

/// Lays `frames` out in a grid of `columns` columns (rows as needed),
/// `gap` pixels apart and around, on `background`. All frames must have the
/// same size.
pub fn contact_sheet(
    frames: &[Image],
    columns: u32,
    gap: u32,
    background: [u8; 3],
) -> Result<Image, RenderError> {
    let first = frames
        .first()
        .ok_or_else(|| RenderError::ContactSheet("no frames".into()))?;
    let (fw, fh) = (first.width, first.height);
    if let Some((i, f)) = frames
        .iter()
        .enumerate()
        .find(|(_, f)| (f.width, f.height) != (fw, fh))
    {
        return Err(RenderError::ContactSheet(format!(
            "frame {i} is {} x {}, frame 0 is {fw} x {fh}",
            f.width, f.height
        )));
    }
    let columns = columns.clamp(1, frames.len() as u32);
    let rows = (frames.len() as u32).div_ceil(columns);
    let width = columns * fw + (columns + 1) * gap;
    let height = rows * fh + (rows + 1) * gap;
    let mut sheet = Image::filled(width, height, background);
    for (i, f) in frames.iter().enumerate() {
        let (col, row) = (i as u32 % columns, i as u32 / columns);
        let (ox, oy) = (gap + col * (fw + gap), gap + row * (fh + gap));
        for y in 0..fh {
            let src = (y * fw * 3) as usize;
            let dst = (((oy + y) * width + ox) * 3) as usize;
            sheet.rgb[dst..dst + (fw * 3) as usize]
                .copy_from_slice(&f.rgb[src..src + (fw * 3) as usize]);
        }
    }
    Ok(sheet)
}
