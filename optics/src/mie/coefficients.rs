//! The Lorenz–Mie coefficients aₙ, bₙ of a homogeneous sphere, and the efficiencies that follow from
//! them alone.
//!
//! ## Method
//! Bohren & Huffman (1983) §4.8 write
//!
//! ```text
//! aₙ = [(Dₙ(mx)/m + n/x) ψₙ(x) − ψₙ₋₁(x)] / [(Dₙ(mx)/m + n/x) ξₙ(x) − ξₙ₋₁(x)]      (BH 4.88)
//! bₙ = [(m Dₙ(mx) + n/x) ψₙ(x) − ψₙ₋₁(x)] / [(m Dₙ(mx) + n/x) ξₙ(x) − ξₙ₋₁(x)]
//! ```
//!
//! with ψₙ, ξₙ = ψₙ − iχₙ the Riccati–Bessel functions and Dₙ = ψₙ'/ψₙ the logarithmic derivative.
//! Four choices make this stable and exact over the whole domain:
//!
//! 1. **Dₙ by downward recurrence started from Lentz's continued fraction** (Lentz 1976, Appl. Opt. 15,
//!    668; the modified algorithm of Thompson & Barnett 1986, J. Comput. Phys. 64, 490), at the top
//!    order actually used, so the start is exact whatever |mx| (see [`super::logderiv`]). Starting
//!    only ≈16 orders above |mx| is 0.34 % off in Qsca at x = 1e4 (PHYSICS.md §3).
//! 2. The recurrence is carried for the **regular part** Eₙ(z) = Dₙ(z) − (n+1)/z. The singular
//!    parts of Dₙ(mx) and Dₙ(x) cancel analytically in the numerators, which keeps aₙ and bₙ to full
//!    relative precision in the Rayleigh limit (x = 1e-6) instead of losing ~x² to cancellation.
//! 3. ψₙ by upward recurrence only while n < x, where it is stable; above x by the ratio
//!    ψₙ = −Eₙ₋₁(x) ψₙ₋₁, which is stable where ψₙ decays (Wiscombe 1980, Appl. Opt. 19, 1505 §III).
//!    χₙ always upward (it is the dominant solution).
//! 4. Each coefficient is formed as aₙ = r/(r − i) with r = numerator / (χ-part of the denominator).
//!    Writing r = s + it gives Re aₙ − |aₙ|² = −t/|r − i|² exactly, so the absorption efficiency is a
//!    sum of non-negative terms computed without the cancellation of Qext − Qsca, and Qext is *defined*
//!    as Qsca + Qabs, so that Qsca ≤ Qext and Qabs ≥ 0 hold by construction.
//!
//! ## Number of terms
//! Wiscombe's criterion N = x + 4.05 x^⅓ + 2 converges Qext, Qsca and the forward amplitude, but the
//! backscatter amplitude at x = 1e4 still moves at 1e-6 for 20–40 more terms (PHYSICS.md §3). We compute
//! coefficients up to `x + 10 x^⅓ + 8` and keep terms until (2n+1)(|aₙ| + |bₙ|) falls below 1e-22 of
//! the largest, past Wiscombe's N — far enough that the backward sum, whose magnitude can be 1e-5 of the
//! forward one, is converged to rounding as well.

use num_complex::Complex64;

use super::logderiv;
use super::{M_IM_MAX, M_IM_MIN, M_RE_MAX, M_RE_MIN, X_MAX, X_MIN};
use crate::OpticsError;

/// Relative size, against the largest term, below which a term (2n+1)(|aₙ|+|bₙ|) is negligible for
/// every sum we form, the backward one included.
pub(super) const TERM_CUTOFF: f64 = 1e-22;

/// Wiscombe's (1980) number of terms, eq. in §II of Appl. Opt. 19, 1505, as used by MIEV0:
/// x + 4x^⅓ + 1 for x ≤ 8, x + 4.05x^⅓ + 2 for 8 < x < 4200, x + 4x^⅓ + 2 beyond.
pub fn wiscombe_terms(x: f64) -> usize {
    let c = x.cbrt();
    let n = if x <= 8.0 {
        x + 4.0 * c + 1.0
    } else if x < 4200.0 {
        x + 4.05 * c + 2.0
    } else {
        x + 4.0 * c + 2.0
    };
    n.max(1.0) as usize
}

/// The highest order for which coefficients are computed before the tail test trims them.
pub(crate) fn max_order(x: f64) -> usize {
    // The tail test keeps about x + 8.9 x^⅓ terms at large x (and 6 at x = 0.1); this leaves a margin,
    // which the test `tail_test_stops_below_the_top_order` checks.
    (x + 10.0 * x.cbrt() + 8.0).ceil() as usize
}

/// Check a sphere against the validated domain: x ∈ [1e-6, 1e5], Re m ∈ [0.5, 10], Im m ∈ [0, 10].
pub fn check_domain(x: f64, m: Complex64) -> Result<(), OpticsError> {
    OpticsError::check_range("x", x, X_MIN, X_MAX)?;
    OpticsError::check_range("m.re", m.re, M_RE_MIN, M_RE_MAX)?;
    OpticsError::check_range("m.im", m.im, M_IM_MIN, M_IM_MAX)?;
    Ok(())
}

/// Complex division p/q by Smith's algorithm (Smith 1962, CACM 5, 435), which never forms |q|² and so
/// neither overflows nor underflows where the quotient is representable.
#[inline]
pub(crate) fn cdiv(p: Complex64, q: Complex64) -> Complex64 {
    if q.re.abs() >= q.im.abs() {
        let r = q.im / q.re;
        let d = q.re + q.im * r;
        Complex64::new((p.re + p.im * r) / d, (p.im - p.re * r) / d)
    } else {
        let r = q.re / q.im;
        let d = q.re * r + q.im;
        Complex64::new((p.re * r + p.im) / d, (p.im * r - p.re) / d)
    }
}

/// One coefficient from its numerator N and the χ-part C of its denominator (denominator N − iC),
/// returning the coefficient and its absorption part Re c − |c|² (≥ 0 for a passive sphere).
#[inline]
fn coefficient(num: Complex64, chi: Complex64) -> (Complex64, f64) {
    if num.l1_norm() <= chi.l1_norm() {
        // c = r / (r − i), r = N/C = s + it:  c = (|r|² − t + i s)/den,  Re c − |c|² = −t/den.
        let r = cdiv(num, chi);
        let den = r.re * r.re + (r.im - 1.0) * (r.im - 1.0);
        let rr = r.norm_sqr();
        (Complex64::new((rr - r.im) / den, r.re / den), -r.im / den)
    } else {
        // c = 1 / (1 − i w), w = C/N = u + iv:  c = ((1+v) + i u)/den,  Re c − |c|² = v/den.
        let w = cdiv(chi, num);
        let den = (1.0 + w.im) * (1.0 + w.im) + w.re * w.re;
        (Complex64::new((1.0 + w.im) / den, w.re / den), w.im / den)
    }
}

/// Sums over the terms that `coefficient_lanes` forms while computing them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TermSums {
    /// Σ(2n+1)(−1)ⁿ(aₙ − bₙ) over every term (Qback).
    pub back: Complex64,
    /// The g sum of [`MieCoefficients::efficiencies`].
    pub g: f64,
    /// Terms before the first one past Wiscombe's count below the lanes' sum cutoff times the
    /// largest (all of them with no cutoff): what the batched angular sums use.
    pub trimmed: usize,
    /// Σ(2n+1)(aₙ + bₙ) and Σ(2n+1)(−1)ⁿ(aₙ − bₙ) over the `trimmed` terms: 2 S(0°) and −2 S1(180°).
    pub forward_trimmed: Complex64,
    pub back_trimmed: Complex64,
}

/// The coefficients aₙ, bₙ (n = 1…N) of one sphere, with the buffers to compute the next one without
/// allocating. Keep one per thread and call [`MieCoefficients::compute`] for each sphere.
#[derive(Debug, Clone, Default)]
pub struct MieCoefficients {
    pub(super) x: f64,
    pub(super) m: Complex64,
    pub(super) a: Vec<Complex64>,
    pub(super) b: Vec<Complex64>,
    /// Σ(2n+1)(|aₙ|²+|bₙ|²)
    pub(super) sca_sum: f64,
    /// Σ(2n+1)(Re aₙ − |aₙ|² + Re bₙ − |bₙ|²)
    pub(super) abs_sum: f64,
    /// Sums the code that computed the coefficients formed on the way (`coefficient_lanes`).
    pub(super) sums: Option<TermSums>,
    /// N, the number of terms kept (`a` and `b` hold them, unless a [`super::BatchEvaluator`] was
    /// told not to copy them out of its lanes).
    pub(super) n_terms: usize,
    e_mx: Vec<Complex64>,
    e_x: Vec<f64>,
}

impl MieCoefficients {
    /// Coefficients for size parameter `x` and relative index `m = n + iκ` (κ ≥ 0 absorbs).
    pub fn new(x: f64, m: Complex64) -> Result<Self, OpticsError> {
        let mut c = Self::default();
        c.compute(x, m)?;
        Ok(c)
    }

    /// Recompute for another sphere, reusing this value's buffers.
    pub fn compute(&mut self, x: f64, m: Complex64) -> Result<(), OpticsError> {
        check_domain(x, m)?;
        self.x = x;
        self.m = m;
        let nmax = max_order(x);
        let z = m * x;
        logderiv::regular_part_complex(z, nmax, &mut self.e_mx);
        logderiv::regular_part_real(x, nmax, &mut self.e_x);
        self.a.clear();
        self.b.clear();
        self.sca_sum = 0.0;
        self.abs_sum = 0.0;
        self.sums = None;

        let inv_m = m.inv();
        let inv_m2_minus_1 = inv_m * inv_m - 1.0;
        let inv_z = z.inv();
        let inv_x = 1.0 / x;
        let (sin_x, cos_x) = x.sin_cos();
        // ψ₋₁ = cos x, ψ₀ = sin x, χ₋₁ = −sin x, χ₀ = cos x (BH 4.89 with χₙ = −x yₙ(x)).
        let (mut psi_prev, mut psi) = (cos_x, sin_x);
        let (mut chi_prev, mut chi) = (-sin_x, cos_x);
        let nw = wiscombe_terms(x);
        let mut biggest = 0.0f64;

        for n in 1..=nmax {
            let nf = n as f64;
            // Advance ψ and χ from order n−1 to n.
            let psi_n = if nf < x {
                (2.0 * nf - 1.0) * inv_x * psi - psi_prev
            } else {
                -self.e_x[n - 1] * psi
            };
            let chi_n = (2.0 * nf - 1.0) * inv_x * chi - chi_prev;
            psi_prev = psi;
            psi = psi_n;
            chi_prev = chi;
            chi = chi_n;

            let e_mx = self.e_mx[n];
            let np1 = nf + 1.0;
            // Dₙ(mx)/m + n/x and m Dₙ(mx) + n/x, with Dₙ(mx) = Eₙ(mx) + (n+1)/(mx).
            let d_mx = e_mx + np1 * inv_z;
            let pa = d_mx * inv_m + nf * inv_x;
            let pb = d_mx * m + nf * inv_x;
            let (num_a, num_b) = if nf < x {
                (pa * psi - psi_prev, pb * psi - psi_prev)
            } else {
                // ψₙ₋₁ = ψₙ (Dₙ(x) + n/x): numerators ψₙ (Dₙ(mx)/m − Dₙ(x)) and ψₙ (m Dₙ(mx) − Dₙ(x))
                // with the (n+1)/x parts cancelled analytically.
                let e_x = self.e_x[n];
                let da = e_mx * inv_m - e_x + np1 * inv_x * inv_m2_minus_1;
                let db = e_mx * m - e_x;
                (da * psi, db * psi)
            };
            let (an, abs_a) = coefficient(num_a, pa * chi - chi_prev);
            let (bn, abs_b) = coefficient(num_b, pb * chi - chi_prev);
            let w = 2.0 * nf + 1.0;
            let size = w * (an.l1_norm() + bn.l1_norm());
            biggest = biggest.max(size);
            if n > nw && size < TERM_CUTOFF * biggest {
                break;
            }
            self.a.push(an);
            self.b.push(bn);
            self.sca_sum += w * (an.norm_sqr() + bn.norm_sqr());
            self.abs_sum += w * (abs_a + abs_b);
        }
        self.n_terms = self.a.len();
        Ok(())
    }

    /// Size parameter x.
    pub fn x(&self) -> f64 {
        self.x
    }

    /// Relative refractive index m = n + iκ.
    pub fn m(&self) -> Complex64 {
        self.m
    }

    /// Number of terms N kept: `a()[n-1]` is aₙ for n = 1…N.
    pub fn terms(&self) -> usize {
        self.n_terms
    }

    /// Electric coefficients a₁…a_N (Bohren & Huffman convention); empty for the coefficients of a
    /// [`super::BatchEvaluator`] made [`without_coefficient_vectors`](super::BatchEvaluator::without_coefficient_vectors)
    /// (their efficiencies and [`terms`](Self::terms) are still there).
    pub fn a(&self) -> &[Complex64] {
        &self.a
    }

    /// Magnetic coefficients b₁…b_N (empty where [`a`](Self::a) is).
    pub fn b(&self) -> &[Complex64] {
        &self.b
    }

    /// Efficiencies and the asymmetry parameter (BH 4.61, 4.62, Wiscombe 1979 eq. 8, and Qback as in
    /// the crate docs).
    pub fn efficiencies(&self) -> Efficiencies {
        let x2 = self.x * self.x;
        let qsca = 2.0 * self.sca_sum / x2;
        // Each term of the absorption sum is ≥ 0 in exact arithmetic for κ ≥ 0 (choice 4 above); at a
        // subnormal κ (5e-324) their rounding can still leave the sum at −5e-324, which the
        // edge-drawing proptest found: a passive sphere's Qabs is never below 0.
        let qabs = (2.0 * self.abs_sum / x2).max(0.0);
        let (back, gsum) = self
            .sums
            .map_or_else(|| self.back_and_g_sums(), |s| (s.back, s.g));
        let g = if self.sca_sum > 0.0 {
            4.0 * gsum / (x2 * qsca)
        } else {
            0.0
        };
        Efficiencies {
            qext: qsca + qabs,
            qsca,
            qabs,
            qback: back.norm_sqr() / x2,
            g,
        }
    }

    /// Σ(2n+1)(−1)ⁿ(aₙ − bₙ) and Σ[(2n+1)/(n(n+1)) Re aₙb̄ₙ + n(n+2)/(n+1) Re(aₙā ₙ₊₁ + bₙb̄ₙ₊₁)].
    fn back_and_g_sums(&self) -> (Complex64, f64) {
        let mut back = Complex64::new(0.0, 0.0);
        let mut gsum = 0.0;
        let n_terms = self.a.len();
        for i in 0..n_terms {
            let n = (i + 1) as f64;
            let (an, bn) = (self.a[i], self.b[i]);
            let sign = if i % 2 == 0 { -1.0 } else { 1.0 }; // (−1)ⁿ
            back += (2.0 * n + 1.0) * sign * (an - bn);
            gsum += (2.0 * n + 1.0) / (n * (n + 1.0)) * (an * bn.conj()).re;
            if i + 1 < n_terms {
                let (an1, bn1) = (self.a[i + 1], self.b[i + 1]);
                gsum += n * (n + 2.0) / (n + 1.0) * (an * an1.conj() + bn * bn1.conj()).re;
            }
        }
        (back, gsum)
    }
}

/// Cross-section efficiencies of one sphere (cross-section / πr²) and its asymmetry parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Efficiencies {
    /// Extinction, = 4 Re S(0°)/x² (optical theorem) = Qsca + Qabs.
    pub qext: f64,
    /// Scattering.
    pub qsca: f64,
    /// Absorption, ≥ 0; exactly 0 for real m.
    pub qabs: f64,
    /// Backscatter, |Σ(2n+1)(−1)ⁿ(aₙ − bₙ)|²/x² = 4π (dC_sca/dΩ)(180°)/(πr²); may exceed Qext.
    pub qback: f64,
    /// Asymmetry parameter g = ⟨cos θ⟩ (0 when nothing scatters).
    pub g: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tail test must stop on its own, below the top order computed, everywhere in the domain;
    /// otherwise terms that still matter would be cut.
    #[test]
    fn tail_test_stops_below_the_top_order() {
        let mut c = MieCoefficients::default();
        for k in 0..=44 {
            let x = 1e-6 * 10f64.powf(k as f64 * 11.0 / 44.0);
            for m in [
                Complex64::new(1.333, 0.0),
                Complex64::new(0.5, 0.0),
                Complex64::new(10.0, 10.0),
                Complex64::new(1.5, 0.1),
                Complex64::new(1.0001, 0.0),
            ] {
                c.compute(x, m).unwrap();
                assert!(
                    c.terms() < max_order(x),
                    "x = {x}, m = {m}: kept {} of {}",
                    c.terms(),
                    max_order(x)
                );
                assert!(c.terms() >= wiscombe_terms(x), "x = {x}, m = {m}");
            }
        }
    }
}
