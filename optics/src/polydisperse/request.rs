//! What a table is computed from: a [`TableRequest`] (the droplet population, wavelengths,
//! refractive index, medium, angles and tolerance) and its check against the engine's domain.

use num_complex::Complex64;

use crate::OpticsError;
use crate::distribution::TruncatedDistribution;
use crate::mie::{self, AngleSet};

/// Width, in size parameter, of the initial panels. On the glory slice at tolerance 1e-3, before the
/// proxy stage, the radii needed were 117k (δx = 0.5), 107k (0.25), 102k (0.12), 121k (0.06): finer
/// starts waste nodes where the integrand is smooth, coarser ones waste the bisected parents. With
/// the proxy stage parents are cheap and what counts is the full-angle work: 3.48e9 term×angle×radius
/// at δx = 0.5 against 3.79e9 at 0.25 and 4.46e9 at 0.125 (BENCHMARKS.md §2).
pub const INITIAL_PANEL_DX: f64 = 0.5;

/// Smallest tolerance a table may ask for.
pub const TOLERANCE_MIN: f64 = 1e-6;
/// Largest tolerance a table may ask for.
pub const TOLERANCE_MAX: f64 = 0.1;
/// Default cap on panels per wavelength.
pub const DEFAULT_MAX_PANELS: usize = 20_000;

/// The droplets' refractive index as a function of wavelength (m = n + iκ, κ ≥ 0 absorbing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IndexModel {
    /// The same index at every wavelength.
    Constant(Complex64),
    /// Liquid water at this temperature, [`crate::water::water_index`].
    Water { temperature_c: f64 },
}

impl IndexModel {
    /// The index at a vacuum wavelength in nm.
    pub fn at(&self, wavelength_nm: f64) -> Result<Complex64, OpticsError> {
        match *self {
            IndexModel::Constant(m) => Ok(m),
            IndexModel::Water { temperature_c } => {
                crate::water::water_index(wavelength_nm, temperature_c)
            }
        }
    }
}

/// Everything a table is computed from.
#[derive(Debug, Clone)]
pub struct TableRequest {
    /// The droplet population, truncated and normalised.
    pub distribution: TruncatedDistribution,
    /// Vacuum wavelengths, nm.
    pub wavelengths_nm: Vec<f64>,
    /// The droplets' refractive index.
    pub index: IndexModel,
    /// Real index of the medium N (x = 2πrN/λ, m relative = m/N).
    pub medium_index: f64,
    /// Scattering angles, degrees, in [0, 180].
    pub angles_deg: Vec<f64>,
    /// Relative accuracy asked of P11 at every angle and of the cross-sections.
    pub tolerance: f64,
    /// Cap on panels per wavelength (bounds memory and time); hitting it ends refinement early and the
    /// error estimate says how far it got.
    pub max_panels: usize,
    /// Width, in size parameter, of the initial panels ([`INITIAL_PANEL_DX`] by default).
    pub initial_panel_dx: f64,
}

impl TableRequest {
    /// Check every field against its domain.
    pub fn validate(&self) -> Result<(), OpticsError> {
        if self.wavelengths_nm.is_empty() {
            return Err(OpticsError::InvalidList {
                name: "wavelengths_nm",
                reason: "needs at least one wavelength".into(),
            });
        }
        for &l in &self.wavelengths_nm {
            OpticsError::check_range("wavelengths_nm", l, 100.0, 100_000.0)?;
            let m = self.index.at(l)?;
            mie::check_domain(1.0, m / self.medium_index)?;
        }
        OpticsError::check_range("medium_index", self.medium_index, 1.0, 3.0)?;
        OpticsError::check_range("tolerance", self.tolerance, TOLERANCE_MIN, TOLERANCE_MAX)?;
        AngleSet::from_degrees(&self.angles_deg)?;
        let (_, r_max) = self.distribution.range();
        let l_min = self
            .wavelengths_nm
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let x_max = mie::size_parameter(r_max * 1000.0, l_min, self.medium_index);
        OpticsError::check_range("largest size parameter", x_max, 0.0, mie::X_MAX)?;
        OpticsError::check_range("initial_panel_dx", self.initial_panel_dx, 1e-4, 100.0)?;
        if self.max_panels == 0 {
            return Err(OpticsError::InvalidList {
                name: "max_panels",
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}
