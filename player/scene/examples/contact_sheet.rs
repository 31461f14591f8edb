//! A contact sheet of converted scenes, rendered from the GLBs themselves:
//! each VRML file is exported by `vrml-gltf`, the GLB is read back with the
//! `gltf` crate, its placed triangle meshes (world transforms applied, base
//! colour, texture) become the meshes of a `fat::FaceModel`, and
//! `facekit-render` draws that from the front.
//!
//! ```text
//! cargo run --release -p vrml-gltf --example contact_sheet -- docs/scene-contact-sheet.png FILE.wrl...
//! ```
//!
//! With `CONTACT_SHEET_FONT=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf`
//! in the environment, `Text` nodes are drawn with that font.
//!
//! What the software renderer cannot show is approximated: per-vertex
//! colours become the mesh's mean colour, lines and points are left out,
//! and every surface is lit (unlit materials too).

use std::path::Path;

use facekit_render::{Camera, Image, RenderOptions, Renderer, Texture, Textures, contact_sheet};
use glam::{Mat3, Mat4, Vec2, Vec3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (out, files) = args
        .split_first()
        .ok_or("usage: contact_sheet OUT.png FILE.wrl...")?;
    let options = RenderOptions {
        width: 320,
        height: 240,
        background: [235, 235, 240],
        ..RenderOptions::default()
    };
    let mut frames = Vec::new();
    for f in files {
        match render(Path::new(f), &options) {
            Ok(img) => frames.push(img),
            Err(e) => {
                eprintln!("{f}: {e}");
                frames.push(Image::filled(
                    options.width,
                    options.height,
                    [255, 255, 255],
                ));
            }
        }
        eprintln!("{f}: rendered");
    }
    let sheet = contact_sheet(&frames, 4, 4, [255, 255, 255])?;
    std::fs::write(out, sheet.to_png()?)?;
    Ok(())
}

fn render(path: &Path, options: &RenderOptions) -> Result<Image, Box<dyn std::error::Error>> {
    let bytes = std::fs::read(path)?;
    let doc = fat::import::vrml::parse(&bytes, &path.display().to_string())?;
    let scene = doc.scene()?;
    let dir = path.parent().unwrap_or(Path::new(".")).to_owned();
    // An example may read beside the file; facekit reads through its confined reader.
    let mut loader = |url: &str| std::fs::read(dir.join(url)).map_err(|e| e.to_string());
    // Text is drawn with the font CONTACT_SHEET_FONT names, if any.
    let font = match std::env::var_os("CONTACT_SHEET_FONT") {
        Some(path) => Some(std::fs::read(path)?.into()),
        None => None,
    };
    let export_options = vrml_gltf::ExportOptions {
        font,
        ..vrml_gltf::ExportOptions::default()
    };
    let export = vrml_gltf::export_glb(&scene, &export_options, &mut loader)?;
    let (model, textures) = model_of_glb(&export.bytes)?;
    if model.meshes.is_empty() {
        return Err("no triangle meshes".into());
    }
    let engine = player::Engine::new(&model)?;
    let mut face = engine.new_output();
    engine.evaluate_with(
        &player::FapState::default(),
        &mut face,
        player::Threads::Single,
    );
    let renderer = Renderer::new(&model, &textures);
    let camera = Camera::framing(&face, options);
    Ok(renderer.try_render(&face, &camera, options)?)
}

/// The GLB's placed triangle meshes as one face model (no FDP, no FATs).
fn model_of_glb(bytes: &[u8]) -> Result<(fat::FaceModel, Textures), Box<dyn std::error::Error>> {
    let gltf = gltf::Gltf::from_slice(bytes)?;
    let blob = gltf.blob.clone().unwrap_or_default();
    let mut model = fat::FaceModel {
        name: "scene".into(),
        ..fat::FaceModel::default()
    };
    let mut textures = Textures::new();
    let Some(scene) = gltf.default_scene().or_else(|| gltf.scenes().next()) else {
        return Ok((model, textures));
    };
    let mut stack: Vec<(gltf::Node<'_>, Mat4)> =
        scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for c in node.children() {
            stack.push((c, world));
        }
        let Some(mesh) = node.mesh() else { continue };
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        for prim in mesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let reader = prim.reader(|_| Some(&blob[..]));
            let Some(positions) = reader.read_positions() else {
                continue;
            };
            let positions: Vec<Vec3> = positions
                .map(|p| world.transform_point3(Vec3::from(p)))
                .collect();
            let normals: Vec<Vec3> = reader
                .read_normals()
                .map(|n| {
                    n.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
                        .collect()
                })
                .unwrap_or_default();
            let Some(indices) = reader.read_indices() else {
                continue;
            };
            let idx: Vec<u32> = indices.into_u32().collect();
            let mut triangles: Vec<[u32; 3]> =
                idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
            if world.determinant() < 0.0 {
                for t in &mut triangles {
                    t.swap(1, 2);
                }
            }
            let pbr = prim.material().pbr_metallic_roughness();
            let base = pbr.base_color_factor();
            let mut diffuse = Vec3::new(base[0], base[1], base[2]);
            if let Some(colors) = reader.read_colors(0) {
                let c: Vec<[f32; 4]> = colors.into_rgba_f32().collect();
                if !c.is_empty() {
                    let mean = c
                        .iter()
                        .fold(Vec3::ZERO, |a, c| a + Vec3::new(c[0], c[1], c[2]))
                        / c.len() as f32;
                    diffuse *= mean;
                }
            }
            let mut material = fat::Material {
                diffuse: diffuse.to_array(),
                emissive: prim.material().emissive_factor(),
                transparency: 1.0 - base[3],
                ..fat::Material::default()
            };
            let mut tex_coords = Vec::new();
            if let Some(info) = pbr.base_color_texture()
                && let gltf::image::Source::View { view, .. } = info.texture().source().source()
                && let Some(uv) = reader.read_tex_coords(0)
            {
                let name = format!("image{}", info.texture().source().index());
                if !textures.contains_key(&name) {
                    let start = view.offset();
                    if let Ok(t) = Texture::decode(&name, &blob[start..start + view.length()]) {
                        textures.insert(name.clone(), t);
                    }
                }
                if textures.contains_key(&name) {
                    // Back to VRML's t-up convention, which the renderer uses.
                    tex_coords = uv.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect();
                    material.texture = Some(name);
                }
            }
            model.meshes.push(fat::Mesh {
                name: format!("mesh{}", model.meshes.len()),
                positions,
                normals,
                tex_coords,
                triangles,
                material,
                ..fat::Mesh::default()
            });
        }
    }
    Ok((model, textures))
}
