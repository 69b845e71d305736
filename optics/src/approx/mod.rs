//! Approximate phase functions, behind one interface with the exact engine, so that a size-averaged
//! table (P11 at the requested angles, ⟨C_ext⟩, ⟨C_sca⟩, g, per wavelength) can be built by any of
//! them and compared: [`PhaseMethod`], [`build`].
//!
//! | method | what it is | cost per radius |
//! |---|---|---|
//! | [`PhaseMethod::Exact`] | [`crate::polydisperse::build`] at the request's tolerance | Mie at every angle, adaptive radii |
//! | [`PhaseMethod::ExactTolerance`] | the same with a coarser radius tolerance | fewer radii |
//! | [`PhaseMethod::ExactWavelengths`] | exact at fewer wavelengths, interpolated in λ with the angle scaled by λ (ring radii ∝ λ/r) | fewer wavelengths |
//! | [`PhaseMethod::ExactF32`] | exact, every number rounded to f32 (the stored precision) | the same |
//! | [`PhaseMethod::VanDeHulst`] | two Bessel terms near 180° with Mie-derived A, B, ring scale ([`glory`]) | Mie at 17 angles, fixed radii |
//! | [`PhaseMethod::HenyeyGreenstein`] | HG with ⟨g⟩ and cross-sections from Mie | Mie coefficients only |
//! | [`PhaseMethod::JendersieDEon`] | the HG + Draine fit of Jendersie & d'Eon (2023) for d = 2 r_eff | none (closed form) |
//!
//! Every method has a [`Domain`] (size parameter, refractive index, scattering angles, droplet
//! diameter) measured against exact Mie by the stability maps (`glory chart stability`,
//! docs/approximations.md). A request outside it is refused with [`ApproxError::OutsideDomain`]
//! naming the quantity, its value, the valid range and why, or, with [`Fallback::Exact`], built by
//! the exact engine; [`ApproxTable::method`] says which method produced the numbers. Every number
//! returned is finite.
//!
//! Conventions as everywhere in this crate: ∫ P11 dΩ = 4π, m = n + iκ (κ ≥ 0 absorbs).

pub mod analytic;
pub mod bessel;
pub mod glory;

use num_complex::Complex64;
use rayon::prelude::*;
use thiserror::Error;

use crate::OpticsError;
use crate::mie::{self, AngleSet, MieCoefficients};
use crate::polydisperse::{self, SizeAveragedTable, TableRequest, WavelengthResult};
use analytic::JendersieDEon;

/// Smallest size parameter at which the van de Hulst form is offered (measured: below it the error
/// in 170–180° exceeds [`VDH_DECLARED_ERROR`]; see the stability map).
pub const VDH_X_MIN: f64 = 30.0;
/// Largest size parameter at which the van de Hulst form is offered (measured: above it, for water,
/// the error in 170–180° exceeds [`VDH_DECLARED_ERROR`]: 0.55 at x = 300, 0.53 at 1000).
pub const VDH_X_MAX: f64 = 250.0;
/// Largest offset from backscatter, γ = 180° − θ, at which the van de Hulst form is offered, degrees:
/// the window its ring scale and B are fitted over ([`glory::FIT_GAMMA_DEG`]) and its error is
/// measured and declared over (170–180°). Beyond it the two Bessel terms carry no background (the
/// reflected and refracted rays that dominate away from backscatter), and the form's error over
/// 160–170° and 150–160° exceeds [`VDH_DECLARED_ERROR`] (`optics/tests/it/approx.rs` pins it), so a
/// table reaching further is refused or built exactly.
pub const VDH_GAMMA_MAX_DEG: f64 = 10.0;
/// Real index range of the van de Hulst fit (the surface-wave glory of water-like drops; at 1.25 the
/// error is 0.6 by x = 200).
pub const VDH_M_RE: (f64, f64) = (1.30, 1.45);
/// Largest imaginary index of the van de Hulst fit.
pub const VDH_M_IM_MAX: f64 = 1e-3;
/// Relative L2 error of P11 over 170–180° that the van de Hulst form keeps everywhere inside its
/// domain, for single spheres (measured largest: 0.49, at x = 150, m = 1.30; typically 0.1–0.25 for
/// water; size-averaged tables do better, 0.16 for the fog preset).
pub const VDH_DECLARED_ERROR: f64 = 0.5;
/// Real index range of the Jendersie–d'Eon fit (water in visible light).
pub const JD_M_RE: (f64, f64) = (1.30, 1.36);
/// Largest imaginary index of the Jendersie–d'Eon fit.
pub const JD_M_IM_MAX: f64 = 1e-6;
/// Wavelengths of the Jendersie–d'Eon fit, nm (visible light).
pub const JD_WAVELENGTH_NM: (f64, f64) = (380.0, 780.0);
/// Gauss–Legendre nodes per radius panel of the fixed quadrature used by the approximations.
pub const APPROX_ORDER: usize = 8;

/// A way of computing a size-averaged table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseMethod {
    /// The exact engine at the request's tolerance.
    Exact,
    /// The exact engine at this (coarser) relative tolerance of its adaptive radius quadrature.
    ExactTolerance(f64),
    /// The exact engine at this many wavelengths spread over the request's range, interpolated to
    /// the requested ones.
    ExactWavelengths(usize),
    /// The exact engine, every number rounded to f32.
    ExactF32,
    /// The van de Hulst glory form ([`glory`]), radii on fixed Gauss–Legendre panels `panel_dx`
    /// wide in size parameter.
    VanDeHulst { panel_dx: f64 },
    /// Henyey–Greenstein with ⟨g⟩ from Mie, radii on fixed panels `panel_dx` wide.
    HenyeyGreenstein { panel_dx: f64 },
    /// The Jendersie & d'Eon (2023) HG + Draine blend for the diameter d = 2 r_eff.
    JendersieDEon,
}

/// What to do with a request outside a method's domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// Refuse it with [`ApproxError::OutsideDomain`].
    Refuse,
    /// Build it with [`PhaseMethod::Exact`] and say why in [`ApproxTable::fallback_reason`].
    Exact,
}

/// Where a method holds: every bound is inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Size parameter x = 2πrN/λ of every droplet at every wavelength.
    pub x: (f64, f64),
    /// Real part of the relative index.
    pub m_re: (f64, f64),
    /// Imaginary part of the relative index.
    pub m_im: (f64, f64),
    /// Scattering angles, degrees.
    pub theta_deg: (f64, f64),
    /// Droplet diameter 2 r_eff, µm (only the diameter fits care).
    pub diameter_um: (f64, f64),
    /// Vacuum wavelengths, nm.
    pub wavelength_nm: (f64, f64),
}

/// A request a method cannot serve, or an input error.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ApproxError {
    /// The request is outside the method's domain of validity.
    #[error("{method} is not valid for {quantity} = {value} (valid {min} to {max}): {why}")]
    OutsideDomain {
        method: &'static str,
        quantity: &'static str,
        value: f64,
        min: f64,
        max: f64,
        why: &'static str,
    },
    /// A method parameter (a setting) is out of range.
    #[error("{method}: {reason}")]
    BadSetting {
        method: &'static str,
        reason: String,
    },
    /// The request itself is invalid (as for the exact engine).
    #[error(transparent)]
    Optics(#[from] OpticsError),
}

/// A table and how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproxTable {
    /// The numbers, laid out as the exact builder's.
    pub table: SizeAveragedTable,
    /// The method asked for.
    pub requested: PhaseMethod,
    /// The method that produced the numbers (the exact one after a fallback).
    pub method: PhaseMethod,
    /// Why the requested method was not used, after a fallback.
    pub fallback_reason: Option<String>,
}

/// What an approximate table reports as its `error_estimate`: no quadrature estimate bounds a
/// model's error, so 1 (100 %); the measured errors are in the stability maps.
pub const APPROX_ERROR_ESTIMATE: f64 = 1.0;

impl PhaseMethod {
    /// A short name, as in the charts' CSV `method` column.
    pub fn name(&self) -> &'static str {
        match self {
            PhaseMethod::Exact => "exact",
            PhaseMethod::ExactTolerance(_) => "exact-tolerance",
            PhaseMethod::ExactWavelengths(_) => "exact-wavelengths",
            PhaseMethod::ExactF32 => "exact-f32",
            PhaseMethod::VanDeHulst { .. } => "van-de-hulst",
            PhaseMethod::HenyeyGreenstein { .. } => "henyey-greenstein",
            PhaseMethod::JendersieDEon => "jendersie-deon",
        }
    }

    /// The method's setting, as in the charts' CSV `setting` column.
    pub fn setting(&self) -> String {
        match self {
            PhaseMethod::Exact | PhaseMethod::ExactF32 | PhaseMethod::JendersieDEon => "-".into(),
            PhaseMethod::ExactTolerance(t) => format!("tolerance={t}"),
            PhaseMethod::ExactWavelengths(n) => format!("wavelengths={n}"),
            PhaseMethod::VanDeHulst { panel_dx } | PhaseMethod::HenyeyGreenstein { panel_dx } => {
                format!("panel_dx={panel_dx}")
            }
        }
    }

    /// Where the method holds (measured; see the module docs).
    pub fn domain(&self) -> Domain {
        let mie_domain = Domain {
            x: (mie::X_MIN, mie::X_MAX),
            m_re: (mie::M_RE_MIN, mie::M_RE_MAX),
            m_im: (mie::M_IM_MIN, mie::M_IM_MAX),
            theta_deg: (0.0, 180.0),
            diameter_um: (0.0, f64::MAX),
            wavelength_nm: (100.0, 100_000.0),
        };
        match self {
            PhaseMethod::VanDeHulst { .. } => Domain {
                x: (VDH_X_MIN, VDH_X_MAX),
                m_re: VDH_M_RE,
                m_im: (0.0, VDH_M_IM_MAX),
                theta_deg: (180.0 - VDH_GAMMA_MAX_DEG, 180.0),
                ..mie_domain
            },
            PhaseMethod::JendersieDEon => Domain {
                m_re: JD_M_RE,
                m_im: (0.0, JD_M_IM_MAX),
                diameter_um: (analytic::JD_DIAMETER_MIN_UM, analytic::JD_DIAMETER_MAX_UM),
                wavelength_nm: JD_WAVELENGTH_NM,
                ..mie_domain
            },
            _ => mie_domain,
        }
    }

    /// Whether the method is one of the exact engine's variants.
    pub fn is_exact_variant(&self) -> bool {
        matches!(
            self,
            PhaseMethod::Exact
                | PhaseMethod::ExactTolerance(_)
                | PhaseMethod::ExactWavelengths(_)
                | PhaseMethod::ExactF32
        )
    }

    fn check_setting(&self) -> Result<(), ApproxError> {
        let bad = |reason: String| {
            Err(ApproxError::BadSetting {
                method: self.name(),
                reason,
            })
        };
        match *self {
            PhaseMethod::ExactTolerance(t)
                if !(polydisperse::TOLERANCE_MIN..=polydisperse::TOLERANCE_MAX).contains(&t) =>
            {
                bad(format!(
                    "tolerance {t} outside {} to {}",
                    polydisperse::TOLERANCE_MIN,
                    polydisperse::TOLERANCE_MAX
                ))
            }
            PhaseMethod::ExactWavelengths(n) if n < 2 => {
                bad(format!("needs at least 2 wavelengths, got {n}"))
            }
            PhaseMethod::VanDeHulst { panel_dx } | PhaseMethod::HenyeyGreenstein { panel_dx }
                if !(panel_dx.is_finite() && (0.01..=10.0).contains(&panel_dx)) =>
            {
                bad(format!("panel_dx {panel_dx} outside 0.01 to 10"))
            }
            _ => Ok(()),
        }
    }

    /// Check a request against the method's setting and domain, before any work.
    pub fn check(&self, req: &TableRequest) -> Result<(), ApproxError> {
        self.check_setting()?;
        req.validate()?;
        let d = self.domain();
        let name = self.name();
        let outside = |quantity, value, range, why| within(name, quantity, value, range, why);
        let why = match self {
            PhaseMethod::VanDeHulst { .. } => {
                "the two-term Bessel form holds only near backscatter for large water-like drops"
            }
            PhaseMethod::JendersieDEon => "outside the droplets and light the fit was made for",
            _ => "outside the exact engine's validated domain",
        };
        let (r_min, r_max) = req.distribution.range();
        for &l in &req.wavelengths_nm {
            outside("wavelength (nm)", l, d.wavelength_nm, why)?;
            let m = req.index.at(l)? / req.medium_index;
            outside("Re m", m.re, d.m_re, why)?;
            outside("Im m", m.im, d.m_im, why)?;
            let x0 = mie::size_parameter(r_min * 1000.0, l, req.medium_index);
            let x1 = mie::size_parameter(r_max * 1000.0, l, req.medium_index);
            outside("smallest size parameter", x0, d.x, why)?;
            outside("largest size parameter", x1, d.x, why)?;
        }
        for &t in &req.angles_deg {
            outside("scattering angle (deg)", t, d.theta_deg, why)?;
        }
        if let PhaseMethod::JendersieDEon = self {
            let dia = 2.0 * req.distribution.moments()?.r_eff_um;
            outside("diameter 2 r_eff (µm)", dia, d.diameter_um, why)?;
        }
        Ok(())
    }
}

/// `Ok` when `value` is in `[min, max]`, else the refusal that names it.
fn within(
    method: &'static str,
    quantity: &'static str,
    value: f64,
    (min, max): (f64, f64),
    why: &'static str,
) -> Result<(), ApproxError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ApproxError::OutsideDomain {
            method,
            quantity,
            value,
            min,
            max,
            why,
        })
    }
}

/// Build a table by `method`; see the module docs. `progress` receives the fraction done.
pub fn build(
    method: PhaseMethod,
    req: &TableRequest,
    fallback: Fallback,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<ApproxTable, ApproxError> {
    method.check_setting()?;
    match method.check(req) {
        Ok(()) => {}
        Err(e @ ApproxError::OutsideDomain { .. }) if fallback == Fallback::Exact => {
            let table = polydisperse::build(req, progress)?;
            return Ok(ApproxTable {
                table,
                requested: method,
                method: PhaseMethod::Exact,
                fallback_reason: Some(e.to_string()),
            });
        }
        Err(e) => return Err(e),
    }
    let table = match method {
        PhaseMethod::Exact => polydisperse::build(req, progress)?,
        PhaseMethod::ExactTolerance(t) => {
            let mut r = req.clone();
            r.tolerance = t;
            polydisperse::build(&r, progress)?
        }
        PhaseMethod::ExactWavelengths(n) => fewer_wavelengths(req, n, progress)?,
        PhaseMethod::ExactF32 => rounded_to_f32(polydisperse::build(req, progress)?),
        PhaseMethod::VanDeHulst { panel_dx } => van_de_hulst(req, panel_dx, progress)?,
        PhaseMethod::HenyeyGreenstein { panel_dx } => henyey_greenstein(req, panel_dx, progress)?,
        PhaseMethod::JendersieDEon => jendersie_deon(req)?,
    };
    ensure_finite(&table)?;
    Ok(ApproxTable {
        table,
        requested: method,
        method,
        fallback_reason: None,
    })
}

/// The no-NaN guarantee, checked rather than assumed.
fn ensure_finite(t: &SizeAveragedTable) -> Result<(), ApproxError> {
    for w in &t.wavelengths {
        let scalars = [
            w.cext_um2,
            w.csca_um2,
            w.cabs_um2,
            w.ssa,
            w.g,
            w.cback_um2_sr,
        ];
        if let Some(v) = scalars
            .iter()
            .chain(&w.p11)
            .chain(&w.dolp)
            .find(|v| !v.is_finite())
        {
            return Err(OpticsError::NotConverged {
                what: "approximate table",
                detail: format!("a non-finite value {v} was produced"),
            }
            .into());
        }
    }
    Ok(())
}

/// Single-sphere P11 (∫ dΩ = 4π) at `angles_deg` by `method`, for the stability maps: the exact
/// variants that differ only for populations (tolerance, wavelengths) are the exact engine here.
/// The Jendersie–d'Eon fit takes the diameter of a sphere of size parameter x at 550 nm in air.
pub fn sphere_p11(
    method: PhaseMethod,
    x: f64,
    m: Complex64,
    angles_deg: &[f64],
) -> Result<Vec<f64>, ApproxError> {
    method.check_setting()?;
    mie::check_domain(x, m)?;
    let d = method.domain();
    let name = method.name();
    let why = "outside the method's domain";
    let outside = |quantity, value, range| within(name, quantity, value, range, why);
    outside("size parameter", x, d.x)?;
    outside("Re m", m.re, d.m_re)?;
    outside("Im m", m.im, d.m_im)?;
    for &t in angles_deg {
        outside("scattering angle (deg)", t, d.theta_deg)?;
    }
    let angles = AngleSet::from_degrees(angles_deg)?;
    let norm = |qsca: f64| 2.0 / (x * x * qsca.max(f64::MIN_POSITIVE));
    let p = match method {
        PhaseMethod::Exact
        | PhaseMethod::ExactTolerance(_)
        | PhaseMethod::ExactWavelengths(_)
        | PhaseMethod::ExactF32 => {
            let r = mie::mie(x, m, &angles)?;
            let f = norm(r.efficiencies.qsca);
            let round = |v: f64| {
                if method == PhaseMethod::ExactF32 {
                    v as f32 as f64
                } else {
                    v
                }
            };
            r.s1.iter()
                .zip(&r.s2)
                .map(|(a, b)| round(f * (a.norm_sqr() + b.norm_sqr())))
                .collect()
        }
        PhaseMethod::VanDeHulst { .. } => {
            let (c, e) = glory::GloryFitter::default().fit(x, m)?;
            let f = norm(e.qsca);
            angles_deg
                .iter()
                .map(|&t| {
                    let (i1, i2) = c.intensities(t);
                    f * (i1 + i2)
                })
                .collect()
        }
        PhaseMethod::HenyeyGreenstein { .. } => {
            let g = MieCoefficients::new(x, m)?.efficiencies().g;
            angles_deg
                .iter()
                .map(|&t| analytic::henyey_greenstein(g, mie::cos_deg(t)))
                .collect()
        }
        PhaseMethod::JendersieDEon => {
            let dia = x * 0.55 / std::f64::consts::PI;
            let p = JendersieDEon::for_diameter(dia).ok_or(ApproxError::OutsideDomain {
                method: name,
                quantity: "diameter at 550 nm (µm)",
                value: dia,
                min: analytic::JD_DIAMETER_MIN_UM,
                max: analytic::JD_DIAMETER_MAX_UM,
                why,
            })?;
            angles_deg
                .iter()
                .map(|&t| p.phase(mie::cos_deg(t)))
                .collect()
        }
    };
    Ok(p)
}

/// Relative L2 difference `‖a − b‖₂ / ‖b‖₂` (b the reference), the error measure of the charts.
pub fn relative_l2(a: &[f64], reference: &[f64]) -> f64 {
    let num: f64 = a
        .iter()
        .zip(reference)
        .map(|(x, y)| (x - y) * (x - y))
        .sum();
    let den: f64 = reference.iter().map(|y| y * y).sum();
    (num / den.max(f64::MIN_POSITIVE)).sqrt()
}

/// Wave number k = 2πN/λ, µm⁻¹, and the relative index at wavelength `l` nm.
fn wave(req: &TableRequest, l: f64) -> Result<(f64, Complex64), OpticsError> {
    Ok((
        2.0 * std::f64::consts::PI * req.medium_index / (l / 1000.0),
        req.index.at(l)? / req.medium_index,
    ))
}

/// Σ over a fixed Gauss–Legendre rule in r (panels `panel_dx / k` wide, [`APPROX_ORDER`] nodes)
/// of `f(scratch, r, weight, acc)`, in parallel; `n` accumulators.
fn integrate_radii<S, I, F>(
    req: &TableRequest,
    k: f64,
    panel_dx: f64,
    n: usize,
    init: I,
    f: F,
) -> Result<(Vec<f64>, usize), OpticsError>
where
    S: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, f64, f64, &mut [f64]) -> Result<(), OpticsError> + Sync + Send,
{
    let dist = &req.distribution;
    let edges = dist.panel_edges(panel_dx / k, 0.25)?;
    let rule = dist.quadrature_rule(&edges, APPROX_ORDER)?;
    let parts: Vec<Result<Vec<f64>, OpticsError>> = rule
        .par_chunks(64)
        .map_init(&init, |s, chunk| {
            let mut acc = vec![0.0; n];
            for &(r, w) in chunk {
                if w > 0.0 {
                    f(s, r, w, &mut acc)?;
                }
            }
            Ok(acc)
        })
        .collect();
    let mut total = vec![0.0; n];
    for p in parts {
        total.iter_mut().zip(p?).for_each(|(t, v)| *t += v);
    }
    Ok((total, rule.len()))
}

/// Add one radius's cross-sections (`cext, csca, cabs, g·csca, cback`) to `acc`.
fn add_cross(acc: &mut [f64], e: &mie::Efficiencies, r: f64, w: f64) {
    let area = std::f64::consts::PI * r * r * w;
    acc[0] += e.qext * area;
    acc[1] += e.qsca * area;
    acc[2] += e.qabs * area;
    acc[3] += e.g * e.qsca * area;
    acc[4] += e.qback * area / (4.0 * std::f64::consts::PI);
}

/// A wavelength's result from i1, i2 (µm², per angle) and the five cross-section sums.
fn finish(i1: &[f64], i2: &[f64], cross: &[f64], radii: usize) -> WavelengthResult {
    crate::polydisperse::finish_wavelength(i1, i2, cross, APPROX_ERROR_ESTIMATE, radii, 0, 0.0)
}

fn van_de_hulst(
    req: &TableRequest,
    panel_dx: f64,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<SizeAveragedTable, OpticsError> {
    let j = req.angles_deg.len();
    let nw = req.wavelengths_nm.len();
    let mut out = Vec::with_capacity(nw);
    for (iw, &l) in req.wavelengths_nm.iter().enumerate() {
        let (k, m) = wave(req, l)?;
        let (total, radii) = integrate_radii(
            req,
            k,
            panel_dx,
            2 * j + 5,
            glory::GloryFitter::default,
            |fitter, r, w, acc| {
                let (c, e) = fitter.fit(k * r, m)?;
                let wi = w / (k * k);
                for (t, &theta) in req.angles_deg.iter().enumerate() {
                    let (a, b) = c.intensities(theta);
                    acc[t] += wi * a;
                    acc[j + t] += wi * b;
                }
                add_cross(&mut acc[2 * j..], &e, r, w);
                Ok(())
            },
        )?;
        out.push(finish(
            &total[..j],
            &total[j..2 * j],
            &total[2 * j..],
            radii,
        ));
        progress((iw + 1) as f64 / nw as f64);
    }
    Ok(SizeAveragedTable {
        wavelengths: out,
        moments: req.distribution.moments()?,
        error_estimate: APPROX_ERROR_ESTIMATE,
    })
}

fn henyey_greenstein(
    req: &TableRequest,
    panel_dx: f64,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<SizeAveragedTable, OpticsError> {
    let nw = req.wavelengths_nm.len();
    let mut out = Vec::with_capacity(nw);
    let mu: Vec<f64> = req.angles_deg.iter().map(|&t| mie::cos_deg(t)).collect();
    for (iw, &l) in req.wavelengths_nm.iter().enumerate() {
        let (k, m) = wave(req, l)?;
        let (cross, radii) = integrate_radii(
            req,
            k,
            panel_dx,
            5,
            MieCoefficients::default,
            |c, r, w, acc| {
                c.compute(k * r, m)?;
                add_cross(acc, &c.efficiencies(), r, w);
                Ok(())
            },
        )?;
        let mut wr = finish(&[], &[], &cross, radii);
        wr.p11 = mu
            .iter()
            .map(|&u| analytic::henyey_greenstein(wr.g, u))
            .collect();
        wr.dolp = vec![0.0; mu.len()];
        out.push(wr);
        progress((iw + 1) as f64 / nw as f64);
    }
    Ok(SizeAveragedTable {
        wavelengths: out,
        moments: req.distribution.moments()?,
        error_estimate: APPROX_ERROR_ESTIMATE,
    })
}

/// The closed-form blend: no Mie at all. Cross-sections from the large-sphere limit Qext = 2
/// (van de Hulst 1957 §8.2, the extinction paradox), non-absorbing (ssa = 1), g of the blend.
fn jendersie_deon(req: &TableRequest) -> Result<SizeAveragedTable, OpticsError> {
    let moments = req.distribution.moments()?;
    let dia = 2.0 * moments.r_eff_um;
    let p = JendersieDEon::for_diameter(dia).ok_or(OpticsError::OutOfRange {
        name: "diameter 2 r_eff (µm)",
        value: dia,
        min: analytic::JD_DIAMETER_MIN_UM,
        max: analytic::JD_DIAMETER_MAX_UM,
    })?;
    let p11: Vec<f64> = req
        .angles_deg
        .iter()
        .map(|&t| p.phase(mie::cos_deg(t)))
        .collect();
    let cext = 2.0 * moments.cross_section_um2;
    let one = WavelengthResult {
        cext_um2: cext,
        csca_um2: cext,
        cabs_um2: 0.0,
        ssa: 1.0,
        g: p.asymmetry(),
        cback_um2_sr: p.phase(-1.0) * cext / (4.0 * std::f64::consts::PI),
        dolp: vec![0.0; p11.len()],
        p11,
        error_estimate: APPROX_ERROR_ESTIMATE,
        radii: 0,
        terms: 0,
        work: 0.0,
    };
    Ok(SizeAveragedTable {
        wavelengths: vec![one; req.wavelengths_nm.len()],
        moments,
        error_estimate: APPROX_ERROR_ESTIMATE,
    })
}

/// Exact at `n` wavelengths evenly spread over the request's range; each requested wavelength λ
/// between computed λa < λ < λb is interpolated linearly in λ between Pa(γ λa/λ) and Pb(γ λb/λ)
/// (glory rings have radii ∝ λ/r, so the angle is scaled before interpolating; PHYSICS.md §3);
/// cross-sections and g are interpolated linearly in λ.
fn fewer_wavelengths(
    req: &TableRequest,
    n: usize,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<SizeAveragedTable, OpticsError> {
    let wl = &req.wavelengths_nm;
    if n >= wl.len() {
        return polydisperse::build(req, progress);
    }
    let (lo, hi) = (wl[0], wl[wl.len() - 1]);
    let sub: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    let mut r = req.clone();
    r.wavelengths_nm = sub.clone();
    let coarse = polydisperse::build(&r, progress)?;
    let theta = &req.angles_deg;
    // P11 of computed wavelength `i` at angle θ (degrees), linear in θ on the table's grid.
    let p_at = |i: usize, t: f64| -> f64 { interp(theta, &coarse.wavelengths[i].p11, t) };
    let mut out = Vec::with_capacity(wl.len());
    for &l in wl {
        let b = sub.partition_point(|&s| s < l).clamp(1, n - 1);
        let a = b - 1;
        let (la, lb) = (sub[a], sub[b]);
        let w = ((l - la) / (lb - la)).clamp(0.0, 1.0);
        let (wa, wb) = (&coarse.wavelengths[a], &coarse.wavelengths[b]);
        let lin = |x: f64, y: f64| x + w * (y - x);
        let p11 = theta
            .iter()
            .map(|&t| {
                let g = 180.0 - t;
                let pa = p_at(a, 180.0 - g * la / l);
                let pb = p_at(b, 180.0 - g * lb / l);
                lin(pa, pb)
            })
            .collect();
        let dolp = wa
            .dolp
            .iter()
            .zip(&wb.dolp)
            .map(|(x, y)| lin(*x, *y))
            .collect();
        let cext = lin(wa.cext_um2, wb.cext_um2);
        let csca = lin(wa.csca_um2, wb.csca_um2);
        out.push(WavelengthResult {
            cext_um2: cext,
            csca_um2: csca,
            cabs_um2: lin(wa.cabs_um2, wb.cabs_um2),
            ssa: if cext > 0.0 { csca / cext } else { 1.0 },
            g: lin(wa.g, wb.g),
            cback_um2_sr: lin(wa.cback_um2_sr, wb.cback_um2_sr),
            p11,
            dolp,
            error_estimate: wa.error_estimate.max(wb.error_estimate),
            radii: if l == la { wa.radii } else { 0 },
            terms: if l == la { wa.terms } else { 0 },
            work: if l == la { wa.work } else { 0.0 },
        });
    }
    Ok(SizeAveragedTable {
        wavelengths: out,
        moments: coarse.moments,
        error_estimate: APPROX_ERROR_ESTIMATE.min(coarse.error_estimate.max(1e-2)),
    })
}

/// Linear interpolation of `y` on the increasing grid `x`, clamped at the ends.
pub fn interp(x: &[f64], y: &[f64], t: f64) -> f64 {
    let n = x.len();
    if n == 1 || t <= x[0] {
        return y[0];
    }
    if t >= x[n - 1] {
        return y[n - 1];
    }
    let i = x.partition_point(|&v| v <= t).clamp(1, n - 1);
    let w = (t - x[i - 1]) / (x[i] - x[i - 1]);
    y[i - 1] + w * (y[i] - y[i - 1])
}

fn rounded_to_f32(mut t: SizeAveragedTable) -> SizeAveragedTable {
    let r = |v: &mut f64| *v = *v as f32 as f64;
    for w in &mut t.wavelengths {
        for v in [
            &mut w.cext_um2,
            &mut w.csca_um2,
            &mut w.cabs_um2,
            &mut w.ssa,
            &mut w.g,
            &mut w.cback_um2_sr,
        ] {
            r(v);
        }
        w.p11.iter_mut().for_each(r);
        w.dolp.iter_mut().for_each(r);
    }
    t
}
