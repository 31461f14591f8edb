//! VRML97 appearance as glTF materials, textures and samplers.
//!
//! # The mapping
//! | VRML | glTF |
//! |---|---|
//! | `diffuseColor` | `baseColorFactor` RGB (white where a `Color` node or an RGB texture replaces it, as VRML's lighting rules say; kept under a one- or two-channel texture, which modulates it) |
//! | `transparency` | `baseColorFactor` alpha `1 - transparency`, `alphaMode` `BLEND` when below 1 |
//! | `emissiveColor` | `emissiveFactor` |
//! | `shininess` | `roughnessFactor` `1 - 0.7 shininess` (clamped to 0.05..1), `metallicFactor` 0: the face GLB writer's rule, so a face and a scene look alike |
//! | `specularColor` | `KHR_materials_specular` `specularColorFactor`; `specularFactor` 1, or 0 for VRML's default black (no highlight) |
//! | `ambientIntensity` | not kept (glTF has no ambient term) |
//! | no `Material` (or no `Appearance`) | `KHR_materials_unlit`, white: VRML draws such surfaces unlit |
//! | `IndexedLineSet`, `PointSet` | unlit, in the material's `emissiveColor` (VRML lights neither) |
//! | `ImageTexture` | `baseColorTexture`; PNG and JPEG embedded as they are, BMP and GIF re-encoded as PNG; with [`ExportOptions::external_images`](crate::ExportOptions::external_images) written as files beside the GLB instead (`Export::images`, names made by the exporter) |
//! | `PixelTexture` | `baseColorTexture`, its image encoded as PNG |
//! | `repeatS`, `repeatT` | sampler `wrapS`, `wrapT`: `REPEAT` or `CLAMP_TO_EDGE` |
//! | `TextureTransform` | `KHR_texture_transform` on the texture: VRML's `-C S R C T` on (s, t), flipped into glTF's (u, 1 - t) and split into offset, rotation, scale |
//! | `solid FALSE` | `doubleSided` |

use glam::{Mat3, Vec2, Vec3};
use serde_json::{Value, json};
use vrml_parser::{FieldValue, NodeId};

use crate::fields::*;
use crate::mesh::Mode;
use crate::{ExportError, Exporter, label};

/// What besides the appearance decides a glTF material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Variant {
    pub mode: Mode,
    pub colors: bool,
    pub double_sided: bool,
}

/// A glTF material made from a VRML `Material`: what a ColorInterpolator
/// on that Material animates (through `KHR_animation_pointer`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MaterialSource {
    /// The glTF material.
    pub index: usize,
    /// The VRML Material node.
    pub material: NodeId,
    /// Its alpha (`1 - transparency`), kept while the colour moves.
    pub alpha: f32,
    /// `diffuseColor` is the base colour (no Color node, no RGB texture
    /// replaces it).
    pub diffuse_shown: bool,
    /// Lit triangles (otherwise unlit lines or points in the emissive colour).
    pub lit: bool,
}

impl Exporter<'_> {
    /// The glTF material for an appearance (`None`: the Shape has none) on
    /// a primitive of `variant`, written once per pair.
    pub(crate) fn material(
        &mut self,
        appearance: Option<NodeId>,
        variant: Variant,
    ) -> Result<usize, ExportError> {
        if let Some(&m) = self.materials.get(&(appearance, variant)) {
            return Ok(m);
        }
        let scene = self.scene;
        let app = appearance.map(|a| scene.node(a));
        let mat = app.and_then(|a| node(a, "material")).map(|m| scene.node(m));
        let texture = match app.and_then(|a| node(a, "texture")) {
            Some(t) if variant.mode == Mode::Triangles => self.texture(t)?,
            _ => None,
        };
        let diffuse = mat.map_or(Vec3::ONE, |m| vec3_or(m, "diffuseColor", Vec3::splat(0.8)));
        let emissive = mat.map_or(Vec3::ZERO, |m| vec3_or(m, "emissiveColor", Vec3::ZERO));
        let alpha = mat
            .map_or(1.0, |m| 1.0 - f32_or(m, "transparency", 0.0))
            .clamp(0.0, 1.0);
        let lit = mat.is_some() && variant.mode == Mode::Triangles;
        let mut base = if lit {
            diffuse
        } else if variant.mode == Mode::Triangles {
            Vec3::ONE
        } else {
            emissive.max(if mat.is_some() { Vec3::ZERO } else { Vec3::ONE })
        };
        let mut diffuse_shown = lit;
        if variant.colors {
            base = Vec3::ONE;
            diffuse_shown = false;
        }
        if let Some((_, channels)) = texture
            && channels >= 3
        {
            base = Vec3::ONE;
            diffuse_shown = false;
        }
        let base = base.clamp(Vec3::ZERO, Vec3::ONE);
        let mut pbr = json!({
            "baseColorFactor": [base.x, base.y, base.z, alpha],
            "metallicFactor": 0.0,
        });
        let mut m = json!({});
        if let Some(def) = mat
            .and_then(|m| m.def.clone())
            .or_else(|| app.and_then(|a| a.def.clone()))
        {
            m["name"] = json!(def);
        }
        if let Some((t, _)) = texture {
            let mut info = json!({"index": t});
            if let Some(tt) = app.and_then(|a| node(a, "textureTransform"))
                && let Some(ext) = self.texture_transform(tt)
            {
                info["extensions"] = json!({"KHR_texture_transform": ext});
                self.doc.extensions_used.insert("KHR_texture_transform");
            }
            pbr["baseColorTexture"] = info;
        }
        if lit {
            let shininess = mat.map_or(0.2, |m| f32_or(m, "shininess", 0.2));
            pbr["roughnessFactor"] = json!((1.0 - 0.7 * shininess).clamp(0.05, 1.0));
            let e = emissive.clamp(Vec3::ZERO, Vec3::ONE);
            if e != Vec3::ZERO {
                m["emissiveFactor"] = json!(e.to_array());
            }
            let spec = mat
                .map_or(Vec3::ZERO, |m| vec3_or(m, "specularColor", Vec3::ZERO))
                .clamp(Vec3::ZERO, Vec3::ONE);
            m["extensions"] = json!({"KHR_materials_specular": {
                "specularFactor": if spec == Vec3::ZERO { 0.0 } else { 1.0 },
                "specularColorFactor": spec.to_array(),
            }});
            self.doc.extensions_used.insert("KHR_materials_specular");
        } else {
            pbr["roughnessFactor"] = json!(1.0);
            m["extensions"] = json!({"KHR_materials_unlit": {}});
            self.doc.extensions_used.insert("KHR_materials_unlit");
        }
        m["pbrMetallicRoughness"] = pbr;
        if alpha < 1.0 {
            m["alphaMode"] = json!("BLEND");
        }
        if variant.double_sided {
            m["doubleSided"] = json!(true);
        }
        self.doc.materials.push(m);
        let index = self.doc.materials.len() - 1;
        self.materials.insert((appearance, variant), index);
        if let Some(material) = app.and_then(|a| node(a, "material")) {
            self.material_sources.push(MaterialSource {
                index,
                material,
                alpha,
                diffuse_shown,
                lit,
            });
        }
        Ok(index)
    }

    /// The glTF texture of an ImageTexture or PixelTexture and how many
    /// channels its image has, written once; `None` (and a warning) when it
    /// cannot be had.
    fn texture(&mut self, id: NodeId) -> Result<Option<(usize, u8)>, ExportError> {
        if let Some(&t) = self.textures.get(&id) {
            return Ok(t);
        }
        let t = self.texture_inner(id)?;
        self.textures.insert(id, t);
        Ok(t)
    }

    fn texture_inner(&mut self, id: NodeId) -> Result<Option<(usize, u8)>, ExportError> {
        let scene = self.scene;
        let n = scene.node(id);
        let image: Result<(Vec<u8>, &'static str, u8), String> = match n.type_name.as_str() {
            "ImageTexture" => self.image_texture(strings(n, "url")),
            "PixelTexture" => match n.field("image") {
                Some(FieldValue::SFImage(img)) => pixel_png(img).map(|(b, c)| (b, "image/png", c)),
                _ => Err("no image".into()),
            },
            other => Err(format!("{other} is not converted")),
        };
        let (bytes, mime, channels) = match image {
            Ok(i) => i,
            Err(why) => {
                let text = format!(
                    "{}: {why}; the surface shows its colour only",
                    label(scene, id)
                );
                self.warn_once(text);
                return Ok(None);
            }
        };
        match &self.options.external_images {
            Some(prefix) => {
                // A file beside the GLB, named by the exporter (never after
                // the VRML url): the prefix made safe, a number, the type.
                let ext = if mime == "image/jpeg" { "jpg" } else { "png" };
                let name = format!("{}{}.{ext}", safe_file_prefix(prefix), self.images.len());
                self.external_bytes += bytes.len();
                if self.doc.bin.len() + self.external_bytes > self.options.budgets.max_bytes {
                    return Err(ExportError::Budget {
                        what: "bytes of binary data and images",
                        limit: self.options.budgets.max_bytes,
                        at: label(scene, id),
                    });
                }
                self.doc.images.push(json!({"uri": name, "mimeType": mime}));
                self.images.push(crate::ExternalImage { name, bytes });
            }
            None => {
                let view = self.doc.view(&bytes, None)?;
                self.doc
                    .images
                    .push(json!({"bufferView": view, "mimeType": mime}));
            }
        }
        let image = self.doc.images.len() - 1;
        let key = (bool_or(n, "repeatS", true), bool_or(n, "repeatT", true));
        let sampler = match self.samplers.get(&key) {
            Some(&s) => s,
            None => {
                let wrap = |r: bool| if r { 10497 } else { 33071 };
                self.doc.samplers.push(json!({
                    "magFilter": 9729, "minFilter": 9987,
                    "wrapS": wrap(key.0), "wrapT": wrap(key.1),
                }));
                let s = self.doc.samplers.len() - 1;
                self.samplers.insert(key, s);
                s
            }
        };
        self.doc
            .textures
            .push(json!({"source": image, "sampler": sampler}));
        Ok(Some((self.doc.textures.len() - 1, channels)))
    }

    /// The first url that loads and decodes, as PNG or JPEG bytes.
    fn image_texture(&mut self, urls: &[String]) -> Result<(Vec<u8>, &'static str, u8), String> {
        let mut why = String::from("no url");
        for url in urls {
            match self.loader.load(url) {
                Ok(bytes) => match png_or_jpeg(&bytes) {
                    Ok(i) => return Ok(i),
                    Err(e) => why = format!("texture {url}: {e}"),
                },
                Err(e) => why = format!("texture {url}: {e}"),
            }
        }
        Err(why)
    }

    /// VRML's texture transform as `KHR_texture_transform` (`None` when it
    /// is the identity).
    fn texture_transform(&mut self, id: NodeId) -> Option<Value> {
        let n = self.scene.node(id);
        let c = vec2_or(n, "center", Vec2::ZERO);
        let r = f32_or(n, "rotation", 0.0);
        let s = vec2_or(n, "scale", Vec2::ONE);
        let t = vec2_or(n, "translation", Vec2::ZERO);
        let (offset, rotation, scale, exact) = khr_texture_transform(c, r, s, t);
        if !exact {
            self.warn_once(format!(
                "{}: a non-uniform scale of a rotated texture has no exact KHR_texture_transform; approximated",
                label(self.scene, id)
            ));
        }
        if offset == Vec2::ZERO && rotation == 0.0 && scale == Vec2::ONE {
            return None;
        }
        Some(json!({"offset": offset.to_array(), "rotation": rotation, "scale": scale.to_array()}))
    }
}

/// VRML's `Tc' = -C S R C T Tc` in glTF's texture space (`v = 1 - t`),
/// split into KHR_texture_transform's `offset + R(rotation) (scale * uv)`;
/// false when the linear part is not a rotation times a scale.
pub fn khr_texture_transform(c: Vec2, r: f32, s: Vec2, t: Vec2) -> (Vec2, f32, Vec2, bool) {
    let rot = Mat3::from_angle(r);
    let m = Mat3::from_translation(-c)
        * Mat3::from_scale(s)
        * rot
        * Mat3::from_translation(c)
        * Mat3::from_translation(t);
    // F(u, v) = (u, 1 - v) on both sides.
    let f = Mat3::from_cols(Vec3::X, -Vec3::Y, Vec3::new(0.0, 1.0, 1.0));
    let a = f * m * f;
    let col0 = a.x_axis.truncate();
    let col1 = a.y_axis.truncate();
    let offset = a.z_axis.truncate();
    let rotation = col0.y.atan2(col0.x);
    let (sin, cos) = rotation.sin_cos();
    let sx = col0.length();
    let sy = col1.y * cos - col1.x * sin;
    let exact = col0.dot(col1).abs() <= 1e-5 * (sx * sy.abs()).max(1e-12);
    let rotation = if rotation.abs() < 1e-7 { 0.0 } else { rotation };
    (offset, rotation, Vec2::new(sx, sy), exact)
}

/// A file name prefix of letters, digits, `.`, `_` and `-` only (others
/// become `_`; no leading `.`), so that an image's name is a plain file
/// name in the GLB's folder and a valid relative URI as it is.
pub fn safe_file_prefix(prefix: &str) -> String {
    let mut out: String = prefix
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.starts_with('.') {
        out.replace_range(0..1, "_");
    }
    out
}

/// PNG and JPEG as they are, any other image `image` reads as PNG; with
/// how many channels the image has.
fn png_or_jpeg(bytes: &[u8]) -> Result<(Vec<u8>, &'static str, u8), String> {
    let format = image::guess_format(bytes).map_err(|e| e.to_string())?;
    let img = image::load_from_memory_with_format(bytes, format).map_err(|e| e.to_string())?;
    let channels = img.color().channel_count();
    match format {
        image::ImageFormat::Png => Ok((bytes.to_vec(), "image/png", channels)),
        image::ImageFormat::Jpeg => Ok((bytes.to_vec(), "image/jpeg", channels)),
        _ => {
            let mut png = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                .map_err(|e| e.to_string())?;
            Ok((png, "image/png", channels))
        }
    }
}

/// A PixelTexture's SFImage (rows bottom first, one packed integer a pixel)
/// as PNG bytes (rows top first), with its channel count.
fn pixel_png(img: &vrml_parser::Image) -> Result<(Vec<u8>, u8), String> {
    let (w, h, comps) = (img.width, img.height, img.components);
    if w == 0 || h == 0 || !(1..=4).contains(&comps) {
        return Err(format!(
            "an image of {w}x{h} pixels, {comps} components: nothing to draw"
        ));
    }
    if img.pixels.len() < w as usize * h as usize {
        return Err(format!("{} pixels for a {w}x{h} image", img.pixels.len()));
    }
    let rgba = image::RgbaImage::from_fn(w, h, |x, y| {
        let p = img.pixels[((h - 1 - y) * w + x) as usize];
        let b = |k: u32| ((p >> (8 * k)) & 0xff) as u8;
        image::Rgba(match comps {
            1 => [b(0), b(0), b(0), 255],
            2 => [b(1), b(1), b(1), b(0)],
            3 => [b(2), b(1), b(0), 255],
            _ => [b(3), b(2), b(1), b(0)],
        })
    });
    let mut png = Vec::new();
    image::DynamicImage::ImageRgba8(rgba)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok((png, comps as u8))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shader's uv' for a vertex (s, t) must be glTF's picture of
    /// VRML's transformed (s', t').
    #[test]
    fn texture_transform_matches_vrml_on_every_corner() {
        let (c, r, s, t) = (
            Vec2::new(0.5, 0.5),
            0.3,
            Vec2::splat(2.0),
            Vec2::new(0.25, -0.5),
        );
        let (offset, rot, scale, exact) = khr_texture_transform(c, r, s, t);
        assert!(exact);
        for tc in [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE, Vec2::new(0.3, 0.8)] {
            // VRML: translate, move the centre to the origin, rotate, scale, move back.
            let p = tc + t + c;
            let p = Vec2::from_angle(r).rotate(p);
            let vrml = p * s - c;
            let uv = Vec2::new(tc.x, 1.0 - tc.y);
            let gltf = offset + Vec2::from_angle(rot).rotate(uv * scale);
            let want = Vec2::new(vrml.x, 1.0 - vrml.y);
            assert!((gltf - want).length() < 1e-5, "{tc}: {gltf} vs {want}");
        }
        assert_eq!(
            khr_texture_transform(Vec2::ZERO, 0.0, Vec2::ONE, Vec2::ZERO),
            (Vec2::ZERO, 0.0, Vec2::ONE, true)
        );
    }

    #[test]
    fn pixel_textures_are_read_bottom_row_first() {
        let img = vrml_parser::Image {
            width: 1,
            height: 2,
            components: 3,
            pixels: vec![0xff0000, 0x00ff00],
        };
        let (png, channels) = pixel_png(&img).unwrap();
        assert_eq!(channels, 3);
        let back = image::load_from_memory(&png).unwrap().to_rgba8();
        assert_eq!(
            back.get_pixel(0, 0).0,
            [0, 255, 0, 255],
            "top row: the last written"
        );
        assert_eq!(back.get_pixel(0, 1).0, [255, 0, 0, 255]);
    }
}
