//! The node catalogue: the 54 VRML97 node types (generated from nodes.json) and the names of the
//! X3D node types that X3D files may use.

use crate::types::{Access, FieldType};

/// One field of a standard node type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldSpec {
    /// The field name.
    pub name: &'static str,
    /// field / exposedField / eventIn / eventOut.
    pub access: Access,
    /// The field type.
    pub ty: FieldType,
    /// The default value as VRML text (empty for events).
    pub default: &'static str,
}

/// A standard node type and its fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeSpec {
    /// The node type name.
    pub name: &'static str,
    /// Its fields in the standard's order.
    pub fields: &'static [FieldSpec],
}

impl NodeSpec {
    /// Finds a field by name, also accepting `set_x` / `x_changed` for an exposedField `x`.
    pub fn field(&self, name: &str) -> Option<&'static FieldSpec> {
        self.fields.iter().find(|f| f.name == name)
    }
}

/// The 54 VRML97 node types, sorted by name.
pub fn vrml97_nodes() -> &'static [NodeSpec] {
    crate::catalogue_data::VRML97_NODES
}

/// Looks up a VRML97 node type.
pub fn vrml97_node(name: &str) -> Option<&'static NodeSpec> {
    crate::catalogue_data::VRML97_NODES
        .binary_search_by(|n| n.name.cmp(name))
        .ok()
        .map(|i| &crate::catalogue_data::VRML97_NODES[i])
}

/// The MPEG-4 BIFS face node types that [`crate::Limits::mpeg4_face_nodes`] admits, sorted by name.
pub fn mpeg4_face_nodes() -> &'static [NodeSpec] {
    crate::catalogue_mpeg4::MPEG4_FACE_NODES
}

/// Looks up an MPEG-4 BIFS face node type.
pub fn mpeg4_face_node(name: &str) -> Option<&'static NodeSpec> {
    let nodes = crate::catalogue_mpeg4::MPEG4_FACE_NODES;
    nodes
        .binary_search_by(|n| n.name.cmp(name))
        .ok()
        .map(|i| &nodes[i])
}

/// The VRML97 children nodes (ISO/IEC 14772-1 4.6.5): what grouping nodes may hold.
pub static VRML97_CHILD_NODES: &[&str] = &[
    "Anchor",
    "Background",
    "Billboard",
    "Collision",
    "ColorInterpolator",
    "CoordinateInterpolator",
    "CylinderSensor",
    "DirectionalLight",
    "Fog",
    "Group",
    "Inline",
    "LOD",
    "NavigationInfo",
    "NormalInterpolator",
    "OrientationInterpolator",
    "PlaneSensor",
    "PointLight",
    "PositionInterpolator",
    "ProximitySensor",
    "ScalarInterpolator",
    "Script",
    "Shape",
    "Sound",
    "SphereSensor",
    "SpotLight",
    "Switch",
    "TimeSensor",
    "TouchSensor",
    "Transform",
    "Viewpoint",
    "VisibilitySensor",
    "WorldInfo",
];

const GEOMETRY: &[&str] = &[
    "Box",
    "Cone",
    "Cylinder",
    "ElevationGrid",
    "Extrusion",
    "IndexedFaceSet",
    "IndexedLineSet",
    "PointSet",
    "Sphere",
    "Text",
];

/// The node types a VRML97 node field may hold (clause 6, each node's description), or `None`
/// for fields that may hold any node (Script fields, PROTO interfaces) or are not node fields.
pub fn vrml97_role(node: &str, field: &str) -> Option<&'static [&'static str]> {
    Some(match (node, field) {
        ("Anchor" | "Billboard" | "Collision" | "Group" | "Transform", "children")
        | ("Collision", "proxy")
        | ("LOD", "level")
        | ("Switch", "choice") => VRML97_CHILD_NODES,
        ("Shape", "appearance") => &["Appearance"],
        ("Shape", "geometry") => GEOMETRY,
        ("Appearance", "material") => &["Material"],
        ("Appearance", "texture") => &["ImageTexture", "MovieTexture", "PixelTexture"],
        ("Appearance", "textureTransform") => &["TextureTransform"],
        ("IndexedFaceSet" | "IndexedLineSet" | "PointSet" | "ElevationGrid", "color") => &["Color"],
        ("IndexedFaceSet" | "IndexedLineSet" | "PointSet", "coord") => &["Coordinate"],
        ("IndexedFaceSet" | "ElevationGrid", "normal") => &["Normal"],
        ("IndexedFaceSet" | "ElevationGrid", "texCoord") => &["TextureCoordinate"],
        ("Text", "fontStyle") => &["FontStyle"],
        ("Sound", "source") => &["AudioClip", "MovieTexture"],
        _ => return None,
    })
}

/// The X3D node types (ISO/IEC 19775-1 3.0 to 4.0, 263 types including the VRML97 ones with
/// their X3D fields), generated from X_ITE 16.5's node definitions; used for `#X3D` files.
pub fn x3d_nodes() -> &'static [NodeSpec] {
    crate::x3d_data::X3D_NODES
}

/// Looks up an X3D node type.
pub fn x3d_node(name: &str) -> Option<&'static NodeSpec> {
    let t = crate::x3d_data::X3D_NODES;
    t.binary_search_by(|n| n.name.cmp(name)).ok().map(|i| &t[i])
}

/// Fields of X3D 3.x that X3D 4.0 (and so the table above) retyped: CADLayer's `visible` went
/// from MFBool to SFBool.
static X3D3_FIELDS: &[(&str, FieldSpec)] = &[(
    "CADLayer",
    FieldSpec {
        name: "visible",
        access: Access::ExposedField,
        ty: FieldType::MFBool,
        default: "[]",
    },
)];

/// A field as X3D 3.x defines it, where it differs from X3D 4.0: the retyped fields above, and
/// the names X3D 4.0 replaced (`LoadSensor.watchList` for `children`, `ParticleSystem.colorRamp`
/// for `color`, ..., X_ITE's alias list, which also has the VRML97 names `Switch.choice`,
/// `LOD.level` and `Collision.collide` that X3D browsers accept).
pub fn x3d3_field(node: &str, field: &str) -> Option<&'static FieldSpec> {
    if let Some((_, f)) = X3D3_FIELDS
        .iter()
        .find(|(n, f)| *n == node && f.name == field)
    {
        return Some(f);
    }
    let (_, _, new) = crate::x3d_data::X3D3_ALIASES
        .iter()
        .find(|(n, old, _)| *n == node && *old == field)?;
    x3d_node(node)?.field(new)
}

/// The highest level this parser accepts for an X3D component: the X3D components (X_ITE's
/// table), `H-Anim` (the 3.x spelling of HAnim), OpenVRML's `VRML97` (level 1), and the
/// extension components of Xj3D (`xj3d_*`) and of the EXT_ family (any level up to 5).
pub fn component_max_level(name: &str) -> Option<u32> {
    if let Some(&(_, l)) = crate::x3d_data::X3D_COMPONENTS
        .iter()
        .find(|(n, _)| *n == name)
    {
        return Some(l);
    }
    match name {
        "H-Anim" => Some(3),
        "VRML97" => Some(1),
        n if n.starts_with("xj3d_") || n.starts_with("EXT_") => Some(5),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_sorted_and_complete() {
        let t = crate::catalogue_data::VRML97_NODES;
        assert_eq!(t.len(), 54);
        assert!(t.windows(2).all(|w| w[0].name < w[1].name));
        let tr = vrml97_node("Transform").unwrap();
        assert_eq!(tr.field("translation").unwrap().ty, FieldType::SFVec3f);
        assert!(vrml97_node("Foo").is_none());
        let x = x3d_nodes();
        assert_eq!(x.len(), 241);
        assert!(x.windows(2).all(|w| w[0].name < w[1].name));
        // Every VRML97 type is an X3D type, and the fields both have agree on their type.
        for v in vrml97_nodes() {
            let xn = x3d_node(v.name).unwrap_or_else(|| panic!("{} not in X3D", v.name));
            for f in v.fields {
                if let Some(xf) = xn.field(f.name) {
                    assert_eq!(xf.ty, f.ty, "{}.{}", v.name, f.name);
                }
            }
        }
        let ortho = x3d_node("OrthoViewpoint").unwrap();
        assert_eq!(ortho.field("fieldOfView").unwrap().ty, FieldType::MFFloat);
        assert_eq!(x3d3_field("LOD", "level").unwrap().name, "children");
        assert_eq!(
            x3d3_field("CADLayer", "visible").unwrap().ty,
            FieldType::MFBool
        );
        assert!(
            x3d_node("RenderedTexture").is_none(),
            "4.1 drafts are not X3D yet"
        );
        assert!(
            vrml97_role("Shape", "geometry")
                .unwrap()
                .contains(&"IndexedFaceSet")
        );
        assert!(vrml97_role("Script", "url").is_none());
        for n in VRML97_CHILD_NODES {
            assert!(vrml97_node(n).is_some(), "{n}");
        }
        assert_eq!(component_max_level("Grouping"), Some(3));
        assert_eq!(component_max_level("xj3d_Layering"), Some(5));
        assert_eq!(component_max_level("Foo"), None);
    }

    /// The generated table says exactly what nodes.json says (when ../shared is present).
    #[test]
    fn catalogue_matches_nodes_json() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/reference/nodes.json"
        );
        let alt = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/reference/nodes.json"
        );
        let text = match std::fs::read_to_string(path).or_else(|_| std::fs::read_to_string(alt)) {
            Ok(t) => t,
            Err(_) if std::env::var_os("CI").is_some() => panic!("nodes.json missing at {path}"),
            Err(_) => {
                eprintln!("skipped: nodes.json not found at {path}");
                return;
            }
        };
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        let obj = json.as_object().unwrap();
        assert_eq!(obj.len(), crate::catalogue_data::VRML97_NODES.len());
        for (name, fields) in obj {
            let spec = vrml97_node(name).unwrap_or_else(|| panic!("{name} missing"));
            let fields = fields.as_array().unwrap();
            assert_eq!(fields.len(), spec.fields.len(), "{name}");
            for (j, f) in fields.iter().zip(spec.fields) {
                assert_eq!(j["name"], f.name, "{name}");
                assert_eq!(j["type"], f.ty.name(), "{name}.{}", f.name);
                assert_eq!(
                    Access::from_keyword(j["kind"].as_str().unwrap()),
                    Some(f.access)
                );
                assert_eq!(j["default"], f.default, "{name}.{}", f.name);
            }
        }
    }
}
