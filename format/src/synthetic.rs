//! Deterministic synthetic tables for tests, benchmarks, the golden file and the fuzz corpus.
//!
//! **Not physics.** The values have the shapes of a fog table (a forward peak, ripples whose
//! frequency scales with 1/λ, a glory bump at 180°, cross-sections near 2πr²) so that sizes,
//! compression ratios and f32 errors measured on them are representative, but they are made up.

use std::f64::consts::PI;

use crate::key::{DistributionSpec, IndexModel, Precision, TableKey};
use crate::table::{Moments, Table};

/// A key for `nw` wavelengths evenly spaced over 400..=800 nm and `na` angles over 0..=180°.
pub fn key(nw: usize, na: usize, precision: Precision) -> TableKey {
    // `n` points from `a` to `b`, or the one point `single` when n is 1.
    let grid = |a: f64, b: f64, n: usize, single: f64| {
        if n == 1 {
            vec![single]
        } else {
            crate::Grid::Range {
                start: a,
                stop: b,
                count: n,
            }
            .expand()
        }
    };
    TableKey {
        distribution: DistributionSpec::Gamma {
            reff_um: 10.0,
            veff: 0.1,
            rmin_um: 0.5,
            rmax_um: 60.0,
        },
        wavelengths_nm: grid(400.0, 800.0, nw, 550.0),
        index: IndexModel::Water {
            temperature_c: 10.0,
        },
        medium_index: 1.0,
        angles_deg: grid(0.0, 180.0, na, 180.0),
        tolerance: 1e-6,
        precision,
        engine_version: "synthetic 1".to_string(),
    }
}

/// The phase-function shape before normalisation.
fn p11_shape(wavelength_nm: f64, angle_deg: f64) -> f64 {
    let th = angle_deg.to_radians();
    let g = 0.85;
    let hg = (1.0 - g * g) / (1.0 + g * g - 2.0 * g * th.cos()).powf(1.5);
    let ripple = 1.0 + 0.15 * (th * 80.0 * 550.0 / wavelength_nm).sin() * (0.3 + th / PI);
    let glory = 3.0 * (-((180.0 - angle_deg) / 1.5).powi(2)).exp();
    hg * ripple + glory
}

/// A table of `nw` × `na` with the shapes described in the module docs. When the angle grid
/// spans 0..=180°, each P11 row is normalised (trapezoid in θ) so that ∫ P11 dΩ = 4π.
pub fn table(nw: usize, na: usize, precision: Precision) -> Table {
    let key = key(nw, na, precision);
    let wl = key.wavelengths_nm.clone();
    let an = key.angles_deg.clone();
    let mut p11 = Vec::with_capacity(nw * na);
    let mut dolp = Vec::with_capacity(nw * na);
    for &w in &wl {
        let row: Vec<f64> = an.iter().map(|&a| p11_shape(w, a)).collect();
        let norm = if na > 1 && an[0] == 0.0 && an[na - 1] == 180.0 {
            // 2π ∫ P sinθ dθ by the trapezoid rule; scale so that it is 4π.
            let mut s = 0.0;
            for j in 1..na {
                let (a0, a1) = (an[j - 1].to_radians(), an[j].to_radians());
                s += 0.5 * (row[j - 1] * a0.sin() + row[j] * a1.sin()) * (a1 - a0);
            }
            2.0 / s
        } else {
            1.0
        };
        p11.extend(row.iter().map(|p| p * norm));
        dolp.extend(an.iter().map(|&a| {
            let th = a.to_radians();
            0.4 * th.sin().powi(2) * (th * 30.0 * 550.0 / w).cos() / (1.0 + th.cos().powi(2))
        }));
    }
    let cext: Vec<f64> = wl
        .iter()
        .map(|&w| 2.0 * PI * 100.0 * (1.0 + 0.05 * (w / 13.0).sin()))
        .collect();
    let ssa: Vec<f64> = wl
        .iter()
        .map(|&w| 1.0 - 1e-6 * (w / 400.0).powi(4))
        .collect();
    let csca: Vec<f64> = cext.iter().zip(&ssa).map(|(c, s)| c * s).collect();
    let cabs: Vec<f64> = cext.iter().zip(&csca).map(|(e, s)| e - s).collect();
    let g: Vec<f64> = wl.iter().map(|&w| 0.85 + 0.01 * (w / 17.0).sin()).collect();
    let cback: Vec<f64> = (0..nw)
        .map(|i| csca[i] * p11[i * na + na - 1] / (4.0 * PI))
        .collect();
    Table {
        id: key.id(),
        wavelengths_nm: wl,
        angles_deg: an,
        cext_um2: cext,
        csca_um2: csca,
        cabs_um2: cabs,
        ssa,
        g,
        cback_um2_sr: cback,
        p11,
        dolp,
        moments: Moments {
            mean_radius_um: 8.5,
            reff_um: 10.0,
            veff: 0.1,
            mean_area_um2: PI * 81.0,
            volume_um3: 4.0 / 3.0 * PI * 810.0,
            water_mass_g: Some(4.0 / 3.0 * PI * 810.0 * 1e-12),
        },
        tolerance: key.tolerance,
        error_estimate: 3e-7,
        precision,
        key,
    }
}
