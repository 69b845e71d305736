//! Refractive index of liquid water, `m = n + iκ` (κ ≥ 0 absorbing), over the visible and near-IR.
//!
//! * **Real part `n`**: the IAPWS formulation of 1997, *Release on the Refractive Index of Ordinary
//!   Water Substance as a Function of Wavelength, Temperature and Pressure* (IAPWS R9-97), published as
//!   Harvey, Gallagher & Levelt Sengers (1998), J. Phys. Chem. Ref. Data **27**, 761–774. It is a
//!   function of vacuum wavelength, temperature and density: [`iapws_r9_97`].
//! * **Density of liquid water at 1 atm**: Kell (1975), J. Chem. Eng. Data **20**, 97–105, his
//!   rational-function fit at 1 atm:
//!   [`liquid_water_density`]. Used to turn the release into a function of wavelength and temperature.
//! * **Imaginary part `κ`**: the table of Hale & Querry (1973), Appl. Opt. **12**, 555–563 (25 °C), interpolated linearly in `ln κ` against wavelength: [`water_kappa`].
//!
//! [`water_index`] combines them. The glory's colours hardly depend on `κ` (≤ 1.6e-7 below 750 nm), but
//! large drops (r ≳ 100 µm) in the near-IR do absorb, so it is kept.
//!
//! Architecture invariant: pure functions of their arguments; every input outside the validated domain
//! gives a typed [`OpticsError`], never NaN.

use num_complex::Complex64;

use crate::OpticsError;

/// Shortest vacuum wavelength of the IAPWS R9-97 validity range, µm.
pub const IAPWS_LAMBDA_MIN_UM: f64 = 0.2;
/// Longest vacuum wavelength of the IAPWS R9-97 validity range, µm.
pub const IAPWS_LAMBDA_MAX_UM: f64 = 1.1;
/// Lowest temperature of the IAPWS R9-97 validity range, K (−12 °C, supercooled liquid).
pub const IAPWS_T_MIN_K: f64 = 261.15;
/// Highest temperature of the IAPWS R9-97 validity range, K (500 °C).
pub const IAPWS_T_MAX_K: f64 = 773.15;
/// Highest density of the IAPWS R9-97 validity range, kg/m³.
pub const IAPWS_RHO_MAX_KG_M3: f64 = 1060.0;

/// Lowest temperature accepted by the by-temperature API (liquid at 1 atm), °C: the release's −12 °C.
pub const LIQUID_T_MIN_C: f64 = -12.0;
/// Highest temperature accepted by the by-temperature API, °C: boiling at 1 atm.
pub const LIQUID_T_MAX_C: f64 = 100.0;

/// Shortest wavelength of [`water_kappa`] and [`water_index`], nm (first row of Hale & Querry).
pub const WAVELENGTH_MIN_NM: f64 = 200.0;
/// Longest wavelength of [`water_index`], nm (the IAPWS R9-97 limit; the κ table itself goes to 1200 nm).
pub const WAVELENGTH_MAX_NM: f64 = 1100.0;

/// `wavelength_nm` checked against the water model's domain, [`WAVELENGTH_MIN_NM`] to
/// [`WAVELENGTH_MAX_NM`] (vacuum, nm).
pub(crate) fn check_wavelength(wavelength_nm: f64) -> Result<f64, OpticsError> {
    OpticsError::check_range(
        "wavelength_nm",
        wavelength_nm,
        WAVELENGTH_MIN_NM,
        WAVELENGTH_MAX_NM,
    )
}

/// Coefficients `a0 … a7` of IAPWS R9-97 (the release's coefficient table).
const A: [f64; 8] = [
    0.244_257_733,
    9.746_344_76e-3,
    -3.732_349_96e-3,
    2.686_784_72e-4,
    1.589_205_70e-3,
    2.459_342_59e-3,
    0.900_704_920,
    -1.666_262_19e-2,
];
/// Reduced ultraviolet resonance wavelength `λ̄_UV` of IAPWS R9-97.
const LAMBDA_UV_BAR: f64 = 0.229_202_0;
/// Reduced infrared resonance wavelength `λ̄_IR` of IAPWS R9-97.
const LAMBDA_IR_BAR: f64 = 5.432_937;
/// Reference temperature `T*` of IAPWS R9-97, K.
const T_STAR_K: f64 = 273.15;
/// Reference density `ρ*` of IAPWS R9-97, kg/m³.
const RHO_STAR: f64 = 1000.0;
/// Reference wavelength `λ*` of IAPWS R9-97, µm.
const LAMBDA_STAR_UM: f64 = 0.589;

/// Real refractive index of water substance (liquid, vapour or supercritical) by IAPWS R9-97.
///
/// The release's defining equation, a Lorentz–Lorenz form in reduced variables `ρ̄ = ρ/ρ*`, `T̄ = T/T*`,
/// `λ̄ = λ/λ*` (`ρ* = 1000 kg/m³`, `T* = 273.15 K`, `λ* = 0.589 µm`):
///
/// ```text
/// (n² − 1)/(n² + 2) · 1/ρ̄ = a0 + a1 ρ̄ + a2 T̄ + a3 λ̄² T̄ + a4/λ̄² + a5/(λ̄² − λ̄_UV²)
///                          + a6/(λ̄² − λ̄_IR²) + a7 ρ̄²
/// ```
///
/// * `lambda_um`: **vacuum** wavelength in µm, `[0.2, 1.1]`.
/// * `t_k`: temperature in K (ITS-90), `[261.15, 773.15]`.
/// * `rho_kg_m3`: density in kg/m³, `[0, 1060]`.
///
/// Returns `n` relative to vacuum. The release states an uncertainty of order 1e-5 in `n` for liquid
/// water near ambient conditions (larger in the UV and at high temperature and density; that
/// statement was not re-read for this crate). Its own check values are reproduced to all 8 printed digits
/// (tests/water.rs): `n = 1.33285819` at 298.15 K, 997.047435 kg/m³, 0.5893 µm.
///
/// ```
/// let n = glory_optics::water::iapws_r9_97(0.5893, 298.15, 997.047435).unwrap();
/// assert!((n - 1.33285819).abs() < 5e-9);
/// ```
pub fn iapws_r9_97(lambda_um: f64, t_k: f64, rho_kg_m3: f64) -> Result<f64, OpticsError> {
    OpticsError::check_range(
        "wavelength_um",
        lambda_um,
        IAPWS_LAMBDA_MIN_UM,
        IAPWS_LAMBDA_MAX_UM,
    )?;
    OpticsError::check_range("temperature_k", t_k, IAPWS_T_MIN_K, IAPWS_T_MAX_K)?;
    OpticsError::check_range("density_kg_m3", rho_kg_m3, 0.0, IAPWS_RHO_MAX_KG_M3)?;

    let rho = rho_kg_m3 / RHO_STAR;
    let t = t_k / T_STAR_K;
    let l2 = (lambda_um / LAMBDA_STAR_UM).powi(2);
    let rhs = A[0]
        + A[1] * rho
        + A[2] * t
        + A[3] * l2 * t
        + A[4] / l2
        + A[5] / (l2 - LAMBDA_UV_BAR * LAMBDA_UV_BAR)
        + A[6] / (l2 - LAMBDA_IR_BAR * LAMBDA_IR_BAR)
        + A[7] * rho * rho;
    // Lorentz–Lorenz: A = (n²−1)/(n²+2) ⇒ n² = (1 + 2A)/(1 − A). Inside the domain 0 ≤ A < 0.23.
    let lorentz_lorenz = rho * rhs;
    Ok(((1.0 + 2.0 * lorentz_lorenz) / (1.0 - lorentz_lorenz)).sqrt())
}

/// Density of liquid water at 1 atm (101.325 kPa), kg/m³, by Kell (1975)'s fit.
///
/// ```text
/// ρ(t) = (999.83952 + 16.945176 t − 7.9870401e-3 t² − 46.170461e-6 t³ + 105.56302e-9 t⁴
///         − 280.54253e-12 t⁵) / (1 + 16.879850e-3 t)        [kg/m³, t in °C]
/// ```
///
/// Kell fitted 0–150 °C (IPTS-68; the shift to ITS-90 is < 0.03 K here and changes ρ by < 0.01 kg/m³);
/// it is accurate to a few ppm there. This function accepts `t_c` in `[−12, 100]` °C:
/// * **0–100 °C**: Kell's formula as published. At 0 °C it gives 999.8395 kg/m³ against 999.843 from
///   IAPWS-95 at 0.1 MPa; the difference moves `n` by about 1e-6.
/// * **−12–0 °C (supercooled)**: Kell's formula *extrapolated*. It gives 998.117 kg/m³ at −10 °C and
///   997.476 at −12 °C. Measured supercooled densities (Hare & Sorensen 1987, J. Chem. Phys. **87**, 4840)
///   are about 998.12 at −10 °C; the agreement to ≈ 0.05 kg/m³ was not re-checked against that paper in
///   this crate, so take the supercooled branch as good to ≈ 0.1 kg/m³, i.e. ≈ 3e-5 in `n`
///   (∂n/∂ρ ≈ 3.4e-4 per kg/m³).
///
/// The saturated-liquid density of IAPWS SR1-86 is *not* used: at 0 °C it is 0.05 kg/m³ below the
/// 1-atm density and shifts `n` by −1.8e-5, enough to miss the 1e-5 check values at 0 °C.
pub fn liquid_water_density(t_c: f64) -> Result<f64, OpticsError> {
    let t = OpticsError::check_range("temperature_c", t_c, LIQUID_T_MIN_C, LIQUID_T_MAX_C)?;
    let num = 999.839_52
        + t * (16.945_176
            + t * (-7.987_040_1e-3
                + t * (-46.170_461e-6 + t * (105.563_02e-9 + t * (-280.542_53e-12)))));
    Ok(num / (1.0 + 16.879_850e-3 * t))
}

/// Real refractive index of liquid water at 1 atm, by IAPWS R9-97 with the density of Kell (1975).
///
/// * `wavelength_nm`: vacuum wavelength, nm, `[200, 1100]`.
/// * `temperature_c`: °C, `[−12, 100]` (see [`liquid_water_density`] for the supercooled branch).
///
/// Check values (tests/water.rs), 0 °C: 1.34459 / 1.33780 / 1.33568 / 1.33401 / 1.33148 at
/// 400 / 500 / 550 / 600 / 700 nm, all reproduced to better than 1e-5.
pub fn water_real_index(wavelength_nm: f64, temperature_c: f64) -> Result<f64, OpticsError> {
    check_wavelength(wavelength_nm)?;
    let rho = liquid_water_density(temperature_c)?;
    iapws_r9_97(wavelength_nm * 1e-3, temperature_c + 273.15, rho)
}

/// Imaginary refractive index `κ` of liquid water (25 °C) by Hale & Querry (1973)'s table,
/// wavelength in nm and κ dimensionless.
///
/// Transcribed from the published table (every 25 nm from 200 to 1000 nm, then 1200 nm). The
/// transcription was cross-checked against two independent public copies of the table (the 6S code's
/// `tni` array and a data listing of refractiveindex.info's "Hale & Querry 1973" page); one third copy
/// reads 2.29e-8 at 675 nm where the other two read 2.23e-8, and 2.23e-8 is used.
pub const HALE_QUERRY_1973: [(f64, f64); 34] = [
    (200.0, 1.10e-7),
    (225.0, 4.90e-8),
    (250.0, 3.35e-8),
    (275.0, 2.35e-8),
    (300.0, 1.60e-8),
    (325.0, 1.08e-8),
    (350.0, 6.50e-9),
    (375.0, 3.50e-9),
    (400.0, 1.86e-9),
    (425.0, 1.30e-9),
    (450.0, 1.02e-9),
    (475.0, 9.35e-10),
    (500.0, 1.00e-9),
    (525.0, 1.32e-9),
    (550.0, 1.96e-9),
    (575.0, 3.60e-9),
    (600.0, 1.09e-8),
    (625.0, 1.39e-8),
    (650.0, 1.64e-8),
    (675.0, 2.23e-8),
    (700.0, 3.35e-8),
    (725.0, 9.15e-8),
    (750.0, 1.56e-7),
    (775.0, 1.48e-7),
    (800.0, 1.25e-7),
    (825.0, 1.82e-7),
    (850.0, 2.93e-7),
    (875.0, 3.91e-7),
    (900.0, 4.86e-7),
    (925.0, 1.06e-6),
    (950.0, 2.93e-6),
    (975.0, 3.48e-6),
    (1000.0, 2.89e-6),
    (1200.0, 9.89e-6),
];

/// Imaginary part `κ ≥ 0` of the refractive index of liquid water, Hale & Querry (1973), 25 °C.
///
/// Linear interpolation of `ln κ` against wavelength between the rows of [`HALE_QUERRY_1973`]; exact
/// at the tabulated wavelengths. `wavelength_nm` (vacuum) must lie in `[200, 1100]` nm. No temperature
/// dependence is modelled: κ of water changes by a few per cent per 10 K in the red (Pegau et al.
/// 1997), far below what the glory can show.
pub fn water_kappa(wavelength_nm: f64) -> Result<f64, OpticsError> {
    let w = check_wavelength(wavelength_nm)?;
    // First row whose wavelength is ≥ w; w ≥ 200 nm so the index is ≥ 0, and w ≤ 1100 < 1200 so it
    // is always found.
    let hi = HALE_QUERRY_1973
        .iter()
        .position(|&(l, _)| l >= w)
        .unwrap_or(HALE_QUERRY_1973.len() - 1);
    if hi == 0 {
        return Ok(HALE_QUERRY_1973[0].1);
    }
    let (l0, k0) = HALE_QUERRY_1973[hi - 1];
    let (l1, k1) = HALE_QUERRY_1973[hi];
    let f = (w - l0) / (l1 - l0);
    Ok((k0.ln() + f * (k1.ln() - k0.ln())).exp())
}

/// Complex refractive index `m = n + iκ` (κ ≥ 0 absorbing) of liquid water at 1 atm, relative to vacuum.
///
/// `n` from [`water_real_index`] (IAPWS R9-97 + Kell 1975), `κ` from [`water_kappa`] (Hale & Querry
/// 1973, 25 °C). Domain: `wavelength_nm` in `[200, 1100]` (vacuum), `temperature_c` in `[−12, 100]`.
/// For a droplet in air, divide by the index of air (≈ 1.00028 at sea level) if that matters; the
/// glory's ring radii change by ≈ 3e-4 relative, which is below what is usually resolved.
///
/// ```
/// let m = glory_optics::water::water_index(550.0, 0.0).unwrap();
/// assert!((m.re - 1.33568).abs() < 1e-5);
/// assert!((m.im - 1.96e-9).abs() < 1e-12);
/// ```
pub fn water_index(wavelength_nm: f64, temperature_c: f64) -> Result<Complex64, OpticsError> {
    let n = water_real_index(wavelength_nm, temperature_c)?;
    let k = water_kappa(wavelength_nm)?;
    Ok(Complex64::new(n, k))
}
