//! The libRadtran property file read back by the netCDF library itself (netCDF4-python) and by
//! xarray, and held to the layout `uvspec`'s reader requires (libradtran_check.py).

use glory_export::{libradtran, moments::Options};
use glory_testkit::run_python_json;

use crate::support::{script, table, tmp};

#[test]
fn libradtran_file_reads_back_with_netcdf4_and_xarray() {
    let a = table(4.0, "500,600", "0:180:721", 1e-2);
    let b = table(6.0, "500,600", "0:180:721", 1e-2);
    let bytes = libradtran::export(&[&b, &a], &Options::default()).unwrap();
    assert_eq!(&bytes[..4], b"CDF\x02");
    // A non-equidistant r_eff grid is refused, as uvspec would.
    let c = table(9.0, "500,600", "0:180:721", 1e-2);
    let e = libradtran::export(&[&a, &b, &c], &Options::default()).unwrap_err();
    assert!(e.0.contains("equidistant"), "{e}");
    let Some(py) = glory_testkit::python(&["numpy", "netCDF4", "xarray"]) else {
        return;
    };
    let dir = tmp();
    let path = dir.path().join("wc.glory.mie.cdf");
    std::fs::write(&path, &bytes).unwrap();
    let expect = serde_json::json!({
        "path": path,
        "wavelengths_um": [0.5, 0.6],
        "reff_um": [a.moments.reff_um, b.moments.reff_um],
        "ext": [a.cext_um2.iter().map(|c| 1000.0 * c / a.moments.volume_um3).collect::<Vec<_>>(),
                b.cext_um2.iter().map(|c| 1000.0 * c / b.moments.volume_um3).collect::<Vec<_>>()],
        "ssa": [a.ssa, b.ssa],
        "g": [a.g, b.g],
    });
    let run = run_python_json(&py, &script("libradtran_check.py"), &expect, &[]);
    eprintln!("{}{}", run.stdout, run.stderr);
    assert_eq!(run.status, Some(0), "the netCDF check failed");
}
