//! Integration tests of vrml-parser: one binary, a module per area.

mod corpus;
mod errors;
mod exactness;
mod lenient;
mod lossless;
mod props;
mod reading;
mod semantics;
mod x3d_limits;
mod x3d_xml;

use std::path::PathBuf;

/// A fixture of `tests/data/`, as text.
pub fn fixture(name: &str) -> (String, vrml_parser::Document) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    let doc = vrml_parser::load(&path).unwrap_or_else(|e| panic!("{e}"));
    (std::fs::read_to_string(&path).unwrap(), doc)
}
