//! glory's engine against scatrs 0.3.0, an independent Lorenz–Mie code validated against
//! arbitrary-precision values, over scatrs' validated domain (x ≤ 2e4). Neither is ground truth (the
//! published cases in `reference.rs` are); agreement of two independent codes to ~1e-9 is the check
//! that neither has a convention or recurrence error in between the published points.

use glory_optics::mie::{AngleSet, mie};
use num_complex::Complex64;
use proptest::prelude::*;

proptest! {
    #![proptest_config(crate::proptest_config(200))]
    #[test]
    fn agrees_with_scatrs(lx in (1e-3f64).ln()..(2e4f64).ln(), re in 1.05f64..3.0, lk in (1e-8f64).ln()..(3.0f64).ln()) {
        let (x, m) = (lx.exp(), Complex64::new(re, lk.exp()));
        let deg = [0.0, 15.0, 60.0, 90.0, 135.0, 170.0, 178.5, 180.0];
        let ours = mie(x, m, &AngleSet::from_degrees(&deg).unwrap()).unwrap();
        let mut ws = scatrs::mie::Mie::<f64>::new();
        let sol = ws.compute(x, m, &scatrs::mie::MieOptions::new()).unwrap();
        let q = sol.efficiencies();
        let mu: Vec<f64> = deg.iter().map(|d: &f64| d.to_radians().cos()).collect();
        let (mut s1, mut s2) = (vec![Complex64::default(); mu.len()], vec![Complex64::default(); mu.len()]);
        sol.amplitudes(&mu, scatrs::mie::AmplitudeBuffers { s1: &mut s1, s2: &mut s2 }).unwrap();
        let e = ours.efficiencies;
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
        prop_assert!(rel(e.qext, q.q_ext) < 1e-9, "Qext {} vs {}", e.qext, q.q_ext);
        prop_assert!(rel(e.qsca, q.q_sca) < 1e-9, "Qsca {} vs {}", e.qsca, q.q_sca);
        prop_assert!(rel(e.qback, q.q_back) < 1e-7, "Qback {} vs {}", e.qback, q.q_back);
        prop_assert!((e.g - q.g).abs() < 1e-9, "g {} vs {}", e.g, q.g);
        let scale = ours.s1[0].norm();
        for k in 0..deg.len() {
            // cos(θ) from to_radians differs from our exact-at-the-poles cosine by an ulp, which moves
            // S by up to x·|dS/dθ|·1e-16; allow for it.
            let tol = 1e-9 * scale + 1e-13 * x * scale;
            prop_assert!((ours.s1[k] - s1[k]).norm() < tol, "S1({}°) {} vs {}", deg[k], ours.s1[k], s1[k]);
            prop_assert!((ours.s2[k] - s2[k]).norm() < tol, "S2({}°) {} vs {}", deg[k], ours.s2[k], s2[k]);
        }
    }
}
