//! Writing a [`FaceModel`] as a facekit face model file (VRML97).

use glam::{Vec2, Vec3};
use std::collections::HashSet;

use super::{PROTOS, VERSION, is_portable_id};
use crate::model::{FaceModel, FatTarget, FeaturePointBinding, Material, TransformRole};
use crate::validate::ModelError;

/// Writes `model` as a facekit face model file. The model is validated first;
/// an invalid model is not written.
///
/// Floats are written in Rust's shortest round-trip form, so
/// `read(&write(m)?, ..) == m` exactly.
pub fn write(model: &FaceModel) -> Result<String, ModelError> {
    model.validate()?;
    let mut w = Writer {
        out: String::new(),
        col: 0,
    };
    w.header(model);
    Ok(w.out)
}

/// The DEF names the file uses for the meshes and transforms: the model's
/// names where they are portable VRML identifiers and unique, generated ones
/// otherwise.
pub(crate) fn def_names(model: &FaceModel) -> (Vec<String>, Vec<String>) {
    let mut used = HashSet::new();
    let mut pick = |name: &str, fallback: String| {
        if is_portable_id(name) && used.insert(name.to_string()) {
            return name.to_string();
        }
        let mut id = fallback;
        while !used.insert(id.clone()) {
            id.push('_');
        }
        id
    };
    let meshes = model
        .meshes
        .iter()
        .enumerate()
        .map(|(i, m)| pick(&m.name, format!("mesh_{i}")))
        .collect();
    let transforms = model
        .transforms
        .iter()
        .enumerate()
        .map(|(i, t)| pick(&t.name, format!("transform_{i}")))
        .collect();
    (meshes, transforms)
}

pub(crate) fn role_name(role: TransformRole) -> &'static str {
    match role {
        TransformRole::Head => "Head",
        TransformRole::LeftEye => "LeftEye",
        TransformRole::RightEye => "RightEye",
        TransformRole::Jaw => "Jaw",
        TransformRole::UpperTeeth => "UpperTeeth",
        TransformRole::LowerTeeth => "LowerTeeth",
        TransformRole::Tongue => "Tongue",
        TransformRole::Other => "Other",
    }
}

/// Lines are wrapped near this column so a person can read and edit them.
const WRAP: usize = 100;

struct Writer {
    out: String,
    col: usize,
}

/// The shortest text that reads back as exactly `x`: Rust's shortest
/// round-trip digits, in plain or exponent form, whichever is shorter.
pub(crate) fn float(x: f32) -> String {
    let plain = format!("{x}");
    let exp = format!("{x:e}");
    if exp.len() < plain.len() { exp } else { plain }
}

fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        if c == '"' || c == '\\' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
    out
}

impl Writer {
    fn raw(&mut self, s: &str) {
        self.out.push_str(s);
        match s.rfind('\n') {
            Some(k) => self.col = s.len() - k - 1,
            None => self.col += s.len(),
        }
    }

    fn line(&mut self, indent: usize, s: &str) {
        self.raw(&"  ".repeat(indent));
        self.raw(s);
        self.raw("\n");
    }

    /// Writes `items` as the body of an MF field `name [ ... ]`, wrapping lines.
    fn list(
        &mut self,
        indent: usize,
        name: &str,
        items: impl IntoIterator<Item = String>,
        sep: &str,
    ) {
        self.list_grouped(indent, name, items, sep, 0);
    }

    /// Like [`Writer::list`], starting a new line every `group` items (when
    /// `group > 0`): one line per border of a table.
    fn list_grouped(
        &mut self,
        indent: usize,
        name: &str,
        items: impl IntoIterator<Item = String>,
        sep: &str,
        group: usize,
    ) {
        self.raw(&"  ".repeat(indent));
        self.raw(name);
        self.raw(" [");
        let start = self.col;
        for (k, item) in items.into_iter().enumerate() {
            if k > 0 {
                self.raw(sep.trim_end());
            }
            let new_group = group > 0 && k > 0 && k % group == 0;
            if k > 0 && (new_group || self.col + item.len() + 1 > WRAP) {
                self.raw("\n");
                self.raw(&" ".repeat(start + 1));
            } else {
                self.raw(" ");
            }
            self.raw(&item);
        }
        self.raw(" ]\n");
    }

    fn floats(&mut self, indent: usize, name: &str, xs: &[f32]) {
        self.list(indent, name, xs.iter().map(|&x| float(x)), " ");
    }

    fn ints(&mut self, indent: usize, name: &str, xs: impl IntoIterator<Item = i64>) {
        self.list(indent, name, xs.into_iter().map(|x| x.to_string()), " ");
    }

    fn vec3s(&mut self, indent: usize, name: &str, xs: &[Vec3]) {
        self.list(indent, name, xs.iter().map(|v| vec3(*v)), ", ");
    }

    fn vec2s(&mut self, indent: usize, name: &str, xs: &[Vec2]) {
        self.list(
            indent,
            name,
            xs.iter().map(|v| format!("{} {}", float(v.x), float(v.y))),
            ", ",
        );
    }

    fn strings(&mut self, indent: usize, name: &str, xs: impl IntoIterator<Item = String>) {
        self.list(indent, name, xs.into_iter().map(|s| string(&s)), " ");
    }

    fn header(&mut self, model: &FaceModel) {
        self.raw("#VRML V2.0 utf8\n");
        self.raw(&format!(
            "# facekit face model, format {VERSION} (docs/face-model-format.md).\n\
             # Any VRML97 browser shows the neutral face; the FaceKit* nodes hold the FDP and the\n\
             # Facial Animation Tables and render nothing.\n\n"
        ));
        self.raw(PROTOS);
        self.raw("\n");
        let (mesh_defs, transform_defs) = def_names(model);
        self.scene(model, &mesh_defs, &transform_defs);
        self.model_node(model, &mesh_defs, &transform_defs);
        for fat in &model.fats {
            self.fat(model, fat, &mesh_defs, &transform_defs);
        }
        for d in &model.extra_deformations {
            self.raw("\nFaceKitDeformation {\n");
            self.line(1, &format!("kind {}", string(&d.kind)));
            self.line(1, &format!("name {}", string(&d.name)));
            self.line(1, &format!("target USE {}", mesh_defs[d.mesh]));
            self.ints(1, "vertices", d.vertices.iter().map(|&v| i64::from(v)));
            self.vec3s(1, "displacements", &d.displacements);
            self.raw("}\n");
        }
    }

    fn scene(&mut self, model: &FaceModel, mesh_defs: &[String], transform_defs: &[String]) {
        // Roots first, each transform with its children (transforms, then meshes).
        for (i, t) in model.transforms.iter().enumerate() {
            if t.parent.is_none() {
                self.transform(model, i, 0, mesh_defs, transform_defs);
            }
        }
        for (i, m) in model.meshes.iter().enumerate() {
            if m.parent.is_none() {
                self.mesh(model, i, 0, &mesh_defs[i]);
                let _ = m;
            }
        }
    }

    fn transform(
        &mut self,
        model: &FaceModel,
        i: usize,
        indent: usize,
        mesh_defs: &[String],
        transform_defs: &[String],
    ) {
        let t = &model.transforms[i];
        self.line(indent, &format!("DEF {} Transform {{", transform_defs[i]));
        let d = crate::model::Transform::default();
        if differs(&t.translation.to_array(), &d.translation.to_array()) {
            self.line(indent + 1, &format!("translation {}", vec3(t.translation)));
        }
        if differs(&t.rotation, &d.rotation) {
            self.line(indent + 1, &format!("rotation {}", rotation(t.rotation)));
        }
        if differs(&t.scale.to_array(), &d.scale.to_array()) {
            self.line(indent + 1, &format!("scale {}", vec3(t.scale)));
        }
        if differs(&t.center.to_array(), &d.center.to_array()) {
            self.line(indent + 1, &format!("center {}", vec3(t.center)));
        }
        self.line(indent + 1, "children [");
        for (c, ct) in model.transforms.iter().enumerate() {
            if ct.parent == Some(i) {
                self.transform(model, c, indent + 2, mesh_defs, transform_defs);
            }
        }
        for (m, mesh) in model.meshes.iter().enumerate() {
            if mesh.parent == Some(i) {
                self.mesh(model, m, indent + 2, &mesh_defs[m]);
            }
        }
        self.line(indent + 1, "]");
        self.line(indent, "}");
    }

    fn mesh(&mut self, model: &FaceModel, i: usize, indent: usize, def: &str) {
        let m = &model.meshes[i];
        let n = indent;
        self.line(n, &format!("DEF {def} Shape {{"));
        self.line(n + 1, "appearance Appearance {");
        self.material(n + 2, &m.material);
        if let Some(url) = &m.material.texture {
            self.line(
                n + 2,
                &format!("texture ImageTexture {{ url {} }}", string(url)),
            );
        }
        self.line(n + 1, "}");
        self.line(n + 1, "geometry IndexedFaceSet {");
        self.line(n + 2, "coord Coordinate {");
        self.vec3s(n + 3, "point", &m.positions);
        self.line(n + 2, "}");
        self.list(
            n + 2,
            "coordIndex",
            m.triangles
                .iter()
                .map(|t| format!("{} {} {} -1", t[0], t[1], t[2])),
            ",",
        );
        if !m.solid {
            // VRML97 defaults to TRUE, which lets browsers hide back faces.
            self.line(n + 2, "solid FALSE");
        }
        if m.normals.is_empty() {
            // No normals stored: browsers smooth them like facekit does.
            self.line(n + 2, "creaseAngle 3.1416");
        } else {
            self.line(n + 2, "normal Normal {");
            self.vec3s(n + 3, "vector", &m.normals);
            self.line(n + 2, "}");
        }
        if !m.tex_coords.is_empty() {
            self.line(n + 2, "texCoord TextureCoordinate {");
            self.vec2s(n + 3, "point", &m.tex_coords);
            self.line(n + 2, "}");
        }
        if !m.tex_triangles.is_empty() {
            self.list(
                n + 2,
                "texCoordIndex",
                m.tex_triangles
                    .iter()
                    .map(|t| format!("{} {} {} -1", t[0], t[1], t[2])),
                ",",
            );
        }
        self.line(n + 1, "}");
        self.line(n, "}");
    }

    fn material(&mut self, n: usize, m: &Material) {
        let d = Material::default();
        let mut fields = Vec::new();
        if differs(&m.diffuse, &d.diffuse) {
            fields.push(format!("diffuseColor {}", floats3(m.diffuse)));
        }
        if differs(&m.specular, &d.specular) {
            fields.push(format!("specularColor {}", floats3(m.specular)));
        }
        if differs(&m.emissive, &d.emissive) {
            fields.push(format!("emissiveColor {}", floats3(m.emissive)));
        }
        if differs(&[m.ambient_intensity], &[d.ambient_intensity]) {
            fields.push(format!("ambientIntensity {}", float(m.ambient_intensity)));
        }
        if differs(&[m.shininess], &[d.shininess]) {
            fields.push(format!("shininess {}", float(m.shininess)));
        }
        if differs(&[m.transparency], &[d.transparency]) {
            fields.push(format!("transparency {}", float(m.transparency)));
        }
        self.line(
            n,
            &format!(
                "material Material {{ {}}}",
                fields.iter().map(|f| format!("{f} ")).collect::<String>()
            ),
        );
    }

    fn model_node(&mut self, model: &FaceModel, mesh_defs: &[String], transform_defs: &[String]) {
        self.raw("\nFaceKitModel {\n");
        self.line(1, &format!("version {VERSION}"));
        self.line(1, &format!("name {}", string(&model.name)));
        self.list(
            1,
            "meshes",
            mesh_defs.iter().map(|d| format!("USE {d}")),
            "",
        );
        if model
            .meshes
            .iter()
            .zip(mesh_defs)
            .any(|(m, d)| &m.name != d)
        {
            self.strings(1, "meshNames", model.meshes.iter().map(|m| m.name.clone()));
        }
        self.list(
            1,
            "transforms",
            transform_defs.iter().map(|d| format!("USE {d}")),
            "",
        );
        if model
            .transforms
            .iter()
            .zip(transform_defs)
            .any(|(t, d)| &t.name != d)
        {
            self.strings(
                1,
                "transformNames",
                model.transforms.iter().map(|t| t.name.clone()),
            );
        }
        if !model.transforms.is_empty() {
            self.strings(
                1,
                "transformRoles",
                model
                    .transforms
                    .iter()
                    .map(|t| role_name(t.role).to_string()),
            );
        }
        if let Some(f) = &model.fapu_override {
            self.raw("  # IRISD0 ES0 ENS0 MNS0 MW0\n");
            self.floats(1, "fapu", &[f.irisd0, f.es0, f.ens0, f.mns0, f.mw0]);
        }
        if !model.metadata.is_empty() {
            self.strings(
                1,
                "metadata",
                model
                    .metadata
                    .iter()
                    .flat_map(|(k, v)| [k.clone(), v.clone()]),
            );
        }
        let (mut labels, mut meshes, mut vertices, mut plabels, mut positions) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (p, b) in &model.fdp.points {
            match *b {
                FeaturePointBinding::Vertex { mesh, vertex } => {
                    labels.push(p.to_string());
                    meshes.push(mesh as i64);
                    vertices.push(i64::from(vertex));
                }
                FeaturePointBinding::Position(v) => {
                    plabels.push(p.to_string());
                    positions.push(v);
                }
            }
        }
        self.line(1, "fdp FaceKitFDP {");
        self.strings(2, "featurePoints", labels);
        self.ints(2, "mesh", meshes);
        self.ints(2, "vertex", vertices);
        if !plabels.is_empty() {
            self.strings(2, "positionPoints", plabels);
            self.vec3s(2, "positions", &positions);
        }
        self.line(1, "}");
        self.raw("}\n");
    }

    fn fat(
        &mut self,
        _model: &FaceModel,
        fat: &crate::model::FaceAnimationTable,
        mesh_defs: &[String],
        transform_defs: &[String],
    ) {
        self.raw("\nFaceKitFAT {\n");
        let (field, n, what) = match fat.target {
            FatTarget::LowLevel(n) => ("fap", n, crate::fap::info(n).map(|f| f.name)),
            FatTarget::Viseme(n) => (
                "viseme",
                usize::from(n),
                crate::viseme::info(usize::from(n)).map(|v| v.name),
            ),
            FatTarget::Expression(n) => (
                "expression",
                usize::from(n),
                crate::expression::info(usize::from(n)).map(|e| e.name),
            ),
        };
        self.line(1, &format!("{field} {n}  # {}", what.unwrap_or("?")));
        if !fat.meshes.is_empty() {
            self.line(1, "meshTables [");
            for t in &fat.meshes {
                self.line(2, "FaceKitMeshTable {");
                self.line(3, &format!("target USE {}", mesh_defs[t.mesh]));
                self.ints(3, "vertices", t.vertices.iter().map(|&v| i64::from(v)));
                self.line(3, "interpolator CoordinateInterpolator {");
                self.floats(4, "key", &t.borders);
                let n = t.vertices.len();
                self.list_grouped(
                    4,
                    "keyValue",
                    t.displacements.iter().map(|v| vec3(*v)),
                    ", ",
                    n,
                );
                self.line(3, "}");
                self.line(2, "}");
            }
            self.line(1, "]");
        }
        if !fat.transforms.is_empty() {
            self.line(1, "transformTables [");
            for t in &fat.transforms {
                self.line(2, "FaceKitTransformTable {");
                self.line(3, &format!("target USE {}", transform_defs[t.transform]));
                if t.rotations.is_empty() && t.translations.is_empty() && t.scales.is_empty() {
                    self.floats(3, "key", &t.borders);
                }
                if !t.rotations.is_empty() {
                    self.line(3, "rotation OrientationInterpolator {");
                    self.floats(4, "key", &t.borders);
                    self.list(
                        4,
                        "keyValue",
                        t.rotations.iter().map(|r| rotation(*r)),
                        ", ",
                    );
                    self.line(3, "}");
                }
                for (name, values) in [("translation", &t.translations), ("scale", &t.scales)] {
                    if !values.is_empty() {
                        self.line(3, &format!("{name} PositionInterpolator {{"));
                        self.floats(4, "key", &t.borders);
                        self.vec3s(4, "keyValue", values);
                        self.line(3, "}");
                    }
                }
                self.line(2, "}");
            }
            self.line(1, "]");
        }
        self.raw("}\n");
    }
}

fn vec3(v: Vec3) -> String {
    format!("{} {} {}", float(v.x), float(v.y), float(v.z))
}

fn floats3(v: [f32; 3]) -> String {
    format!("{} {} {}", float(v[0]), float(v[1]), float(v[2]))
}

fn rotation(r: [f32; 4]) -> String {
    format!(
        "{} {} {} {}",
        float(r[0]),
        float(r[1]),
        float(r[2]),
        float(r[3])
    )
}

/// Whether a field's value differs from its default bit for bit: `==` would
/// call -0.0 equal to a default 0.0 and leave it out, and the file would read
/// back +0.0 (`read(write(m)) == m` holds to the bit).
fn differs(value: &[f32], default: &[f32]) -> bool {
    value
        .iter()
        .zip(default)
        .any(|(v, d)| v.to_bits() != d.to_bits())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_shortest_and_exact() {
        for x in [
            0.0f32,
            -0.0,
            1.0,
            0.1,
            -2.5,
            1e-7,
            f32::MAX,
            f32::MIN_POSITIVE,
            1e-45,
            123456.79,
            1024.0,
        ] {
            let s = float(x);
            assert_eq!(s.parse::<f32>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(float(1.0), "1");
        assert_eq!(float(1e-7), "1e-7");
        assert_eq!(float(0.25), "0.25");
        assert_eq!(float(1e20), "1e20");
    }

    #[test]
    fn strings_escape_quotes_and_backslashes() {
        assert_eq!(string(r#"a "b" \c"#), r#""a \"b\" \\c""#);
    }
}
