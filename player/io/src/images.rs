//! Texture files: read from beside the model under a [`ReadPolicy`], kept
//! as PNG or JPEG bytes (what a GLB embeds and the renderer decodes).

use facekit_gltf::Images;
use fat::FaceModel;

use crate::ReadPolicy;

/// Something that did not stop the work but that a person should hear of.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning(pub String);

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "warning: {}", self.0)
    }
}

/// The texture files the model's materials name, read as `policy` allows
/// (inside the model file's folder, regular files, bounded). PNG and JPEG are
/// kept as they are; BMP, GIF and the other formats the `image` crate reads
/// are converted to PNG, because a GLB holds PNG or JPEG. A texture that is
/// refused, missing or does not decode is left out and said in a warning:
/// its surfaces show their colour only.
pub fn read_images(model: &FaceModel, policy: &ReadPolicy) -> (Images, Vec<Warning>) {
    let mut out = Images::new();
    let mut warnings = Vec::new();
    for mesh in &model.meshes {
        let Some(name) = &mesh.material.texture else {
            continue;
        };
        if out.contains_key(name) || warnings.iter().any(|w: &(String, Warning)| &w.0 == name) {
            continue;
        }
        let bytes = match policy.read(name) {
            Ok(b) => b,
            Err(e) => {
                warnings.push((
                    name.clone(),
                    Warning(format!(
                        "texture {}; {} shows its colour only",
                        error_chain(&e),
                        mesh.name
                    )),
                ));
                continue;
            }
        };
        match to_png_or_jpeg(&bytes) {
            Ok(b) => {
                out.insert(name.clone(), b);
            }
            Err(e) => warnings.push((
                name.clone(),
                Warning(format!(
                    "texture {name}: {e}; {} shows its colour only",
                    mesh.name
                )),
            )),
        }
    }
    (out, warnings.into_iter().map(|(_, w)| w).collect())
}

/// The largest texture side read (the renderer's own limit): a header that
/// declares more is refused before anything is decoded or embedded.
pub const MAX_TEXTURE_SIDE: u32 = 16_384;

/// The most memory one texture's decoding may take (a 16,384-pixel square
/// of RGBA8).
const MAX_TEXTURE_ALLOC: u64 = 4 * 16_384 * 16_384;

/// PNG and JPEG bytes as they are; any other image the `image` crate
/// decodes, re-encoded as PNG. The dimensions are read from the header
/// first: an image that declares more than [`MAX_TEXTURE_SIDE`] pixels a
/// side (a 100,000 x 100,000 "PNG bomb") is refused there, and the decoding
/// runs under `image::Limits`, so a header that lies cannot allocate more.
fn to_png_or_jpeg(bytes: &[u8]) -> Result<Vec<u8>, String> {
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| e.to_string())
    };
    let first = reader()?;
    let Some(format) = first.format() else {
        return Err("not an image format facekit reads (PNG, JPEG, BMP, GIF)".into());
    };
    let (w, h) = first.into_dimensions().map_err(|e| e.to_string())?;
    if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(format!(
            "the image declares {w} x {h} pixels; a texture has 1..={MAX_TEXTURE_SIDE} a side"
        ));
    }
    if matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Ok(bytes.to_vec());
    }
    let mut decoding = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    limits.max_alloc = Some(MAX_TEXTURE_ALLOC);
    decoding.limits(limits);
    let img = decoding.decode().map_err(|e| e.to_string())?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(png)
}

/// An error and its causes on one line.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text = format!("{text}: {c}");
        cause = c.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encoded(format: image::ImageFormat) -> Vec<u8> {
        let img =
            image::RgbImage::from_fn(4, 2, |x, y| image::Rgb([x as u8 * 60, y as u8 * 100, 7]));
        let mut out = Vec::new();
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut std::io::Cursor::new(&mut out), format)
            .unwrap();
        out
    }

    #[test]
    fn png_and_jpeg_stay_as_they_are_bmp_and_gif_become_png() {
        use image::ImageFormat as F;
        for format in [F::Png, F::Jpeg] {
            let bytes = encoded(format);
            assert_eq!(to_png_or_jpeg(&bytes).unwrap(), bytes, "{format:?}");
        }
        for format in [F::Bmp, F::Gif] {
            let png = to_png_or_jpeg(&encoded(format)).unwrap();
            assert_eq!(image::guess_format(&png).unwrap(), F::Png, "{format:?}");
            let back = image::load_from_memory(&png).unwrap();
            assert_eq!((back.width(), back.height()), (4, 2));
        }
        assert!(to_png_or_jpeg(b"not an image").is_err());
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    (c >> 1) ^ 0xEDB8_8320
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    /// A PNG whose header declares `w x h` pixels (its IHDR CRC mended),
    /// with the data of a 4 x 2 image.
    fn png_declaring(w: u32, h: u32) -> Vec<u8> {
        let mut png = encoded(image::ImageFormat::Png);
        // Signature (8), IHDR length (4), "IHDR" (4), width, height.
        png[16..20].copy_from_slice(&w.to_be_bytes());
        png[20..24].copy_from_slice(&h.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        png
    }

    #[test]
    fn an_image_that_declares_too_many_pixels_fails_on_its_header() {
        // The mended header itself still reads as 4 x 2.
        assert!(to_png_or_jpeg(&png_declaring(4, 2)).is_ok());
        let e = to_png_or_jpeg(&png_declaring(100_000, 100_000)).unwrap_err();
        assert!(e.contains("100000 x 100000"), "{e}");
        assert!(to_png_or_jpeg(&png_declaring(16_385, 1)).is_err());
        // A BMP bomb (width and height at bytes 18 and 22) fails the same
        // way, before decoding would allocate 40 GB.
        let mut bmp = encoded(image::ImageFormat::Bmp);
        bmp[18..22].copy_from_slice(&100_000i32.to_le_bytes());
        bmp[22..26].copy_from_slice(&100_000i32.to_le_bytes());
        // (The BMP decoder's own header check may speak first.)
        let e = to_png_or_jpeg(&bmp).unwrap_err();
        assert!(e.contains("100000"), "{e}");
    }

    #[test]
    fn the_textures_a_model_names_are_read_from_its_folder() {
        let dir = std::env::temp_dir().join(format!("facekit-io-images-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("skin.jpg"), encoded(image::ImageFormat::Jpeg)).unwrap();
        std::fs::write(dir.join("eye.bmp"), encoded(image::ImageFormat::Bmp)).unwrap();
        let mut model = FaceModel::default();
        for (name, texture) in [
            ("skin", "skin.jpg"),
            ("eye", "eye.bmp"),
            ("hair", "../hair.png"),
        ] {
            let mut mesh = fat::Mesh {
                name: name.into(),
                ..Default::default()
            };
            mesh.material.texture = Some(texture.into());
            model.meshes.push(mesh);
        }
        let (images, warnings) = read_images(&model, &ReadPolicy::for_model(&dir));
        assert_eq!(images.len(), 2);
        assert_eq!(
            image::guess_format(&images["skin.jpg"]).unwrap(),
            image::ImageFormat::Jpeg
        );
        assert_eq!(
            image::guess_format(&images["eye.bmp"]).unwrap(),
            image::ImageFormat::Png
        );
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].0.contains("outside the model's folder"),
            "{}",
            warnings[0]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
