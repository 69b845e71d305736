//! S1, S2 of a batch of spheres at one angle set, with πₙ ± τₙ read from a table laid out for it.
//!
//! For R spheres and A angles the sums S1 = Σ cₙ(aₙπₙ + bₙτₙ), S2 = Σ cₙ(aₙτₙ + bₙπₙ) (BH 4.74) are
//! complex-by-real matrix products [R × N]·[N × A]. As they stand they cost 4 complex × real
//! multiply-adds (8 real FMAs) per (term × angle × sphere); rearranged as Wiscombe's MIEV0 sums them,
//!
//!   S₊ = S1 + S2 = Σ cₙ(aₙ + bₙ)(πₙ + τₙ),   S₋ = S1 − S2 = Σ cₙ(aₙ − bₙ)(πₙ − τₙ),
//!
//! they cost 2 (4 real FMAs, 8 flops), and S1 = (S₊ + S₋)/2, S2 = (S₊ − S₋)/2 once per angle at the
//! end (the ½ is folded into the coefficients). The recurrence kernel of
//! [`super::amplitudes`](mod@super::amplitudes) recomputes πₙ, τₙ for every sphere; here πₙ ± τₙ are
//! computed once per table ([`BatchTable`]) and every sphere pays only the 4 FMAs.
//!
//! The kernel is a register-blocked matrix product: a vector of W angles times R spheres keeps its
//! accumulators (S₊, S₋ re and im: 4 per sphere and register of angles) in registers while the
//! orders stream past. The table is stored block by block, [order][π+τ (16), π−τ (16)], so that a
//! block's orders are one contiguous run (about (n_max + 3) × 256 bytes: 69 kB at n_max = 268, x = 200). The
//! blocks are outermost and a block's orders are taken in chunks of 64 (16 kB, which stays in L1
//! while every group of R spheres of the batch runs over it, their partial sums waiting in memory);
//! the coefficient rows of the whole batch, order-major with the spheres side by side, are written
//! by the coefficient lanes straight into that layout (no copy between the two). With 4 FMAs per
//! sphere, order and register the kernel is bound by loads unless a table register serves several spheres and a
//! broadcast coefficient several registers: the AVX-512 build takes 16 angles (two registers) × 3
//! spheres, the AVX2 build 8 angles (two registers) × 1 sphere (`run_avx512`, `run_avx2`).
//! BENCHMARKS.md §2 measures this against the recurrence and against faer's matrix multiply.
//!
//! Pairs θ, 180° − θ share a column: πₙ(−μ) = σπₙ(μ), τₙ(−μ) = −στₙ(μ), σ = (−1)ⁿ⁻¹ (BH 4.48), so
//! (π+τ)(−μ) = σ(π−τ)(μ) and (π−τ)(−μ) = σ(π+τ)(μ): S₊(−μ) = Σ σcₙ(aₙ+bₙ)(πₙ−τₙ)(μ), S₋(−μ) =
//! Σ σcₙ(aₙ−bₙ)(πₙ+τₙ)(μ), 2 more complex × real multiply-adds on the same table and coefficients. The
//! pairs kernel keeps 8 accumulators per sphere and vector and takes the orders two at a time, σ = +1
//! then −1, so that σ is the sign of a multiply-add and not a second copy of the coefficients: singles
//! and pairs stream the same rows, cₙ(aₙ+bₙ)/2, cₙ(aₙ−bₙ)/2 (32 bytes per order and sphere).
//! Exactly 0° and 180° use the closed forms.

use num_complex::Complex64;

use super::amplitudes::{Fused, MulAdd, Plain};
use super::angles::AngleSet;
use super::coefficient_lanes::{LANES, LaneRow, LaneScratch, RowSink, compute_lanes};
use super::coefficients::MieCoefficients;
use super::coefficients::max_order;
use crate::OpticsError;

/// Columns per stored block (two AVX-512 registers of f64).
const PAD: usize = 16;

/// Rows per stored block for orders up to `n_max`: `n_max` rounded up to even, for the pairs kernel
/// that takes two orders at a time, and two spare zero rows, so that a sub-block starting inside a
/// row still has that many whole rows after it.
fn block_rows(n_max: usize) -> usize {
    n_max.next_multiple_of(2) + 2
}

/// πₙ + τₙ, πₙ − τₙ for n = 1…`n_max` at an angle set's cosines, blocked for [`BatchEvaluator`].
#[derive(Debug, Clone)]
pub struct BatchTable {
    n_max: usize,
    /// Blocks of the pairs' |μ| first, then of the singles' signed μ.
    pair_blocks: usize,
    single_blocks: usize,
    /// Block b, order n (0-based): π + τ at `b·block_rows(n_max)·2·PAD + n·2·PAD`, π − τ `PAD`
    /// after, counted from `data[start]`; zero past `n_max` and past the last angle.
    data: Vec<f64>,
    /// First element of `data` on a 64-byte boundary, so that no vector load of the kernels
    /// straddles two cache lines (a clone keeps `start` and so may lose the alignment, not the values).
    start: usize,
    pairs: Vec<(usize, usize)>,
    singles: Vec<usize>,
    /// Whether `singles` are consecutive indices, going up (`Some(false)`) or down (`Some(true)`):
    /// the stores then take W at a time.
    singles_run: Option<bool>,
    forward: Vec<usize>,
    backward: Vec<usize>,
    angles: usize,
}

impl BatchTable {
    /// Bytes a table for `angles` up to order `n_max` takes.
    pub fn bytes(angles: &AngleSet, n_max: usize) -> usize {
        let blocks = angles.pairs.len().div_ceil(PAD) + angles.singles.len().div_ceil(PAD);
        (blocks.max(1) * block_rows(n_max) * 2 * PAD + PAD) * 8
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
        let len = block_rows(n_max) * 2 * PAD;
        let mut data = vec![0.0; (pair_blocks + single_blocks) * len + PAD];
        let start = data.as_ptr().align_offset(64).min(PAD);
        for (b, block) in data[start..].chunks_exact_mut(len).enumerate() {
            let mu = &mu[b * PAD..(b + 1) * PAD];
            // BH 4.47: πₙ₊₁ = (2n+1)/n μπₙ − (n+1)/n πₙ₋₁, τₙ = nμπₙ − (n+1)πₙ₋₁.
            let (mut prev, mut cur) = ([0.0; PAD], [1.0; PAD]);
            for (n0, row) in block.chunks_exact_mut(2 * PAD).take(n_max).enumerate() {
                let nf = (n0 + 1) as f64;
                for e in 0..PAD {
                    let tau = nf * mu[e] * cur[e] - (nf + 1.0) * prev[e];
                    row[e] = cur[e] + tau;
                    row[PAD + e] = cur[e] - tau;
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
            start,
            pairs: angles.pairs.iter().map(|p| (p.1, p.2)).collect(),
            singles: angles.singles.iter().map(|s| s.1).collect(),
            singles_run: if angles.singles.windows(2).all(|w| w[1].1 == w[0].1 + 1) {
                Some(false)
            } else if angles.singles.windows(2).all(|w| w[1].1 + 1 == w[0].1) {
                Some(true)
            } else {
                None
            },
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
        let len = block_rows(self.n_max) * 2 * PAD;
        &self.data[self.start + b * len..self.start + (b + 1) * len]
    }
}

/// Coefficients of one order n of one sphere, with ½cₙ = (2n+1)/(2n(n+1)) folded in:
/// ½cₙ(aₙ + bₙ) re, im, ½cₙ(aₙ − bₙ) re, im. The same rows serve singles and pairs (whose mirrored
/// angle's σₙ the pairs kernel applies as a sign).
type Row = [f64; 4];

/// Where a batch's sums go (sphere-major: sphere i's angles at `i·A..(i+1)·A`, A = the table's
/// angles, in the angle set's order): S1 and S2, or only |S1|² and |S2|², which is all a table of
/// intensities needs (half the stores, and no second pass over the amplitudes to square them).
enum Output<'a> {
    Amplitudes(&'a mut [Complex64], &'a mut [Complex64]),
    Intensities(&'a mut [f64], &'a mut [f64]),
}

impl Output<'_> {
    #[inline(always)]
    fn put(&mut self, at: usize, s1: Complex64, s2: Complex64) {
        match self {
            Output::Amplitudes(a1, a2) => {
                a1[at] = s1;
                a2[at] = s2;
            }
            Output::Intensities(i1, i2) => {
                i1[at] = s1.norm_sqr();
                i2[at] = s2.norm_sqr();
            }
        }
    }

    /// S1 = S₊ + S₋, S2 = S₊ − S₋ of W angles at consecutive outputs from `at` (from `at` down, with
    /// `down`), from the sums `s` (S₊ re, im, S₋ re, im): the same values as `put` angle by angle,
    /// in a loop the compiler vectorises.
    #[inline(always)]
    fn put_run<const W: usize>(&mut self, at: usize, down: bool, s: &[[f64; W]; 4]) {
        let start = if down { at + 1 - W } else { at };
        let k = |j: usize| if down { W - 1 - j } else { j };
        match self {
            Output::Amplitudes(a1, a2) => {
                let (o1, o2) = (&mut a1[start..start + W], &mut a2[start..start + W]);
                for j in 0..W {
                    o1[k(j)] = Complex64::new(s[0][j] + s[2][j], s[1][j] + s[3][j]);
                    o2[k(j)] = Complex64::new(s[0][j] - s[2][j], s[1][j] - s[3][j]);
                }
            }
            Output::Intensities(i1, i2) => {
                let (o1, o2) = (&mut i1[start..start + W], &mut i2[start..start + W]);
                for j in 0..W {
                    let (pr, pi) = (s[0][j] + s[2][j], s[1][j] + s[3][j]);
                    let (mr, mi) = (s[0][j] - s[2][j], s[1][j] - s[3][j]);
                    o1[k(j)] = pr * pr + pi * pi;
                    o2[k(j)] = mr * mr + mi * mi;
                }
            }
        }
    }

    fn lens(&self) -> (usize, usize) {
        match self {
            Output::Amplitudes(a1, a2) => (a1.len(), a2.len()),
            Output::Intensities(i1, i2) => (i1.len(), i2.len()),
        }
    }
}

/// Evaluates batches of spheres against a [`BatchTable`]; keeps its buffers between batches. One per
/// thread.
#[derive(Default)]
pub struct BatchEvaluator {
    coefficients: Vec<MieCoefficients>,
    /// Terms of each sphere that enter the angular sums.
    used: Vec<usize>,
    /// The kernels' rows of the last batch, written by the lanes (see [`Rows`]).
    rows: Vec<LaneRow>,
    /// Groups of [`LANES`] slots per order in `rows`.
    stride: usize,
    /// The last order each group's lanes reached in the last batch.
    reached: Vec<usize>,
    /// Relative size below which the angular sums stop (0: every term the coefficients keep).
    term_cutoff: f64,
    /// One per group of [`LANES`] spheres of a batch: the rows are filled from them.
    lanes: Vec<LaneScratch>,
    /// Leave aₙ, bₙ out of the returned coefficients ([`Self::without_coefficient_vectors`]).
    skip_vectors: bool,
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

    /// Do not copy aₙ, bₙ out of the vector lanes into the returned [`MieCoefficients`] (their
    /// efficiencies, term counts and the sums' terms stay; [`MieCoefficients::a`] is empty): the
    /// table builder needs only those, and the copy cost 15 % of the coefficients' time (BENCHMARKS.md
    /// §2.1). The angular sums are the same either way.
    pub fn without_coefficient_vectors(mut self) -> Self {
        self.skip_vectors = true;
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
        self.evaluate_into(xs, m, table, Output::Amplitudes(s1, s2))
    }

    /// As [`Self::evaluate`], with |S1|², |S2|² into `i1`, `i2` instead of the amplitudes.
    pub fn evaluate_intensities(
        &mut self,
        xs: &[f64],
        m: Complex64,
        table: &BatchTable,
        i1: &mut [f64],
        i2: &mut [f64],
    ) -> Result<&[MieCoefficients], OpticsError> {
        self.evaluate_into(xs, m, table, Output::Intensities(i1, i2))
    }

    fn evaluate_into(
        &mut self,
        xs: &[f64],
        m: Complex64,
        table: &BatchTable,
        out: Output<'_>,
    ) -> Result<&[MieCoefficients], OpticsError> {
        check_outputs(xs.len(), table, &out)?;
        if self.coefficients.len() < xs.len() {
            self.coefficients
                .resize_with(xs.len(), MieCoefficients::default);
        }
        // Coefficients one sphere per vector lane, in groups of eight (`coefficient_lanes`), each
        // group writing its rows of the kernels straight into `rows`.
        let groups = xs.len().div_ceil(LANES);
        if self.lanes.len() < groups {
            self.lanes.resize_with(groups, LaneScratch::default);
        }
        // Slots for every sphere a kernel group of up to MAX_R touches (an extra group of zero rows
        // where the last kernel group runs past the last lane group), orders for the top order, the
        // pairs kernel's rounding up to even and a last order of padding (see `Sources`).
        let stride = xs.len().next_multiple_of(MAX_R).div_ceil(LANES);
        let orders = xs.iter().map(|&x| max_order(x)).max().unwrap_or(1) + 3;
        if self.rows.len() < orders * stride {
            self.rows.resize(orders * stride, [[0.0; 4]; LANES]);
        }
        self.stride = stride;
        self.reached.clear();
        // Two groups to a call: they share the chains of divisions of the logarithmic derivatives.
        for (p, ((pair, cs), lanes)) in xs
            .chunks(2 * LANES)
            .zip(self.coefficients.chunks_mut(2 * LANES))
            .zip(self.lanes.chunks_mut(2))
            .enumerate()
        {
            let sink = RowSink {
                rows: &mut self.rows,
                stride,
                group: 2 * p,
            };
            let vectors = !self.skip_vectors;
            let r = compute_lanes(pair, m, self.term_cutoff, vectors, cs, lanes, Some(sink))?;
            self.reached
                .extend_from_slice(&r[..pair.len().div_ceil(LANES)]);
        }
        self.used.clear();
        for c in &self.coefficients[..xs.len()] {
            // The lanes' count, or the same test on the stored terms for a sphere the scalar code
            // recomputed.
            let used = c
                .sums
                .map_or_else(|| trimmed_terms(c, self.term_cutoff), |s| s.trimmed);
            self.used.push(used);
        }
        // Every row a kernel reads is this batch's: zero each group's orders past those its lanes
        // reached (another group's spheres may run longer), and the extra group's; then the rows of
        // the spheres the scalar code recomputed, from their coefficients.
        let last = self
            .reached
            .iter()
            .chain(&self.used)
            .copied()
            .max()
            .unwrap_or(0);
        let top = (last + 1).min(orders - 1);
        for g in 0..stride {
            let from = self.reached.get(g).copied().unwrap_or(0);
            for n in from..top {
                self.rows[n * stride + g] = [[0.0; 4]; LANES];
            }
        }
        for (i, (c, &u)) in self.coefficients[..xs.len()]
            .iter()
            .zip(&self.used)
            .enumerate()
        {
            if c.sums.is_none() {
                write_rows(&mut self.rows, stride, i, c, u, top);
            }
        }
        self.resum_into(table, out)?;
        Ok(&self.coefficients[..xs.len()])
    }

    /// S1, S2 of the last batch's spheres at another table's angles, from the coefficients
    /// [`Self::evaluate`] computed (not computed again), into `s1`, `s2` as there. The same values
    /// `evaluate` would give with that table.
    pub fn resum(
        &mut self,
        table: &BatchTable,
        s1: &mut [Complex64],
        s2: &mut [Complex64],
    ) -> Result<(), OpticsError> {
        self.resum_into(table, Output::Amplitudes(s1, s2))
    }

    /// As [`Self::resum`], with |S1|², |S2|² into `i1`, `i2` instead of the amplitudes.
    pub fn resum_intensities(
        &mut self,
        table: &BatchTable,
        i1: &mut [f64],
        i2: &mut [f64],
    ) -> Result<(), OpticsError> {
        self.resum_into(table, Output::Intensities(i1, i2))
    }

    fn resum_into(&mut self, table: &BatchTable, mut out: Output<'_>) -> Result<(), OpticsError> {
        let count = self.used.len();
        check_outputs(count, table, &out)?;
        let coefficients = &self.coefficients[..count];
        if let Some(c) = coefficients.iter().find(|c| c.terms() > table.n_max) {
            return Err(OpticsError::InvalidList {
                name: "batch table",
                reason: format!(
                    "x = {} needs {} orders, the table has {}",
                    c.x(),
                    c.terms(),
                    table.n_max
                ),
            });
        }
        let sources = Sources {
            coefficients,
            rows: self.rows.as_flattened(),
            stride: self.stride * LANES,
        };
        dispatch(sources, &self.used, table, &mut out);
        Ok(())
    }
}

/// Refuses outputs that do not hold the angles of `table` for `count` spheres.
fn check_outputs(count: usize, table: &BatchTable, out: &Output<'_>) -> Result<(), OpticsError> {
    let a = table.angles;
    let (n1, n2) = out.lens();
    if n1 != count * a || n2 != count * a {
        return Err(OpticsError::InvalidList {
            name: "s1/s2",
            reason: format!("output slices must have {} elements", count * a),
        });
    }
    Ok(())
}

/// Terms of `c` down to `cutoff` of the largest, past Wiscombe's count (all of them if `cutoff` is 0).
pub(crate) fn trimmed_terms(c: &MieCoefficients, cutoff: f64) -> usize {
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

/// The largest number of spheres a kernel takes at once in any build (the R of `build!`).
const MAX_R: usize = 3;

/// What the kernels read: the spheres' coefficients (for the poles) and the rows of the batched
/// sums, order-major: sphere s at order n (1-based) is `rows[(n − 1)·stride + s]` (`stride` a
/// multiple of [`LANES`]; the lanes write groups of eight spheres side by side, [`RowSink`]). A
/// sphere's rows past its `used` terms are zero, and so are the slots past the batch's spheres, up to
/// the longest sphere's terms + 1 (the pairs kernel takes orders two at a time); one more order of
/// rows is there so that every sphere's chunk of `stride` rows is whole.
#[derive(Clone, Copy)]
struct Sources<'a> {
    coefficients: &'a [MieCoefficients],
    rows: &'a [Row],
    stride: usize,
}

/// The rows of sphere `s` from its coefficient vectors, ½cₙ(aₙ ± bₙ) for n ≤ `used` and zero after,
/// up to order `top` (a sphere the lanes did not compute, or the scalar code recomputed).
fn write_rows(
    rows: &mut [LaneRow],
    stride: usize,
    s: usize,
    c: &MieCoefficients,
    used: usize,
    top: usize,
) {
    let (g, l) = (s / LANES, s % LANES);
    for n in 0..top {
        rows[n * stride + g][l] = match (c.a().get(n), c.b().get(n)) {
            (Some(&a), Some(&b)) if n < used => {
                let nf = (n + 1) as f64;
                let h = (2.0 * nf + 1.0) / (2.0 * nf * (nf + 1.0));
                let (p, m) = (h * (a + b), h * (a - b));
                [p.re, p.im, m.re, m.im]
            }
            _ => [0.0; 4],
        };
    }
}

/// The groups of R spheres of a batch, each as (index, spheres in it, terms its kernel runs).
fn groups<const R: usize>(used: &[usize]) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
    used.chunks(R)
        .enumerate()
        .map(move |(g, gu)| (g, gu.len(), gu.iter().copied().max().unwrap_or(0)))
}

/// The columns of a block of `count` real ones, as (start, true for a tail of width WT): W at a time
/// and the last ≤ WT (< W) of them with the narrower kernel.
fn columns<const W: usize, const WT: usize>(count: usize) -> impl Iterator<Item = (usize, bool)> {
    let mut col = 0;
    std::iter::from_fn(move || {
        if col >= count {
            return None;
        }
        let tail = WT < W && count - col <= WT;
        let at = col;
        col += if tail { WT } else { W };
        Some((at, tail))
    })
}

/// Orders per pass of the kernels over a block: a pass's table (ORDER_CHUNK × 256 bytes) stays in
/// L1 while every group of spheres of the batch runs over it, the groups' partial sums waiting in
/// memory. (On the angular_sums panel 32, 64, 128 and no chunking were within the noise of each other;
/// what counted was the blocks-outermost order: 1.3× over groups outermost, whose table, 2.6 MB
/// for 600 angles, streamed from L3 for every group.)
const ORDER_CHUNK: usize = 64;

/// The two kinds of column a block holds: their kernel, its sums and where they are stored.
trait Kind<M: MulAdd, const W: usize, const R: usize> {
    /// A kernel's sums for its R spheres.
    type Acc: Copy;
    const ZERO: Self::Acc;
    fn kernel(rows: &[Row], stride: usize, terms: usize, block: &[f64], s: Self::Acc) -> Self::Acc;
    #[allow(clippy::too_many_arguments)]
    fn store(
        s: &Self::Acc,
        len: usize,
        g: usize,
        at: usize,
        table: &BatchTable,
        out: &mut Output<'_>,
    );
}

/// Angles without a mirrored partner.
struct Singles;
/// Pairs θ, 180° − θ.
struct Pairs;

impl<M: MulAdd, const W: usize, const R: usize> Kind<M, W, R> for Singles {
    type Acc = [[[f64; W]; 4]; R];
    const ZERO: Self::Acc = [[[0.0; W]; 4]; R];
    /// W angles × R spheres, `rows[n·stride + r]` the coefficients of sphere r at order n+1, `block`
    /// the block's table from the first of the W columns; adds to `s` (S₊ re, im, S₋ re, im) per
    /// sphere. Iterators only in the loop: a bounds check there would make LLVM store the
    /// accumulators to memory at every order (measured: it then ran slower than the recurrence).
    #[inline(always)]
    fn kernel(
        rows: &[Row],
        stride: usize,
        terms: usize,
        block: &[f64],
        mut s: Self::Acc,
    ) -> Self::Acc {
        for (tab, c) in block
            .chunks_exact(2 * PAD)
            .zip(rows.chunks_exact(stride))
            .take(terms)
        {
            let c = &c[..R];
            let u: [f64; W] = std::array::from_fn(|j| tab[j]);
            let v: [f64; W] = std::array::from_fn(|j| tab[PAD + j]);
            for (sr, cr) in s.iter_mut().zip(c) {
                let [pr, pi, mr, mi] = *cr;
                for j in 0..W {
                    sr[0][j] = M::ma(pr, u[j], sr[0][j]);
                    sr[1][j] = M::ma(pi, u[j], sr[1][j]);
                    sr[2][j] = M::ma(mr, v[j], sr[2][j]);
                    sr[3][j] = M::ma(mi, v[j], sr[3][j]);
                }
            }
        }
        s
    }
    /// S1 = S₊ + S₋, S2 = S₊ − S₋ (the ½ is in the rows) of the `len` spheres of group `g` at the
    /// singles `at..at + W`.
    #[inline(always)]
    fn store(
        s: &Self::Acc,
        len: usize,
        g: usize,
        at: usize,
        table: &BatchTable,
        out: &mut Output<'_>,
    ) {
        let a = table.angles;
        // The usual case, the singles in the angle set's order or its reverse (a request sorted up,
        // Chebyshev nodes from 180° down): W consecutive outputs.
        if let Some(down) = table.singles_run
            && at + W <= table.singles.len()
        {
            let first = table.singles[at];
            for (r, sr) in s.iter().enumerate().take(len) {
                out.put_run((g * R + r) * a + first, down, sr);
            }
            return;
        }
        for (r, sr) in s.iter().enumerate().take(len) {
            let base = (g * R + r) * a;
            for (j, &i) in table.singles.iter().skip(at).take(W).enumerate() {
                let s1 = Complex64::new(sr[0][j] + sr[2][j], sr[1][j] + sr[3][j]);
                let s2 = Complex64::new(sr[0][j] - sr[2][j], sr[1][j] - sr[3][j]);
                out.put(base + i, s1, s2);
            }
        }
    }
}

impl<M: MulAdd, const W: usize, const R: usize> Kind<M, W, R> for Pairs {
    type Acc = [[[f64; W]; 8]; R];
    const ZERO: Self::Acc = [[[0.0; W]; 8]; R];
    /// As the singles kernel, with S₊, S₋ at −μ after those at +μ (8 per sphere); orders two at a
    /// time, n odd (σ = +1) then n + 1 (σ = −1), so a sphere's rows are zero one order past its terms.
    #[inline(always)]
    fn kernel(
        rows: &[Row],
        stride: usize,
        terms: usize,
        block: &[f64],
        mut s: Self::Acc,
    ) -> Self::Acc {
        for (tab, c) in block
            .chunks_exact(4 * PAD)
            .zip(rows.chunks_exact(2 * stride))
            .take(terms.div_ceil(2))
        {
            let (odd, even) = (&c[..R], &c[stride..stride + R]);
            let u: [f64; W] = std::array::from_fn(|j| tab[j]);
            let v: [f64; W] = std::array::from_fn(|j| tab[PAD + j]);
            for (sr, cr) in s.iter_mut().zip(odd) {
                let [pr, pi, mr, mi] = *cr;
                for j in 0..W {
                    sr[0][j] = M::ma(pr, u[j], sr[0][j]);
                    sr[1][j] = M::ma(pi, u[j], sr[1][j]);
                    sr[2][j] = M::ma(mr, v[j], sr[2][j]);
                    sr[3][j] = M::ma(mi, v[j], sr[3][j]);
                    sr[4][j] = M::ma(pr, v[j], sr[4][j]);
                    sr[5][j] = M::ma(pi, v[j], sr[5][j]);
                    sr[6][j] = M::ma(mr, u[j], sr[6][j]);
                    sr[7][j] = M::ma(mi, u[j], sr[7][j]);
                }
            }
            let u: [f64; W] = std::array::from_fn(|j| tab[2 * PAD + j]);
            let v: [f64; W] = std::array::from_fn(|j| tab[3 * PAD + j]);
            for (sr, cr) in s.iter_mut().zip(even) {
                let [pr, pi, mr, mi] = *cr;
                for j in 0..W {
                    sr[0][j] = M::ma(pr, u[j], sr[0][j]);
                    sr[1][j] = M::ma(pi, u[j], sr[1][j]);
                    sr[2][j] = M::ma(mr, v[j], sr[2][j]);
                    sr[3][j] = M::ma(mi, v[j], sr[3][j]);
                    sr[4][j] = M::ma(-pr, v[j], sr[4][j]);
                    sr[5][j] = M::ma(-pi, v[j], sr[5][j]);
                    sr[6][j] = M::ma(-mr, u[j], sr[6][j]);
                    sr[7][j] = M::ma(-mi, u[j], sr[7][j]);
                }
            }
        }
        s
    }
    /// As for the singles: +μ at the pair's first index, −μ at its second.
    #[inline(always)]
    fn store(
        s: &Self::Acc,
        len: usize,
        g: usize,
        at: usize,
        table: &BatchTable,
        out: &mut Output<'_>,
    ) {
        let a = table.angles;
        for (r, sr) in s.iter().enumerate().take(len) {
            let base = (g * R + r) * a;
            for (j, &(lo, hi)) in table.pairs.iter().skip(at).take(W).enumerate() {
                let s1 = Complex64::new(sr[0][j] + sr[2][j], sr[1][j] + sr[3][j]);
                let s2 = Complex64::new(sr[0][j] - sr[2][j], sr[1][j] - sr[3][j]);
                out.put(base + lo, s1, s2);
                let s1 = Complex64::new(sr[4][j] + sr[6][j], sr[5][j] + sr[7][j]);
                let s2 = Complex64::new(sr[4][j] - sr[6][j], sr[5][j] - sr[7][j]);
                out.put(base + hi, s1, s2);
            }
        }
    }
}

/// One column run (W angles from `col`) of one block against every group of R spheres: order
/// chunks outermost (even, for the pairs kernel), groups inside, then the sums stored.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn column_run<M: MulAdd, K: Kind<M, W, R>, const W: usize, const R: usize>(
    src: Sources<'_>,
    used: &[usize],
    block: &[f64],
    col: usize,
    at: usize,
    table: &BatchTable,
    out: &mut Output<'_>,
) {
    // The groups' partial sums: on the stack for a builder's panel (15 spheres: 5 groups of 3), so
    // that a column run allocates nothing (a vector for each cost the builder 2 % in the allocator
    // and first-touch page faults).
    const STACK_GROUPS: usize = 5;
    let groups_n = used.len().div_ceil(R);
    let mut on_stack = [K::ZERO; STACK_GROUPS];
    let mut on_heap = Vec::new();
    let acc: &mut [K::Acc] = if groups_n <= STACK_GROUPS {
        &mut on_stack[..groups_n]
    } else {
        on_heap.resize(groups_n, K::ZERO);
        &mut on_heap
    };
    let top = used.iter().copied().max().unwrap_or(0);
    let stride = src.stride;
    for k0 in (0..top).step_by(ORDER_CHUNK) {
        for ((g, _, terms), a) in groups::<R>(used).zip(acc.iter_mut()) {
            if terms > k0 {
                let n = (terms - k0).min(ORDER_CHUNK);
                let rows = &src.rows[k0 * stride + g * R..];
                *a = K::kernel(rows, stride, n, &block[col + k0 * 2 * PAD..], *a);
            }
        }
    }
    for ((g, len, _), a) in groups::<R>(used).zip(acc.iter()) {
        K::store(a, len, g, at, table, out);
    }
}

/// The blocks `first..first + blocks` (holding `count` angles of kind K) against every group of R
/// spheres, blocks outermost and the orders of a block in chunks of [`ORDER_CHUNK`], so that a
/// block's chunk is read from L1 by all the groups (a whole block, 69 kB at n_max = 268, would not
/// fit; a whole table of 600 angles, 2.6 MB, not even L2); the coefficient rows (32 bytes per order
/// and sphere, written by the lanes) stream from L2. W angles per kernel, a last ≤ WT with the
/// narrower one.
#[inline(always)]
fn run_kind<M: MulAdd, K, const W: usize, const WT: usize, const R: usize>(
    src: Sources<'_>,
    used: &[usize],
    table: &BatchTable,
    (first, blocks, count): (usize, usize, usize),
    out: &mut Output<'_>,
) where
    K: Kind<M, W, R> + Kind<M, WT, R>,
{
    const { assert!(R <= MAX_R) };
    if blocks == 0 {
        return;
    }
    for b in 0..blocks {
        let block = table.block(first + b);
        for (col, tail) in columns::<W, WT>((count - b * PAD).min(PAD)) {
            let at = b * PAD + col;
            if tail {
                column_run::<M, K, WT, R>(src, used, block, col, at, table, out);
            } else {
                column_run::<M, K, W, R>(src, used, block, col, at, table, out);
            }
        }
    }
}

/// The poles in closed form (BH 4.48), as in `amplitudes::poles`.
fn poles(
    coefficients: &[MieCoefficients],
    used: &[usize],
    table: &BatchTable,
    out: &mut Output<'_>,
) {
    if table.forward.is_empty() && table.backward.is_empty() {
        return;
    }
    let a = table.angles;
    for (k, (c, &u)) in coefficients.iter().zip(used).enumerate() {
        let (fwd, back) = match c.sums.filter(|t| t.trimmed == u) {
            // From the lanes: 2 S(0°) and −2 S1(180°) over the same terms.
            Some(t) => (0.5 * t.forward_trimmed, -0.5 * t.back_trimmed),
            None => pole_sums(&c.a()[..u], &c.b()[..u]),
        };
        for &i in &table.forward {
            out.put(k * a + i, fwd, fwd);
        }
        for &i in &table.backward {
            out.put(k * a + i, back, -back);
        }
    }
}

/// S(0°) and S1(180°) of the coefficients `a`, `b` (BH 4.48 with ½cₙ(2n+1)·… = n + ½). Odd and
/// even orders in separate sums (σ = +1, −1), so that the additions do not wait on each other.
fn pole_sums(a: &[Complex64], b: &[Complex64]) -> (Complex64, Complex64) {
    let zero = Complex64::new(0.0, 0.0);
    let (mut fwd, mut odd, mut even) = ([zero; 2], zero, zero);
    for (i, (pa, pb)) in a.chunks(2).zip(b.chunks(2)).enumerate() {
        let w = (2 * i) as f64 + 1.5;
        fwd[0] += w * (pa[0] + pb[0]);
        odd += w * (pa[0] - pb[0]);
        if let (Some(a1), Some(b1)) = (pa.get(1), pb.get(1)) {
            fwd[1] += (w + 1.0) * (a1 + b1);
            even += (w + 1.0) * (a1 - b1);
        }
    }
    (fwd[0] + fwd[1], odd - even)
}

/// One build's kernel shapes: singles W angles (tail WT) × R spheres, pairs the same with the P
/// constants.
macro_rules! build {
    ($(#[$attr:meta])* $name:ident, $m:ty, $ws:literal, $wst:literal, $rs:literal, $wp:literal, $wpt:literal, $rp:literal) => {
        $(#[$attr])*
        fn $name(
            src: Sources<'_>,
            u: &[usize],
            t: &BatchTable,
            out: &mut Output<'_>,
        ) {
            let singles = (t.pair_blocks, t.single_blocks, t.singles.len());
            run_kind::<$m, Singles, $ws, $wst, $rs>(src, u, t, singles, out);
            let pairs = (0, t.pair_blocks, t.pairs.len());
            run_kind::<$m, Pairs, $wp, $wpt, $rp>(src, u, t, pairs, out);
            poles(src.coefficients, u, t, out);
        }
    };
}

// AVX-512, 32 vector registers. Singles: 16 angles (2 registers) × 3 spheres = 24 accumulators, 4
// table registers; per order 24 FMAs against 4 table loads and 12 coefficient broadcasts (folded
// into the FMAs), 0.67 loads per FMA; a last block's ≤ 8 angles take the one-register kernel. Pairs:
// 8 angles × 3 spheres = 24 accumulators, 24 FMAs against 2 + 12 loads. Measured on one panel
// (BENCHMARKS.md §2; and alone, on L1-resident data): singles 16 × 3 ahead of 8 × 5, 8 × 6 and
// 16 × 2; pairs 8 × 3 a little ahead of 16 × 1 and 8 × 2.
build!(
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    run_avx512,
    Fused,
    16,
    8,
    3,
    8,
    8,
    3
);

// AVX2, 16 vector registers: 8 angles (2 registers) × 1 sphere = 8 accumulators, 4 table registers,
// 8 FMAs against 4 + 4 loads (singles); 4 angles × 1 sphere = 8 accumulators (pairs). Not timed here
// (this machine runs the AVX-512 build); the tests check its values.
build!(
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    run_avx2,
    Fused,
    8,
    4,
    1,
    4,
    4,
    1
);

// The baseline build (SSE2): two angles per register.
build!(run_plain, Plain, 2, 2, 3, 2, 2, 1);

fn dispatch(c: Sources<'_>, u: &[usize], t: &BatchTable, out: &mut Output<'_>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features this function is compiled for were detected at run time.
            return unsafe { run_avx512(c, u, t, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            return unsafe { run_avx2(c, u, t, out) };
        }
    }
    run_plain(c, u, t, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mie::{Mie, max_terms};

    type Build = fn(Sources<'_>, &[usize], &BatchTable, &mut Output<'_>);

    /// Every build this machine runs, by name: the baseline always, AVX2 and AVX-512 where detected.
    fn builds() -> Vec<(&'static str, Build)> {
        #[allow(unused_mut)]
        let mut b: Vec<(&'static str, Build)> = vec![("baseline", run_plain)];
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                // SAFETY: the features the build is compiled for were detected at run time.
                b.push(("avx2", |c, u, t, o| unsafe { run_avx2(c, u, t, o) }));
            }
            if has!("avx512f") && has!("fma") {
                // SAFETY: as above.
                b.push(("avx512", |c, u, t, o| unsafe { run_avx512(c, u, t, o) }));
            }
        }
        b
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
}
