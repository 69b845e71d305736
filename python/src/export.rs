//! Exports: a table (or several) in the formats of `glory-export`, the code behind `glory lut
//! export FILE --to FORMAT`. The bytes are the CLI's, byte for byte; `glory/_export.py` turns the
//! data formats (Legendre moments, the Mitsuba dict) into Python objects.

use std::path::PathBuf;

use glory_optics::solar::SolarSpectrum;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::{Failure, raise};
use crate::table::{Table, write_atomically};

/// `etr` or `blackbody:T`, as the CLI's `--sun` and `--white` take them (`what` names the keyword).
fn spectrum(what: &str, s: &str) -> Result<SolarSpectrum, Failure> {
    if s == "etr" {
        return Ok(SolarSpectrum::AstmG173Etr);
    }
    if let Some(t) = s.strip_prefix("blackbody:") {
        if let Ok(temperature_k) = t.parse::<f64>() {
            if temperature_k.is_finite() && (1000.0..=100_000.0).contains(&temperature_k) {
                return Ok(SolarSpectrum::Blackbody { temperature_k });
            }
        }
    }
    Err(Failure::Input(format!(
        "{what} {s:?}: allowed etr or blackbody:T with T in [1000, 100000] K"
    )))
}

/// The uniform angles (first, last, count) a texture is asked for, from the CLI's
/// `--angles-deg` string (START:STOP:COUNT, or A,B,C evenly spaced) or a list of angles.
fn texture_angles(g: &str) -> Result<(f64, f64, usize), Failure> {
    let v = glory_format::Grid::parse(g)
        .map(|g| g.expand())
        .map_err(|e| {
            Failure::Input(format!(
                "angles_deg {g:?}: {e}; expected START:STOP:COUNT or A,B,C"
            ))
        })?;
    let uniform = v.len() >= 2
        && v.windows(2)
            .all(|w| ((w[1] - w[0]) - (v[1] - v[0])).abs() < 1e-9 * (1.0 + w[1].abs()));
    if !uniform {
        return Err(Failure::Input(format!(
            "angles_deg {g}: a texture needs uniform angles START:STOP:COUNT"
        )));
    }
    Ok((v[0], v[v.len() - 1], v.len()))
}

/// `tables` in format `to` (`glory_export::export`), as the bytes of the file `glory lut export`
/// writes; written to `path` (atomically) when given, else returned. The GIL is released while
/// the export is computed and written. `angles_deg` is the CLI's `--angles-deg`.
#[pyfunction]
#[pyo3(signature = (tables, to, path=None, *, streams=16, moments=None, moment_cutoff=1e-5,
    number_density_cm3=100.0, unit_m=1.0, phase_tolerance=1e-2, sun="etr".to_string(),
    white="sun".to_string(), angles_deg=None))]
#[allow(clippy::too_many_arguments)]
pub fn export_tables(
    py: Python<'_>,
    tables: Vec<Py<Table>>,
    to: String,
    path: Option<PathBuf>,
    streams: usize,
    moments: Option<usize>,
    moment_cutoff: f64,
    number_density_cm3: f64,
    unit_m: f64,
    phase_tolerance: f64,
    sun: String,
    white: String,
    angles_deg: Option<String>,
) -> PyResult<Option<Py<PyBytes>>> {
    let got = py.detach(|| {
        let settings = glory_export::Settings {
            moments: glory_export::moments::Options {
                streams,
                cutoff: moment_cutoff,
                count: moments,
            },
            mitsuba: glory_export::mitsuba::Options {
                number_density_cm3,
                unit_m,
                tolerance: phase_tolerance,
            },
            texture: glory_export::texture::Options {
                sun: spectrum("sun", &sun)?,
                white: match white.as_str() {
                    "sun" => None,
                    w => Some(spectrum("white", w)?),
                },
                angles: angles_deg.as_deref().map(texture_angles).transpose()?,
            },
        };
        let refs: Vec<&glory_format::Table> = tables.iter().map(|t| &t.get().table).collect();
        let bytes = glory_export::export(&to, &refs, &settings).map_err(|e| {
            Failure::Input(
                e.0.replacen("--to ", "to ", 1)
                    .replacen("--moments ", "moments ", 1),
            )
        })?;
        match &path {
            Some(p) => write_atomically(p, &bytes).map(|_| None),
            None => Ok(Some(bytes)),
        }
    });
    Ok(raise(py, got)?.map(|b| PyBytes::new(py, &b).unbind()))
}
