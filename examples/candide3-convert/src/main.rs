//! Example: convert CANDIDE-3 into a facekit face model file.

fn main() {}
