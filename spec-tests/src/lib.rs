//! Conformance runners over the shared corpus.
