//! The table itself: per-wavelength cross-sections and per-(wavelength, angle) phase function and
//! polarisation, as plain f64 arrays, with the checks every encoded or decoded table passes.
//!
//! Array order: per-wavelength arrays have one entry per `wavelengths_nm`; the angular arrays
//! `p11` and `dolp` are row-major `[wavelength][angle]`, i.e. entry `i * n_angles + j` is
//! wavelength `i`, angle `j`, so each wavelength's phase function is one contiguous slice
//! ([`Table::p11_row`]), the layout a renderer uploads as a 2-D texture.

use std::f64::consts::PI;

use serde::{Deserialize, Deserializer, Serialize};

use crate::key::{KeyError, Precision, TableId, TableKey};

/// Moments of the (truncated) size distribution, per droplet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    /// ⟨r⟩, µm.
    pub mean_radius_um: f64,
    /// Effective radius ⟨r³⟩/⟨r²⟩, µm.
    pub reff_um: f64,
    /// Effective variance ⟨(r − reff)² r²⟩ / (reff² ⟨r²⟩), dimensionless (0 for monodisperse).
    pub veff: f64,
    /// Mean geometric cross-section π⟨r²⟩, µm².
    pub mean_area_um2: f64,
    /// Mean volume (4/3)π⟨r³⟩, µm³.
    pub volume_um3: f64,
    /// Liquid water per droplet, g: the mean volume at 1 g/cm³ (`volume_um3 · 1e-12`). Added in
    /// format 1.1; `None` when read from a 1.0 file. Absent or a number: a nil is refused.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present_number"
    )]
    pub water_mass_g: Option<f64>,
}

/// An optional field that, when present, is a number (never nil).
fn present_number<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    f64::deserialize(d).map(Some)
}

/// A lookup table. All cross-sections are averages over the size distribution, per droplet.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// What was asked for.
    pub key: TableKey,
    /// `key.id()`, stored so that a reader can check it.
    pub id: TableId,
    /// Wavelength grid in nm, equal to `key.wavelengths_nm`.
    pub wavelengths_nm: Vec<f64>,
    /// Angle grid in degrees, equal to `key.angles_deg`.
    pub angles_deg: Vec<f64>,
    /// Extinction cross-section ⟨C_ext⟩, µm², per wavelength.
    pub cext_um2: Vec<f64>,
    /// Scattering cross-section ⟨C_sca⟩, µm², per wavelength.
    pub csca_um2: Vec<f64>,
    /// Absorption cross-section ⟨C_abs⟩ = ⟨C_ext⟩ − ⟨C_sca⟩, µm², per wavelength.
    pub cabs_um2: Vec<f64>,
    /// Single-scattering albedo ⟨C_sca⟩ / ⟨C_ext⟩, per wavelength.
    pub ssa: Vec<f64>,
    /// Asymmetry parameter ⟨cos θ⟩ weighted by scattering, per wavelength.
    pub g: Vec<f64>,
    /// Backscatter cross-section per steradian, µm²/sr, per wavelength: the differential
    /// scattering cross-section dC_sca/dΩ at exactly θ = 180°, averaged over the distribution,
    /// = ⟨C_sca⟩ · P11(180°) / (4π). (The lidar "backscatter cross-section" 4π·cback is not what
    /// is stored.)
    pub cback_um2_sr: Vec<f64>,
    /// Phase function P11, row-major `[wavelength][angle]`, normalised so that
    /// ∫ P11 dΩ = 4π over the full sphere (so an isotropic scatterer has P11 = 1).
    pub p11: Vec<f64>,
    /// Degree of linear polarisation −P12/P11, row-major `[wavelength][angle]`.
    pub dolp: Vec<f64>,
    /// Moments of the size distribution.
    pub moments: Moments,
    /// The requested relative accuracy, equal to `key.tolerance`.
    pub tolerance: f64,
    /// The builder's estimate of the largest relative error in the table.
    pub error_estimate: f64,
    /// Storage precision, equal to `key.precision`; in memory the arrays are always f64.
    pub precision: Precision,
}

/// Why a table is not valid. Encoding refuses such a table; decoding reports it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    #[error("invalid key: {0}")]
    Key(#[from] KeyError),
    #[error("stored id {stored} is not the key's id {computed}")]
    IdMismatch { stored: TableId, computed: TableId },
    #[error("{field} is not bit for bit the key's {field}")]
    GridMismatch { field: &'static str },
    #[error("table precision {table:?} differs from the key's {key:?}")]
    PrecisionMismatch { table: Precision, key: Precision },
    #[error("tolerance {table} differs from the key's {key}")]
    ToleranceMismatch { table: f64, key: f64 },
    #[error("{field} has {actual} entries, expected {expected}")]
    ArrayLength {
        field: &'static str,
        expected: usize,
        actual: usize,
    },
    #[error("{field}[{index}] is not finite ({value})")]
    NonFinite {
        field: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{field}[{index}] = {value} is outside its range {range}")]
    OutOfRange {
        field: &'static str,
        index: usize,
        value: f64,
        range: &'static str,
    },
    #[error(
        "{field}[{index}] = {value} differs from its definition's {expected} by more than rounding"
    )]
    Definition {
        field: &'static str,
        index: usize,
        value: f64,
        expected: f64,
    },
}

impl ValidationError {
    /// The variant's name (`"Key"`, `"IdMismatch"`, …), as SPEC.md §8 names each check.
    pub fn name(&self) -> &'static str {
        match self {
            ValidationError::Key(_) => "Key",
            ValidationError::IdMismatch { .. } => "IdMismatch",
            ValidationError::GridMismatch { .. } => "GridMismatch",
            ValidationError::PrecisionMismatch { .. } => "PrecisionMismatch",
            ValidationError::ToleranceMismatch { .. } => "ToleranceMismatch",
            ValidationError::ArrayLength { .. } => "ArrayLength",
            ValidationError::NonFinite { .. } => "NonFinite",
            ValidationError::OutOfRange { .. } => "OutOfRange",
            ValidationError::Definition { .. } => "Definition",
        }
    }
}

/// Slack allowed on the physical ranges, for round-off in the builder: ssa, g and dolp may
/// exceed ±1 and cabs may go below 0 by this much (relative to cext for cabs).
pub const RANGE_SLACK: f64 = 1e-6;

/// How far a stored value may be from a definition that the values keep only to rounding
/// (SPEC.md §8.1): a value `v` meant to equal `e` passes when `|v − e| ≤ relative · scale +
/// absolute`, evaluated in f64 in that order on the stored values (f32 ones widened exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allowance {
    /// Relative to the definition's scale.
    pub relative: f64,
    /// Absolute, in the quantity's unit.
    pub absolute: f64,
}

/// 2⁻²²: twice the largest relative rounding (2⁻²³) that storing three values as f32 adds to a
/// definition tying them, which leaves room for the f64 residual as well.
const F32_RELATIVE: f64 = 2.384_185_791_015_625e-7;

impl Allowance {
    /// For f32 tables, either definition: 2⁻²² relative plus 2⁻¹⁴⁸ absolute (more than three
    /// roundings of subnormal f32 values, up to 2⁻¹⁵⁰ each).
    const F32: Allowance = Allowance {
        relative: F32_RELATIVE,
        absolute: 2.0 * f32::from_bits(1) as f64,
    };

    /// For `cabs_um2 = cext_um2 − csca_um2`, with scale `cext_um2`: 10⁻¹⁰ relative for f64
    /// tables (glory's builder keeps it within about 10⁻¹⁴, its sums taken separately); for f32
    /// tables 2⁻²² relative plus 2⁻¹⁴⁸ µm².
    pub const fn cabs(precision: Precision) -> Allowance {
        match precision {
            Precision::F64 => Allowance {
                relative: 1e-10,
                absolute: 0.0,
            },
            Precision::F32 => Allowance::F32,
        }
    }

    /// For `cback_um2_sr = csca_um2 · P11(180°) / 4π`, with scale the right-hand side: 10⁻⁹
    /// relative for f64 tables (glory's builder keeps it within about 10⁻¹¹, P11(180°) being
    /// interpolated from the angles it evaluates); for f32 tables 2⁻²² relative plus 2⁻¹⁴⁸.
    pub const fn cback(precision: Precision) -> Allowance {
        match precision {
            Precision::F64 => Allowance {
                relative: 1e-9,
                absolute: 0.0,
            },
            Precision::F32 => Allowance::F32,
        }
    }

    /// Whether `value` is within this allowance of `expected`, for a definition of scale `scale`.
    pub fn admits(self, value: f64, expected: f64, scale: f64) -> bool {
        (value - expected).abs() <= self.relative * scale + self.absolute
    }
}

/// Grids are compared bit for bit (SPEC.md §8): `-0.0` is not `0.0` there.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl Table {
    /// Number of wavelengths.
    pub fn n_wavelengths(&self) -> usize {
        self.wavelengths_nm.len()
    }

    /// Number of angles.
    pub fn n_angles(&self) -> usize {
        self.angles_deg.len()
    }

    /// P11 at wavelength index `i`, all angles: a contiguous slice.
    pub fn p11_row(&self, i: usize) -> &[f64] {
        let n = self.n_angles();
        &self.p11[i * n..(i + 1) * n]
    }

    /// DoLP at wavelength index `i`, all angles: a contiguous slice.
    pub fn dolp_row(&self, i: usize) -> &[f64] {
        let n = self.n_angles();
        &self.dolp[i * n..(i + 1) * n]
    }

    /// Checks the table (SPEC.md §8): a valid key, id, grids (bit for bit), precision and
    /// tolerance equal to the key's, array lengths matching the grids, every number finite,
    /// physical ranges (cross-sections ≥ 0, ssa in [0, 1], g and dolp in [−1, 1], p11 ≥ 0, with
    /// [`RANGE_SLACK`]), and cabs = cext − csca within [`Allowance::cabs`].
    pub fn validate(&self) -> Result<(), ValidationError> {
        self.key.validate()?;
        let computed = self.key.id();
        if computed != self.id {
            return Err(ValidationError::IdMismatch {
                stored: self.id.clone(),
                computed,
            });
        }
        if !same_bits(&self.wavelengths_nm, &self.key.wavelengths_nm) {
            return Err(ValidationError::GridMismatch {
                field: "wavelengths_nm",
            });
        }
        if !same_bits(&self.angles_deg, &self.key.angles_deg) {
            return Err(ValidationError::GridMismatch {
                field: "angles_deg",
            });
        }
        if self.precision != self.key.precision {
            return Err(ValidationError::PrecisionMismatch {
                table: self.precision,
                key: self.key.precision,
            });
        }
        if self.tolerance.to_bits() != self.key.tolerance.to_bits() {
            return Err(ValidationError::ToleranceMismatch {
                table: self.tolerance,
                key: self.key.tolerance,
            });
        }
        let nw = self.n_wavelengths();
        let na = self.n_angles();
        for (field, a) in self.per_wavelength() {
            check_len(field, a, nw)?;
        }
        for (field, a) in self.per_angle() {
            check_len(field, a, nw.saturating_mul(na))?;
        }
        for (field, a) in self.per_wavelength().into_iter().chain(self.per_angle()) {
            if let Some((index, &value)) = a.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(ValidationError::NonFinite {
                    field,
                    index,
                    value,
                });
            }
        }
        let m = &self.moments;
        let scalars = [
            ("moments.mean_radius_um", m.mean_radius_um),
            ("moments.reff_um", m.reff_um),
            ("moments.veff", m.veff),
            ("moments.mean_area_um2", m.mean_area_um2),
            ("moments.volume_um3", m.volume_um3),
            ("moments.water_mass_g", m.water_mass_g.unwrap_or(0.0)),
            ("error_estimate", self.error_estimate),
        ];
        for (field, value) in scalars {
            if !value.is_finite() {
                return Err(ValidationError::NonFinite {
                    field,
                    index: 0,
                    value,
                });
            }
            if value < 0.0 {
                return Err(ValidationError::OutOfRange {
                    field,
                    index: 0,
                    value,
                    range: "[0, inf)",
                });
            }
        }
        let s = RANGE_SLACK;
        range("cext_um2", &self.cext_um2, |x| x >= 0.0, "[0, inf)")?;
        range("csca_um2", &self.csca_um2, |x| x >= 0.0, "[0, inf)")?;
        range("cback_um2_sr", &self.cback_um2_sr, |x| x >= 0.0, "[0, inf)")?;
        for (i, (&cabs, &cext)) in self.cabs_um2.iter().zip(&self.cext_um2).enumerate() {
            if cabs < -s * cext {
                return Err(ValidationError::OutOfRange {
                    field: "cabs_um2",
                    index: i,
                    value: cabs,
                    range: "[-1e-6 cext, inf)",
                });
            }
        }
        range("ssa", &self.ssa, |x| (-s..=1.0 + s).contains(&x), "[0, 1]")?;
        range("g", &self.g, |x| x.abs() <= 1.0 + s, "[-1, 1]")?;
        range("p11", &self.p11, |x| x >= 0.0, "[0, inf)")?;
        range("dolp", &self.dolp, |x| x.abs() <= 1.0 + s, "[-1, 1]")?;
        let a = Allowance::cabs(self.precision);
        for (index, ((&cabs, &cext), &csca)) in self
            .cabs_um2
            .iter()
            .zip(&self.cext_um2)
            .zip(&self.csca_um2)
            .enumerate()
        {
            let expected = cext - csca;
            if !a.admits(cabs, expected, cext) {
                return Err(ValidationError::Definition {
                    field: "cabs_um2",
                    index,
                    value: cabs,
                    expected,
                });
            }
        }
        Ok(())
    }

    /// Checks `cback_um2_sr = csca_um2 · P11(180°) / 4π` within [`Allowance::cback`] where the
    /// angle grid ends at 180° (SPEC.md §8.1). Not part of [`Table::validate`], and no reason to
    /// refuse a file: format 1.0 did not require it (the golden files' backscatter was chosen by
    /// hand), so a reader may report a table that fails it, not refuse it.
    pub fn check_backscatter(&self) -> Result<(), ValidationError> {
        let na = self.n_angles();
        if self.angles_deg.last() != Some(&180.0) {
            return Ok(());
        }
        let a = Allowance::cback(self.precision);
        let rows = self.p11.chunks_exact(na);
        for (index, ((&cback, &csca), row)) in self
            .cback_um2_sr
            .iter()
            .zip(&self.csca_um2)
            .zip(rows)
            .enumerate()
        {
            let expected = csca * row[na - 1] / (4.0 * PI);
            if !a.admits(cback, expected, expected) {
                return Err(ValidationError::Definition {
                    field: "cback_um2_sr",
                    index,
                    value: cback,
                    expected,
                });
            }
        }
        Ok(())
    }

    pub(crate) fn per_wavelength(&self) -> [(&'static str, &[f64]); 6] {
        [
            ("cext_um2", &self.cext_um2),
            ("csca_um2", &self.csca_um2),
            ("cabs_um2", &self.cabs_um2),
            ("ssa", &self.ssa),
            ("g", &self.g),
            ("cback_um2_sr", &self.cback_um2_sr),
        ]
    }

    pub(crate) fn per_angle(&self) -> [(&'static str, &[f64]); 2] {
        [("p11", &self.p11), ("dolp", &self.dolp)]
    }

    /// The table as stored at `precision`: every data array rounded to f32 (round to nearest)
    /// when the precision is f32, unchanged for f64. Decoding gives back exactly this.
    pub fn narrowed(&self) -> Table {
        let mut t = self.clone();
        if t.precision == Precision::F32 {
            for a in [
                &mut t.cext_um2,
                &mut t.csca_um2,
                &mut t.cabs_um2,
                &mut t.ssa,
                &mut t.g,
                &mut t.cback_um2_sr,
                &mut t.p11,
                &mut t.dolp,
            ] {
                for x in a.iter_mut() {
                    *x = *x as f32 as f64;
                }
            }
        }
        t
    }
}

fn check_len(field: &'static str, a: &[f64], expected: usize) -> Result<(), ValidationError> {
    if a.len() != expected {
        return Err(ValidationError::ArrayLength {
            field,
            expected,
            actual: a.len(),
        });
    }
    Ok(())
}

fn range(
    field: &'static str,
    a: &[f64],
    ok: impl Fn(f64) -> bool,
    range: &'static str,
) -> Result<(), ValidationError> {
    match a.iter().enumerate().find(|(_, x)| !ok(**x)) {
        Some((index, &value)) => Err(ValidationError::OutOfRange {
            field,
            index,
            value,
            range,
        }),
        None => Ok(()),
    }
}
