//! The JSON view of a table: what `glory lut inspect --json` prints and the HTTP API returns for
//! `Accept: application/json`. A contract (keep the names): every array of the table by its field
//! name, P11 and DoLP as rows per wavelength.

use crate::Table;

/// The inspect view of a table, as `glory lut inspect --json` prints it and the HTTP API returns it
/// for `Accept: application/json` (a contract: keep the names).
pub fn table_json(t: &Table) -> serde_json::Value {
    let rows = |v: &[f64]| -> Vec<Vec<f64>> {
        v.chunks(t.angles_deg.len().max(1))
            .map(|r| r.to_vec())
            .collect()
    };
    serde_json::json!({
        "id": t.id.as_str(),
        "key": t.key,
        "wavelengths_nm": t.wavelengths_nm,
        "angles_deg": t.angles_deg,
        "cext_um2": t.cext_um2,
        "csca_um2": t.csca_um2,
        "cabs_um2": t.cabs_um2,
        "ssa": t.ssa,
        "g": t.g,
        "cback_um2_sr": t.cback_um2_sr,
        "p11": rows(&t.p11),
        "dolp": rows(&t.dolp),
        "moments": t.moments,
        "tolerance": t.tolerance,
        "error_estimate": t.error_estimate,
        "precision": t.precision.as_str(),
    })
}
