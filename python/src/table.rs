//! Tables: requests from keyword arguments, the table front of `glory-client` (the shared cache,
//! a server with its jobs followed, else a build on this machine's cores), `.glorylut` files, and
//! the [`Table`] class whose arrays are numpy arrays.

use std::path::PathBuf;
use std::sync::Mutex;

use glory_client::{Event, Progress, Server, ServerOptions, TableCache, Tables};
use glory_format::{DistributionSpec, IndexModel, Precision, TableId};
use glory_request::{StrOr, TableSpec};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString};

use crate::errors::{Failure, raise};

/// A droplet table: cross-sections per wavelength, P11 and DoLP per wavelength and angle
/// (format/SPEC.md), with where it came from.
#[pyclass(module = "glory", name = "Table", frozen)]
pub struct Table {
    pub table: glory_format::Table,
    bytes: Vec<u8>,
    origin: &'static str,
}

impl Table {
    /// A table as the table front handed it over. A table built here holds the builder's float64
    /// values; it is narrowed to its storage precision, so that its arrays are those of its file
    /// (and of the same table from the cache, a server or `open_table`), bit for bit.
    pub fn obtained(o: glory_client::Obtained) -> Self {
        let table = match o.origin {
            glory_client::Origin::Built => o.table.narrowed(),
            _ => o.table,
        };
        Table::new(table, o.bytes, o.origin.as_str())
    }

    pub fn new(table: glory_format::Table, bytes: Vec<u8>, origin: &'static str) -> Self {
        Table {
            table,
            bytes,
            origin,
        }
    }

    fn rows<'py>(&self, py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let shape = (self.table.wavelengths_nm.len(), self.table.angles_deg.len());
        Array2::from_shape_vec(shape, v.to_vec())
            .map(|a| a.into_pyarray(py))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }
}

/// A JSON value as the Python object `json.loads` makes of it.
fn json_to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.getattr("loads")?.call1((text,))
}

#[pymethods]
impl Table {
    /// The table's id: the BLAKE3 hash of its canonical key, 64 hex digits (format/SPEC.md §7).
    #[getter]
    fn id(&self) -> &str {
        self.table.id.as_str()
    }
    /// Everything the table depends on, as a dict (the canonical key's fields).
    #[getter]
    fn key<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.table.key)
    }
    /// Where the table came from: "built", "cache", "server" or "file".
    #[getter]
    fn origin(&self) -> &str {
        self.origin
    }
    /// Vacuum wavelengths, nm.
    #[getter]
    fn wavelengths_nm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.wavelengths_nm)
    }
    /// Scattering angles, degrees.
    #[getter]
    fn angles_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.angles_deg)
    }
    /// ⟨C_ext⟩, µm² per droplet, per wavelength.
    #[getter]
    fn cext_um2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.cext_um2)
    }
    /// ⟨C_sca⟩, µm² per droplet, per wavelength.
    #[getter]
    fn csca_um2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.csca_um2)
    }
    /// ⟨C_abs⟩ = ⟨C_ext⟩ − ⟨C_sca⟩, µm² per droplet, per wavelength.
    #[getter]
    fn cabs_um2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.cabs_um2)
    }
    /// Single-scattering albedo ⟨C_sca⟩ / ⟨C_ext⟩, per wavelength.
    #[getter]
    fn ssa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.ssa)
    }
    /// Asymmetry parameter ⟨cos θ⟩, per wavelength.
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.g)
    }
    /// dC_sca/dΩ at 180°, µm²/sr per droplet, per wavelength (= ⟨C_sca⟩ P11(180°) / 4π).
    #[getter]
    fn cback_um2_sr<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.table.cback_um2_sr)
    }
    /// Phase function P11, shape (wavelength, angle), normalised to ∫ P11 dΩ = 4π.
    #[getter]
    fn p11<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.rows(py, &self.table.p11)
    }
    /// Degree of linear polarisation −P12/P11, shape (wavelength, angle).
    #[getter]
    fn dolp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.rows(py, &self.table.dolp)
    }
    /// Moments of the truncated size distribution, per droplet (µm, µm², µm³, g).
    #[getter]
    fn moments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.table.moments)
    }
    /// The requested relative accuracy.
    #[getter]
    fn tolerance(&self) -> f64 {
        self.table.tolerance
    }
    /// The builder's estimate of the largest relative error in the table.
    #[getter]
    fn error_estimate(&self) -> f64 {
        self.table.error_estimate
    }
    /// Storage precision of the file's arrays, "f32" or "f64" (in memory they are float64).
    #[getter]
    fn precision(&self) -> &str {
        self.table.precision.as_str()
    }
    /// The engine that computed the table (part of its key).
    #[getter]
    fn engine_version(&self) -> &str {
        &self.table.key.engine_version
    }
    /// The `.glorylut` file's bytes.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.bytes)
    }
    /// Write the table as a `.glorylut` file (through a temporary file and a rename, so that no
    /// reader sees a partial file).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let bytes = &self.bytes;
        raise(py, py.detach(|| write_atomically(&path, bytes)))
    }
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let f = py.import("glory._glory")?.getattr("table_from_bytes")?;
        Ok((f, (PyBytes::new(py, &self.bytes),)))
    }
    fn __repr__(&self) -> String {
        let t = &self.table;
        let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
        format!(
            "<glory.Table {} ({} × {}, r_eff {:.4} µm, tolerance {:e}, {})>",
            &t.id.as_str()[..12],
            count(t.wavelengths_nm.len(), "wavelength"),
            count(t.angles_deg.len(), "angle"),
            t.moments.reff_um,
            t.tolerance,
            self.origin
        )
    }
    /// The table as an `xarray.Dataset` (see `glory._xarray.to_xarray`).
    fn to_xarray<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        py.import("glory._xarray")?
            .getattr("to_xarray")?
            .call1((slf,))
    }
    /// The table in another code's format, as `glory lut export --to TO` writes it (see
    /// `glory._export.export`).
    #[pyo3(signature = (to, path=None, **settings))]
    fn export<'py>(
        slf: &Bound<'py, Self>,
        to: Bound<'py, PyAny>,
        path: Option<Bound<'py, PyAny>>,
        settings: Option<Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        py.import("glory._export")?
            .getattr("export")?
            .call((slf, to, path), settings.as_ref())
    }
    /// Write the table as a CF-conventions netCDF file (see `glory._xarray.to_netcdf`).
    #[pyo3(signature = (path, *, engine=None))]
    fn to_netcdf<'py>(
        slf: &Bound<'py, Self>,
        path: Bound<'py, PyAny>,
        engine: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let kw = PyDict::new(py);
        kw.set_item("engine", engine)?;
        py.import("glory._xarray")?
            .getattr("to_netcdf")?
            .call((slf, path), Some(&kw))
    }
}

pub fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> Result<(), Failure> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    let written = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path));
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        let msg = format!("{}: {e}", path.display());
        Failure::Io(e, msg)
    })
}

/// Progress relayed to a Python callable from the threads that compute: fractions in steps of at
/// least 0.5 % (and the last), each call holding the GIL only for itself. The first exception the
/// callable raises stops the calls and is raised when the computation ends.
pub struct Relay {
    callback: Option<Py<PyAny>>,
    last: Mutex<f64>,
    error: Mutex<Option<PyErr>>,
}

impl Relay {
    pub fn new(callback: Option<Py<PyAny>>) -> Self {
        Relay {
            callback,
            last: Mutex::new(-1.0),
            error: Mutex::new(None),
        }
    }

    pub fn fraction(&self, f: f64) {
        let Some(cb) = &self.callback else { return };
        {
            let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
            if f < *last + 0.005 && f < 1.0 || f <= *last {
                return;
            }
            *last = f;
        }
        if self.error.lock().map(|e| e.is_some()).unwrap_or(true) {
            return;
        }
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (f,)) {
                if let Ok(mut slot) = self.error.lock() {
                    slot.get_or_insert(e);
                }
            }
        });
    }

    /// A note that does not stop the work (a corrupt cache entry, say): a Python warning.
    pub fn note(&self, msg: &str) {
        Python::attach(|py| {
            let warned = py
                .import("warnings")
                .and_then(|w| w.getattr("warn"))
                .and_then(|w| w.call1((msg,)));
            if let Err(e) = warned {
                if let Ok(mut slot) = self.error.lock() {
                    slot.get_or_insert(e);
                }
            }
        });
    }

    pub fn show(&self, p: Progress) {
        match p {
            Progress::Building { fraction, .. } => self.fraction(fraction),
            Progress::Server(Event::Job { fraction, .. }) => self.fraction(fraction),
            Progress::Server(Event::Retrying { .. }) => {}
            Progress::Note(n) => self.note(&n),
        }
    }

    /// The callback's exception, if it raised one.
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }
}

/// Where tables come from, from the keyword arguments `server`, `cache` and `cache_dir` (the
/// CLI's `--server`, `--no-cache`, `--cache-dir`).
pub fn tables(
    server: Option<&str>,
    cache: bool,
    cache_dir: Option<PathBuf>,
) -> Result<Tables, Failure> {
    let mut t = Tables::offline();
    if cache {
        let c = match cache_dir {
            Some(dir) => Some(TableCache::open(&dir).map_err(|e| {
                Failure::Input(format!("cache_dir {}: {}", dir.display(), e.error))
            })?),
            // A default cache directory that cannot be made is skipped, as in the CLI.
            None => TableCache::open_default().ok(),
        };
        if let Some(c) = c {
            t = t.with_cache(c);
        }
    }
    if let Some(url) = server {
        t = t.with_server(server_of(url)?);
    }
    Ok(t)
}

fn server_of(url: &str) -> Result<Server, Failure> {
    Server::new(url, ServerOptions::default()).map_err(|e| Failure::Input(format!("url: {e}")))
}

/// A string as it is (the CLI's spelling) or a structured value given as JSON text by the Python
/// side (`json.dumps` of a dict or list).
fn str_or<T: serde::de::DeserializeOwned>(
    name: &str,
    v: &Bound<'_, PyAny>,
) -> Result<StrOr<T>, Failure> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(StrOr::Str(s.to_string()));
    }
    let text: String = v
        .py()
        .import("json")
        .and_then(|j| j.getattr("dumps"))
        .and_then(|d| d.call1((v,)))
        .and_then(|s| s.extract())
        .map_err(|e| Failure::Input(format!("{name}: {e}")))?;
    serde_json::from_str(&text)
        .map(StrOr::Value)
        .map_err(|e| Failure::Input(format!("{name}: {e}")))
}

/// A grid: a string (`START:STOP:COUNT`, `A,B,C`) or numbers.
fn grid(name: &str, v: &Bound<'_, PyAny>) -> Result<StrOr<Vec<f64>>, Failure> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(StrOr::Str(s.to_string()));
    }
    v.extract::<Vec<f64>>().map(StrOr::Value).map_err(|_| {
        Failure::Input(format!(
            "{name}: expected START:STOP:COUNT, A,B,C, or a sequence of numbers"
        ))
    })
}

/// The request the keyword arguments describe (names and meanings as `glory lut build`'s flags).
#[allow(clippy::too_many_arguments)]
fn spec_of(
    distribution: &Bound<'_, PyAny>,
    wavelengths_nm: &Bound<'_, PyAny>,
    angles_deg: &Bound<'_, PyAny>,
    index: &Bound<'_, PyAny>,
    temperature_c: Option<f64>,
    medium_index: Option<f64>,
    tolerance: Option<f64>,
    precision: Option<&str>,
) -> Result<TableSpec, Failure> {
    let precision = match precision {
        None | Some("f32") => Precision::F32,
        Some("f64") => Precision::F64,
        Some(other) => {
            return Err(Failure::Input(format!(
                "precision {other:?}: allowed f32 or f64"
            )));
        }
    };
    Ok(TableSpec {
        distribution: str_or::<DistributionSpec>("distribution", distribution)?,
        wavelengths_nm: grid("wavelengths_nm", wavelengths_nm)?,
        angles_deg: grid("angles_deg", angles_deg)?,
        index: str_or::<IndexModel>("index", index)?,
        temperature_c,
        medium_index,
        tolerance: Some(tolerance.unwrap_or(1e-3)),
        precision: Some(precision),
    })
}

/// `_glory.get_table(...)`: a table from the cache, a server (`server`), or built here.
#[pyfunction]
#[pyo3(signature = (distribution, wavelengths_nm, angles_deg, index, temperature_c, medium_index,
                    tolerance, precision, progress, server, cache, cache_dir))]
#[allow(clippy::too_many_arguments)]
pub fn get_table(
    py: Python<'_>,
    distribution: &Bound<'_, PyAny>,
    wavelengths_nm: &Bound<'_, PyAny>,
    angles_deg: &Bound<'_, PyAny>,
    index: &Bound<'_, PyAny>,
    temperature_c: Option<f64>,
    medium_index: Option<f64>,
    tolerance: Option<f64>,
    precision: Option<&str>,
    progress: Option<Py<PyAny>>,
    server: Option<&str>,
    cache: bool,
    cache_dir: Option<PathBuf>,
) -> PyResult<Table> {
    let spec = raise(
        py,
        spec_of(
            distribution,
            wavelengths_nm,
            angles_deg,
            index,
            temperature_c,
            medium_index,
            tolerance,
            precision,
        ),
    )?;
    let front = raise(py, tables(server, cache, cache_dir))?;
    let relay = Relay::new(progress);
    let got = py.detach(|| {
        let plan = glory_request::prepare(&spec)?;
        front
            .get_prepared(&plan, &|p| relay.show(p))
            .map_err(Failure::from)
    });
    if let Some(e) = relay.take_error() {
        return Err(e);
    }
    Ok(Table::obtained(raise(py, got)?))
}

/// `_glory.get_table_by_id(id, server, ...)`: a table by its id from the cache or the server.
#[pyfunction]
#[pyo3(signature = (id, server, progress, cache, cache_dir))]
pub fn get_table_by_id(
    py: Python<'_>,
    id: &str,
    server: &str,
    progress: Option<Py<PyAny>>,
    cache: bool,
    cache_dir: Option<PathBuf>,
) -> PyResult<Table> {
    let id = raise(
        py,
        TableId::parse(id).map_err(|e| Failure::Input(format!("{id:?}: {e}"))),
    )?;
    let front = raise(py, tables(Some(server), cache, cache_dir))?;
    let relay = Relay::new(progress);
    let got = py.detach(|| front.get_id(&id, &|p| relay.show(p)).map_err(Failure::from));
    if let Some(e) = relay.take_error() {
        return Err(e);
    }
    Ok(Table::obtained(raise(py, got)?))
}

/// `_glory.get_family(body, server, progress)`: a table family's manifest (JSON text) from the
/// server, for the family request `body` (JSON text: `family` and the members' other fields),
/// checked here first as the server checks it.
#[pyfunction]
#[pyo3(signature = (body, server, progress))]
pub fn get_family(
    py: Python<'_>,
    body: &str,
    server: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let body: serde_json::Value = raise(
        py,
        serde_json::from_str(body).map_err(|e| Failure::Input(format!("family request: {e}"))),
    )?;
    raise(
        py,
        glory_request::family::FamilySpec::from_body(&body)
            .and_then(|f| glory_request::family::prepare_family(&f))
            .map(|_| ())
            .map_err(Failure::from),
    )?;
    let remote = raise(py, server_of(server))?;
    let relay = Relay::new(progress);
    let got = py.detach(|| {
        remote
            .fetch_family(&body, &|e| relay.show(Progress::Server(e)))
            .map_err(|e| Failure::Server(e.to_string()))
    });
    if let Some(e) = relay.take_error() {
        return Err(e);
    }
    let bytes = raise(py, got)?;
    raise(
        py,
        String::from_utf8(bytes).map_err(|e| Failure::Server(format!("family manifest: {e}"))),
    )
}

/// `_glory.check_server(url)`: refuses an unusable server URL (before any connection).
#[pyfunction]
pub fn check_server(py: Python<'_>, url: &str) -> PyResult<()> {
    raise(py, server_of(url).map(|_| ()))
}

/// `_glory.table_id(...)`: the id of the table the arguments describe, computed here (no Mie work).
#[pyfunction]
#[pyo3(signature = (distribution, wavelengths_nm, angles_deg, index, temperature_c, medium_index,
                    tolerance, precision))]
#[allow(clippy::too_many_arguments)]
pub fn table_id(
    py: Python<'_>,
    distribution: &Bound<'_, PyAny>,
    wavelengths_nm: &Bound<'_, PyAny>,
    angles_deg: &Bound<'_, PyAny>,
    index: &Bound<'_, PyAny>,
    temperature_c: Option<f64>,
    medium_index: Option<f64>,
    tolerance: Option<f64>,
    precision: Option<&str>,
) -> PyResult<String> {
    let spec = raise(
        py,
        spec_of(
            distribution,
            wavelengths_nm,
            angles_deg,
            index,
            temperature_c,
            medium_index,
            tolerance,
            precision,
        ),
    )?;
    let plan = raise(py, glory_request::prepare(&spec).map_err(Failure::from))?;
    Ok(plan.id.as_str().to_owned())
}

/// `_glory.open_table(path)`: a `.glorylut` file, checked (checksum, structure, the id its key
/// gives).
#[pyfunction]
pub fn open_table(py: Python<'_>, path: PathBuf) -> PyResult<Table> {
    let r = py.detach(|| {
        let bytes = std::fs::read(&path).map_err(|e| {
            let msg = format!("{}: {e}", path.display());
            Failure::Io(e, msg)
        })?;
        let t = decode(&bytes).map_err(|e| Failure::File(format!("{}: {e}", path.display())))?;
        Ok((t, bytes))
    });
    let (t, bytes) = raise(py, r)?;
    Ok(Table::new(t, bytes, "file"))
}

/// `_glory.table_from_bytes(data)`: a table from a `.glorylut` file's bytes.
#[pyfunction]
pub fn table_from_bytes(py: Python<'_>, data: Vec<u8>) -> PyResult<Table> {
    let r = py.detach(|| decode(&data).map_err(Failure::File));
    let t = raise(py, r)?;
    Ok(Table::new(t, data, "file"))
}

/// Decode a file's bytes: the format's checksum, structure, and that the stored id is the hash of
/// the stored key (`glory_format::decode` checks all three).
fn decode(bytes: &[u8]) -> Result<glory_format::Table, String> {
    glory_format::decode(bytes).map_err(|e| e.to_string())
}
