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
}
