//! Integration tests of `fat::import`: fixtures the project wrote in
//! `tests/data/import/` and the real files of `$FACEKIT_CORPUS`.

mod import;
