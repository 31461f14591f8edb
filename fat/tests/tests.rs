//! Integration tests of the `fat` crate, one module per area.

mod corpus;
mod eval;
mod format;
mod import;
mod strategies;
mod tables;
mod validation;
mod vrml_scene;
