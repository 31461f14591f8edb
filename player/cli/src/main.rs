//! The facekit command.

fn main() {}
