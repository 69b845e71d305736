//! The approximate methods against the exact engine: their errors where they hold, their domains
//! and refusals, and no NaN anywhere (proptest).

use glory_optics::approx::{
    self, ApproxError, Fallback, PhaseMethod, VDH_DECLARED_ERROR, VDH_X_MAX, VDH_X_MIN, analytic,
    bessel,
};
use glory_optics::distribution::{Distribution, TruncatedDistribution};
use glory_optics::polydisperse::{IndexModel, TableRequest};
use num_complex::Complex64;
use proptest::prelude::*;

fn glory_angles() -> Vec<f64> {
    (0..=200).map(|k| 170.0 + 0.05 * k as f64).collect()
}

fn water() -> Complex64 {
    Complex64::new(1.3314, 1e-8)
}

fn err_of(method: PhaseMethod, x: f64, m: Complex64) -> f64 {
    let a = glory_angles();
    let exact = approx::sphere_p11(PhaseMethod::Exact, x, m, &a).unwrap();
    let p = approx::sphere_p11(method, x, m, &a).unwrap();
    approx::relative_l2(&p, &exact)
}

const VDH: PhaseMethod = PhaseMethod::VanDeHulst { panel_dx: 0.5 };
const HG: PhaseMethod = PhaseMethod::HenyeyGreenstein { panel_dx: 1.0 };

/// Inside its domain the van de Hulst form keeps its declared error over 170–180°, and it is exact
/// at 180° (A = S1(π) from Mie).
#[test]
fn van_de_hulst_holds_for_large_water_drops() {
    for x in [VDH_X_MIN, 50.0, 96.66, 150.0, 200.0, VDH_X_MAX] {
        for re in [1.30, 1.33, 1.36, 1.40, 1.45] {
            let e = err_of(VDH, x, Complex64::new(re, 1e-4));
            assert!(e < VDH_DECLARED_ERROR, "x = {x}, m = {re}: error {e}");
        }
        let exact = approx::sphere_p11(PhaseMethod::Exact, x, water(), &[180.0]).unwrap()[0];
        let v = approx::sphere_p11(VDH, x, water(), &[180.0]).unwrap()[0];
        assert!((v / exact - 1.0).abs() < 1e-9, "x = {x}: {v} vs {exact}");
    }
}

/// PHYSICS.md §2: "against exact Mie for x ≈ 97 it leaves ≈ 18 % residual" — a real residual, not
/// a reproduction of Mie (measured here: 0.13 over 170–180°); and the form degrades with x, which is
/// why the domain ends at VDH_X_MAX (0.55 at x = 300 for water).
#[test]
fn van_de_hulst_residual_is_real_and_grows_past_its_domain() {
    let e = err_of(VDH, 96.66, water());
    assert!((0.03..0.35).contains(&e), "{e}");
    let direct = |x: f64| {
        let a = glory_angles();
        let exact = approx::sphere_p11(PhaseMethod::Exact, x, water(), &a).unwrap();
        let mut f = approx::glory::GloryFitter::default();
        let (c, eff) = f.fit(x, water()).unwrap();
        let p: Vec<f64> = a
            .iter()
            .map(|&t| {
                let (i1, i2) = c.intensities(t);
                2.0 * (i1 + i2) / (x * x * eff.qsca)
            })
            .collect();
        approx::relative_l2(&p, &exact)
    };
    assert!(direct(300.0) > VDH_DECLARED_ERROR);
    assert!(direct(1000.0) > VDH_DECLARED_ERROR);
}

/// The van de Hulst form in the window it is fitted over, and beyond: its relative L2 error against
/// exact Mie over `lo`–`hi` degrees of θ (0.05° steps), for water.
fn vdh_window_error(x: f64, lo: f64, hi: f64) -> f64 {
    let n = ((hi - lo) / 0.05).round() as usize;
    let a: Vec<f64> = (0..=n).map(|k| lo + 0.05 * k as f64).collect();
    let exact = approx::sphere_p11(PhaseMethod::Exact, x, water(), &a).unwrap();
    let mut f = approx::glory::GloryFitter::default();
    let (c, eff) = f.fit(x, water()).unwrap();
    let p: Vec<f64> = a
        .iter()
        .map(|&t| {
            let (i1, i2) = c.intensities(t);
            2.0 * (i1 + i2) / (x * x * eff.qsca)
        })
        .collect();
    approx::relative_l2(&p, &exact)
}

/// The form is fitted for γ ≤ 10° and holds there; from 10° to 30° it fails (no background term),
/// so its domain ends at θ = 170° (`VDH_GAMMA_MAX_DEG`) and a table reaching further is refused.
#[test]
fn van_de_hulst_fails_beyond_ten_degrees_and_is_refused_there() {
    for x in [50.0, 100.0, 200.0] {
        let inside = vdh_window_error(x, 170.0, 180.0);
        let near = vdh_window_error(x, 160.0, 170.0);
        let far = vdh_window_error(x, 150.0, 160.0);
        eprintln!("x = {x}: 170–180° {inside:.3}, 160–170° {near:.3}, 150–160° {far:.3}");
        assert!(inside < VDH_DECLARED_ERROR, "x = {x}: {inside}");
        assert!(near > VDH_DECLARED_ERROR, "x = {x}: {near}");
        assert!(far > VDH_DECLARED_ERROR, "x = {x}: {far}");
    }
    assert_eq!(approx::VDH_GAMMA_MAX_DEG, 10.0);
    assert!(approx::sphere_p11(VDH, 100.0, water(), &[170.0, 180.0]).is_ok());
    assert!(matches!(
        approx::sphere_p11(VDH, 100.0, water(), &[165.0, 180.0]),
        Err(ApproxError::OutsideDomain { .. })
    ));
}

/// The rings where Laven's values put them (PHYSICS.md §3): r = 10 µm, λ = 650 nm, m = 1.3314,
/// unpolarised maxima near γ = 2.03°, 3.95°, 5.75°, 7.63°. The wrong argument u = m·γ of the paper's
/// eq. 8 gives J0 > 0.985 out to γ = 9°: no rings at all.
#[test]
fn van_de_hulst_rings_are_where_mie_puts_them() {
    let x = 2.0 * std::f64::consts::PI * 10.0 / 0.65;
    let gammas: Vec<f64> = (0..=900).map(|k| 0.01 * k as f64).collect();
    let angles: Vec<f64> = gammas.iter().rev().map(|g| 180.0 - g).collect();
    let p = approx::sphere_p11(VDH, x, water(), &angles).unwrap();
    let p: Vec<f64> = p.into_iter().rev().collect(); // by increasing γ
    let maxima: Vec<f64> = (1..p.len() - 1)
        .filter(|&i| p[i] > p[i - 1] && p[i] > p[i + 1])
        .map(|i| gammas[i])
        .collect();
    for want in [2.03, 3.95, 5.75, 7.63] {
        assert!(
            maxima.iter().any(|g| (g - want).abs() < 0.2),
            "no maximum near {want}° in {maxima:?}"
        );
    }
    for g in &gammas {
        let u_wrong = 1.3314 * g.to_radians();
        assert!(bessel::j0_j1(u_wrong).0 > 0.985);
    }
}

/// Below its smallest size parameter, at angles far from backscatter, or for an index it was not
/// fitted for, the van de Hulst form is refused with the reason.
#[test]
fn van_de_hulst_refuses_outside_its_domain() {
    for (x, m, t, quantity) in [
        (VDH_X_MIN * 0.9, water(), 180.0, "size parameter"),
        (VDH_X_MAX * 1.2, water(), 180.0, "size parameter"),
        (100.0, water(), 140.0, "scattering angle (deg)"),
        (100.0, Complex64::new(1.6, 0.0), 180.0, "Re m"),
        (100.0, Complex64::new(1.33, 0.1), 180.0, "Im m"),
    ] {
        match approx::sphere_p11(VDH, x, m, &[t]) {
            Err(ApproxError::OutsideDomain {
                quantity: q, why, ..
            }) => {
                assert_eq!(q, quantity);
                assert!(!why.is_empty());
            }
            other => panic!("x={x} m={m} θ={t}: {other:?}"),
        }
    }
}

/// Henyey–Greenstein never reproduces the glory: its P11 is monotonic towards 180°, and its error
/// over 170–180° is large at every size.
#[test]
fn henyey_greenstein_never_makes_a_glory() {
    for x in [10.0, 30.0, 100.0, 300.0, 1000.0] {
        let e = err_of(HG, x, water());
        assert!(e > 0.5, "x = {x}: error {e}");
        let p = approx::sphere_p11(HG, x, water(), &glory_angles()).unwrap();
        assert!(p.windows(2).all(|w| w[1] <= w[0] + 1e-15), "x = {x}");
    }
}

/// The Jendersie–d'Eon fit: refused outside 5–50 µm diameter (at 550 nm), smooth (no glory) inside.
#[test]
fn jendersie_deon_domain_and_no_glory() {
    let jd = PhaseMethod::JendersieDEon;
    let x_of = |d_um: f64| std::f64::consts::PI * d_um / 0.55;
    assert!(matches!(
        approx::sphere_p11(jd, x_of(4.0), water(), &[180.0]),
        Err(ApproxError::OutsideDomain { .. })
    ));
    assert!(matches!(
        approx::sphere_p11(jd, x_of(60.0), water(), &[180.0]),
        Err(ApproxError::OutsideDomain { .. })
    ));
    assert!(matches!(
        approx::sphere_p11(jd, x_of(20.0), Complex64::new(1.5, 0.0), &[180.0]),
        Err(ApproxError::OutsideDomain { .. })
    ));
    for d in [6.0, 20.0, 45.0] {
        let e = err_of(jd, x_of(d), water());
        assert!(e > 0.5, "d = {d}: {e}");
    }
    // The parameters of the fit at d = 20 µm are a strongly forward blend.
    let p = analytic::JendersieDEon::for_diameter(20.0).unwrap();
    assert!(
        p.g_hg > 0.99 && p.asymmetry() > 0.8 && p.asymmetry() < 0.9,
        "{p:?}"
    );
}

fn fog_request(wavelengths: Vec<f64>, angles: Vec<f64>) -> TableRequest {
    let d = Distribution::gamma_eff(10.0, 0.01).unwrap();
    TableRequest {
        distribution: TruncatedDistribution::with_default_range(d, 1e-3).unwrap(),
        wavelengths_nm: wavelengths,
        index: IndexModel::Water {
            temperature_c: 10.0,
        },
        medium_index: 1.0,
        angles_deg: angles,
        tolerance: 1e-2,
        max_panels: glory_optics::polydisperse::DEFAULT_MAX_PANELS,
        initial_panel_dx: glory_optics::polydisperse::INITIAL_PANEL_DX,
    }
}

fn table_error(t: &approx::ApproxTable, r: &approx::ApproxTable) -> f64 {
    let a: Vec<f64> = t
        .table
        .wavelengths
        .iter()
        .flat_map(|w| w.p11.clone())
        .collect();
    let b: Vec<f64> = r
        .table
        .wavelengths
        .iter()
        .flat_map(|w| w.p11.clone())
        .collect();
    approx::relative_l2(&a, &b)
}

/// Every method builds the fog droplets' table near backscatter; the errors against the exact table
/// are ordered as the stability maps say, the cross-sections of the Mie-based methods agree, and the
/// table says which method made it.
#[test]
fn every_method_builds_a_size_averaged_table() {
    let wl = vec![450.0, 550.0, 650.0];
    let angles: Vec<f64> = (0..=100).map(|k| 170.0 + 0.1 * k as f64).collect();
    let req = fog_request(wl, angles);
    let build = |m| approx::build(m, &req, Fallback::Refuse, &|_| {}).unwrap();
    let exact = build(PhaseMethod::Exact);
    let fine = {
        let mut r = req.clone();
        r.tolerance = 1e-3;
        approx::build(PhaseMethod::Exact, &r, Fallback::Refuse, &|_| {}).unwrap()
    };
    assert!(table_error(&exact, &fine) < 2e-2);
    let f32t = build(PhaseMethod::ExactF32);
    assert!(table_error(&f32t, &exact) < 1e-6);
    let coarse = build(PhaseMethod::ExactTolerance(1e-1));
    assert!(table_error(&coarse, &fine) < 0.1);
    let interp = build(PhaseMethod::ExactWavelengths(2));
    let e_interp = table_error(&interp, &fine);
    assert!(e_interp > 1e-3 && e_interp < 0.5, "{e_interp}");
    let vdh = build(VDH);
    assert_eq!(vdh.method, VDH);
    let e_vdh = table_error(&vdh, &fine);
    assert!(e_vdh < VDH_DECLARED_ERROR, "{e_vdh}");
    let hg = build(HG);
    let e_hg = table_error(&hg, &fine);
    assert!(e_hg > 0.5 && e_hg > 2.0 * e_vdh, "{e_hg} vs {e_vdh}");
    let jd = build(PhaseMethod::JendersieDEon);
    assert!(table_error(&jd, &fine) > 0.5);
    for (t, tol) in [(&vdh, 1e-2), (&hg, 1e-2), (&jd, 0.1)] {
        for (a, b) in t.table.wavelengths.iter().zip(&fine.table.wavelengths) {
            assert!(
                (a.cext_um2 / b.cext_um2 - 1.0).abs() < tol,
                "{}",
                t.method.name()
            );
            assert!((a.g - b.g).abs() < 3.0 * tol, "{}", t.method.name());
        }
    }
}

/// Outside a method's domain: refused with the reason, or built exactly with the reason kept.
#[test]
fn refusal_or_fallback_says_which_method() {
    let angles: Vec<f64> = (0..=20).map(|k| 90.0 + 4.5 * k as f64).collect();
    let req = fog_request(vec![550.0], angles);
    match approx::build(VDH, &req, Fallback::Refuse, &|_| {}) {
        Err(ApproxError::OutsideDomain { quantity, .. }) => {
            assert_eq!(quantity, "scattering angle (deg)")
        }
        other => panic!("{other:?}"),
    }
    let t = approx::build(VDH, &req, Fallback::Exact, &|_| {}).unwrap();
    assert_eq!(t.method, PhaseMethod::Exact);
    assert_eq!(t.requested, VDH);
    assert!(
        t.fallback_reason
            .as_deref()
            .unwrap()
            .contains("scattering angle")
    );
    for bad in [
        PhaseMethod::ExactTolerance(0.5),
        PhaseMethod::ExactWavelengths(1),
        PhaseMethod::VanDeHulst { panel_dx: 0.0 },
        PhaseMethod::HenyeyGreenstein { panel_dx: f64::NAN },
    ] {
        assert!(matches!(
            approx::build(bad, &req, Fallback::Exact, &|_| {}),
            Err(ApproxError::BadSetting { .. })
        ));
    }
}

fn any_method() -> impl Strategy<Value = PhaseMethod> {
    prop_oneof![
        Just(PhaseMethod::Exact),
        Just(PhaseMethod::ExactF32),
        Just(VDH),
        Just(HG),
        Just(PhaseMethod::JendersieDEon),
    ]
}

proptest! {
    #![proptest_config(crate::proptest_config(64))]

    /// Any sphere, any method: an error or finite, non-negative numbers; never NaN.
    #[test]
    fn no_nan_for_any_sphere(
        method in any_method(),
        lx in -1.0f64..3.7,
        re in 1.0f64..2.5,
        lim in -9.0f64..0.0,
        t0 in 150.0f64..180.0,
    ) {
        let x = 10f64.powf(lx);
        let m = Complex64::new(re, 10f64.powf(lim));
        let angles = [t0, (t0 + 180.0) / 2.0, 180.0];
        if let Ok(p) = approx::sphere_p11(method, x, m, &angles) {
            prop_assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0), "{p:?}");
        }
    }
}
