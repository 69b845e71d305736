//! The table builder against an independent code: scatrs' adaptive ensemble average over the same
//! gamma distribution (its own automatic range; ours truncated where the tails carry < 1e-7), for a
//! narrow population of small droplets where both converge quickly.

use glory_optics::distribution::Distribution;
use glory_optics::polydisperse::{INITIAL_PANEL_DX, IndexModel, TableRequest, build};
use num_complex::Complex64;

#[test]
fn size_averaged_p11_agrees_with_scatrs_ensemble() {
    let angles: Vec<f64> = (0..21).map(|i| 160.0 + i as f64).collect();
    let m = Complex64::new(1.333, 1e-8);
    let req = TableRequest {
        distribution: Distribution::gamma_eff(2.0, 0.05)
            .unwrap()
            .truncate_default(1e-7)
            .unwrap(),
        wavelengths_nm: vec![600.0],
        index: IndexModel::Constant(m),
        medium_index: 1.0,
        angles_deg: angles.clone(),
        tolerance: 1e-4,
        max_panels: 100_000,
        initial_panel_dx: INITIAL_PANEL_DX,
    };
    let ours = &build(&req, &|_| {}).unwrap().wavelengths[0];

    use scatrs::ensemble::{EnsembleOptions, SizeDistribution, compute};
    let mu: Vec<f64> = angles.iter().map(|d| d.to_radians().cos()).collect();
    let dist = SizeDistribution::Gamma {
        effective_radius: 2.0,
        effective_variance: 0.05,
    };
    let opts = EnsembleOptions::new().with_rtol(1e-7).with_mu(mu);
    let theirs = &compute(&dist, &[0.6], &[m], &opts).unwrap()[0];
    let f11 = &theirs.values.phase.as_ref().unwrap().f11;
    let worst = ours
        .p11
        .iter()
        .zip(f11)
        .map(|(a, b)| (a - b).abs() / b)
        .fold(0.0, f64::max);
    eprintln!("max relative P11 difference: {worst:e}");
    // Our tolerance is 1e-4; scatrs at rtol 1e-7 is far tighter on this narrow, small-droplet case.
    assert!(worst < 2e-4, "P11 differs from scatrs by {worst:e}");
    let cext = theirs.values.c_ext;
    assert!(
        (ours.cext_um2 - cext).abs() < 1e-4 * cext,
        "Cext {} vs {cext}",
        ours.cext_um2
    );
    assert!(
        (ours.g - theirs.values.g).abs() < 1e-4,
        "g {} vs {}",
        ours.g,
        theirs.values.g
    );
}
