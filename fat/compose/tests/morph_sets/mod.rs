//! Tests of the baked morph sets (added with them).
