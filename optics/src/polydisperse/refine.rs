//! One wavelength's integral over radius: the panels bisected, worst first, until every angle's
//! i₁ + i₂ and the cross-sections meet the tolerance ([`refine`]), first on the proxy stage's
//! angles and then on every angle, with the atoms added exactly ([`integrate_wavelength`]).

use super::stage::{Panel, Speculation, Wavelength, evaluate_panels};
use super::table::{WavelengthResult, finish_wavelength};
use crate::OpticsError;

/// How one wavelength's integral went: the panels it ended with and what it cost.
struct Refined {
    panels: Vec<Panel>,
    error_estimate: f64,
    radii: usize,
    terms: u64,
    /// The (term × angle × radius) work of its evaluations.
    work: f64,
    /// Σ terms, and the work, of the full-stage evaluations speculated on the way (whether their
    /// spans survived or not), to count in the full stage's.
    speculated_terms: u64,
    speculated_work: f64,
}

/// Bisect `panels` of `wl`, worst first, until the summed error estimate of every angle's i₁ + i₂
/// and of C_ext, C_sca is below `tol` of its value (`base`: what the atoms add, in the top band's
/// layout), or `max_panels` is reached. `progress` gets the fraction of the way, on a log scale, from
/// the first estimate to the tolerance. With `full` (a proxy stage), new panels born below
/// [`SPECULATION_SCORE`] are evaluated for `full` too.
///
/// [`SPECULATION_SCORE`]: super::SPECULATION_SCORE
fn refine(
    wl: &Wavelength<'_>,
    full: Option<&Wavelength<'_>>,
    mut panels: Vec<Panel>,
    base: &[f64],
    tol: f64,
    max_panels: usize,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Refined, OpticsError> {
    let (mut radii, mut terms, mut speculated_terms) = (0usize, 0u64, 0u64);
    let (mut work, mut speculated_work) = (0.0, 0.0);
    let mut first_ratio = None;
    let error_estimate = loop {
        // Totals over panels (recomputed: cheap next to the Mie work, and free of drift). The
        // error estimate is the plain sum of the panels' |K15 − G7|. (Adding them in quadrature,
        // as if unresolved Mie ripple gave errors of random sign, underestimates the error at
        // 180°: missed resonance peaks bias every under-resolved panel low. Measured in
        // BENCHMARKS.md.)
        // Each band's values in its own layout, then at the requested angles.
        let mut value = wl.band_values();
        value[wl.top()].copy_from_slice(base);
        let mut err_sum = vec![0.0; panels.first().map_or(0, |p| p.err.len())];
        for p in &panels {
            value[p.band]
                .iter_mut()
                .zip(&p.value)
                .for_each(|(t, v)| *t += v);
            err_sum.iter_mut().zip(&p.err).for_each(|(t, v)| *t += v);
        }
        let (i1, i2, cross) = wl.at_requested(&value, false);
        let scale: Vec<f64> = i1
            .iter()
            .zip(&i2)
            .map(|(a, b)| a + b)
            .chain([cross[0], cross[1]])
            .map(|v| v.abs().max(f64::MIN_POSITIVE))
            .collect();
        let ratio = err_sum
            .iter()
            .zip(&scale)
            .map(|(v, s)| v / s)
            .fold(0.0, f64::max);
        let first = *first_ratio.get_or_insert(ratio);
        if ratio <= tol || panels.len() >= max_panels {
            break ratio;
        }
        if first > tol {
            progress(((first / ratio).ln() / (first / tol).ln()).clamp(0.0, 0.99));
        }
        // Score each panel by its largest share of the allowed error; split the worst.
        let allowed: Vec<f64> = scale.iter().map(|s| tol * s).collect();
        let mut scored: Vec<(f64, usize)> = panels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = p.score(&allowed);
                // A panel too narrow to split further is left as it is.
                let splittable = p.b - p.a > 1e-9 * p.b;
                (if splittable { s } else { 0.0 }, i)
            })
            .collect();
        scored.sort_unstable_by(|x, y| y.0.total_cmp(&x.0));
        if scored[0].0 == 0.0 {
            break ratio;
        }
        let cutoff = 0.25 * scored[0].0;
        let room = max_panels.saturating_sub(panels.len()).max(1);
        let batch = scored
            .iter()
            .take_while(|s| s.0 >= cutoff && s.0 > 0.0)
            .take(room.min((panels.len() / 2).max(8)))
            .map(|s| s.1)
            .collect::<Vec<_>>();
        let mut halves = Vec::with_capacity(2 * batch.len());
        for &i in &batch {
            let (a, b) = (panels[i].a, panels[i].b);
            let mid = 0.5 * (a + b);
            halves.push((a, mid));
            halves.push((mid, b));
        }
        let speculation = full.map(|full| Speculation {
            full,
            allowed: &allowed,
        });
        let mut new = evaluate_panels(wl, &halves, speculation.as_ref())?;
        radii += wl.rule.nodes() * new.len();
        terms += new.iter().map(|p| p.terms).sum::<u64>();
        work += new.iter().map(|p| wl.work(p.band, p.terms)).sum::<f64>();
        if let Some(fw) = full {
            for f in new.iter().filter_map(|p| p.full.as_ref()) {
                speculated_terms += f.terms;
                speculated_work += fw.work(f.band, f.terms);
            }
        }
        let mut remove = batch;
        remove.sort_unstable_by(|a, b| b.cmp(a));
        for i in remove {
            wl.vecs.give(panels.swap_remove(i));
        }
        panels.append(&mut new);
    };
    Ok(Refined {
        panels,
        error_estimate,
        radii,
        terms,
        work,
        speculated_terms,
        speculated_work,
    })
}

/// One wavelength: the atoms exactly, the continuous part by [`refine`] — first, when the request
/// has many angles, on `proxy` (a subset of them, see [`PROXY_ANGLES`]) from the initial panels,
/// then on every angle from the panels the proxy stage ended with.
///
/// [`PROXY_ANGLES`]: super::PROXY_ANGLES
pub(super) fn integrate_wavelength(
    wl: &Wavelength<'_>,
    proxy: Option<&Wavelength<'_>>,
    speculate: bool,
    tol: f64,
    max_panels: usize,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<WavelengthResult, OpticsError> {
    let top = wl.top();
    let mut total = wl.band_values();
    let mut radii = 0usize;
    let mut terms = 0u64;
    let mut work = 0.0;

    // The monodisperse parts are exact: one evaluation each, at the top band's angles.
    let mut scratch = wl.new_scratch();
    for atom in wl.dist.atoms() {
        terms += wl.add_radius(top, atom.r_um, atom.weight, &mut scratch, &mut total[top])?;
        radii += 1;
    }
    work += wl.work(top, terms);
    let mut panels: Vec<Panel> = Vec::new();
    let mut error_estimate = 0.0;
    if wl.dist.has_continuous() {
        let (r_min, r_max) = wl.dist.range();
        let edges = wl.dist.panel_edges(wl.dx0 / wl.k, 0.25)?;
        let mut spans: Vec<(f64, f64)> = edges.windows(2).map(|w| (w[0], w[1])).collect();
        debug_assert!(spans.first().is_none_or(|s| s.0 == r_min));
        debug_assert!(spans.last().is_none_or(|s| s.1 == r_max));
        let mut stage_progress: (f64, f64) = (0.0, 1.0);
        let (mut ready, mut speculated_terms, mut speculated_work) = (Vec::new(), 0u64, 0.0);
        if let Some(pw) = proxy {
            // The atoms in the proxy's layout, for its scale.
            let ptop = pw.top();
            let mut base = pw.band_values();
            let mut ps = pw.new_scratch();
            let mut pterms = 0;
            for atom in wl.dist.atoms() {
                pterms += pw.add_radius(ptop, atom.r_um, atom.weight, &mut ps, &mut base[ptop])?;
            }
            work += pw.work(ptop, pterms);
            let first = evaluate_panels(pw, &spans, None)?;
            let first_radii = pw.rule.nodes() * first.len();
            pterms += first.iter().map(|p| p.terms).sum::<u64>();
            work += first.iter().map(|p| pw.work(p.band, p.terms)).sum::<f64>();
            let report = |f: f64| progress(0.5 * f);
            let full = if speculate { Some(wl) } else { None };
            let done = refine(pw, full, first, &base[ptop], tol, max_panels, &report)?;
            radii += first_radii + done.radii;
            pterms += done.terms;
            terms += pterms;
            work += done.work;
            (speculated_terms, speculated_work) = (done.speculated_terms, done.speculated_work);
            // The spans it ended with: those evaluated for the full stage already, and the rest.
            spans.clear();
            for p in done.panels {
                match p.full {
                    Some(f) => ready.push(*f),
                    None => spans.push((p.a, p.b)),
                }
            }
            stage_progress = (0.5, 0.5);
        }
        // In span order, so that neighbours of one band share a batch.
        spans.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut first = evaluate_panels(wl, &spans, None)?;
        let mut fterms: u64 = first.iter().map(|p| p.terms).sum::<u64>() + speculated_terms;
        work += first.iter().map(|p| wl.work(p.band, p.terms)).sum::<f64>() + speculated_work;
        radii += wl.rule.nodes() * first.len();
        first.append(&mut ready);
        // In span order, as one evaluation of every span would give them.
        first.sort_unstable_by(|a, b| a.a.total_cmp(&b.a));
        let report = |f: f64| progress(stage_progress.0 + stage_progress.1 * f);
        let done = refine(wl, None, first, &total[top], tol, max_panels, &report)?;
        radii += done.radii;
        fterms += done.terms;
        terms += fterms;
        work += done.work;
        error_estimate = done.error_estimate;
        panels = done.panels;
    }
    for p in &panels {
        total[p.band]
            .iter_mut()
            .zip(&p.value)
            .for_each(|(t, v)| *t += v);
    }
    let (i1, i2, cross) = wl.at_requested(&total, true);
    // Interpolated values carry an error of about 1e-15 of the largest over the span: clamp the
    // (physically non-negative) intensities so that a deep minimum cannot round below zero.
    let clamp = |v: Vec<f64>| -> Vec<f64> { v.into_iter().map(|x| x.max(0.0)).collect() };
    let (i1, i2) = (clamp(i1), clamp(i2));
    Ok(finish_wavelength(
        &i1,
        &i2,
        &cross,
        error_estimate,
        radii,
        terms,
        work,
    ))
}
