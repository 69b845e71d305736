//! Properties that hold everywhere in the engine's domain (x ∈ [1e-6, 1e5], Re m ∈ [0.5, 10],
//! Im m ∈ [0, 10]), checked by proptest, plus the limits at both ends of x and continuity across the
//! places where the algorithm switches (term-count formula, ψ recurrence direction).

use glory_optics::OpticsError;
use glory_optics::mie::{AngleSet, MieCoefficients, mie, wiscombe_terms};
use num_complex::Complex64;
use proptest::prelude::*;

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// κ from 0 (a quarter of the cases exactly 0) up to 10, log-uniform over 1e-10…10 otherwise.
fn kappa() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 3 => log_uniform(1e-10, 10.0)]
}

fn sphere() -> impl Strategy<Value = (f64, Complex64)> {
    (log_uniform(1e-6, 1e5), 0.5f64..10.0, kappa())
        .prop_map(|(x, re, im)| (x, Complex64::new(re, im)))
}

fn angles() -> AngleSet {
    AngleSet::from_degrees(&[0.0, 0.3, 10.0, 45.0, 90.0, 120.0, 170.0, 179.7, 180.0]).unwrap()
}

proptest! {
    #![proptest_config(crate::proptest_config(400))]

    #[test]
    fn conservation_symmetry_and_the_optical_theorem((x, m) in sphere()) {
        let set = angles();
        let r = mie(x, m, &set).unwrap();
        let e = r.efficiencies;
        for v in [e.qext, e.qsca, e.qabs, e.qback, e.g] {
            prop_assert!(v.is_finite(), "non-finite efficiency {e:?}");
        }
        for s in r.s1.iter().chain(&r.s2) {
            prop_assert!(s.re.is_finite() && s.im.is_finite());
        }
        // Qabs ≥ 0 and Qsca ≤ Qext, within rounding.
        prop_assert!(e.qabs >= -1e-14 * e.qext, "{e:?}");
        prop_assert!(e.qsca <= e.qext * (1.0 + 1e-14), "{e:?}");
        if m.im == 0.0 {
            prop_assert_eq!(e.qabs, 0.0);
        }
        prop_assert!((-1.0..=1.0).contains(&e.g), "{e:?}");
        // Optical theorem: Qext = 4 Re S(0)/x².
        let qext_forward = 4.0 * r.s1[0].re / (x * x);
        prop_assert!((qext_forward - e.qext).abs() <= 1e-11 * e.qext, "{qext_forward} vs {}", e.qext);
        // S1 = S2 at 0°, S1 = −S2 at 180°, and Qback from S(180°).
        let s0 = r.s1[0].norm();
        prop_assert_eq!(r.s1[0], r.s2[0]);
        prop_assert!(s0.is_finite());
        let n = set.len() - 1;
        let sb = r.s1[n].norm().max(r.s2[n].norm());
        prop_assert_eq!(r.s1[n], -r.s2[n]);
        prop_assert!(sb.is_finite());
        let qback = 4.0 * r.s1[n].norm_sqr() / (x * x);
        prop_assert!((qback - e.qback).abs() <= 1e-9 * e.qback + 1e-300, "{qback} vs {}", e.qback);
    }

    /// With enough absorption to damp the resonances, the efficiencies are smooth in x.
    #[test]
    fn continuity_in_x(x in log_uniform(1e-6, 1e5), re in 0.5f64..10.0, im in 0.01f64..10.0) {
        let m = Complex64::new(re, im);
        let a = MieCoefficients::new(x, m).unwrap().efficiencies();
        let b = MieCoefficients::new(x * (1.0 + 1e-10), m).unwrap().efficiencies();
        prop_assert!((a.qext - b.qext).abs() <= 1e-7 * a.qext, "{a:?} {b:?}");
        prop_assert!((a.qsca - b.qsca).abs() <= 1e-7 * a.qsca, "{a:?} {b:?}");
    }
}

proptest! {
    #![proptest_config(crate::proptest_config(200))]

    /// The Rayleigh limit (BH 5.7, 5.8) over random small spheres: Qsca to O((|m|x)²), Qabs to
    /// O((|m|x)³) relative, at full precision otherwise.
    #[test]
    fn rayleigh_limit_property(x in log_uniform(1e-6, 1e-3), re in 0.5f64..10.0, im in kappa()) {
        let m = Complex64::new(re, im);
        let e = MieCoefficients::new(x, m).unwrap().efficiencies();
        let (qsca, qabs) = rayleigh_limit(x, m);
        let mx = m.norm().max(1.0) * x;
        prop_assert!((e.qsca - qsca).abs() <= (3.0 * mx * mx + 1e-12) * qsca, "Qsca {} vs {qsca}", e.qsca);
        if im > 0.0 {
            prop_assert!((e.qabs - qabs).abs() <= (3.0 * mx * mx * mx + 1e-11) * qabs, "Qabs {} vs {qabs}", e.qabs);
        }
    }

    /// Qext → 2 at large x for absorbing spheres, within the edge correction c·x^(−2/3). For strongly
    /// reflecting spheres c is larger than for dielectrics: m = 0.5 + 9.2i gives c = 5.2 at x = 1e3,
    /// 2.96 at 1e4, 2.39 at 1e5 (the x^(−4/3) term still matters at 1e3), hence the bound 8.
    #[test]
    fn extinction_tends_to_two_property(x in log_uniform(1e3, 1e5), re in 0.5f64..10.0, im in 1e-3f64..10.0) {
        let e = MieCoefficients::new(x, Complex64::new(re, im)).unwrap().efficiencies();
        prop_assert!((e.qext - 2.0).abs() < 8.0 * x.powf(-2.0 / 3.0), "x={x}: Qext = {}", e.qext);
    }
}

/// Bohren & Huffman eq. 5.8 (and 5.7): the small-particle expansions, with the x² term of Qabs.
fn rayleigh_limit(x: f64, m: Complex64) -> (f64, f64) {
    let m2 = m * m;
    let k = (m2 - 1.0) / (m2 + 2.0);
    let qsca = 8.0 / 3.0 * x.powi(4) * k.norm_sqr();
    let corr = 1.0 + x * x / 15.0 * k * (m2 * m2 + 27.0 * m2 + 38.0) / (2.0 * m2 + 3.0);
    let qabs = 4.0 * x * (k * corr).im;
    (qsca, qabs)
}

/// At x = 1e-6 the series keeps full relative precision: no cancellation in Qsca or Qabs, even for
/// κ = 1e-8, where Qabs is 1e-14.
#[test]
fn rayleigh_limit_keeps_full_relative_precision() {
    for &x in &[1e-6, 1e-5, 1e-4] {
        for &(re, im) in &[
            (1.5, 1e-8),
            (1.33, 1e-9),
            (1.5, 0.1),
            (0.75, 0.0),
            (3.0, 4.0),
            (10.0, 10.0),
        ] {
            let m = Complex64::new(re, im);
            let e = MieCoefficients::new(x, m).unwrap().efficiencies();
            let (qsca, qabs) = rayleigh_limit(x, m);
            // The neglected terms are O(x²) relative in Qsca and O(x³) relative in Qabs
            // (|m| x enters for the large indices).
            let mx2 = (m.norm().max(1.0) * x).powi(2);
            assert!(
                (e.qsca - qsca).abs() <= (3.0 * mx2 + 1e-13) * qsca,
                "x={x} m={m}: Qsca {} vs {qsca}",
                e.qsca
            );
            if im > 0.0 {
                let tol = 3.0 * mx2 * (m.norm().max(1.0) * x) + 1e-13;
                assert!(
                    (e.qabs - qabs).abs() <= tol * qabs,
                    "x={x} m={m}: Qabs {} vs {qabs}",
                    e.qabs
                );
            } else {
                assert_eq!(e.qabs, 0.0);
            }
        }
    }
}

/// Qext → 2 as x → ∞ (the extinction paradox), with the edge correction of order x^(−2/3)
/// (van de Hulst 1957 §17.2; Nussenzveig 1992).
#[test]
fn extinction_tends_to_two_at_large_x() {
    for &x in &[1e3, 1e4, 1e5] {
        for &(re, im) in &[(1.33, 1e-3), (1.5, 0.1), (10.0, 10.0), (0.75, 0.01)] {
            let e = MieCoefficients::new(x, Complex64::new(re, im))
                .unwrap()
                .efficiencies();
            let bound = 4.0 * x.powf(-2.0 / 3.0);
            assert!(
                (e.qext - 2.0).abs() < bound,
                "x={x} m={re}+{im}i: Qext = {}",
                e.qext
            );
        }
    }
}

/// The backscatter amplitude at x = 1e4, m = 1.33 + 1e-5i converges 20–40 terms past Wiscombe's count
/// (PHYSICS.md §3): the converged value in our convention is −182.11622 + 951.90967i
/// (shared/reference/sources/NOTES.md §3 item 2, conjugated).
#[test]
fn backscatter_sums_past_wiscombe_terms() {
    let x = 1e4;
    let m = Complex64::new(1.33, 1e-5);
    let set = AngleSet::from_degrees(&[180.0]).unwrap();
    let r = mie(x, m, &set).unwrap();
    assert!(
        r.terms > wiscombe_terms(x) + 20,
        "terms {} vs Wiscombe {}",
        r.terms,
        wiscombe_terms(x)
    );
    let want = Complex64::new(-182.11622, 951.90967);
    let err = (r.s1[0] - want).norm() / want.norm();
    assert!(err < 1e-8, "S1(180°) = {}, want {want} ({err:e})", r.s1[0]);
}

/// No jump where the algorithm switches: Wiscombe's term formula at x = 8 and 4200, the ψ recurrence
/// changing direction at integer x.
#[test]
fn continuous_across_algorithm_switches() {
    let m = Complex64::new(1.33, 1e-8);
    let set = angles();
    for &x in &[8.0, 4200.0, 1.0, 2.0, 100.0] {
        let lo = mie(x * (1.0 - 1e-13), m, &set).unwrap();
        let hi = mie(x * (1.0 + 1e-13), m, &set).unwrap();
        let (a, b) = (lo.efficiencies, hi.efficiencies);
        assert!(
            (a.qext - b.qext).abs() < 1e-9 * a.qext,
            "x={x}: {a:?} {b:?}"
        );
        assert!(
            (a.qback - b.qback).abs() < 1e-7 * a.qback,
            "x={x}: {a:?} {b:?}"
        );
        for k in 0..set.len() {
            assert!(
                (lo.s1[k] - hi.s1[k]).norm() < 1e-7 * lo.s1[0].norm(),
                "x={x} angle {k}"
            );
        }
    }
}

/// The corners of the domain give finite numbers, and everything outside it a typed error.
#[test]
fn domain_corners_and_refusals() {
    let set = angles();
    for &x in &[1e-6, 1e5] {
        for &(re, im) in &[
            (0.5, 0.0),
            (0.5, 10.0),
            (10.0, 0.0),
            (10.0, 10.0),
            (1.0, 0.0),
        ] {
            let r = mie(x, Complex64::new(re, im), &set).unwrap();
            let e = r.efficiencies;
            assert!(
                e.qext.is_finite() && e.qsca.is_finite() && e.qback.is_finite() && e.g.is_finite()
            );
            assert!(
                r.s1.iter()
                    .chain(&r.s2)
                    .all(|s| s.re.is_finite() && s.im.is_finite())
            );
        }
    }
    let bad = [
        (0.0, 1.5, 0.0),
        (5e-7, 1.5, 0.0),
        (1.1e5, 1.5, 0.0),
        (f64::NAN, 1.5, 0.0),
        (f64::INFINITY, 1.5, 0.0),
        (1.0, 0.4, 0.0),
        (1.0, 10.5, 0.0),
        (1.0, 1.5, -1e-3),
        (1.0, 1.5, 11.0),
        (1.0, f64::NAN, 0.0),
    ];
    for (x, re, im) in bad {
        match MieCoefficients::new(x, Complex64::new(re, im)) {
            Err(OpticsError::OutOfRange { .. }) | Err(OpticsError::NonFinite { .. }) => {}
            other => panic!("x={x} m={re}+{im}i gave {other:?}"),
        }
    }
}

/// m = 1 scatters nothing.
#[test]
fn index_matched_sphere_is_invisible() {
    let e = MieCoefficients::new(50.0, Complex64::new(1.0, 0.0))
        .unwrap()
        .efficiencies();
    // Zero up to the rounding of the numerators (which are differences of O(1) numbers).
    assert!(e.qsca < 1e-25 && e.qext < 1e-25, "{e:?}");
    assert_eq!(e.qabs, 0.0);
}

/// A bound of the domain itself, a value next to it, or anything log-uniform in between.
fn edge_or_inside(lo: f64, hi: f64, log: bool) -> BoxedStrategy<f64> {
    let inside = if log {
        log_uniform(lo.max(1e-300), hi).boxed()
    } else {
        (lo..=hi).boxed()
    };
    prop_oneof![
        1 => Just(lo),
        1 => Just(hi),
        1 => Just(if lo == 0.0 { f64::from_bits(1) } else { lo * (1.0 + f64::EPSILON) }),
        1 => Just(hi * (1.0 - f64::EPSILON)),
        4 => inside,
    ]
    .boxed()
}

proptest! {
    #![proptest_config(crate::proptest_config(300))]

    /// Anywhere in the declared domain, its bounds and their neighbours included (x = 1e-6 and
    /// 1e5, Re m = 0.5, 1 and 10, κ = 0, the smallest subnormal and 10): no NaN, no infinity, no
    /// negative efficiency, |g| ≤ 1, and finite amplitudes.
    #[test]
    fn no_nan_inf_or_negative_efficiency_edges_included(
        x in edge_or_inside(glory_optics::mie::X_MIN, glory_optics::mie::X_MAX, true),
        re in prop_oneof![3 => edge_or_inside(glory_optics::mie::M_RE_MIN, glory_optics::mie::M_RE_MAX, false), 1 => Just(1.0)],
        im in edge_or_inside(glory_optics::mie::M_IM_MIN, glory_optics::mie::M_IM_MAX, true),
    ) {
        let m = Complex64::new(re, im);
        let r = mie(x, m, &angles()).unwrap();
        let e = r.efficiencies;
        for v in [e.qext, e.qsca, e.qabs, e.qback, e.g] {
            prop_assert!(v.is_finite(), "x = {x}, m = {m}: {e:?}");
        }
        for v in [e.qext, e.qsca, e.qabs, e.qback] {
            prop_assert!(v >= 0.0, "x = {x}, m = {m}: {e:?}");
        }
        prop_assert!((-1.0..=1.0).contains(&e.g), "x = {x}, m = {m}: {e:?}");
        for s in r.s1.iter().chain(&r.s2) {
            prop_assert!(s.re.is_finite() && s.im.is_finite(), "x = {x}, m = {m}: {s}");
        }
    }
}
