//! Integration tests of vrml-parser: one binary, a module per area.

mod corpus;
