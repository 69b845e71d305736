//! `glory lut build` and `glory lut inspect`: the command-line contract.

use crate::glory;

#[test]
fn build_then_inspect_round_trips_the_table() {
    let dir = std::env::temp_dir().join(format!("glory-cli-lut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("t.glorylut");
    let o = glory(&[
        "lut",
        "build",
        "--distribution",
        "gamma:reff_um=4,veff=0.05",
        "--wavelengths-nm",
        "450,550,650",
        "--angles-deg",
        "175:180:11",
        "--index",
        "water",
        "--temperature-c",
        "5",
        "--tolerance",
        "1e-3",
        "--precision",
        "f64",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let id = String::from_utf8(o.stdout)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(id.len(), 64);
    let o = glory(&["lut", "inspect", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["id"], id.as_str());
    for key in [
        "key",
        "wavelengths_nm",
        "angles_deg",
        "cext_um2",
        "csca_um2",
        "ssa",
        "g",
        "p11",
        "tolerance",
        "error_estimate",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["p11"].as_array().unwrap().len(), 3);
    assert_eq!(v["p11"][0].as_array().unwrap().len(), 11);
    assert_eq!(v["key"]["index"]["temperature_c"], 5.0);
    let err = v["error_estimate"].as_f64().unwrap();
    assert!(err > 0.0 && err <= 1e-3, "{err}");
    // The decoded table is the one written: its id is its key's hash.
    let t = glory_format::decode(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(t.key.id().as_str(), id);
    // Water at 5 °C, 550 nm, r_eff = 4 µm: extinction ≈ 2 × geometric cross-section.
    let cext = v["cext_um2"][1].as_f64().unwrap();
    let geo = t.moments.mean_area_um2;
    assert!((cext / geo - 2.0).abs() < 0.25, "Qext = {}", cext / geo);
    // The readable view names the id too.
    let o = glory(&["lut", "inspect", out.to_str().unwrap()]);
    assert!(String::from_utf8(o.stdout).unwrap().contains(&id));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_requests_fail_with_one_line() {
    for args in [
        &[
            "lut",
            "build",
            "--distribution",
            "gamma:reff_um=4",
            "--wavelengths-nm",
            "550",
            "--angles-deg",
            "180",
            "--out",
            "/tmp/never",
        ][..],
        &[
            "lut",
            "build",
            "--distribution",
            "gamma:reff_um=4,veff=0.05",
            "--wavelengths-nm",
            "5000",
            "--angles-deg",
            "180",
            "--out",
            "/tmp/never",
        ],
        &[
            "lut",
            "build",
            "--distribution",
            "gamma:reff_um=4,veff=0.05",
            "--wavelengths-nm",
            "550",
            "--angles-deg",
            "180",
            "--tolerance",
            "0",
            "--out",
            "/tmp/never",
        ],
        &[
            "lut",
            "build",
            "--distribution",
            "preset:unobtainium",
            "--wavelengths-nm",
            "550",
            "--angles-deg",
            "180",
            "--out",
            "/tmp/never",
        ],
        &[
            "lut",
            "build",
            "--distribution",
            "gamma:reff_um=4,veff=0.05",
            "--wavelengths-nm",
            "550",
            "--angles-deg",
            "180",
            "--out",
            "/nonexistent-dir/x.glorylut",
        ],
        &["lut", "inspect", "/nonexistent-file"],
        &["lut", "inspect", "Cargo.toml"],
    ] {
        let o = glory(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    assert!(!std::path::Path::new("/tmp/never").exists());
}
