//! Checks of the solar spectrum: the embedded ASTM G173 ETR against the CSV's own digits, its
//! integrals, Planck's law against Wien's displacement law and Stefan–Boltzmann, the matched
//! blackbody, and the sun's angular size.

use glory_optics::OpticsError;
use glory_optics::solar::{
    BlackbodySun, SUN_ANGULAR_DIAMETER_DEG, SUN_ANGULAR_DIAMETER_MAX_DEG,
    SUN_ANGULAR_DIAMETER_MIN_DEG, SolarSpectrum, astm_g173_etr, etr_table, etr_visible_irradiance,
    planck_spectral_radiance, umbra_length_per_width,
};

#[test]
fn etr_matches_csv_at_tabulated_points() {
    // Values read off shared/data/astm_g173.csv (ETR column), by hand.
    for (nm, expected) in [
        (280.0, 0.082),
        (280.5, 0.099),
        (395.5, 1.3245),
        (400.0, 1.6885),
        (500.0, 1.916),
        (550.0, 1.863),
        (700.0, 1.422),
        (1000.0, 0.74255),
        (1099.0, 0.58216),
        (1100.0, 0.6),
    ] {
        assert_eq!(astm_g173_etr(nm).unwrap(), expected, "{nm} nm");
    }
}

#[test]
fn etr_table_shape_and_exactness() {
    let t = etr_table();
    assert_eq!(t.len(), 941);
    assert_eq!(t[0], (280.0, 0.082));
    assert_eq!(t[t.len() - 1], (1100.0, 0.6));
    assert!(t.windows(2).all(|w| w[0].0 < w[1].0));
    // 0.5 nm steps to 400 nm, 1 nm after.
    assert!(
        t.windows(2)
            .all(|w| (w[1].0 - w[0].0) == if w[1].0 <= 400.0 { 0.5 } else { 1.0 })
    );
    for &(l, e) in t {
        assert_eq!(astm_g173_etr(l).unwrap(), e);
        assert!(e > 0.0);
    }
}

#[test]
fn etr_interpolates_linearly() {
    let e = astm_g173_etr(400.5).unwrap();
    assert!((e - (1.6885 + 1.752) / 2.0).abs() < 1e-15);
    let e = astm_g173_etr(550.25).unwrap();
    let next = astm_g173_etr(551.0).unwrap();
    assert!((e - (1.863 + 0.25 * (next - 1.863))).abs() < 1e-15);
}

#[test]
fn etr_integrals() {
    // Trapezoid over the tabulated points, computed independently from shared/data/astm_g173.csv:
    // 1010.128745 W m⁻² over 280–1100 nm and 655.876975 over 380–780 nm.
    let t = etr_table();
    let total: f64 = t
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) * 0.5 * (w[0].1 + w[1].1))
        .sum();
    assert!((total - 1010.128745).abs() < 1e-6, "{total}");
    assert!((etr_visible_irradiance() - 655.876975).abs() < 1e-6);
    // Sensible: the embedded 280–1100 nm part is 74.9 % of the 1347.93 W m⁻² in the full table,
    // and the full table is within 1.5 % of the solar constant (1361 W m⁻²).
    assert!((total / 1347.93 - 0.7494).abs() < 1e-3);
}

/// Golden-section search for the maximum of `f` on `[a, b]`.
fn argmax(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    while b - a > 1e-9 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f(c) > f(d) { b = d } else { a = c }
    }
    0.5 * (a + b)
}

#[test]
fn planck_peak_follows_wien() {
    const WIEN_B_M_K: f64 = 2.897_771_955e-3;
    for t in [3000.0, 5700.0, 5772.0, 6500.0] {
        let peak = argmax(|l| planck_spectral_radiance(l, t).unwrap(), 200.0, 2000.0);
        let wien = WIEN_B_M_K / t * 1e9;
        assert!(
            (peak - wien).abs() < 1e-5 * wien,
            "{t} K: peak {peak} nm, Wien {wien} nm"
        );
    }
    let peak = argmax(
        |l| planck_spectral_radiance(l, 5700.0).unwrap(),
        200.0,
        2000.0,
    );
    assert!((peak - 508.381).abs() < 0.001, "{peak}");
}

#[test]
fn planck_integrates_to_stefan_boltzmann() {
    const SIGMA: f64 = 5.670_374_419e-8;
    let t = 5772.0;
    // Log-spaced trapezoid from 20 nm to 1e6 nm: the tails beyond hold < 1e-8 of the total.
    let n = 200_000;
    let (a, b) = (20f64.ln(), 1e6f64.ln());
    let mut sum = 0.0;
    let mut prev = (20.0, planck_spectral_radiance(20.0, t).unwrap());
    for i in 1..=n {
        let l = (a + (b - a) * i as f64 / n as f64).exp();
        let v = planck_spectral_radiance(l, t).unwrap();
        sum += (l - prev.0) * 0.5 * (v + prev.1);
        prev = (l, v);
    }
    let exitance = std::f64::consts::PI * sum;
    assert!(
        (exitance / (SIGMA * t.powi(4)) - 1.0).abs() < 1e-6,
        "{exitance}"
    );
}

#[test]
fn planck_extremes_are_finite() {
    assert_eq!(planck_spectral_radiance(1.0, 1.0).unwrap(), 0.0);
    let v = planck_spectral_radiance(1e7, 1e6).unwrap();
    assert!(v.is_finite() && v > 0.0);
}

#[test]
fn blackbody_sun_matches_etr_in_the_visible() {
    let sun = BlackbodySun::new(5700.0).unwrap();
    // Integrate the matched blackbody on the same 380–780 nm grid the ETR uses.
    let grid: Vec<f64> = etr_table()
        .iter()
        .map(|&(l, _)| l)
        .filter(|l| (380.0..=780.0).contains(l))
        .collect();
    let integral: f64 = grid
        .windows(2)
        .map(|w| {
            (w[1] - w[0]) * 0.5 * (sun.irradiance(w[0]).unwrap() + sun.irradiance(w[1]).unwrap())
        })
        .sum();
    assert!((integral / etr_visible_irradiance() - 1.0).abs() < 1e-12);
    // The effective solid angle is of the order of the sun's, π (0.2665°)² = 6.8e-5 sr.
    let omega_sun = std::f64::consts::PI * (SUN_ANGULAR_DIAMETER_DEG.to_radians() / 2.0).powi(2);
    assert!((omega_sun - 6.80e-5).abs() < 0.01e-5);
    assert!(
        (sun.scale_sr() / omega_sun - 1.0).abs() < 0.15,
        "{}",
        sun.scale_sr()
    );
    // Same brightness, different colour: the blackbody is within ~15 % of the ETR at 550 nm.
    let ratio = sun.irradiance(550.0).unwrap() / astm_g173_etr(550.0).unwrap();
    assert!((ratio - 1.0).abs() < 0.15, "{ratio}");
}

#[test]
fn solar_spectrum_enum() {
    let etr = SolarSpectrum::default();
    assert_eq!(etr, SolarSpectrum::AstmG173Etr);
    assert_eq!(etr.irradiance(550.0).unwrap(), 1.863);
    let bb = SolarSpectrum::paper_blackbody();
    let s = bb.sample(&[450.0, 550.0, 650.0]).unwrap();
    let sun = BlackbodySun::new(5700.0).unwrap();
    assert_eq!(s[1], sun.irradiance(550.0).unwrap());
    let json = serde_json::to_string(&bb).unwrap();
    assert_eq!(json, r#"{"kind":"blackbody","temperature_k":5700.0}"#);
    let back: SolarSpectrum = serde_json::from_str(&json).unwrap();
    assert_eq!(back, bb);
}

#[test]
fn sun_angular_size() {
    // Semidiameter 959.63″ at 1 au.
    assert!((2.0 * 959.63 / 3600.0 - SUN_ANGULAR_DIAMETER_DEG).abs() < 5e-4);
    // Aphelion 1.01671 au, perihelion 0.98329 au.
    assert!((SUN_ANGULAR_DIAMETER_DEG / 1.01671 - SUN_ANGULAR_DIAMETER_MIN_DEG).abs() < 1e-3);
    assert!((SUN_ANGULAR_DIAMETER_DEG / 0.98329 - SUN_ANGULAR_DIAMETER_MAX_DEG).abs() < 1e-3);
    let u = umbra_length_per_width();
    assert!((u - 107.5).abs() < 0.1, "{u}");
}

#[test]
fn out_of_domain_is_a_typed_error() {
    assert!(matches!(
        astm_g173_etr(279.9),
        Err(OpticsError::OutOfRange {
            name: "wavelength_nm",
            ..
        })
    ));
    assert!(matches!(
        astm_g173_etr(1100.1),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        astm_g173_etr(f64::NAN),
        Err(OpticsError::NonFinite { .. })
    ));
    assert!(matches!(
        planck_spectral_radiance(500.0, 0.0),
        Err(OpticsError::OutOfRange {
            name: "temperature_k",
            ..
        })
    ));
    assert!(BlackbodySun::new(f64::INFINITY).is_err());
    assert!(
        BlackbodySun::new(5700.0)
            .unwrap()
            .irradiance(1200.0)
            .is_err()
    );
    assert!(
        SolarSpectrum::Blackbody {
            temperature_k: -1.0
        }
        .sample(&[500.0])
        .is_err()
    );
    assert!(SolarSpectrum::AstmG173Etr.sample(&[500.0, 2000.0]).is_err());
}
