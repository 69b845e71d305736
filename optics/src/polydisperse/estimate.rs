//! What a request will cost, estimated before any Mie work ([`TableRequest::estimate`]): radii from
//! the initial panels and a refinement allowance fitted on the glory slice, terms growing like x,
//! angle evaluations from the proxy stage and the Chebyshev nodes, and seconds from the per-unit
//! costs measured in BENCHMARKS.md §2.1.

use super::build::{PROXY_ANGLES, proxy_degrees};
use super::interpolation::{interpolation_nodes, sorted_distinct};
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

/// Seconds per unit of the estimate's cost model, measured on this machine (BENCHMARKS.md §2.1, one
/// thread, the glory slice at tolerance 1e-3): per (term × angle × radius) of the batched sums, with
/// their rows, stores and the |S|² accumulation (≈ 0.13 ns for the kernel alone); and per term and
/// radius of the coefficient lanes (≈ 10 ns per lane and order, over the lanes' top order, which
/// runs past the terms). Used only for estimates; the test `estimate_follows_the_build` holds the
/// counted parts to the build's own counts.
const NS_PER_TERM_ANGLE: f64 = 0.18;
const NS_PER_TERM: f64 = 12.0;
/// Of the radii a wavelength evaluates, the share in the final panels, which the full stage sums at
/// every node (measured on the glory slice: 60 180 of 120 375 at 1e-3, 0.47–0.52 at 1e-2…1e-4); the
/// proxy stage sums all of them at its few angles.
const FINAL_SHARE: f64 = 0.5;
/// Radii per wavelength that refinement typically needs, as a multiple of the initial panels' nodes:
/// `0.75 · tolerance^−0.4 · δx₀/0.5`, fitted on the glory slice of BENCHMARKS.md (4.8× at 1e-2, 12× at
/// 1e-3 with δx₀ = 0.5; the final radii hardly depend on δx₀, so the multiple scales with it).
fn refinement_allowance(tolerance: f64, dx0: f64) -> f64 {
    (0.75 * tolerance.powf(-0.4) * dx0 / 0.5).max(1.0)
}

impl TableRequest {
    /// The cost, estimated from the grid sizes and the size-parameter range alone, for the builder
    /// as it runs by default: every radius summed at the proxy stage's angles (when there is one),
    /// the final panels' radii at the Chebyshev nodes standing for the requested angles (or at the
    /// requested angles, where nodes would not be fewer), every radius's coefficients once.
    pub fn estimate(&self) -> Result<CostEstimate, OpticsError> {
        self.validate()?;
        let angles = AngleSet::from_degrees(&self.angles_deg)?;
        let evals = angles.evaluations().max(1) as f64;
        let proxy = if self.distribution.has_continuous()
            && proxy_degrees(&self.angles_deg, PROXY_ANGLES).is_some()
        {
            PROXY_ANGLES as f64
        } else {
            0.0
        };
        let sorted = sorted_distinct(&self.angles_deg);
        let (r_min, r_max) = self.distribution.range();
        let (mut radii, mut work, mut secs) = (0.0, 0.0, 0.0);
        for &l in &self.wavelengths_nm {
            let k = 2.0 * std::f64::consts::PI * self.medium_index / (l / 1000.0);
            let (x0, x1) = (k * r_min, k * r_max);
            let panels = ((x1 - x0) / self.initial_panel_dx).ceil().max(1.0);
            let n = if self.distribution.has_continuous() {
                panels * 15.0 * refinement_allowance(self.tolerance, self.initial_panel_dx)
            } else {
                self.distribution.atoms().len() as f64
            };
            // Terms grow like x: the mean over a uniform spread in x; the nodes follow the largest
            // order the sums use (`largest_summed_order`), about that count at x1.
            let terms_at = |x: f64| x + 4.05 * x.cbrt() + 2.0;
            let terms = terms_at(0.5 * (x0 + x1));
            let top = terms_at(x1).ceil() as usize;
            let full = interpolation_nodes(&sorted, self.angles_deg.len(), top)
                .map_or(evals, |c| c as f64);
            let units = if proxy > 0.0 {
                n * terms * (proxy + FINAL_SHARE * full)
            } else {
                n * terms * full
            };
            radii += n;
            work += units;
            secs += (units * NS_PER_TERM_ANGLE + n * terms * NS_PER_TERM) * 1e-9;
        }
        Ok(CostEstimate {
            radii,
            term_angle_products: work,
            core_seconds: secs,
        })
    }
}
