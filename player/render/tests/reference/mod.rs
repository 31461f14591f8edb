//! The renderer as it was before the work budget and deferred shading
//! (commit a5f7661), kept word for word as the reference the faster
//! renderer must match bit for bit: it shades every sample that passes the
//! depth test at the time and walks every sample of each triangle's
//! bounding box, so it is slow on hostile models, but it is what "the same
//! pixels" means.

use std::collections::BTreeMap;

use facekit_render::{Camera, Image, MAX_IMAGE_SIDE, RenderOptions, Texture, Textures};
use fat::FaceModel;
use glam::{Vec2, Vec3};
use player::DeformedFace;

const MAX_SAMPLES: u64 = 1 << 26;

fn sample(t: &Texture, uv: Vec2) -> Vec3 {
    let (w, h) = (t.width as f32, t.height as f32);
    let x = uv.x.rem_euclid(1.0) * w - 0.5;
    let y = (1.0 - uv.y.rem_euclid(1.0)) * h - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let wrap = |v: f32, n: u32| (v as i64).rem_euclid(i64::from(n)) as usize;
    let texel = |xi: f32, yi: f32| {
        let i = (wrap(yi, t.height) * t.width as usize + wrap(xi, t.width)) * 4;
        Vec3::new(
            f32::from(t.rgba[i]),
            f32::from(t.rgba[i + 1]),
            f32::from(t.rgba[i + 2]),
        ) / 255.0
    };
    let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1.0, y0) * fx;
    let bottom = texel(x0, y0 + 1.0) * (1.0 - fx) + texel(x0 + 1.0, y0 + 1.0) * fx;
    top * (1.0 - fy) + bottom * fy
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

/// The old `Renderer::new` followed by the old `Renderer::render`.
pub fn render(
    model: &FaceModel,
    textures: &Textures,
    face: &DeformedFace,
    camera: &Camera,
    options: &RenderOptions,
) -> Image {
    let mut used: Vec<Texture> = Vec::new();
    let mut index: BTreeMap<&str, usize> = BTreeMap::new();
    let meshes: Vec<MeshLook> = model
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
                    _ => None,
                }
            });
            let n_uv = m.tex_coords.len() as u32;
            let tex_triangles = if m.tex_triangles.len() == m.triangles.len() {
                m.tex_triangles.clone()
            } else {
                m.triangles.clone()
            };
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
    for (mi, look) in meshes.iter().enumerate() {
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
        let texture = look.texture.map(|i| &used[i]);
        for (ti, tri) in look.triangles.iter().enumerate() {
            let (Some(a), Some(b), Some(c)) = (
                verts.get(tri[0] as usize),
                verts.get(tri[1] as usize),
                verts.get(tri[2] as usize),
            ) else {
                continue;
            };
            let v = [a, b, c];
            if v.iter().any(|v| v.inv_w == 0.0) {
                continue;
            }
            let uv = match (texture, look.tex_triangles.get(ti)) {
                (Some(_), Some(t)) if t[0] != u32::MAX => t.map(|i| look.tex_coords[i as usize]),
                _ => [Vec2::ZERO; 3],
            };
            let shade = |n: Vec3, pos: Vec3, uv: Vec2| {
                let mut n = n.normalize_or(Vec3::Z);
                let to_eye = (-pos).normalize_or(Vec3::Z);
                if n.dot(to_eye) < 0.0 {
                    n = -n;
                }
                let base = match texture {
                    Some(t) => look.diffuse * sample(t, uv),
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

struct ScreenVertex {
    screen: Vec2,
    inv_w: f32,
    view: Vec3,
    normal: Vec3,
}

struct Target {
    width: u32,
    height: u32,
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
        let iw = Vec3::new(v[0].inv_w, v[1].inv_w, v[2].inv_w);
        for y in y0..y1 {
            for x in x0..x1 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let mut l = Vec3::new(edge(b, c, p), edge(c, a, p), edge(a, b, p)) / area;
                if l.x < 0.0 || l.y < 0.0 || l.z < 0.0 {
                    continue;
                }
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

fn edge(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

fn owns(a: Vec2, b: Vec2, area: f32) -> bool {
    let d = if area > 0.0 { b - a } else { a - b };
    (d.y == 0.0 && d.x > 0.0) || d.y < 0.0
}
