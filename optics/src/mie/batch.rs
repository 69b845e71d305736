//! S1, S2 of a batch of spheres at one angle set, with πₙ, τₙ read from a table laid out for it.
//!
//! For R spheres and A angles the sums S1 = Σ cₙ(aₙπₙ + bₙτₙ), S2 = Σ cₙ(aₙτₙ + bₙπₙ) (BH 4.74) are
//! the complex-by-real matrix products [R × N]·[N × A]. The recurrence kernel of [`super::amplitudes`]
//! recomputes πₙ, τₙ for every sphere (6 extra vector operations per order and 8 angles, on top of
//! the 8 multiply-adds of the sums); here they are computed once per table ([`BatchTable`]) and every
//! sphere pays only the 8 multiply-adds. The kernel is a register-blocked matrix product: a block of
//! W = 8 angles (one AVX-512 register) times R spheres keeps its 4R accumulators in registers while
//! the orders stream past; the table is stored block by block, [order][π(8), τ(8)], so that a block's
//! orders are one contiguous run (n_max × 128 bytes: 54 kB at n_max = 420, which stays in L2 while
//! every group of R spheres of a batch passes over it). BENCHMARKS.md §2 measures this against the
//! recurrence and against faer's matrix multiply.
//!
//! Pairs θ, 180° − θ share a column: πₙ(−μ) = (−1)ⁿ⁻¹πₙ(μ), τₙ(−μ) = (−1)ⁿτₙ(μ) (BH 4.48), so their
//! kernel keeps 8 accumulators per sphere (and blocks fewer spheres). Exactly 0° and 180° use the
//! closed forms.

use num_complex::Complex64;

use super::amplitudes::{Fused, MulAdd, Plain};
use super::angles::AngleSet;
use super::coefficient_lanes::{LANES, LaneScratch, compute_lanes};
use super::coefficients::MieCoefficients;
use crate::OpticsError;

/// Columns per stored block (one AVX-512 register of f64).
const PAD: usize = 8;

/// πₙ, τₙ for n = 1…`n_max` at an angle set's cosines, blocked for [`BatchEvaluator`].
#[derive(Debug, Clone)]
pub struct BatchTable {
    n_max: usize,
    /// Blocks of the pairs' |μ| first, then of the singles' signed μ.
    pair_blocks: usize,
    single_blocks: usize,
    /// Block b, order n (0-based): π at `b·(n_max + 1)·2·PAD + n·2·PAD`, τ `PAD` after (one spare
    /// zero row per block, so that a sub-block starting inside a row still has `n_max` whole rows).
    data: Vec<f64>,
    pairs: Vec<(usize, usize)>,
    singles: Vec<usize>,
    forward: Vec<usize>,
    backward: Vec<usize>,
    angles: usize,
}

impl BatchTable {
    /// Bytes a table for `angles` up to order `n_max` takes.
    pub fn bytes(angles: &AngleSet, n_max: usize) -> usize {
        let blocks = angles.pairs.len().div_ceil(PAD) + angles.singles.len().div_ceil(PAD);
        blocks.max(1) * (n_max + 1) * 2 * PAD * 8
    }

    /// Tabulate orders 1…`n_max` at the cosines of `angles`; refuses more than `max_bytes`.
    pub fn new(angles: &AngleSet, n_max: usize, max_bytes: usize) -> Result<Self, OpticsError> {
        let bytes = Self::bytes(angles, n_max);
        if n_max == 0 || bytes > max_bytes {
            return Err(OpticsError::InvalidList {
                name: "batch table",
                reason: format!(
                    "n_max = {n_max} at {} angles needs {bytes} bytes; allowed 1 order to {max_bytes} bytes",
                    angles.len()
                ),
            });
        }
        let pair_blocks = angles.pairs.len().div_ceil(PAD);
        let single_blocks = angles.singles.len().div_ceil(PAD);
        let mut mu = vec![0.0; (pair_blocks + single_blocks) * PAD];
        for (k, p) in angles.pairs.iter().enumerate() {
            mu[k] = p.0;
        }
        for (k, s) in angles.singles.iter().enumerate() {
            mu[pair_blocks * PAD + k] = s.0;
        }
        let mut data = vec![0.0; (pair_blocks + single_blocks) * (n_max + 1) * 2 * PAD];
        for (b, block) in data.chunks_exact_mut((n_max + 1) * 2 * PAD).enumerate() {
            let mu = &mu[b * PAD..(b + 1) * PAD];
            let (mut prev, mut cur) = ([0.0; PAD], [1.0; PAD]);
            for (n0, row) in block.chunks_exact_mut(2 * PAD).take(n_max).enumerate() {
                let nf = (n0 + 1) as f64;
                for e in 0..PAD {
                    row[e] = cur[e];
                    row[PAD + e] = nf * mu[e] * cur[e] - (nf + 1.0) * prev[e];
                    let next = (2.0 * nf + 1.0) / nf * mu[e] * cur[e] - (nf + 1.0) / nf * prev[e];
                    prev[e] = cur[e];
                    cur[e] = next;
                }
            }
        }
        Ok(Self {
            n_max,
            pair_blocks,
            single_blocks,
            data,
            pairs: angles.pairs.iter().map(|p| (p.1, p.2)).collect(),
            singles: angles.singles.iter().map(|s| s.1).collect(),
            forward: angles.forward.clone(),
            backward: angles.backward.clone(),
            angles: angles.len(),
        })
    }

    /// Highest order tabulated.
    pub fn n_max(&self) -> usize {
        self.n_max
    }

    /// Number of angles of the set the table was built for.
    pub fn len(&self) -> usize {
        self.angles
    }

    /// Never true: an angle set holds at least one angle.
    pub fn is_empty(&self) -> bool {
        self.angles == 0
    }

    fn block(&self, b: usize) -> &[f64] {
        let len = (self.n_max + 1) * 2 * PAD;
        &self.data[b * len..(b + 1) * len]
    }
}

/// Coefficients of one order of one sphere, with cₙ = (2n+1)/(n(n+1)) folded in: cₙaₙ, cₙbₙ, and
/// σₙcₙaₙ, σₙcₙbₙ with σₙ = (−1)ⁿ⁻¹ for the mirrored angle of a pair.
type Row = [f64; 8];

/// Evaluates batches of spheres against a [`BatchTable`]; keeps its buffers between batches. One per
/// thread.
#[derive(Default)]
pub struct BatchEvaluator {
    coefficients: Vec<MieCoefficients>,
    /// Terms of each sphere that enter the angular sums.
    used: Vec<usize>,
    rows: Vec<Row>,
    /// Relative size below which the angular sums stop (0: every term the coefficients keep).
    term_cutoff: f64,
    lanes: LaneScratch,
}

impl BatchEvaluator {
    /// A new evaluator with empty buffers; the sums use every term the coefficients keep.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stop the angular sums, past Wiscombe's count, at the first order whose (2n+1)(|aₙ| + |bₙ|)
    /// is below `cutoff` times the largest (the coefficients keep terms to 1e-22 of the largest, far
    /// more than a table with tolerance 1e-3 needs). The efficiencies still use every term.
    pub fn with_term_cutoff(mut self, cutoff: f64) -> Self {
        self.term_cutoff = cutoff;
        self
    }

    /// The coefficients of the spheres of the last batch, in order.
    pub fn coefficients(&self) -> &[MieCoefficients] {
        &self.coefficients[..self.used.len()]
    }

    /// The number of terms of each sphere of the last batch that entered the angular sums.
    pub fn terms_used(&self) -> &[usize] {
        &self.used
    }

    /// Coefficients for each `(x, m)` of `xs`, and S1, S2 at the table's angles into `s1`, `s2`
    /// (sphere-major: sphere i's angles at `i·A..(i+1)·A`, A = `table.len()`, in the angle set's
    /// order). Returns the spheres' coefficients, in order.
    pub fn evaluate(
        &mut self,
        xs: &[f64],
        m: Complex64,
        table: &BatchTable,
        s1: &mut [Complex64],
        s2: &mut [Complex64],
    ) -> Result<&[MieCoefficients], OpticsError> {
        let a = table.angles;
        if s1.len() != xs.len() * a || s2.len() != xs.len() * a {
            return Err(OpticsError::InvalidList {
                name: "s1/s2",
                reason: format!("output slices must have {} elements", xs.len() * a),
            });
        }
        if self.coefficients.len() < xs.len() {
            self.coefficients
                .resize_with(xs.len(), MieCoefficients::default);
        }
        // Coefficients eight spheres at a time, one per vector lane (`coefficient_lanes`).
        for (group, cs) in xs.chunks(LANES).zip(self.coefficients.chunks_mut(LANES)) {
            compute_lanes(group, m, cs, &mut self.lanes)?;
        }
        for (c, &x) in self.coefficients.iter().zip(xs) {
            if c.terms() > table.n_max {
                return Err(OpticsError::InvalidList {
                    name: "batch table",
                    reason: format!(
                        "x = {x} needs {} orders, the table has {}",
                        c.terms(),
                        table.n_max
                    ),
                });
            }
        }
        let coefficients = &self.coefficients[..xs.len()];
        self.used.clear();
        for c in coefficients {
            self.used.push(trimmed_terms(c, self.term_cutoff));
        }
        dispatch(coefficients, &self.used, table, &mut self.rows, s1, s2);
        Ok(coefficients)
    }
}

/// Singles: W angles × R spheres, `rows[n·R + r]` the coefficients of sphere r at order n+1, `block`
/// the block's table starting at sub-block column `sub·W`; returns (S1 re, im, S2 re, im) per sphere.
/// Iterators only in the loop: a bounds check there would make LLVM store the accumulators to memory
/// at every order (measured: it then ran slower than the recurrence).
#[inline(always)]
fn singles_kernel<M: MulAdd, const W: usize, const R: usize>(
    rows: &[Row],
    terms: usize,
    block: &[f64],
) -> [[[f64; W]; 4]; R] {
    let mut s = [[[0.0; W]; 4]; R];
    for (tab, c) in block
        .chunks_exact(2 * PAD)
        .zip(rows.chunks_exact(R))
        .take(terms)
    {
        let p: [f64; W] = std::array::from_fn(|j| tab[j]);
        let t: [f64; W] = std::array::from_fn(|j| tab[PAD + j]);
        for (sr, cr) in s.iter_mut().zip(c) {
            let [ar, ai, br, bi, ..] = *cr;
            for j in 0..W {
                sr[0][j] = M::ma(ar, p[j], M::ma(br, t[j], sr[0][j]));
                sr[1][j] = M::ma(ai, p[j], M::ma(bi, t[j], sr[1][j]));
                sr[2][j] = M::ma(ar, t[j], M::ma(br, p[j], sr[2][j]));
                sr[3][j] = M::ma(ai, t[j], M::ma(bi, p[j], sr[3][j]));
            }
        }
    }
    s
}

/// Pairs: as [`singles_kernel`], with S1, S2 at −μ after those at +μ (8 per sphere).
#[inline(always)]
fn pairs_kernel<M: MulAdd, const W: usize, const R: usize>(
    rows: &[Row],
    terms: usize,
    block: &[f64],
) -> [[[f64; W]; 8]; R] {
    let mut s = [[[0.0; W]; 8]; R];
    for (tab, c) in block
        .chunks_exact(2 * PAD)
        .zip(rows.chunks_exact(R))
        .take(terms)
    {
        let p: [f64; W] = std::array::from_fn(|j| tab[j]);
        let t: [f64; W] = std::array::from_fn(|j| tab[PAD + j]);
        for (sr, cr) in s.iter_mut().zip(c) {
            let [ar, ai, br, bi, sar, sai, sbr, sbi] = *cr;
            for j in 0..W {
                sr[0][j] = M::ma(ar, p[j], M::ma(br, t[j], sr[0][j]));
                sr[1][j] = M::ma(ai, p[j], M::ma(bi, t[j], sr[1][j]));
                sr[2][j] = M::ma(ar, t[j], M::ma(br, p[j], sr[2][j]));
                sr[3][j] = M::ma(ai, t[j], M::ma(bi, p[j], sr[3][j]));
                sr[4][j] = M::ma(sar, p[j], M::ma(-sbr, t[j], sr[4][j]));
                sr[5][j] = M::ma(sai, p[j], M::ma(-sbi, t[j], sr[5][j]));
                sr[6][j] = M::ma(sbr, p[j], M::ma(-sar, t[j], sr[6][j]));
                sr[7][j] = M::ma(sbi, p[j], M::ma(-sai, t[j], sr[7][j]));
            }
        }
    }
    s
}

/// Terms of `c` down to `cutoff` of the largest, past Wiscombe's count (all of them if `cutoff` is 0).
fn trimmed_terms(c: &MieCoefficients, cutoff: f64) -> usize {
    if cutoff <= 0.0 {
        return c.terms();
    }
    let size = |i: usize| (2 * i + 3) as f64 * (c.a()[i].l1_norm() + c.b()[i].l1_norm());
    let biggest = (0..c.terms()).map(size).fold(0.0, f64::max);
    let nw = super::wiscombe_terms(c.x()).min(c.terms());
    (nw..c.terms())
        .find(|&i| size(i) < cutoff * biggest)
        .unwrap_or(c.terms())
}

/// Fill `rows` for spheres `group` (R of them, the missing ones zero) up to `terms` orders, sphere r
/// with its first `used[r]` terms.
fn fill_rows<const R: usize>(
    group: &[MieCoefficients],
    used: &[usize],
    terms: usize,
    rows: &mut Vec<Row>,
) {
    rows.clear();
    rows.resize(terms * R, [0.0; 8]);
    for (r, (c, &u)) in group.iter().zip(used).enumerate() {
        for (i, (a, b)) in c.a().iter().zip(c.b()).take(u).enumerate() {
            let n = (i + 1) as f64;
            let cn = (2.0 * n + 1.0) / (n * (n + 1.0));
            let sc = if i % 2 == 0 { cn } else { -cn };
            rows[i * R + r] = [
                cn * a.re,
                cn * a.im,
                cn * b.re,
                cn * b.im,
                sc * a.re,
                sc * a.im,
                sc * b.re,
                sc * b.im,
            ];
        }
    }
}

/// The whole batch for one kernel width: every group of RS (singles) or RP (pairs) spheres against
/// every block, blocks outermost so that a block is read from cache by all the groups.
#[inline(always)]
fn run<M: MulAdd, const W: usize, const RS: usize, const RP: usize>(
    coefficients: &[MieCoefficients],
    used: &[usize],
    table: &BatchTable,
    rows: &mut Vec<Row>,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    let a = table.angles;
    let subs = PAD / W;
    // Singles.
    for (g, (group, gu)) in coefficients.chunks(RS).zip(used.chunks(RS)).enumerate() {
        let terms = gu.iter().copied().max().unwrap_or(0);
        fill_rows::<RS>(group, gu, terms, rows);
        for b in 0..table.single_blocks {
            let block = table.block(table.pair_blocks + b);
            for sub in 0..subs {
                let s = singles_kernel::<M, W, RS>(rows, terms, &block[sub * W..]);
                for (r, sr) in s.iter().enumerate().take(group.len()) {
                    let base = (g * RS + r) * a;
                    let at = b * PAD + sub * W;
                    for (j, &i) in table.singles.iter().skip(at).take(W).enumerate() {
                        s1[base + i] = Complex64::new(sr[0][j], sr[1][j]);
                        s2[base + i] = Complex64::new(sr[2][j], sr[3][j]);
                    }
                }
            }
        }
    }
    // Pairs.
    if table.pair_blocks > 0 {
        for (g, (group, gu)) in coefficients.chunks(RP).zip(used.chunks(RP)).enumerate() {
            let terms = gu.iter().copied().max().unwrap_or(0);
            fill_rows::<RP>(group, gu, terms, rows);
            for b in 0..table.pair_blocks {
                let block = table.block(b);
                for sub in 0..subs {
                    let s = pairs_kernel::<M, W, RP>(rows, terms, &block[sub * W..]);
                    for (r, sr) in s.iter().enumerate().take(group.len()) {
                        let base = (g * RP + r) * a;
                        let at = b * PAD + sub * W;
                        for (j, &(lo, hi)) in table.pairs.iter().skip(at).take(W).enumerate() {
                            s1[base + lo] = Complex64::new(sr[0][j], sr[1][j]);
                            s2[base + lo] = Complex64::new(sr[2][j], sr[3][j]);
                            s1[base + hi] = Complex64::new(sr[4][j], sr[5][j]);
                            s2[base + hi] = Complex64::new(sr[6][j], sr[7][j]);
                        }
                    }
                }
            }
        }
    }
    // The poles in closed form (BH 4.48), as in `amplitudes::poles`.
    if !table.forward.is_empty() || !table.backward.is_empty() {
        for (k, (c, &u)) in coefficients.iter().zip(used).enumerate() {
            let (mut fwd, mut back) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
            for (i, (an, bn)) in c.a().iter().zip(c.b()).take(u).enumerate() {
                let w = 0.5 * (2 * i + 3) as f64;
                let sigma = if i % 2 == 0 { 1.0 } else { -1.0 };
                fwd += w * (an + bn);
                back += w * sigma * (an - bn);
            }
            for &i in &table.forward {
                s1[k * a + i] = fwd;
                s2[k * a + i] = fwd;
            }
            for &i in &table.backward {
                s1[k * a + i] = back;
                s2[k * a + i] = -back;
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_avx512(
    c: &[MieCoefficients],
    u: &[usize],
    t: &BatchTable,
    rows: &mut Vec<Row>,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    // 32 vector registers: 5 × 4 (singles) or 3 × 8 (pairs) accumulators, π, τ and broadcasts.
    run::<Fused, 8, 5, 3>(c, u, t, rows, s1, s2)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2(
    c: &[MieCoefficients],
    u: &[usize],
    t: &BatchTable,
    rows: &mut Vec<Row>,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    // 16 vector registers: 3 × 4 or 1 × 8 accumulators.
    run::<Fused, 4, 3, 1>(c, u, t, rows, s1, s2)
}

fn dispatch(
    c: &[MieCoefficients],
    u: &[usize],
    t: &BatchTable,
    rows: &mut Vec<Row>,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features this function is compiled for were detected at run time.
            return unsafe { run_avx512(c, u, t, rows, s1, s2) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            return unsafe { run_avx2(c, u, t, rows, s1, s2) };
        }
    }
    run::<Plain, 2, 3, 1>(c, u, t, rows, s1, s2)
}

/// The baseline build alone, for the test that compares it with the vector builds.
#[cfg(test)]
fn run_baseline(
    c: &[MieCoefficients],
    u: &[usize],
    t: &BatchTable,
    rows: &mut Vec<Row>,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    run::<Plain, 2, 3, 1>(c, u, t, rows, s1, s2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mie::{Mie, max_terms};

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
        let table = BatchTable::new(&angles, max_terms(300.0), 1 << 30).unwrap();
        let m = Complex64::new(1.33, 1e-4);
        let mut one = Mie::new();
        let a = angles.len();
        for count in [1usize, 4, 7, 16] {
            let xs: Vec<f64> = (0..count).map(|i| 0.7 + 19.3 * i as f64).collect();
            let mut b1 = vec![Complex64::default(); count * a];
            let mut b2 = b1.clone();
            let mut c1 = b1.clone();
            let mut c2 = b1.clone();
            let mut batch = BatchEvaluator::new();
            batch.evaluate(&xs, m, &table, &mut b1, &mut b2).unwrap();
            let coefficients: Vec<MieCoefficients> = batch.coefficients[..count].to_vec();
            let used: Vec<usize> = coefficients.iter().map(|c| c.terms()).collect();
            run_baseline(
                &coefficients,
                &used,
                &table,
                &mut Vec::new(),
                &mut c1,
                &mut c2,
            );
            let (mut r1, mut r2) = (vec![Complex64::default(); a], vec![Complex64::default(); a]);
            for (k, &x) in xs.iter().enumerate() {
                one.evaluate(x, m, &angles, &mut r1, &mut r2).unwrap();
                let scale = r1[0].norm();
                for i in 0..a {
                    for (got, what) in [(b1[k * a + i], "S1"), (c1[k * a + i], "S1 baseline")] {
                        assert!(
                            (got - r1[i]).norm() < 1e-12 * scale,
                            "x={x} {what} at {}°: {got} vs {}",
                            deg[i],
                            r1[i]
                        );
                    }
                    for (got, what) in [(b2[k * a + i], "S2"), (c2[k * a + i], "S2 baseline")] {
                        assert!(
                            (got - r2[i]).norm() < 1e-12 * scale,
                            "x={x} {what} at {}°: {got} vs {}",
                            deg[i],
                            r2[i]
                        );
                    }
                }
            }
        }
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
}
