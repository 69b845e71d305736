//! The logarithmic derivative Dₙ(z) = ψₙ'(z)/ψₙ(z) of the Riccati–Bessel function, carried as its
//! regular part Eₙ(z) = Dₙ(z) − (n+1)/z.
//!
//! Dₙ obeys Dₙ₋₁ = n/z − 1/(Dₙ + n/z) (BH 4.89), which is stable downward. In terms of Eₙ the same
//! recurrence reads
//!
//! ```text
//! Eₙ₋₁(z) = −1 / ((2n+1)/z + Eₙ(z))
//! ```
//!
//! and Eₙ → −z/(2n+3) as z → 0, so Eₙ is small exactly where Dₙ is large and nothing cancels.
//!
//! The start value at the top order comes from the continued fraction for the ratio of Bessel
//! functions J_{n−½}/J_{n+½} (Lentz 1976, Appl. Opt. 15, 668, eq. 5; Wiscombe 1979 §5):
//!
//! ```text
//! Eₙ(z) = −1 / ( (2n+3)/z − 1/( (2n+5)/z − 1/( (2n+7)/z − … )))
//! ```
//!
//! evaluated by the modified Lentz method (Thompson & Barnett 1986, J. Comput. Phys. 64, 490) until the
//! relative change of a step is below 1e-16. It converges for every z ≠ 0; the number of steps grows
//! like max(0, |z| − n), so the start is exact at any |mx| without guessing how far above |mx| to begin.

use num_complex::Complex64;

/// Lentz's "tiny", which stands in for an exact zero in a partial denominator.
const TINY: f64 = 1e-300;
const LENTZ_EPS: f64 = 1e-16;

/// Fill `e[0..=nmax]` with Eₙ(z) for complex z.
pub(crate) fn regular_part_complex(z: Complex64, nmax: usize, e: &mut Vec<Complex64>) {
    e.clear();
    e.resize(nmax + 1, Complex64::new(0.0, 0.0));
    let inv_z = z.inv();
    e[nmax] = lentz_start_complex(inv_z, nmax);
    for n in (1..=nmax).rev() {
        let mut w = (2.0 * n as f64 + 1.0) * inv_z + e[n];
        if w.re == 0.0 && w.im == 0.0 {
            w.re = TINY;
        }
        e[n - 1] = -super::coefficients::cdiv(Complex64::new(1.0, 0.0), w);
    }
}

/// Fill `e[0..=nmax]` with Eₙ(x) for real x.
pub(crate) fn regular_part_real(x: f64, nmax: usize, e: &mut Vec<f64>) {
    e.clear();
    e.resize(nmax + 1, 0.0);
    let inv_x = 1.0 / x;
    e[nmax] = lentz_start_real(inv_x, nmax);
    for n in (1..=nmax).rev() {
        let mut w = (2.0 * n as f64 + 1.0) * inv_x + e[n];
        if w == 0.0 {
            w = TINY;
        }
        e[n - 1] = -1.0 / w;
    }
}

/// Eₙ(z) from the continued fraction, modified Lentz method, for f = b₀ − 1/(b₁ − 1/(b₂ − …)),
/// b_k = (2n + 3 + 2k)/z, and Eₙ = −1/f.
pub(super) fn lentz_start_complex(inv_z: Complex64, n: usize) -> Complex64 {
    let one = Complex64::new(1.0, 0.0);
    let tiny = Complex64::new(TINY, 0.0);
    let b = |k: usize| (2.0 * (n + k) as f64 + 3.0) * inv_z;
    let mut f = b(0);
    if f.l1_norm() == 0.0 {
        f = tiny;
    }
    let mut c = f;
    let mut d = Complex64::new(0.0, 0.0);
    // The continued fraction converges within about |z| − n + O(|z|^⅓) steps; the cap is far above.
    let cap = 100_000 + 4 * (1.0 / inv_z.norm()) as usize;
    for k in 1..cap {
        let bk = b(k);
        d = bk - d;
        if d.l1_norm() == 0.0 {
            d = tiny;
        }
        c = bk - super::coefficients::cdiv(one, c);
        if c.l1_norm() == 0.0 {
            c = tiny;
        }
        d = super::coefficients::cdiv(one, d);
        let delta = c * d;
        f *= delta;
        if (delta - one).l1_norm() < LENTZ_EPS {
            break;
        }
    }
    -super::coefficients::cdiv(one, f)
}

pub(super) fn lentz_start_real(inv_x: f64, n: usize) -> f64 {
    let b = |k: usize| (2.0 * (n + k) as f64 + 3.0) * inv_x;
    let mut f = b(0);
    if f == 0.0 {
        f = TINY;
    }
    let mut c = f;
    let mut d = 0.0;
    let cap = 100_000 + 4 * (1.0 / inv_x) as usize;
    for k in 1..cap {
        let bk = b(k);
        d = bk - d;
        if d == 0.0 {
            d = TINY;
        }
        c = bk - 1.0 / c;
        if c == 0.0 {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < LENTZ_EPS {
            break;
        }
    }
    -1.0 / f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// E₀(z) = cot z − 1/z in closed form; the recurrence from the continued fraction must land on it.
    #[test]
    fn recurrence_lands_on_closed_form_at_order_zero() {
        for &(re, im) in &[
            (0.5, 0.0),
            (3.0, 0.1),
            (13.33, 1e-4),
            (150.0, 2.0),
            (1.0e-3, 1e-3),
        ] {
            let z = Complex64::new(re, im);
            let mut e = Vec::new();
            regular_part_complex(z, super::super::coefficients::max_order(z.norm()), &mut e);
            // cot z − 1/z cancels at small |z|: use its series −z/3 − z³/45 − 2z⁵/945 there.
            let exact = if z.norm() < 1e-2 {
                -z / 3.0 - z * z * z / 45.0 - 2.0 * z.powi(5) / 945.0
            } else {
                z.cos() / z.sin() - z.inv()
            };
            let err = (e[0] - exact).norm() / exact.norm().max(1e-300);
            assert!(
                err < 1e-12,
                "z = {z}: E0 = {}, exact {exact}, rel {err}",
                e[0]
            );
        }
        for &x in &[1e-6, 0.1, 1.0, 7.5, 100.0, 1234.5] {
            let mut e = Vec::new();
            regular_part_real(x, super::super::coefficients::max_order(x), &mut e);
            let exact = 1.0 / x.tan() - 1.0 / x;
            let err = (e[0] - exact).abs() / exact.abs();
            // cot x − 1/x cancels at small x: compare with its series −x/3 − x³/45 there.
            let exact = if x < 1e-3 {
                -x / 3.0 - x * x * x / 45.0
            } else {
                exact
            };
            let err = err.min((e[0] - exact).abs() / exact.abs());
            assert!(
                err < 1e-11,
                "x = {x}: E0 = {}, exact {exact}, rel {err}",
                e[0]
            );
        }
    }

    /// Starting the continued fraction at order n must agree with starting it higher and recurring down.
    #[test]
    fn start_is_independent_of_the_starting_order() {
        let z = Complex64::new(1.333e4, 1.333e-4);
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        regular_part_complex(z, 10_500, &mut lo);
        regular_part_complex(z, 20_000, &mut hi);
        for n in [0, 1, 100, 5000, 10_000, 10_500] {
            let err = (lo[n] - hi[n]).norm() / hi[n].norm();
            assert!(err < 1e-12, "n = {n}: {} vs {} ({err})", lo[n], hi[n]);
        }
    }
}
