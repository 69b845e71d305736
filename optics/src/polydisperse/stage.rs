//! One stage of one wavelength's integral over radius (the proxy stage on a few angles, or the full
//! stage on every evaluated angle): what is fixed for it ([`Wavelength`]), its Gauss–Kronrod
//! (7, 15) panels in r ([`Panel`]; QUADPACK's QK15 rule, `kronrod`), their evaluation in parallel,
//! and the proxy stage's speculation for the full stage ([`SPECULATION_SCORE`]).

use num_complex::Complex64;
use rayon::prelude::*;

use super::interpolation::AngleInterpolation;
use super::kronrod;
use super::scratch::{Lease, Scratch, ScratchPool, VecPool, take_zeroed};
use crate::OpticsError;
use crate::distribution::TruncatedDistribution;
use crate::mie::{AngleSet, BatchEvaluator, BatchTable, Mie, MieCoefficients};

/// One Gauss–Kronrod panel of one wavelength's integral.
pub(super) struct Panel {
    pub(super) a: f64,
    pub(super) b: f64,
    /// Kronrod integrals: i1 (J), i2 (J), cext, csca, cabs, g·csca, cback.
    pub(super) value: Vec<f64>,
    /// |K − G| of i1 + i2 (J), then of cext, csca.
    pub(super) err: Vec<f64>,
    /// Σ of the series terms over the panel's radii.
    pub(super) terms: u64,
    /// The band of its stage whose angles it was evaluated at ([`Wavelength::bands`]).
    pub(super) band: usize,
    /// The same span at every angle of the full stage, evaluated from this panel's coefficients
    /// when it was born (proxy stage only; see [`SPECULATION_SCORE`]).
    pub(super) full: Option<Box<Panel>>,
}

impl Panel {
    /// The panel's largest share of the allowed error, over the angles and cross-sections.
    pub(super) fn score(&self, allowed: &[f64]) -> f64 {
        self.err
            .iter()
            .zip(allowed)
            .map(|(e, a)| e / a)
            .fold(0.0, f64::max)
    }
}

/// A proxy-stage panel born with an error estimate below this share of the allowed error is also
/// evaluated at every angle of the full stage at once, from the coefficients just computed for it,
/// and the full stage takes that evaluation if the span survives (exactly what evaluating the span
/// there would give: same nodes, same coefficient groups). Measured on the glory slice (tolerance
/// 1e-3): 87 % of the panels born in the proxy stage that survived it were born below 1e-3 and none
/// born below it was split later (of those born below 3e-3, 154 were); the full stage then computes
/// the coefficients of only the remaining spans. A panel speculated and later split costs its
/// full-angle sums in vain (counted in the work); a wrong guess costs time, never accuracy.
pub const SPECULATION_SCORE: f64 = 1e-3;

/// The full stage a proxy stage speculates for: its [`Wavelength`] and the current allowed errors of
/// the proxy's angles and cross-sections.
pub(super) struct Speculation<'a, 'b> {
    pub(super) full: &'a Wavelength<'b>,
    pub(super) allowed: &'a [f64],
}

/// Number of cross-section quantities after the 2J angular ones.
pub(super) const N_CROSS: usize = 5;

/// The angles a stage evaluates the panels of one band of size parameter at: the panels whose
/// upper end has x ≤ `x_top` and above the band below. Each panel's share of the averaged
/// intensities is a cosine polynomial of degree ≤ 2N with N the largest order its radii sum, so a
/// band's Chebyshev nodes need only follow its own top order (the [`polydisperse`] docs, *Angles*).
///
/// [`polydisperse`]: super
#[derive(Clone, Copy)]
pub(super) struct Band<'a> {
    pub(super) x_top: f64,
    pub(super) angles: &'a AngleSet,
    /// πₙ, τₙ tabulated once per table, when it fits [`BATCH_TABLE_MAX_BYTES`].
    ///
    /// [`BATCH_TABLE_MAX_BYTES`]: super::BATCH_TABLE_MAX_BYTES
    pub(super) table: Option<&'a BatchTable>,
    /// When `angles` are Chebyshev nodes standing for the requested angles: the map to them.
    pub(super) interp: Option<&'a AngleInterpolation>,
}

impl Band<'_> {
    /// Length of a panel's values in this band's layout: i1, i2 at its angles, the cross-sections.
    pub(super) fn values(&self) -> usize {
        2 * self.angles.len() + N_CROSS
    }

    /// An angular quantity at the band's angles, at the requested ones: by the exact map, or
    /// (`exact` false, for the refinement's scale) by the local one, to about 1e-4.
    pub(super) fn at_requested(&self, v: &[f64], exact: bool) -> Vec<f64> {
        match self.interp {
            Some(i) if exact => i.apply(v),
            Some(i) => {
                let mut out = Vec::with_capacity(i.requested);
                i.apply_local(v, &mut out);
                out
            }
            None => v.to_vec(),
        }
    }
}

/// Everything fixed for one wavelength.
pub(super) struct Wavelength<'a> {
    pub(super) k: f64,
    pub(super) dx0: f64,
    /// The Gauss–Kronrod pair of every panel.
    pub(super) rule: kronrod::PanelRule,
    pub(super) m: Complex64,
    /// The stage's bands, ascending in `x_top`; the last covers every radius (and takes the
    /// atoms).
    pub(super) bands: &'a [Band<'a>],
    /// Number of requested angles (of this stage): the layout of the panels' error estimates.
    pub(super) requested: usize,
    /// Where the angular sums may stop ([`BatchEvaluator::with_term_cutoff`]).
    pub(super) term_cutoff: f64,
    pub(super) dist: &'a TruncatedDistribution,
    /// The build's scratches (every stage and wavelength uses the same term cutoff).
    pub(super) pool: &'a ScratchPool,
    /// This stage's dropped panels' vectors.
    pub(super) vecs: &'a VecPool,
}

impl<'a> Wavelength<'a> {
    /// The band whose angles evaluate a panel ending at radius `b` (µm).
    pub(super) fn band_of(&self, b: f64) -> usize {
        let x = self.k * b;
        self.bands
            .iter()
            .position(|band| x <= band.x_top)
            .unwrap_or(self.bands.len() - 1)
    }

    /// The last band: it covers every radius and holds the atoms.
    pub(super) fn top(&self) -> usize {
        self.bands.len() - 1
    }

    /// One zeroed value vector per band, in its layout.
    pub(super) fn band_values(&self) -> Vec<Vec<f64>> {
        self.bands.iter().map(|b| vec![0.0; b.values()]).collect()
    }

    /// Per-band sums (each in its band's layout) at the requested angles: i₁, i₂ and the
    /// cross-section sums; `exact` as for [`Band::at_requested`].
    pub(super) fn at_requested(
        &self,
        per_band: &[Vec<f64>],
        exact: bool,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut i1, mut i2) = (vec![0.0; self.requested], vec![0.0; self.requested]);
        let mut cross = vec![0.0; N_CROSS];
        for (band, v) in self.bands.iter().zip(per_band) {
            let j = band.angles.len();
            for (t, s) in i1.iter_mut().zip(band.at_requested(&v[..j], exact)) {
                *t += s;
            }
            for (t, s) in i2.iter_mut().zip(band.at_requested(&v[j..2 * j], exact)) {
                *t += s;
            }
            cross.iter_mut().zip(&v[2 * j..]).for_each(|(t, s)| *t += s);
        }
        (i1, i2, cross)
    }

    /// The (term × angle × radius) work of `terms` summed at band `band`'s angles.
    pub(super) fn work(&self, band: usize, terms: u64) -> f64 {
        terms as f64 * self.bands[band].angles.evaluations() as f64
    }

    /// Accumulate `weight ×` the integrand at radius r into `value` (layout of [`Panel::value`] in
    /// `band`); returns the number of series terms used.
    pub(super) fn add_radius(
        &self,
        band: usize,
        r: f64,
        weight: f64,
        scratch: &mut Scratch,
        value: &mut [f64],
    ) -> Result<u64, OpticsError> {
        if weight == 0.0 {
            return Ok(0);
        }
        let x = self.k * r;
        let angles = self.bands[band].angles;
        let j = angles.len();
        let Scratch {
            mie,
            s1,
            s2,
            i1,
            i2,
            ..
        } = scratch;
        let c = mie.evaluate(x, self.m, angles, &mut s1[..j], &mut s2[..j])?;
        i1.clear();
        i1.extend(s1[..j].iter().map(|s| s.norm_sqr()));
        i2.clear();
        i2.extend(s2[..j].iter().map(|s| s.norm_sqr()));
        Ok(self.accumulate(r, weight, c, &i1[..j], &i2[..j], value))
    }

    /// `value += weight ×` the integrand of the sphere of radius r with coefficients `c` and
    /// intensities `i1` = |S1|², `i2` = |S2|²; returns its number of terms.
    fn accumulate(
        &self,
        r: f64,
        weight: f64,
        c: &MieCoefficients,
        i1: &[f64],
        i2: &[f64],
        value: &mut [f64],
    ) -> u64 {
        let e = c.efficiencies();
        let j = i1.len();
        let w_i = weight / (self.k * self.k);
        for (q, s) in value[..j].iter_mut().zip(i1) {
            *q += w_i * s;
        }
        for (q, s) in value[j..2 * j].iter_mut().zip(i2) {
            *q += w_i * s;
        }
        let area = std::f64::consts::PI * r * r * weight;
        let cross = &mut value[2 * j..];
        cross[0] += e.qext * area;
        cross[1] += e.qsca * area;
        cross[2] += e.qabs * area;
        cross[3] += e.g * e.qsca * area;
        cross[4] += e.qback * area / (4.0 * std::f64::consts::PI);
        c.terms() as u64
    }

    /// The most angles any band evaluates.
    fn most_angles(&self) -> usize {
        self.bands.iter().map(|b| b.angles.len()).max().unwrap_or(0)
    }

    pub(super) fn new_scratch(&self) -> Scratch {
        Scratch {
            mie: Mie::new(),
            s1: vec![Complex64::default(); self.most_angles()],
            s2: vec![Complex64::default(); self.most_angles()],
            batch: BatchEvaluator::new()
                .with_term_cutoff(self.term_cutoff)
                .without_coefficient_vectors(),
            i1: Vec::new(),
            i2: Vec::new(),
            gauss: Vec::new(),
            one: Vec::new(),
            diff: Vec::new(),
        }
    }

    /// A scratch from the build's pool (or a new one), its amplitudes sized for these angles.
    fn lease(&self) -> Lease<'_> {
        let pooled = self.pool.0.lock().ok().and_then(|mut p| p.pop());
        let mut scratch = pooled.unwrap_or_else(|| self.new_scratch());
        let a = self.most_angles().max(scratch.s1.len());
        scratch.s1.resize(a, Complex64::default());
        scratch.s2.resize(a, Complex64::default());
        Lease {
            scratch,
            pool: self.pool,
        }
    }

    /// Spans a batch evaluates together: as many as fill two groups of coefficient lanes (16
    /// radii; `mie::coefficient_lanes` computes two groups to a call), at least one.
    pub(super) fn spans_per_batch(&self) -> usize {
        (16 / self.rule.nodes()).max(1)
    }

    /// Integrate over consecutive spans, in one batch where they share a band with a table (their
    /// radii together against its table), else one by one ([`Self::panel`]).
    fn panels(
        &self,
        spans: &[(f64, f64)],
        scratch: &mut Scratch,
    ) -> Result<Vec<Panel>, OpticsError> {
        let band = self.band_of(spans[0].1);
        let table = self.bands[band].table;
        let same = spans.iter().all(|s| self.band_of(s.1) == band);
        let (Some(table), true, true) = (table, same, spans.len() > 1) else {
            return spans
                .iter()
                .map(|&(a, b)| self.panel(a, b, scratch))
                .collect();
        };
        let n = self.rule.nodes();
        let mut xs = [0.0; 2 * kronrod::MAX_NODES];
        let mut xs_len = 0;
        for &(a, b) in spans {
            let nodes = kronrod::rule_nodes(self.rule, a, b);
            for (r, _, _) in nodes.as_slice() {
                xs[xs_len] = self.k * r;
                xs_len += 1;
            }
        }
        let j = self.bands[band].angles.len();
        let (batch, i1, i2) = scratch.intensities(xs_len * j);
        batch.evaluate_intensities(&xs[..xs_len], self.m, table, i1, i2)?;
        spans
            .iter()
            .enumerate()
            .map(|(s, &(a, b))| self.batched_panel(band, a, b, s * n, scratch))
            .collect()
    }

    /// Integrate over one panel with the stage's Gauss–Kronrod pair.
    fn panel(&self, a: f64, b: f64, scratch: &mut Scratch) -> Result<Panel, OpticsError> {
        let band = self.band_of(b);
        let j = self.bands[band].angles.len();
        if let Some(table) = self.bands[band].table {
            // All the panel's radii at once against the band's table (`mie::batch`).
            let nodes = kronrod::rule_nodes(self.rule, a, b);
            let mut xs = [0.0; kronrod::MAX_NODES];
            for (x, (r, _, _)) in xs.iter_mut().zip(nodes.as_slice()) {
                *x = self.k * r;
            }
            let (batch, i1, i2) = scratch.intensities(nodes.len * j);
            batch.evaluate_intensities(&xs[..nodes.len], self.m, table, i1, i2)?;
            return self.batched_panel(band, a, b, 0, scratch);
        }
        self.kronrod_panel(band, a, b, scratch, |scratch, kron, gauss, one| {
            let mut terms = 0;
            for &(r, wk, wg) in kronrod::rule_nodes(self.rule, a, b).as_slice() {
                let pdf = self.dist.pdf(r)?;
                one.iter_mut().for_each(|v| *v = 0.0);
                terms += self.add_radius(band, r, pdf, scratch, one)?;
                for ((k, g), o) in kron.iter_mut().zip(gauss.iter_mut()).zip(&*one) {
                    *k += wk * o;
                    *g += wg * o;
                }
            }
            Ok(terms)
        })
    }

    /// One panel [a, b] from its (7, 15) sums K = Σ wₖ f(rₖ) and G = Σ w_g f(rₖ) over the nodes of
    /// `kronrod::nodes`: `sums` adds them into `kron` and `gauss` (with `one` for a node's own f, all
    /// 2j + [`N_CROSS`] long and zeroed) and returns the terms it took; [`Self::finish_panel`] makes
    /// the panel, and the scratch gets its buffers back.
    fn kronrod_panel(
        &self,
        band: usize,
        a: f64,
        b: f64,
        scratch: &mut Scratch,
        sums: impl FnOnce(&mut Scratch, &mut [f64], &mut [f64], &mut [f64]) -> Result<u64, OpticsError>,
    ) -> Result<Panel, OpticsError> {
        let q = self.bands[band].values();
        let mut kron = self.vecs.zeros(q);
        let (mut gauss, mut one) = (
            take_zeroed(&mut scratch.gauss, q),
            take_zeroed(&mut scratch.one, q),
        );
        let terms = sums(scratch, &mut kron, &mut gauss, &mut one)?;
        let panel = self.finish_panel(band, a, b, kron, &gauss, terms, &mut scratch.diff);
        (scratch.gauss, scratch.one) = (gauss, one);
        Ok(panel)
    }

    /// The spans `spans[i]` of `wanted` at this wavelength's angles from the coefficients
    /// `scratch.batch` holds for the nodes of every span (a proxy stage's [`Self::panels`] just
    /// computed them), each `None` without a table: the batch resummed once per band they fall in.
    fn resummed(
        &self,
        spans: &[(f64, f64)],
        wanted: &[usize],
        scratch: &mut Scratch,
    ) -> Result<Vec<Option<Panel>>, OpticsError> {
        let mut out: Vec<Option<Panel>> = (0..wanted.len()).map(|_| None).collect();
        let mut done = vec![false; wanted.len()];
        let count = self.rule.nodes() * spans.len();
        for k in 0..wanted.len() {
            if done[k] {
                continue;
            }
            let band = self.band_of(spans[wanted[k]].1);
            let Some(table) = self.bands[band].table else {
                done[k] = true;
                continue;
            };
            let j = self.bands[band].angles.len();
            let (batch, i1, i2) = scratch.intensities(count * j);
            batch.resum_intensities(table, i1, i2)?;
            for l in k..wanted.len() {
                let (a, b) = spans[wanted[l]];
                if !done[l] && self.band_of(b) == band {
                    let first = wanted[l] * self.rule.nodes();
                    out[l] = Some(self.batched_panel(band, a, b, first, scratch)?);
                    done[l] = true;
                }
            }
        }
        Ok(out)
    }

    /// The panel from its radii's |S1|², |S2|² in `scratch.i1`, `i2` and their coefficients in
    /// `scratch.batch`, from the batch's sphere `first` on.
    fn batched_panel(
        &self,
        band: usize,
        a: f64,
        b: f64,
        first: usize,
        scratch: &mut Scratch,
    ) -> Result<Panel, OpticsError> {
        let j = self.bands[band].angles.len();
        self.kronrod_panel(band, a, b, scratch, |scratch, kron, gauss, one| {
            let mut terms = 0;
            let cs = &scratch.batch.coefficients()[first..];
            let nodes = kronrod::rule_nodes(self.rule, a, b);
            for (i, ((r, wk, wg), c)) in nodes.as_slice().iter().zip(cs).enumerate() {
                let i = first + i;
                let pdf = self.dist.pdf(*r)?;
                let (s1, s2) = (&scratch.i1[i * j..][..j], &scratch.i2[i * j..][..j]);
                terms += scratch.batch.terms_used()[i] as u64;
                if *wg == 0.0 {
                    // A Kronrod-only node: straight into the Kronrod sums.
                    self.accumulate(*r, pdf * wk, c, s1, s2, kron);
                    continue;
                }
                one.iter_mut().for_each(|v| *v = 0.0);
                self.accumulate(*r, pdf, c, s1, s2, one);
                for ((k, g), o) in kron.iter_mut().zip(gauss.iter_mut()).zip(&*one) {
                    *k += wk * o;
                    *g += wg * o;
                }
            }
            Ok(terms)
        })
    }

    /// A panel from its Kronrod and Gauss sums: the error estimate |K15 − G7| of i₁ + i₂ at the
    /// requested angles (carried there by the local interpolation), then of C_ext, C_sca.
    #[allow(clippy::too_many_arguments)]
    fn finish_panel(
        &self,
        band: usize,
        a: f64,
        b: f64,
        kron: Vec<f64>,
        gauss: &[f64],
        terms: u64,
        diff: &mut Vec<f64>,
    ) -> Panel {
        let j = self.bands[band].angles.len();
        diff.clear();
        diff.extend((0..j).map(|i| kron[i] + kron[j + i] - gauss[i] - gauss[j + i]));
        let mut err = self.vecs.take();
        err.reserve(self.requested + 2);
        match self.bands[band].interp {
            Some(i) => i.apply_local_abs(diff, &mut err),
            None => err.extend(diff.iter().map(|d| d.abs())),
        }
        err.push((kron[2 * j] - gauss[2 * j]).abs());
        err.push((kron[2 * j + 1] - gauss[2 * j + 1]).abs());
        Panel {
            a,
            b,
            value: kron,
            err,
            terms,
            band,
            full: None,
        }
    }
}

/// Evaluate panels in parallel, [`Wavelength::spans_per_batch`] consecutive spans per task, each
/// thread with its own Mie scratch; with `speculation`, a panel born below [`SPECULATION_SCORE`] is
/// evaluated for its full stage too.
pub(super) fn evaluate_panels(
    wl: &Wavelength<'_>,
    spans: &[(f64, f64)],
    speculation: Option<&Speculation<'_, '_>>,
) -> Result<Vec<Panel>, OpticsError> {
    let groups: Vec<Vec<Panel>> = spans
        .par_chunks(wl.spans_per_batch())
        .map_init(
            || wl.lease(),
            |lease, chunk| {
                let scratch = &mut lease.scratch;
                let mut ps = wl.panels(chunk, scratch)?;
                let Some(sp) = speculation else {
                    return Ok(ps);
                };
                // Only after a batched evaluation: `resummed` sums the coefficients the batch
                // holds (all of the chunk's spans when they were evaluated together, else the
                // last span's).
                let together = chunk.len() > 1 && ps.iter().all(|p| p.band == ps[0].band);
                let wanted: Vec<usize> = ps
                    .iter()
                    .enumerate()
                    .filter(|(i, p)| {
                        wl.bands[p.band].table.is_some()
                            && (together || *i == ps.len() - 1)
                            && p.score(sp.allowed) < SPECULATION_SCORE
                    })
                    .map(|(i, _)| i)
                    .collect();
                // A chunk evaluated together is resummed whole: only when all of it qualifies
                // (on the r_eff 10 µm slice with the 7-point rule, resumming part-qualified pairs
                // cost 10 % more CPU for the same table).
                if wanted.is_empty() || (together && wanted.len() < ps.len()) {
                    return Ok(ps);
                }
                let (held, offset) = if together {
                    (chunk, 0)
                } else {
                    (&chunk[chunk.len() - 1..], chunk.len() - 1)
                };
                let local: Vec<usize> = wanted.iter().map(|i| i - offset).collect();
                let full = sp.full.resummed(held, &local, scratch)?;
                for (i, f) in wanted.into_iter().zip(full) {
                    ps[i].full = f.map(Box::new);
                }
                Ok(ps)
            },
        )
        .collect::<Result<_, OpticsError>>()?;
    Ok(groups.into_iter().flatten().collect())
}
