//! What a request will cost, estimated before any Mie work ([`TableRequest::estimate`]): radii from
//! the initial panels and a refinement allowance fitted on the growth runs (BENCHMARKS.md, *How
//! the builder's cost grows*), spread over the size range as the builder spends them, terms growing
//! like x, angle evaluations from the proxy stage and each size band's Chebyshev nodes, and seconds
//! from the per-unit costs measured in BENCHMARKS.md §2.1.

use super::build::{BAND_RATIO, MAX_BANDS, PROXY_ANGLES, proxy_degrees};
use super::interpolation::{interpolation_nodes, node_degrees, sorted_distinct};
use super::request::TableRequest;
use crate::OpticsError;
use crate::mie::AngleSet;

/// What a request will cost, estimated before any Mie work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostEstimate {
    /// Radii over all wavelengths (initial panels × 15 × an allowance for refinement).
    pub radii: f64,
    /// Σ over radii of terms × angle evaluations: the inner-loop work.
    pub term_angle_products: f64,
    /// Seconds on one core of the reference machine (BENCHMARKS.md).
    pub core_seconds: f64,
}

/// Seconds per unit of the estimate's cost model, measured on this machine: per (term × angle ×
/// radius) of the batched sums, with their rows, stores and the |S|² accumulation (0.18 ns on the
/// quiet glory slice of BENCHMARKS.md §2.1, one thread; 0.26 ns with the size bands' smaller
/// tables and on the larger droplets' tables that outgrow the caches, §2.4: 0.22 between); and per
/// term and radius of the coefficient lanes (≈ 10 ns per lane and order, over the lanes' top
/// order, which runs past the terms). Used only for estimates; the test `estimate_follows_the_build`
/// holds the counted parts to the build's own counts.
const NS_PER_TERM_ANGLE: f64 = 0.22;
const NS_PER_TERM: f64 = 12.0;
/// Of the radii a wavelength evaluates, the share in the final panels, which the full stage sums at
/// every node (measured on the glory slice: 60 180 of 120 375 at 1e-3, 0.47–0.52 at 1e-2…1e-4); the
/// proxy stage sums all of them at its few angles.
const FINAL_SHARE: f64 = 0.5;
/// Where in the size range the radii go: the builder refines where the integrand carries error,
/// roughly in proportion to (n(r) r²)^RADII_WEIGHT (the droplets' share of the cross-sections, flattened:
/// the panels reach into the tails, where n r² is small but the ripple is as dense); fitted on the
/// growth runs' counted work.
const RADII_WEIGHT: f64 = 0.5;
/// Samples of the size range for the estimate's sums over x.
const SAMPLES: usize = 256;

/// Radii per wavelength that refinement typically needs, as a multiple of the initial panels' nodes:
/// `0.75 · tolerance^−0.4 · δx₀/0.5 · (x̄/100)^0.3` with x̄ the middle of the size range; fitted on
/// the growth runs of BENCHMARKS.md (gamma r_eff 2–50 µm, v_eff 0.02 and 0.1, 1e-2 and 1e-3): the
/// resonances narrow as x grows, so the radii per unit of x grow like x^0.3.
fn refinement_allowance(tolerance: f64, dx0: f64, x_mid: f64) -> f64 {
    (0.75 * tolerance.powf(-0.4) * dx0 / 0.5 * (x_mid / 100.0).powf(0.3)).max(1.0)
}

/// Mean terms the sums keep at size parameter x, and (plus 4) about the largest order they use.
fn terms_at(x: f64) -> f64 {
    x + 4.05 * x.cbrt() + 2.0
}

impl TableRequest {
    /// The cost, estimated from the grid sizes and the size-parameter range alone, for the builder
    /// as it runs by default: every radius summed at the proxy stage's angles (when there is one),
    /// the final panels' radii at the Chebyshev nodes of their size band (or at the requested
    /// angles, where nodes would not be fewer), every radius's coefficients once.
    pub fn estimate(&self) -> Result<CostEstimate, OpticsError> {
        self.validate()?;
        let angles = AngleSet::from_degrees(&self.angles_deg)?;
        let evals = angles.evaluations().max(1) as f64;
        // The proxy stage's angle evaluations (as the build counts them: a pair θ, 180° − θ
        // once) and its angles (what they cost: a pair twice a single).
        let (proxy, proxy_cost) = match proxy_degrees(&self.angles_deg, PROXY_ANGLES) {
            Some(d) if self.distribution.has_continuous() => (
                AngleSet::from_degrees(&d)?.evaluations() as f64,
                d.len() as f64,
            ),
            _ => (0.0, 0.0),
        };
        let cost = (angles.len()
            - angles
                .degrees()
                .iter()
                .filter(|&&d| d == 0.0 || d == 180.0)
                .count())
        .max(1) as f64;
        let sorted = sorted_distinct(&self.angles_deg);
        let (r_min, r_max) = self.distribution.range();
        let (mut radii, mut work, mut secs) = (0.0, 0.0, 0.0);
        for &l in &self.wavelengths_nm {
            let k = 2.0 * std::f64::consts::PI * self.medium_index / (l / 1000.0);
            let (x0, x1) = (k * r_min, k * r_max);
            if !self.distribution.has_continuous() {
                // Atoms: one radius each, at every requested angle.
                let n = self.distribution.atoms().len() as f64;
                let units = n * terms_at(x1) * evals;
                radii += n;
                work += units;
                secs += n * terms_at(x1) * (cost * NS_PER_TERM_ANGLE + NS_PER_TERM) * 1e-9;
                continue;
            }
            // The initial panels (narrower than δx₀ where the ln r limit is the tighter one, at
            // small x), or δx₀-wide panels with the refinement's allowance, whichever is more.
            let panels = self
                .distribution
                .panel_edges(self.initial_panel_dx / k, 0.25)?
                .len()
                .saturating_sub(1)
                .max(1) as f64;
            let allowance =
                refinement_allowance(self.tolerance, self.initial_panel_dx, 0.5 * (x0 + x1));
            let refined = (x1 - x0) / self.initial_panel_dx * allowance;
            let n = 15.0 * panels.max(refined);
            // The full stage's bands, as the builder makes them (`band_stores`), each with the
            // angle evaluations of its nodes.
            let bands = estimated_bands(&sorted, self.angles_deg.len(), (evals, cost), x0, x1);
            // The radii spread over x by their weight; each sample's terms and band.
            let dx = (x1 - x0) / SAMPLES as f64;
            let mut samples = Vec::with_capacity(SAMPLES);
            for i in 0..SAMPLES {
                let x = x0 + (i as f64 + 0.5) * dx;
                let r = x / k;
                let w = (self.distribution.pdf(r)? * r * r)
                    .max(0.0)
                    .powf(RADII_WEIGHT);
                samples.push((x, w));
            }
            let total: f64 = samples.iter().map(|s| s.1).sum();
            let (mut terms, mut units, mut costed) = (0.0, 0.0, 0.0);
            for &(x, w) in &samples {
                let share = if total > 0.0 {
                    w / total
                } else {
                    1.0 / SAMPLES as f64
                };
                let t = n * share * terms_at(x);
                let (full, full_cost) = bands
                    .iter()
                    .find(|b| x <= b.0)
                    .map_or((evals, cost), |b| (b.1, b.2));
                terms += t;
                let share = if proxy > 0.0 { FINAL_SHARE } else { 1.0 };
                units += t * (proxy + share * full);
                costed += t * (proxy_cost + share * full_cost);
            }
            radii += n;
            work += units;
            secs += (costed * NS_PER_TERM_ANGLE + terms * NS_PER_TERM) * 1e-9;
        }
        Ok(CostEstimate {
            radii,
            term_angle_products: work,
            core_seconds: secs,
        })
    }
}

/// The full stage's bands over [x0, x1] as `(x_top, angle evaluations, angles)`, ascending: the
/// nodes for the orders about x_top (or the requested angles' `requested_cost`, where nodes would
/// not be fewer), as `build::band_stores` makes them (without its memory cap). Evaluations count a
/// pair θ, 180° − θ once, as the build's work does; the angles (the poles left out) are what they
/// cost, a pair twice a single in the batched sums.
fn estimated_bands(
    sorted: &[f64],
    requested: usize,
    requested_cost: (f64, f64),
    x0: f64,
    x1: f64,
) -> Vec<(f64, f64, f64)> {
    let mut bands: Vec<(f64, f64, f64)> = Vec::new();
    let mut x_top = x1;
    loop {
        let order = (terms_at(x_top) + 4.0).ceil() as usize;
        let (e, c) = match interpolation_nodes(sorted, requested, order) {
            Some(count) => {
                let nodes = node_degrees(sorted[0], sorted[sorted.len() - 1], count);
                let poles = nodes.iter().filter(|&&d| d == 0.0 || d == 180.0).count();
                let e =
                    AngleSet::from_degrees(&nodes).map_or(count as f64, |a| a.evaluations() as f64);
                (e, (count - poles).max(1) as f64)
            }
            None => requested_cost,
        };
        bands.push((x_top, e, c));
        x_top /= BAND_RATIO;
        if x_top <= x0 || bands.len() >= MAX_BANDS {
            break;
        }
    }
    bands.reverse();
    bands
}
