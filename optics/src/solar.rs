//! The sun as a light source: its spectrum above the atmosphere and its angular size.
//!
//! * [`astm_g173_etr`]: the extraterrestrial (ETR) spectral irradiance of ASTM G173-03, **W m⁻² nm⁻¹**
//!   at 1 au, 280–1100 nm, interpolated linearly in wavelength between the tabulated points (0.5 nm
//!   steps below 400 nm, 1 nm above). The table is embedded from `optics/data/` (see the README there
//!   for provenance).
//! * [`planck_spectral_radiance`]: a blackbody, **W m⁻² sr⁻¹ nm⁻¹**, and [`BlackbodySun`], the seed
//!   paper's 5700 K blackbody sun scaled to the ETR's irradiance over 380–780 nm, so the two spectra
//!   can be swapped without changing the brightness of a rendering.
//! * [`SolarSpectrum`]: the choice between them, as plain data.
//! * [`SUN_ANGULAR_DIAMETER_DEG`] and its yearly range, for the solar disk and the shadow's penumbra.
//!
//! Wavelengths are in vacuum, nm. Architecture invariant: no file is read at run time; out-of-domain
//! input gives a typed [`OpticsError`], never NaN.

use std::sync::OnceLock;

use crate::OpticsError;

/// The ASTM G173-03 ETR column, 280–1100 nm, as shipped in `optics/data/`.
const ETR_CSV: &str = include_str!("../data/astm_g173_etr_280_1100.csv");

/// Shortest wavelength of the embedded ETR table, nm.
pub const ETR_WAVELENGTH_MIN_NM: f64 = 280.0;
/// Longest wavelength of the embedded ETR table, nm.
pub const ETR_WAVELENGTH_MAX_NM: f64 = 1100.0;

/// `wavelength_nm` checked against the ETR table's domain, [`ETR_WAVELENGTH_MIN_NM`] to
/// [`ETR_WAVELENGTH_MAX_NM`].
fn check_etr_wavelength(wavelength_nm: f64) -> Result<f64, OpticsError> {
    OpticsError::check_range(
        "wavelength_nm",
        wavelength_nm,
        ETR_WAVELENGTH_MIN_NM,
        ETR_WAVELENGTH_MAX_NM,
    )
}

/// Lower end of the visible band over which [`BlackbodySun`] is matched to the ETR, nm (CIE range).
pub const VISIBLE_MIN_NM: f64 = 380.0;
/// Upper end of the visible band over which [`BlackbodySun`] is matched to the ETR, nm.
pub const VISIBLE_MAX_NM: f64 = 780.0;

/// The seed paper's solar blackbody temperature, K (Liu et al. 2006, §3).
pub const SUN_BLACKBODY_TEMPERATURE_K: f64 = 5700.0;

/// Mean angular diameter of the sun seen from the Earth, degrees.
///
/// Twice the solar semidiameter at 1 au, 959.63″ (Astronomical Almanac), = 1919.3″ = 0.5331°.
pub const SUN_ANGULAR_DIAMETER_DEG: f64 = 0.533;
/// Smallest angular diameter over the year, at aphelion (1.0167 au): 0.533°/1.0167, degrees.
pub const SUN_ANGULAR_DIAMETER_MIN_DEG: f64 = 0.524;
/// Largest angular diameter over the year, at perihelion (0.9833 au): 0.533°/0.9833, degrees.
pub const SUN_ANGULAR_DIAMETER_MAX_DEG: f64 = 0.542;

/// How many widths behind an opaque object its umbra ends: `1 / (2 tan(α/2))` for the sun's angular
/// diameter `α` = [`SUN_ANGULAR_DIAMETER_DEG`]; ≈ 107.5. (For a width `w`, the umbra ends `≈ 107 w`
/// behind it; PHYSICS.md §3.)
pub fn umbra_length_per_width() -> f64 {
    1.0 / (2.0 * (SUN_ANGULAR_DIAMETER_DEG.to_radians() / 2.0).tan())
}

/// Planck constant, J s (SI 2019, exact).
const H: f64 = 6.626_070_15e-34;
/// Speed of light in vacuum, m/s (exact).
const C: f64 = 299_792_458.0;
/// Boltzmann constant, J/K (SI 2019, exact).
const K_B: f64 = 1.380_649e-23;

/// The embedded ETR table as `(wavelength_nm, W m⁻² nm⁻¹)` rows, ascending in wavelength.
///
/// Parsed once from the embedded CSV (941 rows). The values are exactly those of the CSV.
pub fn etr_table() -> &'static [(f64, f64)] {
    static TABLE: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    TABLE.get_or_init(|| {
        ETR_CSV
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("wavelength") && !l.is_empty())
            .map(|l| {
                let (w, e) = l
                    .split_once(',')
                    .expect("embedded ETR table: two columns per row");
                (
                    w.trim()
                        .parse()
                        .expect("embedded ETR table: numeric wavelength"),
                    e.trim().parse().expect("embedded ETR table: numeric ETR"),
                )
            })
            .collect()
    })
}

/// ASTM G173-03 extraterrestrial spectral irradiance at 1 au, **W m⁻² nm⁻¹**.
///
/// Linear interpolation in wavelength between the tabulated points; exact at them. `wavelength_nm` in
/// `[280, 1100]`. The full ASTM table integrates to 1347.9 W m⁻² over 280–4000 nm; the embedded part
/// gives 1010.13 W m⁻² over 280–1100 nm and 655.88 W m⁻² over 380–780 nm (trapezoid rule on the
/// tabulated points).
///
/// ```
/// let e = glory_optics::solar::astm_g173_etr(550.0).unwrap();
/// assert_eq!(e, 1.863);
/// ```
pub fn astm_g173_etr(wavelength_nm: f64) -> Result<f64, OpticsError> {
    let w = check_etr_wavelength(wavelength_nm)?;
    let t = etr_table();
    // Index of the first row with wavelength > w, in 1..=len.
    let hi = t.partition_point(|&(l, _)| l <= w);
    if hi == 0 {
        return Ok(t[0].1);
    }
    let (l0, e0) = t[hi - 1];
    if hi == t.len() || l0 == w {
        return Ok(e0);
    }
    let (l1, e1) = t[hi];
    Ok(e0 + (e1 - e0) * (w - l0) / (l1 - l0))
}

/// Blackbody spectral radiance by Planck's law, **W m⁻² sr⁻¹ nm⁻¹** (per nm of vacuum wavelength):
///
/// ```text
/// B_λ(T) = 2 h c² / λ⁵ · 1 / (exp(h c / (λ k T)) − 1)
/// ```
///
/// with the exact SI 2019 values of `h`, `c`, `k`. `wavelength_nm` in `[1, 1e7]`, `temperature_k` in
/// `[1, 1e6]`. Its peak lies at Wien's `λ_max = b/T`, `b = 2.897771955e-3 m K` (508.4 nm at 5700 K),
/// and `π ∫ B_λ dλ = σ T⁴` (both tested).
pub fn planck_spectral_radiance(
    wavelength_nm: f64,
    temperature_k: f64,
) -> Result<f64, OpticsError> {
    let w = OpticsError::check_range("wavelength_nm", wavelength_nm, 1.0, 1e7)?;
    let t = OpticsError::check_range("temperature_k", temperature_k, 1.0, 1e6)?;
    let lambda = w * 1e-9;
    let x = H * C / (lambda * K_B * t);
    // exp_m1 keeps precision for x ≪ 1; for x ≳ 709 it is +∞ and the radiance is a clean 0.
    Ok(2.0 * H * C * C / lambda.powi(5) / x.exp_m1() * 1e-9)
}

/// Trapezoid integral of `f` over the ETR grid points within `[a, b]` (both ETR grid points).
fn integrate_on_etr_grid(a: f64, b: f64, f: impl Fn(f64, f64) -> f64) -> f64 {
    let rows: Vec<&(f64, f64)> = etr_table()
        .iter()
        .filter(|(l, _)| (a..=b).contains(l))
        .collect();
    rows.windows(2)
        .map(|p| (p[1].0 - p[0].0) * 0.5 * (f(p[0].0, p[0].1) + f(p[1].0, p[1].1)))
        .sum()
}

/// `∫ₐᵇ E dλ` of the ETR as the piecewise-linear function of its table (exact for it), W m⁻²;
/// `a < b` within the table.
fn etr_integral(a: f64, b: f64) -> f64 {
    let t = etr_table();
    let at = |w: f64| astm_g173_etr(w).unwrap_or(0.0);
    let mut acc = 0.0;
    let mut x0 = a;
    // The table's nodes inside (a, b), then b.
    let start = t.partition_point(|&(l, _)| l <= a);
    for &(l, _) in t[start..].iter().take_while(|(l, _)| *l < b) {
        acc += 0.5 * (l - x0) * (at(x0) + at(l));
        x0 = l;
    }
    acc + 0.5 * (b - x0) * (at(x0) + at(b))
}

/// Integrated ETR irradiance over `[380, 780]` nm, W m⁻² (trapezoid rule on the tabulated points).
pub fn etr_visible_irradiance() -> f64 {
    integrate_on_etr_grid(VISIBLE_MIN_NM, VISIBLE_MAX_NM, |_, e| e)
}

/// A blackbody sun, scaled to spectral **irradiance** (W m⁻² nm⁻¹) such that its integral over
/// 380–780 nm equals the ASTM G173 ETR's (655.88 W m⁻²).
///
/// The scale factor is computed once by the same trapezoid rule on the ETR's grid, so the two
/// integrals agree to rounding. (The geometric factor, the sun's solid angle times π, would give the
/// same order: a 5772 K blackbody through 6.8e-5 sr gives ≈ 1361 W m⁻² in total.) The seed paper uses
/// 5700 K: [`SUN_BLACKBODY_TEMPERATURE_K`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlackbodySun {
    temperature_k: f64,
    /// Multiplies the radiance in W m⁻² sr⁻¹ nm⁻¹ to give W m⁻² nm⁻¹.
    scale_sr: f64,
}

impl BlackbodySun {
    /// A blackbody sun at `temperature_k` in `[1000, 100 000]` K.
    pub fn new(temperature_k: f64) -> Result<Self, OpticsError> {
        let t = OpticsError::check_range("temperature_k", temperature_k, 1000.0, 100_000.0)?;
        let radiance = integrate_on_etr_grid(VISIBLE_MIN_NM, VISIBLE_MAX_NM, |l, _| {
            planck_spectral_radiance(l, t).unwrap_or(0.0)
        });
        Ok(Self {
            temperature_k: t,
            scale_sr: etr_visible_irradiance() / radiance,
        })
    }

    /// The temperature, K.
    pub fn temperature_k(&self) -> f64 {
        self.temperature_k
    }

    /// Effective solid angle (sr) that turns the radiance into the matched irradiance. It is of the
    /// order of the sun's true solid angle, `π (0.2665°)² = 6.8e-5 sr` (a small uniform disk of
    /// radiance `B` gives the irradiance `B Ω`); the exact value depends on the temperature.
    pub fn scale_sr(&self) -> f64 {
        self.scale_sr
    }

    /// Spectral irradiance, W m⁻² nm⁻¹, at `wavelength_nm` in `[280, 1100]` (the ETR's domain, so the
    /// two suns answer the same questions).
    pub fn irradiance(&self, wavelength_nm: f64) -> Result<f64, OpticsError> {
        let w = check_etr_wavelength(wavelength_nm)?;
        Ok(planck_spectral_radiance(w, self.temperature_k)? * self.scale_sr)
    }
}

/// Which solar spectrum to use, as plain data (for requests and configuration).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SolarSpectrum {
    /// ASTM G173-03 extraterrestrial spectrum (the default: PHYSICS.md errata, "the sun as a 5700 K
    /// blackbody").
    #[default]
    AstmG173Etr,
    /// A blackbody at `temperature_k`, scaled as [`BlackbodySun`].
    Blackbody {
        /// Temperature, K.
        temperature_k: f64,
    },
}

impl SolarSpectrum {
    /// The seed paper's choice: a 5700 K blackbody.
    pub fn paper_blackbody() -> Self {
        Self::Blackbody {
            temperature_k: SUN_BLACKBODY_TEMPERATURE_K,
        }
    }

    /// Spectral irradiance above the atmosphere at 1 au, W m⁻² nm⁻¹, at each wavelength (nm, within
    /// `[280, 1100]`). The blackbody's scale factor is computed once per call.
    pub fn sample(&self, wavelengths_nm: &[f64]) -> Result<Vec<f64>, OpticsError> {
        match *self {
            Self::AstmG173Etr => wavelengths_nm.iter().map(|&w| astm_g173_etr(w)).collect(),
            Self::Blackbody { temperature_k } => {
                let sun = BlackbodySun::new(temperature_k)?;
                wavelengths_nm.iter().map(|&w| sun.irradiance(w)).collect()
            }
        }
    }

    /// Mean spectral irradiance over each cell of `grid_nm` (increasing, within `[280, 1100]`),
    /// W m⁻² nm⁻¹: the cells of [`crate::colour::cell`], halfway between neighbouring wavelengths.
    /// The ETR is integrated exactly as the piecewise-linear function of its table (0.5–1 nm
    /// steps), so a coarse grid averages the Fraunhofer lines in each cell instead of hitting or
    /// missing them (the Ca II H and K lines at 393/397 nm, the G band at 430 nm, Hβ at 486 nm, the
    /// Mg b triplet at 517 nm, Na D at 589 nm, Hα at 656 nm); the blackbody, smooth, by the
    /// midpoint rule at ≤ 0.5 nm. A grid of one wavelength gives its point value.
    pub fn cell_means(&self, grid_nm: &[f64]) -> Result<Vec<f64>, OpticsError> {
        for &w in grid_nm {
            check_etr_wavelength(w)?;
        }
        if let Some(p) = grid_nm.windows(2).find(|p| p[1] <= p[0]) {
            return Err(OpticsError::InvalidList {
                name: "wavelength grid",
                reason: format!("must be strictly increasing, got {} then {}", p[0], p[1]),
            });
        }
        if grid_nm.len() < 2 {
            return self.sample(grid_nm);
        }
        let bb = match *self {
            Self::AstmG173Etr => None,
            Self::Blackbody { temperature_k } => Some(BlackbodySun::new(temperature_k)?),
        };
        (0..grid_nm.len())
            .map(|i| {
                let (a, b) = crate::colour::cell(grid_nm, i);
                match &bb {
                    None => Ok(etr_integral(a, b) / (b - a)),
                    Some(sun) => {
                        let n = ((b - a) / 0.5).ceil().max(1.0) as usize;
                        let h = (b - a) / n as f64;
                        let mut acc = 0.0;
                        for k in 0..n {
                            acc += sun.irradiance(a + (k as f64 + 0.5) * h)?;
                        }
                        Ok(acc / n as f64)
                    }
                }
            })
            .collect()
    }

    /// Spectral irradiance at one wavelength, W m⁻² nm⁻¹. For many wavelengths prefer [`Self::sample`].
    pub fn irradiance(&self, wavelength_nm: f64) -> Result<f64, OpticsError> {
        Ok(self.sample(&[wavelength_nm])?[0])
    }
}
