//! A water-cloud optical-property file for libRadtran's `uvspec` (`wc_properties FILE`), in the
//! netCDF layout libRadtran's `mie` tool writes (`output_user netcdf`; the libRadtran User's Guide,
//! "mie", and the reader `read_mie_table` in libRadtran's `cloud.c`):
//!
//! | variable | dimensions | units |
//! |---|---|---|
//! | `wavelen` | `nlam` | µm |
//! | `reff` | `nreff` | µm (an equidistant grid when there are several) |
//! | `ext` | `nlam, nreff` | km⁻¹ / (g m⁻³): extinction per liquid water content |
//! | `ssa`, `gg` | `nlam, nreff` | — |
//! | `nmom` | `nlam, nreff, nphamat` | number of moments |
//! | `pmom` | `nlam, nreff, nphamat, nmommax` | Legendre moments **including the factor 2l+1** (pmom₀ = 1) |
//! | `ntheta` | `nlam, nreff, nphamat` | — |
//! | `theta` | `nlam, nreff, nphamat, nthetamax` | degrees, from 180° down to 0° (the reader requires 180° first) |
//! | `phase` | `nlam, nreff, nphamat` × `nthetamax` | P11 with ½ ∫ P dμ = 1 (the table's 4π normalisation) |
//! | `refre`, `refim` | `nlam` | refractive index (not read by uvspec; written as the table's, else −999) |
//! | `rho` | `nlam, nreff` | g cm⁻³ (1, liquid water) |
//!
//! with `nphamat = 1` (P11 only: unpolarised transport) and the global attributes `file_info`,
//! `version = 20110916` (the layout with phase functions), `complete_moments` (1 when the moment
//! series reached the cutoff), `parameterization = "mie"`. The extinction per liquid water content
//! is `1000 · ⟨C_ext⟩ / ⟨V⟩` km⁻¹ per g m⁻³ for ⟨C_ext⟩ in µm² and the mean volume ⟨V⟩ in µm³ at
//! 1 g cm⁻³.

use glory_format::Table;

use crate::moments::{self, Options};
use crate::netcdf3::{File, Value, Variable};
use crate::{ExportError, need_full_sphere};

/// The netCDF bytes for one table, or several that share their wavelengths and angles and whose
/// effective radii form an equidistant grid (the reader's requirement), ordered by r_eff.
pub fn export(tables: &[&Table], o: &Options) -> Result<Vec<u8>, ExportError> {
    let Some(first) = tables.first() else {
        return Err(ExportError("no table to export".into()));
    };
    let mut tables: Vec<&Table> = tables.to_vec();
    tables.sort_by(|a, b| a.moments.reff_um.total_cmp(&b.moments.reff_um));
    for t in &tables {
        need_full_sphere(t, "a libRadtran property file")?;
        if t.wavelengths_nm != first.wavelengths_nm || t.angles_deg != first.angles_deg {
            return Err(ExportError(
                "tables in one libRadtran file must share their wavelengths and angles".into(),
            ));
        }
    }
    let reff: Vec<f64> = tables.iter().map(|t| t.moments.reff_um).collect();
    if reff.len() > 1 {
        let dr = reff[1] - reff[0];
        let even = reff
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dr).abs() <= 1e-6 * w[1].abs() && w[1] > w[0]);
        if !even {
            return Err(ExportError(format!(
                "libRadtran needs an equidistant r_eff grid, got {reff:?} µm"
            )));
        }
    }
    // One moment count for every (wavelength, r_eff): the largest chosen.
    let mut exports = Vec::with_capacity(tables.len());
    for t in &tables {
        exports.push(moments::export(t, o)?);
    }
    let count = exports.iter().map(|e| e.count).max().unwrap_or(1);
    if exports.iter().any(|e| e.count != count) {
        let fixed = Options {
            count: Some(count),
            ..*o
        };
        exports = tables
            .iter()
            .map(|t| moments::export(t, &fixed))
            .collect::<Result<_, _>>()?;
    }
    let resolved = exports.iter().all(|e| e.resolved);
    let nl = first.wavelengths_nm.len();
    let nr = tables.len();
    let na = first.angles_deg.len();
    let mut ext = vec![0.0; nl * nr];
    let mut ssa = vec![0.0; nl * nr];
    let mut gg = vec![0.0; nl * nr];
    let mut pmom = vec![0.0f32; nl * nr * count];
    let mut theta = vec![0.0f32; nl * nr * na];
    let mut phase = vec![0.0f32; nl * nr * na];
    for (ir, (t, e)) in tables.iter().zip(&exports).enumerate() {
        let volume = t.moments.volume_um3;
        if !(volume.is_finite() && volume > 0.0) {
            return Err(ExportError(format!(
                "the table's mean droplet volume is {volume} µm³"
            )));
        }
        for il in 0..nl {
            let k = il * nr + ir;
            ext[k] = 1000.0 * t.cext_um2[il] / volume;
            ssa[k] = t.ssa[il];
            gg[k] = t.g[il];
            for (l, c) in e.wavelengths[il].moments.iter().enumerate() {
                pmom[k * count + l] = ((2 * l + 1) as f64 * c) as f32;
            }
            let row = t.p11_row(il);
            for j in 0..na {
                theta[k * na + j] = t.angles_deg[na - 1 - j] as f32;
                phase[k * na + j] = row[na - 1 - j] as f32;
            }
            theta[k * na] = 180.0;
        }
    }
    let text = |s: &str| Value::Text(s.to_string());
    let var = |name: &str, dims: &[&str], attrs: Vec<(String, Value)>, data: Value| Variable {
        name: name.into(),
        dims: dims.iter().map(|d| d.to_string()).collect(),
        attrs,
        data,
    };
    let units = |long: &str, u: &str| {
        vec![
            ("long_name".to_string(), text(long)),
            ("units".to_string(), text(u)),
        ]
    };
    let file = File {
        dims: vec![
            ("nlam".into(), nl),
            ("nmommax".into(), count),
            ("nphamat".into(), 1),
            ("nreff".into(), nr),
            ("nthetamax".into(), na),
            ("nrho".into(), 1),
        ],
        attrs: vec![
            (
                "file_info".into(),
                text("Netcdf file in the layout of the libRadtran-Mie-tool, written by glory"),
            ),
            ("version".into(), Value::Int(vec![20110916])),
            ("complete_moments".into(), Value::Int(vec![resolved as i32])),
            ("parameterization".into(), text("mie")),
            ("size_distr".into(), text(&size_distribution(first))),
            ("glory_table_ids".into(), text(&ids(&tables))),
            ("glory_engine".into(), text(&first.key.engine_version)),
        ],
        vars: vec![
            var(
                "wavelen",
                &["nlam"],
                units("wavelength", "micrometer"),
                Value::Double(first.wavelengths_nm.iter().map(|w| w * 1e-3).collect()),
            ),
            var(
                "reff",
                &["nreff"],
                units("effective radius", "micrometer"),
                Value::Double(reff.clone()),
            ),
            var(
                "ntheta",
                &["nlam", "nreff", "nphamat"],
                units("number of scattering angles", "-"),
                Value::Int(vec![na as i32; nl * nr]),
            ),
            var(
                "theta",
                &["nlam", "nreff", "nphamat", "nthetamax"],
                fill(units("theta", "degrees"), -999.0),
                Value::Float(theta),
            ),
            var(
                "phase",
                &["nlam", "nreff", "nphamat", "nthetamax"],
                fill(units("phase", "-"), -999.0),
                Value::Float(phase),
            ),
            var(
                "nmom",
                &["nlam", "nreff", "nphamat"],
                units("number of Legendre polynomials", "-"),
                Value::Int(vec![count as i32; nl * nr]),
            ),
            var(
                "pmom",
                &["nlam", "nreff", "nphamat", "nmommax"],
                fill(units("Legendre polynomials", "including factor 2*l+1"), 0.0),
                Value::Float(pmom),
            ),
            var(
                "ext",
                &["nlam", "nreff"],
                units("extinction coefficient", "km^-1/(g/m^3)"),
                Value::Double(ext),
            ),
            var(
                "ssa",
                &["nlam", "nreff"],
                units("single scattering albedo", "-"),
                Value::Double(ssa),
            ),
            var(
                "gg",
                &["nlam", "nreff"],
                units("Asymmetry factor", "-"),
                Value::Double(gg),
            ),
            var(
                "rho",
                &["nlam", "nreff"],
                units("density of medium", "g/cm^3"),
                Value::Double(vec![1.0; nl * nr]),
            ),
        ],
    };
    file.to_bytes()
}

fn fill(mut attrs: Vec<(String, Value)>, v: f32) -> Vec<(String, Value)> {
    attrs.push(("_FillValue".into(), Value::Float(vec![v])));
    attrs
}

fn ids(tables: &[&Table]) -> String {
    tables
        .iter()
        .map(|t| t.id.as_str().to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

fn size_distribution(t: &Table) -> String {
    serde_json::to_string(&t.key.distribution).unwrap_or_default()
}
