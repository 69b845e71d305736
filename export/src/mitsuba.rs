//! Mitsuba 3: one `tabphase` phase function and `homogeneous` medium per wavelength of the table.
//!
//! Mitsuba's `tabphase` takes P on a grid **uniform in μ = cos θ from −1 (backward) to +1
//! (forward)**, interpolates it linearly in μ and normalises it itself (`eval` = P(μ) / (2π ∫P dμ),
//! which is P11/4π for the table's normalisation). Uniform in μ is coarse in θ near 0° and 180°
//! (Δθ ≈ √(2Δμ) there), where the forward peak and the glory's rings are; so the number of values
//! is chosen from the table: doubled from 4096 until Mitsuba's interpolant, at the table's own
//! angles between [`EDGE_DEG`]° and 180° − [`EDGE_DEG`]°, is within `tolerance` of the table
//! (relative), up to [`MAX_VALUES`]. The achieved errors are part of the export.
//!
//! The medium: `sigma_t` = N ⟨C_ext⟩ in the scene's unit of length (metres by default, N droplets
//! per cm³ as given), `albedo` = the table's single-scattering albedo.

use glory_format::Table;
use serde::Serialize;

use crate::{ExportError, p11_rows, resample};

/// The fewest and most values per phase function.
pub const MIN_VALUES: usize = 4096;
pub const MAX_VALUES: usize = 1 << 20;
/// Angles this close to 0° or 180° are reported apart (uniform μ cannot follow them).
pub const EDGE_DEG: f64 = 1.0;

/// What [`export`] builds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Droplets per cm³.
    pub number_density_cm3: f64,
    /// Metres per scene unit.
    pub unit_m: f64,
    /// Relative error allowed at the table's angles away from the poles.
    pub tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            number_density_cm3: 100.0,
            unit_m: 1.0,
            tolerance: 1e-2,
        }
    }
}

/// One wavelength's phase function and medium.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    pub wavelength_nm: f64,
    /// P11 at μ = −1 + 2k/(n−1), k = 0 … n−1.
    pub values: Vec<f32>,
    /// Extinction per scene unit.
    pub sigma_t: f64,
    pub albedo: f64,
    /// Largest relative error of Mitsuba's interpolant at the table's angles in
    /// [EDGE_DEG, 180 − EDGE_DEG], and at all of them.
    pub error_inside: f64,
    pub error_all: f64,
}

/// The export.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MitsubaExport {
    pub table_id: String,
    pub number_density_cm3: f64,
    pub unit_m: f64,
    pub bands: Vec<Band>,
}

/// A `tabphase` and medium per wavelength of `t` (a full-sphere table).
pub fn export(t: &Table, o: &Options) -> Result<MitsubaExport, ExportError> {
    crate::need_full_sphere(t, "a Mitsuba tabphase")?;
    for (name, v) in [
        ("number density", o.number_density_cm3),
        ("scene unit", o.unit_m),
        ("tolerance", o.tolerance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ExportError(format!("the {name} must be positive, got {v}")));
        }
    }
    let rows = p11_rows(t)?;
    let mut bands = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let mut n = MIN_VALUES;
        let (values, inside, all) = loop {
            let mu: Vec<f64> = (0..n)
                .map(|k| -1.0 + 2.0 * k as f64 / (n - 1) as f64)
                .collect();
            // Angles increasing for the resampler: θ = acos(μ) decreases with k.
            let theta: Vec<f64> = mu
                .iter()
                .rev()
                .map(|m| m.clamp(-1.0, 1.0).acos().to_degrees().clamp(0.0, 180.0))
                .collect();
            let mut v = resample(&t.angles_deg, row, &theta)?;
            v.reverse();
            let values: Vec<f32> = v.iter().map(|&x| x as f32).collect();
            let (inside, all) = errors(&t.angles_deg, row, &values);
            if inside <= o.tolerance || n >= MAX_VALUES {
                break (values, inside, all);
            }
            n *= 2;
        };
        // N [cm⁻³] · C [µm²] = N·1e6 m⁻³ · C·1e-12 m² = N·C·1e-6 m⁻¹.
        let sigma_t = o.number_density_cm3 * t.cext_um2[i] * 1e-6 * o.unit_m;
        bands.push(Band {
            wavelength_nm: t.wavelengths_nm[i],
            values,
            sigma_t,
            albedo: t.ssa[i],
            error_inside: inside,
            error_all: all,
        });
    }
    Ok(MitsubaExport {
        table_id: t.id.as_str().to_string(),
        number_density_cm3: o.number_density_cm3,
        unit_m: o.unit_m,
        bands,
    })
}

/// Mitsuba's `eval` shape: linear interpolation in μ of `values` normalised by their trapezoid
/// integral, against the table's P11 normalised the same way (∫P dμ = 2), at the table's angles.
fn errors(angles: &[f64], p11: &[f64], values: &[f32]) -> (f64, f64) {
    let n = values.len();
    let h = 2.0 / (n - 1) as f64;
    let integral: f64 = values
        .windows(2)
        .map(|w| 0.5 * (w[0] as f64 + w[1] as f64) * h)
        .sum();
    let scale = 2.0 / integral;
    let (mut inside, mut all) = (0.0f64, 0.0f64);
    for (a, p) in angles.iter().zip(p11) {
        let mu = a.to_radians().cos();
        let x = ((mu + 1.0) / h).clamp(0.0, (n - 1) as f64);
        let k = (x.floor() as usize).min(n - 2);
        let f = x - k as f64;
        let v = ((1.0 - f) * values[k] as f64 + f * values[k + 1] as f64) * scale;
        let e = (v / p - 1.0).abs();
        all = all.max(e);
        if *a >= EDGE_DEG && *a <= 180.0 - EDGE_DEG {
            inside = inside.max(e);
        }
    }
    (inside, all)
}

fn list(values: &[f32]) -> String {
    let mut s = String::with_capacity(values.len() * 12);
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        s.push_str(&format!("{v:e}"));
    }
    s
}

fn band_id(b: &Band) -> String {
    format!("glory_{}nm", format_nm(b.wavelength_nm))
}

fn format_nm(w: f64) -> String {
    let s = format!("{w}");
    s.replace('.', "p")
}

/// A scene XML fragment (Mitsuba 3 scene format 3.0.0): per band a `homogeneous` medium with its
/// `tabphase`, ids `glory_<λ>nm`, to be referenced from a shape's `<ref name="interior" …/>`.
pub fn to_xml(e: &MitsubaExport) -> String {
    let mut s = String::new();
    s.push_str("<!-- Mitsuba 3 media from glory table ");
    s.push_str(&e.table_id);
    s.push_str(&format!(
        ": {} droplets per cm^3, sigma_t per scene unit of {} m; one medium per wavelength. -->\n",
        e.number_density_cm3, e.unit_m
    ));
    s.push_str("<scene version=\"3.0.0\">\n");
    for b in &e.bands {
        s.push_str(&format!(
            "    <medium type=\"homogeneous\" id=\"{}\">\n        <float name=\"sigma_t\" value=\"{:e}\"/>\n        <float name=\"albedo\" value=\"{:e}\"/>\n        <phase type=\"tabphase\">\n            <string name=\"values\" value=\"{}\"/>\n        </phase>\n    </medium>\n",
            band_id(b),
            b.sigma_t,
            b.albedo,
            list(&b.values)
        ));
    }
    s.push_str("</scene>\n");
    s
}

/// A Python module defining `MEDIA`, a dict from band id to a dict for `mi.load_dict`, and
/// `WAVELENGTHS_NM`.
pub fn to_python(e: &MitsubaExport) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "# Mitsuba 3 media from glory table {}: {} droplets per cm^3, sigma_t per scene unit of {} m.\n",
        e.table_id, e.number_density_cm3, e.unit_m
    ));
    s.push_str(
        "# Use: import mitsuba as mi; mi.set_variant(...); medium = mi.load_dict(MEDIA[name])\n",
    );
    s.push_str("WAVELENGTHS_NM = [");
    s.push_str(
        &e.bands
            .iter()
            .map(|b| format!("{}", b.wavelength_nm))
            .collect::<Vec<_>>()
            .join(", "),
    );
    s.push_str("]\nMEDIA = {\n");
    for b in &e.bands {
        s.push_str(&format!(
            "    \"{}\": {{\n        \"type\": \"homogeneous\",\n        \"sigma_t\": {:e},\n        \"albedo\": {:e},\n        \"phase\": {{\"type\": \"tabphase\", \"values\": \"{}\"}},\n    }},\n",
            band_id(b),
            b.sigma_t,
            b.albedo,
            list(&b.values)
        ));
    }
    s.push_str("}\n");
    s
}
