//! Check values for Rayleigh scattering by air: Bodhaine et al. (1999) Table 3 cross-sections, the
//! King factor, the sea-level optical depth, and the phase function's normalisation.

use glory_optics::OpticsError;
use glory_optics::rayleigh::{
    MolecularAtmosphere, air_phase_function, cross_section_cm2, depolarisation_ratio,
    gravity_cm_s2, king_factor_air, mean_molecular_weight, optical_depth, phase_function,
    refractive_index_air,
};

#[test]
fn cross_sections_match_bodhaine_table_3() {
    // Printed to 4 significant digits: agree to half a unit of the last one.
    for (nm, expected, half_unit) in [
        (400.0, 1.674e-26, 0.0005e-26),
        (550.0, 4.511e-27, 0.0005e-27),
        (700.0, 1.693e-27, 0.0005e-27),
    ] {
        let s = cross_section_cm2(nm, 360.0).unwrap();
        assert!(
            (s - expected).abs() <= half_unit,
            "{nm} nm: σ = {s:.5e}, expected {expected:e} ± {half_unit:e}"
        );
    }
}

#[test]
fn king_factor_and_depolarisation_at_550() {
    let f = king_factor_air(550.0, 360.0).unwrap();
    assert!((f - 1.049).abs() < 5e-4, "F_air = {f}");
    // Omitting the King factor makes σ 4.7–4.9 % low (PHYSICS.md errata, eq. 15).
    assert!(((f - 1.0) - 0.048).abs() < 2e-3);
    let rho = depolarisation_ratio(550.0, 360.0).unwrap();
    assert!((rho - 0.0283).abs() < 2e-4, "ρ = {rho}");
    // Round trip through F = (6 + 3ρ)/(6 − 7ρ).
    assert!(((6.0 + 3.0 * rho) / (6.0 - 7.0 * rho) - f).abs() < 1e-14);
    // King factor decreases with wavelength and increases (slightly) with CO₂.
    assert!(king_factor_air(400.0, 360.0).unwrap() > f);
    assert!(king_factor_air(550.0, 1000.0).unwrap() > f);
}

#[test]
fn refractive_index_of_standard_air() {
    // Peck & Reeder (1972): (n − 1)·10⁸ ≈ 27 782 at 550 nm, 300 ppm.
    let n = refractive_index_air(550.0, 300.0).unwrap();
    assert!(
        ((n - 1.0) * 1e8 - 27_782.5).abs() < 0.5,
        "n − 1 = {:e}",
        n - 1.0
    );
    // The CO₂ correction: 360 ppm is 0.54 · 6e-5 = 3.24e-5 relative above 300 ppm.
    let n360 = refractive_index_air(550.0, 360.0).unwrap();
    assert!((((n360 - 1.0) / (n - 1.0)) - (1.0 + 0.54 * 60e-6)).abs() < 1e-12);
}

#[test]
fn sea_level_optical_depth_at_550() {
    let tau = optical_depth(550.0, 360.0, 1013.25, 45.0, 0.0).unwrap();
    assert!((tau - 0.097).abs() < 5e-4, "τ = {tau}");
    // Proportional to pressure.
    let tau_half = optical_depth(550.0, 360.0, 506.625, 45.0, 0.0).unwrap();
    assert!((tau_half / tau - 0.5).abs() < 1e-12);
    // Smaller at the equator (g is smaller, so the same pressure holds more air: larger τ).
    let tau_eq = optical_depth(550.0, 360.0, 1013.25, 0.0, 0.0).unwrap();
    assert!(tau_eq > tau);
    // Roughly λ⁻⁴: 400 nm is 3.6–3.8× 550 nm.
    let r = optical_depth(400.0, 360.0, 1013.25, 45.0, 0.0).unwrap() / tau;
    assert!((3.6..3.8).contains(&r), "ratio {r}");
}

#[test]
fn gravity_and_molecular_weight() {
    assert!((gravity_cm_s2(45.0, 0.0).unwrap() - 980.616).abs() < 1e-9);
    // The formula's own values at the poles and the equator (980.616 · (1 ± 0.0026373 + 0.0000059)),
    // and within 0.02 cm s⁻² of the 1980 international gravity formula (983.2186, 978.0327).
    let pole = gravity_cm_s2(90.0, 0.0).unwrap();
    let equator = gravity_cm_s2(0.0, 0.0).unwrap();
    assert!((pole - 983.207_964).abs() < 1e-6, "{pole}");
    assert!((equator - 978.035_607).abs() < 1e-6, "{equator}");
    assert!((pole - 983.2186).abs() < 0.02 && (equator - 978.0327).abs() < 0.02);
    // Free-air gradient ≈ 0.3086 mGal/m = 3.086e-4 cm s⁻² per metre.
    let dg = gravity_cm_s2(45.0, 0.0).unwrap() - gravity_cm_s2(45.0, 1000.0).unwrap();
    assert!((dg - 0.3085).abs() < 1e-3, "{dg}");
    assert!((mean_molecular_weight(360.0).unwrap() - 28.96492).abs() < 1e-5);
}

/// Gauss–Legendre would be exact for this polynomial; composite Simpson with a fine grid is enough
/// and independent of the closed form.
fn integrate_sphere(p: impl Fn(f64) -> f64) -> f64 {
    let n = 2000;
    let h = 2.0 / n as f64;
    let mut s = p(-1.0) + p(1.0);
    for i in 1..n {
        let mu = -1.0 + i as f64 * h;
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * p(mu);
    }
    2.0 * std::f64::consts::PI * s * h / 3.0
}

#[test]
fn phase_function_is_normalised_to_four_pi() {
    for rho in [0.0, 0.0283, 0.1, 0.5] {
        let integral = integrate_sphere(|mu| phase_function(mu, rho).unwrap());
        assert!(
            (integral / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12,
            "ρ = {rho}: ∫P dΩ = {integral}"
        );
    }
    let integral = integrate_sphere(|mu| air_phase_function(550.0, 360.0, mu).unwrap());
    assert!((integral / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12);
}

#[test]
fn phase_function_shape() {
    // ρ = 0: classical 3/4 (1 + cos²Θ).
    assert!((phase_function(1.0, 0.0).unwrap() - 1.5).abs() < 1e-15);
    assert!((phase_function(0.0, 0.0).unwrap() - 0.75).abs() < 1e-15);
    // Depolarisation fills in 90°: P(90°)/P(0°) = (1 + 3γ)/(2 + 2γ).
    let rho = 0.0283;
    let gamma = rho / (2.0 - rho);
    let ratio = phase_function(0.0, rho).unwrap() / phase_function(1.0, rho).unwrap();
    assert!((ratio - (1.0 + 3.0 * gamma) / (2.0 + 2.0 * gamma)).abs() < 1e-15);
    assert!(ratio > 0.5);
    // Symmetric fore and aft.
    assert_eq!(
        phase_function(0.3, rho).unwrap(),
        phase_function(-0.3, rho).unwrap()
    );
}

#[test]
fn molecular_atmosphere_coefficients() {
    let atm = MolecularAtmosphere::default();
    let beta0 = atm.scattering_coefficient_per_m(550.0, 0.0).unwrap();
    assert!((beta0 - 1.1488e-5).abs() < 1e-8, "β = {beta0:e} m⁻¹");
    let beta8 = atm.scattering_coefficient_per_m(550.0, 7.994).unwrap();
    assert!((beta8 / beta0 - (-1.0f64).exp()).abs() < 1e-12);
    // The Nishita scale height gives a column ~5 % short of B99; the matched one reproduces it.
    let tau_b99 = optical_depth(550.0, 360.0, 1013.25, 45.0, 0.0).unwrap();
    let tau_nishita = atm.vertical_optical_depth(550.0).unwrap();
    assert!(
        (tau_nishita / tau_b99 - 0.947).abs() < 0.003,
        "{tau_nishita}"
    );
    let matched = MolecularAtmosphere::matching_b99();
    assert!((matched.scale_height_km - 8.45).abs() < 0.01);
    for nm in [400.0, 550.0, 700.0] {
        let a = matched.vertical_optical_depth(nm).unwrap();
        let b = optical_depth(nm, 360.0, 1013.25, 45.0, 0.0).unwrap();
        assert!((a / b - 1.0).abs() < 1e-12);
    }
    // Density scales with pressure and inversely with temperature.
    let warm = MolecularAtmosphere {
        surface_temperature_k: 1.2 * 288.15,
        ..atm
    };
    assert!(
        (warm.number_density_cm3(0.0).unwrap() / atm.number_density_cm3(0.0).unwrap() - 1.0 / 1.2)
            .abs()
            < 1e-12
    );
}

#[test]
fn out_of_domain_is_a_typed_error() {
    assert!(matches!(
        cross_section_cm2(200.0, 360.0),
        Err(OpticsError::OutOfRange {
            name: "wavelength_nm",
            ..
        })
    ));
    assert!(matches!(
        cross_section_cm2(550.0, -1.0),
        Err(OpticsError::OutOfRange {
            name: "co2_ppm",
            ..
        })
    ));
    assert!(matches!(
        king_factor_air(f64::NAN, 360.0),
        Err(OpticsError::NonFinite { .. })
    ));
    assert!(matches!(
        phase_function(1.01, 0.03),
        Err(OpticsError::OutOfRange {
            name: "cos_theta",
            ..
        })
    ));
    assert!(matches!(
        phase_function(0.5, 0.9),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        optical_depth(550.0, 360.0, 1013.25, 91.0, 0.0),
        Err(OpticsError::OutOfRange {
            name: "latitude_deg",
            ..
        })
    ));
    let bad = MolecularAtmosphere {
        scale_height_km: 0.0,
        ..MolecularAtmosphere::default()
    };
    assert!(bad.scattering_coefficient_per_m(550.0, 1.0).is_err());
    assert!(
        MolecularAtmosphere::default()
            .scattering_coefficient_per_m(550.0, f64::INFINITY)
            .is_err()
    );
}
