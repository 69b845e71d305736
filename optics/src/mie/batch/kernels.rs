//! The kernels of the batched sums: S₊ = Σ cₙ(aₙ + bₙ)(πₙ + τₙ), S₋ = Σ cₙ(aₙ − bₙ)(πₙ − τₙ)
//! (Wiscombe's MIEV0 arrangement of BH 4.74) as register-blocked products of the coefficient rows
//! and a [`BatchTable`]'s blocks, for the angles without a mirrored partner and for the pairs
//! θ, 180° − θ (BH 4.48), the poles in closed form, and one build of them per instruction set.

use num_complex::Complex64;

use super::table::{BatchTable, PAD};
use crate::mie::amplitudes::{Fused, MulAdd, Plain};
use crate::mie::coefficients::MieCoefficients;
use crate::simd::{self, Level};

/// Coefficients of one order n of one sphere, with ½cₙ = (2n+1)/(2n(n+1)) folded in:
/// ½cₙ(aₙ + bₙ) re, im, ½cₙ(aₙ − bₙ) re, im. The same rows serve singles and pairs (whose mirrored
/// angle's σₙ the pairs kernel applies as a sign).
type Row = [f64; 4];

/// One order's terms of one sphere's S₊, S₋ at one angle added to its sums `s` (S₊ re, im, S₋ re,
/// im): S₊ += ½cₙ(aₙ + bₙ)·u, S₋ += ½cₙ(aₙ − bₙ)·v, with the `row` ½cₙ(aₙ + bₙ), ½cₙ(aₙ − bₙ) and
/// u = πₙ + τₙ, v = πₙ − τₙ (BH 4.74 as S1 ± S2, MIEV0). At the mirrored angle of a pair, where
/// πₙ ± τₙ turn into σₙ(πₙ ∓ τₙ) (BH 4.48), the pairs kernel passes (v, u) and the row times σₙ.
#[inline(always)]
fn add_row<M: MulAdd>(row: Row, u: f64, v: f64, s: [f64; 4]) -> [f64; 4] {
    let [pr, pi, mr, mi] = row;
    [
        M::ma(pr, u, s[0]),
        M::ma(pi, u, s[1]),
        M::ma(mr, v, s[2]),
        M::ma(mi, v, s[3]),
    ]
}

/// One order's u = πₙ + τₙ and v = πₙ − τₙ at W columns of a block, from its rows `tab` (u's
/// `PAD` values, then v's).
#[inline(always)]
fn table_rows<const W: usize>(tab: &[f64]) -> ([f64; W], [f64; W]) {
    (
        std::array::from_fn(|j| tab[j]),
        std::array::from_fn(|j| tab[PAD + j]),
    )
}

/// S1 = S₊ + S₋, S2 = S₊ − S₋ from the sums `s` (S₊ re, im, S₋ re, im) of one angle.
#[inline(always)]
fn s1_s2(s: [f64; 4]) -> (Complex64, Complex64) {
    (
        Complex64::new(s[0] + s[2], s[1] + s[3]),
        Complex64::new(s[0] - s[2], s[1] - s[3]),
    )
}

/// Where a batch's sums go (sphere-major: sphere i's angles at `i·A..(i+1)·A`, A = the table's
/// angles, in the angle set's order): S1 and S2, or only |S1|² and |S2|², which is all a table of
/// intensities needs (half the stores, and no second pass over the amplitudes to square them).
pub(super) enum Output<'a> {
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
                    (o1[k(j)], o2[k(j)]) = s1_s2([s[0][j], s[1][j], s[2][j], s[3][j]]);
                }
            }
            Output::Intensities(i1, i2) => {
                let (o1, o2) = (&mut i1[start..start + W], &mut i2[start..start + W]);
                for j in 0..W {
                    let (s1, s2) = s1_s2([s[0][j], s[1][j], s[2][j], s[3][j]]);
                    o1[k(j)] = s1.norm_sqr();
                    o2[k(j)] = s2.norm_sqr();
                }
            }
        }
    }

    pub(super) fn lens(&self) -> (usize, usize) {
        match self {
            Output::Amplitudes(a1, a2) => (a1.len(), a2.len()),
            Output::Intensities(i1, i2) => (i1.len(), i2.len()),
        }
    }
}

/// The largest number of spheres a kernel takes at once in any build (the R of `build!`).
pub(super) const MAX_R: usize = 3;

/// What the kernels read: the spheres' coefficients (for the poles) and the rows of the batched
/// sums, order-major: sphere s at order n (1-based) is `rows[(n − 1)·stride + s]` (`stride` a
/// multiple of [`LANES`]; the lanes write groups of eight spheres side by side, [`RowSink`]). A
/// sphere's rows past its `used` terms are zero, and so are the slots past the batch's spheres, up to
/// the longest sphere's terms + 1 (the pairs kernel takes orders two at a time); one more order of
/// rows is there so that every sphere's chunk of `stride` rows is whole.
///
/// [`LANES`]: crate::mie::coefficient_lanes::LANES
/// [`RowSink`]: crate::mie::coefficient_lanes::RowSink
#[derive(Clone, Copy)]
pub(super) struct Sources<'a> {
    pub(super) coefficients: &'a [MieCoefficients],
    pub(super) rows: &'a [Row],
    pub(super) stride: usize,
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

/// What a kernel reads for one chunk of orders of a group of spheres: `rows[n·stride + r]` the
/// coefficients of sphere r at the chunk's order n + 1 (0-based n), `terms` orders of them, and
/// `block` the block's table from the chunk's first order, at the first of the kernel's columns.
#[derive(Clone, Copy)]
struct OrderChunk<'a> {
    rows: &'a [Row],
    stride: usize,
    terms: usize,
    block: &'a [f64],
}

impl<'a> OrderChunk<'a> {
    /// The kernel's steps over the chunk, P orders at a time: the P orders' table rows (2·PAD values
    /// each, πₙ + τₙ then πₙ − τₙ) and coefficient rows (`stride` each). Iterators only in the
    /// kernels' loop: a bounds check there would make LLVM store the accumulators to memory at
    /// every order (measured: it then ran slower than the recurrence).
    #[inline(always)]
    fn steps<const P: usize>(self) -> impl Iterator<Item = (&'a [f64], &'a [Row])> {
        self.block
            .chunks_exact(P * 2 * PAD)
            .zip(self.rows.chunks_exact(P * self.stride))
            .take(self.terms.div_ceil(P))
    }
}

/// Where a kernel's sums go: the `len` spheres of group `g` (of R), at the columns `at..at + W` of
/// their kind in `table`.
#[derive(Clone, Copy)]
struct Place<'a> {
    table: &'a BatchTable,
    g: usize,
    len: usize,
    at: usize,
}

impl Place<'_> {
    /// The group's spheres' sums, each with the index of its first output (sphere-major, as
    /// [`Output`]).
    #[inline(always)]
    fn spheres<T, const R: usize>(self, s: &[T; R]) -> impl Iterator<Item = (usize, &T)> {
        let a = self.table.angles;
        s.iter()
            .enumerate()
            .take(self.len)
            .map(move |(r, sr)| ((self.g * R + r) * a, sr))
    }
}

/// The two kinds of column a block holds: their kernel, its sums and where they are stored.
trait Kind<M: MulAdd, const W: usize, const R: usize> {
    /// A kernel's sums for its R spheres.
    type Acc: Copy;
    const ZERO: Self::Acc;
    fn kernel(chunk: OrderChunk<'_>, s: Self::Acc) -> Self::Acc;
    fn store(s: &Self::Acc, to: Place<'_>, out: &mut Output<'_>);
}

/// Angles without a mirrored partner.
struct Singles;
/// Pairs θ, 180° − θ.
struct Pairs;

impl<M: MulAdd, const W: usize, const R: usize> Kind<M, W, R> for Singles {
    type Acc = [[[f64; W]; 4]; R];
    const ZERO: Self::Acc = [[[0.0; W]; 4]; R];
    /// W angles × R spheres over the `chunk`; adds to `s` (S₊ re, im, S₋ re, im) per sphere.
    #[inline(always)]
    fn kernel(chunk: OrderChunk<'_>, mut s: Self::Acc) -> Self::Acc {
        for (tab, c) in chunk.steps::<1>() {
            let c = &c[..R];
            let (u, v) = table_rows::<W>(tab);
            for (sr, &row) in s.iter_mut().zip(c) {
                for j in 0..W {
                    [sr[0][j], sr[1][j], sr[2][j], sr[3][j]] =
                        add_row::<M>(row, u[j], v[j], [sr[0][j], sr[1][j], sr[2][j], sr[3][j]]);
                }
            }
        }
        s
    }
    /// S1 = S₊ + S₋, S2 = S₊ − S₋ (the ½ is in the rows) of the `len` spheres of group `g` at the
    /// singles `at..at + W`.
    #[inline(always)]
    fn store(s: &Self::Acc, to: Place<'_>, out: &mut Output<'_>) {
        let (table, at) = (to.table, to.at);
        // The usual case, the singles in the angle set's order or its reverse (a request sorted up,
        // Chebyshev nodes from 180° down): W consecutive outputs.
        if let Some(down) = table.singles_run
            && at + W <= table.singles.len()
        {
            let first = table.singles[at];
            for (base, sr) in to.spheres(s) {
                out.put_run(base + first, down, sr);
            }
            return;
        }
        for (base, sr) in to.spheres(s) {
            for (j, &i) in table.singles.iter().skip(at).take(W).enumerate() {
                let (s1, s2) = s1_s2([sr[0][j], sr[1][j], sr[2][j], sr[3][j]]);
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
    fn kernel(chunk: OrderChunk<'_>, mut s: Self::Acc) -> Self::Acc {
        let stride = chunk.stride;
        for (tab, c) in chunk.steps::<2>() {
            let (odd, even) = (&c[..R], &c[stride..stride + R]);
            let (u, v) = table_rows::<W>(tab);
            for (sr, &row) in s.iter_mut().zip(odd) {
                for j in 0..W {
                    [sr[0][j], sr[1][j], sr[2][j], sr[3][j]] =
                        add_row::<M>(row, u[j], v[j], [sr[0][j], sr[1][j], sr[2][j], sr[3][j]]);
                    [sr[4][j], sr[5][j], sr[6][j], sr[7][j]] =
                        add_row::<M>(row, v[j], u[j], [sr[4][j], sr[5][j], sr[6][j], sr[7][j]]);
                }
            }
            let (u, v) = table_rows::<W>(&tab[2 * PAD..]);
            for (sr, &row) in s.iter_mut().zip(even) {
                let mirrored = row.map(|c| -c);
                for j in 0..W {
                    [sr[0][j], sr[1][j], sr[2][j], sr[3][j]] =
                        add_row::<M>(row, u[j], v[j], [sr[0][j], sr[1][j], sr[2][j], sr[3][j]]);
                    [sr[4][j], sr[5][j], sr[6][j], sr[7][j]] = add_row::<M>(
                        mirrored,
                        v[j],
                        u[j],
                        [sr[4][j], sr[5][j], sr[6][j], sr[7][j]],
                    );
                }
            }
        }
        s
    }
    /// As for the singles: +μ at the pair's first index, −μ at its second.
    #[inline(always)]
    fn store(s: &Self::Acc, to: Place<'_>, out: &mut Output<'_>) {
        for (base, sr) in to.spheres(s) {
            for (j, &(lo, hi)) in to.table.pairs.iter().skip(to.at).take(W).enumerate() {
                let (s1, s2) = s1_s2([sr[0][j], sr[1][j], sr[2][j], sr[3][j]]);
                out.put(base + lo, s1, s2);
                let (s1, s2) = s1_s2([sr[4][j], sr[5][j], sr[6][j], sr[7][j]]);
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
                let chunk = OrderChunk {
                    rows: &src.rows[k0 * stride + g * R..],
                    stride,
                    terms: n,
                    block: &block[col + k0 * 2 * PAD..],
                };
                *a = K::kernel(chunk, *a);
            }
        }
    }
    for ((g, len, _), a) in groups::<R>(used).zip(acc.iter()) {
        K::store(a, Place { table, g, len, at }, out);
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
        pub(super) fn $name(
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

pub(super) fn dispatch(c: Sources<'_>, u: &[usize], t: &BatchTable, out: &mut Output<'_>) {
    match simd::level() {
        // SAFETY: `simd::level` returns this level only where its features were detected at run
        // time.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { run_avx512(c, u, t, out) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { run_avx2(c, u, t, out) },
        Level::Baseline => run_plain(c, u, t, out),
    }
}
