//! Size distributions, their special functions and the quadrature under them, against closed forms and
//! published coefficients (Hansen & Travis 1974; Deirmendjian 1969; Abramowitz & Stegun 1964).

use glory_optics::OpticsError;
use glory_optics::distribution::special::{gamma_pq, ln_gamma, normal_cdf_pair};
use glory_optics::distribution::{
    Distribution, LogNormalMode, TruncatedDistribution, gamma_eff_from_shape, gamma_shape_from_eff,
    log_normal_eff_from_median, log_normal_median_from_eff,
};
use glory_optics::quadrature::{self, GaussLegendre, Tolerance};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[track_caller]
fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        rel(got, want) <= tol,
        "{what}: got {got:e}, want {want:e}, relative error {:e} > {tol:e}",
        rel(got, want)
    );
}

fn factorial(n: u32) -> f64 {
    (1..=n).map(f64::from).product()
}

/// `Q(n, x) = e^(−x) Σ_{k<n} xᵏ/k!` for integer `n` (A&S 6.5.13).
fn q_integer(n: u32, x: f64) -> f64 {
    (-x).exp() * (0..n).map(|k| x.powi(k as i32) / factorial(k)).sum::<f64>()
}

/// `P(n, x) = e^(−x) Σ_{k≥n} xᵏ/k!` for integer `n`, summed directly (accurate in the lower tail).
fn p_integer(n: u32, x: f64) -> f64 {
    (-x).exp()
        * (n..n + 400)
            .map(|k| (k as f64 * x.ln() - ln_gamma(k as f64 + 1.0)).exp())
            .sum::<f64>()
}

// ---------------------------------------------------------------------------------------------
// Special functions

#[test]
fn ln_gamma_matches_closed_forms() {
    // Shifted up to z ≥ 10 and back: ≈ 3e-15 absolute near the zeros at 1 and 2.
    assert!(ln_gamma(1.0).abs() < 5e-15);
    assert!(ln_gamma(2.0).abs() < 5e-15);
    assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 5e-15);
    assert!((ln_gamma(1.5) - (0.5 * std::f64::consts::PI.sqrt()).ln()).abs() < 5e-15);
    for n in 3..=30u32 {
        assert_rel(ln_gamma(n as f64), factorial(n - 1).ln(), 1e-14, "ln Γ(n)");
    }
    // ln Γ(x) = −ln x − γ x + (π²/12) x² − ζ(3)/3 x³ + … (from A&S 6.1.33) at x = 1e-3.
    let x: f64 = 1e-3;
    let euler = 0.577_215_664_901_532_9;
    let zeta3 = 1.202_056_903_159_594_3;
    let zeta4 = std::f64::consts::PI.powi(4) / 90.0;
    let series = -x.ln() - euler * x + std::f64::consts::PI.powi(2) / 12.0 * x * x
        - zeta3 / 3.0 * x.powi(3)
        + zeta4 / 4.0 * x.powi(4);
    assert!((ln_gamma(x) - series).abs() < 1e-14);
    // Stirling region: ln Γ(1001) = ln 1000!, summed exactly.
    let ln_fact: f64 = (1..=1000).map(|k| (k as f64).ln()).sum();
    assert_rel(ln_gamma(1001.0), ln_fact, 1e-14, "ln Γ(1001)");
}

#[test]
fn incomplete_gamma_matches_closed_forms() {
    for &(n, x) in &[
        (1u32, 0.1),
        (1, 5.0),
        (3, 0.5),
        (3, 2.0),
        (3, 10.0),
        (20, 5.0),
        (20, 19.0),
        (20, 21.5),
        (20, 40.0),
        (20, 80.0),
    ] {
        let (p, q) = gamma_pq(n as f64, x).unwrap();
        let q_ref = q_integer(n, x);
        assert_rel(q, q_ref, 1e-13, &format!("Q({n}, {x})"));
        assert!((p + q - 1.0).abs() < 1e-15);
        // Lower tail directly: P(n, x) = e^(−x) Σ_{k≥n} xᵏ/k!.
        if x < n as f64 {
            let p_ref: f64 = (-x).exp()
                * (n..n + 200)
                    .map(|k| (k as f64 * x.ln() - ln_gamma(k as f64 + 1.0)).exp())
                    .sum::<f64>();
            assert_rel(p, p_ref, 1e-12, &format!("P({n}, {x})"));
        }
    }
    // erfc through Q(½, x²): erfc(1) and erfc(5) (A&S Table 7.1 / standard values).
    let (_, q) = gamma_pq(0.5, 1.0).unwrap();
    assert_rel(q, 0.157_299_207_050_285_13, 1e-14, "erfc(1)");
    let (_, q) = gamma_pq(0.5, 25.0).unwrap();
    assert_rel(q, 1.537_459_794_428_034_8e-12, 1e-12, "erfc(5)");
    // Far tail, no underflow to a wrong value: Q(1, 600) = e^-600.
    let (_, q) = gamma_pq(1.0, 600.0).unwrap();
    assert_rel(q, (-600.0f64).exp(), 1e-12, "Q(1, 600)");
    assert!(gamma_pq(0.0, 1.0).is_err());
    assert!(gamma_pq(1.0, f64::NAN).is_err());
}

#[test]
fn normal_cdf_tails() {
    let (lo, hi) = normal_cdf_pair(0.0).unwrap();
    assert_eq!((lo, hi), (0.5, 0.5));
    // Φ(−1) = ½ erfc(1/√2) = 0.158655253931457.
    let (lo, hi) = normal_cdf_pair(-1.0).unwrap();
    assert_rel(lo, 0.158_655_253_931_457_05, 1e-14, "Φ(−1)");
    assert_rel(hi, 1.0 - 0.158_655_253_931_457_05, 1e-14, "1 − Φ(−1)");
    // 1 − Φ(10) = 7.619853024160527e-24.
    let (_, hi) = normal_cdf_pair(10.0).unwrap();
    assert_rel(hi, 7.619_853_024_160_527e-24, 1e-12, "1 − Φ(10)");
}

// ---------------------------------------------------------------------------------------------
// Quadrature

#[test]
fn gauss_legendre_five_points_match_tables() {
    // A&S Table 25.4, n = 5.
    let r = GaussLegendre::new(5).unwrap();
    let x = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683,
        0.0,
        0.538_469_310_105_683,
        0.906_179_845_938_664,
    ];
    let w = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    for i in 0..5 {
        assert!((r.nodes()[i] - x[i]).abs() < 1e-15, "node {i}");
        assert!((r.weights()[i] - w[i]).abs() < 1e-15, "weight {i}");
    }
}

#[test]
fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
    for n in [1usize, 2, 3, 7, 10, 20, 33, 64, 100, 257, 1024] {
        let r = GaussLegendre::new(n).unwrap();
        assert!(
            (r.weights().iter().sum::<f64>() - 2.0).abs() < 1e-13,
            "n={n}"
        );
        for k in [0usize, 1, 2.min(2 * n - 1), 2 * n - 2, 2 * n - 1] {
            // ∫₀¹ x^k dx = 1/(k+1) on [0, 1].
            let got = r.integrate(0.0, 1.0, |x| x.powi(k as i32));
            assert_rel(got, 1.0 / (k as f64 + 1.0), 1e-13, &format!("n={n}, k={k}"));
        }
    }
    assert!(GaussLegendre::new(0).is_err());
    assert!(GaussLegendre::new(100_000).is_err());
}

#[test]
fn adaptive_quadrature_converges_and_reports_errors() {
    let tol = Tolerance::default();
    let e = quadrature::adaptive(|x: f64| x.sin(), &[0.0, std::f64::consts::PI], tol).unwrap();
    assert!((e.value - 2.0).abs() < 1e-13);
    // Endpoint singularity of the derivative.
    let e = quadrature::adaptive(|x: f64| x.sqrt(), &[0.0, 1.0], tol).unwrap();
    assert!((e.value - 2.0 / 3.0).abs() < 1e-11, "{e:?}");
    // Narrow peak, found through a breakpoint.
    let s = 1e-4;
    let g = |x: f64| (-(x - 0.3) * (x - 0.3) / (2.0 * s * s)).exp();
    let e = quadrature::adaptive(g, &[0.0, 0.3 - 1e-3, 0.3 + 1e-3, 1.0], tol).unwrap();
    assert_rel(
        e.value,
        s * (2.0 * std::f64::consts::PI).sqrt(),
        1e-12,
        "peak",
    );
    // Panels: a discrete measure.
    let r = GaussLegendre::new(8).unwrap();
    let m = r.panels(&[0.0, 0.5, 2.0]).unwrap();
    let sum: f64 = m.iter().map(|(x, w)| w * x.exp()).sum();
    assert_rel(sum, 2f64.exp() - 1.0, 1e-14, "panels");
    // Errors.
    assert!(matches!(
        quadrature::adaptive(|_| f64::NAN, &[0.0, 1.0], tol),
        Err(OpticsError::NonFinite { .. })
    ));
    assert!(quadrature::adaptive(|x| x, &[1.0, 0.0], tol).is_err());
    assert!(quadrature::adaptive(|x| x, &[0.0], tol).is_err());
    let starved = Tolerance {
        max_panels: 3,
        ..tol
    };
    assert!(matches!(
        quadrature::adaptive(|x: f64| x.sqrt(), &[0.0, 1.0], starved),
        Err(OpticsError::NotConverged { .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Shapes

/// Hansen & Travis (1974) eq. 2.56 with its normalisation constant
/// `C = (a b)^((2b−1)/b) / Γ((1−2b)/b)`, written out independently of the library.
fn hansen_travis(r: f64, a: f64, b: f64, gamma_of_shape: f64) -> f64 {
    (a * b).powf((2.0 * b - 1.0) / b) / gamma_of_shape
        * r.powf((1.0 - 3.0 * b) / b)
        * (-r / (a * b)).exp()
}

/// The seed paper's eq. 11, corrected (PHYSICS.md §2): `N/(Γ(α) r_c) (r/r_c)^(α−1) exp(−r/r_c)`.
fn paper_gamma(r: f64, r_c: f64, alpha: f64, gamma_of_alpha: f64) -> f64 {
    1.0 / (gamma_of_alpha * r_c) * (r / r_c).powf(alpha - 1.0) * (-r / r_c).exp()
}

#[test]
fn gamma_forms_agree_with_hansen_travis_and_the_corrected_paper_form() {
    // (r_eff, v_eff, Γ((1−2b)/b)) with integer shapes so Γ is a factorial.
    for &(a, b, shape) in &[
        (10.0, 0.1, 8u32),
        (5.0, 0.2, 3),
        (12.0, 1.0 / 12.0, 10),
        (4.0, 0.02, 48),
    ] {
        let g = factorial(shape - 1);
        let ht = Distribution::gamma_eff(a, b).unwrap();
        let (r_c, alpha) = gamma_shape_from_eff(a, b);
        assert_rel(alpha, shape as f64, 1e-12, "α = 1/b − 2 is H&T's (1−2b)/b");
        assert_rel(r_c, a * b, 1e-15, "r_c = a b");
        let paper = Distribution::gamma_shape(r_c, alpha).unwrap();
        let (re, ve) = gamma_eff_from_shape(r_c, alpha);
        assert_rel(re, a, 1e-14, "r_eff = r_c (α+2)");
        assert_rel(ve, b, 1e-14, "v_eff = 1/(α+2)");
        for &r in &[0.3 * a, 0.7 * a, a, 1.3 * a, 2.0 * a] {
            let want = hansen_travis(r, a, b, g);
            assert_rel(ht.pdf_untruncated(r).unwrap(), want, 1e-12, "H&T pdf");
            assert_rel(paper.pdf_untruncated(r).unwrap(), want, 1e-12, "paper pdf");
            assert_rel(
                paper_gamma(r, r_c, alpha, g),
                want,
                1e-12,
                "two closed forms",
            );
        }
        let (re, ve) = ht.eff_untruncated().unwrap();
        assert_rel(re, a, 1e-12, "closed-form r_eff");
        assert_rel(ve, b, 1e-11, "closed-form v_eff");
    }
}

#[test]
fn modified_gamma_reproduces_deirmendjians_models() {
    // Deirmendjian (1969), Table 2 (N = 100 cm⁻³): (r_c µm, α, γ, a, b).
    for &(r_c, alpha, gamma, a_pub, b_pub) in &[
        (4.0, 6.0, 1.0, 2.373, 1.5),         // cloud C.1
        (0.05, 1.0, 0.5, 5.3333e4, 8.9443),  // haze M
        (0.07, 2.0, 0.5, 4.9757e6, 15.1186), // haze L
        (0.10, 2.0, 1.0, 4.0e5, 20.0),       // haze H
    ] {
        let d = Distribution::modified_gamma(r_c, alpha, gamma).unwrap();
        let n = |r: f64| d.pdf_untruncated(r).unwrap();
        // The shape: n(2 r_c)/n(r_c) with the published b.
        let want = 2f64.powf(alpha) * (-b_pub * r_c.powf(gamma) * (2f64.powf(gamma) - 1.0)).exp();
        assert_rel(n(2.0 * r_c) / n(r_c), want, 2e-4, "shape with published b");
        // The normalisation: 100 · n(r)/(r^α e^(−b r^γ)) is the published a.
        let a = 100.0 * n(r_c) / (r_c.powf(alpha) * (-b_pub * r_c.powf(gamma)).exp());
        assert_rel(a, a_pub, 2e-4, "published a");
        // The mode is at r_c.
        assert!(n(r_c) > n(r_c * 0.999) && n(r_c) > n(r_c * 1.001));
    }
}

#[test]
fn log_normal_forms_and_conversions() {
    let (r_g, sigma): (f64, f64) = (5.0, 1.5);
    let d = Distribution::log_normal(r_g, sigma).unwrap();
    let s = sigma.ln();
    for &r in &[1.0, 3.0, 5.0, 8.0, 20.0] {
        // PHYSICS.md eq. 13 corrected, written out.
        let want = 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * s * r)
            * (-(r.ln() - r_g.ln()).powi(2) / (2.0 * s * s)).exp();
        assert_rel(d.pdf_untruncated(r).unwrap(), want, 1e-13, "log-normal pdf");
    }
    let (re, ve) = log_normal_eff_from_median(r_g, sigma);
    assert_rel(re, r_g * (2.5 * s * s).exp(), 1e-15, "r_eff");
    assert_rel(ve, (s * s).exp() - 1.0, 1e-14, "v_eff");
    let (re2, ve2) = d.eff_untruncated().unwrap();
    assert_rel(re2, re, 1e-13, "closed-form moments give the same r_eff");
    assert_rel(ve2, ve, 1e-12, "closed-form moments give the same v_eff");
    let (rg2, sg2) = log_normal_median_from_eff(re, ve);
    assert_rel(rg2, r_g, 1e-14, "round trip r_g");
    assert_rel(sg2, sigma, 1e-14, "round trip σ_g");
    let e = Distribution::log_normal_eff(re, ve).unwrap();
    assert_rel(
        e.pdf_untruncated(4.0).unwrap(),
        d.pdf_untruncated(4.0).unwrap(),
        1e-12,
        "eff form",
    );
}

// ---------------------------------------------------------------------------------------------
// Truncation, normalisation and moments

fn wide(d: &Distribution) -> TruncatedDistribution {
    d.truncate(1e-3, 1e4).unwrap()
}

#[test]
fn gamma_moments_match_closed_forms() {
    // Hansen–Travis gamma, r_eff = 10 µm, v_eff = 0.1 → α = 8, r_c = 1 µm:
    // ⟨rᵏ⟩ = r_cᵏ α(α+1)…(α+k−1).
    for &(re, ve) in &[(10.0, 0.1), (10.0, 0.005), (4.0, 0.05), (20.0, 0.02)] {
        let t = Distribution::gamma_eff(re, ve)
            .unwrap()
            .truncate_default(1e-15)
            .unwrap();
        let m = t.moments().unwrap();
        let (r_c, alpha) = gamma_shape_from_eff(re, ve);
        let mk = |k: i32| (0..k).map(|j| alpha + j as f64).product::<f64>() * r_c.powi(k);
        assert_rel(m.mean_r_um, mk(1), 1e-10, "⟨r⟩");
        assert_rel(m.r2_um2, mk(2), 1e-10, "⟨r²⟩");
        assert_rel(m.r3_um3, mk(3), 1e-10, "⟨r³⟩");
        assert_rel(m.r4_um4, mk(4), 1e-10, "⟨r⁴⟩");
        assert_rel(m.r_eff_um, re, 1e-10, "r_eff comes back");
        assert_rel(m.v_eff, ve, 1e-9, "v_eff comes back");
        assert_rel(
            m.cross_section_um2,
            std::f64::consts::PI * mk(2),
            1e-10,
            "π⟨r²⟩",
        );
        assert_rel(
            m.volume_um3,
            4.0 / 3.0 * std::f64::consts::PI * mk(3),
            1e-10,
            "volume",
        );
        assert_rel(
            m.water_mass_g,
            m.volume_um3 * 1e-12,
            1e-15,
            "mass at 1 g/cm³",
        );
    }
    // The same through the explicit widest range.
    let m = wide(&Distribution::gamma_eff(10.0, 0.1).unwrap())
        .moments()
        .unwrap();
    assert_rel(m.r_eff_um, 10.0, 1e-10, "r_eff, wide range");
    assert_rel(m.v_eff, 0.1, 1e-10, "v_eff, wide range");

    // A broad gamma (v_eff = 0.25: α = 2, r_c = 1 µm) cut hard to [0.5, 6] µm, against the closed
    // form of the truncated moments: ⟨rᵏ⟩ = r_cᵏ Γ(α+k)/Γ(α) · ΔP(α+k)/ΔP(α), ΔP(a) = P(a, 6) − P(a, 0.5),
    // from the integer-order incomplete gamma in closed form.
    let t = Distribution::gamma_eff(4.0, 0.25)
        .unwrap()
        .truncate(0.5, 6.0)
        .unwrap();
    let dp = |a: u32| q_integer(a, 0.5) - q_integer(a, 6.0);
    let mk = |k: u32| factorial(1 + k) / factorial(1) * dp(2 + k) / dp(2);
    let m = t.moments().unwrap();
    assert_rel(t.retained_fraction(), dp(2), 1e-13, "retained fraction");
    assert_rel(m.mean_r_um, mk(1), 1e-12, "truncated ⟨r⟩");
    assert_rel(m.r2_um2, mk(2), 1e-12, "truncated ⟨r²⟩");
    assert_rel(m.r3_um3, mk(3), 1e-12, "truncated ⟨r³⟩");
    assert_rel(m.r_eff_um, mk(3) / mk(2), 1e-12, "truncated r_eff");
    assert_rel(
        m.v_eff,
        mk(4) * mk(2) / (mk(3) * mk(3)) - 1.0,
        1e-10,
        "truncated v_eff",
    );
}

#[test]
fn log_normal_and_modified_gamma_moments_match_closed_forms() {
    for &(r_g, sigma) in &[(5.0, 1.5), (0.1, 2.0), (10.0, 1.05), (1.0, 1.001)] {
        let t = wide(&Distribution::log_normal(r_g, sigma).unwrap());
        let s2 = sigma.ln().powi(2);
        let mk = |k: i32| r_g.powi(k) * (0.5 * (k * k) as f64 * s2).exp();
        let m = t.moments().unwrap();
        assert_rel(m.mean_r_um, mk(1), 1e-10, "log-normal ⟨r⟩");
        assert_rel(m.r2_um2, mk(2), 1e-10, "log-normal ⟨r²⟩");
        assert_rel(m.r3_um3, mk(3), 1e-10, "log-normal ⟨r³⟩");
        assert_rel(
            m.r_eff_um,
            r_g * (2.5 * s2).exp(),
            1e-10,
            "log-normal r_eff",
        );
        assert_rel(m.v_eff, s2.exp_m1(), 1e-9, "log-normal v_eff");
    }
    // Haze M on the widest range: t = b r^½ is gamma(4), so the truncated moments are
    // ⟨rᵏ⟩ = b^(−2k) Γ(4 + 2k)/Γ(4) · ΔP(4 + 2k)/ΔP(4), ΔP(a) = P(a, b√r_max) − P(a, b√r_min).
    // (Haze M is so broad that 2e-4 of its number lies below 1 nm.)
    let b = 1.0 / (0.5 * 0.05f64.sqrt());
    let t = wide(&Distribution::modified_gamma(0.05, 1.0, 0.5).unwrap());
    let (x_lo, x_hi) = (b * 1e-3f64.sqrt(), b * 1e4f64.sqrt());
    let dp = |a: u32| q_integer(a, x_lo) - q_integer(a, x_hi);
    let mk = |k: u32| {
        b.powi(-2 * k as i32) * factorial(3 + 2 * k) / factorial(3) * dp(4 + 2 * k) / dp(4)
    };
    let m = t.moments().unwrap();
    assert_rel(
        t.retained_fraction(),
        dp(4),
        1e-13,
        "haze M retained fraction",
    );
    assert_rel(m.mean_r_um, mk(1), 1e-10, "haze M ⟨r⟩");
    assert_rel(m.r2_um2, mk(2), 1e-10, "haze M ⟨r²⟩");
    assert_rel(m.r3_um3, mk(3), 1e-10, "haze M ⟨r³⟩");
}

#[test]
fn multimodal_log_normal_and_mixtures() {
    let modes = vec![
        LogNormalMode {
            weight: 3.0,
            r_g_um: 0.1,
            sigma_g: 1.8,
        },
        LogNormalMode {
            weight: 1.0,
            r_g_um: 2.0,
            sigma_g: 1.4,
        },
    ];
    let d = Distribution::log_normal_modes(modes).unwrap();
    let m = wide(&d).moments().unwrap();
    let mk = |k: i32, rg: f64, sg: f64| rg.powi(k) * (0.5 * (k * k) as f64 * sg.ln().powi(2)).exp();
    let want2 = 0.75 * mk(2, 0.1, 1.8) + 0.25 * mk(2, 2.0, 1.4);
    let want3 = 0.75 * mk(3, 0.1, 1.8) + 0.25 * mk(3, 2.0, 1.4);
    assert_rel(m.r2_um2, want2, 1e-10, "bimodal ⟨r²⟩");
    assert_rel(m.r_eff_um, want3 / want2, 1e-10, "bimodal r_eff");

    // Gamma + monodisperse, weights as number fractions.
    let g = Distribution::gamma_eff(10.0, 0.1).unwrap();
    let mix = Distribution::mixture(vec![
        (1.0, g.clone()),
        (3.0, Distribution::mono(2.0).unwrap()),
    ])
    .unwrap();
    let t = mix.truncate_default(1e-14).unwrap();
    assert_eq!(t.atoms().len(), 1);
    assert!(!t.is_delta());
    assert!((t.atoms()[0].weight - 0.75).abs() < 1e-13);
    assert!((t.continuous_fraction() - 0.25).abs() < 1e-13);
    let m = t.moments().unwrap();
    assert_rel(m.r2_um2, 0.25 * 72.0 + 0.75 * 4.0, 1e-10, "mixture ⟨r²⟩");
    assert_rel(m.r3_um3, 0.25 * 720.0 + 0.75 * 8.0, 1e-10, "mixture ⟨r³⟩");
    assert_rel(
        t.pdf(9.0).unwrap(),
        0.25 * g.pdf_untruncated(9.0).unwrap() / t.retained_fraction() * 1.0,
        1e-12,
        "mixture pdf",
    );
    // Nested mixtures flatten with multiplied weights.
    let nested = Distribution::mixture(vec![(1.0, mix.clone()), (1.0, g.clone())]).unwrap();
    let tn = wide(&nested);
    assert!((tn.atoms()[0].weight - 0.375).abs() < 1e-6);
}

#[test]
fn monodisperse_is_a_delta() {
    let t = Distribution::mono(10.0)
        .unwrap()
        .truncate_default(1e-6)
        .unwrap();
    assert!(t.is_delta());
    assert_eq!(t.range(), (10.0, 10.0));
    assert_eq!(t.pdf(10.0).unwrap(), 0.0);
    let m = t.moments().unwrap();
    assert_eq!(m.r_eff_um, 10.0);
    assert_eq!(m.v_eff, 0.0);
    assert_rel(m.r3_um3, 1000.0, 1e-15, "mono ⟨r³⟩");
    let rule = t.quadrature_rule(&[], 8).unwrap();
    assert_eq!(rule, vec![(10.0, 1.0)]);
    assert!(matches!(
        Distribution::mono(10.0).unwrap().truncate(11.0, 12.0),
        Err(OpticsError::OutOfRange { .. })
    ));
}

#[test]
fn normalisation_integrates_to_one() {
    let cases = [
        (Distribution::gamma_eff(10.0, 0.1).unwrap(), 5.0, 15.0),
        (Distribution::gamma_eff(10.0, 0.005).unwrap(), 1e-3, 1e4),
        (Distribution::gamma_eff(3.0, 0.45).unwrap(), 0.01, 50.0),
        (Distribution::log_normal(0.2, 2.2).unwrap(), 0.01, 1.0),
        (
            Distribution::modified_gamma(4.0, 6.0, 1.0).unwrap(),
            1.0,
            30.0,
        ),
        (
            Distribution::modified_gamma(0.07, 2.0, 0.5).unwrap(),
            0.01,
            10.0,
        ),
    ];
    for (d, lo, hi) in cases {
        let t = d.truncate(lo, hi).unwrap();
        let z = t.expectation(|_| 1.0, 1e-14).unwrap();
        assert!((z - 1.0).abs() < 1e-12, "{d:?} on [{lo}, {hi}]: ∫n = {z}");
        // The retained fraction against an independent integral of the untruncated pdf.
        let e = quadrature::adaptive(
            |u: f64| d.pdf_untruncated(u.exp()).unwrap() * u.exp(),
            &[lo.ln(), (0.5 * (lo + hi)).ln(), hi.ln()],
            Tolerance {
                rel: 1e-14,
                ..Tolerance::default()
            },
        )
        .unwrap();
        assert_rel(t.retained_fraction(), e.value, 1e-11, "retained fraction");
        // A quadrature rule on the default panels sums to one too.
        let edges = t.panel_edges(0.5, 0.05).unwrap();
        assert!(
            edges
                .windows(2)
                .all(|p| p[1] > p[0] && p[1] - p[0] <= 0.5 + 1e-12)
        );
        assert!(edges.windows(2).all(|p| (p[1] / p[0]).ln() <= 0.05 + 1e-12));
        assert_eq!((edges[0], *edges.last().unwrap()), (lo, hi));
        let rule = t.quadrature_rule(&edges, 8).unwrap();
        let s: f64 = rule.iter().map(|(_, w)| w).sum();
        assert!((s - 1.0).abs() < 1e-11, "rule sums to {s}");
    }
}

#[test]
fn default_range_cuts_the_stated_tails() {
    let tol = 1e-8;
    // Gamma α = 8, r_c = 1: number tail dominates below, r²-weighted tail above.
    let g = Distribution::gamma_eff(10.0, 0.1).unwrap();
    let (lo, hi) = g.default_range(tol).unwrap();
    let p_num_lo = p_integer(8, lo);
    let p_r2_lo = p_integer(10, lo);
    assert!(p_num_lo <= tol / 2.0 * (1.0 + 1e-9) && p_r2_lo <= p_num_lo);
    assert_rel(p_num_lo, tol / 2.0, 1e-6, "lower number tail is tight");
    let q_num_hi = q_integer(8, hi);
    let q_r2_hi = q_integer(10, hi);
    assert!(q_r2_hi <= tol / 2.0 * (1.0 + 1e-9) && q_num_hi <= q_r2_hi);
    assert_rel(q_r2_hi, tol / 2.0, 1e-6, "upper r² tail is tight");

    // Log-normal: number share below r_min, r²-share (median r_g e^(2s²)) above r_max.
    let (r_g, sigma): (f64, f64) = (5.0, 1.5);
    let s = sigma.ln();
    let (lo, hi) = Distribution::log_normal(r_g, sigma)
        .unwrap()
        .default_range(tol)
        .unwrap();
    let (below, _) = normal_cdf_pair((lo.ln() - r_g.ln()) / s).unwrap();
    let (_, above) = normal_cdf_pair((hi.ln() - r_g.ln() - 2.0 * s * s) / s).unwrap();
    assert_rel(below, tol / 2.0, 1e-6, "log-normal lower tail");
    assert_rel(above, tol / 2.0, 1e-6, "log-normal upper r² tail");

    // Truncated moments then differ from the untruncated ones by at most ~tol.
    let t = g.truncate_default(tol).unwrap();
    let m = t.moments().unwrap();
    assert!(rel(m.r2_um2, 72.0) < 2.0 * tol);
    assert!(t.retained_fraction() > 1.0 - tol);

    // Mixture with an atom outside the continuous part's range: the range stretches to it.
    let mix =
        Distribution::mixture(vec![(1.0, g), (1e-3, Distribution::mono(100.0).unwrap())]).unwrap();
    let (_, hi) = mix.default_range(tol).unwrap();
    assert!((100.0..100.0 * (1.0 + 1e-10)).contains(&hi), "{hi}");
}

#[test]
fn invalid_input_is_a_typed_error() {
    use Distribution as D;
    assert!(matches!(
        D::gamma_eff(10.0, 0.5),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        D::gamma_eff(10.0, 0.0),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(matches!(
        D::gamma_eff(f64::NAN, 0.1),
        Err(OpticsError::NonFinite { .. })
    ));
    assert!(matches!(
        D::gamma_eff(1e5, 0.1),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(D::gamma_shape(1.0, -1.0).is_err());
    assert!(D::gamma_shape(1.0, f64::INFINITY).is_err());
    assert!(D::log_normal(5.0, 1.0).is_err());
    assert!(D::log_normal(5.0, 0.5).is_err());
    assert!(D::log_normal(0.0, 1.5).is_err());
    assert!(D::log_normal_eff(10.0, -0.1).is_err());
    assert!(D::modified_gamma(4.0, 6.0, 0.0).is_err());
    assert!(D::mono(-1.0).is_err());
    assert!(matches!(
        D::mixture(vec![]),
        Err(OpticsError::InvalidList { .. })
    ));
    assert!(D::mixture(vec![(-1.0, D::mono(1.0).unwrap())]).is_err());
    assert!(D::log_normal_modes(vec![]).is_err());
    let g = D::gamma_eff(10.0, 0.1).unwrap();
    assert!(g.truncate(5.0, 4.0).is_err());
    assert!(g.truncate(5.0, 5.0).is_err());
    assert!(g.truncate(1e-4, 5.0).is_err());
    assert!(g.truncate(5.0, f64::NAN).is_err());
    // A range that keeps (almost) nothing.
    assert!(matches!(
        g.truncate(500.0, 600.0),
        Err(OpticsError::OutOfRange { .. })
    ));
    // Tails too heavy for the safety range.
    assert!(matches!(
        D::log_normal(1.0, 10.0).unwrap().default_range(1e-6),
        Err(OpticsError::OutOfRange { .. })
    ));
    assert!(g.default_range(0.0).is_err());
    assert!(g.default_range(0.5).is_err());
    let t = g.truncate_default(1e-6).unwrap();
    assert!(t.pdf(f64::NAN).is_err());
    assert_eq!(t.pdf(1e6).unwrap(), 0.0);
    assert!(t.expectation(|_| f64::INFINITY, 1e-10).is_err());
    assert!(t.panel_edges(0.0, 0.1).is_err());
    assert!(t.quadrature_rule(&[1e-3, 1e4], 4).is_err());
    assert!(t.quadrature_rule(&[5.0, 6.0], 0).is_err());
    // Hand-built, invalid enum values are caught at truncation.
    let bad = D::Gamma {
        r_c_um: 1.0,
        alpha: f64::NAN,
    };
    assert!(bad.validate().is_err());
    assert!(bad.truncate(1.0, 2.0).is_err());
    // Too deep.
    let mut deep = D::mono(1.0).unwrap();
    for _ in 0..10 {
        deep = D::Mixture(vec![(1.0, deep)]);
    }
    assert!(deep.validate().is_err());
}

proptest::proptest! {
    #![proptest_config(crate::proptest_config(48))]

    /// Any valid narrow-to-moderate gamma, cut at 1e-15, returns its own r_eff and v_eff and
    /// integrates to one.
    #[test]
    fn gamma_round_trips_r_eff_and_v_eff(re in 1.0f64..50.0, ve in 0.002f64..0.1) {
        let t = Distribution::gamma_eff(re, ve).unwrap().truncate_default(1e-15).unwrap();
        let m = t.moments().unwrap();
        proptest::prop_assert!(rel(m.r_eff_um, re) < 1e-10, "r_eff {} vs {re}", m.r_eff_um);
        proptest::prop_assert!(rel(m.v_eff, ve) < 1e-8, "v_eff {} vs {ve}", m.v_eff);
        let z = t.expectation(|_| 1.0, 1e-14).unwrap();
        proptest::prop_assert!((z - 1.0).abs() < 1e-12);
    }

    /// The same for log-normals given by (r_eff, v_eff).
    #[test]
    fn log_normal_round_trips_r_eff_and_v_eff(re in 1.0f64..30.0, ve in 1e-4f64..0.2) {
        let t = Distribution::log_normal_eff(re, ve).unwrap().truncate_default(1e-15).unwrap();
        let m = t.moments().unwrap();
        proptest::prop_assert!(rel(m.r_eff_um, re) < 1e-10, "r_eff {} vs {re}", m.r_eff_um);
        proptest::prop_assert!(rel(m.v_eff, ve) < 1e-8, "v_eff {} vs {ve}", m.v_eff);
    }
}
