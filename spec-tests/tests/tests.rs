//! spec-tests' one integration-test binary: the corpus runs and the parser properties.

#[path = "it/corpus.rs"]
mod corpus;
#[path = "it/properties.rs"]
mod properties;
#[path = "it/scene_gen.rs"]
mod scene_gen;

/// The VRML97 node catalogue as the generator wants it, from vrml-parser's table (which that
/// crate checks against ../shared/reference/nodes.json).
pub fn catalogue() -> Vec<scene_gen::NodeDef> {
    vrml_parser::catalogue::vrml97_nodes()
        .iter()
        .map(|n| scene_gen::NodeDef {
            name: n.name.to_string(),
            fields: n
                .fields
                .iter()
                .map(|f| scene_gen::FieldDef {
                    name: f.name.to_string(),
                    access: f.access.keyword(),
                    ty: f.ty.name(),
                })
                .collect(),
        })
        .collect()
}

/// Writes past the test harness's output capture, so a note is seen even when its test passes.
pub use facekit_test_support::note as loud;
