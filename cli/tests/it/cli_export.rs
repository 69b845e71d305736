//! `glory lut export`: every format written from a built table, and bad requests refused in one
//! line with exit code 2.

use crate::glory;

fn build(dir: &std::path::Path, name: &str, reff: f64, wl: &str, angles: &str) -> String {
    let out = dir.join(name);
    let o = glory(&[
        "lut",
        "build",
        "--distribution",
        &format!("gamma:reff_um={reff},veff=0.1"),
        "--wavelengths-nm",
        wl,
        "--angles-deg",
        angles,
        "--tolerance",
        "1e-2",
        "--no-cache",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.to_str().unwrap().to_string()
}

#[test]
fn lut_export_writes_every_format_and_refuses_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sphere = build(d, "s.glorylut", 4.0, "450,550,650", "0:180:721");
    let slice = build(d, "g.glorylut", 4.0, "400:700:7", "170:180:51");
    let slice2 = build(d, "g2.glorylut", 8.0, "400:700:7", "170:180:51");
    let out = |n: &str| d.join(n).to_str().unwrap().to_string();
    for (to, file, name) in [
        ("legendre", &sphere, "m.json"),
        ("libradtran", &sphere, "wc.cdf"),
        ("mitsuba-xml", &sphere, "media.xml"),
        ("mitsuba-dict", &sphere, "media.py"),
        ("exr", &slice, "glory.exr"),
    ] {
        let o = glory(&["lut", "export", file, "--to", to, "-o", &out(name)]);
        assert!(
            o.status.success(),
            "{to}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(std::fs::metadata(out(name)).unwrap().len() > 100, "{to}");
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out("m.json")).unwrap()).unwrap();
    assert_eq!(m["streams"], 16);
    assert_eq!(m["wavelengths"].as_array().unwrap().len(), 3);
    assert_eq!(&std::fs::read(out("wc.cdf")).unwrap()[..4], b"CDF\x02");
    let o = glory(&[
        "lut",
        "export",
        &slice,
        &slice2,
        "--to",
        "exr-atlas",
        "-o",
        &out("atlas.exr"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Refusals: one line on stderr, exit code 2, nothing written.
    let refused = out("refused");
    for (args, says) in [
        (vec![&slice as &str, "--to", "legendre"], "whole sphere"),
        (vec![&sphere, "--to", "pdf"], "allowed legendre"),
        (vec![&sphere, "--to", "legendre", "--streams", "7"], "even"),
        (vec![&sphere, &slice, "--to", "legendre"], "takes one table"),
        (
            vec![&slice, "--to", "exr", "--sun", "blackbody:9"],
            "blackbody:T",
        ),
        (
            vec![&slice, "--to", "exr", "--angles-deg", "160:180:10"],
            "outside",
        ),
    ] {
        let mut a = vec!["lut", "export"];
        a.extend(args);
        a.extend(["-o", &refused]);
        let o = glory(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{a:?}: {err}");
        assert!(err.contains(says), "{a:?}: {err}");
        assert!(!d.join("refused").exists());
    }
}

/// `glory lut build --family-reff-um`: the members are ordinary tables in the cache, so a single
/// request for one of them is answered from it; the manifest lists them.
#[test]
fn lut_build_family_shares_members_with_single_requests() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let fam = dir.path().join("fam");
    let common = [
        "--wavelengths-nm",
        "550",
        "--angles-deg",
        "170:180:11",
        "--tolerance",
        "1e-2",
        "--cache-dir",
        cache.to_str().unwrap(),
    ];
    let mut a = vec![
        "lut",
        "build",
        "--family-reff-um",
        "4:6",
        "--family-veff",
        "0.1",
    ];
    a.extend(common);
    a.extend(["-o", fam.to_str().unwrap()]);
    let o = glory(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fam.join("family.json")).unwrap()).unwrap();
    let row = &m["rows"][0];
    let reffs = row["reff_um"].as_array().unwrap();
    assert!(reffs.len() >= 3);
    let r = reffs[1].as_f64().unwrap();
    let id = row["member_ids"][1].as_str().unwrap();
    assert!(fam.join(format!("{id}.glorylut")).exists());
    let single = dir.path().join("single.glorylut");
    let dist = format!("gamma:reff_um={r},veff=0.1");
    let mut a = vec!["lut", "build", "--distribution", &dist];
    a.extend(common);
    a.extend(["-o", single.to_str().unwrap()]);
    let o = glory(&a);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    assert!(text.starts_with(id), "{text}");
    assert!(text.contains("from the cache"), "{text}");
    // A bad range: one line, exit code 2, naming the flag.
    let o = glory(&[
        "lut",
        "build",
        "--family-reff-um",
        "6:4",
        "--wavelengths-nm",
        "550",
        "--angles-deg",
        "170:180:11",
        "-o",
        fam.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--family-reff-um"));
}
