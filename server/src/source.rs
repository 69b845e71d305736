//! The boundary between the service and whatever makes tables.
//!
//! The server holds no physics. Turning a request body into a [`TableKey`], estimating what the
//! table costs and computing it all go through a [`TableSource`]; the server only caches, shares,
//! limits and serves. The real source is the table builder (`lut_source.rs`, wired in `main.rs`); the
//! tests plug in a made-up source of their own (the `glory-tests` crate's `SyntheticSource`).

use std::fmt;

use glory_format::{Table, TableId, TableKey};
pub use glory_request::{FieldError, TableSpec};

/// Something that turns POST bodies into tables.
pub trait TableSource: Send + Sync + 'static {
    /// Check a request (a POST body, or a picture's table) and key it. Errors carry a JSON pointer
    /// (e.g. "/distribution"), a message, and the allowed range/values. Must be cheap: it runs on
    /// the request path, before any cost check.
    fn prepare(&self, spec: &TableSpec) -> Result<CostedKey, FieldError>;

    /// Compute the table (blocking, CPU-bound; called on a blocking thread); report progress in
    /// [0, 1] through the callback. The table's key must be `prepared.key`.
    fn compute(
        &self,
        prepared: &CostedKey,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<Table, ComputeError>;

    /// The computation's estimated peak memory, bytes, above what the process held before it
    /// started: the memory admission (`pools.rs`) goes by it. The default knows nothing: 0.
    fn peak_bytes(&self, prepared: &CostedKey) -> f64 {
        let _ = prepared;
        0.0
    }

    /// Whether a table's wavelengths are computed independently of each other, each to the same
    /// numbers whatever other wavelengths the table holds: then a big table may be split into
    /// wavelength chunks computed apart and put together (`chunks.rs`). False unless a source says.
    fn splits_by_wavelength(&self) -> bool {
        false
    }

    /// [`TableSource::compute`] for a job: progress through `job`, which also says when the job
    /// has been cancelled. A source that can stop between parts of its work checks
    /// [`JobProgress::cancelled`] there; every source stops at its next progress report anyway
    /// (the service's [`JobProgress::report`] unwinds a cancelled computation, see `jobs.rs`).
    fn compute_job(
        &self,
        prepared: &CostedKey,
        job: &dyn JobProgress,
    ) -> Result<Table, ComputeError> {
        self.compute(prepared, &|f| job.report(f))
    }

    /// A quick **approximate** stand-in for the table `spec` names, for a picture's preview
    /// (`GET /v1/preview.png`): made by a cheap method inside its measured domain, estimated at
    /// most `max_seconds`, or refused (`Err`, naming why). Blocking and CPU-bound, like
    /// [`TableSource::compute`]. The table carries the exact table's key, so it must never be
    /// cached, stored or served as a table: the service renders one picture from it and drops
    /// it. The default makes none.
    fn preview(&self, spec: &TableSpec, max_seconds: f64) -> Result<PreviewTable, ComputeError> {
        let _ = (spec, max_seconds);
        Err(ComputeError::new(
            "this server's table source makes no approximate previews",
        ))
    }
}

/// An approximate table made by [`TableSource::preview`], and how.
#[derive(Debug, Clone)]
pub struct PreviewTable {
    /// The numbers, in the layout of the exact table (and under its key: never store it).
    pub table: Table,
    /// The method's short name (`van-de-hulst`, `exact-wavelengths`), as in docs/approximations.md.
    pub method: String,
    /// The method's setting (`panel_dx=1`, `wavelengths=6,tolerance=0.1`).
    pub setting: String,
    /// Why a cheaper method was not used, when one was refused for this table.
    pub fallback_reason: Option<String>,
    /// The estimated seconds of the approximate build.
    pub estimated_seconds: f64,
}

/// What a computation reports to, and learns from, its job.
pub trait JobProgress: Sync {
    /// The fraction of the work done, in [0, 1].
    fn report(&self, fraction: f64);
    /// True once the job is cancelled: the computation should stop.
    fn cancelled(&self) -> bool;
}

/// A table key checked by a source: what to compute, its id, and what it will cost.
#[derive(Debug, Clone)]
pub struct CostedKey {
    /// The table's key.
    pub key: TableKey,
    /// `key.id()`.
    pub id: TableId,
    /// Estimated wall time of [`TableSource::compute`] on one worker, seconds.
    pub estimated_seconds: f64,
    /// Estimated work: radii × wavelengths × terms × angles.
    pub cost_units: f64,
}

/// Why a table could not be computed. The request was valid as far as
/// [`TableSource::prepare`] could tell, so this is reported as 422 (or a failed job), naming
/// the field to blame when there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputeError {
    /// What went wrong, for a person.
    pub message: String,
    /// The request field to blame, if any.
    pub pointer: Option<String>,
}

impl ComputeError {
    /// An error that blames no field.
    pub fn new(message: impl Into<String>) -> Self {
        ComputeError {
            message: message.into(),
            pointer: None,
        }
    }
}

impl fmt::Display for ComputeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ComputeError {}
