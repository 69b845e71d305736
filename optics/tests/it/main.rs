//! The integration tests of glory-optics, one binary with a module per subject.
//!
//! Tests that read the project's shared/ reference data or drive a Python check (colour-science,
//! miepython; the scripts are in `tests/`) find them through `glory-testkit`: where one is missing
//! the test prints one line saying what and passes, and under `GLORY_REQUIRE_ALL=1` it fails
//! instead. A check that runs and disagrees always fails.

use proptest::test_runner::{Config as ProptestConfig, FileFailurePersistence};

mod approx;
mod builder_vs_brute_force;
mod builder_vs_scatrs;
mod colour;
mod distribution;
mod legendre;
mod polydisperse;
mod properties;
mod rayleigh;
mod reference;
mod scatrs_crosscheck;
mod solar;
mod species;
mod water;

/// proptest's configuration for this binary: `cases` cases, and the failures it finds kept beside
/// the test's source file as `<file stem>.proptest-regressions` (`properties.proptest-regressions`)
/// and replayed first. (proptest's default would put them under `tests/proptest-regressions/`,
/// since the folder of the sources holds a `main.rs`.)
fn proptest_config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

/// The path of one of the Python checks in `tests/`.
fn python_script(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(name)
}
