//! The amplitude functions S1(θ), S2(θ) of one sphere at a prepared [`AngleSet`].
//!
//! ```text
//! S1 = Σ cₙ (aₙ πₙ + bₙ τₙ),   S2 = Σ cₙ (aₙ τₙ + bₙ πₙ),   cₙ = (2n+1)/(n(n+1))      (BH 4.74)
//! π₁ = 1, π₀ = 0,  πₙ = (2n−1)/(n−1) μ πₙ₋₁ − n/(n−1) πₙ₋₂,  τₙ = n μ πₙ − (n+1) πₙ₋₁  (BH 4.47)
//! ```
//!
//! The recurrence runs over n with the angles as the inner, vectorised dimension: a block of `W` angles
//! keeps its πₙ₋₁, πₙ and the accumulators in registers while the per-order constants stream past.
//! For a pair θ, 180° − θ one pass gives both, from πₙ(−μ) = (−1)ⁿ⁻¹πₙ(μ), τₙ(−μ) = (−1)ⁿτₙ(μ):
//!
//! ```text
//! S1(−μ) = Σ σₙ cₙ (aₙ πₙ − bₙ τₙ),   S2(−μ) = Σ σₙ cₙ (bₙ πₙ − aₙ τₙ),   σₙ = (−1)ⁿ⁻¹
//! ```
//!
//! The kernel is compiled three times — AVX-512, AVX2 + FMA, and baseline — and chosen at run time, so a
//! portable binary still runs at the machine's vector width.

use num_complex::Complex64;

use super::angles::AngleSet;
use super::angular_table::AngularTable;
use super::coefficients::MieCoefficients;
use crate::simd::{self, Level};

/// Per-order constants of the sums: cₙaₙ, cₙbₙ, σₙcₙaₙ, σₙcₙbₙ, n, n+1, and the π recurrence
/// coefficients for the step to order n+1.
#[derive(Clone, Copy, Default)]
pub(crate) struct Order {
    ar: f64,
    ai: f64,
    br: f64,
    bi: f64,
    sar: f64,
    sai: f64,
    sbr: f64,
    sbi: f64,
    n: f64,
    n1: f64,
    alpha: f64,
    beta: f64,
}

/// Fill `orders` from the coefficients (reusing its allocation).
pub(crate) fn prepare_orders(c: &MieCoefficients, orders: &mut Vec<Order>) {
    orders.clear();
    for (i, (a, b)) in c.a().iter().zip(c.b()).enumerate() {
        let n = (i + 1) as f64;
        let cn = (2.0 * n + 1.0) / (n * (n + 1.0));
        let sigma = if i % 2 == 0 { 1.0 } else { -1.0 }; // (−1)ⁿ⁻¹
        orders.push(Order {
            ar: cn * a.re,
            ai: cn * a.im,
            br: cn * b.re,
            bi: cn * b.im,
            sar: sigma * cn * a.re,
            sai: sigma * cn * a.im,
            sbr: sigma * cn * b.re,
            sbi: sigma * cn * b.im,
            n,
            n1: n + 1.0,
            alpha: (2.0 * n + 1.0) / n,
            beta: (n + 1.0) / n,
        });
    }
}

/// a·b + c, fused or not: the baseline build must not call a software `fma`.
pub(crate) trait MulAdd {
    fn ma(a: f64, b: f64, c: f64) -> f64;
}
pub(crate) struct Fused;
pub(crate) struct Plain;
impl MulAdd for Fused {
    #[inline(always)]
    fn ma(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}
impl MulAdd for Plain {
    #[inline(always)]
    fn ma(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// Order n's terms of S1 = Σ (2n+1)/(n(n+1)) (aₙπₙ + bₙτₙ) and S2 = Σ (2n+1)/(n(n+1)) (aₙτₙ + bₙπₙ)
/// (BH 4.74) added to the sums `s` (S1 re, im, S2 re, im) at one angle, from `o`'s cₙaₙ, cₙbₙ and
/// `p` = πₙ, `tau` = τₙ there.
#[inline(always)]
fn add_order<M: MulAdd>(o: &Order, p: f64, tau: f64, s: [f64; 4]) -> [f64; 4] {
    [
        M::ma(o.ar, p, M::ma(o.br, tau, s[0])),
        M::ma(o.ai, p, M::ma(o.bi, tau, s[1])),
        M::ma(o.ar, tau, M::ma(o.br, p, s[2])),
        M::ma(o.ai, tau, M::ma(o.bi, p, s[3])),
    ]
}

/// The same order's terms at −μ from πₙ(μ), τₙ(μ) (`p`, `tau`), added to the sums `s` (S1 re, im,
/// S2 re, im) there: S1(−μ) = Σ σₙcₙ (aₙπₙ − bₙτₙ), S2(−μ) = Σ σₙcₙ (bₙπₙ − aₙτₙ) (BH 4.74 with
/// πₙ(−μ) = σₙπₙ(μ), τₙ(−μ) = −σₙτₙ(μ)).
#[inline(always)]
fn add_order_mirrored<M: MulAdd>(o: &Order, p: f64, tau: f64, s: [f64; 4]) -> [f64; 4] {
    [
        M::ma(o.sar, p, M::ma(-o.sbr, tau, s[0])),
        M::ma(o.sai, p, M::ma(-o.sbi, tau, s[1])),
        M::ma(o.sbr, p, M::ma(-o.sar, tau, s[2])),
        M::ma(o.sbi, p, M::ma(-o.sai, tau, s[3])),
    ]
}

/// S1, S2 at two blocks of W cosines of either sign, each with its own recurrence: (s1 re, im,
/// s2 re, im) for block a, then for block b. Two independent blocks give the vectoriser the same
/// eight accumulators as [`block_pair`], which it turns into full-width vector code; a kernel with the
/// four accumulators of one block is scalarised (measured 4× slower).
#[inline(always)]
fn block_single2<M: MulAdd, const W: usize>(
    orders: &[Order],
    mu_a: &[f64; W],
    mu_b: &[f64; W],
) -> [[f64; W]; 8] {
    let (mut pa1, mut pa) = ([0.0; W], [1.0; W]);
    let (mut pb1, mut pb) = ([0.0; W], [1.0; W]);
    let mut s = [[0.0; W]; 8];
    for o in orders {
        for j in 0..W {
            let p = pa[j];
            let tau = M::ma(o.n * mu_a[j], p, -o.n1 * pa1[j]);
            [s[0][j], s[1][j], s[2][j], s[3][j]] =
                add_order::<M>(o, p, tau, [s[0][j], s[1][j], s[2][j], s[3][j]]);
            let next = M::ma(o.alpha * mu_a[j], p, -o.beta * pa1[j]);
            pa1[j] = p;
            pa[j] = next;
            let q = pb[j];
            let tau = M::ma(o.n * mu_b[j], q, -o.n1 * pb1[j]);
            [s[4][j], s[5][j], s[6][j], s[7][j]] =
                add_order::<M>(o, q, tau, [s[4][j], s[5][j], s[6][j], s[7][j]]);
            let next = M::ma(o.alpha * mu_b[j], q, -o.beta * pb1[j]);
            pb1[j] = q;
            pb[j] = next;
        }
    }
    s
}

/// S1, S2 at +μ and −μ for W cosines μ ≥ 0: (s1+ re, im, s2+ re, im, s1− re, im, s2− re, im).
#[inline(always)]
fn block_pair<M: MulAdd, const W: usize>(orders: &[Order], mu: &[f64; W]) -> [[f64; W]; 8] {
    let mut pim1 = [0.0; W];
    let mut pi = [1.0; W];
    let mut s = [[0.0; W]; 8];
    for o in orders {
        for j in 0..W {
            let p = pi[j];
            let tau = M::ma(o.n * mu[j], p, -o.n1 * pim1[j]);
            [s[0][j], s[1][j], s[2][j], s[3][j]] =
                add_order::<M>(o, p, tau, [s[0][j], s[1][j], s[2][j], s[3][j]]);
            [s[4][j], s[5][j], s[6][j], s[7][j]] =
                add_order_mirrored::<M>(o, p, tau, [s[4][j], s[5][j], s[6][j], s[7][j]]);
            let next = M::ma(o.alpha * mu[j], p, -o.beta * pim1[j]);
            pim1[j] = p;
            pi[j] = next;
        }
    }
    s
}

/// As [`block_pair`], reading πₙ, τₙ from a precomputed [`AngularTable`] (columns `e0..e0 + W`)
/// instead of running the recurrence.
#[inline(always)]
fn block_pair_table<M: MulAdd, const W: usize>(
    orders: &[Order],
    table: &AngularTable,
    e0: usize,
) -> [[f64; W]; 8] {
    let mut s = [[0.0; W]; 8];
    let stride = table.stride;
    for (n, o) in orders.iter().enumerate() {
        let row = n * stride + e0;
        let pi: &[f64; W] = table.pi[row..row + W].try_into().expect("padded row");
        let ta: &[f64; W] = table.tau[row..row + W].try_into().expect("padded row");
        for j in 0..W {
            let (p, tau) = (pi[j], ta[j]);
            [s[0][j], s[1][j], s[2][j], s[3][j]] =
                add_order::<M>(o, p, tau, [s[0][j], s[1][j], s[2][j], s[3][j]]);
            [s[4][j], s[5][j], s[6][j], s[7][j]] =
                add_order_mirrored::<M>(o, p, tau, [s[4][j], s[5][j], s[6][j], s[7][j]]);
        }
    }
    s
}

#[inline(always)]
fn sums_table_generic<M: MulAdd, const W: usize>(
    orders: &[Order],
    angles: &AngleSet,
    table: &AngularTable,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    poles(orders, angles, s1, s2);
    for (c, chunk) in angles.pairs.chunks(W).enumerate() {
        let s = block_pair_table::<M, W>(orders, table, c * W);
        for (j, &(_, lo, hi)) in chunk.iter().enumerate() {
            s1[lo] = Complex64::new(s[0][j], s[1][j]);
            s2[lo] = Complex64::new(s[2][j], s[3][j]);
            s1[hi] = Complex64::new(s[4][j], s[5][j]);
            s2[hi] = Complex64::new(s[6][j], s[7][j]);
        }
    }
    // Singles are stored at their signed μ: the "+" half of the paired kernel is S(μ).
    for (c, chunk) in angles.singles.chunks(W).enumerate() {
        let s = block_pair_table::<M, W>(orders, table, table.singles_at + c * W);
        for (j, &(_, i)) in chunk.iter().enumerate() {
            s1[i] = Complex64::new(s[0][j], s[1][j]);
            s2[i] = Complex64::new(s[2][j], s[3][j]);
        }
    }
}

/// S1, S2 at exactly 0° and 180° in closed form, πₙ(±1) = (±1)ⁿ⁻¹ n(n+1)/2, τₙ(±1) = (±1)ⁿ n(n+1)/2
/// (BH 4.48): S1(0°) = S2(0°) = Σ (2n+1)/2 (aₙ + bₙ), S1(180°) = −S2(180°) = Σ (2n+1)/2 (−1)ⁿ⁻¹ (aₙ − bₙ).
/// The recurrence would carry a relative error ≈ n²ε in τₙ there.
fn poles(orders: &[Order], angles: &AngleSet, s1: &mut [Complex64], s2: &mut [Complex64]) {
    if angles.forward.is_empty() && angles.backward.is_empty() {
        return;
    }
    let (mut fwd, mut back) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    for o in orders {
        let w = 0.5 * o.n * o.n1;
        fwd += w * Complex64::new(o.ar + o.br, o.ai + o.bi);
        back += w * Complex64::new(o.sar - o.sbr, o.sai - o.sbi);
    }
    for &i in &angles.forward {
        s1[i] = fwd;
        s2[i] = fwd;
    }
    for &i in &angles.backward {
        s1[i] = back;
        s2[i] = -back;
    }
}

#[inline(always)]
fn sums_generic<M: MulAdd, const W: usize>(
    orders: &[Order],
    angles: &AngleSet,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    for chunk in angles.pairs.chunks(W) {
        let mut mu = [0.0; W];
        for (m, p) in mu.iter_mut().zip(chunk) {
            *m = p.0;
        }
        let s = block_pair::<M, W>(orders, &mu);
        for (j, &(_, lo, hi)) in chunk.iter().enumerate() {
            s1[lo] = Complex64::new(s[0][j], s[1][j]);
            s2[lo] = Complex64::new(s[2][j], s[3][j]);
            s1[hi] = Complex64::new(s[4][j], s[5][j]);
            s2[hi] = Complex64::new(s[6][j], s[7][j]);
        }
    }
    poles(orders, angles, s1, s2);
    for chunk in angles.singles.chunks(2 * W) {
        let (mut mu_a, mut mu_b) = ([0.0; W], [0.0; W]);
        for (k, p) in chunk.iter().enumerate() {
            if k < W {
                mu_a[k] = p.0;
            } else {
                mu_b[k - W] = p.0;
            }
        }
        let s = block_single2::<M, W>(orders, &mu_a, &mu_b);
        for (k, &(_, i)) in chunk.iter().enumerate() {
            let (off, j) = if k < W { (0, k) } else { (4, k - W) };
            s1[i] = Complex64::new(s[off][j], s[off + 1][j]);
            s2[i] = Complex64::new(s[off + 2][j], s[off + 3][j]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn sums_avx512(orders: &[Order], angles: &AngleSet, s1: &mut [Complex64], s2: &mut [Complex64]) {
    sums_generic::<Fused, 8>(orders, angles, s1, s2)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sums_avx2(orders: &[Order], angles: &AngleSet, s1: &mut [Complex64], s2: &mut [Complex64]) {
    sums_generic::<Fused, 4>(orders, angles, s1, s2)
}

/// S1, S2 at every angle of `angles` from prepared orders, into `s1`, `s2` (each `angles.len()` long).
pub(crate) fn sums(
    orders: &[Order],
    angles: &AngleSet,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    assert_eq!(s1.len(), angles.len());
    assert_eq!(s2.len(), angles.len());
    match simd::level() {
        // SAFETY: `simd::level` returns this level only where its features were detected at run
        // time.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { sums_avx512(orders, angles, s1, s2) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { sums_avx2(orders, angles, s1, s2) },
        Level::Baseline => sums_generic::<Plain, 2>(orders, angles, s1, s2),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn sums_table_avx512(
    orders: &[Order],
    angles: &AngleSet,
    table: &AngularTable,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    sums_table_generic::<Fused, 8>(orders, angles, table, s1, s2)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sums_table_avx2(
    orders: &[Order],
    angles: &AngleSet,
    table: &AngularTable,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    sums_table_generic::<Fused, 4>(orders, angles, table, s1, s2)
}

/// As [`sums`], with πₙ, τₙ read from `table` (built for `angles`, with at least `orders.len()`
/// orders).
pub(crate) fn sums_with_table(
    orders: &[Order],
    angles: &AngleSet,
    table: &AngularTable,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    assert!(orders.len() <= table.n_max, "table too short");
    assert_eq!(s1.len(), angles.len());
    assert_eq!(s2.len(), angles.len());
    match simd::level() {
        // SAFETY: `simd::level` returns this level only where its features were detected at run
        // time.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { sums_table_avx512(orders, angles, table, s1, s2) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { sums_table_avx2(orders, angles, table, s1, s2) },
        Level::Baseline => sums_table_generic::<Plain, 2>(orders, angles, table, s1, s2),
    }
}

/// The baseline kernel alone, for tests that compare it with the vector builds.
#[cfg(test)]
pub(crate) fn sums_baseline(
    orders: &[Order],
    angles: &AngleSet,
    s1: &mut [Complex64],
    s2: &mut [Complex64],
) {
    sums_generic::<Plain, 2>(orders, angles, s1, s2)
}
