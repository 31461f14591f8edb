//! Conformance runners over the shared corpus: does facekit's `vrml-parser` accept what is
//! valid, reject what is not (at the right place), write every accepted file back byte for
//! byte, and pretty-print it to something that parses back equal in meaning?
//!
//! Principal types:
//! * [`Expectations`]: what each corpus file should do, from `expectations.toml` (file by
//!   file, each with a reason) and OpenVRML's `testsuite.at` ([`testsuite_at`]);
//! * [`corpus::SceneFile`] and [`corpus::discover`]: the scene files of corpus folders, named
//!   by their corpus folder; [`corpus::classify`] tells classic encoding from X3D XML/binary;
//! * [`Record`] from [`check_file`]: one file's outcome and whether its expectation held;
//! * [`summarise`] / [`summary_table`] / [`json_line`]: the runner's output.
//!
//! The `spec-run` binary drives these over folders or files; the corpus integration tests
//! (`tests/tests.rs`) run them over each corpus folder.
//!
//! ```no_run
//! use spec_tests::{Expectations, check_all, corpus, summarise, summary_table};
//! let vrml = std::path::Path::new("/work/shared/corpus/vrml");
//! let ex = Expectations::bundled(vrml).unwrap();
//! let files = corpus::discover(&[vrml.join("threejs-vrml")]).unwrap();
//! let records = check_all(&files, &ex);
//! print!("{}", summary_table(&summarise(&records)));
//! assert!(records.iter().all(|r| r.held()));
//! ```

#![forbid(unsafe_code)]

pub mod check;
pub mod corpus;
pub mod expectations;
pub mod report;
pub mod testsuite_at;

pub use check::{Record, ReportedError, Status, check_all, check_file, position_matches};
pub use expectations::{Expectation, Expectations, KnownFailure, Outcome, Position};
pub use report::{FolderSummary, json_line, summarise, summary_table};
