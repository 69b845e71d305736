//! `glory.render`: a picture of the glory from `glory_render::picture`, the plan the CLI's
//! `glory render` and the server's `GET /v1/render.png` share, so that every keyword means what
//! the flag and the query parameter of the same name mean and fails with the same message.

use std::path::PathBuf;

use glory_render::picture::{MAX_SIDE_PX, PictureSpec, plan, render_image};
use glory_render::png::{BitDepth, srgb_bytes};
use numpy::IntoPyArray;
use numpy::ndarray::Array3;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::{Failure, raise};
use crate::table::{Relay, Table, tables};

/// A side in pixels: `None`, or a count the plan checks (a negative one is refused here with the
/// plan's own words, since it is no `usize`).
fn side(name: &str, v: Option<i64>) -> Result<Option<usize>, Failure> {
    match v {
        None => Ok(None),
        Some(v) => usize::try_from(v).map(Some).map_err(|_| {
            Failure::Input(format!(
                "{name}: {v} is out of range (allowed: 1 to {MAX_SIDE_PX} pixels)"
            ))
        }),
    }
}

/// `_glory.render_picture(...)`: `(linear, srgb, exposure_scale, table, second_table,
/// sun_elevation_deg, sun_azimuth_deg)`, the images (height, width, 3) row-major from the top left.
#[pyfunction]
#[pyo3(signature = (preset, sun_elevation_deg, sun_azimuth_deg, place, local_time, sun_spectrum,
                    distribution, second_distribution, visibility_m, width, height, fov_deg,
                    wavelengths_nm, tolerance, exposure, bits, tone, white, polariser_deg,
                    progress, server, cache, cache_dir))]
#[allow(clippy::too_many_arguments)]
pub fn render_picture<'py>(
    py: Python<'py>,
    preset: Option<String>,
    sun_elevation_deg: Option<f64>,
    sun_azimuth_deg: Option<f64>,
    place: Option<String>,
    local_time: Option<String>,
    sun_spectrum: Option<String>,
    distribution: Option<String>,
    second_distribution: Option<String>,
    visibility_m: Option<f64>,
    width: Option<i64>,
    height: Option<i64>,
    fov_deg: Option<f64>,
    wavelengths_nm: Option<String>,
    tolerance: Option<f64>,
    exposure: Option<String>,
    bits: Option<u8>,
    tone: Option<String>,
    white: Option<String>,
    polariser_deg: Option<String>,
    progress: Option<Py<PyAny>>,
    server: Option<&str>,
    cache: bool,
    cache_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyTuple>> {
    let spec = PictureSpec {
        preset,
        sun_elevation_deg,
        sun_azimuth_deg,
        place,
        local_time,
        sun_spectrum,
        distribution,
        second_distribution,
        visibility_m,
        width: raise(py, side("width", width))?,
        height: raise(py, side("height", height))?,
        fov_deg,
        wavelengths_nm,
        tolerance,
        exposure,
        bits,
        tone,
        white,
        polariser_deg,
    };
    let front = raise(py, tables(server, cache, cache_dir))?;
    let relay = Relay::new(progress);
    let r = py.detach(|| {
        let p = plan(&spec)?;
        let get = |s: &glory_request::TableSpec| -> Result<glory_client::Obtained, Failure> {
            let prepared = glory_request::prepare(s)?;
            Ok(front.get_prepared(&prepared, &|e| relay.show(e))?)
        };
        // Rendered from the tables as their files hold them (a table built here narrowed to its
        // precision), so that a picture is the same whether its table was built or cached. The
        // plan's tables in its order: the ring slice, the second region's, then the coarse
        // whole-sphere tables of the multiple scattering.
        let all: Vec<Table> = p
            .tables()
            .into_iter()
            .map(|s| get(s).map(Table::obtained))
            .collect::<Result<_, _>>()?;
        let refs: Vec<&glory_format::Table> = all.iter().map(|t| &t.table).collect();
        let img =
            render_image(&p, &refs, &|f| relay.fraction(f)).map_err(|e| Failure::Other(e.0))?;
        let mut all = all.into_iter();
        let first = all.next().expect("a plan has its ring table");
        let second = if p.second_table.is_some() {
            all.next()
        } else {
            None
        };
        Ok::<_, Failure>((p, first, second, img))
    });
    if let Some(e) = relay.take_error() {
        return Err(e);
    }
    let (p, first, second, img) = raise(py, r)?;
    let (h, w) = (img.height, img.width);
    let shape_err =
        |e: numpy::ndarray::ShapeError| pyo3::exceptions::PyRuntimeError::new_err(e.to_string());
    let linear: Vec<f32> = img.pixels.iter().flatten().copied().collect();
    let linear = Array3::from_shape_vec((h, w, 3), linear).map_err(shape_err)?;
    let srgb = match p.bits {
        BitDepth::Eight => {
            Array3::from_shape_vec((h, w, 3), srgb_bytes(&img, BitDepth::Eight, p.tone))
                .map_err(shape_err)?
                .into_pyarray(py)
                .into_any()
        }
        BitDepth::Sixteen => {
            let v: Vec<u16> = srgb_bytes(&img, BitDepth::Sixteen, p.tone)
                .chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .collect();
            Array3::from_shape_vec((h, w, 3), v)
                .map_err(shape_err)?
                .into_pyarray(py)
                .into_any()
        }
    };
    let table = Bound::new(py, first)?;
    let second = match second {
        Some(t) => Some(Bound::new(py, t)?),
        None => None,
    };
    let items: Vec<Bound<'py, PyAny>> = vec![
        linear.into_pyarray(py).into_any(),
        srgb,
        img.exposure_scale.into_pyobject(py)?.into_any(),
        table.into_any(),
        second.into_pyobject(py)?.into_any(),
        p.scene.sun.elevation_deg.into_pyobject(py)?.into_any(),
        p.scene.sun.azimuth_deg.into_pyobject(py)?.into_any(),
    ];
    PyTuple::new(py, items)
}
