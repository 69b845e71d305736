//! The batch evaluator ([`BatchEvaluator`]): the coefficients of a batch of spheres computed eight
//! at a time in vector lanes (`coefficient_lanes`), their rows ½cₙ(aₙ ± bₙ) written where the
//! kernels read them, and the sums S1, S2 (or |S1|², |S2|²) at a [`BatchTable`]'s angles.

use num_complex::Complex64;

use super::kernels::{MAX_R, Output, Sources, dispatch};
use super::table::BatchTable;
use crate::OpticsError;
use crate::mie::coefficient_lanes::{LANES, LaneRow, LaneScratch, RowSink, compute_lanes};
use crate::mie::coefficients::{MieCoefficients, max_order};

/// Evaluates batches of spheres against a [`BatchTable`]; keeps its buffers between batches. One per
/// thread.
#[derive(Default)]
pub struct BatchEvaluator {
    coefficients: Vec<MieCoefficients>,
    /// Terms of each sphere that enter the angular sums.
    used: Vec<usize>,
    /// The kernels' rows of the last batch, written by the lanes (see [`Sources`]).
    rows: Vec<LaneRow>,
    /// Groups of [`LANES`] slots per order in `rows`.
    stride: usize,
    /// The last order each group's lanes reached in the last batch.
    reached: Vec<usize>,
    /// Relative size below which the angular sums stop (0: every term the coefficients keep).
    term_cutoff: f64,
    /// One per group of [`LANES`] spheres of a batch: the rows are filled from them.
    lanes: Vec<LaneScratch>,
    /// Leave aₙ, bₙ out of the returned coefficients ([`Self::without_coefficient_vectors`]).
    skip_vectors: bool,
}

impl BatchEvaluator {
    /// A new evaluator with empty buffers; the sums use every term the coefficients keep.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stop the angular sums, past Wiscombe's count, at the first order whose (2n+1)(|aₙ| + |bₙ|)
    /// is below `cutoff` times the largest (the coefficients keep terms to 1e-22 of the largest, far
    /// more than a table with tolerance 1e-3 needs). The efficiencies still use every term.
    pub fn with_term_cutoff(mut self, cutoff: f64) -> Self {
        self.term_cutoff = cutoff;
        self
    }

    /// Do not copy aₙ, bₙ out of the vector lanes into the returned [`MieCoefficients`] (their
    /// efficiencies, term counts and the sums' terms stay; [`MieCoefficients::a`] is empty): the
    /// table builder needs only those, and the copy cost 15 % of the coefficients' time (BENCHMARKS.md
    /// §2.1). The angular sums are the same either way.
    pub fn without_coefficient_vectors(mut self) -> Self {
        self.skip_vectors = true;
        self
    }

    /// The coefficients of the spheres of the last batch, in order.
    pub fn coefficients(&self) -> &[MieCoefficients] {
        &self.coefficients[..self.used.len()]
    }

    /// The number of terms of each sphere of the last batch that entered the angular sums.
    pub fn terms_used(&self) -> &[usize] {
        &self.used
    }

    /// Coefficients for each `(x, m)` of `xs`, and S1, S2 at the table's angles into `s1`, `s2`
    /// (sphere-major: sphere i's angles at `i·A..(i+1)·A`, A = `table.len()`, in the angle set's
    /// order). Returns the spheres' coefficients, in order.
    pub fn evaluate(
        &mut self,
        xs: &[f64],
        m: Complex64,
        table: &BatchTable,
        s1: &mut [Complex64],
        s2: &mut [Complex64],
    ) -> Result<&[MieCoefficients], OpticsError> {
        self.evaluate_into(xs, m, table, Output::Amplitudes(s1, s2))
    }

    /// As [`Self::evaluate`], with |S1|², |S2|² into `i1`, `i2` instead of the amplitudes.
    pub fn evaluate_intensities(
        &mut self,
        xs: &[f64],
        m: Complex64,
        table: &BatchTable,
        i1: &mut [f64],
        i2: &mut [f64],
    ) -> Result<&[MieCoefficients], OpticsError> {
        self.evaluate_into(xs, m, table, Output::Intensities(i1, i2))
    }

    fn evaluate_into(
        &mut self,
        xs: &[f64],
        m: Complex64,
        table: &BatchTable,
        out: Output<'_>,
    ) -> Result<&[MieCoefficients], OpticsError> {
        check_outputs(xs.len(), table, &out)?;
        if self.coefficients.len() < xs.len() {
            self.coefficients
                .resize_with(xs.len(), MieCoefficients::default);
        }
        // Coefficients one sphere per vector lane, in groups of eight (`coefficient_lanes`), each
        // group writing its rows of the kernels straight into `rows`.
        let groups = xs.len().div_ceil(LANES);
        if self.lanes.len() < groups {
            self.lanes.resize_with(groups, LaneScratch::default);
        }
        // Slots for every sphere a kernel group of up to MAX_R touches (an extra group of zero rows
        // where the last kernel group runs past the last lane group), orders for the top order, the
        // pairs kernel's rounding up to even and a last order of padding (see `Sources`).
        let stride = xs.len().next_multiple_of(MAX_R).div_ceil(LANES);
        let orders = xs.iter().map(|&x| max_order(x)).max().unwrap_or(1) + 3;
        if self.rows.len() < orders * stride {
            self.rows.resize(orders * stride, [[0.0; 4]; LANES]);
        }
        self.stride = stride;
        self.reached.clear();
        // Two groups to a call: they share the chains of divisions of the logarithmic derivatives.
        for (p, ((pair, cs), lanes)) in xs
            .chunks(2 * LANES)
            .zip(self.coefficients.chunks_mut(2 * LANES))
            .zip(self.lanes.chunks_mut(2))
            .enumerate()
        {
            let sink = RowSink {
                rows: &mut self.rows,
                stride,
                group: 2 * p,
            };
            let vectors = !self.skip_vectors;
            let r = compute_lanes(pair, m, self.term_cutoff, vectors, cs, lanes, Some(sink))?;
            self.reached
                .extend_from_slice(&r[..pair.len().div_ceil(LANES)]);
        }
        self.used.clear();
        for c in &self.coefficients[..xs.len()] {
            // The lanes' count, or the same test on the stored terms for a sphere the scalar code
            // recomputed.
            let used = c
                .sums
                .map_or_else(|| trimmed_terms(c, self.term_cutoff), |s| s.trimmed);
            self.used.push(used);
        }
        // Every row a kernel reads is this batch's: zero each group's orders past those its lanes
        // reached (another group's spheres may run longer), and the extra group's; then the rows of
        // the spheres the scalar code recomputed, from their coefficients.
        let last = self
            .reached
            .iter()
            .chain(&self.used)
            .copied()
            .max()
            .unwrap_or(0);
        let top = (last + 1).min(orders - 1);
        for g in 0..stride {
            let from = self.reached.get(g).copied().unwrap_or(0);
            for n in from..top {
                self.rows[n * stride + g] = [[0.0; 4]; LANES];
            }
        }
        for (i, (c, &u)) in self.coefficients[..xs.len()]
            .iter()
            .zip(&self.used)
            .enumerate()
        {
            if c.sums.is_none() {
                write_rows(&mut self.rows, stride, i, c, u, top);
            }
        }
        self.resum_into(table, out)?;
        Ok(&self.coefficients[..xs.len()])
    }

    /// S1, S2 of the last batch's spheres at another table's angles, from the coefficients
    /// [`Self::evaluate`] computed (not computed again), into `s1`, `s2` as there. The same values
    /// `evaluate` would give with that table.
    pub fn resum(
        &mut self,
        table: &BatchTable,
        s1: &mut [Complex64],
        s2: &mut [Complex64],
    ) -> Result<(), OpticsError> {
        self.resum_into(table, Output::Amplitudes(s1, s2))
    }

    /// As [`Self::resum`], with |S1|², |S2|² into `i1`, `i2` instead of the amplitudes.
    pub fn resum_intensities(
        &mut self,
        table: &BatchTable,
        i1: &mut [f64],
        i2: &mut [f64],
    ) -> Result<(), OpticsError> {
        self.resum_into(table, Output::Intensities(i1, i2))
    }

    fn resum_into(&mut self, table: &BatchTable, mut out: Output<'_>) -> Result<(), OpticsError> {
        let count = self.used.len();
        check_outputs(count, table, &out)?;
        let coefficients = &self.coefficients[..count];
        if let Some(c) = coefficients.iter().find(|c| c.terms() > table.n_max) {
            return Err(OpticsError::InvalidList {
                name: "batch table",
                reason: format!(
                    "x = {} needs {} orders, the table has {}",
                    c.x(),
                    c.terms(),
                    table.n_max
                ),
            });
        }
        let sources = Sources {
            coefficients,
            rows: self.rows.as_flattened(),
            stride: self.stride * LANES,
        };
        dispatch(sources, &self.used, table, &mut out);
        Ok(())
    }
}

/// Refuses outputs that do not hold the angles of `table` for `count` spheres.
fn check_outputs(count: usize, table: &BatchTable, out: &Output<'_>) -> Result<(), OpticsError> {
    let a = table.angles;
    let (n1, n2) = out.lens();
    if n1 != count * a || n2 != count * a {
        return Err(OpticsError::InvalidList {
            name: "s1/s2",
            reason: format!("output slices must have {} elements", count * a),
        });
    }
    Ok(())
}

/// Terms of `c` down to `cutoff` of the largest, past Wiscombe's count (all of them if `cutoff` is 0).
pub(crate) fn trimmed_terms(c: &MieCoefficients, cutoff: f64) -> usize {
    if cutoff <= 0.0 {
        return c.terms();
    }
    let size = |i: usize| (2 * i + 3) as f64 * (c.a()[i].l1_norm() + c.b()[i].l1_norm());
    let biggest = (0..c.terms()).map(size).fold(0.0, f64::max);
    let nw = crate::mie::wiscombe_terms(c.x()).min(c.terms());
    (nw..c.terms())
        .find(|&i| size(i) < cutoff * biggest)
        .unwrap_or(c.terms())
}

/// The rows of sphere `s` from its coefficient vectors, ½cₙ(aₙ ± bₙ) for n ≤ `used` and zero after,
/// up to order `top` (a sphere the lanes did not compute, or the scalar code recomputed).
pub(super) fn write_rows(
    rows: &mut [LaneRow],
    stride: usize,
    s: usize,
    c: &MieCoefficients,
    used: usize,
    top: usize,
) {
    let (g, l) = (s / LANES, s % LANES);
    for n in 0..top {
        rows[n * stride + g][l] = match (c.a().get(n), c.b().get(n)) {
            (Some(&a), Some(&b)) if n < used => {
                let nf = (n + 1) as f64;
                let h = (2.0 * nf + 1.0) / (2.0 * nf * (nf + 1.0));
                let (p, m) = (h * (a + b), h * (a - b));
                [p.re, p.im, m.re, m.im]
            }
            _ => [0.0; 4],
        };
    }
}
