//! Cheap tables for the export tests, built here at a coarse tolerance.

use glory_format::Table;
use glory_request::{StrOr, TableSpec};
use std::path::PathBuf;

/// A table of gamma-distributed water droplets.
pub fn table(reff_um: f64, wavelengths: &str, angles: &str, tolerance: f64) -> Table {
    let spec = TableSpec {
        distribution: StrOr::Str(format!("gamma:reff_um={reff_um},veff=0.1")),
        wavelengths_nm: StrOr::Str(wavelengths.into()),
        angles_deg: StrOr::Str(angles.into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(tolerance),
        precision: Some(glory_format::Precision::F64),
    };
    let p = glory_request::prepare(&spec).unwrap();
    glory_request::build(&p, &|_| {}).unwrap()
}

/// A full-sphere table at 550 nm, 5 µm: angles every `step` degrees from 0° to 180°.
pub fn sphere(step: f64, tolerance: f64) -> Table {
    let n = (180.0 / step).round() as usize + 1;
    table(5.0, "550", &format!("0:180:{n}"), tolerance)
}

/// A script beside the tests.
pub fn script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(name)
}

/// A fresh temporary folder.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}
