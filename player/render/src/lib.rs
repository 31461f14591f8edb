//! A headless, deterministic software renderer for frames and contact sheets.
//!
//! A z-buffered triangle rasteriser with per-pixel (Phong-interpolated)
//! shading from the deformed normals, perspective-correct texture
//! coordinates and bilinear texture filtering. Everything runs on one
//! thread in a fixed order, so the same frame gives the same pixels, and
//! the PNG bytes are the same too. Surfaces are lit from both sides (a
//! triangle seen from behind shows its lit back), except that a `solid`
//! mesh's triangles seen from behind are not drawn (VRML97's back-face
//! culling; glTF's single-sided materials), and drawn opaque: material
//! transparency is not rendered.
//!
//! The cost of a render is bounded whatever the model: triangles that
//! cover no sample centre cost one step, larger ones are walked row by row
//! over their spans only, the depth test comes before shading (each sample
//! is shaded once, for the triangle that wins it), and the work is capped by
//! [`RenderOptions::max_work`], beyond which a render lowers its
//! supersampling and then stops ([`Renderer::try_render`] fails with
//! [`RenderError::WorkBudget`]).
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

use std::borrow::Borrow;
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
    /// Drawing the model would take more than [`RenderOptions::max_work`]
    /// even at one sample a pixel.
    #[error(
        "the model is too costly to render: more than {max_work} units of work \
         (triangles, sample rows and samples tested) even at one sample a pixel"
    )]
    WorkBudget {
        /// The budget, [`RenderOptions::max_work`].
        max_work: u64,
        /// The work spent before giving up, over all supersampling levels
        /// tried.
        work: u64,
    },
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

/// Most samples one render holds (8 bytes each: depth and triangle id):
/// supersampling is lowered for images so large that it would need more.
/// The limit predates the work budget and keeps its value, so that large
/// renders keep the supersampling they had.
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
    /// The most work one render may do, so that no model (millions of
    /// triangles, each as large as the view, or slivers across it) makes a
    /// render run unbounded; [`DEFAULT_MAX_WORK`] unless changed.
    ///
    /// A unit of work is one triangle looked at, one row of samples of a
    /// triangle's bounding box visited or one sample tested for coverage;
    /// a unit costs up to about 8 ns, and shading (once per sample, after
    /// the depth test) is bounded by the image size instead. When the work
    /// at the asked supersampling would exceed the budget, the render uses
    /// fewer samples a pixel; when even one sample a pixel does not fit,
    /// [`Renderer::try_render`] fails with [`RenderError::WorkBudget`] and
    /// [`Renderer::render`] leaves out the triangles past the budget.
    pub max_work: u64,
}

/// The default [`RenderOptions::max_work`]: 2^28 units, about two seconds
/// of one core where it was measured (up to about 8 ns a unit, for covered
/// samples and for the rows of slivers). That is some 75 times what the
/// demo face costs at 1024 x 1024 pixels with 4 samples a pixel, and 5 times
/// what it costs at the largest size (8192 x 8192, one sample a pixel).
pub const DEFAULT_MAX_WORK: u64 = 1 << 28;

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
            max_work: DEFAULT_MAX_WORK,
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
    /// VRML's `solid`: triangles seen from behind are left out.
    solid: bool,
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
                    solid: m.solid,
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
    pub fn render_states<S: Borrow<FapState> + Sync, E>(
        &self,
        engine: &Engine,
        states: &[S],
        camera: &Camera,
        options: &RenderOptions,
        done: &mut dyn FnMut(usize, Image) -> Result<(), E>,
    ) -> Result<(), E> {
        self.each_state(
            engine,
            states,
            |face| Ok::<_, std::convert::Infallible>(self.render(face, camera, options)),
            done,
            |never| match never {},
        )
    }

    /// Renders the face at each of `states` as [`Renderer::render_states`]
    /// does, each frame as [`Renderer::try_render`] does: the first frame
    /// that does not fit `options.max_work` stops the animation with
    /// [`RenderError::WorkBudget`] (the frames before it were handed to
    /// `done`).
    pub fn try_render_states<S: Borrow<FapState> + Sync, E: From<RenderError>>(
        &self,
        engine: &Engine,
        states: &[S],
        camera: &Camera,
        options: &RenderOptions,
        done: &mut dyn FnMut(usize, Image) -> Result<(), E>,
    ) -> Result<(), E> {
        self.each_state(
            engine,
            states,
            |face| self.try_render(face, camera, options),
            done,
            E::from,
        )
    }

    /// The frames of `states` drawn by `frame`, in batches, handed to `done`
    /// in order; a frame's error becomes the caller's by `fail`.
    fn each_state<S: Borrow<FapState> + Sync, F: Send, E>(
        &self,
        engine: &Engine,
        states: &[S],
        frame: impl Fn(&DeformedFace) -> Result<Image, F> + Sync,
        done: &mut dyn FnMut(usize, Image) -> Result<(), E>,
        fail: impl Fn(F) -> E,
    ) -> Result<(), E> {
        let image = |out: &mut DeformedFace, state: &S| {
            engine.evaluate_with(state.borrow(), out, Threads::Single);
            frame(out)
        };
        #[cfg(feature = "parallel")]
        let batch = rayon::current_num_threads().clamp(1, 64) * 2;
        #[cfg(not(feature = "parallel"))]
        let batch = 1;
        for (b, chunk) in states.chunks(batch).enumerate() {
            #[cfg(feature = "parallel")]
            let images: Vec<Result<Image, F>> = {
                use rayon::prelude::*;
                chunk
                    .par_iter()
                    .map_init(|| engine.new_output(), |out, st| image(out, st))
                    .collect()
            };
            #[cfg(not(feature = "parallel"))]
            let images: Vec<Result<Image, F>> = {
                let mut out = engine.new_output();
                chunk.iter().map(|st| image(&mut out, st)).collect()
            };
            for (i, img) in images.into_iter().enumerate() {
                done(b * batch + i, img.map_err(&fail)?)?;
            }
        }
        Ok(())
    }

    /// Texture names the model's materials use that were not given.
    pub fn missing_textures(&self) -> &[String] {
        &self.missing
    }

    /// Renders `face` seen by `camera`.
    ///
    /// The cost is bounded by `options.max_work` (see
    /// [`RenderOptions::max_work`]): a model too costly at the asked
    /// supersampling is drawn with fewer samples a pixel, and one too costly
    /// even at one sample a pixel is drawn only up to the budget, the
    /// triangles past it (in model order) left out. [`Renderer::try_render`]
    /// says so with an error instead, [`Renderer::render_with_stats`] in its
    /// [`RenderStats`].
    pub fn render(&self, face: &DeformedFace, camera: &Camera, options: &RenderOptions) -> Image {
        self.render_with_stats(face, camera, options).0
    }

    /// Renders `face` as [`Renderer::render`] does, or fails with
    /// [`RenderError::WorkBudget`] when the model cannot be drawn whole
    /// within `options.max_work` even at one sample a pixel.
    pub fn try_render(
        &self,
        face: &DeformedFace,
        camera: &Camera,
        options: &RenderOptions,
    ) -> Result<Image, RenderError> {
        let (frame, stats) = self.rasterise(face, camera, options);
        if !stats.complete {
            frame.recycle();
            return Err(RenderError::WorkBudget {
                max_work: options.max_work,
                work: stats.work,
            });
        }
        let image = self.shade(&frame, options);
        frame.recycle();
        Ok(image)
    }

    /// Renders `face` as [`Renderer::render`] does, and says what it cost
    /// and whether the budget made it degrade.
    pub fn render_with_stats(
        &self,
        face: &DeformedFace,
        camera: &Camera,
        options: &RenderOptions,
    ) -> (Image, RenderStats) {
        let (frame, stats) = self.rasterise(face, camera, options);
        let image = self.shade(&frame, options);
        frame.recycle();
        (image, stats)
    }

    /// Finds the nearest triangle at every sample, trying the asked
    /// supersampling first and fewer samples a pixel while the work does
    /// not fit `options.max_work`.
    fn rasterise<'r>(
        &'r self,
        face: &DeformedFace,
        camera: &Camera,
        options: &RenderOptions,
    ) -> (Frame<'r>, RenderStats) {
        let (iw, ih) = image_size(options);
        let mut ss = options.supersampling.clamp(1, 4);
        while ss > 1 && u64::from(iw * ss) * u64::from(ih * ss) > MAX_SAMPLES {
            ss -= 1;
        }
        let mut stats = RenderStats::default();
        loop {
            let (w, h) = (iw * ss, ih * ss);
            let (meshes, all_in) = self.project(face, camera, w, h);
            // The estimate stops counting at the budget, so it costs at most
            // one step per triangle and never more than the budget.
            if ss > 1 && estimate(&meshes, w, h, options.max_work) > options.max_work {
                ss -= 1;
                continue;
            }
            // The buffers of this thread's last render, refilled: a fresh
            // 4.7 MB pair a frame (768 x 768 samples) cost page faults
            // and zeroing in every frame of a video.
            let (mut depth, mut id) = SCRATCH.take();
            depth.clear();
            depth.resize((w * h) as usize, 0.0);
            id.clear();
            id.resize((w * h) as usize, NO_TRIANGLE);
            let mut target = Target {
                width: w,
                height: h,
                depth,
                id,
                work: 0,
                max_work: options.max_work,
                rasterised: 0,
            };
            let drawn = target.draw(&meshes);
            stats.passes += 1;
            stats.work += target.work;
            stats.triangles = meshes.iter().map(|m| m.look.triangles.len() as u64).sum();
            stats.rasterised = target.rasterised;
            stats.supersampling = ss;
            stats.complete = drawn && all_in;
            if stats.complete || ss == 1 {
                stats.shaded = target.id.iter().filter(|&&t| t != NO_TRIANGLE).count() as u64;
                let frame = Frame {
                    ss,
                    id: target.id,
                    depth: target.depth,
                    meshes,
                };
                return (frame, stats);
            }
            keep(target.depth, target.id);
            ss -= 1;
        }
    }

    /// Each mesh's vertices in screen space for a `w` x `h` sample target,
    /// and whether every mesh's triangles could be numbered (all but an
    /// absurd model of 2^32 triangles).
    fn project<'r>(
        &'r self,
        face: &DeformedFace,
        camera: &Camera,
        w: u32,
        h: u32,
    ) -> (Vec<Projected<'r>>, bool) {
        let tan = (camera.fov_y * 0.5).tan();
        let mut first = 0u32;
        let mut all_in = true;
        let mut out = Vec::new();
        for (mi, look) in self.meshes.iter().enumerate() {
            let (Some(mesh), Some(world)) = (face.meshes.get(mi), face.mesh_world.get(mi)) else {
                continue;
            };
            let Some(next) = u32::try_from(look.triangles.len())
                .ok()
                .and_then(|n| first.checked_add(n))
                .filter(|&n| n < NO_TRIANGLE)
            else {
                all_in = false;
                break;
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
            // Screen y points down, so a triangle wound counter-clockwise
            // towards the camera has a negative edge function: a back face
            // a positive one, unless the mesh's transform mirrors it.
            let back = match (look.solid, world.determinant() < 0.0) {
                (false, _) => 0.0,
                (true, false) => 1.0,
                (true, true) => -1.0,
            };
            out.push(Projected {
                look,
                texture: look.texture.map(|i| &self.textures[i]),
                verts,
                first,
                back,
            });
            first = next;
        }
        (out, all_in)
    }

    /// Shades each sample's nearest triangle once (deferred shading: a
    /// sample overdrawn ten times costs one shading, not ten) and averages
    /// the samples of each pixel.
    fn shade(&self, frame: &Frame<'_>, options: &RenderOptions) -> Image {
        let (w, h) = image_size(options);
        let ss = frame.ss;
        let width = w * ss;
        let key = options.light.normalize_or(Vec3::Z);
        let background = Vec3::from(options.background.map(f32::from)) / 255.0;
        let mut rgb = Vec::with_capacity((w * h * 3) as usize);
        let n = (ss * ss) as f32;
        let to_rgb = |sum: Vec3| (sum / n).to_array().map(|v| (v * 255.0 + 0.5) as u8);
        // A pixel no triangle covers, summed as any other pixel is, so its
        // bytes are those of the general case.
        let mut empty = Vec3::ZERO;
        for _ in 0..ss * ss {
            empty += background.clamp(Vec3::ZERO, Vec3::ONE);
        }
        let empty = to_rgb(empty);
        // The triangle shaded last: neighbouring samples mostly share one.
        let mut last: Option<(u32, Setup<'_, '_>)> = None;
        for y in 0..h {
            for x in 0..w {
                let row = |sy: u32| ((y * ss + sy) * width + x * ss) as usize;
                if (0..ss).all(|sy| {
                    frame.id[row(sy)..row(sy) + ss as usize]
                        .iter()
                        .all(|&id| id == NO_TRIANGLE)
                }) {
                    rgb.extend(empty);
                    continue;
                }
                let mut sum = Vec3::ZERO;
                for sy in 0..ss {
                    for sx in 0..ss {
                        let (px, py) = (x * ss + sx, y * ss + sy);
                        let id = frame.id[(py * width + px) as usize];
                        let colour = if id == NO_TRIANGLE {
                            background
                        } else {
                            let s = match &last {
                                Some((l, s)) if *l == id => s,
                                _ => &last.insert((id, frame.setup(id))).1,
                            };
                            Frame::colour_with(s, px, py, key)
                        };
                        sum += colour.clamp(Vec3::ZERO, Vec3::ONE);
                    }
                }
                rgb.extend(to_rgb(sum));
            }
        }
        Image {
            width: w,
            height: h,
            rgb,
        }
    }
}

/// The image size a render makes: `options`' size, clamped.
fn image_size(options: &RenderOptions) -> (u32, u32) {
    (
        options.width.clamp(1, MAX_IMAGE_SIDE),
        options.height.clamp(1, MAX_IMAGE_SIDE),
    )
}

/// What a render cost, and whether [`RenderOptions::max_work`] made it
/// degrade.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Samples per pixel along each axis the image was drawn with: the
    /// asked supersampling, or less when the work did not fit.
    pub supersampling: u32,
    /// Passes over the triangles begun (a pass that runs out of budget is
    /// begun again with fewer samples; at most one per supersampling level).
    pub passes: u32,
    /// Triangles of the meshes drawn (in the last pass).
    pub triangles: u64,
    /// Of those, the triangles whose bounding box holds a sample centre,
    /// which alone cost more than one step.
    pub rasterised: u64,
    /// Work spent over all passes, in the units of
    /// [`RenderOptions::max_work`]: at most `max_work` a pass.
    pub work: u64,
    /// Samples shaded: each covered sample once, however often overdrawn.
    pub shaded: u64,
    /// Whether every triangle was drawn; false when even one sample a
    /// pixel did not fit the budget and the triangles past it were left out.
    pub complete: bool,
}

/// No triangle covers the sample.
const NO_TRIANGLE: u32 = u32::MAX;

struct ScreenVertex {
    screen: Vec2,
    inv_w: f32,
    view: Vec3,
    normal: Vec3,
}

/// One mesh ready to draw: its look, its vertices on screen and the number
/// of its first triangle among all meshes' (the ids in the sample buffer).
struct Projected<'r> {
    look: &'r MeshLook,
    texture: Option<&'r Texture>,
    verts: Vec<ScreenVertex>,
    first: u32,
    /// The sign of [`edge`] for a triangle seen from behind, when its mesh
    /// is solid (0: both sides are drawn).
    back: f32,
}

/// The result of rasterising: per sample, the id of the nearest triangle.
struct Frame<'r> {
    ss: u32,
    id: Vec<u32>,
    /// The depth buffer, kept only to hand back to [`SCRATCH`].
    depth: Vec<f32>,
    meshes: Vec<Projected<'r>>,
}

std::thread_local! {
    /// Each thread's sample buffers (depth, triangle id), reused from one
    /// render to the next; a render takes them and puts them back if they
    /// hold at most [`KEEP_SAMPLES`] samples (4.7 MB for a 384 x 384 video
    /// frame at supersampling 2).
    static SCRATCH: std::cell::Cell<(Vec<f32>, Vec<u32>)> =
        const { std::cell::Cell::new((Vec::new(), Vec::new())) };
}

impl<'r> Frame<'r> {
    /// Hands the sample buffers back to this thread's [`SCRATCH`].
    fn recycle(self) {
        keep(self.depth, self.id);
    }

    /// Where triangle `id` is drawn from: its mesh and the triangle's
    /// screen-space setup, which every sample of it shares.
    fn setup(&self, id: u32) -> Setup<'_, 'r> {
        let m = &self.meshes[self.meshes.partition_point(|m| m.first <= id) - 1];
        let ti = (id - m.first) as usize;
        let tri = m.look.triangles[ti];
        let v = tri.map(|i| &m.verts[i as usize]);
        let [a, b, c] = [v[0].screen, v[1].screen, v[2].screen];
        let look = m.look;
        let uv = match (m.texture, look.tex_triangles.get(ti)) {
            (Some(_), Some(t)) if t[0] != u32::MAX => t.map(|i| look.tex_coords[i as usize]),
            _ => [Vec2::ZERO; 3],
        };
        Setup {
            m,
            v,
            area: edge(a, b, c),
            iw: Vec3::new(v[0].inv_w, v[1].inv_w, v[2].inv_w),
            uv,
        }
    }

    /// The colour of the triangle of `s` at sample (`x`, `y`). The
    /// interpolation repeats the rasteriser's arithmetic step for step, so a
    /// sample is shaded exactly as it was when every passing sample was
    /// shaded during rasterisation (the reference renderer of the tests).
    fn colour_with(s: &Setup<'_, '_>, x: u32, y: u32, key: Vec3) -> Vec3 {
        let v = s.v;
        let [a, b, c] = [v[0].screen, v[1].screen, v[2].screen];
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let mut l = Vec3::new(edge(b, c, p), edge(c, a, p), edge(a, b, p)) / s.area;
        let inv_w = l.dot(s.iw);
        l = l * s.iw / inv_w;
        let uv = s.uv;
        let n = v[0].normal * l.x + v[1].normal * l.y + v[2].normal * l.z;
        let pos = v[0].view * l.x + v[1].view * l.y + v[2].view * l.z;
        let t = uv[0] * l.x + uv[1] * l.y + uv[2] * l.z;
        shade(s.m.look, s.m.texture, key, n, pos, t)
    }
}

/// The largest sample buffers a thread keeps between renders: 2^22
/// samples (32 MiB of depth and ids, a 1024 x 1024 image at supersampling
/// 2), so that one huge render does not leave every thread of a pool holding
/// its buffers.
const KEEP_SAMPLES: usize = 1 << 22;

/// Puts sample buffers back in this thread's [`SCRATCH`], unless they are
/// larger than [`KEEP_SAMPLES`].
fn keep(depth: Vec<f32>, id: Vec<u32>) {
    if depth.capacity().max(id.capacity()) <= KEEP_SAMPLES {
        SCRATCH.set((depth, id));
    }
}

/// What the samples of one triangle share when shaded.
struct Setup<'f, 'r> {
    m: &'f Projected<'r>,
    v: [&'f ScreenVertex; 3],
    area: f32,
    iw: Vec3,
    uv: [Vec2; 3],
}

/// Phong shading of one sample: normal `n` and position `pos` in camera
/// space, texture coordinates `uv`.
fn shade(
    look: &MeshLook,
    texture: Option<&Texture>,
    key: Vec3,
    n: Vec3,
    pos: Vec3,
    uv: Vec2,
) -> Vec3 {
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
}

/// The triangle's vertices, when all three exist and are in front of the
/// camera.
fn corners<'m>(m: &'m Projected<'_>, tri: &[u32; 3]) -> Option<[&'m ScreenVertex; 3]> {
    // The model need not be validated: a triangle that points past its
    // mesh's vertices is skipped, never indexed.
    let v = [
        m.verts.get(tri[0] as usize)?,
        m.verts.get(tri[1] as usize)?,
        m.verts.get(tri[2] as usize)?,
    ];
    // Behind the camera: the framing cameras never need clipping.
    (!v.iter().any(|v| v.inv_w == 0.0)).then_some(v)
}

/// An upper bound of the work [`Target::draw`] does for `meshes`, close
/// for ordinary triangles; it stops counting past `limit`.
fn estimate(meshes: &[Projected<'_>], w: u32, h: u32, limit: u64) -> u64 {
    let mut work = 0u64;
    for m in meshes {
        for tri in &m.look.triangles {
            work += 1;
            if let Some(v) = corners(m, tri)
                && let Some(f) = Footprint::of([v[0].screen, v[1].screen, v[2].screen], w, h)
            {
                let (rows, cols) = (f.rows.len() as u64, f.cols.len() as u64);
                // Each row costs a step and its span; spans hold the
                // triangle's samples plus a few at its edges.
                let fill = (rows * cols).min((f.area.abs() * 0.5) as u64 + 3 * rows);
                work += rows + fill;
            }
            if work > limit {
                return work;
            }
        }
    }
    work
}

/// The samples a triangle might cover: its screen area and the rows and
/// columns of sample centres in its bounding box, widened by `margin`.
struct Footprint {
    area: f32,
    rows: std::ops::Range<u32>,
    cols: std::ops::Range<u32>,
    /// How far outside the exact triangle (in samples) the f32 coverage
    /// test may still accept a sample, with a wide safety factor.
    margin: f64,
    /// The largest coordinate involved, for the rounding bounds.
    scale: f64,
}

/// The smallest integer >= `x`, within `lo..=hi` (`x` may be infinite).
/// `f64::ceil` is a library call on baseline x86-64; this is a few
/// instructions, and it runs for every row of every triangle.
fn ceil_in(x: f64, lo: u32, hi: u32) -> u32 {
    let x = x.clamp(f64::from(lo), f64::from(hi));
    let t = x as u32;
    if f64::from(t) < x { t + 1 } else { t }
}

/// The largest integer <= `x`, within `lo..=hi` (see [`ceil_in`]).
fn floor_in(x: f64, lo: u32, hi: u32) -> u32 {
    // Clamped to lo..=hi, x is not negative, so truncation is the floor.
    x.clamp(f64::from(lo), f64::from(hi)) as u32
}

/// The end of a range of integers <= `x` (the smallest integer > `x`),
/// within `lo..=hi`: `lo` when `x` is below it.
fn end_in(x: f64, lo: u32, hi: u32) -> u32 {
    if x < f64::from(lo) {
        lo
    } else {
        (floor_in(x, lo, hi) + 1).min(hi)
    }
}

impl Footprint {
    /// `None` when the triangle is degenerate or no sample centre lies in
    /// its bounding box: such a triangle costs O(1) however it is placed.
    fn of([a, b, c]: [Vec2; 3], w: u32, h: u32) -> Option<Footprint> {
        let area = edge(a, b, c);
        if area == 0.0 || !area.is_finite() {
            return None;
        }
        let lo = a.min(b).min(c);
        let hi = a.max(b).max(c);
        let scale = f64::from(lo.abs().max(hi.abs()).max_element().max(w.max(h) as f32));
        // The f32 edge functions err by a few ulps of the products of
        // coordinate differences, which is below 1e-6 * scale samples of
        // distance; a sample further out than this is never accepted.
        let margin = 8e-6 * scale + 1e-3;
        // The samples the coverage test used to walk are the bounding box
        // rounded out to whole samples, clipped to the target; of those,
        // keep the centres k + 0.5 within [lo - margin, hi + margin]. Every
        // sample tested below is one the bounding-box walk tested too.
        let centres = |lo: f32, hi: f32, n: u32| {
            let (lo, hi) = (f64::from(lo), f64::from(hi));
            let first = ceil_in(lo - margin - 0.5, 0, n).max(floor_in(lo, 0, n));
            let end = end_in(hi + margin - 0.5, 0, n).min(ceil_in(hi, 0, n));
            first..end.max(first)
        };
        let rows = centres(lo.y, hi.y, h);
        let cols = centres(lo.x, hi.x, w);
        if rows.is_empty() || cols.is_empty() {
            return None;
        }
        Some(Footprint {
            area,
            rows,
            cols,
            margin,
            scale,
        })
    }
}

/// The columns a triangle can cover along each sample row: x between the
/// largest of its lower bounds and the smallest of its upper bounds, each
/// `c0 + k * y`, one per edge (the edges moved out by the margin), and the
/// rows its nearly horizontal edges leave.
struct Spans {
    lower: [(f64, f64); 3],
    n_lower: usize,
    upper: [(f64, f64); 3],
    n_upper: usize,
    rows: std::ops::Range<u32>,
}

impl Spans {
    fn new([a, b, c]: [Vec2; 3], f: &Footprint) -> Spans {
        let mut s = Spans {
            lower: [(0.0, 0.0); 3],
            n_lower: 0,
            upper: [(0.0, 0.0); 3],
            n_upper: 0,
            rows: f.rows.clone(),
        };
        let sign = if f.area > 0.0 { 1.0 } else { -1.0 };
        for (p0, p1) in [(b, c), (c, a), (a, b)] {
            let (x0, y0) = (f64::from(p0.x), f64::from(p0.y));
            let (dx, dy) = (f64::from(p1.x) - x0, f64::from(p1.y) - y0);
            // Inside means sign * (dx * (y - y0) - dy * (x - x0)) >= 0; an
            // accepted sample meets it with -margin * length on the right.
            let ml = f.margin * (dx * dx + dy * dy).sqrt();
            if dy.abs() < 1e-3 {
                // Dividing by a tiny dy would amplify rounding: drop the x
                // term, widened by its largest value over the columns, and
                // bound the rows instead.
                let reach = (f64::from(f.cols.start) - x0)
                    .abs()
                    .max((f64::from(f.cols.end) - x0).abs())
                    + 1.0;
                let slack = ml + dy.abs() * reach;
                let sdx = sign * dx;
                // sdx * (y - y0) >= -slack, for row centres y = row + 0.5.
                let n = f.rows.end;
                if sdx > 0.0 {
                    let y = y0 - slack / sdx;
                    let y = y - 1e-9 * (y.abs() + 1.0);
                    s.rows.start = s.rows.start.max(ceil_in(y - 0.5, 0, n));
                } else if sdx < 0.0 {
                    let y = y0 + slack / -sdx;
                    let y = y + 1e-9 * (y.abs() + 1.0);
                    s.rows.end = s.rows.end.min(end_in(y - 0.5, 0, n));
                }
                continue;
            }
            // sign*dy*(x - x0) <= sign*dx*(y - y0) + ml, that is x on one
            // side of x0 + (dx * (y - y0) + sign * ml) / dy.
            let k = dx / dy;
            let c0 = x0 + (sign * ml - dx * y0) / dy;
            // f64 rounding in c0 + k * y, with a wide safety factor.
            let slack = 1e-12 * (c0.abs() + k.abs() * (f.scale + 1.0) + f.scale) + 1e-6;
            if sign * dy > 0.0 {
                s.upper[s.n_upper] = (c0 + slack, k);
                s.n_upper += 1;
            } else {
                s.lower[s.n_lower] = (c0 - slack, k);
                s.n_lower += 1;
            }
        }
        s
    }

    /// The columns of row `y` (within `cols`) the triangle can cover.
    fn columns(&self, y: u32, cols: &std::ops::Range<u32>) -> std::ops::Range<u32> {
        let yc = f64::from(y) + 0.5;
        let xl = self.lower[..self.n_lower]
            .iter()
            .fold(f64::NEG_INFINITY, |m, &(c0, k)| m.max(c0 + k * yc));
        let xr = self.upper[..self.n_upper]
            .iter()
            .fold(f64::INFINITY, |m, &(c0, k)| m.min(c0 + k * yc));
        // Centres x + 0.5 within [xl, xr].
        let x0 = ceil_in(xl - 0.5, cols.start, cols.end);
        let x1 = end_in(xr - 0.5, cols.start, cols.end);
        x0..x1.max(x0)
    }
}

/// Triangles whose footprint holds at most this many samples are tested
/// sample by sample; larger ones first narrow each row to its span.
const SMALL_FOOTPRINT: u64 = 24;

struct Target {
    width: u32,
    height: u32,
    /// 1 / distance of the nearest surface so far (0 = nothing).
    depth: Vec<f32>,
    /// The nearest triangle's id, or [`NO_TRIANGLE`].
    id: Vec<u32>,
    /// Work done so far: a step per triangle, per row and per sample tested.
    work: u64,
    max_work: u64,
    rasterised: u64,
}

/// The budget ran out.
struct Exhausted;

impl Target {
    /// Draws every triangle of `meshes` in order; false when the budget ran
    /// out first.
    fn draw(&mut self, meshes: &[Projected<'_>]) -> bool {
        for m in meshes {
            for (ti, tri) in m.look.triangles.iter().enumerate() {
                if self.work >= self.max_work {
                    return false;
                }
                self.work += 1;
                let Some(v) = corners(m, tri) else {
                    continue;
                };
                if m.back != 0.0 && edge(v[0].screen, v[1].screen, v[2].screen) * m.back > 0.0 {
                    continue;
                }
                if self.triangle(&v, m.first + ti as u32).is_err() {
                    return false;
                }
            }
        }
        true
    }

    fn triangle(&mut self, v: &[&ScreenVertex; 3], id: u32) -> Result<(), Exhausted> {
        let [a, b, c] = [v[0].screen, v[1].screen, v[2].screen];
        let Some(f) = Footprint::of([a, b, c], self.width, self.height) else {
            return Ok(());
        };
        self.rasterised += 1;
        let area = f.area;
        let small =
            u64::from(f.rows.len() as u32) * u64::from(f.cols.len() as u32) <= SMALL_FOOTPRINT;
        let spans = (!small).then(|| Spans::new([a, b, c], &f));
        let rows = spans.as_ref().map_or(f.rows.clone(), |s| s.rows.clone());
        // Top-left rule: a sample centre exactly on a shared edge belongs
        // to one triangle only.
        let own = [owns(b, c, area), owns(c, a, area), owns(a, b, area)];
        let iw = Vec3::new(v[0].inv_w, v[1].inv_w, v[2].inv_w);
        // A sample whose edge value has the wrong sign and is at least this
        // large has a negative barycentric (the quotient cannot underflow
        // to -0.0), so it is rejected without dividing.
        let sure = (area.abs() * 2f32.powi(-100)).max(f32::MIN_POSITIVE);
        let sign = if area > 0.0 { 1.0f32 } else { -1.0 };
        // edge(p0, p1, p) = (p1.x - p0.x) * (p.y - p0.y) - (p1.y - p0.y) * (p.x - p0.x),
        // evaluated in the same order, its row-constant parts hoisted: the
        // bits are those of `edge`.
        let pairs = [(b, c), (c, a), (a, b)];
        let d = pairs.map(|(p0, p1)| (p1.x - p0.x, p1.y - p0.y));
        for y in rows {
            // Only samples the coverage test rejects are skipped, so the
            // pixels are those of testing the whole bounding box.
            let cols = spans
                .as_ref()
                .map_or(f.cols.clone(), |s| s.columns(y, &f.cols));
            let cost = 1 + u64::from(cols.len() as u32);
            if self.work + cost > self.max_work {
                return Err(Exhausted);
            }
            self.work += cost;
            let py = y as f32 + 0.5;
            let row = [0, 1, 2].map(|i| d[i].0 * (py - pairs[i].0.y));
            for x in cols {
                let px = x as f32 + 0.5;
                let e = [0, 1, 2].map(|i| row[i] - d[i].1 * (px - pairs[i].0.x));
                if e.iter().any(|&e| e * sign < -sure) {
                    continue;
                }
                let l = Vec3::from(e) / area;
                if l.x < 0.0 || l.y < 0.0 || l.z < 0.0 {
                    continue;
                }
                if (l.x == 0.0 && !own[0]) || (l.y == 0.0 && !own[1]) || (l.z == 0.0 && !own[2]) {
                    continue;
                }
                // Early depth test: only the depth and the triangle's id are
                // kept; the survivor of each sample is shaded once, later.
                let inv_w = l.dot(iw);
                let i = (y * self.width + x) as usize;
                if inv_w <= self.depth[i] {
                    continue;
                }
                self.depth[i] = inv_w;
                self.id[i] = id;
            }
        }
        Ok(())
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
