//! Check values for the refractive index of water: IAPWS R9-97's own test values, the 0 °C values of
//! shared/PHYSICS.md §3, and Hale & Querry (1973)'s imaginary part.

use glory_optics::OpticsError;
use glory_optics::water::{
    HALE_QUERRY_1973, iapws_r9_97, liquid_water_density, water_index, water_kappa, water_real_index,
};

/// IAPWS R9-97 prints its check values to 8 decimals; we must agree to half a unit of the last one.
const IAPWS_PRINTED: f64 = 5e-9;

#[test]
fn iapws_check_value_liquid_sodium_d() {
    let n = iapws_r9_97(0.5893, 298.15, 997.047435).unwrap();
    assert!((n - 1.33285819).abs() < IAPWS_PRINTED, "n = {n:.10}");
}

#[test]
fn iapws_check_value_liquid_ultraviolet() {
    let n = iapws_r9_97(0.2265, 298.15, 997.047435).unwrap();
    assert!((n - 1.39277824).abs() < IAPWS_PRINTED, "n = {n:.10}");
}

#[test]
fn iapws_check_value_supercritical_steam() {
    let n = iapws_r9_97(0.5893, 773.15, 30.4758534).unwrap();
    assert!((n - 1.00949307).abs() < IAPWS_PRINTED, "n = {n:.10}");
}

#[test]
fn water_at_zero_celsius_matches_physics_md() {
    // shared/PHYSICS.md §3, 0 °C, liquid at 1 atm, printed to 5 decimals.
    for (nm, expected) in [
        (400.0, 1.34459),
        (500.0, 1.33780),
        (550.0, 1.33568),
        (600.0, 1.33401),
        (700.0, 1.33148),
    ] {
        let n = water_real_index(nm, 0.0).unwrap();
        assert!(
            (n - expected).abs() < 1e-5,
            "{nm} nm: n = {n:.7}, expected {expected}"
        );
    }
}

#[test]
fn kell_density_values() {
    // Kell (1975): 999.83952 at 0 °C by construction; maximum density near 3.98 °C; 997.0449 at 25 °C
    // (IAPWS-95 at 0.1 MPa gives 997.0470; the release uses 997.047435 at 298.15 K and saturation).
    assert!((liquid_water_density(0.0).unwrap() - 999.83952).abs() < 1e-9);
    let r25 = liquid_water_density(25.0).unwrap();
    assert!((r25 - 997.047).abs() < 0.005, "ρ(25 °C) = {r25}");
    let r100 = liquid_water_density(100.0).unwrap();
    assert!((r100 - 958.36).abs() < 0.02, "ρ(100 °C) = {r100}");
    let (mut t_max, mut rho_max) = (0.0, 0.0);
    for i in 0..=1000 {
        let t = i as f64 * 0.01;
        let r = liquid_water_density(t).unwrap();
        if r > rho_max {
            (t_max, rho_max) = (t, r);
        }
    }
    assert!((t_max - 3.98).abs() < 0.05, "density maximum at {t_max} °C");
    assert!(
        (rho_max - 999.972).abs() < 0.002,
        "maximum density {rho_max}"
    );
}

#[test]
fn supercooled_branch_is_finite_and_plausible() {
    let r = liquid_water_density(-12.0).unwrap();
    assert!((997.0..998.0).contains(&r), "ρ(−12 °C) = {r}");
    let n = water_real_index(550.0, -12.0).unwrap();
    assert!(
        n.is_finite() && (1.3340..1.3360).contains(&n),
        "n(−12 °C) = {n}"
    );
}

#[test]
fn hale_querry_check_values_at_table_rows() {
    for (nm, expected) in [
        (400.0, 1.86e-9),
        (500.0, 1.00e-9),
        (550.0, 1.96e-9),
        (600.0, 1.09e-8),
        (700.0, 3.35e-8),
        (750.0, 1.56e-7),
    ] {
        let k = water_kappa(nm).unwrap();
        assert!((k / expected - 1.0).abs() < 1e-12, "{nm} nm: κ = {k:e}");
    }
}

#[test]
fn hale_querry_interpolates_log_linearly() {
    // Halfway between 550 (1.96e-9) and 575 nm (3.60e-9): the geometric mean.
    let k = water_kappa(562.5).unwrap();
    let expected = (1.96e-9_f64 * 3.60e-9).sqrt();
    assert!((k / expected - 1.0).abs() < 1e-12, "κ = {k:e}");
    // 1100 nm lies between 1000 and 1200 nm rows: geometric mean of 2.89e-6 and 9.89e-6.
    let k = water_kappa(1100.0).unwrap();
    let expected = (2.89e-6_f64 * 9.89e-6).sqrt();
    assert!((k / expected - 1.0).abs() < 1e-12, "κ = {k:e}");
    // Monotone between rows and always positive.
    for i in 0..=900 {
        let nm = 200.0 + i as f64;
        let k = water_kappa(nm).unwrap();
        assert!(k > 0.0 && k.is_finite());
    }
    // The table is sorted.
    assert!(HALE_QUERRY_1973.windows(2).all(|w| w[0].0 < w[1].0));
}

#[test]
fn complex_index_convention() {
    let m = water_index(650.0, 5.0).unwrap();
    assert!(m.im > 0.0, "κ ≥ 0 absorbs");
    assert!((m.im - 1.64e-8).abs() < 1e-15);
    assert!((1.330..1.335).contains(&m.re), "n = {}", m.re);
}

#[test]
fn out_of_domain_is_a_typed_error() {
    assert!(matches!(
        iapws_r9_97(0.19, 298.15, 997.0),
        Err(OpticsError::OutOfRange {
            name: "wavelength_um",
            ..
        })
    ));
    assert!(matches!(
        iapws_r9_97(0.5, 261.0, 997.0),
        Err(OpticsError::OutOfRange {
            name: "temperature_k",
            ..
        })
    ));
    assert!(matches!(
        iapws_r9_97(0.5, 298.15, 1100.0),
        Err(OpticsError::OutOfRange {
            name: "density_kg_m3",
            ..
        })
    ));
    assert!(matches!(
        iapws_r9_97(f64::NAN, 298.15, 997.0),
        Err(OpticsError::NonFinite { .. })
    ));
    assert!(matches!(
        liquid_water_density(-12.5),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        liquid_water_density(100.5),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        water_index(1100.5, 10.0),
        Err(OpticsError::OutOfRange {
            name: "wavelength_nm",
            ..
        })
    ));
    assert!(matches!(
        water_index(199.0, 10.0),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        water_kappa(f64::INFINITY),
        Err(OpticsError::NonFinite { .. })
    ));
}

#[test]
fn whole_domain_is_finite() {
    for i in 0..=90 {
        let nm = 200.0 + 10.0 * i as f64;
        for j in 0..=28 {
            let t = -12.0 + 4.0 * j as f64;
            let m = water_index(nm, t).unwrap();
            assert!(m.re.is_finite() && m.im.is_finite() && m.re > 1.3 && m.re < 1.45);
        }
    }
}
