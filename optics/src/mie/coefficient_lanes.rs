//! The coefficients aₙ, bₙ of up to 2 × [`LANES`] spheres of the same index at once, one sphere per
//! SIMD lane: the same method as [`super::coefficients`] (BH 4.88 with the regular part Eₙ of the
//! logarithmic derivative, Lentz's start, ψₙ upward below x and by the ratio above, each coefficient
//! as r/(r − i) or 1/(1 − iw)), arranged so that the compiler vectorises across spheres.
//!
//! Why: one sphere's recurrences are serial chains of complex divisions — the downward Eₙ(mx) waits
//! on the previous order's division — so the scalar code runs at the latency of the divider, about
//! 50 ns per order (BENCHMARKS.md §2.1). Eight spheres side by side fill the vector divider instead.
//! The differences from the scalar code, all inside the validated domain:
//!
//! * two groups of eight go through the logarithmic derivative together (its start and downward
//!   recurrence are chains of divisions, each step waiting on the last: two vectors per step keep
//!   the divider busy), and every lane runs from the highest top order of the two (starting the
//!   downward recurrence higher is exact: the start is the continued fraction at that order); each
//!   lane stops its continued fraction at its own convergence and keeps its own terms by the same
//!   tail test;
//! * the ψₙ branch (upward below x, ratio above) is chosen per lane by a select, both computed;
//! * complex divisions are p·q̄/|q|² instead of Smith's algorithm, and each coefficient is N/(N − iC)
//!   in one division. Inside the domain |q|² stays within 1e-300…1e300 (the largest, with χₙ at
//!   x = 1e-6, is about 1e137); a lane whose results are not all finite is recomputed by the scalar
//!   code anyway;
//! * the upward recurrences and the coefficients use fused multiply-adds (not the downward Eₙ
//!   recurrence: fused, its rounding drifted 1e-12 from the scalar code's over 2·10⁴ orders). Near
//!   m = 1, where the numerators cancel, the fused form is the more accurate (a 50-digit check in the
//!   test below).
//!
//! The test `lanes_match_the_scalar_coefficients` holds the two to 1e-12 (ε/|m − 1| near m = 1).

use num_complex::Complex64;

use super::amplitudes::{Fused, MulAdd, Plain};
use super::coefficients::{
    MieCoefficients, TERM_CUTOFF, TermSums, check_domain, max_order, wiscombe_terms,
};
use super::logderiv;
use crate::OpticsError;
use crate::simd::{self, Level};

/// Spheres per group.
pub const LANES: usize = 8;
type V = [f64; LANES];

/// Buffers for [`compute_lanes`], kept between groups.
#[derive(Debug, Default, Clone)]
pub struct LaneScratch {
    /// Eₙ(mx), re and im, per order; Eₙ(x) per order.
    e_mx_re: Vec<V>,
    e_mx_im: Vec<V>,
    e_x: Vec<V>,
    /// aₙ, bₙ (re, im) per order.
    a_re: Vec<V>,
    a_im: Vec<V>,
    b_re: Vec<V>,
    b_im: Vec<V>,
    /// The absorption parts of aₙ and bₙ (see [`coefficient`]), summed, per order.
    ab: Vec<V>,
}

/// One order's row of the batched angular sums (`mie::batch`) for each lane: ½cₙ(aₙ + bₙ) re, im,
/// ½cₙ(aₙ − bₙ) re, im, with ½cₙ = (2n+1)/(2n(n+1)).
pub type LaneRow = [[f64; 4]; LANES];

/// Where [`compute_lanes`] writes its group's rows of the batched sums: order n (1-based) at
/// `rows[(n − 1)·stride + group]`, so that the groups of a batch interleave order by order and a
/// kernel reads the rows of consecutive spheres from one place (`mie::batch`: no copy between the
/// lanes and the kernels). A lane's rows past its terms for the sums (`sum_cutoff`), and those of
/// the lanes past the group's spheres, are zero; orders past the last one the lanes reach (returned
/// by [`compute_lanes`]) are not written.
pub struct RowSink<'a> {
    pub rows: &'a mut [LaneRow],
    pub stride: usize,
    pub group: usize,
}

/// Coefficients of the spheres `xs` (1…2·[`LANES`] of them: one or two groups of [`LANES`]) at
/// relative index `m` into `out[..xs.len()]`, group g's buffers in `scratch[g]`.
///
/// `sum_cutoff` (≥ 0) is where the angular sums of `mie::batch` may stop: each sphere also records
/// how many terms come before the first one past Wiscombe's count whose (2n+1)(|aₙ| + |bₙ|) is below
/// `sum_cutoff` times the largest so far, and the forward and backward sums over those terms.
///
/// With `vectors` false `out`'s `a`, `b` are left empty, except for a lane the scalar code
/// recomputed (its `sums` are `None`; its rows in `sink` are the lanes' and must be written again).
/// With a `sink`, the rows of the batched sums go there (see [`RowSink`]; the second group's at
/// `sink.group + 1`). Returns, per group, the last order the lanes reached (every lane's terms end
/// at or before it; 0 for a group not there).
///
/// Two groups share the logarithmic derivative's start and downward recurrence: those are chains of
/// divisions, each order waiting on the last, and two groups side by side (two vectors per step)
/// keep the divider busy where one leaves it waiting on latency.
pub fn compute_lanes(
    xs: &[f64],
    m: Complex64,
    sum_cutoff: f64,
    vectors: bool,
    out: &mut [MieCoefficients],
    scratch: &mut [LaneScratch],
    sink: Option<RowSink<'_>>,
) -> Result<[usize; 2], OpticsError> {
    let k = xs.len();
    let count = k.div_ceil(LANES);
    if k == 0 || k > 2 * LANES || out.len() < k || scratch.len() < count {
        return Err(OpticsError::InvalidList {
            name: "coefficient lanes",
            reason: format!(
                "1 to {} spheres, as many outputs and a scratch per {LANES}; got {k}",
                2 * LANES
            ),
        });
    }
    for &x in xs {
        check_domain(x, m)?;
    }
    // (An array, not a vector: no allocation per call. A second group that is not there repeats
    // the first and is not used.)
    let all: [Group; 2] = std::array::from_fn(|g| {
        let g = xs.chunks(LANES).nth(g).unwrap_or(&xs[..k.min(LANES)]);
        let x: V = std::array::from_fn(|l| g[l.min(g.len() - 1)]);
        Group {
            x,
            real: g.len(),
            m,
            nmax: x.iter().map(|&x| max_order(x)).max().unwrap_or(1),
            cut: sum_cutoff.max(0.0),
        }
    });
    let groups = &all[..count];
    let nmax = groups.iter().map(|g| g.nmax).max().unwrap_or(1);
    if let Some(sink) = &sink
        && (sink.group + count > sink.stride || sink.rows.len() < nmax * sink.stride)
    {
        return Err(OpticsError::InvalidList {
            name: "coefficient lanes",
            reason: format!(
                "rows for {nmax} orders at stride {} (groups from {}); got {}",
                sink.stride,
                sink.group,
                sink.rows.len()
            ),
        });
    }
    let results = dispatch(groups, nmax, scratch, sink);
    let mut reached = [0; 2];
    for (g, ((group, outs), (sums, r))) in groups
        .iter()
        .zip(out.chunks_mut(LANES))
        .zip(results)
        .enumerate()
    {
        reached[g] = r;
        finish_group(group, &sums, vectors, outs, &scratch[g])?;
    }
    Ok(reached)
}

/// The outputs of one group from its lanes' sums (and its aₙ, bₙ with `vectors`); a lane whose
/// results are not all finite is recomputed by the scalar code.
fn finish_group(
    group: &Group,
    sums: &Sums,
    vectors: bool,
    out: &mut [MieCoefficients],
    scratch: &LaneScratch,
) -> Result<(), OpticsError> {
    let (x, m, k) = (group.x, group.m, group.real);
    // aₙ, bₙ out of the lanes order by order (each order's four vectors read once; a lane-by-lane
    // copy reads them eight times with a 64-byte stride: 6 % slower over the coefficients).
    let terms_of: [usize; LANES] = std::array::from_fn(|l| sums[l].0.0);
    for (o, &t) in out.iter_mut().zip(&terms_of).take(k) {
        let t = if vectors { t } else { 0 };
        o.a.resize(t, Complex64::default());
        o.b.resize(t, Complex64::default());
    }
    let top = if vectors {
        terms_of[..k].iter().copied().max().unwrap_or(0)
    } else {
        0
    };
    for n in 0..top {
        let (ar, ai) = (&scratch.a_re[n + 1], &scratch.a_im[n + 1]);
        let (br, bi) = (&scratch.b_re[n + 1], &scratch.b_im[n + 1]);
        for (l, o) in out.iter_mut().enumerate().take(k) {
            if let (Some(a), Some(b)) = (o.a.get_mut(n), o.b.get_mut(n)) {
                *a = Complex64::new(ar[l], ai[l]);
                *b = Complex64::new(br[l], bi[l]);
            }
        }
    }
    for (l, o) in out.iter_mut().enumerate().take(k) {
        let (terms, sca, abs, back, gsum) = sums[l].0;
        let (trimmed, forward_trimmed, back_trimmed) = sums[l].1;
        o.x = x[l];
        o.m = m;
        // A non-finite coefficient makes its lane's sums non-finite too (|a|² enters `sca`).
        let mut finite = sca.is_finite() && abs.is_finite();
        o.sca_sum = sca;
        o.abs_sum = abs;
        o.n_terms = terms;
        finite &= back.is_finite() && gsum.is_finite();
        finite &= forward_trimmed.is_finite() && back_trimmed.is_finite();
        o.sums = Some(TermSums {
            back,
            g: gsum,
            trimmed: trimmed.min(terms),
            forward_trimmed,
            back_trimmed,
        });
        if !finite {
            o.compute(x[l], m)?;
        }
    }
    Ok(())
}

/// One group's spheres (the lanes past `real` repeat the last one) and what is fixed for them.
struct Group {
    x: V,
    real: usize,
    m: Complex64,
    /// The group's top order: the largest `max_order` of its lanes.
    nmax: usize,
    /// The sums' cutoff (`sum_cutoff`).
    cut: f64,
}

/// ((terms, Σ(2n+1)(|aₙ|²+|bₙ|²), Σ(2n+1)(absorption parts), backward sum, g sum), (trimmed
/// terms, forward and backward sums over them)) per lane.
type Sums = [(
    (usize, f64, f64, Complex64, f64),
    (usize, Complex64, Complex64),
); LANES];

/// Eₙ(z) and Eₙ(x) at order `n` for every lane from the continued fraction of `logderiv`
/// (Lentz 1976 eq. 5, modified Lentz method), all lanes stepping together until every one has
/// converged to 1e-16; a lane that does not converge within the cap gets the scalar start.
#[inline(always)]
fn lentz_starts<const N: usize>(
    iz_re: &[f64; N],
    iz_im: &[f64; N],
    ix: &[f64; N],
    n: usize,
    m: Complex64,
    x: &[f64; N],
) -> ([f64; N], [f64; N], [f64; N]) {
    const TINY: f64 = 1e-300;
    let b = |k: usize| 2.0 * (n + k) as f64 + 3.0;
    let (mut fr, mut fi, mut fx) = ([0.0; N], [0.0; N], [0.0; N]);
    let (mut cr, mut ci, mut cx) = ([0.0; N], [0.0; N], [0.0; N]);
    let (mut dr, mut di, mut dx) = ([0.0; N], [0.0; N], [0.0; N]);
    for l in 0..N {
        fr[l] = b(0) * iz_re[l];
        fi[l] = b(0) * iz_im[l];
        fx[l] = b(0) * ix[l];
        (cr[l], ci[l], cx[l]) = (fr[l], fi[l], fx[l]);
    }
    let cap = 100_000 + 4 * x.iter().fold(0.0f64, |a, &v| a.max(v * m.norm())) as usize;
    let mut converged = false;
    let mut done = [false; N];
    for k in 1..cap {
        let bk = b(k);
        for l in 0..N {
            // d ← 1/(b_k − d), c ← b_k − 1/c, f ← f·c·d (complex, then real).
            let (br, bi) = (bk * iz_re[l], bk * iz_im[l]);
            let (er, ei) = (br - dr[l], bi - di[l]);
            let id = 1.0 / (er * er + ei * ei).max(TINY);
            dr[l] = er * id;
            di[l] = -ei * id;
            let ic = 1.0 / (cr[l] * cr[l] + ci[l] * ci[l]).max(TINY);
            let (icr, ici) = (cr[l] * ic, -ci[l] * ic);
            cr[l] = br - icr;
            ci[l] = bi - ici;
            let (tr, ti) = (cr[l] * dr[l] - ci[l] * di[l], cr[l] * di[l] + ci[l] * dr[l]);
            let (gr, gi) = (fr[l] * tr - fi[l] * ti, fr[l] * ti + fi[l] * tr);
            // A lane that has converged keeps its value (as the scalar code stops there).
            fr[l] = if done[l] { fr[l] } else { gr };
            fi[l] = if done[l] { fi[l] } else { gi };
            let bx = bk * ix[l];
            let ex = bx - dx[l];
            dx[l] = 1.0 / if ex == 0.0 { TINY } else { ex };
            cx[l] = bx - 1.0 / if cx[l] == 0.0 { TINY } else { cx[l] };
            let tx = cx[l] * dx[l];
            fx[l] = if done[l] { fx[l] } else { fx[l] * tx };
            let change = ((tr - 1.0).abs() + ti.abs()).max((tx - 1.0).abs());
            done[l] = done[l] || change < 1e-16;
        }
        // Each lane stops at its own convergence. (Waiting for every lane's factor to be within
        // 1e-16 of 1 at the same step, as this did first, kept the lanes going long past it: after
        // convergence a lane's c·d is 1 or a rounding away at random, so eight of them at once took
        // 3–4× the steps, and sixteen a hundred times.)
        if done.iter().all(|&d| d) {
            converged = true;
            break;
        }
    }
    let (mut er, mut ei, mut ex) = ([0.0; N], [0.0; N], [0.0; N]);
    for l in 0..N {
        let inv = 1.0 / (fr[l] * fr[l] + fi[l] * fi[l]).max(TINY);
        er[l] = -fr[l] * inv;
        ei[l] = fi[l] * inv;
        ex[l] = -1.0 / fx[l];
        if !(converged && er[l].is_finite() && ei[l].is_finite() && ex[l].is_finite()) {
            let e = logderiv::lentz_start_complex((m * x[l]).inv(), n);
            (er[l], ei[l]) = (e.re, e.im);
            ex[l] = logderiv::lentz_start_real(1.0 / x[l], n);
        }
    }
    (er, ei, ex)
}

/// 1/z (re, im) with z = m·x, and 1/x, per lane.
#[inline(always)]
fn reciprocals<const N: usize>(x: &[f64; N], m: Complex64) -> ([f64; N], [f64; N], [f64; N]) {
    let iz: [Complex64; N] = std::array::from_fn(|l| (m * x[l]).inv());
    (
        std::array::from_fn(|l| iz[l].re),
        std::array::from_fn(|l| iz[l].im),
        std::array::from_fn(|l| 1.0 / x[l]),
    )
}

/// Eₙ(mx) and Eₙ(x) for n ≤ `nmax` of the N lanes of `x` (one group of [`LANES`] or two side by
/// side) into the groups' scratches: Lentz's start at `nmax` (starting higher than a group's own top
/// order is exact: the start is the continued fraction at that order), then the downward recurrence.
#[inline(always)]
fn log_derivatives<const N: usize>(x: &[f64; N], m: Complex64, nmax: usize, s: &mut [LaneScratch]) {
    let (iz_re, iz_im, ix) = reciprocals(x, m);
    let groups = N / LANES;
    let store = |s: &mut [LaneScratch], n: usize, re: &[f64; N], im: &[f64; N], e_x: &[f64; N]| {
        for (h, g) in s.iter_mut().enumerate().take(groups) {
            g.e_mx_re[n] = std::array::from_fn(|l| re[h * LANES + l]);
            g.e_mx_im[n] = std::array::from_fn(|l| im[h * LANES + l]);
            g.e_x[n] = std::array::from_fn(|l| e_x[h * LANES + l]);
        }
    };
    let (sr, si, sx) = lentz_starts(&iz_re, &iz_im, &ix, nmax, m, x);
    store(s, nmax, &sr, &si, &sx);
    // Eₙ₋₁ = −1/((2n+1)/z + Eₙ) downward, both arguments (logderiv's recurrence).
    // The running values stay in registers: reading them back from the arrays would put a
    // store-to-load forwarding on the chain of divisions.
    let (mut hi_re, mut hi_im, mut hi_x) = (sr, si, sx);
    for n in (1..=nmax).rev() {
        let c = 2.0 * n as f64 + 1.0;
        let (mut lo_re, mut lo_im, mut lo_x) = ([0.0; N], [0.0; N], [0.0; N]);
        for l in 0..N {
            let wr = c * iz_re[l] + hi_re[l];
            let wi = c * iz_im[l] + hi_im[l];
            let d = 1.0 / (wr * wr + wi * wi).max(f64::MIN_POSITIVE);
            lo_re[l] = -wr * d;
            lo_im[l] = wi * d;
            let w = c * ix[l] + hi_x[l];
            lo_x[l] = -1.0 / if w == 0.0 { f64::MIN_POSITIVE } else { w };
        }
        store(s, n - 1, &lo_re, &lo_im, &lo_x);
        (hi_re, hi_im, hi_x) = (lo_re, lo_im, lo_x);
    }
}

/// One or two groups: their logarithmic derivatives together (up to the larger top order), then
/// each group's coefficients, sums and rows (the second group's rows at `sink.group + 1`).
#[inline(always)]
fn lanes_body<M: MulAdd>(
    groups: &[Group],
    nmax: usize,
    scratch: &mut [LaneScratch],
    mut sink: Option<RowSink<'_>>,
) -> [(Sums, usize); 2] {
    let rows = nmax + 1;
    for s in scratch.iter_mut().take(groups.len()) {
        for v in [
            &mut s.e_mx_re,
            &mut s.e_mx_im,
            &mut s.e_x,
            &mut s.a_re,
            &mut s.a_im,
            &mut s.b_re,
            &mut s.b_im,
            &mut s.ab,
        ] {
            // Every row a lane reads is written below first: grow, never clear.
            if v.len() < rows {
                v.resize(rows, [0.0; LANES]);
            }
        }
    }
    if let [a, b] = groups {
        let x: [f64; 2 * LANES] =
            std::array::from_fn(|l| if l < LANES { a.x[l] } else { b.x[l - LANES] });
        log_derivatives(&x, a.m, nmax, scratch);
    } else {
        log_derivatives(&groups[0].x, groups[0].m, nmax, scratch);
    }
    let mut out = [
        ([Default::default(); LANES], 0),
        ([Default::default(); LANES], 0),
    ];
    for (g, (group, s)) in groups.iter().zip(scratch.iter_mut()).enumerate() {
        let sink = sink.as_mut().map(|k| RowSink {
            rows: &mut *k.rows,
            stride: k.stride,
            group: k.group + g,
        });
        out[g] = passes::<M>(group, nmax, s, sink);
    }
    out
}

/// One group's coefficients from its logarithmic derivatives in `s`, then its sums and rows.
#[inline(always)]
fn passes<M: MulAdd>(
    group: &Group,
    nmax: usize,
    s: &mut LaneScratch,
    mut sink: Option<RowSink<'_>>,
) -> (Sums, usize) {
    let Group {
        ref x,
        real,
        m,
        cut,
        ..
    } = *group;
    let (iz_re, iz_im, ix) = reciprocals(x, m);
    let inv_m = m.inv();
    let k2 = inv_m * inv_m - 1.0;
    let mut psi_prev = [0.0; LANES];
    let mut psi = [0.0; LANES];
    let mut chi_prev = [0.0; LANES];
    let mut chi = [0.0; LANES];
    let mut nw = [0.0; LANES];
    for l in 0..LANES {
        let (sn, cs) = x[l].sin_cos();
        // ψ₋₁ = cos x, ψ₀ = sin x, χ₋₁ = −sin x, χ₀ = cos x (BH 4.89, χₙ = −x yₙ(x)).
        psi_prev[l] = cs;
        psi[l] = sn;
        chi_prev[l] = -sn;
        chi[l] = cs;
        nw[l] = wiscombe_terms(x[l]) as f64;
    }
    // Two passes over the orders: the coefficients and the tail test first, then the sums and the
    // rows from the stored coefficients. Each loop's orders then depend on each other only through
    // short chains (ψ, χ and the running maximum; the sums' additions), where one loop holding both
    // made every order wait on its two divisions before the next could start (measured: the lanes'
    // orders took 30 % longer so).
    let mut biggest: V = [0.0; LANES];
    let mut terms = [0.0; LANES];
    let mut live = [1.0; LANES];
    let (imr, imi, mr, mi) = (inv_m.re, inv_m.im, m.re, m.im);
    let mut reached = 0;
    for n in 1..=nmax {
        let nf = n as f64;
        let np1 = nf + 1.0;
        let w2 = 2.0 * nf + 1.0;
        let c1 = 2.0 * nf - 1.0;
        let (emr, emi, ex) = (s.e_mx_re[n], s.e_mx_im[n], s.e_x[n]);
        let ex_prev = s.e_x[n - 1];
        let (mut ar, mut ai, mut br, mut bi, mut ab) = (
            [0.0; LANES],
            [0.0; LANES],
            [0.0; LANES],
            [0.0; LANES],
            [0.0; LANES],
        );
        for l in 0..LANES {
            let below = nf < x[l];
            // ψ, χ from order n−1 to n.
            let t = c1 * ix[l];
            let up = M::ma(t, psi[l], -psi_prev[l]);
            let ratio = -ex_prev[l] * psi[l];
            let psi_n = if below { up } else { ratio };
            let chi_n = M::ma(t, chi[l], -chi_prev[l]);
            psi_prev[l] = psi[l];
            psi[l] = psi_n;
            chi_prev[l] = chi[l];
            chi[l] = chi_n;
            // Dₙ(mx) = Eₙ(mx) + (n+1)/(mx); pa = D/m + n/x, pb = m D + n/x.
            let (dr, di) = (M::ma(np1, iz_re[l], emr[l]), M::ma(np1, iz_im[l], emi[l]));
            let nx = nf * ix[l];
            let pa_r = M::ma(dr, imr, M::ma(-di, imi, nx));
            let pa_i = M::ma(dr, imi, di * imr);
            let pb_r = M::ma(dr, mr, M::ma(-di, mi, nx));
            let pb_i = M::ma(dr, mi, di * mr);
            // Numerators: below x, p ψₙ − ψₙ₋₁; above, ψₙ (Eₙ(mx)/m − Eₙ(x) + (n+1)/x (1/m² − 1))
            // and ψₙ (m Eₙ(mx) − Eₙ(x)) (the (n+1)/x parts cancelled, as in the scalar code).
            let p = psi[l];
            let q = if below { psi_prev[l] } else { 0.0 };
            let g = np1 * ix[l];
            let (fa_r, fa_i) = if below {
                (pa_r, pa_i)
            } else {
                (
                    M::ma(emr[l], imr, M::ma(-emi[l], imi, M::ma(g, k2.re, -ex[l]))),
                    M::ma(emr[l], imi, M::ma(emi[l], imr, g * k2.im)),
                )
            };
            let (fb_r, fb_i) = if below {
                (pb_r, pb_i)
            } else {
                (
                    M::ma(emr[l], mr, M::ma(-emi[l], mi, -ex[l])),
                    M::ma(emr[l], mi, emi[l] * mr),
                )
            };
            let (na_r, na_i) = (M::ma(fa_r, p, -q), fa_i * p);
            let (nb_r, nb_i) = (M::ma(fb_r, p, -q), fb_i * p);
            let (c, cp) = (chi[l], chi_prev[l]);
            let (ca_r, ca_i) = (M::ma(pa_r, c, -cp), pa_i * c);
            let (cb_r, cb_i) = (M::ma(pb_r, c, -cp), pb_i * c);
            let (a_r, a_i, a_abs) = coefficient::<M>(na_r, na_i, ca_r, ca_i);
            let (b_r, b_i, b_abs) = coefficient::<M>(nb_r, nb_i, cb_r, cb_i);
            ar[l] = a_r;
            ai[l] = a_i;
            br[l] = b_r;
            bi[l] = b_i;
            ab[l] = a_abs + b_abs;
            // The tail test of the scalar code, per lane: stop past Wiscombe's count at the first
            // term below TERM_CUTOFF of the largest.
            let size = term_size(w2, a_r, a_i, b_r, b_i);
            // (A plain comparison, not f64::max: a NaN size leaves `biggest` as it was, and the
            // lane's sums, not finite, send it to the scalar code anyway.)
            biggest[l] = if size > biggest[l] { size } else { biggest[l] };
            // Selects, not multiplications by 0/1: a finished lane's later orders may overflow.
            let stop = nf > nw[l] && size < TERM_CUTOFF * biggest[l];
            live[l] = if stop { 0.0 } else { live[l] };
            terms[l] += live[l];
        }
        s.a_re[n] = ar;
        s.a_im[n] = ai;
        s.b_re[n] = br;
        s.b_im[n] = bi;
        s.ab[n] = ab;
        reached = n;
        if live.iter().all(|&v| v == 0.0) {
            break;
        }
    }

    // Σ(2n+1)(|aₙ|² + |bₙ|²), Σ(2n+1)(absorption parts), Σ(2n+1)(−1)ⁿ(aₙ − bₙ) (re, im) and the g
    // sum (BH 4.62 as `coefficients::efficiencies`), over each lane's terms; the same tail test at
    // the angular sums' cutoff, the poles' sums over the terms it keeps, and the rows.
    let mut biggest: V = [0.0; LANES];
    let mut sca = [0.0; LANES];
    let mut abs = [0.0; LANES];
    let (mut back_re, mut back_im, mut gsum) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let (mut pa_re, mut pa_im, mut pb_re, mut pb_im) =
        ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let mut trim = [0.0; LANES];
    let mut trim_live = [1.0; LANES];
    let (mut f_re, mut f_im, mut t_re, mut t_im) =
        ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for n in 1..=reached {
        let nf = n as f64;
        let np1 = nf + 1.0;
        let w2 = 2.0 * nf + 1.0;
        // The g sum's weights (BH 4.62), the same for every lane.
        let own_w = w2 / (nf * np1);
        let cross_w = (nf - 1.0) * np1 / nf;
        let sign = if n % 2 == 0 { w2 } else { -w2 };
        // As `mie::batch`'s table computes it.
        let half_c = (2.0 * nf + 1.0) / (2.0 * nf * (nf + 1.0));
        let mut row = [[0.0; 4]; LANES];
        let (ar, ai, br, bi, ab) = (s.a_re[n], s.a_im[n], s.b_re[n], s.b_im[n], s.ab[n]);
        for l in 0..LANES {
            let (a_r, a_i, b_r, b_i) = (ar[l], ai[l], br[l], bi[l]);
            // Order n is one of the lane's terms (the first pass's count is a prefix).
            let on = nf <= terms[l];
            let size = term_size(w2, a_r, a_i, b_r, b_i);
            biggest[l] = if size > biggest[l] { size } else { biggest[l] };
            let add_sca = w2 * M::ma(a_r, a_r, M::ma(a_i, a_i, M::ma(b_r, b_r, b_i * b_i)));
            let add_abs = w2 * ab[l];
            sca[l] += if on { add_sca } else { 0.0 };
            abs[l] += if on { add_abs } else { 0.0 };
            let (d_r, d_i) = (a_r - b_r, a_i - b_i);
            let (s_r, s_i) = (a_r + b_r, a_i + b_i);
            let own = own_w * M::ma(a_r, b_r, a_i * b_i);
            let cross = cross_w
                * M::ma(
                    pa_re[l],
                    a_r,
                    M::ma(pa_im[l], a_i, M::ma(pb_re[l], b_r, pb_im[l] * b_i)),
                );
            back_re[l] += if on { sign * d_r } else { 0.0 };
            back_im[l] += if on { sign * d_i } else { 0.0 };
            gsum[l] += if on { own + cross } else { 0.0 };
            pa_re[l] = a_r;
            pa_im[l] = a_i;
            pb_re[l] = b_r;
            pb_im[l] = b_i;
            let cut_here = nf > nw[l] && size < cut * biggest[l];
            trim_live[l] = if cut_here { 0.0 } else { trim_live[l] };
            let keep = trim_live[l] != 0.0 && on;
            trim[l] += if keep { 1.0 } else { 0.0 };
            f_re[l] += if keep { w2 * s_r } else { 0.0 };
            f_im[l] += if keep { w2 * s_i } else { 0.0 };
            t_re[l] += if keep { sign * d_r } else { 0.0 };
            t_im[l] += if keep { sign * d_i } else { 0.0 };
            // Zero past the sums' terms and in the lanes past the group's spheres, so that a kernel
            // may run a sphere to its group's longest.
            let row_on = keep && l < real;
            row[l] = if row_on {
                [half_c * s_r, half_c * s_i, half_c * d_r, half_c * d_i]
            } else {
                [0.0; 4]
            };
        }
        if let Some(sink) = sink.as_mut() {
            sink.rows[(n - 1) * sink.stride + sink.group] = row;
        }
    }
    let sums = std::array::from_fn(|l| {
        (
            (
                terms[l] as usize,
                sca[l],
                abs[l],
                Complex64::new(back_re[l], back_im[l]),
                gsum[l],
            ),
            (
                trim[l] as usize,
                Complex64::new(f_re[l], f_im[l]),
                Complex64::new(t_re[l], t_im[l]),
            ),
        )
    });
    (sums, reached)
}

/// (2n+1)(|aₙ| + |bₙ|) with |·| the L1 norm, the size both tail tests compare (`w2` = 2n+1).
#[inline(always)]
fn term_size(w2: f64, a_r: f64, a_i: f64, b_r: f64, b_i: f64) -> f64 {
    w2 * ((a_r.abs() + a_i.abs()) + (b_r.abs() + b_i.abs()))
}

/// One coefficient from its numerator N and the χ-part C of its denominator D = N − iC (BH 4.88
/// written as in `coefficients`): c = N/D = N·D̄/|D|², and its absorption part
/// Re c − |c|² = Re(N·conj(D − N))/|D|² = −Im(N·C̄)/|D|², a product, so it stays ≥ 0 without the
/// cancellation of Qext − Qsca (the scalar code's r/(r − i) form, one division instead of two).
/// Returns (re, im, absorption).
#[inline(always)]
fn coefficient<M: MulAdd>(nr: f64, ni: f64, cr: f64, ci: f64) -> (f64, f64, f64) {
    let (dr, di) = (nr + ci, ni - cr);
    let inv = 1.0 / M::ma(dr, dr, di * di).max(f64::MIN_POSITIVE);
    let re = M::ma(nr, dr, ni * di) * inv;
    let im = M::ma(ni, dr, -(nr * di)) * inv;
    let ab = M::ma(nr, ci, -(ni * cr)) * inv;
    (re, im, ab)
}

/// The lanes' results of one call: per group, its sums and the last order reached.
type Results = [(Sums, usize); 2];

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn lanes_avx512(g: &[Group], n: usize, s: &mut [LaneScratch], k: Option<RowSink<'_>>) -> Results {
    lanes_body::<Fused>(g, n, s, k)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lanes_avx2(g: &[Group], n: usize, s: &mut [LaneScratch], k: Option<RowSink<'_>>) -> Results {
    lanes_body::<Fused>(g, n, s, k)
}

fn dispatch(g: &[Group], n: usize, s: &mut [LaneScratch], k: Option<RowSink<'_>>) -> Results {
    match simd::level() {
        // SAFETY: `simd::level` returns this level only where its features were detected at run
        // time.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { lanes_avx512(g, n, s, k) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { lanes_avx2(g, n, s, k) },
        Level::Baseline => lanes_body::<Plain>(g, n, s, k),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane agrees with the scalar coefficients to 1e-12 of the largest term and keeps the same
    /// number of terms, across the domain's corners: tiny and large x, both ψ branches in one group,
    /// absorbing and nearly index-matched spheres, groups of every length.
    #[test]
    fn lanes_match_the_scalar_coefficients() {
        let groups: Vec<Vec<f64>> = vec![
            vec![1e-6, 3e-6, 1e-5],
            vec![0.1, 0.5, 0.99, 1.0, 1.01, 2.0, 7.9, 8.1],
            (0..8).map(|i| 150.0 + 0.031 * i as f64).collect(),
            (0..5).map(|i| 23.0 + 37.0 * i as f64).collect(),
            vec![343.7],
            vec![3000.0, 3000.2, 2999.9, 3001.0, 3000.5, 3000.7, 3000.1],
            vec![2.0e4, 2.0e4 + 0.3],
            // Two groups sharing the start and the downward recurrence: a panel's 15 radii, and
            // groups of very different top orders (the first group's recurrence starts far above
            // its own).
            (0..15).map(|i| 200.0 + 0.033 * i as f64).collect(),
            (0..12)
                .map(|i| {
                    if i < 8 {
                        0.5 + i as f64
                    } else {
                        900.0 + i as f64
                    }
                })
                .collect(),
        ];
        let ms = [
            Complex64::new(1.333, 0.0),
            Complex64::new(1.333, 1e-9),
            Complex64::new(1.5, 0.1),
            Complex64::new(1.0001, 0.0),
            Complex64::new(10.0, 10.0),
            Complex64::new(0.5, 0.0),
        ];
        let mut scratch = vec![LaneScratch::default(), LaneScratch::default()];
        let mut out = vec![MieCoefficients::default(); 2 * LANES];
        for m in ms {
            for xs in &groups {
                compute_lanes(xs, m, 0.0, true, &mut out, &mut scratch, None).unwrap();
                for (l, &x) in xs.iter().enumerate() {
                    let one = MieCoefficients::new(x, m).unwrap();
                    let got = &out[l];
                    assert_eq!(got.terms(), one.terms(), "x = {x}, m = {m}");
                    let scale = one
                        .a()
                        .iter()
                        .chain(one.b())
                        .map(|c| c.norm())
                        .fold(0.0, f64::max);
                    // Near m = 1 the numerators cancel to |m − 1| of their parts, so either code's
                    // rounding is ε/|m − 1| of the coefficients: at m = 1.0001, x = 1.01 the two
                    // differ by 1.6e-12 of a₁, and a 50-digit evaluation (mpmath, BH 4.53) puts the
                    // lanes' fused a₁ at 8e-13 of it, the scalar code at 2.4e-12.
                    // And both codes' recurrences carry about ε per order over ~x orders, which
                    // a sharp resonance amplifies: at x = 200.231, m = 1.333 a 40-digit mpmath
                    // evaluation puts the scalar a₂₁₂ at 2.2e-12 of the truth, the lanes' at
                    // 3.9e-12 (both about 20·x·ε), so the two may differ by twice that.
                    let tol =
                        1e-12 + 4.0 * f64::EPSILON / (m - 1.0).norm() + 64.0 * x * f64::EPSILON;
                    for (what, u, v) in [("a", got.a(), one.a()), ("b", got.b(), one.b())] {
                        for (n, (p, q)) in u.iter().zip(v).enumerate() {
                            assert!(
                                (p - q).norm() <= tol * scale,
                                "x = {x}, m = {m}: {what}_{} = {p} vs {q}",
                                n + 1
                            );
                        }
                    }
                    let (e, f) = (got.efficiencies(), one.efficiencies());
                    // Qback is a cancelling sum (near m = 1 it is 1e-9 of Qsca): its rounding is
                    // measured against Qsca.
                    for (p, q, what, floor) in [
                        (e.qext, f.qext, "qext", 0.0),
                        (e.qsca, f.qsca, "qsca", 0.0),
                        (e.qback, f.qback, "qback", f.qsca),
                        (e.g, f.g, "g", 0.0),
                    ] {
                        assert!(
                            (p - q).abs() <= 1e-11 * q.abs().max(floor).max(1e-300),
                            "x = {x}, m = {m}: {what} {p} vs {q}"
                        );
                    }
                    assert!((e.qabs - f.qabs).abs() <= 1e-11 * f.qext.max(1e-300));
                }
            }
        }
    }

    /// The lanes' count of terms for the angular sums is the rule of `mie::batch` (first term past
    /// Wiscombe's count below the cutoff times the largest), and the poles' sums are over those terms.
    #[test]
    fn trimmed_counts_and_pole_sums_follow_the_cutoff() {
        let xs: Vec<f64> = (0..8).map(|i| 20.0 + 47.3 * i as f64).collect();
        let m = Complex64::new(1.333, 1e-9);
        let mut out = vec![MieCoefficients::default(); LANES];
        let mut scratch = [LaneScratch::default()];
        for cut in [1e-12, 1e-6] {
            compute_lanes(&xs, m, cut, true, &mut out, &mut scratch, None).unwrap();
            for (c, &x) in out.iter().zip(&xs) {
                let size =
                    |i: usize| (2 * i + 3) as f64 * (c.a()[i].l1_norm() + c.b()[i].l1_norm());
                let biggest = (0..c.terms()).map(size).fold(0.0, f64::max);
                let nw = wiscombe_terms(x).min(c.terms());
                let want = (nw..c.terms())
                    .find(|&i| size(i) < cut * biggest)
                    .unwrap_or(c.terms());
                let t = c.sums.unwrap();
                assert_eq!(t.trimmed, want, "x = {x}, cutoff {cut}");
                assert!(t.trimmed < c.terms());
                let (mut f, mut b) = (Complex64::default(), Complex64::default());
                for i in 0..t.trimmed {
                    let w = (2 * i + 3) as f64;
                    let sign = if i % 2 == 0 { -w } else { w };
                    f += w * (c.a()[i] + c.b()[i]);
                    b += sign * (c.a()[i] - c.b()[i]);
                }
                assert!((t.forward_trimmed - f).norm() <= 1e-12 * f.norm());
                assert!((t.back_trimmed - b).norm() <= 1e-12 * f.norm());
            }
        }
    }

    #[test]
    fn bad_groups_are_refused() {
        let mut s = vec![LaneScratch::default(), LaneScratch::default()];
        let mut out = vec![MieCoefficients::default(); 2 * LANES + 1];
        let m = Complex64::new(1.33, 0.0);
        assert!(compute_lanes(&[], m, 0.0, true, &mut out, &mut s, None).is_err());
        let many = [1.0; 2 * LANES + 1];
        assert!(compute_lanes(&many, m, 0.0, true, &mut out, &mut s, None).is_err());
        // Two groups need two scratches.
        let two = [1.0; LANES + 1];
        assert!(compute_lanes(&two, m, 0.0, true, &mut out, &mut s[..1], None).is_err());
        assert!(compute_lanes(&[1.0, -1.0], m, 0.0, true, &mut out, &mut s, None).is_err());
        assert!(compute_lanes(&[1.0], m, 0.0, true, &mut [], &mut s, None).is_err());
    }
}
