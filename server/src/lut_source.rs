//! The real table source: requests through the request layer (`glory_request`: the same
//! expansion, keys and errors as `glory lut build`), tables from the optics table builder. No
//! physics here: only the translation between the service's terms and those crates.

use glory_format::Table;

use crate::source::{ComputeError, CostedKey, FieldError, TableSource, TableSpec};

/// Tables from the exact builder.
#[derive(Debug, Default, Clone, Copy)]
pub struct LutSource;

impl TableSource for LutSource {
    fn prepare(&self, spec: &TableSpec) -> Result<CostedKey, FieldError> {
        let p = glory_request::prepare(spec)?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
        Ok(CostedKey {
            key: p.key,
            id: p.id,
            estimated_seconds: p.estimate.core_seconds / cores,
            cost_units: p.estimate.term_angle_products,
        })
    }

    fn compute(
        &self,
        prepared: &CostedKey,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<Table, ComputeError> {
        let p = glory_request::prepare_key(prepared.key.clone()).map_err(|e| ComputeError {
            message: e.to_string(),
            pointer: Some(e.pointer),
        })?;
        glory_request::build(&p, progress).map_err(|e| ComputeError::new(e.to_string()))
    }

    /// The builder's peak memory above the process's, by [`peak_bytes_of`].
    fn peak_bytes(&self, prepared: &CostedKey) -> f64 {
        match glory_request::prepare_key(prepared.key.clone()) {
            Ok(p) => peak_bytes_of(&p),
            // A key that does not prepare fails before any work.
            Err(_) => 0.0,
        }
    }
}

/// The builder's peak memory, bytes, above what the process held before: a model fitted to the
/// peak resident set (`VmHWM`) of one `glory-server` building one table, eight tables from 6 to
/// 96 MB (2 to 1801 angles, 3 to 21 wavelengths, r_eff 4 to 20 µm, tolerance 1e-2 and 1e-3; two
/// build threads; BENCHMARKS.md, "Service: memory of a computation"), where it is within 6 % of
/// every measurement, and taken 1.25 times for margin. Memory grows with the angles, and per
/// angle with the radii of a wavelength (the panels' sums; two wavelengths are built at once)
/// and the largest order (the angular functions' tables); not with the number of wavelengths.
pub fn peak_bytes_of(p: &glory_request::TablePlan) -> f64 {
    const BASE: f64 = 3.3e6;
    const PER_ANGLE: f64 = -14.9e3;
    const PER_ANGLE_RADIUS: f64 = 0.578;
    const PER_ANGLE_ORDER: f64 = 228.0;
    const MARGIN: f64 = 1.25;
    let r = &p.request;
    let nw = r.wavelengths_nm.len().max(1) as f64;
    let na = r.angles_deg.len() as f64;
    let radii = p.estimate.radii / nw;
    let (_, r_max) = r.distribution.range();
    let l_min = r
        .wavelengths_nm
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // The largest order summed: x + 4.05 x^⅓ + 2 at the largest size parameter (Wiscombe 1980).
    let x = 2.0 * std::f64::consts::PI * r.medium_index * r_max / (l_min / 1000.0);
    let order = x + 4.05 * x.cbrt() + 2.0;
    let per_angle = (PER_ANGLE + PER_ANGLE_RADIUS * radii + PER_ANGLE_ORDER * order).max(0.0);
    let bytes = MARGIN * (BASE + na * per_angle);
    if bytes.is_finite() { bytes } else { f64::MAX }
}
