//! Helpers shared by the test modules.

/// The corpus root (skip or fail by `facekit-test-support`'s rule) and its
/// `.fap` files.
pub use facekit_test_support::corpus::{fap_files, root as corpus};

/// proptest settings that keep failures in `proptest-regressions/<name>.txt`
/// beside the crate's Cargo.toml (integration tests have no lib.rs for the
/// default persistence to find).
pub fn proptest_config(name: &str, cases: u32) -> proptest::test_runner::Config {
    let path = format!(
        "{}/proptest-regressions/{name}.txt",
        env!("CARGO_MANIFEST_DIR")
    );
    proptest::test_runner::Config {
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(Box::leak(path.into_boxed_str())),
        )),
        cases,
        ..proptest::test_runner::Config::default()
    }
}
