//! Another language reads what Rust writes: `tests/read_with_python.py` implements SPEC.md with
//! Python's `msgpack` and `zstandard` packages. It checks a table against a JSON side file, and it
//! classifies every corrupted variant of the other modules as glory does.
//!
//! The interpreter is found by `glory_testkit::python`: without one that imports both packages the
//! test skips with one line, and fails under `GLORY_REQUIRE_ALL=1`.

use std::path::PathBuf;
use std::process::Command;

use glory_format::canonical::format_number;
use glory_format::{
    DistributionSpec, EncodeOptions, LogNormalMode, MixtureComponent, Precision, Table, decode,
    encode, synthetic,
};

use crate::common::class_of;
use serde_json::json;

/// A synthetic table whose key exercises the canonical rules: a nested mixture with unsorted,
/// unnormalised weights, log-normal modes and a non-ASCII, quoted engine version.
fn table(precision: Precision) -> Table {
    let mut t = synthetic::table(7, 37, precision);
    t.key.distribution = DistributionSpec::Mixture {
        components: vec![
            MixtureComponent {
                weight: 3.0,
                distribution: DistributionSpec::LogNormal {
                    modes: vec![
                        LogNormalMode {
                            weight: 2.0,
                            rg_um: 8.0,
                            sigma_g: 1.3,
                        },
                        LogNormalMode {
                            weight: 1.0,
                            rg_um: 2.5,
                            sigma_g: 1.6,
                        },
                    ],
                    rmin_um: 0.1,
                    rmax_um: 50.0,
                },
            },
            MixtureComponent {
                weight: 1.0,
                distribution: DistributionSpec::Mono { r_um: 12.5 },
            },
            MixtureComponent {
                weight: 0.5,
                distribution: DistributionSpec::Gamma {
                    reff_um: 6.0,
                    veff: 0.15,
                    rmin_um: 0.2,
                    rmax_um: 40.0,
                },
            },
        ],
    };
    t.key.engine_version = "synthétique \"1\"\\x".into();
    t.id = t.key.id();
    t
}

#[test]
fn python_reads_what_rust_writes() {
    let Some(py) = glory_testkit::python(&["msgpack", "zstandard"]) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("glory-format-python-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/read_with_python.py");
    let cases = [
        0.1 + 0.2,
        -0.0,
        1234567890125.0,
        9.999999999995e-7,
        5e-324,
        1e300,
        -123.456,
        2.0f64.sqrt(),
    ];
    for precision in [Precision::F32, Precision::F64] {
        let t = table(precision);
        let stored = t.narrowed();
        let file = dir.join(format!("table-{}.glorylut", precision.as_str()));
        std::fs::write(&file, encode(&t, &EncodeOptions::default()).unwrap()).unwrap();
        let na = t.n_angles();
        let rows = |a: &[f64]| a.chunks(na).map(|r| r.to_vec()).collect::<Vec<_>>();
        let expected = json!({
            "precision": precision.as_str(),
            "id": t.id.as_str(),
            "canonical_key": String::from_utf8(t.key.canonical_bytes()).unwrap(),
            "wavelengths_nm": stored.wavelengths_nm,
            "angles_deg": stored.angles_deg,
            "cext_um2": stored.cext_um2,
            "csca_um2": stored.csca_um2,
            "cabs_um2": stored.cabs_um2,
            "ssa": stored.ssa,
            "g": stored.g,
            "cback_um2_sr": stored.cback_um2_sr,
            "p11": stored.p11,
            "dolp": stored.dolp,
            "p11_rows": rows(&stored.p11),
            "dolp_rows": rows(&stored.dolp),
            "moments": stored.moments,
            "tolerance": stored.tolerance,
            "error_estimate": stored.error_estimate,
            "number_cases": cases.iter().map(|&x| json!([x, format_number(x)])).collect::<Vec<_>>(),
            "backscatter_holds": stored.check_backscatter().is_ok(),
        });
        let json_path = dir.join(format!("expected-{}.json", precision.as_str()));
        std::fs::write(&json_path, serde_json::to_vec(&expected).unwrap()).unwrap();
        let out = Command::new(&py)
            .arg(&script)
            .arg(&file)
            .arg(&json_path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{precision:?}: python reader failed:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        eprint!("{}", String::from_utf8_lossy(&out.stdout));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every corrupted variant that the other modules list, classified by the Python reader as
/// glory classifies it (glory's own class is checked against SPEC.md by each module).
#[test]
fn python_classifies_every_variant_as_glory_does() {
    let Some(py) = glory_testkit::python(&["msgpack", "zstandard"]) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("glory-format-variants-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let lists = [
        ("container", crate::container::variants()),
        ("framing", crate::framing::variants()),
        ("body_rules", crate::body_rules::variants()),
        ("key_rules", crate::key_rules::variants()),
        ("negative_zero", crate::negative_zero::variants()),
        ("grids", crate::grids::variants()),
        ("definitions", crate::definitions::variants()),
    ];
    let mut glory = std::collections::BTreeMap::new();
    for (module, variants) in &lists {
        for (i, v) in variants.iter().enumerate() {
            let file = format!("{module}-{i:03}.glorylut");
            std::fs::write(dir.join(&file), &v.bytes).unwrap();
            glory.insert(file, (v.name.clone(), class_of(&decode(&v.bytes))));
        }
    }
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/read_with_python.py");
    let out = Command::new(&py)
        .arg(&script)
        .arg("--classify")
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "python reader failed:\n{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut wrong = Vec::new();
    let mut seen = 0;
    for line in stdout.lines() {
        let mut parts = line.splitn(3, '\t');
        let (file, class, reason) = (
            parts.next().unwrap(),
            parts.next().unwrap_or(""),
            parts.next().unwrap_or(""),
        );
        let (name, want) = &glory[file];
        seen += 1;
        if class != want {
            wrong.push(format!(
                "{file} ({name}): glory {want}, python {class} ({reason})"
            ));
        }
    }
    assert_eq!(
        seen,
        glory.len(),
        "python classified {seen} of {} files",
        glory.len()
    );
    assert!(
        wrong.is_empty(),
        "{} disagreements:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
    eprintln!("read_with_python.py: {seen} variants, every one classified as glory does");
    let _ = std::fs::remove_dir_all(&dir);
}
