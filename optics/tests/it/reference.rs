//! Every published case in shared/reference/mie_reference.json (Wiscombe's MIEV0 suite, Du 2004,
//! Bohren & Huffman Appendix A, Wiscombe 1996 Table 3), reproduced within the tolerance the file states
//! for it. The file is already in our convention (m = n + iκ, Bohren & Huffman amplitudes). Skipped
//! (one line) where shared/ is missing, failed instead under `GLORY_REQUIRE_ALL=1`.

use glory_optics::mie::{AngleSet, mie};
use num_complex::Complex64;
use serde_json::Value;

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn complex_list(v: &Value) -> Vec<Complex64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| Complex64::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

#[test]
fn every_published_case_within_its_tolerance() {
    let Some(shared) = glory_testkit::shared_dir() else {
        return;
    };
    let path = shared.join("reference/mie_reference.json");
    let text = std::fs::read_to_string(&path).expect("read mie_reference.json");
    let doc: Value = serde_json::from_str(&text).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 50, "expected the full reference set");
    let mut failures = Vec::new();
    let mut checked = 0;
    for case in cases {
        let id = case["id"].as_str().unwrap();
        let x = case["x"].as_f64().unwrap();
        let m = Complex64::new(
            case["m_re"].as_f64().unwrap(),
            case["m_im"].as_f64().unwrap(),
        );
        let tol_q = case["tol_q"].as_f64().unwrap();
        let tol_s = case["tol_s"].as_f64().unwrap_or(0.0);
        let tol_back = case.get("tol_back").and_then(num);
        let angles: Vec<f64> = case
            .get("angles_deg")
            .and_then(|a| a.as_array())
            .map(|a| a.iter().map(|v| v.as_f64().unwrap()).collect())
            .unwrap_or_else(|| vec![0.0]);
        let set = AngleSet::from_degrees(&angles).unwrap();
        let r = mie(x, m, &set).unwrap();
        let e = r.efficiencies;
        let mut check = |what: &str, got: f64, want: Option<f64>, tol: f64| {
            if let Some(want) = want {
                checked += 1;
                let rel = (got - want).abs() / want.abs();
                if rel > tol {
                    failures.push(format!(
                        "{id} {what}: got {got:e}, want {want:e}, rel {rel:.2e} > {tol:e}"
                    ));
                }
            }
        };
        check("qext", e.qext, case.get("qext").and_then(num), tol_q);
        check("qsca", e.qsca, case.get("qsca").and_then(num), tol_q);
        check("g", e.g, case.get("g").and_then(num), tol_q);
        check(
            "qback",
            e.qback,
            case.get("qback").and_then(num),
            tol_back.unwrap_or(tol_q),
        );
        if let (Some(s1), Some(s2)) = (case.get("s1"), case.get("s2")) {
            let (s1, s2) = (complex_list(s1), complex_list(s2));
            let scale = s1.iter().chain(&s2).map(|s| s.norm()).fold(0.0, f64::max);
            for (k, &a) in angles.iter().enumerate() {
                let tol = if a == 180.0 {
                    tol_back.unwrap_or(tol_s)
                } else {
                    tol_s
                };
                for (name, got, want) in [("s1", r.s1[k], s1[k]), ("s2", r.s2[k], s2[k])] {
                    checked += 1;
                    let err = (got - want).norm() / scale;
                    if err > tol {
                        failures.push(format!(
                            "{id} {name}({a}°): got {got}, want {want}, err {err:.2e} > {tol:e}"
                        ));
                    }
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {checked} checks failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(checked > 500, "only {checked} values checked");
}
