//! The table builder: exact for a monodisperse population, normalised, and its error estimate bounds
//! the true error against a much finer reference.

use glory_optics::distribution::{Distribution, TruncatedDistribution};
use glory_optics::mie::{AngleSet, mie};
use glory_optics::polydisperse::{
    BuildOptions, INITIAL_PANEL_DX, IndexModel, PanelRule, TableRequest, build, build_with_options,
};
use num_complex::Complex64;

fn request(
    dist: TruncatedDistribution,
    wavelengths: Vec<f64>,
    angles: Vec<f64>,
    tol: f64,
) -> TableRequest {
    TableRequest {
        distribution: dist,
        wavelengths_nm: wavelengths,
        index: IndexModel::Constant(Complex64::new(1.333, 1e-8)),
        medium_index: 1.0,
        angles_deg: angles,
        tolerance: tol,
        max_panels: 100_000,
        initial_panel_dx: INITIAL_PANEL_DX,
    }
}

#[test]
fn monodisperse_table_is_the_single_sphere() {
    let r = 5.0;
    let dist = TruncatedDistribution::new(Distribution::mono(r).unwrap(), r, r).unwrap();
    let angles = vec![0.0, 30.0, 90.0, 150.0, 179.5, 180.0];
    let t = build(
        &request(dist, vec![500.0, 650.0], angles.clone(), 1e-3),
        &|_| {},
    )
    .unwrap();
    for (w, &l) in t.wavelengths.iter().zip(&[500.0, 650.0]) {
        let k = 2.0 * std::f64::consts::PI / (l / 1000.0);
        let s = mie(
            k * r,
            Complex64::new(1.333, 1e-8),
            &AngleSet::from_degrees(&angles).unwrap(),
        )
        .unwrap();
        let area = std::f64::consts::PI * r * r;
        let e = s.efficiencies;
        assert!((w.cext_um2 - e.qext * area).abs() < 1e-12 * w.cext_um2);
        assert!((w.csca_um2 - e.qsca * area).abs() < 1e-12 * w.csca_um2);
        assert!((w.g - e.g).abs() < 1e-12);
        assert!(
            (w.cback_um2_sr - e.qback * area / (4.0 * std::f64::consts::PI)).abs()
                < 1e-12 * w.cback_um2_sr
        );
        for (i, angle) in angles.iter().enumerate() {
            let i1 = s.s1[i].norm_sqr();
            let i2 = s.s2[i].norm_sqr();
            let p11 = 4.0 * std::f64::consts::PI * (i1 + i2) / (2.0 * k * k * w.csca_um2);
            assert!((w.p11[i] - p11).abs() < 1e-11 * p11, "P11 at {angle}°");
            assert!((w.dolp[i] - (i1 - i2) / (i1 + i2)).abs() < 1e-12);
        }
        assert_eq!(w.radii, 1);
    }
}

/// ∫ P11 dΩ = 4π, and the backscatter cross-section is P11(180°)·C_sca/(4π).
#[test]
fn phase_function_is_normalised_to_four_pi() {
    let dist =
        TruncatedDistribution::new(Distribution::gamma_eff(2.0, 0.05).unwrap(), 1.0, 3.5).unwrap();
    let n = 3601;
    let angles: Vec<f64> = (0..n).map(|i| 180.0 * i as f64 / (n - 1) as f64).collect();
    let t = build(&request(dist, vec![550.0], angles.clone(), 1e-4), &|_| {}).unwrap();
    let w = &t.wavelengths[0];
    // Simpson's rule in θ of 2π P11 sin θ.
    let h = std::f64::consts::PI / (n - 1) as f64;
    let f = |i: usize| 2.0 * std::f64::consts::PI * w.p11[i] * (angles[i].to_radians()).sin();
    let mut s = f(0) + f(n - 1);
    for i in 1..n - 1 {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i);
    }
    let integral = s * h / 3.0;
    let four_pi = 4.0 * std::f64::consts::PI;
    assert!(
        (integral - four_pi).abs() < 2e-4 * four_pi,
        "∫P11 dΩ = {integral}"
    );
    let back = w.p11[n - 1] * w.csca_um2 / four_pi;
    assert!(
        (back - w.cback_um2_sr).abs() < 2e-4 * back,
        "{back} vs {}",
        w.cback_um2_sr
    );
    assert!(w.ssa > 0.999999 && w.ssa <= 1.0 + 1e-12);
}

/// At tolerance 1e-2 and 1e-3 the reported error estimate is at least the error against a reference
/// built at 1e-5, at every angle.
#[test]
fn error_estimate_bounds_the_true_error() {
    let dist =
        TruncatedDistribution::new(Distribution::gamma_eff(4.0, 0.05).unwrap(), 2.0, 7.0).unwrap();
    let angles: Vec<f64> = (0..41).map(|i| 170.0 + 0.25 * i as f64).collect();
    let reference = build(
        &request(dist.clone(), vec![600.0], angles.clone(), 1e-5),
        &|_| {},
    )
    .unwrap();
    let truth = &reference.wavelengths[0];
    for tol in [1e-2, 1e-3] {
        let t = build(
            &request(dist.clone(), vec![600.0], angles.clone(), tol),
            &|_| {},
        )
        .unwrap();
        let w = &t.wavelengths[0];
        assert!(
            w.error_estimate <= tol,
            "estimate {} above tolerance {tol}",
            w.error_estimate
        );
        let worst = w
            .p11
            .iter()
            .zip(&truth.p11)
            .map(|(a, b)| (a - b).abs() / b)
            .fold(0.0, f64::max);
        // The reference's own error is at most 1e-5 of the value.
        assert!(
            worst <= w.error_estimate + 1e-5,
            "tol {tol}: true error {worst:e} > estimate {:e}",
            w.error_estimate
        );
        assert!(
            w.radii < truth.radii,
            "the coarse table should need fewer radii"
        );
    }
}

#[test]
fn bad_requests_are_refused_before_any_work() {
    let dist =
        TruncatedDistribution::new(Distribution::gamma_eff(10.0, 0.1).unwrap(), 2.0, 30.0).unwrap();
    let ok = request(dist.clone(), vec![550.0], vec![180.0], 1e-3);
    assert!(ok.estimate().is_ok());
    let mut r = ok.clone();
    r.tolerance = 0.0;
    assert!(build(&r, &|_| {}).is_err());
    let mut r = ok.clone();
    r.wavelengths_nm = vec![];
    assert!(r.estimate().is_err());
    let mut r = ok.clone();
    r.angles_deg = vec![190.0];
    assert!(r.estimate().is_err());
    let mut r = ok.clone();
    r.wavelengths_nm = vec![f64::NAN];
    assert!(r.estimate().is_err());
    let mut r = ok.clone();
    r.index = IndexModel::Water {
        temperature_c: 10.0,
    };
    r.wavelengths_nm = vec![2000.0];
    assert!(
        r.estimate().is_err(),
        "water's index model stops at 1100 nm"
    );
    let mut r = ok;
    r.medium_index = 0.5;
    assert!(r.estimate().is_err());
}

/// The proxy stage's speculative full-angle evaluations change nothing in the table, only how many
/// coefficients are computed: the same values, bit for bit, and the same estimate; and a wavelength
/// built beside another is the same as built alone.
#[test]
fn speculation_changes_nothing_but_the_cost() {
    use glory_optics::polydisperse::{BuildOptions, build_with_options};
    let dist = Distribution::gamma_eff(4.0, 0.1)
        .unwrap()
        .truncate_default(1e-5)
        .unwrap();
    let angles: Vec<f64> = (0..201).map(|i| 150.0 + 0.15 * i as f64).collect();
    let req = request(dist, vec![500.0, 650.0], angles, 1e-3);
    let with = build_with_options(&req, &BuildOptions::default(), &|_| {}).unwrap();
    let plain = BuildOptions {
        speculate: false,
        ..BuildOptions::default()
    };
    let without = build_with_options(&req, &plain, &|_| {}).unwrap();
    assert_eq!(with.error_estimate, without.error_estimate);
    for (w, o) in with.wavelengths.iter().zip(&without.wavelengths) {
        assert_eq!(w.p11, o.p11);
        assert_eq!(w.dolp, o.dolp);
        assert_eq!(
            (w.cext_um2, w.csca_um2, w.g, w.cback_um2_sr),
            (o.cext_um2, o.csca_um2, o.g, o.cback_um2_sr)
        );
        assert!(
            w.radii < o.radii,
            "{} radii with speculation, {} without",
            w.radii,
            o.radii
        );
    }
    // The two wavelengths ran side by side (WAVELENGTHS_AT_ONCE); the second alone is the same.
    let mut alone = req.clone();
    alone.wavelengths_nm = vec![650.0];
    let alone = build_with_options(&alone, &BuildOptions::default(), &|_| {}).unwrap();
    assert_eq!(alone.wavelengths[0].p11, with.wavelengths[1].p11);
    assert_eq!(alone.wavelengths[0].radii, with.wavelengths[1].radii);
}

/// A dense angle grid is served from Chebyshev nodes (fewer than the angles asked for) and the
/// interpolated table is the single sphere's P11 and −P12/P11 at every requested angle to rounding:
/// the largest sphere the builder meets (x = 343 at 550 nm) and a small one, 601 angles 150–180°,
/// with 180° and an angle off the uniform grid.
#[test]
fn dense_angle_grids_are_interpolated_exactly() {
    use glory_optics::polydisperse::{AngleInterpolation, BuildOptions, build_with_options};
    let mut angles: Vec<f64> = (0..601).map(|i| 150.0 + 0.05 * i as f64).collect();
    angles.push(163.3217);
    for r in [30.0, 2.0] {
        let dist = TruncatedDistribution::new(Distribution::mono(r).unwrap(), r, r).unwrap();
        let req = request(dist, vec![550.0], angles.clone(), 1e-3);
        let k = 2.0 * std::f64::consts::PI / 0.55;
        let interp = AngleInterpolation::new(&angles, glory_optics::mie::max_terms(k * r))
            .unwrap()
            .expect("601 angles over 30° need fewer nodes");
        assert!(
            10 * interp.nodes() < 6 * angles.len(),
            "{} nodes",
            interp.nodes()
        );
        let t = build_with_options(&req, &BuildOptions::default(), &|_| {}).unwrap();
        let w = &t.wavelengths[0];
        let s = mie(
            k * r,
            Complex64::new(1.333, 1e-8),
            &AngleSet::from_degrees(&angles).unwrap(),
        )
        .unwrap();
        let csca = s.efficiencies.qsca * std::f64::consts::PI * r * r;
        let peak = (0..angles.len())
            .map(|i| s.s1[i].norm_sqr() + s.s2[i].norm_sqr())
            .fold(0.0, f64::max);
        for (i, angle) in angles.iter().enumerate() {
            let (i1, i2) = (s.s1[i].norm_sqr(), s.s2[i].norm_sqr());
            let p11 = 2.0 * std::f64::consts::PI * (i1 + i2) / (k * k * csca);
            let scale = 2.0 * std::f64::consts::PI * peak / (k * k * csca);
            assert!(
                (w.p11[i] - p11).abs() < 1e-11 * scale,
                "r = {r}: P11 at {angle}°: {} vs {p11}",
                w.p11[i]
            );
            let dolp = (i1 - i2) / (i1 + i2);
            assert!(
                (w.dolp[i] - dolp).abs() * (i1 + i2) < 1e-10 * peak,
                "r = {r}: DoLP at {angle}°: {} vs {dolp}",
                w.dolp[i]
            );
        }
    }
    // A grid whose map would exceed INTERPOLATION_MAX_BYTES is evaluated directly (200 000 angles
    // over 0–180° would need about 1400 nodes: 2.2 GB of weights).
    let huge: Vec<f64> = (0..200_000).map(|i| 180.0 * i as f64 / 199_999.0).collect();
    assert!(AngleInterpolation::new(&huge, 400).unwrap().is_none());
    // A sparse grid is evaluated directly.
    assert!(
        AngleInterpolation::new(&[0.0, 30.0, 90.0, 150.0, 180.0], 400)
            .unwrap()
            .is_none()
    );
}

/// The size-averaged table is smoother in angle than any of its droplets: summed at half the
/// Chebyshev nodes the largest droplet's orders need, in one band (`BuildOptions::sum_nodes`), the
/// glory slice of r_eff 5 µm droplets is the default build's to well within its tolerance, with
/// the same radii and the same error estimate (to rounding); at a tenth of them it is not (the option is for
/// measurements: its interpolation error is not in the estimate).
#[test]
fn the_averaged_table_needs_fewer_angle_nodes_than_its_droplets() {
    use glory_optics::polydisperse::{AngleInterpolation, BuildOptions, build_with_options};
    let dist = Distribution::gamma_eff(5.0, 0.1)
        .unwrap()
        .truncate_default(1e-5)
        .unwrap();
    let (_, r_max) = dist.range();
    let angles: Vec<f64> = (0..601).map(|i| 150.0 + 0.05 * i as f64).collect();
    let req = request(dist, vec![550.0], angles.clone(), 1e-3);
    let x_max = 2.0 * std::f64::consts::PI / 0.55 * r_max;
    let orders = AngleInterpolation::new(&angles, glory_optics::mie::max_terms(x_max))
        .unwrap()
        .unwrap()
        .nodes();
    let default = build_with_options(&req, &BuildOptions::default(), &|_| {}).unwrap();
    let worst = |nodes: usize| {
        let options = BuildOptions {
            sum_nodes: Some(nodes),
            ..BuildOptions::default()
        };
        let t = build_with_options(&req, &options, &|_| {}).unwrap();
        let (w, d) = (&t.wavelengths[0], &default.wavelengths[0]);
        let worst = w
            .p11
            .iter()
            .zip(&d.p11)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        (worst, w.radii, w.error_estimate)
    };
    let d = &default.wavelengths[0];
    let (half, radii, estimate) = worst(orders / 2);
    assert!(half < 1e-5, "{} of {orders} nodes: {half:.1e}", orders / 2);
    assert_eq!(radii, d.radii);
    assert!((estimate / d.error_estimate - 1.0).abs() < 1e-9);
    let (tenth, _, _) = worst(orders / 10);
    assert!(
        tenth > 1e-3,
        "{} of {orders} nodes: {tenth:.1e}",
        orders / 10
    );
}

/// The cost estimate's counted parts follow what the build counts: its radii and its (term × angle ×
/// radius) units within a factor of 2 of the build's own, for a slice with a proxy stage, Chebyshev
/// nodes and size bands, for the full sphere, and for a few angles without them, from small
/// droplets to large ones (the service refuses and the CLI shows progress by this estimate, so a
/// model 10× off, as the one for the pre-batch builder had become, refuses tables it could build).
/// The counts stand for the seconds, which move by 2× with the machine's load: the estimate's
/// seconds are the counts at rates measured on a quiet machine (BENCHMARKS.md, *How the builder's
/// cost grows*, compares them with CPU seconds over r_eff 2–50 µm).
#[test]
fn estimate_follows_the_build() {
    let dense: Vec<f64> = (0..301).map(|i| 150.0 + 0.1 * i as f64).collect();
    let sphere: Vec<f64> = (0..361).map(|i| 0.5 * i as f64).collect();
    let cases = [
        (4.0, 0.1, dense.clone(), 1e-3),
        (4.0, 0.1, vec![175.0, 178.0, 180.0], 1e-3),
        (4.0, 0.1, vec![150.0, 165.0, 180.0], 1e-2),
        (4.0, 0.1, sphere, 1e-2),
        (2.0, 0.1, dense.clone(), 1e-2),
        (20.0, 0.02, dense, 1e-2),
    ];
    for (r_eff, v_eff, angles, tol) in cases {
        let dist = Distribution::gamma_eff(r_eff, v_eff)
            .unwrap()
            .truncate_default(1e-5)
            .unwrap();
        let wavelengths = if r_eff > 10.0 {
            vec![650.0]
        } else {
            vec![450.0, 650.0]
        };
        let req = request(dist, wavelengths, angles.clone(), tol);
        let est = req.estimate().unwrap();
        let t = build(&req, &|_| {}).unwrap();
        let radii: f64 = t.wavelengths.iter().map(|w| w.radii as f64).sum();
        let work: f64 = t.wavelengths.iter().map(|w| w.work).sum();
        for (what, e, got) in [
            ("radii", est.radii, radii),
            ("units", est.term_angle_products, work),
        ] {
            assert!(
                (0.5..=2.0).contains(&(e / got)),
                "r_eff {r_eff}, {} angles at {tol}: {what} estimated {e:.3e}, counted {got:.3e}",
                angles.len()
            );
        }
        // Seconds: the counted parts at the measured rates (well under the 55 ns per term and radius
        // of the scalar coefficients alone).
        assert!(est.core_seconds > 0.0 && est.core_seconds < 55e-9 * est.radii * 2e3);
    }
}

/// The reported error estimate bounds the true error over the whole range of droplet sizes the
/// service builds for, r_eff 2–50 µm (2, 5, 10, 25 µm at v_eff 0.1 and 50 µm at 0.02): at tolerance
/// 1e-2, 121 angles over 150–180° (the integrand is roughest near 180°; enough angles for the proxy
/// stage and, below the largest droplets, for size bands on Chebyshev nodes), against a reference at
/// 1e-3 (whose own error its estimate bounds, checked above against 1e-5). At r_eff 10 µm also with
/// the 7- and 21-point Gauss–Kronrod pairs (`BuildOptions::rule`), whose tables the builder can make
/// for measurements.
#[test]
fn error_estimate_holds_from_small_to_large_droplets() {
    let angles: Vec<f64> = (0..121).map(|i| 150.0 + 0.25 * i as f64).collect();
    let cases = [
        (2.0, 0.1, PanelRule::K15),
        (5.0, 0.1, PanelRule::K15),
        (10.0, 0.1, PanelRule::K15),
        (10.0, 0.1, PanelRule::K7),
        (10.0, 0.1, PanelRule::K21),
        (25.0, 0.1, PanelRule::K15),
        (50.0, 0.02, PanelRule::K15),
    ];
    let mut reference = None;
    for (r_eff, v_eff, rule) in cases {
        let dist = Distribution::gamma_eff(r_eff, v_eff)
            .unwrap()
            .truncate_default(1e-5)
            .unwrap();
        // One reference per size, by the default rule.
        if rule == PanelRule::K15 {
            reference = Some(
                build(
                    &request(dist.clone(), vec![550.0], angles.clone(), 1e-3),
                    &|_| {},
                )
                .unwrap(),
            );
        }
        let truth = &reference.as_ref().unwrap().wavelengths[0];
        let options = BuildOptions {
            rule,
            ..BuildOptions::default()
        };
        let req = request(dist, vec![550.0], angles.clone(), 1e-2);
        let t = build_with_options(&req, &options, &|_| {}).unwrap();
        let w = &t.wavelengths[0];
        assert!(
            w.error_estimate <= 1e-2,
            "r_eff {r_eff}, {rule:?}: estimate {}",
            w.error_estimate
        );
        assert!(w.p11.iter().all(|p| p.is_finite() && *p > 0.0));
        let worst = w
            .p11
            .iter()
            .zip(&truth.p11)
            .map(|(a, b)| (a - b).abs() / b)
            .fold(0.0, f64::max);
        assert!(
            worst <= w.error_estimate + truth.error_estimate,
            "r_eff {r_eff}, {rule:?}: true error {worst:e} > estimate {:e} (+ the reference's {:e})",
            w.error_estimate,
            truth.error_estimate
        );
    }
}
