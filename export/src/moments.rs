//! Legendre moments of a table's P11 for discrete-ordinates codes, in DISORT's `PMOM` convention
//! (`glory_optics::legendre`: `χ₀ = 1`, `P(μ) = Σ (2l+1) χ_l P_l(μ)`), and the δ-M truncation for a
//! stated number of streams (Wiscombe 1977).
//!
//! ## How many moments
//! A cloud droplet's forward peak needs moments to about twice its size parameter. The count is
//! chosen from the table: the moments are computed in doubling batches until `|(2l+1) χ_l|` stays
//! below [`Options::cutoff`] (1e-5 by default, the criterion libRadtran's `mie` tool applies to its
//! own series) over the last [`TAIL`] moments; the largest count over the wavelengths is used for
//! all of them. The table's angle grid bounds what it can resolve: a moment whose Legendre
//! polynomial oscillates faster than the grid (l > 180°/Δθ, Δθ the widest step in the first
//! [`PEAK_DEG`]°) is beyond it, and the export says when it stopped there (`resolved = false`).

use glory_format::Table;
use glory_optics::legendre;
use serde::Serialize;

use crate::{ExportError, need_full_sphere, p11_rows};

/// The moments' tail that must lie below the cutoff.
pub const TAIL: usize = 8;
/// The forward region whose angle step bounds the resolvable moments, degrees.
pub const PEAK_DEG: f64 = 10.0;

/// What [`export`] computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// DISORT's `NSTR` (both hemispheres), even, at least 2: the δ-M fraction is `χ_streams`.
    pub streams: usize,
    /// The moment count is where `|(2l+1)χ_l|` stays below this.
    pub cutoff: f64,
    /// A fixed count instead of the chosen one.
    pub count: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            streams: 16,
            cutoff: 1e-5,
            count: None,
        }
    }
}

/// One wavelength's moments and δ-M.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Wavelength {
    pub wavelength_nm: f64,
    /// χ₀ … χ_{n−1} (DISORT's PMOM(0 … NMOM), NMOM = n − 1).
    pub moments: Vec<f64>,
    /// δ-M fraction f = χ_streams.
    pub delta_m_f: f64,
    /// The truncated, renormalised moments χ'_l, l < streams.
    pub delta_m_moments: Vec<f64>,
    /// ½ ∫ P11 dμ of the table by the same quadrature (1 when the grid holds the peak).
    pub normalisation: f64,
}

/// The export: per wavelength, the moments and δ-M, with the table's cross-sections.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LegendreExport {
    pub format: &'static str,
    pub convention: &'static str,
    pub table_id: String,
    pub reff_um: f64,
    pub veff: f64,
    pub streams: usize,
    /// Moments per wavelength (the same for all).
    pub count: usize,
    /// Whether the moments fell below the cutoff before the angle grid's resolution limit.
    pub resolved: bool,
    pub wavelengths_nm: Vec<f64>,
    pub cext_um2: Vec<f64>,
    pub ssa: Vec<f64>,
    pub g: Vec<f64>,
    pub wavelengths: Vec<Wavelength>,
}

/// The largest moment the table's grid resolves (module docs).
pub fn resolvable(angles_deg: &[f64]) -> usize {
    let widest = angles_deg
        .windows(2)
        .filter(|w| w[0] < PEAK_DEG)
        .map(|w| w[1] - w[0])
        .fold(0.0f64, f64::max);
    let l = (180.0 / widest.max(1e-6)).floor() as usize;
    l.clamp(2, legendre::MAX_MOMENTS - 1)
}

/// The first index `n` with `|(2l+1) χ_l| < cutoff` for `l` in `n … n + TAIL`, if any.
fn cut(chi: &[f64], cutoff: f64) -> Option<usize> {
    (1..chi.len().saturating_sub(TAIL))
        .find(|&n| (n..n + TAIL).all(|l| ((2 * l + 1) as f64 * chi[l]).abs() < cutoff))
}

/// Legendre moments and δ-M of every wavelength of `t`, which must cover the whole sphere.
pub fn export(t: &Table, o: &Options) -> Result<LegendreExport, ExportError> {
    need_full_sphere(t, "Legendre moments")?;
    if !(o.cutoff.is_finite() && o.cutoff > 0.0 && o.cutoff < 1.0) {
        return Err(ExportError(format!(
            "the moment cutoff must be in (0, 1), got {}",
            o.cutoff
        )));
    }
    let rows = p11_rows(t)?;
    let limit = resolvable(&t.angles_deg).max(o.streams + 1);
    let mut resolved = true;
    let count = match o.count {
        Some(n) => {
            if n <= o.streams {
                return Err(ExportError(format!(
                    "--moments {n}: δ-M for {} streams needs more than {} moments",
                    o.streams, o.streams
                )));
            }
            n
        }
        None => {
            let mut need = o.streams + 1;
            for row in &rows {
                let mut n = 64usize.max(o.streams + 1 + TAIL);
                loop {
                    let m = n.min(limit + TAIL + 1);
                    let chi = legendre::moments(&t.angles_deg, row, m)?;
                    if let Some(c) = cut(&chi, o.cutoff) {
                        need = need.max(c);
                        break;
                    }
                    if m > limit + TAIL {
                        resolved = false;
                        need = need.max(limit);
                        break;
                    }
                    n *= 2;
                }
            }
            need.max(o.streams + 1)
        }
    };
    let mut out = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let chi = legendre::moments(&t.angles_deg, row, count)?;
        let d = legendre::delta_m(&chi, o.streams)?;
        out.push(Wavelength {
            wavelength_nm: t.wavelengths_nm[i],
            moments: chi,
            delta_m_f: d.f,
            delta_m_moments: d.moments,
            normalisation: legendre::normalisation(&t.angles_deg, row)?,
        });
    }
    Ok(LegendreExport {
        format: "glory-legendre/1",
        convention: "DISORT PMOM: chi_l = (1/2) int P(mu) P_l(mu) dmu / ((1/2) int P dmu), \
                     P(mu) = sum (2l+1) chi_l P_l(mu); delta-M f = chi_streams (Wiscombe 1977)",
        table_id: t.id.as_str().to_string(),
        reff_um: t.moments.reff_um,
        veff: t.moments.veff,
        streams: o.streams,
        count,
        resolved,
        wavelengths_nm: t.wavelengths_nm.clone(),
        cext_um2: t.cext_um2.clone(),
        ssa: t.ssa.clone(),
        g: t.g.clone(),
        wavelengths: out,
    })
}

/// The export as JSON bytes.
pub fn to_json(e: &LegendreExport) -> Result<Vec<u8>, ExportError> {
    let mut v = serde_json::to_vec(e).map_err(|e| ExportError(e.to_string()))?;
    v.push(b'\n');
    Ok(v)
}
