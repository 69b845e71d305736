//! The batched sums against the one-sphere recurrence, in every build this machine runs.

use num_complex::Complex64;

use super::evaluator::write_rows;
use super::kernels::{MAX_R, Output, Sources, run_plain};
#[cfg(target_arch = "x86_64")]
use super::kernels::{run_avx2, run_avx512};
use super::{BatchEvaluator, BatchTable};
use crate::mie::angles::AngleSet;
use crate::mie::coefficient_lanes::LANES;
use crate::mie::coefficients::MieCoefficients;
use crate::mie::{Mie, max_terms};
use crate::simd::{self, Level};

type Build = fn(Sources<'_>, &[usize], &BatchTable, &mut Output<'_>);

/// Every build this machine runs, by name: the baseline always, AVX2 and AVX-512 where detected.
fn builds() -> Vec<(&'static str, Build)> {
    simd::supported()
        .into_iter()
        .map(|level| -> (&'static str, Build) {
            match level {
                Level::Baseline => ("baseline", run_plain),
                // SAFETY: `simd::supported` lists only levels whose features were detected at
                // run time.
                #[cfg(target_arch = "x86_64")]
                Level::Avx2 => ("avx2", |c, u, t, o| unsafe { run_avx2(c, u, t, o) }),
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                Level::Avx512 => ("avx512", |c, u, t, o| unsafe { run_avx512(c, u, t, o) }),
            }
        })
        .collect()
}

/// Checks every build against the one-sphere recurrence for spheres `xs` at `deg`, to 1e-12 of
/// |S1(first angle)|; and `evaluate` (the dispatched build) as well.
fn check_every_build(deg: &[f64], xs: &[f64], n_max: usize) {
    let angles = AngleSet::from_degrees(deg).unwrap();
    let table = BatchTable::new(&angles, n_max, 1 << 30).unwrap();
    let m = Complex64::new(1.33, 1e-4);
    let mut one = Mie::new();
    let a = angles.len();
    let count = xs.len();
    let mut batch = BatchEvaluator::new();
    let (mut e1, mut e2) = (
        vec![Complex64::default(); count * a],
        vec![Complex64::default(); count * a],
    );
    batch.evaluate(xs, m, &table, &mut e1, &mut e2).unwrap();
    let coefficients: Vec<MieCoefficients> = batch.coefficients().to_vec();
    let used: Vec<usize> = coefficients.iter().map(|c| c.terms()).collect();
    // Rows straight from the lanes, without the coefficient vectors: the same sums.
    let mut bare = BatchEvaluator::new().without_coefficient_vectors();
    let (mut f1, mut f2) = (
        vec![Complex64::default(); count * a],
        vec![Complex64::default(); count * a],
    );
    bare.evaluate(xs, m, &table, &mut f1, &mut f2).unwrap();
    for (c, d) in bare.coefficients().iter().zip(&coefficients) {
        assert!(c.a().is_empty() && c.b().is_empty());
        assert_eq!(c.terms(), d.terms());
        assert_eq!(c.efficiencies(), d.efficiencies());
    }
    // Summed again at every angle after a batch on a one-angle table: the same sums.
    let one_angle =
        BatchTable::new(&AngleSet::from_degrees(&[deg[0]]).unwrap(), n_max, 1 << 30).unwrap();
    let (mut o1, mut o2) = (
        vec![Complex64::default(); count],
        vec![Complex64::default(); count],
    );
    bare.evaluate(xs, m, &one_angle, &mut o1, &mut o2).unwrap();
    let (mut g1, mut g2) = (
        vec![Complex64::default(); count * a],
        vec![Complex64::default(); count * a],
    );
    bare.resum(&table, &mut g1, &mut g2).unwrap();
    assert_eq!((&g1, &g2), (&f1, &f2));
    // |S1|², |S2|² straight from the kernels, evaluated and summed again: the amplitudes' norms.
    let (mut i1, mut i2) = (vec![f64::NAN; count * a], vec![f64::NAN; count * a]);
    let norms = |v: &[Complex64]| v.iter().map(|s| s.norm_sqr()).collect::<Vec<f64>>();
    bare.evaluate_intensities(xs, m, &table, &mut i1, &mut i2)
        .unwrap();
    assert_eq!((&i1, &i2), (&norms(&f1), &norms(&f2)));
    bare.evaluate(xs, m, &one_angle, &mut o1, &mut o2).unwrap();
    i1.fill(f64::NAN);
    i2.fill(f64::NAN);
    bare.resum_intensities(&table, &mut i1, &mut i2).unwrap();
    assert_eq!((&i1, &i2), (&norms(&f1), &norms(&f2)));
    let mut results = vec![("evaluate", e1, e2), ("evaluate without vectors", f1, f2)];
    // Every term, the rows from the coefficient vectors (not the lanes').
    let stride = count.next_multiple_of(MAX_R).div_ceil(LANES);
    let top = used.iter().copied().max().unwrap() + 1;
    let mut rows = vec![[[f64::NAN; 4]; LANES]; (top + 2) * stride];
    for (i, (c, &u)) in coefficients.iter().zip(&used).enumerate() {
        write_rows(&mut rows, stride, i, c, u, top);
    }
    for s in count..stride * LANES {
        write_rows(&mut rows, stride, s, &MieCoefficients::default(), 0, top);
    }
    for (name, build) in builds() {
        // NaN first, so that an angle a build leaves unwritten fails.
        let mut b1 = vec![Complex64::new(f64::NAN, 0.0); count * a];
        let mut b2 = b1.clone();
        let src = Sources {
            coefficients: &coefficients,
            rows: rows.as_flattened(),
            stride: stride * LANES,
        };
        build(
            src,
            &used,
            &table,
            &mut Output::Amplitudes(&mut b1, &mut b2),
        );
        results.push((name, b1, b2));
    }
    let (mut r1, mut r2) = (vec![Complex64::default(); a], vec![Complex64::default(); a]);
    for (k, &x) in xs.iter().enumerate() {
        one.evaluate(x, m, &angles, &mut r1, &mut r2).unwrap();
        let scale = r1[0].norm();
        for (name, b1, b2) in &results {
            for i in 0..a {
                for (got, want, what) in
                    [(b1[k * a + i], r1[i], "S1"), (b2[k * a + i], r2[i], "S2")]
                {
                    assert!(
                        (got - want).norm() < 1e-12 * scale,
                        "{name}: x={x} {what} at {}° ({} angles): {got} vs {want}",
                        deg[i],
                        a
                    );
                }
            }
        }
    }
}

/// Every sphere of a batch gets the S1, S2 of the one-sphere recurrence, at pairs, singles and
/// both poles, in every build; batches of any length (not a multiple of the blocking).
#[test]
fn batch_matches_the_one_sphere_recurrence() {
    let deg: Vec<f64> = (0..=36)
        .map(|i| 5.0 * i as f64)
        .chain([12.5, 170.25, 179.9, 150.0, 151.3])
        .collect();
    let angles = AngleSet::from_degrees(&deg).unwrap();
    assert!(!angles.pairs.is_empty() && !angles.singles.is_empty());
    for count in [1usize, 2, 4, 7, 16] {
        let xs: Vec<f64> = (0..count).map(|i| 0.7 + 19.3 * i as f64).collect();
        check_every_build(&deg, &xs, max_terms(300.0));
    }
}

/// Angle counts around the blocking (a block holds 16; the AVX-512 kernels take 16 or a last 8,
/// AVX2 8 or 4, the baseline 2): pairs and singles 1, 3, 8, 9, 15, 16, 17, 25, 40 each, with
/// spheres of odd and even term counts so that the pairs kernel's last order pair is half empty.
#[test]
fn blocking_tails_match_the_one_sphere_recurrence() {
    for count in [1usize, 3, 8, 9, 15, 16, 17, 25, 40] {
        // `count` pairs θ, 180° − θ in 1°–89° and `count` singles in 91°–135° (none mirrored).
        let mut deg = Vec::new();
        for i in 0..count {
            let t = 1.0 + 88.0 * i as f64 / count as f64;
            deg.extend([t, 180.0 - t]);
        }
        deg.extend((0..count).map(|i| 91.0 + 44.0 * i as f64 / count as f64));
        let angles = AngleSet::from_degrees(&deg).unwrap();
        assert_eq!((angles.pairs.len(), angles.singles.len()), (count, count));
        let xs = [0.3, 1.0, 12.0, 40.0, 43.0];
        let terms: Vec<usize> = xs
            .iter()
            .map(|&x| {
                MieCoefficients::new(x, Complex64::new(1.33, 1e-4))
                    .unwrap()
                    .terms()
            })
            .collect();
        assert!(terms.iter().any(|t| t % 2 == 1) && terms.iter().any(|t| t % 2 == 0));
        check_every_build(&deg, &xs, max_terms(43.0));
    }
}

/// Angles given from 180° down (as the builder's Chebyshev nodes are), 37 singles and the pole:
/// the stores that take a run of outputs backwards give the one-sphere values, in every build.
#[test]
fn descending_angles_match_the_one_sphere_recurrence() {
    let deg: Vec<f64> = (0..=37).map(|i| 180.0 - 0.8 * i as f64).collect();
    let angles = AngleSet::from_degrees(&deg).unwrap();
    assert!(angles.pairs.is_empty() && angles.singles.len() == 37);
    check_every_build(&deg, &[3.0, 40.5, 41.0, 120.0], max_terms(120.0));
}

/// A term cutoff of 1e-12 drops terms and leaves S1, S2 (backscatter included) within 1e-9.
#[test]
fn term_cutoff_drops_only_negligible_terms() {
    let angles = AngleSet::linspace_deg(150.0, 180.0, 61).unwrap();
    let table = BatchTable::new(&angles, max_terms(400.0), 1 << 30).unwrap();
    let m = Complex64::new(1.333, 0.0);
    let xs = [30.0, 150.5, 399.0];
    let n = xs.len() * angles.len();
    let (mut f1, mut f2) = (vec![Complex64::default(); n], vec![Complex64::default(); n]);
    let (mut t1, mut t2) = (f1.clone(), f2.clone());
    let mut full = BatchEvaluator::new();
    let mut cut = BatchEvaluator::new().with_term_cutoff(1e-12);
    full.evaluate(&xs, m, &table, &mut f1, &mut f2).unwrap();
    cut.evaluate(&xs, m, &table, &mut t1, &mut t2).unwrap();
    for (k, &x) in xs.iter().enumerate() {
        assert!(cut.terms_used()[k] < full.terms_used()[k], "x = {x}");
        assert!(cut.terms_used()[k] >= crate::mie::wiscombe_terms(x));
    }
    for i in 0..n {
        let scale = f1[i].norm().max(f2[i].norm());
        assert!((t1[i] - f1[i]).norm() < 1e-9 * scale, "S1 {i}");
        assert!((t2[i] - f2[i]).norm() < 1e-9 * scale, "S2 {i}");
    }
}

#[test]
fn too_short_a_table_and_wrong_outputs_are_refused() {
    let angles = AngleSet::from_degrees(&[170.0, 180.0]).unwrap();
    let table = BatchTable::new(&angles, 20, 1 << 20).unwrap();
    let mut e = BatchEvaluator::new();
    let m = Complex64::new(1.33, 0.0);
    let mut s = vec![Complex64::default(); 2];
    assert!(
        e.evaluate(&[300.0], m, &table, &mut s.clone(), &mut s)
            .is_err()
    );
    let mut s3 = vec![Complex64::default(); 3];
    assert!(
        e.evaluate(&[1.0], m, &table, &mut s3.clone(), &mut s3)
            .is_err()
    );
    assert!(BatchTable::new(&angles, 1000, 100).is_err());
    assert!(BatchTable::new(&angles, 0, 1 << 20).is_err());
}
