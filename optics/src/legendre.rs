//! Legendre moments of a tabulated phase function, and the δ-M truncation of discrete-ordinates codes.
//!
//! ## Convention
//! The moments are those of DISORT's `PMOM` (Stamnes et al. 1988, Appl. Opt. 27, 2502; the DISORT
//! 2.0 documentation, `DISORT.txt`, "PMOM"):
//!
//! `χ_l = ½ ∫₋₁¹ P(μ) P_l(μ) dμ / (½ ∫₋₁¹ P(μ) dμ)`,  so that `P(μ) / (½ ∫ P dμ) = Σ_l (2l + 1) χ_l P_l(μ)`,
//!
//! with `P_l` the Legendre polynomials and μ = cos θ. χ₀ = 1 by construction (the table's P11,
//! normalised to 4π, has ½ ∫ P dμ = 1 already; dividing by the integral as computed keeps χ₀ = 1
//! exact whatever the table's own rounding), and χ₁ = g, the asymmetry parameter.
//!
//! ## Quadrature on the table's angles
//! A table gives P11 only at its angles, so the integral needs a model between them. Here it is a
//! cubic Hermite interpolant of ln P11 in θ on each interval of the table's grid: slopes from the
//! parabola through each node and its two neighbours (the three-point derivative for uneven steps),
//! and zero slope at θ = 0° and 180°, where every phase function of a direction is even in θ. The
//! logarithm is what makes the forward peak integrable from a table: near 0° P11 falls by orders of
//! magnitude per degree, close to an exponential in θ, which a polynomial in ln P follows and a
//! polynomial in P does not (it overshoots and goes negative). Each interval is then integrated by
//! Gauss–Legendre in θ (`½ ∫₀^π P(θ) P_l(cos θ) sin θ dθ`) with enough nodes for the highest
//! moment's oscillation over that interval (`P_l(cos θ)` has about `(l + ½) h / π` half-periods on
//! an interval of width h), so that the only error left is the interpolant's.
//!
//! ## δ-M (Wiscombe 1977, J. Atmos. Sci. 34, 1408)
//! An `N`-stream discrete-ordinates solution (`N` = DISORT's `NSTR`, the number of streams in both
//! hemispheres together, even) represents the phase function by its first `N` moments. δ-M moves
//! the fraction `f = χ_N` (Wiscombe's `χ_{2M}`, with `M = N/2` streams per hemisphere) of the
//! scattering into the forward direction and keeps the rest as
//! `χ'_l = (χ_l − f) / (1 − f)`, `l = 0 … N−1` (Wiscombe eq. 8), with the optical depth and
//! single-scattering albedo scaled to `τ' = (1 − ω f) τ` and `ω' = (1 − f) ω / (1 − ω f)` (eqs. 13, 14).
//! DISORT does this itself from the full moments (`DELTAM = .TRUE.`); [`delta_m`] states the same
//! numbers for a code that does not.

use crate::OpticsError;
use crate::quadrature::{self, GaussLegendre};

/// The most moments [`moments`] computes.
pub const MAX_MOMENTS: usize = 20_000;

/// Angles must start at 0° and end at 180° to within this (degrees).
pub const ENDPOINT_SLACK_DEG: f64 = 1e-9;

/// Gauss–Legendre nodes per interval beyond what the highest moment's oscillation needs.
const BASE_NODES: usize = 8;

/// The first `n` Legendre moments `χ₀ … χ_{n−1}` of a phase function tabulated at `angles_deg`
/// (strictly increasing, from 0° to 180°) with values `p11` (finite, positive), in DISORT's `PMOM`
/// convention (module docs): `χ₀ = 1`, `χ₁ = g`.
///
/// The quadrature integrates the table's ln P11 interpolant exactly up to the rounding of the
/// Gauss–Legendre rules; the moments of a table are as good as its angle grid resolves its
/// forward peak.
pub fn moments(angles_deg: &[f64], p11: &[f64], n: usize) -> Result<Vec<f64>, OpticsError> {
    if n == 0 || n > MAX_MOMENTS {
        return Err(OpticsError::InvalidList {
            name: "moments",
            reason: format!("the number of moments must be in 1..={MAX_MOMENTS}, got {n}"),
        });
    }
    let raw = raw_moments(angles_deg, p11, n)?;
    let c0 = raw[0];
    if !(c0.is_finite() && c0 > 0.0) {
        return Err(OpticsError::InvalidList {
            name: "p11",
            reason: format!("the phase function integrates to {c0}, not a positive number"),
        });
    }
    Ok(raw.iter().map(|c| c / c0).collect())
}

/// `½ ∫₋₁¹ P(μ) dμ` of the tabulated phase function, by the quadrature of [`moments`]: 1 for a
/// P11 normalised to 4π, and so a check on how well a table's grid holds its phase function.
pub fn normalisation(angles_deg: &[f64], p11: &[f64]) -> Result<f64, OpticsError> {
    Ok(raw_moments(angles_deg, p11, 1)?[0])
}

/// δ-M scaling for `streams` streams (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct DeltaM {
    /// DISORT's `NSTR`: streams in both hemispheres together.
    pub streams: usize,
    /// The truncated fraction `f = χ_streams`.
    pub f: f64,
    /// The truncated, renormalised moments `χ'_l = (χ_l − f)/(1 − f)`, `l = 0 … streams−1`; χ'₀ = 1.
    pub moments: Vec<f64>,
}

impl DeltaM {
    /// The scaled optical depth and single-scattering albedo `(τ', ω')` (Wiscombe 1977, eqs. 13, 14).
    pub fn scale(&self, tau: f64, ssa: f64) -> (f64, f64) {
        let wf = ssa * self.f;
        let tau_s = (1.0 - wf) * tau;
        let ssa_s = if 1.0 - wf > 0.0 {
            (1.0 - self.f) * ssa / (1.0 - wf)
        } else {
            0.0
        };
        (tau_s, ssa_s)
    }
}

/// The δ-M truncation of `moments` (χ₀ … at least χ_streams, as from [`moments`]) for `streams`
/// streams (DISORT's `NSTR`: even, at least 2).
pub fn delta_m(moments: &[f64], streams: usize) -> Result<DeltaM, OpticsError> {
    if streams < 2 || streams % 2 != 0 {
        return Err(OpticsError::InvalidList {
            name: "streams",
            reason: format!("the number of streams must be even and at least 2, got {streams}"),
        });
    }
    if moments.len() <= streams {
        return Err(OpticsError::InvalidList {
            name: "moments",
            reason: format!(
                "δ-M for {streams} streams needs the moments up to χ_{streams}, got {} moments",
                moments.len()
            ),
        });
    }
    if let Some((l, &c)) = moments.iter().enumerate().find(|(_, c)| !c.is_finite()) {
        return Err(OpticsError::NonFinite {
            name: if l == 0 { "χ₀" } else { "moment" },
            value: c,
        });
    }
    let f = moments[streams];
    if !(-1.0..1.0).contains(&f) {
        return Err(OpticsError::OutOfRange {
            name: "δ-M fraction f = χ_streams",
            value: f,
            min: -1.0,
            max: 1.0,
        });
    }
    let truncated = moments[..streams]
        .iter()
        .map(|&c| (c - f) / (1.0 - f))
        .collect();
    Ok(DeltaM {
        streams,
        f,
        moments: truncated,
    })
}

/// `c_l = ½ ∫₀^π P(θ) P_l(cos θ) sin θ dθ` for `l < n`, unnormalised.
fn raw_moments(angles_deg: &[f64], p11: &[f64], n: usize) -> Result<Vec<f64>, OpticsError> {
    check_table(angles_deg, p11)?;
    let theta: Vec<f64> = angles_deg.iter().map(|a| a.to_radians()).collect();
    let lnp: Vec<f64> = p11.iter().map(|p| p.ln()).collect();
    let slopes = slopes(&theta, &lnp);
    let mut acc = vec![0.0; n];
    let mut pl = vec![0.0; n];
    let mut rules: Vec<Option<GaussLegendre>> = Vec::new();
    for i in 0..theta.len() - 1 {
        let (a, b) = (theta[i], theta[i + 1]);
        let h = b - a;
        let q = nodes_for(n, h);
        if rules.len() <= q {
            rules.resize(q + 1, None);
        }
        if rules[q].is_none() {
            rules[q] = Some(GaussLegendre::new(q)?);
        }
        let rule = rules[q].as_ref().expect("rule built above");
        for (x, w) in rule.nodes().iter().zip(rule.weights()) {
            let t = 0.5 * (x + 1.0);
            let th = a + h * t;
            let p = hermite(lnp[i], lnp[i + 1], slopes[i] * h, slopes[i + 1] * h, t).exp();
            let weight = 0.5 * w * 0.5 * h * th.sin() * p;
            legendre_into(th.cos(), &mut pl);
            for (s, v) in acc.iter_mut().zip(&pl) {
                *s += weight * v;
            }
        }
    }
    Ok(acc)
}

/// Gauss–Legendre nodes for an interval of width `h` (radians) and moments below `n`.
fn nodes_for(n: usize, h: f64) -> usize {
    let oscillation = (0.7 * (n as f64 + 0.5) * h).ceil() as usize;
    (BASE_NODES + oscillation).min(quadrature::MAX_ORDER)
}

fn check_table(angles_deg: &[f64], p11: &[f64]) -> Result<(), OpticsError> {
    if angles_deg.len() < 2 {
        return Err(OpticsError::InvalidList {
            name: "angles_deg",
            reason: format!(
                "moments need at least 2 angles, from 0° to 180°; got {}",
                angles_deg.len()
            ),
        });
    }
    if p11.len() != angles_deg.len() {
        return Err(OpticsError::InvalidList {
            name: "p11",
            reason: format!("{} values for {} angles", p11.len(), angles_deg.len()),
        });
    }
    quadrature::check_edges(angles_deg)?;
    let (first, last) = (angles_deg[0], angles_deg[angles_deg.len() - 1]);
    if first.abs() > ENDPOINT_SLACK_DEG || (last - 180.0).abs() > ENDPOINT_SLACK_DEG {
        return Err(OpticsError::InvalidList {
            name: "angles_deg",
            reason: format!(
                "Legendre moments need the whole sphere: angles from 0° to 180°, got {first}° to {last}°"
            ),
        });
    }
    if let Some(&p) = p11.iter().find(|p| !(p.is_finite() && **p > 0.0)) {
        return Err(OpticsError::InvalidList {
            name: "p11",
            reason: format!("every value must be finite and positive, got {p}"),
        });
    }
    Ok(())
}

/// dlnP/dθ at each node: the derivative of the parabola through the node and its neighbours
/// (`(h₊ s₋ + h₋ s₊)/(h₋ + h₊)`, s the secant slopes, h the steps), zero at 0° and 180°.
fn slopes(theta: &[f64], y: &[f64]) -> Vec<f64> {
    let n = theta.len();
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let (hm, hp) = (theta[i] - theta[i - 1], theta[i + 1] - theta[i]);
        let (sm, sp) = ((y[i] - y[i - 1]) / hm, (y[i + 1] - y[i]) / hp);
        d[i] = (hp * sm + hm * sp) / (hm + hp);
    }
    d
}

/// The cubic Hermite interpolant at `t ∈ [0, 1]` from values `y0, y1` and slopes (times the step)
/// `m0, m1`.
fn hermite(y0: f64, y1: f64, m0: f64, m1: f64, t: f64) -> f64 {
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1
}

/// `P_0(μ) … P_{n−1}(μ)` by Bonnet's recurrence `(l+1) P_{l+1} = (2l+1) μ P_l − l P_{l−1}`
/// (Abramowitz & Stegun 1964, eq. 22.7.10), stable for |μ| ≤ 1.
fn legendre_into(mu: f64, out: &mut [f64]) {
    let n = out.len();
    out[0] = 1.0;
    if n > 1 {
        out[1] = mu;
    }
    for l in 1..n.saturating_sub(1) {
        let lf = l as f64;
        out[l + 1] = ((2.0 * lf + 1.0) * mu * out[l] - lf * out[l - 1]) / (lf + 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legendre_polynomials_match_closed_forms() {
        let mut p = vec![0.0; 5];
        for mu in [-1.0, -0.3, 0.0, 0.7, 1.0] {
            legendre_into(mu, &mut p);
            let p2 = 0.5 * (3.0 * mu * mu - 1.0);
            let p4 = (35.0 * mu.powi(4) - 30.0 * mu * mu + 3.0) / 8.0;
            assert!((p[2] - p2).abs() < 1e-15 && (p[4] - p4).abs() < 1e-14);
        }
    }

    #[test]
    fn bad_tables_are_refused() {
        let a = [0.0, 90.0, 180.0];
        assert!(moments(&a, &[1.0, 1.0], 3).is_err());
        assert!(moments(&[10.0, 90.0, 180.0], &[1.0; 3], 3).is_err());
        assert!(moments(&a, &[1.0, -1.0, 1.0], 3).is_err());
        assert!(moments(&a, &[1.0, f64::NAN, 1.0], 3).is_err());
        assert!(moments(&a, &[1.0; 3], 0).is_err());
        assert!(delta_m(&[1.0, 0.5, 0.25], 3).is_err());
        assert!(delta_m(&[1.0, 0.5, 0.25], 2).is_ok());
        assert!(delta_m(&[1.0, 0.5], 2).is_err());
    }
}
