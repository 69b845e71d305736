//! Multiple scattering in the fog slab: the light reflected by a homogeneous plane-parallel slab
//! above a black ground, less its first order, solved per wavelength by adding–doubling from the
//! table's own phase function.
//!
//! ## Method
//! * **Phase function.** Its Legendre moments `χ_l = ½ ∫ P11(μ) P_l(μ) dμ` (χ₀ = 1) come from the
//!   table when it covers the whole sphere ([`legendre_moments`], optics' `legendre`); a table of the backscatter slice
//!   alone gets the Henyey–Greenstein moments `g^l` of its asymmetry parameter instead (an
//!   approximation, used only by direct callers: picture tables always cover the sphere).
//! * **δ-M scaling** (Wiscombe 1977, J. Atmos. Sci. 34, 1408, eqs. 2–5, as DISORT does): with
//!   `2N` streams the forward peak's share `f = χ_{2N}` is taken as unscattered:
//!   `χ*_l = (χ_l − f)/(1 − f)`, `τ* = (1 − ϖf) τ`, `ϖ* = (1 − f) ϖ/(1 − ϖf)`.
//! * **Adding–doubling** (Hansen & Travis 1974, Space Sci. Rev. 16, 527, §3.3; the Fourier
//!   decomposition in azimuth of de Haan, Bosma & Hovenier 1987, A&A 183, 371): per azimuthal mode
//!   `m < 2N`, the reflection and transmission operators of a layer `τ*/2ⁿ` thin, from exact single
//!   scattering, are doubled `n` times (`r₂ = r + t̃ (1 − r r)⁻¹ r t̃`, `t̃₂ = t̃ (1 − r r)⁻¹ t̃` with
//!   `t̃ = e^(−δ/μ) + t`; the layer is symmetric, so its operators from below equal those from
//!   above), on `N` Gauss–Legendre nodes in μ ∈ (0, 1) and, as rows of zero weight, the view
//!   directions asked for; the sun's beam is carried alongside as two vectors (its diffuse
//!   reflection and transmission).
//! * **Single-scattering correction** (Nakajima & Tanaka 1988, JQSRT 40, 51, the TMS method, eq. 13):
//!   what is returned is the δ-M solution less its own first order (truncated phase function, scaled
//!   τ* and ϖ*); the renderer adds the exact first order from the dense, disk-blurred table. So the
//!   glory's rings come from the table at full resolution and only the smooth rest from the streams.
//!
//! Energy: the slab's reflected flux is the mode-0 δ-M solution integrated over the Gauss nodes
//! (`Reflection::flux`), which is what DISORT reports for the same δ-M slab (`render/tests/it`
//! compares both, and the radiance per wavelength, against CDISORT).

use glory_optics::quadrature::GaussLegendre;

use super::RenderError;

/// Streams per hemisphere (2N = 16 in all): measured against CDISORT at 32 streams in
/// `render/tests/it/multiple_vs_disort.rs`.
pub const STREAMS_PER_HEMISPHERE: usize = 8;

/// The thinnest layer's optical depth before doubling (its neglected second order is ~δ/μ of it).
const THIN_LAYER: f64 = 1e-6;

/// Optical depth that stands for a half-space (a conservative slab this deep reflects within
/// ~1 % of all the light: the unit test).
const HALF_SPACE: f64 = 1e4;

/// A homogeneous slab.
#[derive(Debug, Clone, PartialEq)]
pub struct Slab {
    /// Optical depth (may be infinite).
    pub tau: f64,
    /// Single-scattering albedo ϖ.
    pub ssa: f64,
    /// Legendre moments χ_l of the phase function, χ₀ = 1, at least `2N + 1` of them.
    pub moments: Vec<f64>,
}

/// The multiply scattered radiance reflected towards a set of view directions, as Fourier series in
/// the relative azimuth φ (φ = 0: scattered away from the sun, as DISORT's).
#[derive(Debug, Clone, PartialEq)]
pub struct Reflection {
    /// `modes[m][k]`: π L_ms/E of mode m at the k-th view μ (L_ms = Σ_m modes[m] cos mφ).
    pub modes: Vec<Vec<f64>>,
    /// Reflected flux over incident flux (μ₀ E) of the δ-M solution, all orders.
    pub flux: f64,
}

impl Reflection {
    /// π L_ms/E at view index `k` and relative azimuth `phi_rad`.
    pub fn at(&self, k: usize, phi_rad: f64) -> f64 {
        self.modes
            .iter()
            .enumerate()
            .map(|(m, v)| v[k] * (m as f64 * phi_rad).cos())
            .sum()
    }
}

/// Legendre moments χ₀..χ_L of a phase function tabulated at `angles_deg` (covering 0–180°), χ₀ = 1:
/// optics' `legendre::moments` (DISORT's PMOM convention, ln P11 cubic Hermite between the
/// table's angles).
pub fn legendre_moments(
    angles_deg: &[f64],
    p11: &[f64],
    l_max: usize,
) -> Result<Vec<f64>, RenderError> {
    Ok(glory_optics::legendre::moments(angles_deg, p11, l_max + 1)?)
}

/// Normalised associated Legendre functions Λ_l^m(μ) = √((l−m)!/(l+m)!) P_l^m(μ), l = m..l_end,
/// into `out[l]` (entries below m are zero). The sign convention drops out of every product
/// Λ(μ)Λ(μ') used here.
fn assoc_legendre(m: usize, mu: f64, l_end: usize, out: &mut [f64]) {
    out.iter_mut().for_each(|x| *x = 0.0);
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    let mut mm = 1.0;
    for k in 1..=m {
        mm *= ((2 * k - 1) as f64 / (2 * k) as f64).sqrt() * s;
    }
    if m >= l_end {
        if m == l_end {
            out[m] = mm;
        }
        return;
    }
    out[m] = mm;
    out[m + 1] = ((2 * m + 1) as f64).sqrt() * mu * mm;
    for l in m + 2..=l_end {
        let a = (2 * l - 1) as f64 * mu * out[l - 1];
        let b = (((l - 1) * (l - 1) - m * m) as f64).sqrt() * out[l - 2];
        out[l] = (a - b) / (((l * l - m * m) as f64).sqrt());
    }
}

/// Solve: the multiply scattered light reflected by `slab` lit by a sun at `mu0` (cosine of its
/// angle from the normal), towards the view directions `view_mu` (cosines, in (0, 1]).
pub fn reflect(slab: &Slab, mu0: f64, view_mu: &[f64]) -> Result<Reflection, RenderError> {
    let n = STREAMS_PER_HEMISPHERE;
    let nstr = 2 * n;
    if slab.moments.len() <= nstr {
        return Err(RenderError(format!(
            "multiple scattering needs {} Legendre moments, got {}",
            nstr + 1,
            slab.moments.len()
        )));
    }
    let ok = |x: f64, lo: f64, hi: f64| x.is_finite() && x >= lo && x <= hi;
    if !(ok(mu0, 1e-3, 1.0)
        && ok(slab.ssa, 0.0, 1.0)
        && slab.tau > 0.0
        && view_mu.iter().all(|&m| ok(m, 1e-4, 1.0)))
    {
        return Err(RenderError(format!(
            "multiple scattering: μ₀ {mu0}, ϖ {}, τ {} or a view cosine is out of range",
            slab.ssa, slab.tau
        )));
    }
    // δ-M (Wiscombe 1977).
    let f = slab.moments[nstr];
    let w0 = slab.ssa.min(1.0 - 1e-12);
    let chi: Vec<f64> = (0..nstr)
        .map(|l| (slab.moments[l] - f) / (1.0 - f))
        .collect();
    let tau = slab.tau.min(HALF_SPACE) * (1.0 - w0 * f);
    let w = (1.0 - f) * w0 / (1.0 - w0 * f);

    let gl = GaussLegendre::new(n)?;
    let mut mu: Vec<f64> = gl.nodes().iter().map(|x| (x + 1.0) / 2.0).collect();
    let wt: Vec<f64> = gl.weights().iter().map(|x| x / 2.0).collect();
    mu.extend_from_slice(view_mu);
    let rows = mu.len();
    let doublings = (tau / THIN_LAYER).log2().ceil().max(0.0) as u32;
    let d0 = tau / 2f64.powi(doublings as i32);

    // Λ_l^m at every row and at μ₀, per mode.
    let mut lam = vec![0.0; nstr];
    let mut lam0 = vec![0.0; nstr];
    let mut modes = Vec::with_capacity(nstr);
    let mut flux = 0.0;
    for m in 0..nstr {
        let mut lrows = vec![vec![0.0; nstr]; rows];
        for (i, &u) in mu.iter().enumerate() {
            assoc_legendre(m, u, nstr - 1, &mut lam);
            lrows[i].copy_from_slice(&lam);
        }
        assoc_legendre(m, mu0, nstr - 1, &mut lam0);
        // P^m(μ, μ') and P^m(μ, −μ') from Σ (2l+1) χ_l Λ(μ)Λ(μ'), with Λ_l^m(−μ) = (−1)^(l+m) Λ_l^m(μ).
        let pm = |a: &[f64], b: &[f64], flip: bool| -> f64 {
            (m..nstr)
                .map(|l| {
                    let s = if flip && (l + m) % 2 == 1 { -1.0 } else { 1.0 };
                    (2 * l + 1) as f64 * chi[l] * a[l] * b[l] * s
                })
                .sum()
        };
        let mut r = vec![0.0; rows * n];
        let mut t = vec![0.0; rows * n];
        let mut rho = vec![0.0; rows];
        let mut tra = vec![0.0; rows];
        let e = |x: f64| (-d0 / x).exp();
        let em = if m == 0 { 1.0 } else { 2.0 };
        for i in 0..rows {
            let ui = mu[i];
            for j in 0..n {
                let uj = mu[j];
                let refl = uj / (ui + uj) * -(-d0 * (1.0 / ui + 1.0 / uj)).exp_m1();
                let tran = if (ui - uj).abs() < 1e-9 * ui {
                    d0 / ui * e(ui)
                } else {
                    uj / (uj - ui) * (e(uj) - e(ui))
                };
                r[i * n + j] = wt[j] * w / 2.0 * pm(&lrows[i], &lrows[j], true) * refl;
                t[i * n + j] = wt[j] * w / 2.0 * pm(&lrows[i], &lrows[j], false) * tran;
            }
            // The sun's beam, per unit E: π I_m = em ϖ/4 P^m μ₀/(μ+μ₀)(1−e) (and the transmitted
            // analogue).
            let refl = mu0 / (ui + mu0) * -(-d0 * (1.0 / ui + 1.0 / mu0)).exp_m1();
            let tran = if (ui - mu0).abs() < 1e-9 * ui {
                d0 / ui * e(ui)
            } else {
                mu0 / (mu0 - ui) * (e(mu0) - e(ui))
            };
            rho[i] = em * w / 4.0 * pm(&lrows[i], &lam0, true) * refl;
            tra[i] = em * w / 4.0 * pm(&lrows[i], &lam0, false) * tran;
        }
        let mut dd = d0;
        let mut e0 = (-d0 / mu0).exp();
        for _ in 0..doublings {
            let ee: Vec<f64> = mu.iter().map(|&x| (-dd / x).exp()).collect();
            double(n, rows, &mut r, &mut t, &mut rho, &mut tra, &ee, e0)?;
            dd *= 2.0;
            e0 *= e0;
        }
        if m == 0 {
            // F↑/(μ₀E) = 2 ∫ μ πI₀ dμ / μ₀ ... πI/E integrated: F↑ = 2π ∫ μ I dμ, so
            // F↑/(μ₀ E) = 2 ∫ μ (πI/E) dμ / μ₀.
            flux = (0..n).map(|j| 2.0 * wt[j] * mu[j] * rho[j]).sum::<f64>() / mu0;
        }
        // Less the δ-M first order of the whole slab.
        let out: Vec<f64> = (0..view_mu.len())
            .map(|k| {
                let i = n + k;
                let ui = mu[i];
                let ss = em * w / 4.0 * pm(&lrows[i], &lam0, true) * mu0 / (ui + mu0)
                    * -(-tau * (1.0 / ui + 1.0 / mu0)).exp_m1();
                rho[i] - ss
            })
            .collect();
        modes.push(out);
    }
    Ok(Reflection { modes, flux })
}

/// One doubling step of a layer onto an identical one beneath it. `r`, `t`: rows × n operators
/// (columns the Gauss nodes, weights included); `rho`, `tra`: the beam's diffuse reflection and
/// transmission; `ee`: e^(−δ/μ) per row; `e0`: e^(−δ/μ₀).
#[allow(clippy::too_many_arguments)]
fn double(
    n: usize,
    rows: usize,
    r: &mut [f64],
    t: &mut [f64],
    rho: &mut [f64],
    tra: &mut [f64],
    ee: &[f64],
    e0: f64,
) -> Result<(), RenderError> {
    // rr = r r (rows × n), using the Gauss rows of the right factor.
    let mul = |a: &[f64], b: &[f64]| -> Vec<f64> {
        let mut c = vec![0.0; rows * n];
        for i in 0..rows {
            for k in 0..n {
                let aik = a[i * n + k];
                if aik != 0.0 {
                    let (ci, bk) = (&mut c[i * n..(i + 1) * n], &b[k * n..(k + 1) * n]);
                    for (x, y) in ci.iter_mut().zip(bk) {
                        *x += aik * y;
                    }
                }
            }
        }
        c
    };
    let apply = |a: &[f64], x: &[f64]| -> Vec<f64> {
        (0..rows)
            .map(|i| (0..n).map(|k| a[i * n + k] * x[k]).sum())
            .collect()
    };
    let rr = mul(r, r);
    // A = I − (r r) on the Gauss block, inverted by Gauss–Jordan with partial pivoting.
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            a[i * n + k] = if i == k { 1.0 } else { 0.0 } - rr[i * n + k];
        }
    }
    let ainv = invert(n, a)?;
    // Γ x for an operator X (rows × n): Gauss rows A⁻¹ X_g; other rows X_u + (rr)_u A⁻¹ X_g.
    let gamma_op = |x: &[f64]| -> Vec<f64> {
        let mut y = vec![0.0; rows * n];
        for i in 0..n {
            for k in 0..n {
                y[i * n + k] = (0..n).map(|j| ainv[i * n + j] * x[j * n + k]).sum();
            }
        }
        for i in n..rows {
            for k in 0..n {
                y[i * n + k] =
                    x[i * n + k] + (0..n).map(|j| rr[i * n + j] * y[j * n + k]).sum::<f64>();
            }
        }
        y
    };
    let gamma_vec = |x: &[f64]| -> Vec<f64> {
        let mut y = vec![0.0; rows];
        for i in 0..n {
            y[i] = (0..n).map(|j| ainv[i * n + j] * x[j]).sum();
        }
        for i in n..rows {
            y[i] = x[i] + (0..n).map(|j| rr[i * n + j] * y[j]).sum::<f64>();
        }
        y
    };
    // t̃ = E + t as an operator on Gauss columns.
    let mut tt = t.to_vec();
    for k in 0..n {
        tt[k * n + k] += ee[k];
    }
    // t̃ Y = E∘Y + t Y.
    let ttimes = |y: &[f64]| -> Vec<f64> {
        let mut c = mul(t, y);
        for i in 0..rows {
            for k in 0..n {
                c[i * n + k] += ee[i] * y[i * n + k];
            }
        }
        c
    };
    let ttimes_vec = |y: &[f64]| -> Vec<f64> {
        let c = apply(t, y);
        (0..rows).map(|i| c[i] + ee[i] * y[i]).collect()
    };
    // The beam: d = Γ (τ + e0 r ρ), u = e0 ρ + r d.
    let rrho = apply(r, rho);
    let src: Vec<f64> = (0..rows).map(|i| tra[i] + e0 * rrho[i]).collect();
    let dvec = gamma_vec(&src);
    let rd = apply(r, &dvec);
    let uvec: Vec<f64> = (0..rows).map(|i| e0 * rho[i] + rd[i]).collect();
    let up = ttimes_vec(&uvec);
    let down = ttimes_vec(&dvec);
    for i in 0..rows {
        rho[i] += up[i];
        tra[i] = e0 * tra[i] + down[i];
    }
    // The operators: r₂ = r + t̃ Γ r t̃, t̃₂ = t̃ Γ t̃.
    let rt = mul(r, &tt);
    let y = gamma_op(&rt);
    let r2 = ttimes(&y);
    let z = gamma_op(&tt);
    let t2 = ttimes(&z);
    for (x, y) in r.iter_mut().zip(&r2) {
        *x += y;
    }
    t.copy_from_slice(&t2);
    for k in 0..n {
        t[k * n + k] -= ee[k] * ee[k];
    }
    Ok(())
}

/// The inverse of an n × n matrix (Gauss–Jordan, partial pivoting).
fn invert(n: usize, mut a: Vec<f64>) -> Result<Vec<f64>, RenderError> {
    let mut inv = vec![0.0; n * n];
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x * n + c].abs().total_cmp(&a[y * n + c].abs()))
            .unwrap_or(c);
        let piv = a[p * n + c];
        if piv.is_nan() || piv.abs() <= 1e-300 || !piv.is_finite() {
            return Err(RenderError(
                "multiple scattering: a singular doubling matrix".into(),
            ));
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
                inv.swap(p * n + k, c * n + k);
            }
        }
        for k in 0..n {
            a[c * n + k] /= piv;
            inv[c * n + k] /= piv;
        }
        for i in 0..n {
            if i != c {
                let fct = a[i * n + c];
                if fct != 0.0 {
                    for k in 0..n {
                        a[i * n + k] -= fct * a[c * n + k];
                        inv[i * n + k] -= fct * inv[c * n + k];
                    }
                }
            }
        }
    }
    Ok(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hg(g: f64) -> Vec<f64> {
        (0..=2 * STREAMS_PER_HEMISPHERE + 1)
            .map(|l| g.powi(l as i32))
            .collect()
    }

    #[test]
    fn a_conservative_half_space_reflects_all_the_light_and_an_absorbing_one_less() {
        let s = Slab {
            tau: f64::INFINITY,
            ssa: 1.0,
            moments: hg(0.85),
        };
        let r = reflect(&s, 0.5, &[0.5]).unwrap();
        // The thin layer's neglected second order, ~δ/μ per scattering, accumulates over the many
        // scatterings of a deep conservative slab: 0.6 % at τ = 10⁴, 2e-4 at τ = 100 (against
        // DISORT, `render/tests/it`).
        assert!((r.flux - 1.0).abs() < 1e-2, "{}", r.flux);
        let a = reflect(&Slab { ssa: 0.99, ..s }, 0.5, &[0.5]).unwrap();
        assert!(a.flux < 0.8 && a.flux > 0.3, "{}", a.flux);
    }

    #[test]
    fn moments_of_a_tabulated_henyey_greenstein_match_g_to_the_l() {
        let g: f64 = 0.7;
        let angles: Vec<f64> = (0..=3600).map(|k| k as f64 * 0.05).collect();
        let p: Vec<f64> = angles
            .iter()
            .map(|a| {
                let c = a.to_radians().cos();
                (1.0 - g * g) / (1.0 + g * g - 2.0 * g * c).powf(1.5)
            })
            .collect();
        let chi = legendre_moments(&angles, &p, 20).unwrap();
        for (l, c) in chi.iter().enumerate() {
            assert!((c - g.powi(l as i32)).abs() < 1e-4, "l {l}: {c}");
        }
    }
}
