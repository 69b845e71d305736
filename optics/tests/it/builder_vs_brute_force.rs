//! The table builder against an independent brute-force size average: miepython (pinned in
//! scripts/requirements-test.txt) evaluated at thousands of uniform radii by
//! `builder_vs_brute_force.py`, on a case small enough for CI (narrow gamma, r_eff = 2 µm,
//! v_eff = 0.02, truncated to 1.2–2.9 µm, m = 1.333, λ = 550 nm, so x = 14–33).
//!
//! The script also averages with half the radii; the difference says how well the brute force
//! resolves the integral (here ~1e-7), and the builder must agree with it to its tolerance plus that.
//! The interpreter is one that imports miepython and numpy (`glory_testkit::python`:
//! `GLORY_PYTHON`, else the venv of `scripts/test.sh`, else `python3`); without one the test is
//! skipped with one line, or fails under `GLORY_REQUIRE_ALL=1`. A script that fails, or a
//! disagreement, always fails.

use glory_optics::distribution::{Distribution, TruncatedDistribution};
use glory_optics::polydisperse::{INITIAL_PANEL_DX, IndexModel, TableRequest, build};
use num_complex::Complex64;
use serde_json::{Value, json};

const ANGLES: [f64; 6] = [150.0, 170.0, 175.0, 178.0, 179.5, 180.0];

fn brute_force() -> Option<Value> {
    let request = json!({
        "wavelength_nm": 550.0,
        "m": 1.333,
        "r_eff_um": 2.0,
        "v_eff": 0.02,
        "r_min_um": 1.2,
        "r_max_um": 2.9,
        "angles_deg": ANGLES,
        "radii": 6000,
    });
    let python = glory_testkit::python(&["miepython", "numpy"])?;
    let dir = std::env::temp_dir().join(format!("glory-brute-force-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_path = dir.join("brute_force.json");
    let script = crate::python_script("builder_vs_brute_force.py");
    let out = out_path.to_str().expect("a UTF-8 temporary path");
    let run = glory_testkit::run_python_json(&python, &script, &request, &[out]);
    // The interpreter imports miepython (checked above): any exit but 0 is a failure.
    assert!(
        run.status == Some(0),
        "the brute-force script failed under {} (status {:?}): {}",
        python.display(),
        run.status,
        run.stderr
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    Some(v)
}

fn table(tol: f64) -> glory_optics::polydisperse::WavelengthResult {
    let req = TableRequest {
        distribution: TruncatedDistribution::new(
            Distribution::gamma_eff(2.0, 0.02).unwrap(),
            1.2,
            2.9,
        )
        .unwrap(),
        wavelengths_nm: vec![550.0],
        index: IndexModel::Constant(Complex64::new(1.333, 0.0)),
        medium_index: 1.0,
        angles_deg: ANGLES.to_vec(),
        tolerance: tol,
        max_panels: 100_000,
        initial_panel_dx: INITIAL_PANEL_DX,
    };
    build(&req, &|_| {}).unwrap().wavelengths.remove(0)
}

fn floats(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} missing"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn builder_matches_a_brute_force_miepython_average() {
    let Some(bf) = brute_force() else { return };
    let p11 = floats(&bf, "p11");
    let p11_half = floats(&bf, "p11_half");
    let csca = bf["csca_um2"].as_f64().unwrap();
    let csca_half = bf["csca_um2_half"].as_f64().unwrap();
    // What the brute force resolves: its change from half the radii, at each angle.
    let resolved: Vec<f64> = p11
        .iter()
        .zip(&p11_half)
        .map(|(a, b)| ((a - b) / a).abs())
        .collect();
    let resolved_csca = ((csca - csca_half) / csca).abs();
    eprintln!(
        "miepython {}: brute-force resolution {resolved:?}",
        bf["miepython"]
    );
    assert!(
        resolved.iter().all(|&r| r < 1e-5),
        "the brute force is not converged: {resolved:?}"
    );
    for tol in [1e-3, 1e-5] {
        let w = table(tol);
        let csca_err = ((w.csca_um2 - csca) / csca).abs();
        assert!(
            csca_err <= tol + 2.0 * resolved_csca,
            "tol {tol}: C_sca {} vs brute force {csca} ({csca_err:.1e})",
            w.csca_um2
        );
        for (i, angle) in ANGLES.iter().enumerate() {
            let err = ((w.p11[i] - p11[i]) / p11[i]).abs();
            eprintln!(
                "tol {tol:e}: P11({angle}°) {} vs {} ({err:.1e})",
                w.p11[i], p11[i]
            );
            assert!(
                err <= tol + 2.0 * resolved[i],
                "tol {tol}: P11({angle}°) = {} vs brute force {} ({err:.1e})",
                w.p11[i],
                p11[i]
            );
            // Its own estimate bounds the error too.
            assert!(
                err <= w.error_estimate + 2.0 * resolved[i],
                "estimate at {angle}°"
            );
        }
    }
}
