//! Legendre moments of tabulated phase functions against closed forms (Henyey–Greenstein: χ_l = g^l)
//! and against a direct Gauss–Legendre integral of the exact Mie phase function; δ-M by its
//! definition (Wiscombe 1977).

use glory_optics::approx::{self, PhaseMethod, analytic};
use glory_optics::legendre;
use glory_optics::quadrature::GaussLegendre;
use num_complex::Complex64;

/// 0° to 180° in steps of `step` degrees.
fn grid(step: f64) -> Vec<f64> {
    let n = (180.0 / step).round() as usize;
    (0..=n).map(|k| 180.0 * k as f64 / n as f64).collect()
}

/// Henyey–Greenstein's moments are g^l (Henyey & Greenstein 1941); a 0.25° table of it gives
/// them to 1e-7 through l = 64 for g up to 0.9.
#[test]
fn henyey_greenstein_moments_are_powers_of_g() {
    let a = grid(0.25);
    for g in [0.0, 0.3, 0.7, 0.85, 0.9] {
        let p: Vec<f64> = a
            .iter()
            .map(|t| analytic::henyey_greenstein(g, t.to_radians().cos()))
            .collect();
        let chi = legendre::moments(&a, &p, 65).unwrap();
        let mut worst = 0.0f64;
        for (l, c) in chi.iter().enumerate() {
            worst = worst.max((c - g.powi(l as i32)).abs());
        }
        assert!(worst < 1e-7, "g = {g}: worst |χ_l − g^l| = {worst:.2e}");
        let norm = legendre::normalisation(&a, &p).unwrap();
        assert!((norm - 1.0).abs() < 1e-7, "g = {g}: ½∫P dμ = {norm}");
    }
}

/// δ-M of Henyey–Greenstein: f = g^N and χ'_l = (g^l − g^N)/(1 − g^N) (Wiscombe 1977, eq. 8).
#[test]
fn delta_m_of_henyey_greenstein() {
    let g: f64 = 0.85;
    let chi: Vec<f64> = (0..=16).map(|l| g.powi(l)).collect();
    let d = legendre::delta_m(&chi, 16).unwrap();
    let f = g.powi(16);
    assert!((d.f - f).abs() < 1e-15);
    assert_eq!(d.moments.len(), 16);
    assert!((d.moments[0] - 1.0).abs() < 1e-15);
    for (l, c) in d.moments.iter().enumerate() {
        assert!((c - (g.powi(l as i32) - f) / (1.0 - f)).abs() < 1e-14);
    }
    let (tau, ssa) = d.scale(2.0, 0.99);
    assert!((tau - (1.0 - 0.99 * f) * 2.0).abs() < 1e-14);
    assert!((ssa - (1.0 - f) * 0.99 / (1.0 - 0.99 * f)).abs() < 1e-14);
}

/// The exact Mie phase function of a water sphere (x = 30, its forward peak about 2° wide, its
/// rainbow and glory ripples a few degrees apart, tabulated every 0.1°; x = 150 every 0.05°): its
/// moments through l = 2x + 20 agree with a direct integral in θ of the same function (32-node
/// Gauss–Legendre on every degree) to 1e-6 and 1e-5 (measured: 1.5e-7 and 2.3e-6; what is left is
/// the ln P11 interpolant's error between the table's angles).
#[test]
fn mie_table_moments_match_a_direct_integral() {
    for (x, step, bound) in [(30.0, 0.1, 1e-6), (150.0, 0.05, 1e-5)] {
        mie_case(x, step, bound);
    }
}

fn mie_case(x: f64, step: f64, bound: f64) {
    let m = Complex64::new(1.3330, 1e-8);
    let n = (2.0 * x) as usize + 20;
    let a = grid(step);
    let p = approx::sphere_p11(PhaseMethod::Exact, x, m, &a).unwrap();
    let chi = legendre::moments(&a, &p, n).unwrap();

    // The reference: ½ ∫₀^π P(θ) P_l(cos θ) sin θ dθ of the exact function (no table), by
    // 32-node Gauss–Legendre on each 1° panel of θ.
    let rule = GaussLegendre::new(32).unwrap();
    let edges: Vec<f64> = (0..=180).map(|k| (k as f64).to_radians()).collect();
    let nodes = rule.panels(&edges).unwrap();
    let angles: Vec<f64> = nodes.iter().map(|(t, _)| t.to_degrees()).collect();
    let pd = approx::sphere_p11(PhaseMethod::Exact, x, m, &angles).unwrap();
    let mut direct = vec![0.0; n];
    let mut pl = vec![0.0; n];
    for ((t, w), pv) in nodes.iter().zip(&pd) {
        let mu = t.cos();
        pl[0] = 1.0;
        pl[1] = mu;
        for l in 1..n - 1 {
            let lf = l as f64;
            pl[l + 1] = ((2.0 * lf + 1.0) * mu * pl[l] - lf * pl[l - 1]) / (lf + 1.0);
        }
        for l in 0..n {
            direct[l] += 0.5 * w * t.sin() * pv * pl[l];
        }
    }
    let c0 = direct[0];
    assert!((c0 - 1.0).abs() < 1e-10, "direct ½∫P dμ = {c0}");
    let worst = chi
        .iter()
        .zip(&direct)
        .map(|(c, d)| (c - d / c0).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "Mie x = {x}: worst |χ_l(table) − χ_l(direct)| through l = {} is {worst:.2e}",
        n - 1
    );
    assert!(worst < bound, "worst moment error {worst:.2e}");
    // χ₁ is g.
    let g_direct = direct[1] / c0;
    assert!((chi[1] - g_direct).abs() < 2e-6);
}
