//! `glory mie`: the command-line contract (JSON shape, full precision, errors as one line and exit 2).

use crate::glory;

#[test]
fn json_has_the_contract_shape_and_round_trips_the_engine() {
    let out = glory(&[
        "mie",
        "--x",
        "1000",
        "--m",
        "1.333+1e-8i",
        "--angles-deg",
        "0:180:7",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "x",
        "m",
        "terms",
        "qext",
        "qsca",
        "qabs",
        "qback",
        "g",
        "angles_deg",
        "s1",
        "s2",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["angles_deg"].as_array().unwrap().len(), 7);
    assert_eq!(v["s1"].as_array().unwrap().len(), 7);
    assert_eq!(v["m"][1].as_f64().unwrap(), 1e-8);
    // Full precision: the printed numbers are the engine's numbers, bit for bit.
    let angles = glory_optics::mie::AngleSet::linspace_deg(0.0, 180.0, 7).unwrap();
    let r =
        glory_optics::mie::mie(1000.0, num_complex::Complex64::new(1.333, 1e-8), &angles).unwrap();
    assert_eq!(v["qext"].as_f64().unwrap(), r.efficiencies.qext);
    assert_eq!(v["qback"].as_f64().unwrap(), r.efficiencies.qback);
    assert_eq!(v["terms"].as_u64().unwrap() as usize, r.terms);
    assert_eq!(v["s2"][3][1].as_f64().unwrap(), r.s2[3].im);
}

#[test]
fn radius_and_wavelength_replace_x() {
    let out = glory(&[
        "mie",
        "--radius-um",
        "10",
        "--wavelength-nm",
        "550",
        "--medium-index",
        "1.00028",
        "--m",
        "1.333",
        "--angles-deg",
        "180",
        "--json",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let x = 2.0 * std::f64::consts::PI * 10_000.0 * 1.00028 / 550.0;
    assert!((v["x"].as_f64().unwrap() - x).abs() < 1e-12 * x);
}

#[test]
fn readable_table_without_json() {
    let out = glory(&[
        "mie",
        "--x",
        "10",
        "--m",
        "1.5+0.1i",
        "--angles-deg",
        "0,90,180",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Qext = 2.45979"), "{text}");
    assert_eq!(
        text.lines()
            .filter(|l| l.trim_start().starts_with("180.0000"))
            .count(),
        1
    );
}

#[test]
fn bad_input_is_one_line_and_exit_code_two() {
    for args in [
        &["mie", "--x", "0", "--m", "1.5"][..],
        &["mie", "--x", "2e5", "--m", "1.5"],
        &["mie", "--x", "1", "--m", "1.5-0.1i"],
        &["mie", "--x", "1", "--m", "nonsense"],
        &["mie", "--x", "1", "--m", "1.5", "--angles-deg", "0:200:3"],
        &["mie", "--x", "1", "--m", "1.5", "--angles-deg", "0:1"],
        &["mie", "--m", "1.5"],
        &[
            "mie",
            "--x",
            "1",
            "--radius-um",
            "1",
            "--wavelength-nm",
            "500",
            "--m",
            "1.5",
        ],
        &["mie", "--x", "1", "--m", "1.5", "--no-such-flag"],
        &["mie", "--x", "NaN", "--m", "1.5"],
    ] {
        let out = glory(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("glory: "), "{err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn help_explains_the_command() {
    let out = glory(&["mie", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["--radius-um", "--angles-deg", "START:STOP:COUNT", "κ ≥ 0"] {
        assert!(text.contains(needle), "help lacks {needle}");
    }
}
