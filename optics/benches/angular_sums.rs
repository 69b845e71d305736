//! The angular sums of the table builder, three ways, on one Gauss–Kronrod panel of the glory slice:
//! 15 radii at x ≈ 200 (m = 1.333), S1 and S2 at the 601 angles 150–180° (600 by the kernels, 180°
//! in closed form).
//!
//! * `recurrence`: `Mie::evaluate` per radius — πₙ, τₙ recomputed for every sphere (what the builder
//!   did before `mie::batch`).
//! * `batch`: `BatchEvaluator::evaluate` — πₙ ± τₙ from a `BatchTable`, the sums as S1 ± S2 (4 real
//!   FMAs, 8 flops per unit), 3 spheres × 16 angles per register block (what the builder does now).
//! * `faer`: the same sums as one real matrix product per panel with faer 0.24 (`matmul`, one
//!   thread): [4R × 2N]·[2N × A], rows (S1 re, S1 im, S2 re, S2 im) per sphere from
//!   [cₙaₙ | cₙbₙ] and [cₙbₙ | cₙaₙ], columns [πₙ; τₙ] per angle. (A complex matmul would spend 4
//!   real multiplies per complex × real product: the real form is the fair one.) Also with 60 radii
//!   (4 panels) per product, since GEMM kernels like more rows.
//! * `coefficients`: aₙ, bₙ alone for the 15 radii, the part no angular kernel removes.
//!
//! Before the criterion timings it prints the (term × angle × radius) count of one panel, so that ns
//! per unit and counted GFLOP/s follow from the medians. Run: `cargo bench -p glory-optics --bench
//! angular_sums`

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_seconds;
use criterion::{Criterion, criterion_group, criterion_main};
use faer::{Accum, Mat, Par};
use glory_optics::mie::{AngleSet, BatchEvaluator, BatchTable, Mie, MieCoefficients, max_terms};
use num_complex::Complex64;
use std::hint::black_box;

fn radii(count: usize) -> Vec<f64> {
    (0..count).map(|i| 200.0 + 0.01 * i as f64).collect()
}

struct Faer {
    coefficients: Vec<MieCoefficients>,
    lhs: Mat<f64>,
    rhs: Mat<f64>,
    out: Mat<f64>,
}

impl Faer {
    fn new(angles: &AngleSet, rows: usize, n_max: usize) -> Self {
        let mu: Vec<f64> = angles
            .degrees()
            .iter()
            .filter(|&&d| d != 180.0)
            .map(|&d| glory_optics::mie::cos_deg(d))
            .collect();
        let a = mu.len();
        // [π; τ] by the recurrence of BH 4.47, once.
        let mut rhs = Mat::<f64>::zeros(2 * n_max, a);
        for (col, &m) in mu.iter().enumerate() {
            let (mut prev, mut cur) = (0.0, 1.0);
            for n in 1..=n_max {
                let nf = n as f64;
                rhs[(n - 1, col)] = cur;
                rhs[(n_max + n - 1, col)] = nf * m * cur - (nf + 1.0) * prev;
                let next = (2.0 * nf + 1.0) / nf * m * cur - (nf + 1.0) / nf * prev;
                prev = cur;
                cur = next;
            }
        }
        Self {
            coefficients: vec![MieCoefficients::default(); rows],
            lhs: Mat::zeros(4 * rows, 2 * n_max),
            rhs,
            out: Mat::zeros(4 * rows, a),
        }
    }

    fn run(&mut self, xs: &[f64], m: Complex64) -> f64 {
        let n_max = self.rhs.nrows() / 2;
        for (r, (c, &x)) in self.coefficients.iter_mut().zip(xs).enumerate() {
            c.compute(x, m).unwrap();
            for n in 0..n_max {
                let (a, b) = if n < c.terms() {
                    let nf = (n + 1) as f64;
                    let cn = (2.0 * nf + 1.0) / (nf * (nf + 1.0));
                    (cn * c.a()[n], cn * c.b()[n])
                } else {
                    (Complex64::default(), Complex64::default())
                };
                self.lhs[(4 * r, n)] = a.re;
                self.lhs[(4 * r, n_max + n)] = b.re;
                self.lhs[(4 * r + 1, n)] = a.im;
                self.lhs[(4 * r + 1, n_max + n)] = b.im;
                self.lhs[(4 * r + 2, n)] = b.re;
                self.lhs[(4 * r + 2, n_max + n)] = a.re;
                self.lhs[(4 * r + 3, n)] = b.im;
                self.lhs[(4 * r + 3, n_max + n)] = a.im;
            }
        }
        faer::linalg::matmul::matmul(
            self.out.as_mut(),
            Accum::Replace,
            self.lhs.as_ref(),
            self.rhs.as_ref(),
            1.0,
            Par::Seq,
        );
        self.out[(0, 0)]
    }
}

/// Thread-CPU milliseconds per call of `f`, over at least 2 CPU seconds: on a machine shared with
/// other builds this is steadier than criterion's wall-clock medians.
fn cpu_ms(mut f: impl FnMut()) -> f64 {
    let (c0, mut n) = (thread_cpu_seconds(), 0usize);
    while thread_cpu_seconds() - c0 < 2.0 {
        for _ in 0..20 {
            f();
        }
        n += 20;
    }
    (thread_cpu_seconds() - c0) * 1e3 / n as f64
}

fn bench(c: &mut Criterion) {
    let deg: Vec<f64> = (0..601).map(|i| 150.0 + 0.05 * i as f64).collect();
    let angles = AngleSet::from_degrees(&deg).unwrap();
    let a = angles.len();
    let m = Complex64::new(1.333, 0.0);
    let xs = radii(15);
    let n_max = max_terms(xs[14]);
    let terms: usize = xs
        .iter()
        .map(|&x| MieCoefficients::new(x, m).unwrap().terms())
        .sum();
    println!(
        "angular_sums: one panel = 15 radii, {terms} terms in all, {} angle evaluations: {:.3e} (term × angle × radius)",
        angles.evaluations(),
        (terms * angles.evaluations()) as f64
    );
    // The three ways agree (checked here as well as in the unit tests).
    let table = BatchTable::new(&angles, n_max, 1 << 30).unwrap();
    let mut batch = BatchEvaluator::new();
    let (mut b1, mut b2) = (
        vec![Complex64::default(); 15 * a],
        vec![Complex64::default(); 15 * a],
    );
    let mut one = Mie::new();
    let (mut s1, mut s2) = (vec![Complex64::default(); a], vec![Complex64::default(); a]);
    let mut f15 = Faer::new(&angles, 15, n_max);
    f15.run(&xs, m);
    batch.evaluate(&xs, m, &table, &mut b1, &mut b2).unwrap();
    one.evaluate(xs[3], m, &angles, &mut s1, &mut s2).unwrap();
    let scale = s1[0].norm();
    assert!((b1[3 * a + 7] - s1[7]).norm() < 1e-12 * scale);
    assert!((f15.out[(12, 7)] - s1[7].re).abs() < 1e-12 * scale);
    assert!((f15.out[(15, 7)] - s2[7].im).abs() < 1e-12 * scale);

    {
        let xs60 = radii(60);
        let mut f60 = Faer::new(&angles, 60, max_terms(xs60[59]));
        let mut coeffs = MieCoefficients::default();
        let work = (terms * angles.evaluations()) as f64;
        let rec = cpu_ms(|| {
            for &x in &xs {
                one.evaluate(x, m, &angles, &mut s1, &mut s2).unwrap();
            }
        });
        let bat = cpu_ms(|| {
            batch.evaluate(&xs, m, &table, &mut b1, &mut b2).unwrap();
        });
        let fa15 = cpu_ms(|| {
            f15.run(&xs, m);
        });
        let fa60 = cpu_ms(|| {
            f60.run(&xs60, m);
        }) / 4.0;
        let coef = cpu_ms(|| {
            for &x in &xs {
                coeffs.compute(x, m).unwrap();
            }
        });
        // The batch computes its coefficients eight radii at a time in vector lanes: timed through a
        // batch against a one-angle table (whose sums are 1/600 of the panel's).
        let one_angle =
            BatchTable::new(&AngleSet::from_degrees(&[180.0]).unwrap(), n_max, 1 << 30).unwrap();
        let (mut o1, mut o2) = (
            vec![Complex64::default(); 15],
            vec![Complex64::default(); 15],
        );
        let lanes = cpu_ms(|| {
            batch
                .evaluate(&xs, m, &one_angle, &mut o1, &mut o2)
                .unwrap();
        });
        println!(
            "thread-CPU ms per panel (15 radii): coefficients alone {coef:.3} (one by one), {lanes:.3} (lanes)"
        );
        for (name, ms, flops, coefficients) in [
            ("recurrence", rec, 24.0, coef),
            ("batch", bat, 8.0, lanes),
            ("faer 15", fa15, 16.0, coef),
            ("faer 60 / 4", fa60, 16.0, coef),
        ] {
            let sums = ms - coefficients;
            println!(
                "  {name:<12} {ms:.3} ms; sums alone {sums:.3} ms = {:.3} ns per term×angle×radius, {:.1} GFLOP/s of counted work ({flops} flops each)",
                sums * 1e6 / work,
                work * flops / (sums * 1e-3) * 1e-9
            );
        }
    }
    let mut g = c.benchmark_group("angular_sums_panel");
    g.sample_size(30);
    g.bench_function("recurrence_15", |b| {
        b.iter(|| {
            for &x in &xs {
                one.evaluate(x, m, &angles, &mut s1, &mut s2).unwrap();
            }
            black_box(s1[0])
        })
    });
    g.bench_function("batch_15", |b| {
        b.iter(|| {
            batch.evaluate(&xs, m, &table, &mut b1, &mut b2).unwrap();
            black_box(b1[0])
        })
    });
    g.bench_function("faer_15", |b| b.iter(|| black_box(f15.run(&xs, m))));
    let xs60 = radii(60);
    let mut f60 = Faer::new(&angles, 60, max_terms(xs60[59]));
    g.bench_function("faer_60_per_4_panels", |b| {
        b.iter(|| black_box(f60.run(&xs60, m)))
    });
    let mut coeffs = MieCoefficients::default();
    g.bench_function("coefficients_15", |b| {
        b.iter(|| {
            for &x in &xs {
                coeffs.compute(x, m).unwrap();
            }
            black_box(coeffs.terms())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
