//! Errors as Python exceptions. The classes live in `glory/_errors.py` (Python's multiple
//! inheritance gives `InvalidInputError` both `GloryError` and `ValueError` as bases); here a
//! [`Failure`] is computed without the GIL and raised as one of them once it is held again.
//!
//! Messages are the CLI's (`glory: …` without the prefix): a request field's error names the
//! keyword argument (`tolerance: 2 is out of range (allowed: 1e-06 to 0.1)`) where the CLI names
//! its flag (`--tolerance: …`); everything else is word for word.

use glory_client::TablesError;
use glory_optics::OpticsError;
use glory_request::FieldError;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

/// Why a call failed, before it is a Python exception.
#[derive(Debug)]
pub enum Failure {
    /// Bad input: `InvalidInputError` (a `ValueError`).
    Input(String),
    /// The server failed or refused: `ServerError`.
    Server(String),
    /// A `.glorylut` file that is not a valid table: `TableFileError` (a `ValueError`).
    File(String),
    /// Anything else the engine reports: `GloryError`.
    Other(String),
    /// A file that cannot be read or written: the matching `OSError` subclass.
    Io(std::io::Error, String),
}

impl Failure {
    /// The Python exception.
    pub fn into_pyerr(self, py: Python<'_>) -> PyErr {
        let (class, msg) = match self {
            Failure::Input(m) => ("InvalidInputError", m),
            Failure::Server(m) => ("ServerError", m),
            Failure::File(m) => ("TableFileError", m),
            Failure::Other(m) => ("GloryError", m),
            Failure::Io(e, msg) => {
                let err = PyErr::from(e);
                // Keep the OSError subclass (FileNotFoundError, PermissionError, …) and its errno;
                // the message names the path as the CLI does.
                return match err.value(py).get_type().call1((msg,)) {
                    Ok(v) => PyErr::from_value(v),
                    Err(_) => PyOSError::new_err(err.to_string()),
                };
            }
        };
        let made = py
            .import("glory._errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.call1((msg.clone(),)));
        match made {
            Ok(v) => PyErr::from_value(v),
            Err(_) => PyValueError::new_err(msg),
        }
    }
}

/// Raise a failure computed without the GIL.
pub fn raise<T>(py: Python<'_>, r: Result<T, Failure>) -> PyResult<T> {
    r.map_err(|f| f.into_pyerr(py))
}

/// A request-layer error as one line naming the keyword argument: the CLI's `flag_error` with
/// `/wavelengths_nm` → `wavelengths_nm` where the CLI writes `--wavelengths-nm`, and a family's
/// `/family/reff_um` → `reff_um` (`Client.family` takes the family's fields as its own).
pub fn field_line(e: &FieldError) -> String {
    let field = e.pointer.trim_start_matches('/');
    let field = field.strip_prefix("family/").unwrap_or(field);
    let keyword = field.split('/').next().unwrap_or(field);
    let allowed = e
        .allowed
        .as_ref()
        .map(|a| format!(" (allowed: {a})"))
        .unwrap_or_default();
    if keyword.is_empty() {
        format!("{}{allowed}", e.message)
    } else {
        format!("{keyword}: {}{allowed}", e.message)
    }
}

impl From<FieldError> for Failure {
    fn from(e: FieldError) -> Self {
        Failure::Input(field_line(&e))
    }
}

impl From<OpticsError> for Failure {
    fn from(e: OpticsError) -> Self {
        match e {
            OpticsError::NotConverged { .. } => Failure::Other(e.to_string()),
            _ => Failure::Input(e.to_string()),
        }
    }
}

impl From<TablesError> for Failure {
    fn from(e: TablesError) -> Self {
        match e {
            TablesError::Request(f) => f.into(),
            TablesError::Build(o) => o.into(),
            TablesError::Remote(r) => Failure::Server(r.to_string()),
            other => Failure::Other(other.to_string()),
        }
    }
}
