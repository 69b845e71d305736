//! # glory-export: a table in the formats its users already read
//!
//! Plain functions from a decoded [`glory_format::Table`] to data structures, and from those to bytes;
//! the `glory lut export` command and the Python package are thin layers over them.
//!
//! * [`moments`]: Legendre moments of P11 for discrete-ordinates codes (DISORT's `PMOM`), with the
//!   δ-M truncation for a stated number of streams; as JSON.
//! * [`libradtran`]: a netCDF water-cloud property file in the layout libRadtran's `mie` tool writes
//!   (`wc_properties FILE` in `uvspec`), through a small netCDF-3 writer of our own ([`netcdf3`]).
//! * [`mitsuba`]: Mitsuba 3 `tabphase` phase functions with the medium's σt and albedo, one per
//!   wavelength, as a scene XML fragment and as a Python dict for `mi.load_dict`.
//! * [`texture`]: the phase function integrated to linear sRGB per angle for a sun spectrum and a
//!   white, as a 16-bit-float OpenEXR texture, and an atlas of such rows over effective radius.
//!
//! Architecture invariant: no physics of its own beyond integrals of what the table holds (the
//! Legendre quadrature and the colour integrals are `glory-optics`'); no files are opened here — the
//! writers write to a caller's buffer.

pub mod libradtran;
pub mod mitsuba;
pub mod moments;
pub mod netcdf3;
pub mod texture;

/// An export that cannot be made from the table(s) given: one line saying why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ExportError(pub String);

impl From<glory_optics::OpticsError> for ExportError {
    fn from(e: glory_optics::OpticsError) -> Self {
        ExportError(e.to_string())
    }
}

/// The formats `glory lut export --to` knows, by name.
pub const FORMATS: &[(&str, &str)] = &[
    (
        "legendre",
        "Legendre moments of P11 and δ-M (JSON) for DISORT-like codes",
    ),
    (
        "libradtran",
        "netCDF water-cloud property file (libRadtran mie-tool layout)",
    ),
    (
        "mitsuba-xml",
        "Mitsuba 3 scene fragment: tabphase + homogeneous medium per wavelength",
    ),
    ("mitsuba-dict", "the same as a Python dict for mi.load_dict"),
    (
        "exr",
        "linear-sRGB phase-function texture, 16-bit float OpenEXR",
    ),
    (
        "exr-atlas",
        "an atlas of such rows over r_eff (several tables), OpenEXR",
    ),
];

/// Every angle row of the table, checked finite and positive (what the integrals need).
pub(crate) fn p11_rows(t: &glory_format::Table) -> Result<Vec<&[f64]>, ExportError> {
    let rows: Vec<&[f64]> = (0..t.n_wavelengths()).map(|i| t.p11_row(i)).collect();
    for (i, r) in rows.iter().enumerate() {
        if let Some(p) = r.iter().find(|p| !(p.is_finite() && **p > 0.0)) {
            return Err(ExportError(format!(
                "P11 at {} nm holds {p}; every value must be finite and positive",
                t.wavelengths_nm[i]
            )));
        }
    }
    Ok(rows)
}

/// Whether the table covers the whole sphere (0° to 180°).
pub fn full_sphere(t: &glory_format::Table) -> bool {
    let a = &t.angles_deg;
    a.len() >= 2
        && a[0].abs() <= glory_optics::legendre::ENDPOINT_SLACK_DEG
        && (a[a.len() - 1] - 180.0).abs() <= glory_optics::legendre::ENDPOINT_SLACK_DEG
}

pub(crate) fn need_full_sphere(t: &glory_format::Table, what: &str) -> Result<(), ExportError> {
    if full_sphere(t) {
        return Ok(());
    }
    let a = &t.angles_deg;
    Err(ExportError(format!(
        "{what} needs a table over the whole sphere (angles 0° to 180°, with the forward peak); \
         this one covers {}° to {}°",
        a[0],
        a[a.len() - 1]
    )))
}

/// P11 of one table row at angles `at_deg` (increasing, inside the table's range) by the cubic
/// Hermite interpolant of ln P11 in θ that the Legendre quadrature integrates (slopes from the
/// parabola through each node and its neighbours; zero at 0° and 180°), so that every export
/// resamples the table the same way. Grid points are reproduced exactly.
pub fn resample(angles_deg: &[f64], p11: &[f64], at_deg: &[f64]) -> Result<Vec<f64>, ExportError> {
    let n = angles_deg.len();
    if n < 2 || p11.len() != n {
        return Err(ExportError("resampling needs at least two angles".into()));
    }
    let y: Vec<f64> = p11.iter().map(|p| p.ln()).collect();
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let (hm, hp) = (
            angles_deg[i] - angles_deg[i - 1],
            angles_deg[i + 1] - angles_deg[i],
        );
        let (sm, sp) = ((y[i] - y[i - 1]) / hm, (y[i + 1] - y[i]) / hp);
        d[i] = (hp * sm + hm * sp) / (hm + hp);
    }
    let edge = |a: f64| (a.abs() <= 1e-9) || ((a - 180.0).abs() <= 1e-9);
    if !edge(angles_deg[0]) {
        d[0] = (y[1] - y[0]) / (angles_deg[1] - angles_deg[0]);
    }
    if !edge(angles_deg[n - 1]) {
        d[n - 1] = (y[n - 1] - y[n - 2]) / (angles_deg[n - 1] - angles_deg[n - 2]);
    }
    let (lo, hi) = (angles_deg[0], angles_deg[n - 1]);
    let mut out = Vec::with_capacity(at_deg.len());
    for &a in at_deg {
        if !(a >= lo - 1e-9 && a <= hi + 1e-9) {
            return Err(ExportError(format!(
                "angle {a}° is outside the table's {lo}° to {hi}°"
            )));
        }
        let i = angles_deg
            .partition_point(|&g| g <= a)
            .saturating_sub(1)
            .min(n - 2);
        let h = angles_deg[i + 1] - angles_deg[i];
        let t = ((a - angles_deg[i]) / h).clamp(0.0, 1.0);
        let v = if t == 0.0 {
            p11[i]
        } else if t == 1.0 {
            p11[i + 1]
        } else {
            let (t2, t3) = (t * t, t * t * t);
            ((2.0 * t3 - 3.0 * t2 + 1.0) * y[i]
                + (t3 - 2.0 * t2 + t) * d[i] * h
                + (-2.0 * t3 + 3.0 * t2) * y[i + 1]
                + (t3 - t2) * d[i + 1] * h)
                .exp()
        };
        out.push(v);
    }
    Ok(out)
}

/// Everything an export may be asked, with the defaults of each format.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Settings {
    pub moments: moments::Options,
    pub mitsuba: mitsuba::Options,
    pub texture: texture::Options,
}

/// `tables` in `format` (a name of [`FORMATS`]) as the bytes of one file. One table, except for
/// `libradtran` and `exr-atlas`, which take one or more.
pub fn export(
    format: &str,
    tables: &[&glory_format::Table],
    s: &Settings,
) -> Result<Vec<u8>, ExportError> {
    let one = || match tables {
        [t] => Ok(*t),
        _ => Err(ExportError(format!(
            "--to {format} takes one table, got {}; libradtran and exr-atlas take several",
            tables.len()
        ))),
    };
    match format {
        "legendre" => moments::to_json(&moments::export(one()?, &s.moments)?),
        "libradtran" => libradtran::export(tables, &s.moments),
        "mitsuba-xml" => Ok(mitsuba::to_xml(&mitsuba::export(one()?, &s.mitsuba)?).into_bytes()),
        "mitsuba-dict" => {
            Ok(mitsuba::to_python(&mitsuba::export(one()?, &s.mitsuba)?).into_bytes())
        }
        "exr" => texture::to_exr(&texture::texture(one()?, &s.texture)?),
        "exr-atlas" => texture::to_exr(&texture::atlas(tables, &s.texture)?),
        other => Err(ExportError(format!(
            "--to {other:?}: allowed {}",
            FORMATS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}
