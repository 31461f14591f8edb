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

/// PNG and JPEG bytes as they are; any other image the `image` crate
/// decodes, re-encoded as PNG.
fn to_png_or_jpeg(bytes: &[u8]) -> Result<Vec<u8>, image::ImageError> {
    let format = image::guess_format(bytes)?;
    if matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Ok(bytes.to_vec());
    }
    let img = image::load_from_memory_with_format(bytes, format)?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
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
