//! Interpolating a table (format crate, linear in wavelength and angle) against direct computation
//! at off-grid points: the error stays within the linear-interpolation bound h²/8·max|f''| estimated
//! from the table's own second differences, plus the two tables' tolerances.

use glory_request::{StrOr, TableSpec, build, prepare};

fn table(wavelengths: &str, angles: &str) -> glory_format::Table {
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=4,veff=0.05".into()),
        wavelengths_nm: StrOr::Str(wavelengths.into()),
        angles_deg: StrOr::Str(angles.into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(1e-4),
        precision: Some(glory_format::Precision::F64),
    };
    build(&prepare(&spec).unwrap(), &|_| {}).unwrap()
}

#[test]
fn off_grid_values_match_direct_computation_within_the_bound() {
    let t = table("500:600:11", "176:180:41");
    let (nw, na) = (t.wavelengths_nm.len(), t.angles_deg.len());
    // Off-grid points: midway between grid nodes in both directions.
    let wl: Vec<f64> = [2usize, 5, 8]
        .iter()
        .map(|&i| 0.5 * (t.wavelengths_nm[i] + t.wavelengths_nm[i + 1]))
        .collect();
    let an: Vec<f64> = [3usize, 20, 37]
        .iter()
        .map(|&j| 0.5 * (t.angles_deg[j] + t.angles_deg[j + 1]))
        .collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let direct = table(&list(&wl), &list(&an));
    let p = |i: usize, j: usize| t.p11[i * na + j];
    let mut worst_ratio: f64 = 0.0;
    for (a, &l) in wl.iter().enumerate() {
        let i = t.wavelengths_nm.iter().position(|&g| g > l).unwrap() - 1;
        for (b, &th) in an.iter().enumerate() {
            let j = t.angles_deg.iter().position(|&g| g > th).unwrap() - 1;
            let got = t.p11_at(l, th).unwrap();
            let want = direct.p11[a * an.len() + b];
            // |f''| h² from the largest second difference around the cell, in each direction.
            let mut d2w: f64 = 0.0;
            for ii in i.saturating_sub(1)..=(i + 1).min(nw - 2) {
                if ii >= 1 {
                    for jj in [j, j + 1] {
                        d2w = d2w.max((p(ii + 1, jj) - 2.0 * p(ii, jj) + p(ii - 1, jj)).abs());
                    }
                }
            }
            let mut d2a: f64 = 0.0;
            for jj in j.saturating_sub(1)..=(j + 1).min(na - 2) {
                if jj >= 1 {
                    for ii in [i, i + 1] {
                        d2a = d2a.max((p(ii, jj + 1) - 2.0 * p(ii, jj) + p(ii, jj - 1)).abs());
                    }
                }
            }
            let bound = (d2w + d2a) / 8.0 * 2.0 + 2.0 * 1e-4 * want;
            let err = (got - want).abs();
            worst_ratio = worst_ratio.max(err / bound);
            assert!(
                err <= bound,
                "λ={l} θ={th}: interpolated {got}, direct {want}, error {err:e} > bound {bound:e}"
            );
        }
    }
    eprintln!("worst interpolation error / bound = {worst_ratio:.3}");
    // Cross-sections interpolate too.
    let c = t.cext_at(wl[1]).unwrap();
    assert!((c - direct.cext_um2[1]).abs() < 1e-3 * c);
}
