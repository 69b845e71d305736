//! Interpolation error against the textbook bound for (bi)linear interpolation:
//! |f − L f| ≤ h²/8 · max|f''| per axis, summed over axes for bilinear.

use glory_format::{OutOfGrid, Precision, synthetic};

#[test]
fn bilinear_error_within_textbook_bound() {
    // f(λ, θ) = exp(λ/300) · (2 + sin(θ/12)) on a 41 × 601 grid (10 nm, 0.3°), stored as f64.
    let mut t = synthetic::table(41, 601, Precision::F64);
    let (nw, na) = (t.n_wavelengths(), t.n_angles());
    let f = |w: f64, a: f64| (w / 300.0).exp() * (2.0 + (a / 12.0).sin());
    for i in 0..nw {
        for j in 0..na {
            t.p11[i * na + j] = f(t.wavelengths_nm[i], t.angles_deg[j]);
        }
    }
    let hw = 10.0;
    let ha = 0.3;
    // max |∂²f/∂λ²| = exp(800/300)/300² · 3 ; max |∂²f/∂θ²| = exp(800/300) / 144.
    let fww = (800.0f64 / 300.0).exp() / 90000.0 * 3.0;
    let faa = (800.0f64 / 300.0).exp() / 144.0;
    let bound = hw * hw / 8.0 * fww + ha * ha / 8.0 * faa;
    let mut worst: f64 = 0.0;
    let mut s = 0.123456789f64;
    for _ in 0..20000 {
        // A cheap deterministic sequence of off-grid points.
        s = (s * 9301.0 + 0.49297).fract();
        let w = 400.0 + 400.0 * s;
        s = (s * 9301.0 + 0.49297).fract();
        let a = 180.0 * s;
        let e = (t.p11_at(w, a).unwrap() - f(w, a)).abs();
        worst = worst.max(e);
    }
    assert!(worst <= bound, "worst {worst:e} > bound {bound:e}");
    // The bound is not vacuous: the error reaches a fair fraction of it.
    assert!(worst > bound / 10.0, "worst {worst:e}, bound {bound:e}");
}

#[test]
fn linear_in_wavelength_within_bound() {
    let mut t = synthetic::table(41, 3, Precision::F64);
    let f = |w: f64| 600.0 + 50.0 * (w / 40.0).sin();
    t.cext_um2 = t.wavelengths_nm.iter().map(|&w| f(w)).collect();
    let bound = 10.0 * 10.0 / 8.0 * 50.0 / 1600.0;
    for k in 0..=4000 {
        let w = 400.0 + 0.1 * k as f64;
        let e = (t.cext_at(w).unwrap() - f(w)).abs();
        assert!(e <= bound * (1.0 + 1e-9), "at {w}: {e} > {bound}");
    }
}

#[test]
fn grid_points_are_exact_and_outside_is_an_error() {
    let t = synthetic::table(5, 7, Precision::F64);
    for (i, &w) in t.wavelengths_nm.iter().enumerate() {
        assert_eq!(t.g_at(w).unwrap(), t.g[i]);
        assert_eq!(t.cback_at(w).unwrap(), t.cback_um2_sr[i]);
        for (j, &a) in t.angles_deg.iter().enumerate() {
            assert_eq!(t.p11_at(w, a).unwrap(), t.p11_row(i)[j]);
            assert_eq!(t.dolp_at(w, a).unwrap(), t.dolp_row(i)[j]);
        }
    }
    assert_eq!(
        t.p11_at(399.0, 10.0),
        Err(OutOfGrid {
            axis: "wavelength_nm",
            value: 399.0,
            min: 400.0,
            max: 800.0
        })
    );
    assert!(matches!(
        t.p11_at(500.0, 180.5),
        Err(OutOfGrid {
            axis: "angle_deg",
            ..
        })
    ));
    assert!(t.cext_at(f64::NAN).is_err());
    assert!(t.csca_at(800.0).is_ok() && t.cabs_at(400.0).is_ok() && t.ssa_at(555.5).is_ok());
}
