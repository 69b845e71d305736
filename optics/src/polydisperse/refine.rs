//! One wavelength's integral over radius: the panels bisected, worst first, until every angle's
//! i₁ + i₂ and the cross-sections meet the tolerance ([`refine`]), first on the proxy stage's
//! angles and then on every angle, with the atoms added exactly ([`integrate_wavelength`]).

use super::stage::{N_CROSS, Panel, Speculation, Wavelength, evaluate_panels};
use super::table::{WavelengthResult, finish_wavelength};
use crate::OpticsError;

/// How one wavelength's integral went: the panels it ended with and what it cost.
struct Refined {
    panels: Vec<Panel>,
    error_estimate: f64,
    radii: usize,
    terms: u64,
    /// Σ terms of the full-stage evaluations speculated on the way (whether their spans survived
    /// or not), to count in the full stage's work.
    speculated_terms: u64,
}

/// Bisect `panels` of `wl`, worst first, until the summed error estimate of every angle's i₁ + i₂
/// and of C_ext, C_sca is below `tol` of its value (`base`: what the atoms add, in the panels'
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
    let j = wl.angles.len();
    let (mut radii, mut terms, mut speculated_terms) = (0usize, 0u64, 0u64);
    let mut first_ratio = None;
    let error_estimate = loop {
        // Totals over panels (recomputed: cheap next to the Mie work, and free of drift). The
        // error estimate is the plain sum of the panels' |K15 − G7|. (Adding them in quadrature,
        // as if unresolved Mie ripple gave errors of random sign, underestimates the error at
        // 180°: missed resonance peaks bias every under-resolved panel low. Measured in
        // BENCHMARKS.md.)
        let mut value = base.to_vec();
        let mut err_sum = vec![0.0; panels.first().map_or(0, |p| p.err.len())];
        for p in &panels {
            value.iter_mut().zip(&p.value).for_each(|(t, v)| *t += v);
            err_sum.iter_mut().zip(&p.err).for_each(|(t, v)| *t += v);
        }
        let sum: Vec<f64> = (0..j).map(|i| value[i] + value[j + i]).collect();
        let scale: Vec<f64> = wl
            .at_requested(&sum)
            .into_iter()
            .chain([value[2 * j], value[2 * j + 1]])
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
        radii += 15 * new.len();
        terms += new.iter().map(|p| p.terms).sum::<u64>();
        speculated_terms += new
            .iter()
            .filter_map(|p| p.full.as_ref().map(|f| f.terms))
            .sum::<u64>();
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
        speculated_terms,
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
    let j = wl.angles.len();
    let q = 2 * j + N_CROSS;
    let mut total = vec![0.0; q];
    let mut radii = 0usize;
    let mut terms = 0u64;
    let mut work = 0.0;

    // The monodisperse parts are exact: one evaluation each.
    let mut scratch = wl.new_scratch();
    for atom in wl.dist.atoms() {
        terms += wl.add_radius(atom.r_um, atom.weight, &mut scratch, &mut total)?;
        radii += 1;
    }
    work += terms as f64 * wl.angles.evaluations() as f64;
    let mut panels: Vec<Panel> = Vec::new();
    let mut error_estimate = 0.0;
    if wl.dist.has_continuous() {
        let (r_min, r_max) = wl.dist.range();
        let edges = wl.dist.panel_edges(wl.dx0 / wl.k, 0.25)?;
        let mut spans: Vec<(f64, f64)> = edges.windows(2).map(|w| (w[0], w[1])).collect();
        debug_assert!(spans.first().is_none_or(|s| s.0 == r_min));
        debug_assert!(spans.last().is_none_or(|s| s.1 == r_max));
        let mut stage_progress: (f64, f64) = (0.0, 1.0);
        let (mut ready, mut speculated_terms) = (Vec::new(), 0u64);
        if let Some(pw) = proxy {
            // The atoms in the proxy's layout, for its scale.
            let pj = pw.angles.len();
            let mut base = vec![0.0; 2 * pj + N_CROSS];
            let mut ps = pw.new_scratch();
            let mut pterms = 0;
            for atom in wl.dist.atoms() {
                pterms += pw.add_radius(atom.r_um, atom.weight, &mut ps, &mut base)?;
            }
            let first = evaluate_panels(pw, &spans, None)?;
            let first_radii = 15 * first.len();
            pterms += first.iter().map(|p| p.terms).sum::<u64>();
            let report = |f: f64| progress(0.5 * f);
            let full = if speculate { Some(wl) } else { None };
            let done = refine(pw, full, first, &base, tol, max_panels, &report)?;
            radii += first_radii + done.radii;
            pterms += done.terms;
            terms += pterms;
            work += pterms as f64 * pw.angles.evaluations() as f64;
            speculated_terms = done.speculated_terms;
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
        let mut first = evaluate_panels(wl, &spans, None)?;
        let mut fterms: u64 = first.iter().map(|p| p.terms).sum::<u64>() + speculated_terms;
        radii += 15 * first.len();
        first.append(&mut ready);
        // In span order, as one evaluation of every span would give them.
        first.sort_unstable_by(|a, b| a.a.total_cmp(&b.a));
        let report = |f: f64| progress(stage_progress.0 + stage_progress.1 * f);
        let done = refine(wl, None, first, &total, tol, max_panels, &report)?;
        radii += done.radii;
        fterms += done.terms;
        terms += fterms;
        work += fterms as f64 * wl.angles.evaluations() as f64;
        error_estimate = done.error_estimate;
        panels = done.panels;
    }
    for p in &panels {
        total.iter_mut().zip(&p.value).for_each(|(t, v)| *t += v);
    }
    let (i1, rest) = total.split_at(j);
    let (i2, cross) = rest.split_at(j);
    // Interpolated values carry an error of about 1e-15 of the largest over the span: clamp the
    // (physically non-negative) intensities so that a deep minimum cannot round below zero.
    let clamp = |v: Vec<f64>| -> Vec<f64> { v.into_iter().map(|x| x.max(0.0)).collect() };
    let (i1, i2) = (clamp(wl.at_requested(i1)), clamp(wl.at_requested(i2)));
    Ok(finish_wavelength(
        &i1,
        &i2,
        cross,
        error_estimate,
        radii,
        terms,
        work,
    ))
}
