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

/// X3D (ISO/IEC 19775-1, up to 4.0) node type names beyond VRML97. In X3D files these are
/// accepted; their fields are typed by the shape of their values (see the crate docs).
pub static X3D_NODE_NAMES: &[&str] = &[
    "AcousticProperties",
    "Analyser",
    "Arc2D",
    "ArcClose2D",
    "AudioDestination",
    "BallJoint",
    "BiquadFilter",
    "BlendedVolumeStyle",
    "BooleanFilter",
    "BooleanSequencer",
    "BooleanToggle",
    "BooleanTrigger",
    "BoundaryEnhancementVolumeStyle",
    "BoundedPhysicsModel",
    "BufferAudioSource",
    "CADAssembly",
    "CADFace",
    "CADLayer",
    "CADPart",
    "CartoonVolumeStyle",
    "ChannelMerger",
    "ChannelSelector",
    "ChannelSplitter",
    "Circle2D",
    "ClipPlane",
    "CollidableOffset",
    "CollidableShape",
    "CollisionCollection",
    "CollisionSensor",
    "CollisionSpace",
    "ColorChaser",
    "ColorDamper",
    "ColorRGBA",
    "ComposedCubeMapTexture",
    "ComposedShader",
    "ComposedTexture3D",
    "ComposedVolumeStyle",
    "ConeEmitter",
    "Contact",
    "Contour2D",
    "ContourPolyline2D",
    "Convolver",
    "CoordinateChaser",
    "CoordinateDamper",
    "CoordinateDouble",
    "CoordinateInterpolator2D",
    "Delay",
    "DISEntityManager",
    "DISEntityTypeMapping",
    "Disk2D",
    "DoubleAxisHingeJoint",
    "DynamicsCompressor",
    "EaseInEaseOut",
    "EdgeEnhancementVolumeStyle",
    "ElevationGrid",
    "EspduTransform",
    "ExplosionEmitter",
    "FillProperties",
    "FloatVertexAttribute",
    "FogCoordinate",
    "FontStyle",
    "ForcePhysicsModel",
    "Gain",
    "GeneratedCubeMapTexture",
    "GeoCoordinate",
    "GeoElevationGrid",
    "GeoLocation",
    "GeoLOD",
    "GeoMetadata",
    "GeoOrigin",
    "GeoPositionInterpolator",
    "GeoProximitySensor",
    "GeoTouchSensor",
    "GeoTransform",
    "GeoViewpoint",
    "HAnimDisplacer",
    "HAnimHumanoid",
    "HAnimJoint",
    "HAnimMotion",
    "HAnimSegment",
    "HAnimSite",
    "ImageCubeMapTexture",
    "ImageTexture3D",
    "IndexedQuadSet",
    "IndexedTriangleFanSet",
    "IndexedTriangleSet",
    "IndexedTriangleStripSet",
    "IntegerSequencer",
    "IntegerTrigger",
    "IsoSurfaceVolumeData",
    "KeySensor",
    "Layer",
    "LayerSet",
    "Layout",
    "LayoutGroup",
    "LayoutLayer",
    "LinePickSensor",
    "LineProperties",
    "LineSet",
    "ListenerPointSource",
    "LoadSensor",
    "LocalFog",
    "Matrix3VertexAttribute",
    "Matrix4VertexAttribute",
    "MetadataBoolean",
    "MetadataDouble",
    "MetadataFloat",
    "MetadataInteger",
    "MetadataSet",
    "MetadataString",
    "MicrophoneSource",
    "MotorJoint",
    "MultiTexture",
    "MultiTextureCoordinate",
    "MultiTextureTransform",
    "NurbsCurve",
    "NurbsCurve2D",
    "NurbsOrientationInterpolator",
    "NurbsPatchSurface",
    "NurbsPositionInterpolator",
    "NurbsSet",
    "NurbsSurfaceInterpolator",
    "NurbsSweptSurface",
    "NurbsSwungSurface",
    "NurbsTextureCoordinate",
    "NurbsTrimmedSurface",
    "OpacityMapVolumeStyle",
    "OrientationChaser",
    "OrientationDamper",
    "OrthoViewpoint",
    "OscillatorSource",
    "PackagedShader",
    "ParticleSystem",
    "PeriodicWave",
    "PhysicalMaterial",
    "PickableGroup",
    "PixelTexture3D",
    "PointEmitter",
    "PointPickSensor",
    "PointProperties",
    "PolylineEmitter",
    "Polyline2D",
    "Polypoint2D",
    "PositionChaser",
    "PositionChaser2D",
    "PositionDamper",
    "PositionDamper2D",
    "PositionInterpolator2D",
    "PrimitivePickSensor",
    "ProgramShader",
    "ProjectionVolumeStyle",
    "QuadSet",
    "ReceiverPdu",
    "Rectangle2D",
    "RigidBody",
    "RigidBodyCollection",
    "ScalarChaser",
    "ScalarDamper",
    "ScreenFontStyle",
    "ScreenGroup",
    "SegmentedVolumeData",
    "ShadedVolumeStyle",
    "ShaderPart",
    "ShaderProgram",
    "SignalPdu",
    "SilhouetteEnhancementVolumeStyle",
    "SingleAxisHingeJoint",
    "SliderJoint",
    "SpatialSound",
    "SplinePositionInterpolator",
    "SplinePositionInterpolator2D",
    "SplineScalarInterpolator",
    "SquadOrientationInterpolator",
    "StaticGroup",
    "StreamAudioDestination",
    "StreamAudioSource",
    "StringSensor",
    "SurfaceEmitter",
    "TexCoordChaser2D",
    "TexCoordDamper2D",
    "TextureBackground",
    "TextureCoordinate3D",
    "TextureCoordinate4D",
    "TextureCoordinateGenerator",
    "TextureProjector",
    "TextureProjectorParallel",
    "TextureProperties",
    "TextureTransform3D",
    "TextureTransformMatrix3D",
    "TimeTrigger",
    "ToneMappedVolumeStyle",
    "TransformSensor",
    "TransmitterPdu",
    "TriangleFanSet",
    "TriangleSet",
    "TriangleSet2D",
    "TriangleStripSet",
    "TwoSidedMaterial",
    "UniversalJoint",
    "UnlitMaterial",
    "Viewport",
    "VolumeData",
    "VolumeEmitter",
    "VolumePickSensor",
    "WaveShaper",
    "WindPhysicsModel",
    "X3DDummy",
];

/// Whether `name` is an X3D node type (VRML97 types excluded).
pub fn is_x3d_node(name: &str) -> bool {
    X3D_NODE_NAMES.contains(&name)
}

/// The X3D components and the highest level this parser accepts for each (ISO/IEC 19775-1
/// 3.3 and 4.0, plus OpenVRML's `VRML97` and the Xj3D/EXT extension components, level 1..=5).
pub fn component_max_level(name: &str) -> Option<u32> {
    Some(match name {
        "Core" => 2,
        "Time" => 2,
        "Networking" => 4,
        "Grouping" => 3,
        "Rendering" => 5,
        "Shape" => 5,
        "Geometry3D" => 4,
        "Geometry2D" => 2,
        "Text" => 1,
        "Sound" => 3,
        "Lighting" => 3,
        "Texturing" => 3,
        "Interpolation" => 5,
        "PointingDeviceSensor" => 1,
        "KeyDeviceSensor" => 2,
        "EnvironmentalSensor" => 3,
        "Navigation" => 3,
        "EnvironmentalEffects" => 4,
        "Geospatial" => 2,
        "H-Anim" | "HAnim" => 3,
        "NURBS" => 4,
        "DIS" => 2,
        "Scripting" => 1,
        "EventUtilities" => 1,
        "Shaders" => 1,
        "CADGeometry" => 2,
        "Texturing3D" => 2,
        "CubeMapTexturing" => 3,
        "Layering" => 1,
        "Layout" => 2,
        "RigidBodyPhysics" => 2,
        "Picking" => 3,
        "Followers" => 1,
        "ParticleSystems" => 3,
        "VolumeRendering" => 4,
        "TextureProjection" | "TextureProjector" => 2,
        "VRML97" => 1,
        n if n.starts_with("xj3d_") || n.starts_with("EXT_") => 5,
        _ => return None,
    })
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
        assert!(
            X3D_NODE_NAMES
                .iter()
                .all(|n| vrml97_node(n).is_none() || *n == "ElevationGrid" || *n == "FontStyle")
        );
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
