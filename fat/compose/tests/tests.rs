//! fat-compose's integration tests: targets made by deforming faces with
//! their own FATs through the player engine, composed back and played.

mod support;

mod corpus;
mod demo;
mod errors;
mod morph_sets;
mod transforms;
